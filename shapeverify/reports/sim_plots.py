"""Pictures of a simulation run: the trajectory figure (returned as a Figure) and the GIF."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from ..scenario import Scenario
from ..sim.team import (
    SimResult,
    graph_slots,
)
from .style import STYLE, length_label, plain, save, styled, time_label


def plot_run(res: SimResult, sc: Scenario, out: Path) -> Path:
    """Draw :func:`run_figure` and save it to ``out`` (PNG); returns ``out``."""
    return save(run_figure(res, sc), out, dpi=100)


_EVENT_COLOUR = {"contact": "crimson", "switch": "darkviolet"}

#: legend entries the trajectory figure and the GIF share (matplotlib.lines.Line2D kwargs)
_LEGEND = {
    "boundary": {"ls": "--", "color": "k", "label": "∂S"},
    "failed": {"ls": "", "marker": "o", "color": "0.55", "ms": 9, "label": "failed robot"},
    "contact": {"ls": "", "marker": "*", "color": "crimson", "ms": 12, "label": "contact"},
    "disk": {"ls": "", "marker": "o", "mfc": "none", "mec": "tab:red", "ms": 9, "label": "robot"},
}


def _legend_entry(kind: str, **over: Any) -> Any:
    """A legend handle of :data:`_LEGEND` (``over`` replaces some of its properties)."""
    from matplotlib.lines import Line2D

    return Line2D([], [], **{**_LEGEND[kind], **over})


def _mark_events(ax: Any, res: SimResult, sc: Scenario, r: float) -> None:
    """Failed robots (grey disks), contacts (a red star between the two robots, labelled with
    its time) and hybrid switches (a violet diamond where the robot switched), then a legend
    for every marker and line of the trajectory panel."""
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    tr = res.traj
    failed = {int(f.index) for f in sc.failed}
    for i in sorted(failed):
        if i < tr.shape[1]:
            ax.add_patch(Circle(tr[-1, i], r, color="0.55", alpha=0.8, zorder=3))
    kinds = set()
    for e in res.events:
        kind = e.get("kind")
        if kind not in _EVENT_COLOUR or not e.get("robots"):
            continue
        k = int(np.argmin(np.abs(res.t - float(e["t"]))))
        pts = tr[k, [int(j) for j in e["robots"][:2]]]
        at = pts.mean(axis=0) if kind == "contact" else pts[0]
        ax.plot(*at, "*" if kind == "contact" else "D", color=_EVENT_COLOUR[kind],
                ms=13 if kind == "contact" else 7, zorder=5, mec="k", mew=0.5)  # fmt: skip
        if kind == "contact":
            ax.annotate(
                f"contact t = {float(e['t']):.4g}",
                at,
                xytext=(10, -14),
                textcoords="offset points",
                fontsize=8,
                color="crimson",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "crimson", "alpha": 0.85},
                zorder=6,
            )
        kinds.add(kind)
    handles = [
        _legend_entry("boundary"),
        Line2D([], [], color="tab:blue", lw=0.8, label="trajectory"),
        Line2D([], [], ls="", marker="x", color="k", label="start"),
        _legend_entry("disk", label="final position (disk of radius r), ▲ heading"),
    ]
    if sc.schedule:
        handles.append(Line2D([], [], ls=":", color="k", label="later boundary"))
    if "switch" in {e.get("kind") for e in res.events}:
        handles.append(Line2D([], [], ls=":", color="darkviolet", label="∂Ŝ, Eq. (4.11)"))
    if failed:
        handles.append(_legend_entry("failed"))
    if "contact" in kinds:
        handles.append(_legend_entry("contact"))
    if "switch" in kinds:
        handles.append(
            Line2D([], [], ls="", marker="D", color="darkviolet", label="switch to φ̂ (Fig. 4.13)")
        )
    # below the axes, never over the robots or their trajectories
    ax.legend(
        handles=handles,
        fontsize=7,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.1),
        ncol=3,
        frameon=False,
    )


def _hat_curves(res: SimResult, sc: Scenario, b: Any) -> list[np.ndarray]:
    """∂Ŝ = {γ̂ = 0} (Eq. (4.11)) about every failed robot some robot switched for."""
    if sc.controller.law != "hybrid":
        return []
    from ..boundary_distance import BoundaryDistance

    bdist = BoundaryDistance.for_scenario(sc, b, sc.workspace.build())
    js = sorted({int(e["robots"][1]) for e in res.events if e.get("kind") == "switch"})
    r = float(sc.robots.radius)
    return [bdist.hat_curve((*res.traj[-1, j], r)) for j in js if j < res.traj.shape[1]]


@styled
def run_figure(res: SimResult, sc: Scenario) -> Any:
    """Trajectory plot drawn like the seed's figures, plus time series of the metrics:
    start ×, final disks, heading triangles; returns the matplotlib Figure (saving is the
    caller's choice)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Polygon

    b = sc.build_boundary()
    r = float(sc.robots.radius)
    veh = res.settings.get("vehicle", {})
    unicycle = (veh["offset"], veh["body_radius"]) if veh.get("model") == "unicycle" else None
    fig = plt.figure(figsize=(13, 6.2))
    ax = fig.add_subplot(1, 2, 1)
    for c in b.curves(800):
        ax.plot(np.r_[c[:, 0], c[0, 0]], np.r_[c[:, 1], c[0, 1]], "k--", lw=1.2)
    for e in sc.schedule:  # later boundaries (Fig. 4.11), dotted
        for c in e.boundary.build().curves(800):
            ax.plot(np.r_[c[:, 0], c[0, 0]], np.r_[c[:, 1], c[0, 1]], "k:", lw=1.0)
    tr = res.traj
    c = sc.controller
    hats = _hat_curves(res, sc, b)
    for hc in hats:  # ∂Ŝ of Eq. (4.11) about each failed robot a robot switched for
        ax.plot(np.r_[hc[:, 0], hc[0, 0]], np.r_[hc[:, 1], hc[0, 1]], ":", color="darkviolet",
                lw=1.1)  # fmt: skip
    if c.law == "5.3" and c.interaction in ("5.5", "sum") and tr.shape[1] > 1:
        A = graph_slots(sc, tr.shape[1], 2)  # the desired graph G^d at the final positions
        for i in range(tr.shape[1]):
            for j in A[i]:
                if j > i:
                    seg = tr[-1, [i, j]]
                    ax.plot(seg[:, 0], seg[:, 1], "-", lw=1.4, color="tab:orange", alpha=0.9)
    for i in range(tr.shape[1]):
        ax.plot(tr[:, i, 0], tr[:, i, 1], "-", lw=0.8, color="tab:blue", alpha=0.7)
        ax.plot(tr[0, i, 0], tr[0, i, 1], "x", color="k", ms=4)
        p = tr[-1, i]
        ax.add_patch(Circle(p, r, fill=False, color="tab:red", lw=0.8))
        if res.headings is not None:  # the vehicle's own heading, and earlier headings
            th = res.headings[:, i]
            d = np.array([math.cos(th[-1]), math.sin(th[-1])])
            for k in np.linspace(0, len(tr) - 1, 7).astype(int)[:-1]:
                ax.annotate(
                    "",
                    xy=tr[k, i] + 0.8 * r * np.array([math.cos(th[k]), math.sin(th[k])]),
                    xytext=tr[k, i],
                    arrowprops={"arrowstyle": "-|>", "color": "tab:green", "lw": 0.8},
                )
            if unicycle is not None:  # the body about the axle, inside the disk about p
                ax.add_patch(
                    Circle(p - unicycle[0] * d, unicycle[1], fill=False, color="0.4", lw=0.6)
                )
        else:
            d = tr[-1, i] - tr[-2, i] if len(tr) > 1 else np.array([1.0, 0.0])
        nd = np.linalg.norm(d)
        if nd > 1e-12:
            d = d / nd
            nrm = np.array([-d[1], d[0]])
            tri = [
                p + 0.9 * r * d,
                p - 0.5 * r * d + 0.5 * r * nrm,
                p - 0.5 * r * d - 0.5 * r * nrm,
            ]
            ax.add_patch(Polygon(tri, closed=True, color="tab:red"))
    _mark_events(ax, res, sc, r)
    ax.set_aspect("equal")
    model = f", {veh['model']} vehicles" if veh.get("model", "point") != "point" else ""
    label = {"user": "user law", "hybrid": "hybrid (Fig. 4.13)"}.get(res.law, f"Eq. ({res.law})")
    if res.settings.get("vorticity") == "active":
        label += ", vorticity × f(N) over active neighbours"
    fig_txt = f" ({plain(sc.meta.figure)})" if sc.meta.figure else ""
    ax.set_title(f"{sc.meta.name}{fig_txt}: {label}{model}", fontsize=10)
    first = None
    for k, (key, label) in enumerate(
        (
            ("V", "V (Eq. 4.9)" if res.law == "4.3" else "V"),
            ("min_gap", "min d_ij"),
            (
                "max_dist_to_boundary",
                "max distance to ∂S\n(∂Ŝ once switched)"
                if res.law == "hybrid"
                else "max distance to ∂S",
            ),
        )
    ):
        a2 = fig.add_subplot(3, 2, 2 * (k + 1), sharex=first)  # one time axis, labelled below
        first = first or a2
        if res.law == "5.3" and key == "V":
            key, label = "E", "E (Eq. 5.8, each edge once)"
        a2.plot(res.t, res.metrics[key], lw=1.2)
        a2.set_ylabel(label, fontsize=8)
        a2.grid(alpha=0.3)
        for e in res.events:  # contacts and switches on the time axis too
            if e.get("kind") in ("contact", "switch"):
                a2.axvline(float(e["t"]), color=_EVENT_COLOUR[e["kind"]], lw=0.8, ls=":")
        if k == 2:
            a2.set_xlabel(time_label(sc.meta.time_unit), fontsize=8)
    ax.set_xlabel(length_label("x", sc.meta.length_unit))
    ax.set_ylabel(length_label("y", sc.meta.length_unit))
    fig.tight_layout()
    _room_for_legend(fig, ax)
    del plt
    return fig


def _room_for_legend(fig: Any, ax: Any) -> None:
    """Lift the panels until the legend below the trajectory axes fits on the canvas
    (tight_layout leaves a legend anchored outside the axes out of its sums)."""
    leg = ax.get_legend()
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    need = 0.0
    if leg is not None:
        box = leg.get_window_extent(r)
        need = max(0.0, (fig.bbox.y0 - box.y0 + 4) / fig.bbox.height)
    bottom, top = min(0.4, need), 1.0
    if bottom > 0:
        fig.tight_layout(rect=(0, bottom, 1, top))
    for _ in range(4):  # tight_layout does not see a title pushed up by an equal aspect
        fig.canvas.draw()
        over = (ax.title.get_window_extent(r).y1 - fig.bbox.y1 + 4) / fig.bbox.height
        if over <= 0:
            break
        top = max(0.8, top - over)
        fig.tight_layout(rect=(0, bottom, 1, top))


def animate_run(
    res: SimResult,
    sc: Scenario,
    out: Path,
    frames: int = 120,
    fps: int = 15,
    progress: Any = None,
) -> Path:
    """An animated GIF of the run in the project style: boundary, robot disks and short
    trails; failed robots turn grey from their failure time, a robot that has switched to
    φ̂ (Fig. 4.13) turns violet, a contact is marked with a red star from its time on; a
    legend names every marker and the axes carry units."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.lines import Line2D
    from matplotlib.patches import Circle

    with matplotlib.rc_context(STYLE):
        b = sc.build_boundary()
        r = float(sc.robots.radius)
        tr = res.traj
        n = tr.shape[1]
        idx = np.unique(np.linspace(0, len(tr) - 1, min(frames, len(tr))).astype(int))
        fail_t = np.full(n, np.inf)
        for f in sc.failed:
            if f.index < n:
                fail_t[f.index] = float(f.at_time)
        switch_t = np.full(n, np.inf)
        contacts = []
        for e in res.events:
            if e.get("kind") == "switch" and e.get("robots"):
                switch_t[int(e["robots"][0])] = min(switch_t[int(e["robots"][0])], float(e["t"]))
            elif e.get("kind") == "contact" and e.get("robots"):
                contacts.append(e)
        fig, ax = plt.subplots(figsize=(6.2, 5.8))
        for c in b.curves(600):
            ax.plot(np.r_[c[:, 0], c[0, 0]], np.r_[c[:, 1], c[0, 1]], "k--", lw=1)
        lo, hi = tr.reshape(-1, 2).min(axis=0) - 2 * r, tr.reshape(-1, 2).max(axis=0) + 2 * r
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel(length_label("x", sc.meta.length_unit))
        ax.set_ylabel(length_label("y", sc.meta.length_unit))
        disks = [Circle(tuple(tr[0, i]), r, fill=False, color="tab:red") for i in range(n)]
        for dsk in disks:
            ax.add_patch(dsk)
        trails = [ax.plot([], [], "-", lw=0.8, color="tab:blue", alpha=0.6)[0] for _ in range(n)]
        stars = [
            ax.plot([], [], "*", color="crimson", ms=13, mec="k", mew=0.5, zorder=5)[0]
            for _ in contacts
        ]
        title = ax.set_title("")
        handles = [
            _legend_entry("boundary"),
            Line2D([], [], color="tab:blue", lw=0.8, label="trail"),
            _legend_entry("disk"),
        ]
        if np.isfinite(fail_t).any():
            handles.append(_legend_entry("failed"))
        if np.isfinite(switch_t).any():
            handles.append(
                _legend_entry("disk", mec="darkviolet", label="switched to φ̂ (Fig. 4.13)")
            )
        if contacts:
            handles.append(_legend_entry("contact"))
        ax.legend(handles=handles, loc="upper right", fontsize=7)
        tl = f" {sc.meta.time_unit}" if sc.meta.time_unit else ""

        def draw(k: int):
            f = idx[k]
            now = float(res.t[f])
            for i, (dsk, ln) in enumerate(zip(disks, trails, strict=True)):
                dsk.center = tuple(tr[f, i])
                failed = now >= fail_t[i]
                dsk.set_fill(bool(failed))
                switched = now >= switch_t[i]
                dsk.set_color("0.55" if failed else "darkviolet" if switched else "tab:red")
                a = max(0, f - 30)
                ln.set_data(tr[a : f + 1, i, 0], tr[a : f + 1, i, 1])
            for st, e in zip(stars, contacts, strict=True):
                if now >= float(e["t"]) - 1e-12:
                    p = tr[f, [int(j) for j in e["robots"][:2]]].mean(axis=0)
                    st.set_data([p[0]], [p[1]])
            title.set_text(f"{sc.meta.name}: t = {now:.4g}{tl}")
            return [*disks, *trails, *stars, title]

        anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
        from ..safety import atomic_save, safe_mkdir

        safe_mkdir(out.parent)
        # written beside its final name and renamed when whole: an interrupt leaves no GIF
        atomic_save(
            out,
            lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps), progress_callback=progress),
        )
    plt.close(fig)
    return out


__all__ = ["animate_run", "plot_run", "run_figure"]
