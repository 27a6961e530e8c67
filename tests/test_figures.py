"""One project style for every figure (#23): each figure function returns a matplotlib
Figure drawn in :data:`shapeverify.reports.style.STYLE`, and every data axis is labelled, with
units where the scenario gives them."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pytest

from shapeverify.reports.style import STYLE, length_label, time_label

ROOT = Path(__file__).resolve().parents[1]


def _data_axes(fig):
    """The axes that show data (colour bars have no lines, collections of their own)."""
    return [a for a in fig.axes if a.get_label() != "<colorbar>"]


def _check(fig) -> None:
    assert isinstance(fig, plt.Figure)
    assert fig.get_dpi() == STYLE["figure.dpi"]
    for ax in _data_axes(fig):
        ticks = [t for t in ax.get_yticklabels() + ax.get_xticklabels() if t.get_text()]
        assert ticks, "tick labels laid out"
        assert ticks[0].get_fontsize() == STYLE["xtick.labelsize"]
        siblings = ax.get_shared_x_axes().get_siblings(ax)
        assert any(s.get_xlabel() for s in siblings), f"x axis of {ax.get_title()!r} unlabelled"
        assert ax.get_ylabel(), f"y axis of {ax.get_title()!r} unlabelled"
    plt.close(fig)


def _figures():
    from shapeverify.engine.certified import certificate_figure
    from shapeverify.links.mission import load_mission, run_mission
    from shapeverify.links.plots import map_figure, timeseries_figure
    from shapeverify.planners.exploration import build
    from shapeverify.planners.instance import load as load_instance
    from shapeverify.planners.solve import plan_figure, solve_exact
    from shapeverify.reports.plotting import shape_figure
    from shapeverify.reports.sim_plots import run_figure
    from shapeverify.scenario import load_scenario, resolve_scenario
    from shapeverify.sim.simulate import simulate

    def run():
        sc = load_scenario(resolve_scenario("fig4_11"))
        return run_figure(simulate(sc, t_final=5.0), sc)

    def shape():
        star = load_scenario(resolve_scenario("seed_star"))
        return shape_figure(star.build_boundary(), star.build_workspace(), n_grid=41, n_arrows=9)

    def plan():
        g = build(load_instance(ROOT / "examples" / "warehouse.json"))
        return plan_figure(g, solve_exact(g))

    def mission():
        m = load_mission(ROOT / "shapeverify" / "missions" / "perimeter_fig3_13.toml")
        return run_mission(m, 0)

    def certificate():
        path = ROOT / "reports" / "certificates" / "4.2.1_assumption-3_star4.json"
        return certificate_figure(json.loads(path.read_text()))

    yield "run", run
    yield "shape", shape
    yield "plan", plan
    yield "mission map", lambda: map_figure(mission())
    yield "mission series", lambda: timeseries_figure(mission())
    yield "certificate", certificate


FIGURES = list(_figures())


@pytest.mark.parametrize("name,make", FIGURES, ids=[n for n, _ in FIGURES])
def test_every_figure_is_in_the_project_style_with_labelled_axes(name, make) -> None:
    before = dict(matplotlib.rcParams)
    _check(make())
    assert matplotlib.rcParams["font.size"] == before["font.size"]  # the user's rc untouched


def test_units_on_the_axes() -> None:
    """Fig. 4.11 gives metres and seconds; the rest of Chs. 4-5 is unitless and says so."""
    from shapeverify.reports.sim_plots import run_figure
    from shapeverify.scenario import load_scenario, resolve_scenario
    from shapeverify.sim.simulate import simulate

    sc = load_scenario(resolve_scenario("fig4_11"))
    fig = run_figure(simulate(sc, t_final=5.0), sc)
    assert fig.axes[0].get_xlabel() == "x [m]" and fig.axes[0].get_ylabel() == "y [m]"
    assert any(a.get_xlabel() == "t [s]" for a in fig.axes)
    plt.close(fig)
    assert length_label("x") == "x (length unit)" and time_label() == "t (time unit)"
