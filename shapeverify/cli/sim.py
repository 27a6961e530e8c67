"""``shapeverify simulate``, ``figures``, ``compare-vehicles``, ``falsify`` and ``replay``."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import ShapeverifyError
from ..safety import atomic_write_text, ensure_out_dir, out_path, terminal_text
from .common import (
    app,
    console,
    fail,
    interrupted,
    progress_line,
)


@app.command("simulate")
def simulate_cmd(
    scenario: str = typer.Argument(..., help="scenario file or shipped name (fig4_8, fig5_3_iv…)"),
    out_dir: Path = typer.Option(Path("runs"), "-o", "--out-dir", help="results folder"),
    t_final: float = typer.Option(None, min=0.0, help="override the scenario's t_final"),
    dt: float = typer.Option(None, min=1e-9, help="override the scenario's step"),
    neighbours: int = typer.Option(8, "--max-neighbors", help="neighbour buffer K"),
    seed: int = typer.Option(None, help="missions: the run's seed (replays a counterexample)"),
    check: bool = typer.Option(
        False, help="missions: Monte-Carlo checks of Algorithm 4; scenarios: the [[check]]s"
    ),
    runs: int = typer.Option(50, min=1, help="missions: seeded repetitions for --check"),
    animate: bool = typer.Option(False, help="also write an animated GIF of the run"),
    scheduler: str = typer.Option(
        "serial", help="missions --check: serial | pool | local (Dask) | tcp://HOST:PORT | env"
    ),
    workers: int = typer.Option(2, min=1, help="missions --check: workers of pool / local"),
    resume: bool = typer.Option(False, help="missions --check: continue an interrupted run"),
    backend: str = typer.Option(
        "auto", help="auto | casadi | c (generated C: Eqs. (4.3), (4.8)); auto picks c where it can"
    ),
    threads: int = typer.Option(
        None, help="c backend: threads (default: the free cores; one below 4000 robots)"
    ),
    strict: bool = typer.Option(
        False, "--strict", help="exit 1 on a safety event (contact, non-finite state)"
    ),
) -> None:
    """Simulate a scenario (Eqs. (4.3), (4.8), (5.3)) or a link-maintenance mission
    (Algorithm 4, Sec. 3.2): JSON results and plots."""
    import json as _json

    from ..links.mission import is_mission
    from ..scenario import load_scenario, resolve_scenario
    from ..sim.simulate import plot_run, simulate

    if is_mission(scenario):
        _simulate_mission(scenario, out_dir, seed, check, runs, scheduler, workers, resume)
        return
    try:
        sc = load_scenario(resolve_scenario(scenario))
        from rich.progress import Progress

        with Progress(console=console, transient=True) as prog:
            task = prog.add_task(f"simulate {sc.meta.name}", total=1.0)
            res = simulate(
                sc, t_final=t_final, dt=dt, K=neighbours, record_every=10, backend=backend,
                progress=lambda f: prog.update(task, completed=f), threads=threads,
            )  # fmt: skip
    except ShapeverifyError as exc:
        fail(exc)
    ensure_out_dir(out_dir)
    pj = out_path(out_dir, f"{sc.meta.name}.json")
    atomic_write_text(pj, _json.dumps(res.to_json(), indent=1) + "\n")
    pp = plot_run(res, sc, out_path(out_dir, f"{sc.meta.name}.png"))
    for w in res.settings.get("warnings", []):
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    if animate:
        from ..sim.simulate import animate_run

        def frame(i: int, n: int) -> None:  # a line every 20 frames: GIF writing is long
            if (i + 1) % 20 == 0 or i + 1 == n:
                progress_line(f"writing the GIF: frame {i + 1}/{n}")

        gif = animate_run(res, sc, out_path(out_dir, f"{sc.meta.name}.gif"), progress=frame)
        typer.echo(f"wrote {gif}", err=True)
    oc = res.outcome()
    typer.echo(
        f"{sc.meta.name}: {res.steps} steps in {res.seconds:.2f} s; {oc.describe()}; "
        f"min d_ij over the run = {oc.min_separation:.4g}"
    )
    for e in res.events:
        typer.echo(f"  {'SAFETY' if e['kind'] != 'switch' else 'switch'}: {e['message']}")
    for k in sc.meta.known:
        typer.echo(f"  known: {terminal_text(k)}")
    violated = False
    if check and sc.check:
        from ..reports.figure_checks import evaluate
        from ..reports.gallery import run_shipped

        for v in evaluate(list(sc.check), res, run_other=run_shipped):
            violated |= v["verdict"] == "violated"
            what = f"{v['kind']}" + (f" ({v['bound']:g})" if v["bound"] is not None else "")
            typer.echo(f"  check {what}: {v['verdict'].upper()} — {v['value']}")
    typer.echo(f"wrote {pj} and {pp}", err=True)
    if strict and (violated or any(e["kind"] != "switch" for e in res.events)):
        raise typer.Exit(code=1)


@app.command("figures")
def figures_cmd(
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir", help="report folder"),
    only: list[str] = typer.Option(None, help="scenarios to draw (default: every figure)"),
    t_scale: float = typer.Option(
        1.0, min=1e-6, max=1.0, help="shorten every horizon by this factor (0, 1]"
    ),
) -> None:
    """The figure gallery: every seed figure's scenario run and drawn, with the figure's
    point as checks and the run's key figures → reports/figures.{json,md,html}."""
    from ..reports.gallery import gallery

    try:
        if not 0 < t_scale <= 1:
            raise ShapeverifyError(f"--t-scale must be in (0, 1], got {t_scale}")
        data = gallery(out_dir, list(only) if only else None, t_scale, progress=progress_line)
    except ShapeverifyError as exc:
        fail(exc)
    for r in data["figures"]:
        checks = ", ".join(f"{c['kind']} {c['verdict']}" for c in r["checks"])
        typer.echo(f"{r['figure']:14s} {r['scenario']:12s} {checks}")
    typer.echo(f"wrote {out_dir / 'figures.json'}, .md, .html", err=True)


@app.command("compare-vehicles")
def compare_vehicles_cmd(
    scenarios: list[str] = typer.Argument(
        None,
        help="scenarios to run side by side (default: fig4_8, its unicycle and "
        "fixed-speed versions)",
    ),
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir"),
) -> None:
    """Point robots against unicycles and fixed-speed vehicles: reports/simulation.{json,md}."""
    from ..reports.vehicles import DEFAULT, compare, write

    try:
        ensure_out_dir(out_dir)
        rep = compare(tuple(scenarios) if scenarios else DEFAULT, out_dir, progress=progress_line)
    except ShapeverifyError as exc:
        fail(exc)
    for r in rep["runs"]:
        typer.echo(
            f"{r['scenario']:22s} {r['vehicle']:11s} {r['outcome']};  "
            f"min d_ij {r['min_separation']:.4g}  path {r['path_length_mean']:.4g}"
        )
    typer.echo(f"wrote {', '.join(str(p) for p in write(rep, out_dir))}", err=True)


def _simulate_mission(
    name: str,
    out_dir: Path,
    seed: int | None,
    check: bool,
    runs: int,
    scheduler: str = "serial",
    workers: int = 2,
    resume: bool = False,
) -> None:
    import json as _json

    from ..campaigns.runner import CampaignProgress, runner_for
    from ..links.checks import check_mission
    from ..links.mission import load_mission, resolve_mission, run_mission
    from ..links.plots import plot_map, plot_timeseries

    try:
        m = load_mission(resolve_mission(name))
        if runs < 1:
            raise ShapeverifyError(f"--runs must be ≥ 1, got {runs}")
        res = run_mission(m, seed)
    except ShapeverifyError as exc:
        fail(exc)
    ensure_out_dir(out_dir)
    stem = m.mission.name if seed is None else f"{m.mission.name}_seed{res.seed}"
    data = res.to_json()
    pt = plot_timeseries(res, out_path(out_dir, f"{stem}.png"))
    pm = plot_map(res, out_path(out_dir, f"{stem}_map.png"))
    typer.echo(f"{m.mission.name} (seed {res.seed}, {m.mission.duration:g} s):")
    for n, r in data["robots"].items():
        q = r["final_quality"]
        typer.echo(
            f"  {n}: final link quality {q:.1f} (minimum {r['minimum']:g}), "
            f"{r['final_distance_to_goal']:.1f} m from its goal, {r['retries']} retries"
            if q is not None
            else f"  {n}: not started"
        )
    if check:
        rows_file = out_path(out_dir, f"rows_{m.mission.name}_checks.jsonl")
        try:
            with CampaignProgress(f"checks {m.mission.name}", console) as prog:
                runner = runner_for(scheduler, workers, on_start=prog.note)
                rep = check_mission(
                    m, runs=runs, seed0=seed, runner=runner, rows_file=rows_file,
                    resume=resume, progress=prog.update,
                )  # fmt: skip
        except ShapeverifyError as exc:
            fail(exc)
        except KeyboardInterrupt:
            interrupted(rows_file, runs, "runs")
        data["checks"] = rep
        typer.echo(
            f"checks on {runs} seeded runs (seeds {rep['seeds'][0]}..{rep['seeds'][1]}, "
            f"{rep['runner']}, {rep['seconds']:.1f} s):"
        )
        for c in rep["checks"]:
            line = f"  {c['verdict']:8s} {c['statement']}: held in {c['held']}/{c['runs']}"
            if c["counterexample"]:
                cx = c["counterexample"]
                replay = f"shapeverify simulate {name} --seed {cx['seed']}"
                line += f"; counterexample {cx} (replay: {replay})"
            typer.echo(line)
    pj = out_path(out_dir, f"{stem}.json")
    atomic_write_text(pj, _json.dumps(data, indent=1, default=str) + "\n")
    typer.echo(f"wrote {pj}, {pt} and {pm}", err=True)


@app.command("falsify")
def falsify_cmd(
    scenario: str = typer.Argument(..., help="scenario file or shipped name (the base setting)"),
    instances: int = typer.Option(100, min=1, help="seeded randomised instances"),
    seed: int = typer.Option(0, help="first seed; instance k uses seed + k"),
    workers: int = typer.Option(2, min=1, help="worker processes (1: serial)"),
    scheduler: str = typer.Option(
        "pool",
        help="serial | pool (local processes) | local (Dask LocalCluster) | tcp://HOST:PORT "
        "(a Dask scheduler) | env (SHAPEVERIFY_SCHEDULER)",
    ),
    resume: bool = typer.Option(False, help="skip the seeds already in the results folder"),
    batch: int = typer.Option(1, min=1, help="Dask: instances per task (for very short instances)"),
    n_min: int = typer.Option(None, min=1, help="smallest team (default: the scenario's count)"),
    n_max: int = typer.Option(None, help="largest team"),
    failed_min: int = typer.Option(None, help="fewest failed robots (default: as scenario)"),
    failed_max: int = typer.Option(None, help="most failed robots"),
    t_final: float = typer.Option(None, min=0.0, help="horizon of every instance"),
    shrink: bool = typer.Option(True, help="shrink counterexamples"),
    shrink_budget: int = typer.Option(
        60, "--shrink-budget", help="runs per property the shrinking may use (a work budget)"
    ),
    strict: bool = typer.Option(
        False, "--strict", help="exit 1 when a safety counterexample is found"
    ),
    out_dir: Path = typer.Option(Path("reports/falsify"), "-o", "--out-dir"),
) -> None:
    """Search seeded random instances for violations of Props. 4.3.1-4.3.5 / 5.3.x."""
    import json as _json
    import tomllib

    from ..campaigns.falsify import Ranges, campaign, runner_for, write_counterexamples
    from ..campaigns.runner import CampaignProgress
    from ..scenario import load_scenario, resolve_scenario

    try:
        if instances < 1:
            raise ShapeverifyError(f"--instances must be ≥ 1, got {instances}")
        if shrink_budget < 1:
            raise ShapeverifyError(f"--shrink-budget must be ≥ 1, got {shrink_budget}")
        if (n_min is None) != (n_max is None) or (n_min is not None and not 2 <= n_min <= n_max):
            raise ShapeverifyError("give both --n-min and --n-max with 2 ≤ n-min ≤ n-max")
        if (failed_min is None) != (failed_max is None) or (
            failed_min is not None and not 0 <= failed_min <= failed_max
        ):
            raise ShapeverifyError("give both --failed-min and --failed-max with 0 ≤ min ≤ max")
        path = resolve_scenario(scenario)
        load_scenario(path)  # validated first: the name becomes file names below
        base = tomllib.loads(path.read_text(encoding="utf-8"))
        ranges = Ranges(
            n=(n_min, n_max) if n_min is not None else None,
            failed=(failed_min, failed_max) if failed_min is not None else None,
            t_final=t_final,
        )
        ensure_out_dir(out_dir)
        rows_file = out_path(out_dir, f"rows_{base['meta']['name']}_seed{seed}.jsonl")
        with CampaignProgress(f"falsify {base['meta']['name']}", console) as prog:
            runner = runner_for(scheduler, workers, batch, on_start=prog.note)
            prog.note(f"running on {runner.describe()}; results stream to {rows_file}")
            rep = campaign(
                base, instances, seed, ranges, runner, shrink,
                progress=prog.update, rows_file=rows_file, resume=resume,
                shrink_budget=shrink_budget,
                shrink_progress=lambda p, r, b: prog.stage(f"shrink {p}", r, b),
            )  # fmt: skip
    except ShapeverifyError as exc:
        fail(exc)
    except KeyboardInterrupt:
        interrupted(rows_file, instances, "instances")
    ensure_out_dir(out_dir)
    write_counterexamples(rep, out_dir)
    pj = out_path(out_dir, f"falsify_{rep['scenario']}.json")
    atomic_write_text(pj, _json.dumps(rep, indent=1, default=str) + "\n")
    typer.echo(
        f"{rep['scenario']}: {rep['ran']} instances run ({rep['skipped']} refused), "
        f"seeds {rep['seeds'][0]}..{rep['seeds'][1]}, {rep['seconds']:.0f} s on "
        f"{rep['runner']}" + (f" ({rep['resumed']} resumed from {rows_file})" if resume else "")
    )
    if rep.get("shrink_interrupted"):
        typer.echo("shrinking interrupted (Ctrl-C): each counterexample is kept as far as it "
                   "was shrunk; the rest are unshrunk", err=True)  # fmt: skip
    for p, n in rep["violations"].items():
        typer.echo(f"  {p:24s} violated in {n}/{rep['ran']}")
    for c in rep["counterexamples"]:
        n_small = len(c.get("shrunk", c["instance"])["robots"]["positions"])
        typer.echo(
            f"  {c['kind']} {c['property']} (seed {c['seed']}, {n_small} robots): {c['replay']}"
        )
    typer.echo(f"wrote {pj}", err=True)
    if strict and any(c["kind"] == "counterexample" for c in rep["counterexamples"]):
        raise typer.Exit(code=1)


@app.command("replay")
def replay_cmd(
    file: str = typer.Argument(
        ..., help="a counterexample JSON of `falsify`, or a shipped one by name"
    ),
) -> None:
    """Re-run a stored counterexample and check it reproduces bit for bit."""
    from ..campaigns.falsify import replay

    try:
        r = replay(file)
    except (ShapeverifyError, OSError, KeyError, ValueError) as exc:
        fail(exc if isinstance(exc, ShapeverifyError) else ShapeverifyError(f"{file}: {exc}"))
    typer.echo(
        f"{r['property']}: {'reproduced' if r['reproduced'] else 'NOT reproduced'}; "
        f"trajectory {'identical' if r['bit_for_bit'] else 'DIFFERS'} "
        f"(sha256 {r['trajectory_sha256'][:16]}…)"
    )
    if r["violation"]:
        typer.echo(f"  {r['violation']['detail']}")
    if not (r["reproduced"] and r["bit_for_bit"]):
        raise typer.Exit(code=1)
