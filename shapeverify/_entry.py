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
        sys.exit(130)


__all__ = ["main"]
