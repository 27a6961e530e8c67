"""Distance of each robot to the boundary it is steering to: ∂S, or ∂Ŝ of Eq. (4.11) for a
robot that has switched to controller II of Fig. 4.13.

Both simulation backends report "the largest distance to ∂S" and the team's mean speed
along it; with the hybrid controller a robot that has switched settles on ∂Ŝ (the star
bent round the failed robot), so measuring it against ∂S would never report convergence
(Fig. 4.14).  ∂Ŝ = {γ̂ = 0} is sampled once per failed robot: along rays from the star's
centre, the outermost sign change of γ̂ on a fine radial grid, refined by bisection.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import sympy as sp
from scipy.spatial import cKDTree

from .model.boundaries import Boundary, Workspace, X, Y

N_RAYS = 1440
N_RADII = 1200


class BoundaryDistance:
    """Nearest points of ∂S (and of each ∂Ŝ met) for a team's positions.

    Parameters
    ----------
    boundary, ws:
        ∂S and W.
    hat_gamma:
        γ̂(x, y, x_f, y_f, r_f) of Eq. (4.11) as a sympy expression in :data:`X`,
        :data:`Y` and the three failed-robot symbols ``hat_symbols`` (hybrid runs only).
    """

    def __init__(
        self,
        boundary: Boundary,
        ws: Workspace,
        hat_gamma: sp.Expr | None = None,
        hat_symbols: tuple[sp.Symbol, sp.Symbol, sp.Symbol] | None = None,
    ) -> None:
        self.boundary = boundary
        self.R0 = float(ws.R0)
        self.curve = np.vstack(boundary.curves(1500))
        self.tree = cKDTree(self.curve)
        self._hat_np = (
            sp.lambdify((X, Y, *hat_symbols), hat_gamma, "numpy")
            if hat_gamma is not None and hat_symbols is not None
            else None
        )
        self._hats: dict[tuple[float, float, float], tuple[np.ndarray, Any]] = {}

    @staticmethod
    def for_scenario(sc: Any, boundary: Boundary, ws: Workspace) -> BoundaryDistance:
        """The distances of a scenario's run: with the hybrid controller (Fig. 4.13) also
        to ∂Ŝ of the scenario's φ̂ (:meth:`shapeverify.model.hat.HatModel.of_scenario`)."""
        if sc.controller.law != "hybrid":
            return BoundaryDistance(boundary, ws)
        from .model.hat import RF, XF, YF, HatModel

        hm = HatModel.of_scenario(sc, boundary, ws)
        return BoundaryDistance(boundary, ws, hm.gamma, (XF, YF, RF))

    @property
    def has_hat(self) -> bool:
        """True when switched robots are measured against ∂Ŝ (a hybrid run)."""
        return self._hat_np is not None

    def hat_curve(self, failed: tuple[float, float, float]) -> np.ndarray:
        """Sampled ∂Ŝ about a failed robot (x_f, y_f, r_f): on each ray the outermost
        point where γ̂ changes sign (γ̂ > 0 inside Ŝ), bisected to 1e-9 of R0."""
        return self._hat(failed)[0]

    def _hat(self, failed: tuple[float, float, float]) -> tuple[np.ndarray, Any]:
        key = tuple(float(v) for v in failed)
        if key in self._hats:
            return self._hats[key]
        assert self._hat_np is not None
        g = self._hat_np
        cx, cy = (float(c) for c in self.boundary.center)
        th = np.linspace(0.0, 2 * np.pi, N_RAYS, endpoint=False)
        rr = np.linspace(self.R0 * 1e-3, self.R0, N_RADII)
        dx, dy = np.cos(th)[:, None], np.sin(th)[:, None]
        with np.errstate(all="ignore"):
            val = g(cx + rr[None, :] * dx, cy + rr[None, :] * dy, *key)
        inside = np.isfinite(val) & (val > 0)
        # the outermost inside sample of each ray, bisected (all rays at once) against the
        # next sample outward; rays inside up to ∂W, or never inside, have no crossing
        has = inside.any(axis=1)
        last = N_RADII - 1 - np.argmax(inside[:, ::-1], axis=1)
        ok = has & (last < N_RADII - 1)
        lo, hi = rr[last[ok]], rr[last[ok] + 1]
        ux, uy = dx[ok, 0], dy[ok, 0]
        for _ in range(40):
            mid = 0.5 * (lo + hi)
            with np.errstate(all="ignore"):
                v = g(cx + mid * ux, cy + mid * uy, *key)
            good = np.isfinite(v) & (v > 0)
            lo = np.where(good, mid, lo)
            hi = np.where(good, hi, mid)
        pts = np.column_stack([cx + lo * ux, cy + lo * uy])
        curve = pts if len(pts) else self.curve
        self._hats[key] = (curve, cKDTree(curve))
        return self._hats[key]

    def nearest(
        self, P: np.ndarray, switched_to: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Distances of the robots ``P`` (m, 2) to their boundary and the unit tangents
        there.  ``switched_to`` (m, 3): the failed robot (x_f, y_f, r_f) a robot switched
        about, NaN for a robot still on controller I."""
        d, k = self.tree.query(P) if len(P) else (np.zeros(0), np.zeros(0, dtype=int))
        tang = _tangents(self.curve, np.asarray(k, dtype=int))
        if switched_to is not None and self._hat_np is not None and len(P):
            sw = np.nonzero(np.all(np.isfinite(switched_to), axis=1))[0]
            for key in {tuple(r) for r in switched_to[sw]}:
                rows = sw[np.all(switched_to[sw] == key, axis=1)]
                curve, tree = self._hat(key)
                dh, kh = tree.query(P[rows])
                d[rows] = dh
                tang[rows] = _tangents(curve, np.asarray(kh, dtype=int))
        return np.asarray(d, dtype=float), tang


def _tangents(curve: np.ndarray, k: np.ndarray) -> np.ndarray:
    t = curve[(k + 1) % len(curve)] - curve[(k - 1) % len(curve)]
    return t / (np.linalg.norm(t, axis=1)[:, None] + 1e-15)
