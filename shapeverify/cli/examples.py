"""``shapeverify examples DIR``: copy the example files that ship with the package."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import ShapeverifyError
from ..safety import atomic_copy, ensure_out_dir, out_path
from .common import app, console, fail


@app.command("examples")
def examples(
    out_dir: Path = typer.Argument(..., help="folder to copy the examples into (created)"),
    force: bool = typer.Option(False, help="overwrite files of the same name that differ"),
) -> None:
    """Copy the shipped example files (claim files, user-law scenarios, a planner
    instance, the API tour) into OUT_DIR, to run and edit: the README's and the docs'
    commands use them from there."""
    from ..planners.catalog import examples_dir

    src = sorted(
        p for p in examples_dir().iterdir() if p.is_file() and p.suffix in (".toml", ".json", ".py")
    )
    src = [p for p in src if p.name != "__init__.py"]
    try:
        ensure_out_dir(out_dir, "examples DIR")
        clash = [
            p.name
            for p in src
            if (out_dir / p.name).exists() and (out_dir / p.name).read_bytes() != p.read_bytes()
        ]
        if clash and not force:
            raise ShapeverifyError(
                f"{out_dir} already has {', '.join(clash)} with other contents; keep your "
                "edits by choosing another folder, or pass --force to overwrite them"
            )
        for p in src:
            atomic_copy(p, out_path(out_dir, p.name))
    except (ShapeverifyError, OSError) as exc:
        fail(exc if isinstance(exc, ShapeverifyError) else ShapeverifyError(str(exc)))
    console.print(f"wrote {len(src)} example files to {out_dir}", highlight=False)
    for p in src:
        typer.echo(p.name)
