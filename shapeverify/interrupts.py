"""Ctrl-C that no library can swallow.

Some solvers catch the interrupt themselves and return as if stopped by a limit (highspy
cancels its solve on ``KeyboardInterrupt``; SCIP turns SIGINT into a "user interrupt"
status), so the command would go on to its next step.  The command line installs
:func:`install`: SIGINT then also sets a flag, and the long loops call :func:`check`
between their steps, which raises ``KeyboardInterrupt`` again if one was swallowed.
"""

from __future__ import annotations

import signal
import sys
import threading
from typing import Any

_PENDING = threading.Event()


def _handler(signum: int, frame: Any) -> None:
    _PENDING.set()
    raise KeyboardInterrupt


def _unraisable(args: Any) -> None:
    """A Ctrl-C that landed in a weakref callback or a ``__del__`` cannot propagate there
    (Python would print "Exception ignored … Traceback"): the flag keeps it, and the next
    :func:`check` raises it."""
    if isinstance(args.exc_value, KeyboardInterrupt):
        _PENDING.set()
        return
    _previous_hook(args)


_previous_hook = sys.unraisablehook


def install() -> None:
    """Route SIGINT through the flag (main thread only; elsewhere a no-op)."""
    if threading.current_thread() is threading.main_thread():
        _PENDING.clear()
        signal.signal(signal.SIGINT, _handler)
        sys.unraisablehook = _unraisable


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a Ctrl-C came and something swallowed it."""
    if _PENDING.is_set():
        raise KeyboardInterrupt


def kill_pool(executor: Any) -> None:
    """Stop a ``ProcessPoolExecutor`` at once: SIGKILL its workers (their own children die
    with them, :func:`shapeverify.engine.budget.die_with_parent`) and drop the queue, so
    Ctrl-C never waits for running work."""
    import os

    for p in list(getattr(executor, "_processes", {}).values()):
        try:
            os.kill(p.pid, signal.SIGKILL)
        except (OSError, AttributeError):
            pass
    executor.shutdown(wait=False, cancel_futures=True)


__all__ = ["check", "install", "kill_pool"]
