"""The Python API: build a boundary, pick a law, simulate, plot, verify a claim and plan,
without writing TOML.  Defaults are the command line's (``backend="auto"``,
``record_every=10``), so a run here and ``shapeverify simulate`` give the same result.

>>> from shapeverify import api
>>> b = api.star(a0=20, b0=1, c0=5)
>>> sc = api.scenario(b, R0=50, robots=6, radius=1.0, law="4.3", t_final=20)
>>> res = api.simulate(sc)
>>> res.steps > 0
True
>>> api.verify_identity("pyth", "sin(x)**2 + cos(x)**2", "1").verdict.value
'PROVED'
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .engine import Verdict, verify
from .engine.claims import Identity
from .expr_parser import parse_expression
from .model import boundaries as bd
from .model.boundaries import Boundary, circle, ellipse, star, superellipse
from .scenario import Scenario, scenario_from_dict
from .simulate import SimResult, run_figure
from .simulate import simulate as _simulate

__all__ = [
    "Boundary",
    "Verdict",
    "circle",
    "ellipse",
    "plan",
    "plot",
    "scenario",
    "simulate",
    "star",
    "superellipse",
    "verify_identity",
]


def _boundary_spec(b: Boundary) -> dict[str, Any]:
    """The scenario table of a boundary built by :mod:`shapeverify.model.boundaries`."""
    kinds = {"star", "circle", "ellipse", "superellipse"}
    if b.name not in kinds:
        raise ValueError(f"api.scenario takes a {', '.join(sorted(kinds))} boundary")
    spec: dict[str, Any] = {"type": b.name}
    spec.update(
        {k: (str(v) if not isinstance(v, int | float | list) else v) for k, v in b.params.items()}
    )
    return spec


def scenario(
    boundary: Boundary,
    *,
    R0: float,
    robots: int,
    radius: float,
    law: str = "4.3",
    name: str = "api_run",
    t_final: float = 200.0,
    dt: float = 0.1,
    seed: int = 0,
    influence_range: float | None = None,
    r_min: float | None = None,
    r_max: float | None = None,
    **controller: Any,
) -> Scenario:
    """A validated :class:`~shapeverify.scenario.Scenario` (the same checks as a file):
    ``robots`` disks of ``radius`` placed at seeded random positions in the annulus
    ``r_min ≤ ‖q‖ ≤ r_max`` (default: from 1.3× the boundary's size to 0.95 R0), law
    ``"4.3" | "4.8" | "hybrid" | "5.3"`` with its ``controller`` keys."""
    pts = boundary.sample_boundary(200)
    rb = float(np.max(np.hypot(pts[:, 0], pts[:, 1])))
    data: dict[str, Any] = {
        "format": 1,
        "meta": {"name": name, "description": "built with shapeverify.api"},
        "boundary": _boundary_spec(boundary),
        "workspace": {"R0": R0},
        "robots": {
            "count": robots,
            "radius": radius,
            "layout": {
                "kind": "random_annulus",
                "seed": seed,
                "r_min": r_min if r_min is not None else min(1.3 * rb, 0.8 * R0),
                "r_max": r_max if r_max is not None else 0.95 * R0,
            },
        },
        "controller": {"law": law, **controller},
        "simulation": {"t_final": t_final, "dt": dt},
    }
    if influence_range is not None:
        data["robots"]["influence_range"] = influence_range
    if law == "5.3":
        data["robots"]["model"] = "double_integrator"
    return scenario_from_dict(data, "<api.scenario>")


def simulate(sc: Scenario, **kw: Any) -> SimResult:
    """:func:`shapeverify.simulate.simulate` with the command line's defaults."""
    kw.setdefault("backend", "auto")
    kw.setdefault("record_every", 10)
    return _simulate(sc, **kw)


def plot(res: SimResult, sc: Scenario) -> Any:
    """The run's figure (a matplotlib Figure; save it with ``fig.savefig``)."""
    return run_figure(res, sc)


def verify_identity(name: str, lhs: str, rhs: str, seed: int = 1) -> Any:
    """Verify ``lhs == rhs`` in x, y (safe expressions) with the full engine."""
    names = {"x": bd.X, "y": bd.Y}
    c = Identity.equal(
        name,
        parse_expression(lhs, names),
        parse_expression(rhs, names),
        title=name,
        provenance="shapeverify.api",
    )
    return verify(c, seed=seed)


def plan(instance: Any, method: str = "exact", time_limit: float = 60.0) -> Any:
    """Plan an exploration (:func:`planners.solve.solve`) for an Instance or a JSON path."""
    from planners.instance import load
    from planners.solve import solve

    inst = load(instance) if isinstance(instance, str) else instance
    return solve(inst, method, time_limit=time_limit)
