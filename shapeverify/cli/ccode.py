"""``shapeverify codegen``: the C99 controller of a scenario, checked on host, M4F, QEMU."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import typer

from ..errors import ShapeverifyError
from ..safety import atomic_write_text, out_path
from .common import (
    app,
    console,
    fail,
)


@app.command("codegen")
def codegen_cmd(
    scenario: str = typer.Argument(..., help="scenario file or shipped name"),
    out: Path = typer.Option(..., "-o", "--out-dir", "--out", help="output folder"),
    precision: str = typer.Option("", help="float | double (default: float for cortex-m4f)"),
    max_neighbors: int = typer.Option(
        8, "--max-neighbors", min=1, max=4096, help="neighbour buffer size K"
    ),
    with_step: str = typer.Option("", "--with-step", help="euler | rk4: also emit one step"),
    target: str = typer.Option("host", help="host | cortex-m4f"),
    check: bool = typer.Option(
        True, help="build and compare with the golden vectors (host; arm + QEMU for float)"
    ),
    seed: int = typer.Option(20261212, help="seed of the golden vectors"),
) -> None:
    """Generate the C controller of a scenario (Eqs. (4.3), (4.8), (5.3), Fig. 4.13 or a
    user law)."""
    import json

    from ..codegen.backends.c import toolchain as tc
    from ..codegen.emit import generate
    from ..scenario import load_scenario, resolve_scenario

    try:
        sc = load_scenario(resolve_scenario(scenario))
        prec = precision or ("float" if target == "cortex-m4f" else "double")
        g = generate(
            sc,
            out,
            precision=prec,
            K=max_neighbors,
            step=with_step or None,
            target=target,
            seed=seed,
        )
        console.print(
            f"wrote {len(g.files)} files to {out} ({g.name}.h/.c, law {g.kernelset.law}, "
            f"{prec}, K = {max_neighbors}; math: {', '.join(g.math) or 'none'})"
        )
        if not check:
            return
        report: dict[str, object] = {}
        ok = True
        runs: list[tuple[str, Callable[[Any], dict[str, Any]]]] = [("host", tc.host_roundtrip)]
        if prec == "float":
            runs += [("qemu mps2-an386", tc.qemu_roundtrip)]
        for label, fn in runs:
            try:
                r = fn(g)
            except tc.ToolMissing as exc:
                console.print(f"[yellow]skipped {label}:[/] {exc}")
                continue
            report[label] = r
            ok &= bool(r["ok"])
            console.print(
                f"{label}: {'[green]ok[/]' if r['ok'] else '[red]MISMATCH[/]'} — "
                f"{r['compared']}/{r['cases']} cases compared, worst error {r['worst']:.3g} "
                f"(tolerance {r['tolerance']:g})"
                + (
                    f"; {r['sensitive']} where the law amplifies rounding, within 10 × their "
                    f"sensitivity (worst {r['worst_sensitive']:.3g})"
                    if r.get("sensitive")
                    else ""
                )
                + (
                    f"; {len(r['ill_conditioned'])} ill-conditioned, not compared"
                    if prec == "float"
                    else ""
                )
            )
            for f in r["failures"][:5]:
                console.print(f"  {f}")
        if g.unicycle:
            r = tc.unicycle_roundtrip(g)
            report["unicycle wrapper"] = r
            ok &= bool(r["ok"])
            console.print(
                f"unicycle wrapper: {'[green]ok[/]' if r['ok'] else '[red]MISMATCH[/]'} — "
                f"{r['cases']} cases, worst error {r['worst_ratio_to_tolerance']:.3g} × tolerance"
            )
        if prec == "float":
            try:
                fp = tc.footprint(g)
                report["cortex-m4f footprint"] = fp
                console.print(
                    f"cortex-m4f: flash {fp['flash']} B, RAM {fp['ram']} B, stack {fp['stack']} B "
                    f"({' > '.join(fp['stack_chain'])}); double-precision calls: "
                    f"{', '.join(fp['double_calls']) or 'none'}"
                )
            except tc.ToolMissing as exc:
                console.print(f"[yellow]skipped footprint:[/] {exc}")
        atomic_write_text(out_path(out, "check.json"), json.dumps(report, indent=1, default=str))
        if not ok:
            raise typer.Exit(code=1)
    except ShapeverifyError as exc:
        fail(exc)
