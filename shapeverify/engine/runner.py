"""Verifying claims: one claim through the chain, many claims in parallel.

:func:`verify` runs one claim through the chain of strategies
(:mod:`shapeverify.engine.chain`): each strategy runs in a forked process under the
wall-clock guard; a derivation is accepted only after the independent re-check
(:mod:`shapeverify.engine.recheck`) passes, a counterexample only after its exact
re-check.  A strategy that times out or fails leaves an :class:`Attempt` in the record
and the claim goes on; when nothing succeeds the verdict is UNKNOWN with every attempt
listed.  :func:`verify_all` verifies many claims, serially or in forked workers, and
composes the statements built from them.

Budgets count work, so verdicts do not depend on the machine or its load: the searches
sample a fixed, seeded number of points, the branch-and-bound stops at a number of boxes
and a least box width, and the rewriting pipelines skip their expensive steps on
expressions above a fixed size (:data:`shapeverify.engine.strategies.MAX_OPS`).
Wall-clock time is only an outer *guard* per strategy (``budget``, default
:data:`GUARD_SECONDS`): a strategy that hits it is recorded as "wall-clock guard" and
the claim goes on (UNKNOWN if nothing else decides it).  With the default guard no
claim of the ledger comes near it.
"""

from __future__ import annotations

import logging
import os
import time
import zlib
from collections.abc import Sequence
from typing import Any

import sympy as sp

from .budget import die_with_parent
from .certified import RegionSign
from .chain import run_chain
from .claims import Claim
from .composed import compose
from .dynamic import Trajectory
from .verdict import Attempt, Result, Verdict

log = logging.getLogger(__name__)

#: the default wall-clock guard per strategy, in seconds (not a budget: see above)
GUARD_SECONDS = 600.0


def verify(claim: Claim, budget: float | None = None, seed: int = 0) -> Result:
    """Verify one claim through the chain of strategies
    (:data:`shapeverify.engine.chain.CHAIN`); never raises for a well-formed claim.

    ``budget`` is the wall-clock *guard* per strategy in seconds (default
    :data:`GUARD_SECONDS`); the strategies' own budgets count work."""
    budget = GUARD_SECONDS if budget is None else float(budget)
    claim.check()
    return run_chain(claim, budget, seed, verify)


def claim_seed(seed: int, claim: Claim) -> int:
    """The search seed of one claim: the campaign seed mixed with the claim's id."""
    return (seed * 1_000_003 + zlib.crc32(claim.id.encode())) % (2**32)


def _verify_task(args: tuple[Claim, float | None, int]) -> Result:
    """One claim's verdict; an error of the engine on this claim is this claim's UNKNOWN
    (named in its record), never the end of the run."""
    claim, budget, seed = args
    t0 = time.perf_counter()
    try:
        return verify(claim, budget, seed)
    except Exception as exc:  # a bug met on this claim: it must not take the others down
        log.warning("the engine failed on %s: %s: %s", claim.id, type(exc).__name__, exc)
        return failed_result(claim, f"{type(exc).__name__}: {exc}", time.perf_counter() - t0)


def failed_result(claim: Claim, error: str, seconds: float = 0.0) -> Result:
    """The UNKNOWN of a claim the engine could not finish (an error, a killed worker)."""
    error = " ".join(error.split())[:300]
    return Result(
        claim,
        Verdict.UNKNOWN,
        f"the engine could not finish this claim ({error}); nothing was decided",
        attempts=[Attempt("engine", "error", seconds, error)],
        seconds=seconds,
    )


def _worker_init() -> None:
    die_with_parent()


#: the claims of a parallel :func:`verify_all`, inherited by the forked workers: sympy
#: expressions are slow to unpickle (seconds for the largest region claims), so workers
#: get an index and return their result without the claim
_SHARED: list[tuple[Claim, float | None, int]] = []


def _verify_shared(i: int) -> Result:
    r = _verify_task(_SHARED[i])
    r.claim = None  # type: ignore[assignment]  # re-attached by the parent
    return r


def _weight(c: Claim) -> int:
    """A cheap proxy for a claim's work (expression size; region claims weigh more;
    trajectory re-integrations most), so the longest claims start first."""
    if isinstance(c, Trajectory):
        return 10**9
    try:
        w = sum(sp.count_ops(e) for e in c.exprs())
    except Exception:  # pragma: no cover - exotic claim types
        w = 0
    return w * (4 if isinstance(c, RegionSign) else 1)


class _Ticker:
    """Progress of a verification on stderr: one line per finished claim (its verdict and
    time), and on a terminal a bar below them; stdout carries results only."""

    def __init__(self, total: int, jobs: int) -> None:
        from rich.console import Console

        self.total, self.n = total, 0
        self.console = Console(stderr=True, soft_wrap=True)
        self.bar: Any = None
        if self.console.is_terminal:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

            self.bar = Progress(
                TextColumn("{task.description}"),
                BarColumn(),
                TextColumn("{task.completed}/{task.total}"),
                TimeElapsedColumn(),
                transient=True,
                console=self.console,
            )
            self.bar.start()
            self.task = self.bar.add_task(f"verifying ({jobs} job(s))", total=total)

    def running(self, cid: str) -> None:
        if self.bar is not None:
            self.bar.update(self.task, description=f"verifying {cid}")

    def done(self, r: Result) -> None:
        from ..interrupts import check

        check()  # a Ctrl-C a library swallowed goes on here
        self.n += 1
        width = len(str(self.total))
        self.console.print(
            f"[{self.n:>{width}}/{self.total}] {r.verdict.value:8s} {r.claim.id} "
            f"({r.seconds:.1f} s)",
            markup=False,
            highlight=False,
        )
        if self.bar is not None:
            self.bar.advance(self.task)

    def stop(self) -> None:
        if self.bar is not None:
            self.bar.stop()


def _pool_round(
    todo: list[int],
    jobs: int,
    tasks: list[tuple[Claim, float | None, int]],
    results: list[Result | None],
    broken: dict[int, int],
    ticker: _Ticker | None,
) -> list[int]:
    """Verify ``todo`` in a pool of forked workers; returns the claims to run again.

    A worker that dies (killed, out of memory) breaks the pool: the claims it left
    unfinished go to a fresh pool, and a claim that was running at two such deaths is
    this claim's UNKNOWN ("worker process died").  On Ctrl-C the workers are killed at
    once (their strategy processes die with them) and the interrupt goes on."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    from ..interrupts import kill_pool

    ctx = mp.get_context("fork")
    ex = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_worker_init)
    again: list[int] = []
    try:
        futs = {ex.submit(_verify_shared, i): i for i in todo}
        for fut in as_completed(futs):
            i = futs[fut]
            try:
                r = fut.result()
            except BrokenProcessPool:
                broken[i] = broken.get(i, 0) + 1
                if broken[i] >= 2:
                    r = failed_result(tasks[i][0], "worker process died (killed or out of memory)")
                else:
                    again.append(i)
                    continue
            r.claim = tasks[i][0]
            results[i] = r
            if ticker is not None:
                ticker.done(r)
    except BaseException:
        kill_pool(ex)
        raise
    ex.shutdown(wait=True)
    return sorted(again, key=todo.index)


def default_jobs() -> int:
    """All the cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def verify_all(
    claims: Sequence[Claim],
    budget: float | None = None,
    seed: int = 0,
    progress: bool = False,
    jobs: int = 1,
) -> list[Result]:
    """Verify every claim; results in the claims' order.

    ``jobs`` > 1 verifies claims in that many forked worker processes.  Each claim's
    verdict depends only on the claim, its seed (:func:`claim_seed`) and the work
    budgets, so the results are the same for every ``jobs`` (only the timings differ).
    ``progress`` prints a line per finished claim on stderr (and a bar on a terminal)."""
    if jobs < 1:
        raise ValueError(f"jobs must be ≥ 1, got {jobs}")
    tasks = [(c, budget, claim_seed(seed, c)) for c in claims]
    results: list[Result | None] = [None] * len(tasks)
    log.info("verifying %d claim(s) with %d job(s), seed %d", len(tasks), jobs, seed)
    ticker = _Ticker(len(tasks), jobs) if progress else None
    try:
        if jobs == 1 or len(tasks) <= 1:
            for i, t in enumerate(tasks):
                if ticker is not None:
                    ticker.running(t[0].id)
                r = results[i] = _verify_task(t)
                if ticker is not None:
                    ticker.done(r)
        else:
            _SHARED[:] = tasks
            try:
                # longest first (by the size of the claim), so the tail is short
                todo = sorted(range(len(tasks)), key=lambda i: -_weight(tasks[i][0]))
                broken: dict[int, int] = {}
                while todo:
                    todo = _pool_round(todo, jobs, tasks, results, broken, ticker)
            finally:
                _SHARED.clear()
    finally:
        if ticker is not None:
            ticker.stop()
    out = compose([r for r in results if r is not None])
    for r in out:
        log.debug("%s %s (%.3f s): %s", r.verdict.value, r.claim.id, r.seconds, r.summary[:120])
    return out


__all__ = ["sp", "verify", "verify_all"]
