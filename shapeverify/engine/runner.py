"""The chain of strategies: exact proof → counterexample search → UNKNOWN.

For every claim the runner tries the exact strategies of its kind, each in a
forked process; a derivation is accepted only after the
independent re-check (:mod:`shapeverify.engine.recheck`) passes.  Then it
searches for a counterexample, accepted only after its exact re-check.  A
strategy that times out or fails leaves an :class:`Attempt` in the record and
the claim goes on; when nothing succeeds the verdict is UNKNOWN with every
attempt listed.

Budgets count work, so verdicts do not depend on the machine or its load: the searches
sample a fixed, seeded number of points, the branch-and-bound stops at a number of boxes
and a least box width, and the rewriting pipelines skip their expensive steps on
expressions above a fixed size (:data:`shapeverify.engine.strategies.MAX_SIMPLIFY_OPS`).
Wall-clock time is only an outer *guard* per strategy (``budget``, default
:data:`GUARD_SECONDS`): a strategy that hits it is recorded as "wall-clock guard" and
the claim goes on (UNKNOWN if nothing else decides it).  With the default guard no
claim of the ledger comes near it.

Size: the chain of strategies (exact proof, decision procedure, certified search,
counterexample search), its forked, budgeted execution and the parallel scheduler are one
control flow.
"""

from __future__ import annotations

import logging
import time
import zlib
from collections.abc import Callable, Sequence
from dataclasses import replace
from fractions import Fraction
from typing import Any

import sympy as sp

from .arb_eval import ball_str
from .budget import run_with_budget
from .certified import RegionSign, branch_and_bound, refute_from_undecided
from .claims import PSD, Claim, Identity, Limit, Sign, ZeroSet
from .composed import Composed, compose
from .decide import decide
from .dynamic import Trajectory
from .recheck import recheck_counterexample, recheck_derivation
from .registry import Chain, guard_note, kind_of, safe
from .search import describe, search_psd, search_scalar
from .strategies import (
    limits_differ,
    prove_identity,
    prove_identity_split,
    prove_limit,
    prove_psd_certificate,
    prove_psd_minors,
    prove_sign,
    prove_zeroset,
    split_atoms,
)
from .verdict import Attempt, Counterexample, Derivation, Result, Step, Verdict


def _exact_chain(claim: Claim) -> list[tuple[str, Callable[[Any], Any]]]:
    if isinstance(claim, Identity):
        if split_atoms(claim.expr):
            return [("rewrite-split", prove_identity_split), ("rewrite", prove_identity)]
        return [("rewrite", prove_identity)]
    if isinstance(claim, Sign):
        return [("sign", prove_sign)]
    if isinstance(claim, PSD):
        return [("psd-certificate", prove_psd_certificate), ("psd-minors", prove_psd_minors)]
    if isinstance(claim, ZeroSet):
        return [("zeroset", prove_zeroset)]
    return []


log = logging.getLogger(__name__)

#: the default wall-clock guard per strategy, in seconds (not a budget: see above)
GUARD_SECONDS = 600.0


def verify(claim: Claim, budget: float | None = None, seed: int = 0) -> Result:
    """Verify one claim; never raises for a well-formed claim.

    ``budget`` is the wall-clock *guard* per strategy in seconds (default
    :data:`GUARD_SECONDS`); the strategies' own budgets count work."""
    budget = GUARD_SECONDS if budget is None else float(budget)
    claim.check()
    t0 = time.perf_counter()
    attempts: list[Attempt] = []

    def done(verdict: Verdict, summary: str, **kw: Any) -> Result:
        return Result(
            claim, verdict, summary, attempts=attempts, seconds=time.perf_counter() - t0, **kw
        )

    if isinstance(claim, Composed):
        return done(
            Verdict.UNKNOWN,
            "a composed claim is decided from its steps' verdicts (run it with its steps "
            "through verify_all)",
        )
    if isinstance(claim, RegionSign):
        return _verify_region(claim, budget, attempts, done, seed)
    if (kind := kind_of(claim)) is not None:
        return kind.verify(
            claim, budget, seed, Chain(verify, recheck_derivation, recheck_counterexample)
        )

    if isinstance(claim, Limit):
        out = run_with_budget(prove_limit, (claim,), budget)
        if out.ok:
            deriv, L = out.value
            attempts.append(Attempt("limit", "computed", out.seconds, f"limit = {L}"))
            if deriv is not None:
                ok, msg = safe(recheck_derivation, claim, deriv)
                if ok:
                    return done(Verdict.PROVED, f"the limit is {L}", derivation=deriv, recheck=msg)
                attempts.append(Attempt("recheck", "failed", 0.0, msg))
            elif L.free_symbols and (pt := limit_witness(claim, L)) is not None:
                gap = (L - claim.value).subs(pt)
                cex = Counterexample(
                    point={k.name: str(v) for k, v in pt.items()},
                    functions={},
                    value=ball_str(gap),
                    precision_digits=60,
                    explanation=(
                        f"the limit is {L}; at {', '.join(f'{k} = {v}' for k, v in pt.items())} "
                        f"it is {L.subs(pt)}, not {claim.value}"
                    ),
                )
                ok, msg = safe(recheck_counterexample, claim, cex)
                if ok:
                    return done(
                        Verdict.REFUTED,
                        f"the limit is {L}, not {claim.value}",
                        counterexample=cex,
                        recheck=msg,
                    )
            elif limits_differ(L, claim.value):
                cex = Counterexample(
                    point={},
                    functions={},
                    value=ball_str(L) if not L.free_symbols else str(L),
                    precision_digits=60,
                    explanation=f"the limit is {L}, not {claim.value}",
                )
                ok, msg = safe(recheck_counterexample, claim, cex)
                if ok:
                    return done(
                        Verdict.REFUTED,
                        f"the limit is {L}, not {claim.value}",
                        counterexample=cex,
                        recheck=msg,
                    )
        else:
            attempts.append(
                Attempt(
                    "limit", "timeout" if out.timed_out else "error", out.seconds, guard_note(out)
                )
            )
        return done(Verdict.UNKNOWN, "limit could not be decided")

    if isinstance(claim, Identity | Sign):
        # a cheap look for an obvious counterexample first: false claims are common in the
        # ledger (literal forms) and exact rewriting of a nonzero expression is the slow path
        out = run_with_budget(search_scalar, (claim, seed, 40, 1, 1), budget)
        if out.ok and out.value[0] is not None:
            cex, stats = out.value
            ok, msg = safe(recheck_counterexample, claim, cex)
            if ok:
                attempts.append(
                    Attempt("quick-search", "counterexample", out.seconds, describe(stats))
                )
                return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
        attempts.append(
            Attempt(
                "quick-search",
                "no counterexample" if out.ok else ("timeout" if out.timed_out else "error"),
                out.seconds,
                describe(out.value[1]) if out.ok else guard_note(out),
            )
        )

    for name, fn in _exact_chain(claim):
        if (res := _try_proof(name, fn, claim, budget, attempts, done)) is not None:
            return res
    if isinstance(claim, Identity | Sign | PSD):
        searcher = search_psd if isinstance(claim, PSD) else search_scalar
        if (res := _try_search(searcher, claim, seed, budget, attempts, done)) is not None:
            return res
    tried = ", ".join(f"{a.strategy}: {a.outcome}" for a in attempts) or "nothing applies"
    return done(Verdict.UNKNOWN, f"not decided ({tried})")


def _try_proof(
    name: str,
    fn: Callable[[Any], Any],
    claim: Claim,
    budget: float,
    attempts: list[Attempt],
    done: Callable[..., Result],
) -> Result | None:
    """One exact strategy: PROVED if its derivation passes the re-check, else ``None``
    with the attempt recorded."""
    out = run_with_budget(fn, (claim,), budget)
    if out.ok and isinstance(out.value, Derivation):
        ok, msg = safe(recheck_derivation, claim, out.value)
        if ok:
            attempts.append(Attempt(name, "proved", out.seconds))
            return done(Verdict.PROVED, out.value.conclusion, derivation=out.value, recheck=msg)
        attempts.append(Attempt(name, "derivation failed re-check", out.seconds, msg))
    elif out.ok:
        attempts.append(Attempt(name, "did not apply / no proof found", out.seconds))
    else:
        attempts.append(
            Attempt(name, "timeout" if out.timed_out else "error", out.seconds, guard_note(out))
        )
    return None


def _try_search(
    searcher: Callable[..., Any],
    claim: Claim,
    seed: int,
    budget: float,
    attempts: list[Attempt],
    done: Callable[..., Result],
) -> Result | None:
    """The counterexample search: REFUTED if its counterexample passes the re-check, else
    ``None`` with the attempt recorded."""
    out = run_with_budget(searcher, (claim, seed), budget)
    if not out.ok:
        outcome = "timeout" if out.timed_out else "error"
        attempts.append(Attempt("search", outcome, out.seconds, guard_note(out)))
        return None
    cex, stats = out.value
    if cex is None:
        attempts.append(Attempt("search", "no counterexample", out.seconds, describe(stats)))
        return None
    ok, msg = safe(recheck_counterexample, claim, cex)
    if ok:
        attempts.append(Attempt("search", "counterexample", out.seconds, describe(stats)))
        return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
    attempts.append(Attempt("search", "counterexample failed re-check", out.seconds, msg))
    return None


def _verify_region(
    claim: RegionSign,
    budget: float,
    attempts: list[Attempt],
    done: Callable[..., Result],
    seed: int = 0,
) -> Result:
    """Certified branch-and-bound for a region sign claim (with ``claim.exact_first``: the
    exact sign proof before it and the counterexample search after it)."""
    if (
        claim.exact_first
        and (res := _try_proof("sign", prove_sign, claim, budget, attempts, done)) is not None
    ):
        return res
    decided = _try_decision(claim, budget, attempts, done) if claim.exact_first else None
    if isinstance(decided, Result):
        return decided
    if decided is not None:
        # the decision procedure proved it: try to upgrade to a re-checked interval
        # certificate on a smaller budget, else PROVED on the procedure's word (named)
        quick = replace(claim, max_boxes=min(claim.max_boxes, DECIDED_BOXES))
        res = _verify_region_bnb(quick, budget, attempts, done)
        if res.verdict is Verdict.PROVED:
            return res
        ok, msg = safe(recheck_derivation, claim, decided)
        if ok:
            return done(Verdict.PROVED, decided.conclusion, derivation=decided, recheck=msg)
        attempts.append(Attempt("decision-procedure", "re-run disagrees", 0.0, msg))
    res = _verify_region_bnb(claim, budget, attempts, done)
    if res.verdict is not Verdict.UNKNOWN or not claim.exact_first:
        return res
    if (res := _try_search(search_scalar, claim, seed, budget, attempts, done)) is not None:
        return res
    tried = ", ".join(f"{a.strategy}: {a.outcome}" for a in attempts)
    return done(
        Verdict.UNKNOWN,
        f"not decided ({tried}); raise the claim's max_boxes for a finer subdivision",
    )


def _region_point(
    claim: RegionSign, pt: dict[str, str], why: str = "", extra: dict[str, Any] | None = None
) -> Counterexample:
    """The counterexample of a point strictly inside the region (from
    :func:`refute_from_undecided`, with its enclosed value under ``_value``)."""
    value = pt.pop("_value")
    return Counterexample(
        point=pt,
        functions={},
        value=value,
        precision_digits=30,
        explanation=f"at this exact point inside the region the value is {value}, which "
        f"violates {claim.rel}{why}",
        extra=extra or {},
    )


#: the branch-and-bound's box budget when the decision procedure has already proved the
#: claim (it only upgrades the evidence to a re-checked certificate)
DECIDED_BOXES = 20_000


def _try_decision(
    claim: RegionSign, budget: float, attempts: list[Attempt], done: Callable[..., Result]
) -> Result | Derivation | None:
    """z3's nonlinear real arithmetic on an algebraic region claim
    (:mod:`shapeverify.engine.decide`): a REFUTED result from its model replayed exactly, a
    derivation when it proves the claim, else ``None`` with the attempt recorded."""
    out = run_with_budget(decide, (claim,), budget)
    if not out.ok:
        outcome = "timeout" if out.timed_out else "error"
        attempts.append(Attempt("decision-procedure", outcome, out.seconds, guard_note(out)))
        return None
    dec = out.value
    work = f"z3 nlsat, rlimit {dec.rlimit_used:,} used"
    if dec.status == "counterexample" and dec.point is not None:
        q = tuple((Fraction(dec.point[s.name]),) * 2 for s in claim.variables)
        pt = refute_from_undecided(claim, [q])
        if pt is not None:
            cex = _region_point(
                claim,
                pt,
                " (a model of z3's nonlinear arithmetic, replayed exactly)",
                {"evidence": "exact counterexample from a decision procedure's model"},
            )
            ok, msg = safe(recheck_counterexample, claim, cex)
            if ok:
                attempts.append(Attempt("decision-procedure", "counterexample", out.seconds, work))
                return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
        attempts.append(
            Attempt("decision-procedure", "model not confirmed by the exact replay",
                    out.seconds, work)
        )  # fmt: skip
        return None
    if dec.status == "proved":
        attempts.append(Attempt("decision-procedure", "proved", out.seconds, work))
        return Derivation(
            "decision-procedure",
            [Step("z3 nlsat", dec.detail, f"{dec.rlimit_used:016d}")],
            "no point of the region violates the relation (decision procedure, z3 nlsat: "
            f"{dec.detail}); not independently re-checked",
            [work, "evidence: decision procedure (z3), not independently re-checked"],
        )
    attempts.append(Attempt("decision-procedure", dec.status, out.seconds, dec.detail))
    return None


def _verify_region_bnb(
    claim: RegionSign, budget: float, attempts: list[Attempt], done: Callable[..., Result]
) -> Result:
    out = run_with_budget(branch_and_bound, (claim,), budget)
    if not out.ok:
        attempts.append(
            Attempt(
                "certified-bnb",
                "timeout" if out.timed_out else "error",
                out.seconds,
                guard_note(out),
            )
        )
        return done(Verdict.UNKNOWN, f"branch-and-bound did not finish ({out.error[:80]})")
    cert = out.value
    detail = (
        f"{cert.leaves} boxes, depth {cert.depth}, {len(cert.undecided)} undecided "
        f"(volume {float(cert.undecided_volume):.3g})"
    )
    if not cert.undecided:
        d = Derivation(
            "certified-bnb",
            [Step("branch-and-bound", detail, f"{cert.leaves:016d}")],
            f"every box of the region shows the sign ({cert.leaves} boxes, depth "
            f"{cert.depth}); certificate re-checked",
            [detail, f"{cert.seconds:.3f} s"],
            replay={"certificate": cert.to_json()},
        )
        ok, msg = safe(recheck_derivation, claim, d)
        attempts.append(
            Attempt(
                "certified-bnb", "proved" if ok else "certificate rejected", out.seconds, detail
            )
        )
        if ok:
            return done(Verdict.PROVED, d.conclusion, derivation=d, recheck=msg)
        return done(Verdict.UNKNOWN, f"certificate rejected by the checker: {msg}")
    pt = refute_from_undecided(claim, cert.undecided)
    if pt is not None:
        cex = _region_point(claim, pt)
        ok, msg = safe(recheck_counterexample, claim, cex)
        attempts.append(Attempt("certified-bnb", "counterexample", out.seconds, detail))
        if ok:
            return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
    attempts.append(Attempt("certified-bnb", "undecided boxes remain", out.seconds, detail))
    return done(Verdict.UNKNOWN, f"not decided: {detail}")


def claim_seed(seed: int, claim: Claim) -> int:
    """The search seed of one claim: the campaign seed mixed with the claim's id."""
    return (seed * 1_000_003 + zlib.crc32(claim.id.encode())) % (2**32)


def _verify_task(args: tuple[Claim, float | None, int]) -> Result:
    claim, budget, seed = args
    return verify(claim, budget, seed)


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


def default_jobs() -> int:
    """All the cores this process may use."""
    import os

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
    ``progress`` shows a rich progress bar."""
    if jobs < 1:
        raise ValueError(f"jobs must be ≥ 1, got {jobs}")
    tasks = [(c, budget, claim_seed(seed, c)) for c in claims]
    results: list[Result | None] = [None] * len(tasks)
    log.info("verifying %d claim(s) with %d job(s), seed %d", len(tasks), jobs, seed)
    bar = None
    if progress:
        from rich.console import Console
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        bar = Progress(  # on stderr: stdout carries results only
            TextColumn("[bold]{task.description}"),
            BarColumn(),
            TextColumn("{task.completed}/{task.total}"),
            TimeElapsedColumn(),
            transient=False,
            console=Console(stderr=True),
        )
        bar.start()
        task = bar.add_task(f"verifying ({jobs} job(s))", total=len(tasks))
    try:
        if jobs == 1 or len(tasks) <= 1:
            for i, t in enumerate(tasks):
                if bar is not None:
                    bar.update(task, description=f"verifying {t[0].id}")
                results[i] = _verify_task(t)
                if bar is not None:
                    bar.advance(task)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed

            _SHARED[:] = tasks
            try:
                ctx = mp.get_context("fork")
                with ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as ex:
                    # longest first (by the size of the claim), so the tail is short
                    order = sorted(range(len(tasks)), key=lambda i: -_weight(tasks[i][0]))
                    futs = {ex.submit(_verify_shared, i): i for i in order}
                    for fut in as_completed(futs):
                        i = futs[fut]
                        r = fut.result()
                        r.claim = tasks[i][0]
                        results[i] = r
                        if bar is not None:
                            bar.advance(task)
            finally:
                _SHARED.clear()
    finally:
        if bar is not None:
            bar.update(task, description="verified")
            bar.stop()
    out = compose([r for r in results if r is not None])
    for r in out:
        log.debug("%s %s (%.3f s): %s", r.verdict.value, r.claim.id, r.seconds, r.summary[:120])
    return out


__all__ = ["sp", "verify", "verify_all"]


_WITNESS = [sp.Integer(v) for v in (2, 3, 5, 1, 7)] + [sp.Rational(1, 2), sp.Rational(3, 2)]


def limit_witness(claim: Limit, L: sp.Expr) -> dict[sp.Symbol, sp.Expr] | None:
    """Simple exact parameter values in the claim's domain at which the computed limit L
    (which depends on parameters) certainly differs from the claimed value."""
    from .arb_eval import certain_sign

    syms = sorted(L.free_symbols | sp.S(claim.value).free_symbols, key=lambda s: s.name)
    for k in range(len(_WITNESS)):
        pt: dict[sp.Symbol, sp.Expr] = {}
        for j, s in enumerate(syms):
            lo, hi = claim.domain.interval(s)
            cands = [v for v in _WITNESS[k:] + _WITNESS[:k] if lo <= float(v) <= hi]
            if not cands:
                break
            pt[s] = cands[j % len(cands)]
        if len(pt) != len(syms):
            continue
        if any(certain_sign(sp.S(c).subs(pt)) != 1 for c in claim.domain.constraints):
            continue
        if certain_sign((L - claim.value).subs(pt)) != 0:
            return pt
    return None
