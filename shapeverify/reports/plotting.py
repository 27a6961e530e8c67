"""Figures of the shape model: the seed's Figs. 4.1, 4.2 and 5.1.

:func:`shape_figure` draws, for one boundary in one workspace,

(a) the boundary ∂S, the workspace ∂W and φ of Eq. (4.2) as a filled contour map;
(b) the field −∇φ (Fig. 4.2(a));
(c) the field −∇×ψ (Fig. 4.2(b));
(d) the field of Eq. (4.3) with f(N_i) = g(T_i) = 1 (Fig. 4.2(c)).

For second-order scenarios (``quantity="f"``, Fig. 5.1) the figure is built from the shape
function f = s² of Sec. 5.2.2 alone: (a) log10(1 + f) and (b) −∇f, the shape force of
Eq. (5.3).  Arrows show the direction; their colour (with its colour bar) the magnitude.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from ..model.boundaries import Boundary, Workspace
from ..model.navigation import ShapeModel
from .style import length_label, plain, save, styled


def _grid(ws: Workspace, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    R0 = float(ws.R0)
    g = np.linspace(-R0, R0, n)
    xx, yy = np.meshgrid(g, g)
    inside = xx**2 + yy**2 <= R0**2
    return xx, yy, inside


def _unit(u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = np.hypot(u, v)
    n = np.where(n > 0, n, 1.0)
    return u / n, v / n


@styled
def shape_figure(
    boundary: Boundary,
    ws: Workspace,
    *,
    title: str = "",
    quantity: str = "phi",
    n_grid: int = 241,
    n_arrows: int = 31,
    unit: str | None = None,
) -> plt.Figure:
    """Build the four-panel figure (see module docstring) and return it."""
    model = ShapeModel(boundary, ws)
    R0 = float(ws.R0)
    xx, yy, inside = _grid(ws, n_grid)
    with np.errstate(all="ignore"):
        if quantity == "f":
            val = np.log10(
                1.0 + np.asarray(model.numeric(model.shape_function)(xx, yy), dtype=float)
            )
            label = "log10(1 + f), f = s² (Sec. 5.2.2)"
        else:
            val = np.asarray(model.numeric(model.phi)(xx, yy), dtype=float)
            label = "φ (Eq. 4.2)"
    val = np.where(inside, val, np.nan)

    second = quantity == "f"
    fig, axes = (
        plt.subplots(1, 2, figsize=(11, 5.4)) if second else plt.subplots(2, 2, figsize=(11, 10.5))
    )
    axes = np.atleast_2d(axes)
    curves = boundary.curves(720)
    th = np.linspace(0, 2 * np.pi, 400)

    def frame(ax: plt.Axes, sub: str) -> None:
        for k, c in enumerate(curves):
            ax.plot(
                np.r_[c[:, 0], c[0, 0]],
                np.r_[c[:, 1], c[0, 1]],
                "k-",
                lw=1.6,
                label="∂S" if k == 0 else None,
            )
        ax.plot(R0 * np.cos(th), R0 * np.sin(th), color="0.4", lw=1.0, ls="--", label="∂W")
        ax.set_aspect("equal")
        ax.set_xlabel(length_label("x", unit))
        ax.set_ylabel(length_label("y", unit))
        ax.set_xlim(-1.03 * R0, 1.03 * R0)
        ax.set_ylim(-1.03 * R0, 1.03 * R0)
        ax.set_title(sub, fontsize=10)

    ax = axes[0, 0]
    cs = ax.contourf(xx, yy, val, levels=40, cmap="viridis")
    ax.contour(xx, yy, val, levels=12, colors="w", linewidths=0.4, alpha=0.6)
    fig.colorbar(cs, ax=ax, shrink=0.8, label=label)
    frame(ax, f"(a) ∂S, ∂W and {label}")
    ax.legend(loc="lower right", fontsize=8)

    xa, ya, ina = _grid(ws, n_arrows)
    if second:
        from ..model.navigation import grad

        gf = model.numeric(grad(model.shape_function))
        with np.errstate(all="ignore"):
            g = np.asarray(gf(xa, ya), dtype=float).reshape(2, *xa.shape)
        fields = [(-g[0], -g[1], "(b) −∇f, the shape force of Eq. (5.3) (Fig. 5.1)")]
        panels = [axes[0, 1]]
    else:
        gphi = model.numeric(model.grad_phi())
        cpsi = model.numeric(model.curl_psi())
        with np.errstate(all="ignore"):
            gp = np.asarray(gphi(xa, ya), dtype=float).reshape(2, *xa.shape)
            cp = np.asarray(cpsi(xa, ya), dtype=float).reshape(2, *xa.shape)
        fields = [
            (-gp[0], -gp[1], "(b) −∇φ (Fig. 4.2a)"),
            (-cp[0], -cp[1], "(c) −∇×ψ (Fig. 4.2b)"),
            (-gp[0] - cp[0], -gp[1] - cp[1], "(d) Eq. (4.3), f = g = 1 (Fig. 4.2c)"),
        ]
        panels = [axes[0, 1], axes[1, 0], axes[1, 1]]
    for ax, (u, v, sub) in zip(panels, fields, strict=True):
        mag = np.hypot(u, v)
        uu, vv = _unit(u, v)
        ok = ina & np.isfinite(uu) & np.isfinite(vv)
        q = ax.quiver(
            xa[ok],
            ya[ok],
            uu[ok],
            vv[ok],
            np.log10(mag[ok] + 1e-12),
            cmap="plasma",
            scale=n_arrows * 1.15,
            width=0.0032,
        )
        lm = np.log10(mag[ok] + 1e-12)
        if lm.size:  # the colour scale over the bulk (the field vanishes on ∂S: log → −12)
            q.set_clim(float(np.percentile(lm, 2)), float(np.percentile(lm, 98)))
        fig.colorbar(q, ax=ax, shrink=0.8, label="log10 of the magnitude")
        frame(ax, sub)
    fig.suptitle(plain(title or f"{boundary.name} boundary"), fontsize=12)
    fig.tight_layout()
    return fig


def save_shape_figure(boundary: Boundary, ws: Workspace, out: Path, **kw: object) -> Path:
    """Draw :func:`shape_figure` and save it (format from the suffix)."""
    return save(shape_figure(boundary, ws, **kw), out)  # type: ignore[arg-type]
