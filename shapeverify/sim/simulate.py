"""Team simulation of the seed's controllers (Eqs. (4.1)/(4.3) and (5.1)/(5.3)).

The whole team is integrated with fixed-step RK4; each step the neighbours within each
robot's influence (or sensing) range are found with :class:`scipy.spatial.cKDTree` and
kept for the four stages; the per-robot CasADi function of the law — a built-in law of the
seed as its data form (:func:`shapeverify.laws_as_data.as_data`), through
:class:`shapeverify.sim.teams.TeamUser` — is evaluated for all robots at once
(``Function.map``).
A contact (d_ij = ‖q_i − q_j‖ − (r_i + r_j) ≤ 0) is never integrated through: the step
is halved (up to 12 times) and, if the contact persists, the run stops and reports a
safety violation with its time and robots.  Results are JSON-ready dicts.

Implemented laws: a user's own law (``law = "user"``, :mod:`shapeverify.user_law`),
Eq. (4.3) (``law = "4.3"``), Eq. (4.8) with immobile (failed) robots
(``law = "4.8"``; a robot is immobile from its ``at_time``, which is what "‖v_j‖ = 0" tells
its neighbours) and Eq. (5.3) (``law = "5.3"``).  A ``[[schedule]]`` switches the boundary
at given times (Fig. 4.11), and the hybrid controller of Fig. 4.13 (``law = "hybrid"``)
switches each robot once to φ̂ of Eqs. (4.11)–(4.12) when it senses a failed robot near
∂S.  The result type, d_ij and the start checks live in :mod:`shapeverify.sim.team`, shared
with the generated-C backend (:mod:`shapeverify.sim.fastsim`).
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from ..boundary_distance import BoundaryDistance
from ..errors import ModelError, ScenarioError
from ..model.boundaries import Boundary
from ..model.navigation import ShapeModel
from ..reports.sim_plots import animate_run, plot_run, run_figure  # noqa: F401  (re-exported)
from ..scenario import Scenario, horizon
from ..user_law import describe
from .team import (
    SimResult,
    assumption_warnings,
    check_start,
    energy_function,
    min_gap,
)
from .teams import (  # noqa: F401  (re-exported)
    FAR,
    TeamUser,
    neighbour_indices,
    team_for,
)
from .vehicles import Carrier


def _have_cc() -> bool:
    import shutil

    return shutil.which("gcc") is not None


def contact_event(gap: float, pair: Any, t: float, when: str | None = None) -> dict[str, Any]:
    """The safety event of a contact (d_ij ≤ 0) between ``pair`` at time t."""
    return {
        "kind": "contact",
        "t": t,
        "robots": list(pair) if pair else None,
        "d_ij": gap,
        "message": f"contact d_ij = {gap:.3g} ≤ 0 between robots {pair} "
        f"{when or f'at t = {t:.4g}'}: a safety violation",
    }


def rk4_step(
    deriv: Any,
    P: np.ndarray,
    V: np.ndarray,
    Z: np.ndarray,
    nb: Any,
    t: float,
    h: float,
    radii: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, float] | dict[str, Any]:
    """One classical RK4 step of (P, V, Z) that never integrates through a contact: the
    step is halved (up to 12 times) while the end state is non-finite or has a contact.
    Returns (P, V, Z, h used), or the event that stops the run.  k1 does not depend on h:
    it is evaluated once, and the vehicle commands (saturations) are counted there."""
    k1p, k1v, k1z = deriv(P, V, Z, nb, t, count=True)
    gap, pair = -math.inf, None
    for _halving in range(13):
        k2p, k2v, k2z = deriv(P + 0.5 * h * k1p, V + 0.5 * h * k1v, Z + 0.5 * h * k1z, nb, t)
        k3p, k3v, k3z = deriv(P + 0.5 * h * k2p, V + 0.5 * h * k2v, Z + 0.5 * h * k2z, nb, t)
        k4p, k4v, k4z = deriv(P + h * k3p, V + h * k3v, Z + h * k3z, nb, t)
        Pn = P + h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
        Vn = V + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        Zn = Z + h / 6 * (k1z + 2 * k2z + 2 * k3z + k4z)
        if not (np.all(np.isfinite(Pn)) and np.all(np.isfinite(Vn))):
            gap, pair = -math.inf, None
            h /= 2
            continue
        gap, pair = min_gap(Pn, radii)
        if gap > 0:
            return Pn, Vn, Zn, h
        h /= 2
    if pair is not None:
        return contact_event(gap, pair, t)
    return {
        "kind": "non-finite state",
        "t": t,
        "robots": None,
        "d_ij": gap,
        "message": f"the state became non-finite at t = {t:.4g} even with dt = {h:.2g}",
    }


def integrator(sc: Scenario) -> str:
    """The scenario's integrator, validated: RK4, or CVODES for the smooth field of (5.3)."""
    integ = sc.simulation.get("integrator", "rk4")
    if integ not in ("rk4", "cvodes"):
        raise ScenarioError(
            f"{sc.meta.name}: simulation.integrator must be 'rk4' or 'cvodes', got {integ!r}"
        )
    if integ == "cvodes" and sc.controller.law != "5.3":
        raise ScenarioError(
            f"{sc.meta.name}: CVODES is offered for the smooth second-order field of Eq. (5.3); "
            "the first-order laws switch priorities between steps, and user laws run on "
            "RK4 — use integrator = 'rk4'"
        )
    return str(integ)


def run_settings(
    sc: Scenario,
    T: float,
    h0: float,
    warnings: list[str],
    K: int,
    record_every: int,
    tol: float,
) -> dict[str, Any]:
    """The settings a CasADi-backend result records (the law's variants, horizon, step)."""
    c, law = sc.controller, sc.controller.law
    return {
        "backend": "casadi",
        "t_final": T,
        "dt": h0,
        "warnings": warnings,
        "K": K,
        "record_every": record_every,
        "gain": float(sc.simulation.get("gain", 1.0)),
        "converge_tol": tol,
        "sigma": c.sigma if law not in ("5.3", "user") else None,
        "theta_order": c.theta_order if law not in ("5.3", "user") else None,
        "user_law": describe(c.user) if c.user is not None else None,
        "beta": c.beta if law == "4.8" else None,
        "nbar": c.nbar if law == "4.8" else None,
        "vorticity": c.vorticity if law == "4.8" else None,
        "failed": [int(f.index) for f in sc.failed],
    }


def record_metrics(
    met: dict[str, list[float]],
    state: dict[str, Any],
    P: np.ndarray,
    vel: np.ndarray,
    V: np.ndarray,
    ok: np.ndarray,
    radii: np.ndarray,
    energy: Any,
) -> None:
    """Append one sample of the run's metrics: V = Σ φ over the live robots, E of Eq. (5.8)
    (second order), the least gap, the largest distance to ∂S and the mean speed along ∂S
    (``vel``: the velocities, or the commanded rates of a first-order law).  A robot that
    has switched to φ̂ (Fig. 4.13) is measured against ∂Ŝ, the boundary it steers to
    (:mod:`shapeverify.boundary_distance`)."""
    with np.errstate(all="ignore"):
        met["V"].append(float(np.sum(state["phi_np"](P[ok, 0], P[ok, 1]))))
        g = np.asarray(state["gamma_np"](P[:, 0], P[:, 1]), dtype=float)
    met["E"].append(energy(P, V, g) if energy is not None else float("nan"))
    met["min_gap"].append(min_gap(P, radii)[0])
    team = state["team"]
    sw = None
    if getattr(team, "switches", False):  # Fig. 4.13 (built in or a user law's switch)
        sw = np.where(team.switched[:, None], team.failed_at, np.nan)[ok]
    d, tang = state["bdist"].nearest(P[ok], sw)
    met["max_dist_to_boundary"].append(float(np.max(d)) if len(d) else 0.0)
    v = vel[ok]
    with np.errstate(invalid="ignore"):  # a non-finite last state (the run stops there): NaN
        tv = float(np.mean(np.sum(v * tang, axis=1))) if len(v) else 0.0
    met["mean_tangential_speed"].append(tv)


def simulate(
    sc: Scenario,
    t_final: float | None = None,
    dt: float | None = None,
    record_every: int = 5,
    K: int = 8,
    progress: Any = None,
    backend: str = "casadi",
    threads: int | None = None,
) -> SimResult:
    """Run a scenario; see the module docstring.  ``backend="c"`` runs Eq. (4.3) on the
    generated C controller and team integrator (:mod:`shapeverify.sim.fastsim`); ``threads``
    caps its threads (default: the free cores, and one thread below
    :data:`shapeverify.sim.fastsim.PAR_MIN` robots).  Results do not depend on ``threads``."""
    import sympy as sp

    if backend not in ("casadi", "c", "auto"):
        raise ScenarioError(f"backend must be 'casadi', 'c' or 'auto', got {backend!r}")
    from .fastsim import c_supports

    vehicle = sc.vehicle.model
    if backend == "c" and vehicle != "point":
        raise ScenarioError(
            f"{sc.meta.name}: the c backend integrates point robots (Eq. (2.1)); "
            f"vehicle.model = {vehicle!r} runs on --backend casadi (auto picks it)"
        )
    if backend == "c" or (
        backend == "auto" and c_supports(sc) and vehicle == "point" and _have_cc()
    ):
        from .fastsim import simulate_c

        return simulate_c(
            sc,
            t_final=t_final,
            dt=dt,
            record_every=record_every,
            K=K,
            threads=threads,
            progress=progress,
        )

    law = sc.controller.law
    b, ws = sc.build_boundary(), sc.build_workspace()
    P = sc.initial_positions().astype(float)
    for fspec in sc.failed:  # a failed robot given a position is placed there
        if fspec.position is not None:
            P[fspec.index] = [float(fspec.position[0]), float(fspec.position[1])]
    check_start(sc, b, ws, P)
    warnings = assumption_warnings(sc)
    simcfg = sc.simulation
    T, h0 = horizon(sc, t_final, dt)
    n = len(P)
    radii = np.full(n, float(sc.robots.radius))
    fail_time = np.full(n, np.inf)
    for fspec in sc.failed:
        fail_time[fspec.index] = float(fspec.at_time)
    schedule = sorted(((float(e.t), e.boundary.build()) for e in sc.schedule), key=lambda e: e[0])
    second = sc.controller.order == 2
    integrator(sc)
    xs, ys = sp.Symbol("x", real=True), sp.Symbol("y", real=True)
    state: dict[str, Any] = {}

    def use_boundary(bb: Boundary) -> None:
        model = ShapeModel(bb, ws)
        state["gamma_np"] = sp.lambdify((xs, ys), bb.gamma, "numpy")
        state["phi_np"] = sp.lambdify((xs, ys), model.phi, "numpy")
        state["team"] = team_for(sc, bb, K)
        state["bdist"] = BoundaryDistance.for_scenario(sc, bb, ws)

    use_boundary(b)
    carrier = Carrier(sc, n)
    Z = carrier.initial()
    headings: list[np.ndarray] = [carrier.heading(Z)] if carrier.nz else []
    V = np.zeros_like(P)
    t = 0.0
    ts, traj = [0.0], [P.copy()]
    met: dict[str, list[float]] = {
        "V": [],
        "E": [],
        "min_gap": [],
        "max_dist_to_boundary": [],
        "mean_tangential_speed": [],
    }
    events: list[dict[str, Any]] = []
    converged_at = None
    tol = float(simcfg.get("converge_tol", 0.5 * float(sc.robots.radius)))
    t0 = time.perf_counter()
    steps = 0
    energy = energy_function(sc, n)

    def live(t: float) -> np.ndarray:
        return fail_time > t

    def record(P: np.ndarray, V: np.ndarray, U: np.ndarray, t: float) -> None:
        record_metrics(met, state, P, V if second else U, V, live(t), radii, energy)

    def deriv(
        P: np.ndarray, V: np.ndarray, Z: np.ndarray, nb: Any, t: float, count: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        team = state["team"]
        if second:
            A = team.accel(P, V, nb, immobile=~live(t))
            Vd = V.copy()
            A[~live(t)] = Vd[~live(t)] = 0.0  # failed robots do not move
            return Vd, A, Z
        U = team.rates(P, *nb, immobile=~live(t))
        U[~live(t)] = 0.0  # failed robots do not move
        Pd, Zd = carrier.apply(P, Z, U, live(t), count)
        return Pd, np.zeros_like(P), Zd

    def neighbours(P: np.ndarray) -> Any:
        return state["team"].neighbours(P)

    def after_step(
        P: np.ndarray,
        V: np.ndarray,
        Z: np.ndarray,
        nb: Any,
        t: float,
        steps: int,
        conv: float | None,
    ) -> float | None:
        """Record every ``record_every`` steps (and at the end); the convergence time."""
        if steps % record_every == 0 or t >= T - 1e-12:
            U, _, _ = deriv(P, V, Z, nb, t)
            ts.append(t)
            traj.append(P.copy())
            if carrier.nz:
                headings.append(carrier.heading(Z))
            record(P, V, U, t)
            if conv is None and met["max_dist_to_boundary"][-1] < tol:
                conv = t
            if progress is not None:
                progress(t / T)
        return conv

    nb = neighbours(P)
    U, _, _ = deriv(P, V, Z, nb, t)
    record(P, V, U, t)
    stop = False
    while t < T - 1e-12 and not stop:
        if schedule and t >= schedule[0][0] - 1e-12:
            use_boundary(schedule.pop(0)[1])
            converged_at = None
        h = min(h0, T - t, (schedule[0][0] - t) if schedule else np.inf)
        nb = neighbours(P)
        if getattr(state["team"], "switches", False):
            events.extend(state["team"].update_modes(P, *nb, live(t), t))
        if second and simcfg.get("integrator", "rk4") == "cvodes":
            Pn, Vn = state["team"].cvodes_step(P, V, nb, h, immobile=~live(t))
            gap, pair = min_gap(Pn, radii)
            if gap <= 0 or not np.all(np.isfinite(Pn)):
                events.append(
                    contact_event(gap, pair, t, f"within [{t:.4g}, {t + h:.4g}] (CVODES)")
                )
                break
            P, V, t, steps = Pn, Vn, t + h, steps + 1
            converged_at = after_step(P, V, Z, nb, t, steps, converged_at)
            continue
        stepped = rk4_step(deriv, P, V, Z, nb, t, h, radii)
        if isinstance(stepped, dict):  # a contact or a non-finite state: the run stops
            events.append(stepped)
            stop = True
            break
        Pn, Vn, Zn, h = stepped
        P, V, Z, t, steps = Pn, Vn, Zn, t + h, steps + 1
        converged_at = after_step(P, V, Z, nb, t, steps, converged_at)
    settings = run_settings(sc, T, h0, warnings, K, record_every, tol)
    settings["vehicle"] = carrier.summary()
    return SimResult(
        sc.meta.name,
        law,
        np.array(ts),
        np.array(traj),
        met,
        events,
        converged_at,
        time.perf_counter() - t0,
        steps,
        settings,
        headings=np.array(headings) if carrier.nz else None,
    )


__all__ = [
    "ModelError",
    "SimResult",
    "animate_run",
    "assumption_warnings",
    "check_start",
    "min_gap",
    "plot_run",
    "simulate",
]
