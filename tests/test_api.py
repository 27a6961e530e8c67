"""The Python API (#23): documented entry points, the CLI's defaults, a runnable tour."""

from __future__ import annotations

import doctest
import subprocess
import sys
from pathlib import Path

from shapeverify import api

ROOT = Path(__file__).resolve().parents[1]


def test_api_doctests() -> None:
    failed, tried = doctest.testmod(api, optionflags=doctest.ELLIPSIS)
    assert tried >= 4 and failed == 0


def test_api_uses_the_cli_defaults_and_returns_a_figure() -> None:
    sc = api.scenario(api.star(), R0=50, robots=5, radius=1.0, t_final=10)
    res = api.simulate(sc)
    assert res.settings["backend"] == "c" and res.settings["record_every"] == 10
    fig = api.plot(res, sc)
    assert fig.axes and fig.axes[0].get_xlabel() == "x (length unit)"


def test_the_example_tour_runs(tmp_path: Path) -> None:
    run = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "api_tour.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert "PROVED" in run.stdout and (tmp_path / "api_tour.png").stat().st_size > 1000


def test_plotting_functions_return_figures_and_take_axes() -> None:
    """#23: the plan and mission pictures are Figures (saving is the caller's choice) and
    draw into a given Axes; their axes are labelled."""
    from pathlib import Path

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shapeverify.links.mission import load_mission, run_mission
    from shapeverify.links.plots import map_figure, timeseries_figure
    from shapeverify.planners.exploration import build
    from shapeverify.planners.instance import load as load_instance
    from shapeverify.planners.solve import plan_figure, solve_exact

    root = Path(__file__).resolve().parents[1]
    g = build(load_instance(root / "examples" / "warehouse.json"))
    plan = solve_exact(g)
    fig = plan_figure(g, plan)
    assert isinstance(fig, plt.Figure)
    fig2, (a, b) = plt.subplots(1, 2)
    assert plan_figure(g, plan, ax=b) is fig2 and b.lines and not a.lines
    res = run_mission(load_mission(root / "shapeverify" / "missions" / "perimeter_fig3_13.toml"), 0)
    fig3, ax = plt.subplots()
    assert map_figure(res, ax=ax) is fig3
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    ts = timeseries_figure(res)
    assert all(x.get_ylabel() for x in ts.axes) and ts.axes[-1].get_xlabel() == "t [s]"
    for f in (fig, fig2, fig3, ts):
        plt.close(f)


def test_the_api_and_the_cli_give_the_same_results(tmp_path: Path) -> None:
    """#39: the same input through `import shapeverify as sv` and the command line gives
    the same run, plan and verdicts (the API has the CLI's defaults and takes its names)."""
    import json

    from typer.testing import CliRunner

    import shapeverify as sv
    from shapeverify.cli import app

    cli = CliRunner()
    r = cli.invoke(app, ["simulate", "fig4_8", "--t-final", "80", "-o", str(tmp_path / "runs")])
    assert r.exit_code == 0, r.output
    ran = json.loads((tmp_path / "runs" / "fig4_8.json").read_text())
    res = sv.simulate("fig4_8", t_final=80.0)
    assert ran["final_positions"] == res.traj[-1].round(6).tolist()
    assert ran["outcome"]["summary"] == res.outcome().describe()

    r = cli.invoke(app, ["plan", "solve", "mout_L12", "-o", str(tmp_path / "plans")])
    assert r.exit_code == 0, r.output
    plan_file = tmp_path / "plans" / "plan_mout_L12.json"
    assert json.loads(plan_file.read_text())["plan"]["cost"] == sv.plan("mout_L12").cost
    assert sv.check_plan(plan_file)["ok"]

    claims = tmp_path / "c.toml"
    claims.write_text(
        'format = 1\n[[claim]]\nid = "pyth"\nkind = "identity"\nlhs = "sin(x)**2 + cos(x)**2"\n'
        'rhs = "1"\n[[claim]]\nid = "false"\nkind = "sign"\nexpr = "x - 1/2"\n'
        'relation = ">0"\nregion = { box = [0, 1, 0, 1] }\n'
    )
    r = cli.invoke(app, ["check", str(claims), "--json"])
    verdicts = {c["id"]: c["verdict"] for c in json.loads(r.stdout)["claims"]}
    api = {x.claim.id: x.verdict.value for x in sv.check_claims(str(claims))}
    assert verdicts == api == {"pyth": "PROVED", "false": "REFUTED"}
