"""The ``shapeverify`` command line (typer).

Commands
--------
``shapeverify shape show SCENARIO_OR_NAME -o out.png``
    Draw ∂S, ∂W, φ and the fields of Fig. 4.2.
``shapeverify scenario check FILE``
    Validate a scenario file.
``shapeverify scenario list``
    List the shipped scenarios.
``shapeverify prove``
    Run the seed's claims ledger and write ``reports/verification.{json,md,html}``.
``shapeverify check CLAIMS.toml``
    Verify a user's claims.
"""

from __future__ import annotations

import sys
from pathlib import Path

import typer
from rich.console import Console

from .errors import ShapeverifyError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Verify, simulate and ship decentralized multi-robot controllers.",
)
shape_app = typer.Typer(no_args_is_help=True, help="Boundaries and shape navigation functions.")
scenario_app = typer.Typer(no_args_is_help=True, help="Scenario files.")
app.add_typer(shape_app, name="shape")
app.add_typer(scenario_app, name="scenario")

console = Console(stderr=True)


def _fail(exc: Exception) -> None:
    console.print(f"[bold red]error:[/] {exc}", highlight=False)
    raise typer.Exit(code=2)


@shape_app.command("show")
def shape_show(
    scenario: str = typer.Argument("seed_star", help="scenario file or shipped name"),
    out: Path = typer.Option(Path("shape.png"), "-o", "--out", help="output image"),
    quantity: str = typer.Option("auto", help="phi | f | auto (f for Eq. (5.3) scenarios)"),
) -> None:
    """Draw the boundary, the workspace, φ (Eq. 4.2) and the fields of Fig. 4.2."""
    from .plotting import save_shape_figure
    from .scenario import load_scenario, resolve_scenario

    try:
        sc = load_scenario(resolve_scenario(scenario))
        if quantity not in ("auto", "phi", "f"):
            raise ShapeverifyError(f"--quantity must be phi, f or auto, got {quantity!r}")
        q = quantity if quantity != "auto" else ("f" if sc.controller.law == "5.3" else "phi")
        title = f"{sc.meta.name}: {sc.meta.description or ''}"
        path = save_shape_figure(
            sc.build_boundary(), sc.build_workspace(), out, title=title, quantity=q
        )
    except ShapeverifyError as exc:
        _fail(exc)
    console.print(f"wrote {path}")


@scenario_app.command("check")
def scenario_check(file: Path = typer.Argument(..., help="scenario TOML file")) -> None:
    """Validate a scenario file and summarise it."""
    from .boundaries import check_inside_workspace
    from .scenario import load_scenario, resolve_scenario

    try:
        sc = load_scenario(resolve_scenario(str(file)))
        b, ws = sc.build_boundary(), sc.build_workspace()
        margin = check_inside_workspace(b, ws)
        pos = sc.initial_positions()
    except ShapeverifyError as exc:
        _fail(exc)
    typer.echo(f"{file}: OK — {sc.meta.name} ({sc.meta.figure or 'no figure'})")
    typer.echo(f"  boundary {b.name}: γ = {b.gamma}")
    typer.echo(f"  workspace R0 = {ws.R0}; ∂S stays {margin:.3g} inside ∂W")
    typer.echo(f"  robots: {sc.robots.count} × radius {sc.robots.radius}, first at {pos[0]}")
    typer.echo(
        f"  controller: Eq. ({sc.controller.law})"
        if sc.controller.law != "hybrid"
        else "  controller: hybrid (Fig. 4.13)"
    )
    for a in sc.meta.assumed:
        typer.echo(f"  assumed: {a}")


@scenario_app.command("list")
def scenario_list() -> None:
    """List the shipped example scenarios."""
    from .scenario import load_scenario, resolve_scenario, shipped_scenarios

    for name in shipped_scenarios():
        sc = load_scenario(resolve_scenario(name))
        typer.echo(f"{name:12s} {sc.meta.figure or '':14s} {sc.meta.description or ''}")


@app.command("prove")
def prove(
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir", help="report folder"),
    only: str = typer.Option("", help="run only claims whose id contains this text"),
    budget: float = typer.Option(8.0, help="seconds per strategy"),
    seed: int = typer.Option(20261212, help="seed of the counterexample search"),
) -> None:
    """Run the seed's claims ledger and write the verification report."""
    from proofs import ledger

    from .engine.runner import verify_all
    from .report import write_reports

    claims = ledger.all_claims()
    if only:
        claims = [c for c in claims if only in c.id]
    results = verify_all(claims, budget=budget, seed=seed, progress=True)
    paths = write_reports(
        results, out_dir, title="shapeverify — the seed's claims ledger", seed=seed
    )
    counts = {
        v: sum(1 for r in results if r.verdict.value == v) for v in ("PROVED", "REFUTED", "UNKNOWN")
    }
    typer.echo(
        f"{len(results)} claims: {counts['PROVED']} PROVED, {counts['REFUTED']} REFUTED, "
        f"{counts['UNKNOWN']} UNKNOWN"
    )
    for p in paths:
        typer.echo(f"wrote {p}")


@app.command("check")
def check(
    file: Path = typer.Argument(..., help="claims TOML file"),
    out_dir: Path = typer.Option(None, "-o", "--out-dir", help="also write a report here"),
    budget: float = typer.Option(8.0, help="seconds per strategy"),
    seed: int = typer.Option(1, help="seed of the counterexample search"),
) -> None:
    """Verify the claims of a user's claim file (format: docs in shapeverify.claimfile)."""
    from .claimfile import load_claims
    from .engine.runner import verify_all
    from .report import write_reports

    try:
        claims = load_claims(file)
    except ShapeverifyError as exc:
        _fail(exc)
    results = verify_all(claims, budget=budget, seed=seed, progress=True)
    for r in results:
        typer.echo(f"{r.verdict.value:8s} {r.claim.id}: {r.summary}")
    if out_dir is not None:
        for p in write_reports(
            results, out_dir, title=f"claims of {file}", seed=seed, stem="claims"
        ):
            typer.echo(f"wrote {p}")
    if any(r.verdict.value == "REFUTED" for r in results):
        raise typer.Exit(code=1)


def main() -> None:
    """Entry point of the ``shapeverify`` script."""
    try:
        app()
    except ShapeverifyError as exc:  # pragma: no cover - safety net
        console.print(f"[bold red]error:[/] {exc}")
        sys.exit(2)


if __name__ == "__main__":  # pragma: no cover
    main()
