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
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass
class Outcome:
    ok: bool
    value: Any = None
    timed_out: bool = False
    error: str = ""
    seconds: float = 0.0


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
