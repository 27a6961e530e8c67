"""One runner interface for every campaign: falsification, mission checks, planner sweeps.

A campaign is a list of keyed tasks, each a picklable call ``fn(payload) -> row`` (a
JSON-ready dict).  :func:`run_tasks` hands them to a runner and streams each row to a
JSON-lines file as soon as it arrives, so that a campaign killed half way resumes
(``resume=True``) without redoing finished tasks; rows come back in completion order and
are returned by key, so the result does not depend on the runner or on the number of
workers (every task is seeded by its key).

Runners (:func:`runner_for`): ``serial`` (in-process), ``pool`` (local processes started
with ``spawn``), ``local`` (a Dask ``LocalCluster`` of single-threaded workers) or the
address of a Dask scheduler (``tcp://HOST:PORT``); ``env`` reads
``SHAPEVERIFY_SCHEDULER``.  On Dask a task whose worker dies is retried ``retries`` times;
``batch`` tasks can be grouped into one Dask task when tasks are short (Dask's per-task
overhead is about 2 ms here: ``benchmarks/bench_campaign.py``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from ..errors import ShapeverifyError
from ..safety import atomic_write_text


class CampaignError(ShapeverifyError):
    """A campaign that cannot run as asked (bad scheduler, unreadable results file)."""


class Runner(Protocol):
    """Runs ``fn`` on every item; yields ``(index, result)`` as results arrive."""

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]: ...

    def describe(self) -> str: ...


class _Ordered:
    """``map``: results in submission order, for callers that want a plain map."""

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        raise NotImplementedError

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        got: dict[int, Any] = {}
        nxt = 0
        for i, r in self.imap(fn, list(items)):
            got[i] = r
            while nxt in got:
                yield got.pop(nxt)
                nxt += 1


class SerialRunner(_Ordered):
    """In-process, one task after the other."""

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        for i, x in enumerate(items):
            yield i, fn(x)

    def describe(self) -> str:
        return "in-process (serial)"


def one_thread() -> None:
    """Workers are the parallelism: one OpenMP thread each (no oversubscription); a worker
    dies with the campaign and leaves Ctrl-C to it."""
    os.environ["OMP_NUM_THREADS"] = "1"
    from ..engine.budget import die_with_parent

    die_with_parent()


@dataclass
class ProcessPoolRunner(_Ordered):
    """A local process pool of ``workers`` processes, started with ``spawn``: the c
    backend uses OpenMP, whose threads do not survive a ``fork``."""

    workers: int = 2

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        import multiprocessing as mp

        from ..interrupts import kill_pool

        ctx = mp.get_context("spawn")
        ex = ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=one_thread)
        futs = {ex.submit(fn, x): i for i, x in enumerate(items)}
        try:
            for f in as_completed(futs):
                yield futs[f], f.result()
        except BaseException:
            kill_pool(ex)  # Ctrl-C (or an error): the workers are killed, not waited for
            raise
        ex.shutdown(wait=True)

    def describe(self) -> str:
        return f"local process pool ({self.workers} workers)"


@dataclass
class _Batch:
    fn: Callable[[Any], Any]

    def __call__(self, chunk: list[Any]) -> list[Any]:
        return [self.fn(x) for x in chunk]


@dataclass
class DaskRunner(_Ordered):
    """A ``dask.distributed`` backend: ``address`` of an existing scheduler
    (``tcp://HOST:PORT``), or ``None`` for a :class:`LocalCluster` of ``workers``
    single-threaded worker processes (with its dashboard on a free port when bokeh is
    installed).  Tasks are retried up to ``retries`` times when a worker dies; ``batch``
    items go into one Dask task."""

    address: str | None = None
    workers: int = 2
    retries: int = 2
    batch: int = 1
    #: seconds to wait for a scheduler given by address
    connect_timeout: float = 10.0
    #: called once with the dashboard address (or a note that there is none)
    on_start: Callable[[str], None] | None = None
    dashboard: str | None = field(default=None, init=False)

    def _client(self) -> tuple[Any, Any]:
        from dask.distributed import Client, LocalCluster

        if self.address is not None:
            try:
                client = Client(self.address, timeout=self.connect_timeout)
            except OSError as exc:
                raise CampaignError(
                    f"cannot reach the Dask scheduler at {self.address}: {exc}; start one "
                    "with `dask scheduler` and workers with `dask worker ADDRESS --nthreads 1`"
                ) from exc
            return client, None
        import importlib.util

        from distributed.security import Security

        # Private by default: the scheduler and workers listen on 127.0.0.1 only and
        # speak TLS with a certificate made for this cluster (Security.temporary), so
        # another user of the machine cannot connect and run code in our workers; the
        # dashboard, when bokeh is there, listens on 127.0.0.1 only.
        dash = "127.0.0.1:0" if importlib.util.find_spec("bokeh") is not None else None
        try:
            security = Security.temporary()
        except ImportError as exc:  # the temporary certificate needs `cryptography`
            raise CampaignError(
                "the private local Dask cluster needs the `cryptography` package "
                "(pip install 'shapeverify[dask]'); or use --scheduler pool"
            ) from exc
        cluster = LocalCluster(
            n_workers=self.workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            protocol="tls://",
            security=security,
            dashboard_address=dash,
        )
        return Client(cluster, security=security), cluster

    def imap(self, fn: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        from dask.distributed import as_completed as dask_completed

        client, cluster = self._client()
        try:
            link = getattr(client, "dashboard_link", None)
            self.dashboard = link if link and (cluster is None or cluster.dashboard_link) else None
            if self.on_start is not None:
                self.on_start(
                    f"Dask dashboard: {self.dashboard}"
                    if self.dashboard
                    else "Dask: no dashboard (install bokeh >= 3.1 for one)"
                )
            client.run(one_thread)
            b = max(1, int(self.batch))
            chunks = [list(range(k, min(k + b, len(items)))) for k in range(0, len(items), b)]
            call = _Batch(fn)
            futs = {
                client.submit(call, [items[i] for i in ch], pure=False, retries=self.retries): ch
                for ch in chunks
            }
            for f in dask_completed(list(futs)):
                yield from zip(futs[f], f.result(), strict=True)
        finally:
            import logging

            # a closing cluster logs the workers' last heartbeats as errors: noise
            log = logging.getLogger("distributed")
            level = log.level
            log.setLevel(logging.CRITICAL)
            try:
                client.close()
                if cluster is not None:
                    cluster.close()
            finally:
                log.setLevel(level)

    def describe(self) -> str:
        where = self.address or f"LocalCluster ({self.workers} single-threaded workers)"
        return f"Dask {where}" + (f", batches of {self.batch}" if self.batch > 1 else "")


def runner_for(
    scheduler: str,
    workers: int,
    batch: int = 1,
    on_start: Callable[[str], None] | None = None,
) -> Runner:
    """``serial``, ``pool`` (local processes), ``local`` (Dask LocalCluster) or a Dask
    scheduler address; ``env`` reads SHAPEVERIFY_SCHEDULER (default ``pool``)."""
    if scheduler == "env":
        scheduler = os.environ.get("SHAPEVERIFY_SCHEDULER", "pool")
    if workers < 1:
        raise CampaignError(f"--workers must be ≥ 1, got {workers}")
    if batch < 1:
        raise CampaignError(f"--batch must be ≥ 1, got {batch}")
    if scheduler == "serial" or (workers <= 1 and scheduler == "pool"):
        return SerialRunner()
    if scheduler == "pool":
        return ProcessPoolRunner(workers)
    if scheduler == "local":
        return DaskRunner(None, workers, batch=batch, on_start=on_start)
    if scheduler.startswith(("tcp://", "tls://", "inproc://", "ws://")):
        return DaskRunner(scheduler, workers, batch=batch, on_start=on_start)
    raise CampaignError(
        f"unknown scheduler {scheduler!r}: use serial, pool, local, env or a Dask address "
        "such as tcp://host:8786"
    )


# --------------------------------------------------------------------------- results


def task_digest(payload: Any) -> str:
    """A digest of a task's payload (its settings: base scenario, seed, ranges, …), stored
    in each row so that ``--resume`` never mixes rows of a different campaign."""
    return hashlib.sha256(
        json.dumps(_canonical(payload), sort_keys=True, default=repr).encode()
    ).hexdigest()[:24]


def _canonical(x: Any) -> Any:
    if hasattr(x, "model_dump"):
        return _canonical(x.model_dump(mode="json"))
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        return _canonical(dataclasses.asdict(x))
    if isinstance(x, dict):
        return {str(k): _canonical(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_canonical(v) for v in x]
    if isinstance(x, float) and x != x:
        return "nan"
    return x


def read_rows(
    path: Path,
    key: str,
    check: Callable[[dict[str, Any]], str | None] | None = None,
) -> dict[Any, dict[str, Any]]:
    """The rows of a results file by key.  A last line without its newline (a write cut
    short by a kill) is dropped and the file truncated (atomically) to its complete lines;
    a bad complete line — not JSON, no key, or refused by ``check`` (which returns what is
    wrong) — is an error naming the line."""
    if not path.exists():
        return {}
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise CampaignError(f"{path}: not a UTF-8 results file; run without --resume") from None
    whole, _, tail = text.rpartition("\n")
    if tail:  # the final write did not finish
        atomic_write_text(path, whole + "\n" if whole else "")
    rows: dict[Any, dict[str, Any]] = {}
    for n, ln in enumerate(whole.split("\n") if whole else []):
        if not ln.strip():
            continue
        try:
            r = json.loads(ln)
        except json.JSONDecodeError as exc:
            raise CampaignError(
                f"{path}:{n + 1}: not a JSON row ({exc}); remove the line or run without "
                "--resume to start over"
            ) from exc
        if not isinstance(r, dict) or key not in r:
            raise CampaignError(f"{path}:{n + 1}: row without {key!r}; is this the right file?")
        problem = check(r) if check is not None else None
        if problem:
            raise CampaignError(
                f"{path}:{n + 1}: malformed row ({problem}); remove the line or run without "
                "--resume to start over"
            )
        rows[_hashable(r[key])] = r
    return rows


def _hashable(k: Any) -> Any:
    return tuple(_hashable(x) for x in k) if isinstance(k, list) else k


def run_tasks(
    fn: Callable[[Any], dict[str, Any]],
    tasks: Sequence[tuple[Any, Any]],
    runner: Runner | None = None,
    *,
    key: str = "key",
    rows_file: Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    check: Callable[[dict[str, Any]], str | None] | None = None,
) -> tuple[dict[Any, dict[str, Any]], int]:
    """Run ``fn(payload)`` for every ``(key, payload)`` of ``tasks``; every row must carry
    its key under ``key``.  Returns the rows by key and how many came from ``rows_file``
    (``resume``); ``progress(done, total)`` is called as rows arrive.

    Each row records the digest of its task's payload (``_task``); resuming refuses a
    row whose digest differs from the current task's (another campaign's row), and rows
    refused by ``check`` (a function returning what is wrong, or ``None``)."""
    runner = runner or SerialRunner()
    keys = [_hashable(k) for k, _ in tasks]
    digest_of = {k: task_digest(p) for k, (_, p) in zip(keys, tasks, strict=True)}
    if len(set(keys)) != len(keys):
        raise CampaignError("campaign tasks need distinct keys")
    done: dict[Any, dict[str, Any]] = {}
    if rows_file is not None:
        from ..safety import safe_mkdir

        safe_mkdir(rows_file.parent)
        if resume:
            for k, r in read_rows(rows_file, key, check).items():
                if k not in digest_of:
                    continue
                if r.get("_task") != digest_of[k]:
                    raise CampaignError(
                        f"{rows_file}: the row for {key} {r[key]!r} was computed with "
                        "different settings (scenario, ranges, horizon, …) than this command; "
                        "resume only the same campaign — run without --resume to start over, "
                        "or give another -o folder"
                    )
                done[k] = r
        elif rows_file.exists():
            rows_file.unlink()
    todo = [(k, p) for (k, p), hk in zip(tasks, keys, strict=True) if hk not in done]
    already = len(tasks) - len(todo)
    if progress:
        progress(already, len(tasks))
    sink = rows_file.open("a") if rows_file is not None else None
    try:
        for n, (i, row) in enumerate(runner.imap(fn, [p for _, p in todo])):
            hk = _hashable(todo[i][0])
            if _hashable(row.get(key)) != hk:
                raise CampaignError(f"task {todo[i][0]!r} returned a row keyed {row.get(key)!r}")
            row = {**row, "_task": digest_of[hk]}
            done[hk] = row
            if sink is not None:
                sink.write(json.dumps(row, default=str) + "\n")
                sink.flush()
            if progress:
                progress(already + n + 1, len(tasks))
    finally:
        if sink is not None:
            sink.close()
    return {k: done[k] for k in keys}, already


# --------------------------------------------------------------------------- progress


class CampaignProgress:
    """A rich progress bar with throughput (tasks/s over the run so far, resumed tasks
    excluded) and an estimate of the time left; use as a context manager and pass
    :meth:`update` as ``progress``."""

    def __init__(self, label: str, console: Any = None) -> None:
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self.prog = Progress(
            TextColumn("{task.description}"),
            BarColumn(),
            MofNCompleteColumn(),
            TextColumn("{task.fields[rate]}"),
            TimeElapsedColumn(),
            TextColumn("left"),
            TimeRemainingColumn(),
            console=console,
            transient=True,
        )
        self.label = label
        self.task: Any = None
        self.t0 = time.perf_counter()
        self.start_done: int | None = None
        self.last = (0, 0)

    def __enter__(self) -> CampaignProgress:
        self.prog.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self.prog.__exit__(*exc)  # type: ignore[arg-type]

    def rate(self) -> float:
        done, _ = self.last
        if self.start_done is None:
            return 0.0
        return (done - self.start_done) / max(time.perf_counter() - self.t0, 1e-9)

    def update(self, done: int, total: int) -> None:
        if self.task is None:
            self.task = self.prog.add_task(self.label, total=total, completed=done, rate="")
            self.start_done, self.t0 = done, time.perf_counter()
        self.last = (done, total)
        self.prog.update(self.task, completed=done, rate=f"{self.rate():.2f}/s")

    def note(self, text: str) -> None:
        self.prog.console.print(text, highlight=False)

    def stage(self, label: str, done: int, total: int) -> None:
        """A second bar for a later stage (e.g. shrinking), created on first use."""
        key = f"_stage_{label}"
        tid = getattr(self, key, None)
        if tid is None:
            tid = self.prog.add_task(label, total=total, completed=done, rate="")
            setattr(self, key, tid)
        self.prog.update(tid, completed=done, total=total)


__all__ = [
    "CampaignError",
    "CampaignProgress",
    "DaskRunner",
    "ProcessPoolRunner",
    "Runner",
    "SerialRunner",
    "one_thread",
    "read_rows",
    "run_tasks",
    "runner_for",
]
