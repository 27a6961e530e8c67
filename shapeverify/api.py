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
from .sim.simulate import SimResult, run_figure
from .sim.simulate import simulate as _simulate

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
    """A validated scenario, with the same checks as a scenario file.

    Parameters
    ----------
    boundary : Boundary
        ∂S from :func:`star` (Eq. (4.2)'s γ, Ch. 4), :func:`circle`, :func:`ellipse` or
        :func:`superellipse`.
    R0 : float
        Radius of the workspace W; β0 = R0² − ‖q‖² (Eq. (4.2)).
    robots, radius : int, float
        Number of robots and their disk radius.
    law : str
        ``"4.3"`` (Eq. (4.3)), ``"4.8"`` (Eq. (4.8), failed robots), ``"hybrid"``
        (Fig. 4.13) or ``"5.3"`` (Eq. (5.3), second order); its scenario keys go in
        ``**controller``.
    name, t_final, dt : str, float, float
        The run's name, horizon and RK4 step.
    seed : int
        Seed of the random start positions in the annulus ``r_min ≤ ‖q‖ ≤ r_max``
        (default: from 1.3× the boundary's size to 0.95 R0).
    influence_range : float, optional
        The sensing radius of the priority sums N_i, T_i (Eqs. (4.4)–(4.5)).

    Returns
    -------
    Scenario
        The validated scenario; :func:`simulate` runs it.
    """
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
    """Integrate a scenario's team (:func:`shapeverify.sim.simulate.simulate`).

    Parameters
    ----------
    sc : Scenario
        From :func:`scenario` or :func:`shapeverify.scenario.load_scenario`.
    **kw
        ``t_final``, ``backend`` (``"auto"``, ``"c"``, ``"casadi"``), ``record_every``,
        ``threads``, ``progress``; the defaults are the command line's.

    Returns
    -------
    SimResult
        Trajectories, metrics, contacts and events.
    """
    kw.setdefault("backend", "auto")
    kw.setdefault("record_every", 10)
    return _simulate(sc, **kw)


def plot(res: SimResult, sc: Scenario) -> Any:
    """The run's figure: trajectories on ∂S and ∂W with the metrics over time.

    Parameters
    ----------
    res : SimResult
        A run of :func:`simulate`.
    sc : Scenario
        The scenario it ran.

    Returns
    -------
    matplotlib.figure.Figure
        In the project style (:mod:`shapeverify.reports.style`); save it with ``fig.savefig``.
    """
    return run_figure(res, sc)


def verify_identity(name: str, lhs: str, rhs: str, seed: int = 1) -> Any:
    """Verify the identity ``lhs == rhs`` in x and y with the full engine.

    Parameters
    ----------
    name : str
        The claim's id in the result.
    lhs, rhs : str
        Expressions in ``x`` and ``y``, read by the safe parser
        (:func:`shapeverify.expr_parser.parse_expression`; never ``eval``).
    seed : int
        Seed of the counterexample search.

    Returns
    -------
    shapeverify.engine.Result
        PROVED with a re-checked derivation, REFUTED with a replayable point, or UNKNOWN.
    """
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
    """Plan a radio-map exploration (Sec. 3.1, Algorithms 1–3).

    Parameters
    ----------
    instance : Instance or str
        A :class:`shapeverify.planners.instance.Instance` or the path of an instance JSON file.
    method : str
        A name of :data:`shapeverify.planners.solve.REGISTRY` (``"exact"`` by default).
    time_limit : float
        Wall-clock limit in seconds (a stopped search says ``time_limit`` and keeps its
        proven bound).

    Returns
    -------
    planners.plan.Plan
        The configurations, cost, status and lower bound (:func:`shapeverify.planners.solve.solve`).
    """
    from shapeverify.planners.instance import load
    from shapeverify.planners.solve import solve

    inst = load(instance) if isinstance(instance, str) else instance
    return solve(inst, method, time_limit=time_limit)
