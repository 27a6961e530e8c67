"""Figures for a paper (#39): no legend box covers plotted data and no text leaves the
canvas, on the trajectory figure and the plan figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from shapeverify.planners.exploration import build
from shapeverify.planners.instances import mout
from shapeverify.planners.solve import plan_figure, solve
from shapeverify.scenario import load_scenario, resolve_scenario
from shapeverify.sim.simulate import run_figure, simulate


def _data_points(ax) -> np.ndarray:
    pts = []
    for ln in ax.get_lines():
        xy = np.column_stack([np.asarray(ln.get_xdata(), float), np.asarray(ln.get_ydata(), float)])
        if len(xy):
            pts.append(ax.transData.transform(xy))
    for coll in ax.collections:
        off = coll.get_offsets()
        if len(off):
            pts.append(ax.transData.transform(np.asarray(off, float)))
    return np.vstack(pts) if pts else np.zeros((0, 2))


def _check(fig) -> None:
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    canvas = fig.bbox
    for ax in fig.axes:
        leg = ax.get_legend()
        if leg is not None:
            box = leg.get_window_extent(renderer)
            pts = _data_points(ax)
            inside = (
                (pts[:, 0] > box.x0) & (pts[:, 0] < box.x1)
                & (pts[:, 1] > box.y0) & (pts[:, 1] < box.y1)
            )  # fmt: skip
            assert not inside.any(), f"the legend covers {int(inside.sum())} data point(s)"
            assert box.x0 >= canvas.x0 - 1 and box.x1 <= canvas.x1 + 1
            assert box.y0 >= canvas.y0 - 1 and box.y1 <= canvas.y1 + 1
        for text in [ax.title, ax.xaxis.label, ax.yaxis.label]:
            if text.get_text():
                b = text.get_window_extent(renderer)
                assert b.x0 >= canvas.x0 - 1 and b.x1 <= canvas.x1 + 1, text.get_text()
                assert b.y0 >= canvas.y0 - 1 and b.y1 <= canvas.y1 + 1, text.get_text()


@pytest.mark.parametrize("name", ["fig4_8", "fig4_14", "fig4_10_corrected"])
def test_trajectory_figures_keep_legends_off_the_data(name: str) -> None:
    sc = load_scenario(resolve_scenario(name))
    res = simulate(sc, t_final=float(sc.simulation.get("t_final", 100)) * 0.1, record_every=10)
    _check(run_figure(res, sc))


def test_plan_figures_explain_every_mark_and_keep_legends_off_the_data() -> None:
    g = build(mout(16))
    fig = plan_figure(g, solve(g, "greedy"))
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any("road" in t for t in labels) and any("radiomap pair" in t for t in labels)
    assert any("start" in t for t in labels)
    _check(fig)
