"""The ``shapeverify`` application, its sub-commands' apps, logging and the error exit
(shared by every command module of :mod:`shapeverify.cli`)."""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from ..errors import ShapeverifyError

# rich_markup_mode=None: help texts render as written (no markup eaten, as '[[check]]'
# was), in click's plain layout with readable metavars (INTEGER, PATH)
app = typer.Typer(
    add_completion=True,
    no_args_is_help=True,
    rich_markup_mode=None,
    help="Verify, simulate and ship decentralized multi-robot controllers.",
)
shape_app = typer.Typer(
    no_args_is_help=True, rich_markup_mode=None, help="Boundaries and shape navigation functions."
)
scenario_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Scenario files.")
app.add_typer(shape_app, name="shape")
app.add_typer(scenario_app, name="scenario")
plan_app = typer.Typer(
    no_args_is_help=True, rich_markup_mode=None, help="Radio-map exploration planners (Sec. 3.1)."
)
app.add_typer(plan_app, name="plan")

# soft_wrap: one-line errors stay one line whatever the terminal (or file) width
console = Console(stderr=True, soft_wrap=True)


def _version(value: bool) -> None:
    if value:
        from .._version import __version__

        typer.echo(f"shapeverify {__version__}")
        raise typer.Exit()


_LOG_HANDLER: logging.Handler | None = None


def configure_logging(verbose: int, quiet: bool) -> None:
    """Diagnostics on stderr through :mod:`logging` (loggers ``shapeverify.*`` and
    ``planners.*``): warnings by default, ``-v`` info, ``-vv`` debug, ``-q`` errors only
    (and no progress bars); results stay on stdout."""
    global _LOG_HANDLER
    level = logging.ERROR if quiet else (logging.DEBUG if verbose > 1 else
                                         logging.INFO if verbose else logging.WARNING)  # fmt: skip
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("%(levelname)s %(name)s: %(message)s"))
    for name in ("shapeverify", "planners"):
        lg = logging.getLogger(name)
        if _LOG_HANDLER is not None:
            lg.removeHandler(_LOG_HANDLER)
        lg.addHandler(handler)
        lg.setLevel(level)
    _LOG_HANDLER = handler
    console.quiet = quiet


@app.callback()
def _root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="print the version and exit"
    ),
    verbose: int = typer.Option(
        0, "-v", "--verbose", count=True, help="more diagnostics on stderr (-vv: debug)"
    ),
    quiet: bool = typer.Option(
        False, "-q", "--quiet", help="errors only on stderr, no progress bars"
    ),
) -> None:
    """Verify, simulate and ship decentralized multi-robot controllers."""
    configure_logging(verbose, quiet)


def progress_line(text: str) -> None:
    """One progress line on stderr (silenced by -q): what a long command is doing now."""
    if not console.quiet:
        console.print(text, markup=False, highlight=False)


def interrupted(rows_file: Path, total: int, what: str) -> NoReturn:
    """Ctrl-C during a campaign: say what is kept and how to go on; exit 130."""
    n = (
        sum(1 for ln in rows_file.read_text().splitlines() if ln.strip())
        if rows_file.exists()
        else 0
    )
    console.print(
        f"[yellow]interrupted:[/] {n} of {total} {what} are in {rows_file}; "
        "run the same command with --resume to finish the rest"
    )
    raise typer.Exit(code=130) from None


def fail(exc: Exception) -> NoReturn:
    """One line (or the error's own lines) on stderr, no traceback; exit code 2.  The
    message is printed literally (a '[boundary]' in it is not Rich markup), also under -q."""
    console.quiet = False
    console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
    raise typer.Exit(code=2)


def guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Any refused input that reaches a command unhandled becomes one clear line on stderr
    and exit code 2 (never a traceback); other exceptions are left alone (they are bugs)."""
    import functools

    from shapeverify.planners.errors import PlannerError

    @functools.wraps(fn)
    def run(*args: Any, **kwargs: Any) -> Any:
        from ..interrupts import install

        install()
        try:
            return fn(*args, **kwargs)
        except (ShapeverifyError, PlannerError) as exc:
            fail(exc)
        except KeyboardInterrupt:
            # every file is written atomically, so an interrupt leaves the old ones whole
            console.quiet = False
            console.print(
                "[yellow]interrupted:[/] stopped; no file was left half-written (the "
                "files of a previous run are as they were)",
                highlight=False,
            )
            raise typer.Exit(code=130) from None

    return run


#: the global flags, accepted before or after the subcommand (``shapeverify check -q F``)
GLOBAL_FLAGS = frozenset({"-q", "--quiet", "-v", "-vv", "-vvv", "--verbose"})


def hoist_global_flags(argv: list[str]) -> list[str]:
    """``argv`` with the global flags moved in front of the subcommand (up to ``--``), as
    pytest and ruff accept ``-q`` anywhere."""
    flags: list[str] = []
    rest: list[str] = []
    for i, a in enumerate(argv):
        if a == "--":
            rest += argv[i:]
            break
        (flags if a in GLOBAL_FLAGS else rest).append(a)
    return flags + rest


def main() -> None:
    """Entry point of the ``shapeverify`` script."""
    from ..interrupts import install

    install()
    try:
        app(args=hoist_global_flags(sys.argv[1:]), prog_name="shapeverify")
    except ShapeverifyError as exc:  # a refused input anywhere: one clear line, exit 2
        console.quiet = False  # even under -q
        console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
        sys.exit(2)


if __name__ == "__main__":  # pragma: no cover
    main()
