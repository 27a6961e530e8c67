"""The ``shapeverify`` command line (typer).

Commands
--------
``shapeverify shape show SCENARIO_OR_NAME -o FOLDER``
    Draw ∂S, ∂W, φ and the fields of Fig. 4.2.
``shapeverify scenario check FILE`` / ``shapeverify scenario list``
    Validate a scenario file (the seed's laws or a user law); list the shipped ones.
``shapeverify simulate SCENARIO_OR_MISSION -o DIR``
    Run a team (Eqs. (4.3), (4.8), (5.3), Fig. 4.13, a user law) or an Algorithm 4 mission.
``shapeverify figures``
    The seed's figures as scenarios, with their captions' checks → ``reports/figures.*``.
``shapeverify compare-vehicles SCENARIO``
    Point robots against unicycles and fixed-speed vehicles (Sec. 2.1.2).
``shapeverify falsify SCENARIO`` / ``shapeverify replay FILE``
    Seeded randomised campaigns against Props. 4.3.1–4.3.5 / 5.3.x; replay a counterexample.
``shapeverify prove``
    Run the seed's claims ledger and write ``reports/verification.{json,md,html}``.
``shapeverify check CLAIMS.toml``
    Verify a user's claims.
``shapeverify codegen SCENARIO -o DIR``
    Emit the C99 library of one robot's controller, and check it (host, Cortex-M4F, QEMU).
``shapeverify plan solve|check|compare|sweep``
    Radio-map exploration (Sec. 3.1): exact plans, independent plan checks, comparisons.

Shell completion: ``shapeverify --install-completion`` (bash, zsh, fish, PowerShell).

Size: one typer application: every command's options and help text side by side, so that the
options that mean one thing everywhere (-o, --seed, --time-limit, --json, --strict) stay
visibly identical; the commands only parse, call the library and print. A split into one
module per command group is planned (issue #19).
"""

from __future__ import annotations

import logging
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NoReturn

import typer
from rich.console import Console
from rich.markup import escape

from .errors import ShapeverifyError
from .safety import atomic_write_text, ensure_out_dir, out_path

app = typer.Typer(
    add_completion=True,
    no_args_is_help=True,
    help="Verify, simulate and ship decentralized multi-robot controllers.",
)
shape_app = typer.Typer(no_args_is_help=True, help="Boundaries and shape navigation functions.")
scenario_app = typer.Typer(no_args_is_help=True, help="Scenario files.")
app.add_typer(shape_app, name="shape")
app.add_typer(scenario_app, name="scenario")
plan_app = typer.Typer(no_args_is_help=True, help="Radio-map exploration planners (Sec. 3.1).")
app.add_typer(plan_app, name="plan")

console = Console(stderr=True)


def _version(value: bool) -> None:
    if value:
        from . import __version__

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


def _interrupted(rows_file: Path, total: int, what: str) -> NoReturn:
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


def _fail(exc: Exception) -> NoReturn:
    """One line (or the error's own lines) on stderr, no traceback; exit code 2.  The
    message is printed literally (a '[boundary]' in it is not Rich markup), also under -q."""
    console.quiet = False
    console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
    raise typer.Exit(code=2)


@shape_app.command("show")
def shape_show(
    scenario: str = typer.Argument("seed_star", help="scenario file or shipped name"),
    out_dir: Path = typer.Option(
        Path("."), "-o", "--out-dir", help="folder for the image (<scenario name>.png)"
    ),
    quantity: str = typer.Option("auto", help="phi | f | auto (f for Eq. (5.3) scenarios)"),
) -> None:
    """Draw the boundary, the workspace, φ (Eq. 4.2) and the fields of Fig. 4.2."""
    from .plotting import save_shape_figure
    from .scenario import load_scenario, resolve_scenario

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
    c = sc.controller
    if c.user is not None:
        typer.echo(f"  controller: user law of order {c.user.order}")
        typer.echo(f"    field = {list(c.user.field)}")
        typer.echo(f"    pair  = {list(c.user.pair)} (summed over sensed neighbours)")
        if c.user.params:
            typer.echo(f"    params: {', '.join(f'{k} = {v}' for k, v in c.user.params.items())}")
    else:
        law = f"Eq. ({c.law})" if c.law != "hybrid" else "hybrid (Fig. 4.13)"
        typer.echo(f"  controller: {law}")
    for a in sc.meta.assumed:
        typer.echo(f"  assumed: {a}")
    for k in sc.meta.known:
        typer.echo(f"  known: {k}")


@scenario_app.command("list")
def scenario_list() -> None:
    """List the shipped example scenarios."""
    from .scenario import load_scenario, resolve_scenario, shipped_scenarios

    for name in shipped_scenarios():
        sc = load_scenario(resolve_scenario(name))
        typer.echo(f"{name:12s} {sc.meta.figure or '':14s} {sc.meta.description or ''}")


@app.command("simulate")
def simulate_cmd(
    scenario: str = typer.Argument(..., help="scenario file or shipped name (fig4_8, fig5_3_iv…)"),
    out_dir: Path = typer.Option(Path("runs"), "-o", "--out-dir", help="results folder"),
    t_final: float = typer.Option(None, help="override the scenario's t_final"),
    dt: float = typer.Option(None, help="override the scenario's step"),
    neighbours: int = typer.Option(8, "--max-neighbors", help="neighbour buffer K"),
    seed: int = typer.Option(None, help="missions: the run's seed (replays a counterexample)"),
    check: bool = typer.Option(
        False, help="missions: Monte-Carlo checks of Algorithm 4; scenarios: the [[check]]s"
    ),
    runs: int = typer.Option(50, help="missions: seeded repetitions for --check"),
    animate: bool = typer.Option(False, help="also write an animated GIF of the run"),
    scheduler: str = typer.Option(
        "serial", help="missions --check: serial | pool | local (Dask) | tcp://HOST:PORT | env"
    ),
    workers: int = typer.Option(2, help="missions --check: workers of pool / local"),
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

    from .links.mission import is_mission
    from .scenario import load_scenario, resolve_scenario
    from .simulate import plot_run, simulate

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
        _fail(exc)
    ensure_out_dir(out_dir)
    pj = out_path(out_dir, f"{sc.meta.name}.json")
    atomic_write_text(pj, _json.dumps(res.to_json(), indent=1) + "\n")
    pp = plot_run(res, sc, out_path(out_dir, f"{sc.meta.name}.png"))
    for w in res.settings.get("warnings", []):
        console.print(f"[yellow]warning:[/] {w}", highlight=False)
    if animate:
        from .simulate import animate_run

        typer.echo(f"wrote {animate_run(res, sc, out_path(out_dir, f'{sc.meta.name}.gif'))}")
    conv = (
        f"converged at t = {res.converged_at:.4g}"
        if res.converged_at is not None
        else "not converged within t_final"
    )
    typer.echo(
        f"{sc.meta.name}: {res.steps} steps in {res.seconds:.2f} s; {conv}; "
        f"min d_ij = {min(res.metrics['min_gap']):.4g}"
    )
    for e in res.events:
        typer.echo(f"  {'SAFETY' if e['kind'] != 'switch' else 'switch'}: {e['message']}")
    for k in sc.meta.known:
        typer.echo(f"  known: {k}")
    violated = False
    if check and sc.check:
        from .figure_checks import evaluate
        from .gallery import run_shipped

        for v in evaluate(list(sc.check), res, run_other=run_shipped):
            violated |= v["verdict"] == "violated"
            what = f"{v['kind']}" + (f" ({v['bound']:g})" if v["bound"] is not None else "")
            typer.echo(f"  check {what}: {v['verdict'].upper()} — {v['value']}")
    typer.echo(f"wrote {pj} and {pp}")
    if strict and (violated or any(e["kind"] != "switch" for e in res.events)):
        raise typer.Exit(code=1)


@app.command("figures")
def figures_cmd(
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir", help="report folder"),
    only: list[str] = typer.Option(None, help="scenarios to draw (default: every figure)"),
    t_scale: float = typer.Option(1.0, help="shorten every horizon by this factor (0, 1]"),
) -> None:
    """The figure gallery: every seed figure's scenario run and drawn, with the figure's
    point as checks and the run's key figures → reports/figures.{json,md,html}."""
    from .gallery import gallery

    try:
        if not 0 < t_scale <= 1:
            raise ShapeverifyError(f"--t-scale must be in (0, 1], got {t_scale}")
        data = gallery(out_dir, list(only) if only else None, t_scale)
    except ShapeverifyError as exc:
        _fail(exc)
    for r in data["figures"]:
        checks = ", ".join(f"{c['kind']} {c['verdict']}" for c in r["checks"])
        typer.echo(f"{r['figure']:14s} {r['scenario']:12s} {checks}")
    typer.echo(f"wrote {out_dir / 'figures.json'}, .md, .html")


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
    from .vehicle_report import DEFAULT, compare, write

    try:
        rep = compare(tuple(scenarios) if scenarios else DEFAULT, out_dir)
    except ShapeverifyError as exc:
        _fail(exc)
    for r in rep["runs"]:
        conv = f"{r['converged_at']:.4g}" if r["converged_at"] is not None else "—"
        typer.echo(
            f"{r['scenario']:22s} {r['vehicle']:11s} converged {conv:>7s}  "
            f"min d_ij {r['min_separation']:.4g}  path {r['path_length_mean']:.4g}"
            + ("  CONTACT" if r["contact"] else "")
        )
    typer.echo(f"wrote {', '.join(str(p) for p in write(rep, out_dir))}")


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

    from .campaigns import CampaignProgress, runner_for
    from .links.checks import check_mission
    from .links.mission import load_mission, resolve_mission, run_mission
    from .links.plots import plot_map, plot_timeseries

    try:
        m = load_mission(resolve_mission(name))
        if runs < 1:
            raise ShapeverifyError(f"--runs must be ≥ 1, got {runs}")
        res = run_mission(m, seed)
    except ShapeverifyError as exc:
        _fail(exc)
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
            _fail(exc)
        except KeyboardInterrupt:
            _interrupted(rows_file, runs, "runs")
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
    typer.echo(f"wrote {pj}, {pt} and {pm}")


@app.command("falsify")
def falsify_cmd(
    scenario: str = typer.Argument(..., help="scenario file or shipped name (the base setting)"),
    instances: int = typer.Option(100, help="seeded randomised instances"),
    seed: int = typer.Option(0, help="first seed; instance k uses seed + k"),
    workers: int = typer.Option(2, help="worker processes (1: serial)"),
    scheduler: str = typer.Option(
        "pool",
        help="serial | pool (local processes) | local (Dask LocalCluster) | tcp://HOST:PORT "
        "(a Dask scheduler) | env (SHAPEVERIFY_SCHEDULER)",
    ),
    resume: bool = typer.Option(False, help="skip the seeds already in the results folder"),
    batch: int = typer.Option(1, help="Dask: instances per task (for very short instances)"),
    n_min: int = typer.Option(None, help="smallest team (default: the scenario's count)"),
    n_max: int = typer.Option(None, help="largest team"),
    failed_min: int = typer.Option(None, help="fewest failed robots (default: as scenario)"),
    failed_max: int = typer.Option(None, help="most failed robots"),
    t_final: float = typer.Option(None, help="horizon of every instance"),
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

    from .campaigns import CampaignProgress
    from .falsify import Ranges, campaign, runner_for, write_counterexamples
    from .scenario import load_scenario, resolve_scenario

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
        _fail(exc)
    except KeyboardInterrupt:
        _interrupted(rows_file, instances, "instances")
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
    typer.echo(f"wrote {pj}")
    if strict and any(c["kind"] == "counterexample" for c in rep["counterexamples"]):
        raise typer.Exit(code=1)


@app.command("replay")
def replay_cmd(file: Path = typer.Argument(..., help="a counterexample JSON of `falsify`")) -> None:
    """Re-run a stored counterexample and check it reproduces bit for bit."""
    from .falsify import replay

    try:
        r = replay(file)
    except (ShapeverifyError, OSError, KeyError, ValueError) as exc:
        _fail(exc if isinstance(exc, ShapeverifyError) else ShapeverifyError(f"{file}: {exc}"))
    typer.echo(
        f"{r['property']}: {'reproduced' if r['reproduced'] else 'NOT reproduced'}; "
        f"trajectory {'identical' if r['bit_for_bit'] else 'DIFFERS'} "
        f"(sha256 {r['trajectory_sha256'][:16]}…)"
    )
    if r["violation"]:
        typer.echo(f"  {r['violation']['detail']}")
    if not (r["reproduced"] and r["bit_for_bit"]):
        raise typer.Exit(code=1)


@app.command("prove")
def prove(
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir", help="report folder"),
    only: str = typer.Option("", help="run only claims whose id contains this text"),
    guard: float = typer.Option(
        600.0, "--guard", help="wall-clock guard per strategy, seconds (budgets count work)"
    ),
    budget: float = typer.Option(None, hidden=True, help="old name of --guard"),
    jobs: int = typer.Option(0, "-j", "--jobs", help="parallel claims (0: all cores)"),
    seed: int = typer.Option(20261212, help="seed of the counterexample search"),
    as_json: bool = typer.Option(
        False, "--json", help="print the results as JSON on stdout (and nothing else there)"
    ),
) -> None:
    """Run the seed's claims ledger and write the verification report."""
    from proofs import ledger

    from .engine.runner import default_jobs, verify_all
    from .report import write_reports

    claims = ledger.all_claims()
    if only:
        from .engine.composed import Composed

        picked = {c.id for c in claims if only in c.id}
        for c in claims:  # a composed statement brings the steps it rests on
            if isinstance(c, Composed) and c.id in picked:
                picked |= set(c.steps)
        claims = [c for c in claims if c.id in picked]
    if not claims:
        _fail(ShapeverifyError(f"--only {only!r} matches no claim id of the ledger"))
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
        title="shapeverify — the seed's claims ledger",
        seed=seed,
        elapsed=time.perf_counter() - t0,
        jobs=nj,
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
        typer.echo(f"wrote {p}", err=as_json)


@app.command("check")
def check(
    file: Path = typer.Argument(..., help="claims TOML file"),
    out_dir: Path = typer.Option(None, "-o", "--out-dir", help="also write a report here"),
    guard: float = typer.Option(
        600.0, "--guard", help="wall-clock guard per strategy, seconds (budgets count work)"
    ),
    budget: float = typer.Option(None, hidden=True, help="old name of --guard"),
    jobs: int = typer.Option(0, "-j", "--jobs", help="parallel claims (0: all cores)"),
    seed: int = typer.Option(1, help="seed of the counterexample search"),
    as_json: bool = typer.Option(
        False, "--json", help="print the results as JSON on stdout (and nothing else there)"
    ),
) -> None:
    """Verify the claims of a user's claim file (format: docs in shapeverify.claimfile)."""
    from .claimfile import load_claim_file
    from .engine.runner import default_jobs, verify_all
    from .report import write_reports

    try:
        claims, model = load_claim_file(file)
    except ShapeverifyError as exc:
        _fail(exc)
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
            generated_by=f"shapeverify check {file.name}", figure=fig,
        ):  # fmt: skip
            typer.echo(f"wrote {p}", err=as_json)
    if any(r.verdict.value == "REFUTED" for r in results):
        raise typer.Exit(code=1)


def _evidence_line(r: Any, guard: float) -> str:
    """One line a user can act on: the counterexample for REFUTED, the strategy and the
    work for PROVED, what was tried and which budget ran out for UNKNOWN."""
    if r.verdict.value == "REFUTED" and r.counterexample is not None:
        cx = r.counterexample
        where = ", ".join(f"{k} = {v}" for k, v in cx.point.items()) or "(no point)"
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


@app.command("codegen")
def codegen_cmd(
    scenario: str = typer.Argument(..., help="scenario file or shipped name"),
    out: Path = typer.Option(..., "-o", "--out-dir", "--out", help="output folder"),
    precision: str = typer.Option("", help="float | double (default: float for cortex-m4f)"),
    max_neighbors: int = typer.Option(8, "--max-neighbors", help="neighbour buffer size K"),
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

    from .codegen import toolchain as tc
    from .codegen.emit import generate
    from .scenario import load_scenario, resolve_scenario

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
        _fail(exc)


def _load_instance(name: str):
    from planners import instance as pinst
    from planners import instances as shipped

    if name == "seed_small" or name.startswith("seed_small_k"):
        return shipped.seed_small(int(name[-1]) if name[-1].isdigit() else 3)
    if name.startswith("mout"):
        pairs = int(name.split("_L")[1]) if "_L" in name else 16
        return shipped.mout(pairs)
    return pinst.load(name)


@plan_app.command("solve")
def plan_solve(
    instance: str = typer.Argument(
        ..., help="instance JSON/GraphML, or seed_small[_k2|_k3], mout[_L12..20]"
    ),
    method: str = typer.Option(
        "exact",
        help="one of: exact, dp, milp, greedy, greedy-weighted, beam, tsp-lkh, tsp-ortools, "
        "tsp-christofides (k = 2), two-phase-lkh, two-phase-ortools, two-phase-christofides, "
        "two-phase-nn2opt (k ≥ 3); see planners.solve.REGISTRY",
    ),
    time_limit: float = typer.Option(60.0, help="seconds (wall clock: depends on the machine)"),
    max_states: int = typer.Option(
        None,
        "--max-states",
        help="A* work budget in states (exact, dp): the same plan and bound on any machine; "
        "default 5,000,000",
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
    A TSPLIB ``.tsp`` or GTSPLIB ``.gtsp`` file is solved exactly as a (generalised) TSP
    by SCIP branch-and-cut."""
    import json as _json

    from planners.errors import PlannerError
    from planners.exploration import build
    from planners.solve import plot_plan, solve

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
        p = solve(g, method, time_limit=time_limit, solver=solver, max_states=max_states, warm=warm)
    except PlannerError as exc:
        _fail(exc)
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
        typer.echo(f"wrote {out}")
    if plot:
        folder = out_dir if out_dir is not None else Path(".")
        ensure_out_dir(folder)
        typer.echo(f"wrote {plot_plan(g, p, out_path(folder, f'plan_{inst.name}.png'))}")


def _warm_plan(path: Path, inst: Any, g: Any) -> Any:
    """A plan file read back for ``--warm-start``: parsed as JSON (size-bounded), re-checked
    independently against the instance (``plan check``), then mapped onto G_k."""
    import json as _json

    from planners.check import check_plan
    from planners.errors import PlannerError
    from planners.plan import plan_from_json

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

    from planners import tsplib
    from planners.branch_cut import covering_tour_bc
    from planners.errors import PlannerError

    try:
        try:
            t = tsplib.read(path)
        except (OSError, UnicodeDecodeError, ValueError, KeyError, IndexError) as exc:
            raise PlannerError(f"{path}: not a readable TSPLIB/GTSPLIB file ({exc})") from None
        C = t.matrix()
        clusters = t.clusters or [[i] for i in range(C.shape[0])]
        r = covering_tour_bc(C, clusters, partition=bool(t.clusters), time_limit=time_limit)
    except PlannerError as exc:
        _fail(exc)
    data = {
        "instance": {"file": str(path), "name": t.name, "dimension": int(C.shape[0]),
                     "sets": len(t.clusters) if t.clusters else None},
        "tour": {"status": r.status, "cost": r.cost, "lower_bound": r.lower_bound,
                 "order_1_based": [int(i) + 1 for i in r.order]},
    }  # fmt: skip
    if out_dir is not None:
        from planners.instance import safe_stem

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

    from planners.check import check_plan
    from planners.errors import PlannerError
    from planners.instance import from_dict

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
        _fail(exc)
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
    time_limit: float = typer.Option(30.0, help="seconds per method and instance"),
    quick: bool = typer.Option(False, help="small set of instances and methods (for tests)"),
    instance: list[str] = typer.Option(None, help="instances to compare (default: shipped)"),
) -> None:
    """Exact versus greedy and TSP heuristics → reports/planners.{json,md,html}."""
    from planners import instances as shipped
    from planners.compare import compare
    from planners.errors import PlannerError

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
        data = compare(insts, out_dir, time_limit=time_limit, quick=quick)
    except PlannerError as exc:
        _fail(exc)
    for line in data["discussion"]:
        typer.echo(line)
    typer.echo(f"wrote {out_dir / 'planners.json'}, .md, .html")


@plan_app.command("sweep")
def plan_sweep(
    families: str = typer.Option("grid,geometric,urban", help="roadmap families, comma-separated"),
    sizes: str = typer.Option("12,14", help="roadmap sizes n, comma-separated"),
    k: int = typer.Option(3, help="robots"),
    count: int = typer.Option(10, help="seeded roadmaps per family and size"),
    seed: int = typer.Option(0, help="first seed"),
    pairs: int = typer.Option(None, help="|L1| (default: n)"),
    time_limit: float = typer.Option(10.0, help="seconds per method and roadmap"),
    full: bool = typer.Option(False, help="all heuristics (default: the quick set)"),
    scheduler: str = typer.Option("pool", help="serial | pool | local (Dask) | tcp://… | env"),
    workers: int = typer.Option(2, help="workers of pool / local"),
    resume: bool = typer.Option(False, help="continue an interrupted sweep"),
    out_dir: Path = typer.Option(Path("reports"), "-o", "--out-dir"),
) -> None:
    """Exact versus heuristics over many seeded random roadmaps → reports/planner_sweep.*"""
    from planners.errors import PlannerError
    from planners.sweep import sweep, write

    from .campaigns import CampaignProgress, runner_for

    rows_file = out_dir / "rows_planner_sweep.jsonl"
    try:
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
        _fail(exc)
    except KeyboardInterrupt:
        _interrupted(rows_file, len(fams) * len(ns) * count, "roadmaps")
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
    typer.echo(f"wrote {', '.join(str(p) for p in write(rep, out_dir))} ({rep['runner']})")


def _guarded(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Any refused input that reaches a command unhandled becomes one clear line on stderr
    and exit code 2 (never a traceback); other exceptions are left alone (they are bugs)."""
    import functools

    from planners.errors import PlannerError

    @functools.wraps(fn)
    def run(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (ShapeverifyError, PlannerError) as exc:
            _fail(exc)

    return run


for _typer in (app, shape_app, scenario_app, plan_app):
    for _cmd in _typer.registered_commands:
        if _cmd.callback is not None:
            _cmd.callback = _guarded(_cmd.callback)


def main() -> None:
    """Entry point of the ``shapeverify`` script."""
    try:
        app()
    except ShapeverifyError as exc:  # a refused input anywhere: one clear line, exit 2
        console.quiet = False  # even under -q
        console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
        sys.exit(2)


if __name__ == "__main__":  # pragma: no cover
    main()
