"""The Python API: load or build a scenario, simulate, plot, verify claims, plan, check a
plan and generate C, without the command line.  Every function takes what the command
line takes (a shipped name, or a file as ``str`` or :class:`~pathlib.Path`) and has its
defaults (``backend="auto"``, ``record_every=10``, the same seeds), so a call here and the
command give the same result.

>>> from shapeverify import api
>>> b = api.star(a0=20, b0=1, c0=5)
>>> sc = api.scenario(b, R0=50, robots=6, radius=1.0, law="4.3", t_final=20)
>>> res = api.simulate(sc)
>>> res.steps > 0
True
>>> api.verify_identity("pyth", "sin(x)**2 + cos(x)**2", "1").verdict.value
'PROVED'
>>> api.load_scenario("fig4_8").meta.name
'fig4_8'
>>> api.plan("seed_small_k3").status
'optimal'
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .engine import Verdict, verify
from .engine.claims import Identity
from .expr_parser import parse_expression
from .model import boundaries as bd
from .model.boundaries import Boundary, circle, ellipse, star, superellipse
from .scenario import Scenario, resolve_scenario, scenario_from_dict
from .scenario import load_scenario as _load_scenario
from .sim.simulate import SimResult, run_figure
from .sim.simulate import simulate as _simulate

__all__ = [
    "Boundary",
    "Verdict",
    "check_claims",
    "check_plan",
    "circle",
    "codegen",
    "ellipse",
    "load_scenario",
    "plan",
    "plot",
    "scenario",
    "simulate",
    "star",
    "superellipse",
    "verify_identity",
]

#: the gain of the shipped first-order scenarios (it scales time only, Eq. (4.3))
DEFAULT_GAIN = 10.0


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name (``"fig4_8"``; ``shapeverify scenario list``) or a
    scenario file, validated as ``shapeverify simulate`` validates it.

    Parameters
    ----------
    name_or_path : str or Path
        The shipped name, or the path of a TOML file.

    Returns
    -------
    Scenario
        The validated scenario.
    """
    return _load_scenario(resolve_scenario(str(name_or_path)))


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
        "simulation": {
            "t_final": t_final,
            "dt": dt,
            **({"gain": DEFAULT_GAIN} if law in ("4.3", "4.8", "hybrid") else {}),
        },
    }
    if influence_range is not None:
        data["robots"]["influence_range"] = influence_range
    if law == "5.3":
        data["robots"]["model"] = "double_integrator"
    return scenario_from_dict(data, "<api.scenario>")


def simulate(sc: Scenario | str | Path, **kw: Any) -> SimResult:
    """Integrate a scenario's team (:func:`shapeverify.sim.simulate.simulate`).

    Parameters
    ----------
    sc : Scenario, str or Path
        From :func:`scenario` or :func:`load_scenario`, or a shipped name or file.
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
    if not isinstance(sc, Scenario):
        sc = load_scenario(sc)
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
    """Plan a radio-map exploration (Sec. 3.1, Algorithms 1–3), as ``plan solve`` does.

    Parameters
    ----------
    instance : Instance, str or Path
        A :class:`shapeverify.planners.instance.Instance`, a shipped name
        (``"mout_L16"``; ``shapeverify plan list``) or an instance file (JSON, GraphML).
    method : str
        A name of :data:`shapeverify.planners.solve.REGISTRY` (``"exact"`` by default).
    time_limit : float
        Wall-clock limit in seconds (a stopped search says ``time_limit`` and keeps its
        proven bound).

    Returns
    -------
    shapeverify.planners.plan.Plan
        The configurations, cost, status and lower bound
        (:func:`shapeverify.planners.solve.solve`).
    """
    from .planners.catalog import resolve
    from .planners.solve import solve

    inst = resolve(instance) if isinstance(instance, str | Path) else instance
    return solve(inst, method, time_limit=time_limit)


def check_plan(plan_file: str | Path, instance: Any = None) -> dict[str, Any]:
    """Re-verify a plan file of ``plan solve -o`` (coverage, moves, cost, return rule), as
    ``shapeverify plan check`` does.

    Parameters
    ----------
    plan_file : str or Path
        The plan JSON (it carries its instance).
    instance : Instance, str or Path, optional
        Check against this instance instead of the one in the file.

    Returns
    -------
    dict
        ``{"ok": bool, "problems": [...], "cost": recomputed, ...}``.
    """
    import json

    from .planners.catalog import resolve
    from .planners.check import check_plan as _check
    from .planners.errors import PlannerError
    from .planners.instance import from_dict

    try:
        data = json.loads(Path(plan_file).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise PlannerError(f"{plan_file}: not a readable plan file ({exc})") from None
    if not isinstance(data, dict) or "plan" not in data:
        raise PlannerError(f"{plan_file}: not a plan file of `plan solve -o`")
    if instance is None:
        inst = from_dict(data.get("instance"), str(plan_file))
    else:
        inst = resolve(instance) if isinstance(instance, str | Path) else instance
    return _check(data["plan"], inst)


def check_claims(path: str | Path, seed: int = 1, jobs: int = 1) -> list[Any]:
    """Verify the claims of a claim file, as ``shapeverify check`` does (same seed).

    Parameters
    ----------
    path : str or Path
        The claim file (TOML; format: :mod:`shapeverify.claimfile`).
    seed : int
        Seed of the counterexample search (the command's default).
    jobs : int
        Worker processes (the verdicts are the same for every value).

    Returns
    -------
    list of shapeverify.engine.Result
        One result per claim, in the file's order.
    """
    from .claimfile import load_claim_file
    from .engine.runner import verify_all

    claims, _ = load_claim_file(path)
    return verify_all(claims, seed=seed, jobs=jobs)


def codegen(
    sc: Scenario | str | Path, out_dir: str | Path, *, precision: str = "double", K: int = 8
) -> Any:
    """Write the C99 library of a scenario's controller (``shapeverify codegen``).

    Parameters
    ----------
    sc : Scenario, str or Path
        The scenario, a shipped name or a file.
    out_dir : str or Path
        The folder to write into (created).
    precision : str
        ``"double"`` or ``"float"``.
    K : int
        The neighbour buffer size.

    Returns
    -------
    shapeverify.codegen.emit.Generated
        What was written (files, golden vectors, kernels).
    """
    from .codegen.emit import generate

    if not isinstance(sc, Scenario):
        sc = load_scenario(sc)
    return generate(sc, out_dir, precision=precision, K=K)
