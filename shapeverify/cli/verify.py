"""``shapeverify prove`` (the seed's ledger) and ``shapeverify check`` (a user's claims)."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import typer

from ..errors import ShapeverifyError
from ..safety import ensure_out_dir
from .common import (
    app,
    console,
    fail,
)


@app.command("prove")
def prove(
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir", help="report folder"),
    only: str = typer.Option(
        "",
        help="run only claims whose id contains this text; the report is written as "
        "verification-only-<text>.* beside the full one, never over it",
    ),
    list_ids: bool = typer.Option(
        False, "--list", help="list the ledger's claim ids (with --only: the matching ones)"
    ),
    guard: float = typer.Option(
        600.0,
        "--guard",
        min=0.001,
        help="wall-clock guard per strategy, seconds (budgets count work)",
    ),
    budget: float = typer.Option(None, hidden=True, help="old name of --guard"),
    jobs: int = typer.Option(
        0, "-j", "--jobs", min=0, max=512, help="parallel claims (0: all cores)"
    ),
    seed: int = typer.Option(20261212, help="seed of the counterexample search"),
    as_json: bool = typer.Option(
        False, "--json", help="print the results as JSON on stdout (and nothing else there)"
    ),
    timings: bool = typer.Option(
        False,
        "--timings",
        help="also print wall times in the reports (they are always in <report>.timings.json; "
        "without this the reports are the same bytes on every run)",
    ),
) -> None:
    """Run the seed's claims ledger and write the verification report."""
    from shapeverify.proofs import ledger

    from ..engine.runner import default_jobs, verify_all
    from ..reports.ledger import write_reports

    ids = ledger.claim_ids()  # no claim built: --list and a pattern that matches nothing
    if list_ids:  # answer at once
        for cid in ids:
            if only in cid:
                typer.echo(cid)
        return
    if only and not any(only in cid for cid in ids):
        from ..errors import did_you_mean

        fail(
            ShapeverifyError(
                f"--only {only!r} matches no claim id of the ledger"
                f"{did_you_mean(only, ids)}; `shapeverify prove --list` lists them"
            )
        )
    try:  # refused before the work, not after it (nothing computed is lost)
        ensure_out_dir(out_dir)
    except ShapeverifyError as exc:
        fail(exc)
    claims = ledger.all_claims()
    if only:
        from ..engine.composed import Composed

        picked = {c.id for c in claims if only in c.id}
        for c in claims:  # a composed statement brings the steps it rests on
            if isinstance(c, Composed) and c.id in picked:
                picked |= set(c.steps)
        claims = [c for c in claims if c.id in picked]
    if not claims:
        fail(ShapeverifyError(f"--only {only!r} matches no claim id of the ledger"))
    nj = jobs if jobs > 0 else default_jobs()
    t0 = time.perf_counter()
    results = verify_all(
        claims,
        budget=budget if budget is not None else guard,
        seed=seed,
        progress=not (as_json or console.quiet),
        jobs=nj,
    )
    paths = write_reports(
        results,
        out_dir,
        title="shapeverify — the seed's claims ledger"
        + (f" (claims whose id contains {only!r})" if only else ""),
        seed=seed,
        elapsed=time.perf_counter() - t0,
        jobs=nj,
        stem=only_stem(only),
        timings=timings,
    )
    counts = {
        v: sum(1 for r in results if r.verdict.value == v) for v in ("PROVED", "REFUTED", "UNKNOWN")
    }
    if as_json:
        import json

        typer.echo(
            json.dumps(
                {"ledger": "seed", "seed": seed, "claims": [r.to_json() for r in results]},
                indent=1,
            )
        )
    typer.echo(
        f"{len(results)} claims: {counts['PROVED']} PROVED, {counts['REFUTED']} REFUTED, "
        f"{counts['UNKNOWN']} UNKNOWN",
        err=as_json,
    )
    for p in paths:
        typer.echo(f"wrote {p}", err=True)


def only_stem(only: str) -> str:
    """The report name of a ``prove`` run: ``verification`` for the whole ledger,
    ``verification-only-<pattern>`` (made a file name) for ``--only``, so a subset never
    replaces the full report."""
    if not only:
        return "verification"
    import re

    slug = re.sub(r"[^A-Za-z0-9_-]+", "_", only).strip("_")[:40] or "x"
    return f"verification-only-{slug}"


@app.command("check")
def check(
    file: Path = typer.Argument(..., help="claims TOML file"),
    out_dir: Path = typer.Option(None, "-o", "--out-dir", help="also write a report here"),
    guard: float = typer.Option(
        600.0,
        "--guard",
        min=0.001,
        help="wall-clock guard per strategy, seconds (budgets count work)",
    ),
    budget: float = typer.Option(None, hidden=True, help="old name of --guard"),
    jobs: int = typer.Option(
        0, "-j", "--jobs", min=0, max=512, help="parallel claims (0: all cores)"
    ),
    seed: int = typer.Option(1, help="seed of the counterexample search"),
    as_json: bool = typer.Option(
        False, "--json", help="print the results as JSON on stdout (and nothing else there)"
    ),
    timings: bool = typer.Option(
        False,
        "--timings",
        help="also print wall times in the reports (they are always in <report>.timings.json; "
        "without this the reports are the same bytes on every run)",
    ),
) -> None:
    """Verify the claims of a user's claim file (format: docs in shapeverify.claimfile)."""
    from ..claimfile import load_claim_file
    from ..engine.runner import default_jobs, verify_all
    from ..reports.ledger import write_reports

    try:
        if out_dir is not None:  # refused before the work, not after it
            ensure_out_dir(out_dir)
        claims, model = load_claim_file(file, guard=budget if budget is not None else guard)
    except ShapeverifyError as exc:
        fail(exc)
    g = budget if budget is not None else guard
    results = verify_all(
        claims,
        budget=g,
        seed=seed,
        progress=not (as_json or console.quiet),
        jobs=jobs if jobs > 0 else default_jobs(),
    )
    if as_json:
        import json

        typer.echo(
            json.dumps(
                {"file": str(file), "seed": seed, "claims": [r.to_json() for r in results]},
                default=str,
            )
        )
    else:
        for r in results:
            typer.echo(f"{r.verdict.value:8s} {r.claim.id}: {_evidence_line(r, g)}")
    if out_dir is not None:
        fig = None
        if model is not None:
            what = f"{model.boundary.name} boundary of {file.name}"
            fig = (model.boundary, model.workspace, f"{what}: φ of Eq. (4.2) and its fields")
        for p in write_reports(
            results, out_dir, title=f"claims of {file.name}", seed=seed, stem="claims",
            generated_by=f"shapeverify check {file.name}", figure=fig, timings=timings,
        ):  # fmt: skip
            typer.echo(f"wrote {p}", err=True)
    if any(r.verdict.value == "REFUTED" for r in results):
        raise typer.Exit(code=1)


def _evidence_line(r: Any, guard: float) -> str:
    """One line a user can act on: the counterexample for REFUTED, the strategy and the
    work for PROVED, what was tried and which budget ran out for UNKNOWN."""
    if r.verdict.value == "REFUTED" and r.counterexample is not None:
        cx = r.counterexample
        # a claim at one point (a Hessian at [x, y]) has no free coordinates: its point is
        # the claim's own, named by its domain
        where = ", ".join(f"{k} = {v}" for k, v in cx.point.items()) or (
            r.claim.domain.description or "the claim's only point"
        )
        fn = (
            f"; with {', '.join(f'{k}: {v}' for k, v in cx.functions.items())}"
            if cx.functions
            else ""
        )
        return f"counterexample at {where}{fn}: value {cx.value}"
    if r.verdict.value == "PROVED" and r.derivation is not None:
        d = r.derivation
        work = next(
            (
                a.detail
                for a in reversed(r.attempts)
                if a.outcome == "proved" and a.strategy == d.strategy and a.detail
            ),
            "",
        )
        return f"{d.strategy}: {d.conclusion}" + (f" ({work})" if work else "")
    tried = "; ".join(f"{a.strategy}: {a.outcome}" for a in r.attempts) or "nothing applies"
    hint = (
        f" — the wall-clock guard ({guard:g} s) stopped a strategy: raise it with --guard"
        if any(a.outcome == "timeout" for a in r.attempts)
        else " — raise max_boxes (and rlimit) in the claim for a finer subdivision and a "
        "longer z3 search"
        if any(a.strategy == "certified-bnb" for a in r.attempts)
        and any("resource limit" in (a.detail or "") for a in r.attempts)
        else " — raise max_boxes in the claim for a finer subdivision"
        if any(a.strategy == "certified-bnb" for a in r.attempts)
        else ""
    )
    return f"not decided ({tried}){hint}"
