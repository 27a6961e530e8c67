"""Run a strategy with a wall-clock budget.

sympy calls cannot be interrupted from another thread, so a budgeted call
runs in a forked child process and is terminated when its time is up; the
result (any picklable object, sympy expressions included) comes back through a
pipe.  Where ``fork`` is unavailable the call runs in-process without a limit
(and the report says so).
"""

from __future__ import annotations

import multiprocessing as mp
import time
import traceback
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any


@dataclass
class Outcome:
    ok: bool
    value: Any = None
    timed_out: bool = False
    error: str = ""
    seconds: float = 0.0


class GuardExpired(Exception):
    """Raised inside :func:`wall_guard` when its seconds are up."""


@contextmanager
def wall_guard(seconds: float | None, what: str) -> Iterator[None]:
    """Raise :class:`GuardExpired` in this (main) thread after ``seconds`` of wall clock:
    the ``--guard`` safety net for work done in-process (building a claim), where no
    forked strategy can be stopped instead.  A no-op without ``seconds``, off the main
    thread, or where SIGALRM does not exist."""
    import signal
    import threading

    if (
        not seconds
        or threading.current_thread() is not threading.main_thread()
        or not hasattr(signal, "setitimer")
    ):
        yield
        return

    def expire(signum: int, frame: Any) -> None:
        raise GuardExpired(f"{what} took longer than the wall-clock guard ({seconds:g} s)")

    old = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


#: the address-space cap of a strategy process, in MiB (``SHAPEVERIFY_MEMORY_MB``): an
#: expression that explodes is that strategy's error, not the machine's swap
MEMORY_MB = 6144


def _cap_memory() -> None:
    import os

    try:
        import resource

        mb = int(os.environ.get("SHAPEVERIFY_MEMORY_MB", MEMORY_MB))
        if mb > 0:
            cap = mb * 1024 * 1024
            _soft, hard = resource.getrlimit(resource.RLIMIT_DATA)
            if hard != resource.RLIM_INFINITY:
                cap = min(cap, hard)
            resource.setrlimit(resource.RLIMIT_DATA, (cap, hard))
    except (ImportError, ValueError, OSError):  # pragma: no cover - not POSIX
        pass


def die_with_parent() -> None:
    """In a forked child: be killed (SIGKILL) when the parent dies, and leave Ctrl-C to
    the parent, which stops its children itself (Linux ``prctl``; elsewhere only the
    second part).  So an interrupted or killed run leaves no strategy process behind."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass


def _child(conn: Any, fn: Callable[..., Any], args: tuple[Any, ...]) -> None:
    die_with_parent()
    _cap_memory()
    try:
        conn.send(("ok", fn(*args)))
    except BaseException as exc:
        conn.send(("err", f"{type(exc).__name__}: {exc}\n{traceback.format_exc(limit=3)}"))
    finally:
        conn.close()


def run_with_budget(fn: Callable[..., Any], args: tuple[Any, ...], seconds: float) -> Outcome:
    """Call ``fn(*args)`` in a child process; give up after ``seconds``."""
    t0 = time.perf_counter()
    try:
        ctx = mp.get_context("fork")
    except ValueError:  # pragma: no cover - platforms without fork
        try:
            return Outcome(True, fn(*args), seconds=time.perf_counter() - t0)
        except Exception as exc:
            return Outcome(
                False, error=f"{type(exc).__name__}: {exc}", seconds=time.perf_counter() - t0
            )
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_child, args=(child, fn, args), daemon=True)
    proc.start()
    child.close()
    try:
        if parent.poll(seconds):
            try:
                tag, payload = parent.recv()
            except EOFError:
                return Outcome(
                    False, error="strategy process died", seconds=time.perf_counter() - t0
                )
            dt = time.perf_counter() - t0
            if tag == "ok":
                return Outcome(True, payload, seconds=dt)
            return Outcome(False, error=str(payload), seconds=dt)
        return Outcome(
            False,
            timed_out=True,
            error=f"timed out after {seconds:g} s",
            seconds=time.perf_counter() - t0,
        )
    finally:
        if proc.is_alive():
            proc.terminate()
            proc.join(1.0)
            if proc.is_alive():  # pragma: no cover
                proc.kill()
        proc.join(0.1)
        parent.close()
