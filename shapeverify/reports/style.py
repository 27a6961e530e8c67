"""One figure style for every picture shapeverify draws (trajectories, shape fields,
mission and plan maps, certificates, the gallery).

Every figure function is wrapped in :func:`styled`, which builds the figure inside
``matplotlib.rc_context(STYLE)``: the same fonts, sizes, colour map, line widths and
resolution everywhere, without touching the user's global rcParams.  Savers go through
:func:`save`, which writes with the same style (tick labels are laid out at draw time).
Axis labels carry units: :func:`length_label` and :func:`time_label` name the scenario's
units when it declares them (``meta.length_unit`` / ``meta.time_unit``) and say
"length unit" / "time unit" when the seed gives none (most of Chs. 4–5 are unitless).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

import matplotlib

matplotlib.use("Agg")

#: The project style (a ``matplotlib.rc_context`` dictionary).
STYLE: dict[str, Any] = {
    "font.family": "DejaVu Sans",
    "font.size": 9,
    "axes.titlesize": 10,
    "axes.labelsize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 7,
    "legend.framealpha": 0.85,
    "figure.titlesize": 12,
    "figure.dpi": 100,
    "savefig.dpi": 110,
    "image.cmap": "viridis",
    "lines.linewidth": 1.2,
    "grid.alpha": 0.3,
    "axes.prop_cycle": matplotlib.cycler(
        color=["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#17becf"]
    ),
}

F = TypeVar("F", bound=Callable[..., Any])


def styled(fn: F) -> F:
    """Run a figure function inside the project style; the function returns its Figure."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with matplotlib.rc_context(STYLE):
            fig = fn(*args, **kwargs)
            if fig is not None and hasattr(fig, "canvas"):
                fig.canvas.draw()  # lay the tick labels out now, in the style
            return fig

    return wrapper  # type: ignore[return-value]


def plain(text: object) -> str:
    """A user's text as matplotlib draws it literally: ``$`` would start mathtext (a
    parse error on a malformed formula, a traceback instead of a figure)."""
    return str(text).replace("\\", "\\\\").replace("$", r"\$")


def save(fig: Any, out: Path, dpi: int | None = None) -> Path:
    """Save ``fig`` to ``out`` in the project style (folder created), close it, return
    ``out``."""
    import matplotlib.pyplot as plt

    from ..safety import atomic_save, safe_mkdir

    safe_mkdir(out.parent)
    with matplotlib.rc_context(STYLE):
        atomic_save(out, lambda tmp: fig.savefig(tmp, dpi=dpi or STYLE["savefig.dpi"]))
    plt.close(fig)
    return out


def length_label(axis: str, unit: str | None = None) -> str:
    """``"x [m]"``, or ``"x (length unit)"`` when the scenario gives no unit."""
    return f"{axis} [{unit}]" if unit else f"{axis} (length unit)"


def time_label(unit: str | None = None) -> str:
    """``"t [s]"``, or ``"t (time unit)"`` when the scenario gives no unit."""
    return f"t [{unit}]" if unit else "t (time unit)"
