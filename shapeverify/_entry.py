"""The ``shapeverify`` script's entry point: light, so that Ctrl-C is handled from the
first moment (while the command modules are still being imported, too)."""

from __future__ import annotations

import sys


def main() -> None:
    """Install the interrupt handling, then run the command line."""
    from .interrupts import install

    install()
    try:
        from .cli import main as cli_main

        cli_main()
    except KeyboardInterrupt:
        print("interrupted: stopped before any file was written", file=sys.stderr)
        _quiet_exit()
        sys.exit(130)
    except SystemExit:
        _quiet_exit()
        raise
    _quiet_exit()


def _quiet_exit() -> None:
    """The command is done (its files written, its exit code chosen): a Ctrl-C during the
    interpreter's shutdown changes nothing, so it is ignored rather than ending the
    process by the signal."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


__all__ = ["main"]
