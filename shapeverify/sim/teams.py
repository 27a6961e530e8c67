"""The team evaluator of the CasADi backend: a law's CasADi function of one robot mapped
over the team (``Function.map``), the neighbour search (cKDTree, K nearest within the
range) and the per-step mode updates of the switch (Fig. 4.13).

Every law runs as data: a built-in law of the seed (Eqs. (4.3), (4.8), (5.3), Fig. 4.13)
is first written as the equivalent user law by :func:`shapeverify.laws_as_data.as_data`
(:func:`team_for`), so one evaluator, :class:`TeamUser`, integrates them all.
:mod:`shapeverify.sim.simulate` integrates it; :mod:`shapeverify.engine.dynamic` re-uses
it for its independent re-integration.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ..model.boundaries import Boundary
from ..model.hat import near_boundary
from ..scenario import Scenario
from .team import (
    graph_slots,
)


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


def _immobile_slots(immobile: np.ndarray | None, idx: np.ndarray, n: int) -> np.ndarray:
    """Per neighbour slot, whether it holds a failed (immobile) robot (False if empty)."""
    safe = np.where(idx >= 0, idx, 0)
    return (immobile if immobile is not None else np.zeros(n, dtype=bool))[safe] & (idx >= 0)


def latch_failed(
    boundary: Boundary,
    P: np.ndarray,
    idx: np.ndarray,
    mask: np.ndarray,
    live: np.ndarray,
    t: float,
    switched: np.ndarray,
    failed_at: np.ndarray,
    radii: np.ndarray,
    reach: float,
) -> list[dict[str, Any]]:
    """Fig. 4.13's switch: each live robot not yet switched latches the first sensed,
    failed neighbour within ``reach`` of it (gap d_ij) that lies within ``reach`` of ∂S
    (first-order distance), in slot order, and switches for good (``switched`` and
    ``failed_at`` = (x_f, y_f, r_f) updated in place).  Returns the switch events."""
    events = []
    for i in np.nonzero(live & ~switched)[0]:
        for j in idx[i][(idx[i] >= 0) & (mask[i] > 0)]:
            if live[j] or np.hypot(*(P[j] - P[i])) - radii[i] - radii[j] > reach:
                continue
            near, dist = near_boundary(boundary, (float(P[j, 0]), float(P[j, 1])), reach)
            if near:
                switched[i] = True
                failed_at[i] = [P[j, 0], P[j, 1], radii[j]]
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


class TeamUser:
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
        n = sc.robots.count
        # the desired graph G^d of the graph pair term (Eq. (5.3)'s A^d_ij), 2 slots
        self.A = graph_slots(sc, n, 2) if self.law.has_graph_pair else np.full((n, 2), -1)
        self.amask = (self.A >= 0).astype(float)
        self._maps: dict[Any, Any] = {}
        # the switch of Fig. 4.13 (a law with [controller.user.switched])
        self.switches = self.law.has_switch
        self.boundary = b
        self.switched = np.zeros(n, dtype=bool)
        self.failed_at = np.zeros((n, 3))

    def neighbours(self, P: np.ndarray) -> Any:
        return neighbour_indices(P, self.R, self.K)

    def update_modes(
        self, P: np.ndarray, idx: np.ndarray, mask: np.ndarray, live: np.ndarray, t: float
    ) -> list[dict[str, Any]]:
        if not self.switches:
            return []
        return latch_failed(
            self.boundary, P, idx, mask, live, t, self.switched, self.failed_at, self.radii,
            self.law.reach,
        )  # fmt: skip

    def _eval(
        self, P: np.ndarray, V: np.ndarray, nb: Any, immobile: np.ndarray | None = None
    ) -> np.ndarray:
        idx, mask = nb
        n = len(P)
        if n not in self._maps:
            self._maps[n] = self.f.map(n, "serial")
        Qx, Qy = _padded(P, idx)
        safe = np.where(idx >= 0, idx, 0)
        rj = self.radii[safe]
        imm = _immobile_slots(immobile, idx, n)
        Ax, Ay = _padded(P, self.A)
        ar = self.radii[np.where(self.A >= 0, self.A, 0)]
        z = np.c_[self.switched.astype(float), self.failed_at]
        u = self._maps[n](
            P.T, V.T, Qx.T, Qy.T, mask.T, imm.astype(float).T, rj.T, Ax.T, Ay.T,
            self.amask.T, ar.T, self.radii[None, :], z.T, np.repeat(self.p[:, None], n, axis=1),
        )  # fmt: skip
        return np.asarray(u).T

    def rates(
        self,
        P: np.ndarray,
        idx: np.ndarray,
        mask: np.ndarray,
        immobile: np.ndarray | None = None,
    ) -> np.ndarray:
        """q̇ of a first-order law; ``immobile`` flags the failed robots (immobile_j)."""
        return self._eval(P, np.zeros_like(P), (idx, mask), immobile)

    def accel(
        self, P: np.ndarray, V: np.ndarray, nb: Any, immobile: np.ndarray | None = None
    ) -> np.ndarray:
        return self._eval(P, V, nb, immobile)

    def cvodes_step(
        self, P: np.ndarray, V: np.ndarray, nb: Any, h: float, immobile: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """One macro step of length h of a second-order law with CVODES (Adams, rtol =
        atol = 1e-9) on the whole team, the neighbour sets of the step's start held over
        it: the neighbours' coordinates are a selection matrix times the state, so the
        ODE is smooth in x; every other input (masks, radii, flags, parameters) is a
        parameter of the step.  Failed robots (``immobile``) do not move."""
        import casadi as ca

        idx, mask = nb
        n, K, KA = len(P), self.K, self.A.shape[1]
        key = ("cvodes", n, h)
        if key not in self._maps:
            F = self.f.map(n, "serial")
            x = ca.MX.sym("x", 4 * n)
            # selection matrices and offsets of the K and KA slots, then the constants
            sizes = [n * K * n, n * K, n * K, n * KA * n, n * KA, n * KA]
            const = {"mask": K, "imm": K, "rj": K, "amask": KA, "ar": KA, "ri": 1, "z": 4,
                     "p": len(self.p), "live": 1}  # fmt: skip
            sizes += [n * w for w in const.values()]
            pv = ca.MX.sym("p", sum(sizes))
            parts, o = [], 0
            for sz in sizes:
                parts.append(pv[o : o + sz])
                o += sz
            Sr, ox, oy, Sa, ax, ay = parts[:6]
            cst = {
                k: ca.reshape(v, w, n) for (k, w), v in zip(const.items(), parts[6:], strict=True)
            }
            Px, Py, Vx, Vy = x[0:n], x[n : 2 * n], x[2 * n : 3 * n], x[3 * n :]
            Srm, Sam = ca.reshape(Sr, n * K, n), ca.reshape(Sa, n * KA, n)
            Qx = ca.reshape(ca.mtimes(Srm, Px) + ox, K, n)
            Qy = ca.reshape(ca.mtimes(Srm, Py) + oy, K, n)
            Ax = ca.reshape(ca.mtimes(Sam, Px) + ax, KA, n)
            Ay = ca.reshape(ca.mtimes(Sam, Py) + ay, KA, n)
            U = F(ca.vertcat(Px.T, Py.T), ca.vertcat(Vx.T, Vy.T), Qx, Qy, cst["mask"],
                  cst["imm"], cst["rj"], Ax, Ay, cst["amask"], cst["ar"], cst["ri"], cst["z"],
                  cst["p"])  # fmt: skip
            live = cst["live"].T
            ode = ca.vertcat(Vx * live, Vy * live, U[0, :].T * live, U[1, :].T * live)
            self._maps[key] = ca.integrator(
                "team_cvodes", "cvodes", {"x": x, "p": pv, "ode": ode}, 0.0, h,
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
        safe = np.where(idx >= 0, idx, 0)
        imm = _immobile_slots(immobile, idx, n).astype(float)
        ar = self.radii[np.where(self.A >= 0, self.A, 0)]
        z = np.c_[self.switched.astype(float), self.failed_at]
        live = np.ones(n) if immobile is None else (~immobile).astype(float)
        consts = [mask, imm, self.radii[safe], self.amask, ar, self.radii[:, None], z,
                  np.repeat(self.p[None, :], n, axis=0), live[:, None]]  # fmt: skip
        pval = np.concatenate(
            [sr_, ox_, oy_, sa_, ax_, ay_, *(np.asarray(c, float).reshape(-1) for c in consts)]
        )
        x0 = np.concatenate([P[:, 0], P[:, 1], V[:, 0], V[:, 1]])
        xf = np.asarray(self._maps[key](x0=x0, p=pval)["xf"]).ravel()
        return np.c_[xf[:n], xf[n : 2 * n]], np.c_[xf[2 * n : 3 * n], xf[3 * n :]]


def team_for(sc: Scenario, b: Boundary, K: int) -> TeamUser:
    """The team evaluator of a scenario's law: a user law as written, a built-in law of the
    seed as its data form (:func:`shapeverify.laws_as_data.as_data`)."""
    from ..laws_as_data import as_data

    return TeamUser(sc if sc.controller.law == "user" else as_data(sc), b, K)
