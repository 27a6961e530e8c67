"""``shapeverify plan solve|check|compare|sweep`` (Sec. 3.1)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import typer

from ..errors import ShapeverifyError
from ..safety import atomic_write_text, ensure_out_dir, out_path
from .common import (
    console,
    fail,
    interrupted,
    plan_app,
    progress_line,
)


def _load_instance(name: str):
    from shapeverify.planners.catalog import resolve

    return resolve(name)


@plan_app.command("list")
def plan_list() -> None:
    """List the shipped planner instances (every name `plan solve` and `plan compare`
    accept besides files; random roadmaps by the pattern below)."""
    from shapeverify.planners.catalog import entries

    for e in entries():
        typer.echo(f"{e.name:24s} {e.what}")
    typer.echo(
        "{grid|geometric|urban}_n{N}_k{K}_s{SEED}[_p{PAIRS}][_return]  a seeded random "
        "roadmap (plan sweep's names)"
    )


@plan_app.command("solve")
def plan_solve(
    instance: str = typer.Argument(
        ..., help="instance JSON/GraphML, or a shipped name (`shapeverify plan list`)"
    ),
    method: str = typer.Option(
        "exact",
        help="one of: exact, dp, milp, greedy, greedy-weighted, beam, tsp-lkh, tsp-ortools, "
        "tsp-christofides (k = 2), two-phase-lkh, two-phase-ortools, two-phase-christofides, "
        "two-phase-nn2opt (k ≥ 3); see shapeverify.planners.solve.REGISTRY",
    ),
    time_limit: float = typer.Option(
        60.0, min=0.0, help="seconds (wall clock: depends on the machine)"
    ),
    max_states: int = typer.Option(
        None,
        "--max-states",
        help="A* work budget in states (exact, dp): the same plan and bound on any machine; "
        "default 50,000,000",
    ),
    max_memory: float = typer.Option(
        None,
        "--max-memory",
        help="A* store in MiB (exact, dp), counted in states (the same on any machine): "
        "past it the frontier is truncated and the bound stays proven; default 4096",
    ),
    solver: str = typer.Option(
        "bc",
        help="MILP back-end: bc (SCIP branch-and-cut, lazy cuts, PySCIPOpt) | "
        "highs | scip (cvxpy, cuts added in rounds)",
    ),
    out_dir: Path = typer.Option(
        None, "-o", "--out-dir", help="folder: write the plan as plan_<instance>.json there"
    ),
    plot: bool = typer.Option(
        False, "--plot", help="also draw the plan on the roadmap: plan_<instance>.png in -o (or .)"
    ),
    as_json: bool = typer.Option(
        False, "--json", help="print the plan (with its instance) as JSON on stdout"
    ),
    warm_start: Path = typer.Option(
        None,
        "--warm-start",
        help="a plan file (plan solve -o / --json) to start from: re-checked against the "
        "instance, then the incumbent of an exact method when it is cheaper",
    ),
) -> None:
    """Plan an exploration: configurations, per-robot waypoints, cost, bound and status.
    A TSPLIB .tsp or GTSPLIB .gtsp file is solved exactly as a (generalised) TSP
    by SCIP branch-and-cut."""
    import json as _json

    from shapeverify.planners.errors import PlannerError
    from shapeverify.planners.exploration import build
    from shapeverify.planners.solve import plot_plan, solve

    if instance.lower().endswith((".tsp", ".gtsp")):
        _solve_tsplib(instance, time_limit, as_json, out_dir)
        return
    try:
        inst = _load_instance(instance)
        out = None
        if out_dir is not None:
            ensure_out_dir(out_dir)
            out = out_path(out_dir, f"plan_{inst.name}.json")
        g = build(inst)
        warm = _warm_plan(warm_start, inst, g) if warm_start is not None else None
        p = solve(
            g,
            method,
            time_limit=time_limit,
            solver=solver,
            max_states=max_states,
            warm=warm,
            memory_mb=max_memory,
        )
    except PlannerError as exc:
        fail(exc)
    if as_json:
        data = p.to_json(g)
        typer.echo(_json.dumps({"instance": inst.to_json(), "plan": data}, default=str))
        if out is not None:
            atomic_write_text(out, _json.dumps({"instance": inst.to_json(), "plan": data},
                                               indent=1, default=str) + "\n")  # fmt: skip
        return
    typer.echo(
        f"{inst.name}: G_{inst.robots} has {g.size()['configurations']} configurations, "
        f"{len(g.pairs)} pairs"
    )
    typer.echo(p.describe())
    if p.details.get("stop"):
        typer.echo(f"  stopped by the {p.details['stop']}")
    data = p.to_json(g)
    for c in data["configurations"]:
        typer.echo(f"  {c}")
    for r in data["robots"]:
        typer.echo(f"  robot from {r['start']}: {r['waypoints']}")
    if out is not None:
        atomic_write_text(
            out,
            _json.dumps({"instance": inst.to_json(), "plan": data}, indent=1, default=str) + "\n",
        )
        typer.echo(f"wrote {out}", err=True)
    if plot:
        folder = out_dir if out_dir is not None else Path(".")
        ensure_out_dir(folder)
        typer.echo(f"wrote {plot_plan(g, p, out_path(folder, f'plan_{inst.name}.png'))}", err=True)


def _warm_plan(path: Path, inst: Any, g: Any) -> Any:
    """A plan file read back for ``--warm-start``: parsed as JSON (size-bounded), re-checked
    independently against the instance (``plan check``), then mapped onto G_k."""
    import json as _json

    from shapeverify.planners.check import check_plan
    from shapeverify.planners.errors import PlannerError
    from shapeverify.planners.plan import plan_from_json

    try:
        if path.stat().st_size > 50_000_000:
            raise PlannerError(f"{path}: a plan file over 50 MB is refused")
        data = _json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise PlannerError(f"--warm-start {path}: not a readable plan JSON ({exc})") from None
    if not isinstance(data, dict):
        raise PlannerError(f"--warm-start {path}: not a plan object")
    try:
        verdict = check_plan(data.get("plan", data), inst)
        if not verdict["ok"]:
            raise PlannerError(f"fails plan check on this instance: {verdict['problems'][0]}")
        return plan_from_json(g, data)
    except PlannerError as exc:
        raise PlannerError(f"--warm-start {path}: {exc}") from None


def _solve_tsplib(path: str, time_limit: float, as_json: bool, out_dir: Path | None) -> None:
    """``plan solve FILE.tsp|.gtsp``: the exact (generalised) TSP by branch-and-cut."""
    import json as _json

    from shapeverify.planners import tsplib
    from shapeverify.planners.branch_cut import covering_tour_bc
    from shapeverify.planners.errors import PlannerError

    try:
        try:
            t = tsplib.read(path)
        except (OSError, UnicodeDecodeError, ValueError, KeyError, IndexError) as exc:
            raise PlannerError(f"{path}: not a readable TSPLIB/GTSPLIB file ({exc})") from None
        C = t.matrix()
        clusters = t.clusters or [[i] for i in range(C.shape[0])]
        r = covering_tour_bc(C, clusters, partition=bool(t.clusters), time_limit=time_limit)
    except PlannerError as exc:
        fail(exc)
    data = {
        "instance": {"file": str(path), "name": t.name, "dimension": int(C.shape[0]),
                     "sets": len(t.clusters) if t.clusters else None},
        "tour": {"status": r.status, "cost": r.cost, "lower_bound": r.lower_bound,
                 "order_1_based": [int(i) + 1 for i in r.order]},
    }  # fmt: skip
    if out_dir is not None:
        from shapeverify.planners.instance import safe_stem

        ensure_out_dir(out_dir)
        out = out_path(out_dir, f"plan_{safe_stem(path)}.json")
        atomic_write_text(out, _json.dumps(data, indent=1, default=str) + "\n")
    if as_json:
        typer.echo(_json.dumps(data, default=str))
        return
    status = "proven optimal" if r.status == "optimal" else f"{r.status}, bound {r.lower_bound}"
    typer.echo(f"{t.name}: tour of {len(r.order)} nodes, cost {r.cost:.6g} ({status})")


@plan_app.command("check")
def plan_check(
    plan_file: Path = typer.Argument(..., help="a plan JSON written by `plan solve -o`"),
    instance: str = typer.Argument(
        None, help="the instance to check against (default: the one stored in the plan file)"
    ),
) -> None:
    """Re-verify a plan independently: coverage, moves, cost from the instance, return rule."""
    import json as _json

    from shapeverify.planners.check import check_plan
    from shapeverify.planners.errors import PlannerError
    from shapeverify.planners.instance import from_dict

    try:
        try:
            data = _json.loads(plan_file.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, _json.JSONDecodeError) as exc:
            raise PlannerError(f"{plan_file}: not a readable plan file ({exc})") from None
        if not isinstance(data, dict) or "plan" not in data:
            raise PlannerError(f"{plan_file}: no 'plan' object (write one with plan solve -o)")
        inst = (
            _load_instance(instance)
            if instance
            else from_dict(data.get("instance"), f"{plan_file} (instance)")
        )
        rep = check_plan(data["plan"], inst)
    except PlannerError as exc:
        fail(exc)
    if rep["ok"]:
        typer.echo(
            f"OK: {rep['pairs']} pairs covered in {rep['steps']} steps; cost {rep['cost']:.9g} "
            "recomputed from the instance equals the reported cost"
        )
        return
    for pr in rep["problems"]:
        typer.echo(f"FAIL: {pr}")
    raise typer.Exit(code=1)


@plan_app.command("compare")
def plan_compare(
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir"),
    time_limit: float = typer.Option(30.0, min=0.0, help="seconds per method and instance"),
    quick: bool = typer.Option(False, help="small set of instances and methods (for tests)"),
    instance: list[str] = typer.Option(None, help="instances to compare (default: shipped)"),
) -> None:
    """Exact versus greedy and TSP heuristics → reports/planners.{json,md,html}."""
    from shapeverify.planners import instances as shipped
    from shapeverify.planners.compare import compare
    from shapeverify.planners.errors import PlannerError

    try:
        if instance:
            insts = [_load_instance(n) for n in instance]
        elif quick:
            insts = [shipped.seed_small(2), shipped.seed_small(3), shipped.mout(12)]
        else:
            insts = [
                shipped.seed_small(2),
                shipped.seed_small(3),
                shipped.mout(12),
                shipped.mout(16),
                shipped.mout(16, return_to_start=True),
                shipped.random_instance("grid", 12, 2, pairs=10, seed=3),
                shipped.random_instance("urban", 14, 3, pairs=12, seed=4),
                shipped.random_instance("geometric", 14, 3, pairs=12, seed=5),
            ]
        data = compare(insts, out_dir, time_limit=time_limit, quick=quick, progress=progress_line)
    except PlannerError as exc:
        fail(exc)
    for line in data["discussion"]:
        typer.echo(line)
    typer.echo(f"wrote {out_dir / 'planners.json'}, .md, .html", err=True)


@plan_app.command("sweep")
def plan_sweep(
    families: str = typer.Option("grid,geometric,urban", help="roadmap families, comma-separated"),
    sizes: str = typer.Option("12,14", help="roadmap sizes n, comma-separated"),
    k: int = typer.Option(3, min=2, max=5, help="robots"),
    count: int = typer.Option(10, min=1, help="seeded roadmaps per family and size"),
    seed: int = typer.Option(0, help="first seed"),
    pairs: int = typer.Option(None, help="|L1| (default: n)"),
    time_limit: float = typer.Option(10.0, min=0.0, help="seconds per method and roadmap"),
    full: bool = typer.Option(False, help="all heuristics (default: the quick set)"),
    scheduler: str = typer.Option("pool", help="serial | pool | local (Dask) | tcp://… | env"),
    workers: int = typer.Option(2, min=1, help="workers of pool / local"),
    resume: bool = typer.Option(False, help="continue an interrupted sweep"),
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir"),
) -> None:
    """Exact versus heuristics over many seeded random roadmaps → reports/planner_sweep.*"""
    from shapeverify.planners.errors import PlannerError
    from shapeverify.planners.sweep import sweep, write

    from ..campaigns.runner import CampaignProgress, runner_for

    rows_file = out_dir / "rows_planner_sweep.jsonl"
    try:
        ensure_out_dir(out_dir)
        fams = [f.strip() for f in families.split(",") if f.strip()]
        try:
            ns = [int(x) for x in sizes.split(",") if x.strip()]
        except ValueError:
            raise PlannerError(
                f"--sizes must be integers separated by commas, got {sizes!r}"
            ) from None
        with CampaignProgress("plan sweep", console) as prog:
            runner = runner_for(scheduler, workers, on_start=prog.note)
            rep = sweep(
                fams, ns, k, count, seed, pairs, time_limit, not full, runner,
                rows_file=rows_file, resume=resume, progress=prog.update,
            )  # fmt: skip
    except (PlannerError, ShapeverifyError) as exc:
        fail(exc)
    except KeyboardInterrupt:
        interrupted(rows_file, len(fams) * len(ns) * count, "roadmaps")
    for e in rep["summary"]:
        gaps = ", ".join(
            f"{m} {100 * v['median_gap']:.1f} %"
            for m, v in sorted(e.items())
            if isinstance(v, dict)
        )
        typer.echo(
            f"{e['family']:9s} n = {e['n']:3d}: proven {e['exact_proven']}/{e['roadmaps']}; "
            f"median gaps: {gaps or '—'}"
        )
    typer.echo(
        f"wrote {', '.join(str(p) for p in write(rep, out_dir))} ({rep['runner']})", err=True
    )
