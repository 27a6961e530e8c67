"""``shapeverify shape show`` and ``shapeverify scenario check|as-data|list``."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import ShapeverifyError
from ..safety import ensure_out_dir, out_path, terminal_text
from .common import (
    console,
    fail,
    scenario_app,
    shape_app,
)


@shape_app.command("show")
def shape_show(
    scenario: str = typer.Argument("seed_star", help="scenario file or shipped name"),
    out_dir: Path = typer.Option(
        Path("."), "-o", "--out-dir", help="folder for the image (<scenario name>.png)"
    ),
    quantity: str = typer.Option("auto", help="phi | f | auto (f for Eq. (5.3) scenarios)"),
) -> None:
    """Draw the boundary, the workspace, φ (Eq. 4.2) and the fields of Fig. 4.2."""
    from ..reports.plotting import save_shape_figure
    from ..scenario import load_scenario, resolve_scenario

    try:
        sc = load_scenario(resolve_scenario(scenario))
        ensure_out_dir(out_dir)
        out = out_path(out_dir, f"{sc.meta.name}.png")
        if quantity not in ("auto", "phi", "f"):
            raise ShapeverifyError(f"--quantity must be phi, f or auto, got {quantity!r}")
        q = quantity if quantity != "auto" else ("f" if sc.controller.law == "5.3" else "phi")
        title = sc.meta.name + (f" ({sc.meta.figure})" if sc.meta.figure else "")
        if sc.meta.description:
            title += f": {sc.meta.description}"
        path = save_shape_figure(
            sc.build_boundary(),
            sc.build_workspace(),
            out,
            title=title,
            quantity=q,
            unit=sc.meta.length_unit,
        )
    except ShapeverifyError as exc:
        fail(exc)
    console.print(f"wrote {path}")


@scenario_app.command("check")
def scenario_check(file: Path = typer.Argument(..., help="scenario TOML file")) -> None:
    """Validate a scenario file and summarise it."""
    from ..model.boundaries import check_inside_workspace
    from ..scenario import load_scenario, resolve_scenario

    try:
        sc = load_scenario(resolve_scenario(str(file)))
        b, ws = sc.build_boundary(), sc.build_workspace()
        margin = check_inside_workspace(b, ws)
        pos = sc.initial_positions()
    except ShapeverifyError as exc:
        fail(exc)
    typer.echo(terminal_text(f"{file}: OK — {sc.meta.name} ({sc.meta.figure or 'no figure'})"))
    typer.echo(f"  boundary {b.name}: γ = {b.gamma}")
    typer.echo(f"  workspace R0 = {ws.R0}; ∂S stays {margin:.3g} inside ∂W")
    typer.echo(f"  robots: {sc.robots.count} × radius {sc.robots.radius}, first at {pos[0]}")
    c = sc.controller
    if c.user is not None:
        typer.echo(f"  controller: user law of order {c.user.order}")
        typer.echo(f"    field = {list(c.user.field)}")
        typer.echo(f"    pair  = {list(c.user.pair)} (summed over sensed neighbours)")
        for name, term in c.user.sums.items():
            typer.echo(f"    sum {name} = Σ_j {term}")
        if c.user.has_graph_pair:
            typer.echo(
                f"    graph_pair = {list(c.user.graph_pair)} (summed over graph = {c.graph!r})"
            )
        if c.user.switched is not None:
            sw = c.user.switched
            typer.echo(f"    switched (Fig. 4.13, reach {sw.reach}): field = {list(sw.field)}")
            for name, term in sw.sums.items():
                typer.echo(f"      sum {name} = Σ_j {term}")
        if c.user.params:
            typer.echo(f"    params: {', '.join(f'{k} = {v}' for k, v in c.user.params.items())}")
    else:
        law = f"Eq. ({c.law})" if c.law != "hybrid" else "hybrid (Fig. 4.13)"
        typer.echo(f"  controller: {law}")
    for a in sc.meta.assumed:
        typer.echo(f"  assumed: {terminal_text(a)}")
    for k in sc.meta.known:
        typer.echo(f"  known: {terminal_text(k)}")


@scenario_app.command("as-data")
def scenario_as_data(
    scenario: str = typer.Argument(..., help="scenario file or shipped name"),
    out_dir: Path = typer.Option(
        Path("."), "-o", "--out-dir", help="folder for <scenario name>_as_data.toml"
    ),
) -> None:
    """Write a scenario's built-in law (Eqs. (4.3), (4.8), (5.3), Fig. 4.13) as the
    equivalent user law, to start your own law from the seed's."""
    from ..laws_as_data import as_data_toml
    from ..safety import atomic_write_text
    from ..scenario import load_scenario, resolve_scenario

    try:
        sc = load_scenario(resolve_scenario(scenario))
        if sc.controller.law == "user":
            raise ShapeverifyError(f"{sc.meta.name} already has a user law")
        text = as_data_toml(sc)
        ensure_out_dir(out_dir)
        path = atomic_write_text(out_path(out_dir, f"{sc.meta.name}_as_data.toml"), text)
    except ShapeverifyError as exc:
        fail(exc)
    console.print(f"wrote {path}")


@scenario_app.command("list")
def scenario_list() -> None:
    """List the shipped scenarios and Algorithm 4 missions (what `simulate` accepts)."""
    from ..links.mission import load_mission, resolve_mission, shipped_missions
    from ..scenario import load_scenario, resolve_scenario, shipped_scenarios

    for name in shipped_scenarios():
        sc = load_scenario(resolve_scenario(name))
        what = terminal_text(f"{sc.meta.figure or '':14s} {sc.meta.description or ''}")
        typer.echo(f"{name:22s} {what}")
    for name in shipped_missions():  # `simulate` runs these too (Algorithm 4)
        m = load_mission(resolve_mission(name))
        what = m.mission.description or "Algorithm 4 mission"
        typer.echo(f"{name:20s} {'mission':14s} {what}")
