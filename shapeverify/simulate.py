"""Team simulation of the seed's controllers (Eqs. (4.1)/(4.3) and (5.1)/(5.3)).

The whole team is integrated with fixed-step RK4; each step the neighbours within each
robot's influence (or sensing) range are found with :class:`scipy.spatial.cKDTree` and
kept for the four stages; the per-robot CasADi function of
:mod:`shapeverify.controllers` is evaluated for all robots at once (``Function.map``).
A contact (d_ij = ‖q_i − q_j‖ − (r_i + r_j) ≤ 0) is never integrated through: the step
is halved (up to 12 times) and, if the contact persists, the run stops and reports a
safety violation with its time and robots.  Results are JSON-ready dicts.

Implemented laws: a user's own law (``law = "user"``, :mod:`shapeverify.user_law`),
Eq. (4.3) (``law = "4.3"``), Eq. (4.8) with immobile (failed) robots
(``law = "4.8"``; a robot is immobile from its ``at_time``, which is what "‖v_j‖ = 0" tells
its neighbours) and Eq. (5.3) (``law = "5.3"``).  A ``[[schedule]]`` switches the boundary
at given times (Fig. 4.11), and the hybrid controller of Fig. 4.13 (``law = "hybrid"``)
switches each robot once to φ̂ of Eqs. (4.11)–(4.12) when it senses a failed robot near
∂S.  The result type, d_ij and the start checks live in :mod:`shapeverify.team`, shared
with the generated-C backend (:mod:`shapeverify.fastsim`).
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from .boundaries import Boundary, Workspace
from .controllers import Law43, Law53
from .errors import ModelError, ScenarioError
from .navigation import ShapeModel
from .scenario import Scenario, horizon
from .team import (
    SimResult,
    assumption_warnings,
    check_start,
    energy_function,
    graph_slots,
    min_gap,
)
from .user_law import describe
from .vehicles import Carrier


def neighbour_indices(P: np.ndarray, R: float, K: int) -> tuple[np.ndarray, np.ndarray]:
    """Indices (N, K) of up to K nearest neighbours within R (−1 = none), and the mask."""
    n = len(P)
    if n < 2:
        return np.full((n, K), -1), np.zeros((n, K))
    tree = cKDTree(P)
    k = min(K + 1, n)
    dist, idx = tree.query(P, k=k, distance_upper_bound=R)
    dist, idx = dist[:, 1:], idx[:, 1:]  # drop self
    ok = np.isfinite(dist)
    idx = np.where(ok, idx, -1)
    if idx.shape[1] < K:
        pad = K - idx.shape[1]
        idx = np.hstack([idx, np.full((n, pad), -1)])
        ok = np.hstack([ok, np.zeros((n, pad), dtype=bool)])
    return idx, ok.astype(float)


#: Empty neighbour slots are placed this far from their robot: every pair term is then
#: finite (and multiplied by a zero mask), so no 0·∞ = NaN can arise.
FAR = 1.0e6


def _padded(P: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    safe = np.where(idx >= 0, idx, 0)
    Qx = np.where(idx >= 0, P[safe, 0], P[:, 0:1] + FAR)
    Qy = np.where(idx >= 0, P[safe, 1], P[:, 1:2] + FAR)
    return Qx, Qy


class Team43:
    def __init__(self, sc: Scenario, b: Boundary, ws: Workspace, K: int) -> None:
        c = sc.controller
        self.law = Law43(
            b, ws, K=K, p1=c.p1, sigma=c.sigma, clockwise=c.clockwise, theta_order=c.theta_order
        )
        self.f = self.law.team_function()
        self.pt = self.law.phi_theta_function()
        self.K = K
        self.radii = np.full(sc.robots.count, float(sc.robots.radius))
        R = (
            sc.robots.influence_range
            if sc.robots.influence_range is not None
            else 4 * float(sc.robots.radius)
        )
        self.R = float(R)
        gain = float(sc.simulation.get("gain", 1.0))
        self.p = np.array([float(c.t1), float(c.t2), gain])
        self._maps: dict[Any, Any] = {}

    def rates(self, P: np.ndarray, idx: np.ndarray, mask: np.ndarray) -> np.ndarray:
        n = len(P)
        if n not in self._maps:
            self._maps[n] = (self.f.map(n, "thread", 2), self.pt.map(n, "thread", 2))
        F, PT = self._maps[n]
        safe = np.where(idx >= 0, idx, 0)
        Qx, Qy = _padded(P, idx)
        rj = self.radii[safe]
        ph, th = PT(P.T)  # φ_j, θ_j once per robot, shared by its neighbours
        ph, th = np.asarray(ph).ravel(), np.asarray(th).ravel()
        u = F(
            P.T,
            Qx.T,
            Qy.T,
            ph[safe].T,
            th[safe].T,
            mask.T,
            rj.T,
            self.radii[None, :],
            np.repeat(self.p[:, None], n, axis=1),
        )
        return np.asarray(u).T


class _TeamHybrid(Team43):
    """The hybrid controller of Fig. 4.13: controller I (Eq. (4.3) with φ, ψ) until a robot
    first senses an immobile neighbour in close proximity of ∂S (first-order distance
    |γ|/‖∇γ‖ ≤ R, the influence range), then controller II (Eq. (4.3) with φ̂, ψ̂ of
    Eqs. (4.11)–(4.12) about that robot) for good: the switch happens once."""

    def __init__(self, sc: Scenario, b: Boundary, ws: Workspace, K: int) -> None:
        super().__init__(sc, b, ws, K)
        from .controllers import HatModel, LawHat

        c = sc.controller
        self.boundary = b
        hm = HatModel(
            b, ws, float(c.a), float(c.b), float(c.c_hat), float(c.d), float(c.kappa),
            form=c.phi_hat_form, orientation=c.psi_hat_orientation,
        )  # fmt: skip
        self.fhat = LawHat(hm, K=K, p1=c.p1, sigma=c.sigma, theta_order=c.theta_order).function()
        n = sc.robots.count
        self.switched = np.zeros(n, dtype=bool)
        self.failed_at = np.zeros((n, 3))

    def update_modes(
        self, P: np.ndarray, idx: np.ndarray, mask: np.ndarray, live: np.ndarray, t: float
    ) -> list[dict[str, Any]]:
        from .controllers import near_boundary

        events = []
        for i in np.nonzero(live & ~self.switched)[0]:
            for j in idx[i][(idx[i] >= 0) & (mask[i] > 0)]:
                if live[j] or np.hypot(*(P[j] - P[i])) - self.radii[i] - self.radii[j] > self.R:
                    continue
                near, dist = near_boundary(self.boundary, (float(P[j, 0]), float(P[j, 1])), self.R)
                if near:
                    self.switched[i] = True
                    self.failed_at[i] = [P[j, 0], P[j, 1], self.radii[j]]
                    events.append(
                        {
                            "kind": "switch",
                            "t": t,
                            "robots": [int(i), int(j)],
                            "message": f"robot {i} senses failed robot {j} "
                            f"({dist:.3g} from ∂S) at t = {t:.4g} and switches to φ̂",
                        }
                    )
                    break
        return events

    def rates(self, P: np.ndarray, idx: np.ndarray, mask: np.ndarray) -> np.ndarray:
        U = super().rates(P, idx, mask)
        sw = np.nonzero(self.switched)[0]
        if len(sw):
            Qx, Qy = _padded(P, idx)
            safe = np.where(idx >= 0, idx, 0)
            F = self.fhat.map(len(sw), "serial")
            uh = F(
                P[sw].T,
                Qx[sw].T,
                Qy[sw].T,
                mask[sw].T,
                self.radii[safe[sw]].T,
                self.radii[sw][None, :],
                self.failed_at[sw].T,
                np.repeat(self.p[:, None], len(sw), axis=1),
            )[0]
            U[sw] = np.asarray(uh).T
        return U


def _have_cc() -> bool:
    import shutil

    return shutil.which("gcc") is not None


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
    generated C controller and team integrator (:mod:`shapeverify.fastsim`); ``threads``
    caps its threads (default: the free cores, and one thread below
    :data:`shapeverify.fastsim.PAR_MIN` robots).  Results do not depend on ``threads``."""
    import sympy as sp

    if backend not in ("casadi", "c", "auto"):
        raise ScenarioError(f"backend must be 'casadi', 'c' or 'auto', got {backend!r}")
    from .fastsim import SUPPORTED

    vehicle = sc.vehicle.model
    if backend == "c" and vehicle != "point":
        raise ScenarioError(
            f"{sc.meta.name}: the c backend integrates point robots (Eq. (2.1)); "
            f"vehicle.model = {vehicle!r} runs on --backend casadi (auto picks it)"
        )
    if backend == "c" or (
        backend == "auto" and sc.controller.law in SUPPORTED and vehicle == "point" and _have_cc()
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
    integ = simcfg.get("integrator", "rk4")
    if integ not in ("rk4", "cvodes"):
        raise ScenarioError(
            f"{sc.meta.name}: simulation.integrator must be 'rk4' or 'cvodes', got {integ!r}"
        )
    if integ == "cvodes" and law != "5.3":
        raise ScenarioError(
            f"{sc.meta.name}: CVODES is offered for the smooth second-order field of Eq. (5.3); "
            "the first-order laws switch priorities between steps, and user laws run on "
            "RK4 — use integrator = 'rk4'"
        )
    xs, ys = sp.Symbol("x", real=True), sp.Symbol("y", real=True)
    state: dict[str, Any] = {}

    def use_boundary(bb: Boundary) -> None:
        model = ShapeModel(bb, ws)
        state["gamma_np"] = sp.lambdify((xs, ys), bb.gamma, "numpy")
        state["phi_np"] = sp.lambdify((xs, ys), model.phi, "numpy")
        state["curve"] = np.vstack(bb.curves(1500))
        state["ctree"] = cKDTree(state["curve"])
        if law == "user":
            state["team"] = _TeamUser(sc, bb, K)
        elif second:
            state["team"] = _Team53(sc, bb, K)
        elif law == "4.8":
            state["team"] = Team48(sc, bb, ws, K)
        elif law == "hybrid":
            state["team"] = _TeamHybrid(sc, bb, ws, K)
        else:
            state["team"] = Team43(sc, bb, ws, K)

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
        ok = live(t)
        with np.errstate(all="ignore"):
            met["V"].append(float(np.sum(state["phi_np"](P[ok, 0], P[ok, 1]))))
            g = np.asarray(state["gamma_np"](P[:, 0], P[:, 1]), dtype=float)
        met["E"].append(energy(P, V, g) if energy is not None else float("nan"))
        met["min_gap"].append(min_gap(P, radii)[0])
        curve = state["curve"]
        d, k = state["ctree"].query(P[ok])
        met["max_dist_to_boundary"].append(float(np.max(d)) if len(d) else 0.0)
        tang = curve[(k + 1) % len(curve)] - curve[(k - 1) % len(curve)]
        tang /= np.linalg.norm(tang, axis=1)[:, None] + 1e-15
        vel = (V if second else U)[ok]
        met["mean_tangential_speed"].append(
            float(np.mean(np.sum(vel * tang, axis=1))) if len(vel) else 0.0
        )

    def deriv(
        P: np.ndarray, V: np.ndarray, Z: np.ndarray, nb: Any, t: float, count: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        team = state["team"]
        if second:
            return V, team.accel(P, V, nb), Z
        if law == "4.8":
            U = team.rates(P, *nb, immobile=~live(t))
        else:
            U = team.rates(P, *nb)
        U[~live(t)] = 0.0  # failed robots do not move
        Pd, Zd = carrier.apply(P, Z, U, live(t), count)
        return Pd, np.zeros_like(P), Zd

    def neighbours(P: np.ndarray) -> Any:
        team = state["team"]
        if second or law == "user":
            return team.neighbours(P)
        return neighbour_indices(P, team.R + 2 * float(radii.max()), K)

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
        if law == "hybrid":
            events.extend(state["team"].update_modes(P, *nb, live(t), t))
        if second and simcfg.get("integrator", "rk4") == "cvodes":
            Pn, Vn = state["team"].cvodes_step(P, V, nb, h)
            gap, pair = min_gap(Pn, radii)
            if gap <= 0 or not np.all(np.isfinite(Pn)):
                events.append(
                    {
                        "kind": "contact",
                        "t": t,
                        "robots": list(pair) if pair else None,
                        "d_ij": gap,
                        "message": f"contact d_ij = {gap:.3g} ≤ 0 between robots {pair} within "
                        f"[{t:.4g}, {t + h:.4g}] (CVODES): a safety violation",
                    }
                )
                break
            P, V, t, steps = Pn, Vn, t + h, steps + 1
            converged_at = after_step(P, V, Z, nb, t, steps, converged_at)
            continue
        # k1 does not depend on h: evaluated once per step, and the vehicle commands
        # (saturations) are counted there
        k1p, k1v, k1z = deriv(P, V, Z, nb, t, count=True)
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
                break
            h /= 2
        else:
            kind = "contact" if pair is not None else "non-finite state"
            events.append(
                {
                    "kind": kind,
                    "t": t,
                    "robots": list(pair) if pair else None,
                    "d_ij": gap,
                    "message": (
                        f"contact d_ij = {gap:.3g} ≤ 0 between robots {pair} at "
                        f"t = {t:.4g}: a safety violation"
                        if pair is not None
                        else f"the state became non-finite at t = {t:.4g} even with dt = {h:.2g}"
                    ),
                }
            )
            stop = True
            break
        P, V, Z, t, steps = Pn, Vn, Zn, t + h, steps + 1
        converged_at = after_step(P, V, Z, nb, t, steps, converged_at)
    c = sc.controller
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
        {
            "backend": "casadi",
            "t_final": T,
            "dt": h0,
            "warnings": warnings,
            "K": K,
            "record_every": record_every,
            "gain": float(simcfg.get("gain", 1.0)),
            "converge_tol": tol,
            "sigma": c.sigma if law not in ("5.3", "user") else None,
            "theta_order": c.theta_order if law not in ("5.3", "user") else None,
            "user_law": describe(c.user) if c.user is not None else None,
            "beta": c.beta if law == "4.8" else None,
            "nbar": c.nbar if law == "4.8" else None,
            "failed": [int(f.index) for f in sc.failed],
            "vehicle": carrier.summary(),
        },
        headings=np.array(headings) if carrier.nz else None,
    )


class Team48(Team43):
    def __init__(self, sc: Scenario, b: Boundary, ws: Workspace, K: int) -> None:
        super().__init__(sc, b, ws, K)
        c = sc.controller
        from .controllers import Law48

        self.law48 = Law48(
            b, ws, K=K, p1=c.p1, sigma=c.sigma, theta_order=c.theta_order, beta=c.beta, nbar=c.nbar
        )
        self.f48 = self.law48.team_function()
        self.p48 = np.array([float(c.t1), float(c.t2), self.p[2], float(c.p2)])

    def rates(
        self,
        P: np.ndarray,
        idx: np.ndarray,
        mask: np.ndarray,  # type: ignore[override]
        immobile: np.ndarray | None = None,
    ) -> np.ndarray:
        n = len(P)
        key = ("48", n)
        if key not in self._maps:
            self._maps[key] = (self.f48.map(n, "thread", 2), self.pt.map(n, "thread", 2))
        F, PT = self._maps[key]
        safe = np.where(idx >= 0, idx, 0)
        Qx, Qy = _padded(P, idx)
        ph, th = PT(P.T)
        ph, th = np.asarray(ph).ravel(), np.asarray(th).ravel()
        imm = (immobile if immobile is not None else np.zeros(n, dtype=bool))[safe] & (idx >= 0)
        u = F(
            P.T,
            Qx.T,
            Qy.T,
            ph[safe].T,
            th[safe].T,
            mask.T,
            imm.astype(float).T,
            self.radii[safe].T,
            self.radii[None, :],
            np.repeat(self.p48[:, None], n, axis=1),
        )
        return np.asarray(u).T


class _TeamUser:
    """A user law (:mod:`shapeverify.user_law`): the neighbours within the influence range
    (first order) or sensing range (second order), centre to centre, at most K."""

    def __init__(self, sc: Scenario, b: Boundary, K: int) -> None:
        self.law = sc.user_law(b)
        self.f = self.law.function(K)
        self.K = K
        r = float(sc.robots.radius)
        rng = sc.robots.influence_range if self.law.order == 1 else sc.robots.sensing_range
        self.R = float(rng if rng is not None else 4 * r)
        self.radii = np.full(sc.robots.count, r)
        self.p = np.array(self.law.parameter_vector())
        self._maps: dict[Any, Any] = {}

    def neighbours(self, P: np.ndarray) -> Any:
        return neighbour_indices(P, self.R, self.K)

    def _eval(self, P: np.ndarray, V: np.ndarray, nb: Any) -> np.ndarray:
        idx, mask = nb
        n = len(P)
        if n not in self._maps:
            self._maps[n] = self.f.map(n, "serial")
        Qx, Qy = _padded(P, idx)
        rj = self.radii[np.where(idx >= 0, idx, 0)]
        u = self._maps[n](
            P.T, V.T, Qx.T, Qy.T, mask.T, rj.T, self.radii[None, :],
            np.repeat(self.p[:, None], n, axis=1),
        )  # fmt: skip
        return np.asarray(u).T

    def rates(self, P: np.ndarray, idx: np.ndarray, mask: np.ndarray) -> np.ndarray:
        return self._eval(P, np.zeros_like(P), (idx, mask))

    def accel(self, P: np.ndarray, V: np.ndarray, nb: Any) -> np.ndarray:
        return self._eval(P, V, nb)


class _Team53:
    def __init__(self, sc: Scenario, b: Boundary, K: int) -> None:
        c = sc.controller
        rep = c.interaction in ("5.4", "sum")
        att = c.interaction in ("5.5", "sum")
        self.law = Law53(b, KR=K, KA=2, k1=c.k1, k2=c.k2, repulsive=rep, attractive=att)
        self.f = self.law.function()
        self.K = K
        self.R = float(sc.robots.sensing_range or float(c.delta) * 2)
        self.p = np.array([float(c.c), float(c.Delta)])
        n = sc.robots.count
        self.A = graph_slots(sc, n, 2) if att else np.full((n, 2), -1)
        self.amask = (self.A >= 0).astype(float)
        self._maps: dict[Any, Any] = {}

    def neighbours(self, P: np.ndarray) -> Any:
        return neighbour_indices(P, self.R, self.K)

    def cvodes_step(
        self, P: np.ndarray, V: np.ndarray, nb: Any, h: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """One macro step of length h with CVODES (adaptive BDF, rtol = atol = 1e-9) on the
        whole team, the neighbour sets of the step's start held over it: neighbour
        coordinates are a selection matrix times the state, so the ODE is smooth in x."""
        import casadi as ca

        idx, mask = nb
        n, K, KA = len(P), self.K, self.A.shape[1]
        key = ("cvodes", n, h)
        if key not in self._maps:
            F = self.f.map(n, "serial")
            x = ca.MX.sym("x", 4 * n)
            sizes = [n * K * n, n * K, n * K, n * K, n * KA * n, n * KA, n * KA, n * KA, 2]
            pv = ca.MX.sym("p", sum(sizes))
            parts, o = [], 0
            for sz in sizes:
                parts.append(pv[o : o + sz])
                o += sz
            Sr, ox, oy, rm, Sa, ax, ay, am, pp = parts
            Px, Py, Vx, Vy = x[0:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n :]
            Srm, Sam = ca.reshape(Sr, n * K, n), ca.reshape(Sa, n * KA, n)
            Rx = ca.reshape(ca.mtimes(Srm, Px) + ox, K, n)
            Ry = ca.reshape(ca.mtimes(Srm, Py) + oy, K, n)
            Ax = ca.reshape(ca.mtimes(Sam, Px) + ax, KA, n)
            Ay = ca.reshape(ca.mtimes(Sam, Py) + ay, KA, n)
            U = F(ca.vertcat(Px.T, Py.T), ca.vertcat(Vx.T, Vy.T), Rx, Ry, ca.reshape(rm, K, n),
                  Ax, Ay, ca.reshape(am, KA, n), ca.repmat(pp, 1, n))  # fmt: skip
            ode = ca.vertcat(Vx, Vy, U[0, :].T, U[1, :].T)
            self._maps[key] = ca.integrator(
                "team53", "cvodes", {"x": x, "p": pv, "ode": ode}, 0.0, h,
                {"abstol": 1e-9, "reltol": 1e-9, "linear_multistep_method": "adams",
                 "nonlinear_solver_iteration": "functional"},
            )  # fmt: skip

        def select(ix: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
            S = np.zeros((n * k, n))
            off = np.full((2, n * k), FAR)
            rows = np.arange(n * k)
            flat = ix.reshape(-1)
            ok = flat >= 0
            S[rows[ok], flat[ok]] = 1.0
            off[:, ok] = 0.0
            return S.reshape(-1, order="F"), off[0], off[1]

        sr_, ox_, oy_ = select(idx, K)
        sa_, ax_, ay_ = select(self.A, KA)
        pval = np.concatenate(
            [sr_, ox_, oy_, mask.reshape(-1), sa_, ax_, ay_, self.amask.reshape(-1), self.p]
        )
        x0 = np.concatenate([P[:, 0], P[:, 1], V[:, 0], V[:, 1]])
        xf = np.asarray(self._maps[key](x0=x0, p=pval)["xf"]).ravel()
        return np.c_[xf[:n], xf[n : 2 * n]], np.c_[xf[2 * n : 3 * n], xf[3 * n :]]

    def accel(self, P: np.ndarray, V: np.ndarray, nb: Any) -> np.ndarray:
        idx, mask = nb
        n = len(P)
        if n not in self._maps:
            self._maps[n] = self.f.map(n, "serial")
        Rx, Ry = _padded(P, idx)
        Ax, Ay = _padded(P, self.A)
        u = self._maps[n](
            P.T,
            V.T,
            Rx.T,
            Ry.T,
            mask.T,
            Ax.T,
            Ay.T,
            self.amask.T,
            np.repeat(self.p[:, None], n, axis=1),
        )
        return np.asarray(u).T


def plot_run(res: SimResult, sc: Scenario, out: Path) -> Path:
    """Draw :func:`run_figure` and save it to ``out`` (PNG); returns ``out``."""
    import matplotlib.pyplot as plt

    fig = run_figure(res, sc)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out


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
    ax.set_aspect("equal")
    model = f", {veh['model']} vehicles" if veh.get("model", "point") != "point" else ""
    label = {"user": "user law", "hybrid": "hybrid (Fig. 4.13)"}.get(res.law, f"Eq. ({res.law})")
    fig_txt = f" ({sc.meta.figure})" if sc.meta.figure else ""
    ax.set_title(f"{sc.meta.name}{fig_txt}: {label}{model}", fontsize=10)
    for k, (key, label) in enumerate(
        (
            ("V", "V (Eq. 4.9)" if res.law == "4.3" else "V"),
            ("min_gap", "min d_ij"),
            ("max_dist_to_boundary", "max distance to ∂S"),
        )
    ):
        a2 = fig.add_subplot(3, 2, 2 * (k + 1))
        if res.law == "5.3" and key == "V":
            key, label = "E", "E (Eq. 5.8, each edge once)"
        a2.plot(res.t, res.metrics[key], lw=1.2)
        a2.set_ylabel(label, fontsize=8)
        a2.grid(alpha=0.3)
        if k == 2:
            a2.set_xlabel("t", fontsize=8)
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    fig.tight_layout()
    del plt
    return fig


def animate_run(res: SimResult, sc: Scenario, out: Path, frames: int = 120, fps: int = 15) -> Path:
    """An animated GIF of the run: boundary, robot disks and short trails."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    b = sc.build_boundary()
    r = float(sc.robots.radius)
    tr = res.traj
    idx = np.unique(np.linspace(0, len(tr) - 1, min(frames, len(tr))).astype(int))
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    for c in b.curves(600):
        ax.plot(np.r_[c[:, 0], c[0, 0]], np.r_[c[:, 1], c[0, 1]], "k--", lw=1)
    lo, hi = tr.reshape(-1, 2).min(axis=0) - 2 * r, tr.reshape(-1, 2).max(axis=0) + 2 * r
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    disks = [Circle(tuple(tr[0, i]), r, fill=False, color="tab:red") for i in range(tr.shape[1])]
    for dsk in disks:
        ax.add_patch(dsk)
    trails = [
        ax.plot([], [], "-", lw=0.8, color="tab:blue", alpha=0.6)[0] for _ in range(tr.shape[1])
    ]
    title = ax.set_title("")

    def draw(k: int):
        f = idx[k]
        for i, (dsk, ln) in enumerate(zip(disks, trails, strict=True)):
            dsk.center = tuple(tr[f, i])
            a = max(0, f - 30)
            ln.set_data(tr[a : f + 1, i, 0], tr[a : f + 1, i, 1])
        title.set_text(f"{sc.meta.name}: t = {res.t[f]:.4g}")
        return [*disks, *trails, title]

    anim = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    anim.save(out, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return out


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
