"""Plots of link-maintenance missions in the style of Figs. 3.10–3.16, and a map view."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..reports.style import plain, save, styled
from .mission import MissionResult


def _tx_per_interval(
    t: list[float], tx: list[int], width: float = 10.0
) -> tuple[np.ndarray, np.ndarray]:
    """Transactions received in consecutive ``width``-second intervals (Fig. 3.13, top)."""
    if not t:
        return np.array([]), np.array([])
    ta, xa = np.asarray(t), np.asarray(tx)
    edges = np.arange(ta[0], ta[-1] + width, width)
    idx = np.digitize(ta, edges)
    counts = np.array([xa[idx == k].sum() for k in range(1, len(edges))])
    return edges[1:], counts


def plot_timeseries(res: MissionResult, out: Path) -> Path:
    """Save :func:`timeseries_figure` to ``out``."""
    return save(timeseries_figure(res), out)


@styled
def timeseries_figure(res: MissionResult) -> plt.Figure:
    """Figs. 3.11/3.13/3.15/3.16: link quality with thresholds, commanded and actual speed,
    distance to goal, over time (one column per focus robot); returns the Figure."""
    m = res.mission
    focus = m.mission.focus or [m.robots[0].name]
    robots = {r.name: r for r in m.robots}
    transmitters = [r.name for r in m.robots if r.transmit]
    rows = 5 if transmitters else 4
    fig, axes = plt.subplots(
        rows, len(focus), figsize=(4.2 * len(focus), 2.0 * rows), sharex=True, squeeze=False
    )
    for c, name in enumerate(focus):
        tr, r = res.traces[name], robots[name]
        ax = axes[:, c]
        k = 0
        if transmitters:
            for n in transmitters:
                e, cnt = _tx_per_interval(res.traces[n].sample_t, res.traces[n].sample_tx)
                ax[k].plot(e, cnt, "o-", ms=3, label=n)
            ax[k].set_ylabel("transactions\nper 10 s")
            ax[k].legend(fontsize=7)
            k += 1
        ax[k].plot(tr.sample_t, tr.sample_q, ".", ms=3, color="C0")
        ax[k].axhline(r.minimum, color="k", lw=1, label="Minimum")
        ax[k].axhline(r.acceptable, color="k", lw=1, ls="--", label="Acceptable")
        ax[k].set_ylabel("signal strength" if r.quality == "signal" else "transactions/s")
        ax[k].legend(fontsize=7)
        ax[k].set_title(f"{name} → {r.monitor}", fontsize=9)
        ax[k + 1].step(tr.t, tr.v_cmd, where="post", color="C1")
        ax[k + 1].set_ylabel("commanded\nspeed [m/s]")
        ax[k + 2].plot(tr.t, tr.v_act, color="C2")
        ax[k + 2].set_ylabel("actual\nspeed [m/s]")
        ax[k + 3].plot(tr.t, tr.dist_goal, color="C3")
        ax[k + 3].set_ylabel("distance to\ngoal [m]")
        ax[-1].set_xlabel("t [s]")
    fig.suptitle(
        plain(f"{m.mission.name} ({m.mission.figure or ''}), seed {res.seed}"), fontsize=10
    )
    fig.tight_layout()
    return fig


def plot_map(res: MissionResult, out: Path) -> Path:
    """Save :func:`map_figure` to ``out``."""
    return save(map_figure(res), out)


@styled
def map_figure(res: MissionResult, ax: plt.Axes | None = None) -> plt.Figure:
    """Fig. 3.10(c)-style map: the Base, routes, trajectories, goals (×), final positions (○);
    drawn on ``ax`` if given (else a new Figure), returns the Figure."""
    m = res.mission
    if ax is None:
        fig, ax = plt.subplots(figsize=(5.5, 5.5))
    else:
        fig = ax.figure
    bx, by = m.base.position
    ax.plot(bx, by, "ks", ms=8, label="Base")
    for i, r in enumerate(m.robots):
        tr = res.traces[r.name]
        col = f"C{i % 10}"
        route = np.asarray(r.route or [r.start, r.goal])
        ax.plot(route[:, 0], route[:, 1], ":", color=col, lw=1)
        ax.plot(tr.x, tr.y, "-", color=col, lw=1.5, label=r.name)
        ax.plot(*r.goal, "x", color=col, ms=9, mew=2)
        ax.plot(tr.x[-1], tr.y[-1], "o", color=col, mfc="none", ms=9, mew=2)
        if tr.heading:  # fixed-speed trucks: headings along the way
            ks = np.linspace(0, len(tr.heading) - 1, 12).astype(int)
            hx, hy = np.asarray(tr.x)[ks], np.asarray(tr.y)[ks]
            th = np.asarray(tr.heading)[ks]
            ax.quiver(hx, hy, np.cos(th), np.sin(th), color=col, scale=25, width=0.004)
        mon = (
            m.base.position
            if r.monitor == "base"
            else (res.traces[r.monitor].x[-1], res.traces[r.monitor].y[-1])
        )
        ax.plot([tr.x[-1], mon[0]], [tr.y[-1], mon[1]], "--", color="0.6", lw=0.8)
    (x0, y0), (x1, y1) = m.mission.area
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{m.mission.name}: goals ×, final positions ○, monitored links --", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    fig.tight_layout()
    return fig
