"""Vehicle models beyond the point robot (Sec. 2.1.2 of the seed).

The seed's controllers are written for holonomic disks, q̇ = u (Eq. (2.1)), but ran on two
kinds of real vehicle:

* **Unicycles** (the SCARABs, differential drive).  A reference point p offset by l from
  the axle centre (x, y) along the heading θ,

      p = (x + l cos θ, y + l sin θ),

  moves as ṗ = M(θ) [v, ω]ᵀ with M(θ) = [[cos θ, −l sin θ], [sin θ, l cos θ]] (the
  unnumbered equation of Sec. 2.1.2).  det M = l, so for l ≠ 0 the command
  [v, ω]ᵀ = M(θ)⁻¹ u makes ṗ = u exactly: the first-order controller drives p, and the
  whole robot (within r of its axle) stays inside the disk of radius l + r about p.
* **Fixed-speed vehicles** (the MARS2020 trucks, Secs. 2.1.2 and 3.2.1): constant speed,
  heading steered by a PI (or PID) loop towards a look-ahead waypoint along the
  controller's "descent direction".

The offset-point map, its inverse and the saturation of (v, ω) are one sympy model
(:func:`shapeverify.model.vehicles.unicycle_model`); the simulator's CasADi function and
the generated C wrapper are translated from it.  Saturation keeps the direction of ṗ:
(v, ω) is divided by α = max(1, |v|/v_max, |ω|/ω_max), so ṗ = u/α — slower, never
turned — and α > 1 is counted.  The heading loop is plain numerics (it is not an
equation of the seed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ..casadi_bridge import to_casadi
from ..expr_parser import parse_number
from ..model.vehicles import ELL, TH, UX, UY, VMAX, WMAX, unicycle_model

if TYPE_CHECKING:
    from ..scenario import Scenario

#: the inputs of the unicycle wrapper, in order (CasADi and C)
UNICYCLE_INPUTS = ("theta", "u_x", "u_y", "l", "v_max", "omega_max")
UNICYCLE_OUTPUTS = ("v", "omega", "alpha")


@cache
def unicycle_function() -> ca.Function:
    """The wrapper as a scalar CasADi function, translated from :func:`unicycle_model`:
    ``(theta, u_x, u_y, l, v_max, omega_max) -> (v, omega, alpha)``."""
    m = unicycle_model()
    syms = [ca.SX.sym(n) for n in UNICYCLE_INPUTS]
    mapping = dict(zip((TH, UX, UY, ELL, VMAX, WMAX), syms, strict=True))
    outs = [to_casadi(m[k], mapping) for k in UNICYCLE_OUTPUTS]
    return ca.Function("unicycle", syms, outs, list(UNICYCLE_INPUTS), list(UNICYCLE_OUTPUTS))


@cache
def _mapped(n: int) -> ca.Function:
    return unicycle_function().map(n)


def _num(v: object, what: str) -> float:
    """A scenario number (already validated by :mod:`shapeverify.scenario`) as a float."""
    return parse_number(v, what=what)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Unicycle:
    """Offset-point unicycle: offset l, circumscribing radius r about the axle, limits."""

    offset: float
    body_radius: float
    v_max: float
    omega_max: float

    @property
    def disk_radius(self) -> float:
        """l + r: the disk about p that contains the whole robot (Sec. 2.1.2)."""
        return self.offset + self.body_radius

    def commands(self, theta: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, ...]:
        """(v, ω, α) for headings ``theta`` (n,) and holonomic commands ``U`` (n, 2)."""
        n = len(theta)
        if n == 0:
            return np.zeros(0), np.zeros(0), np.ones(0)
        out = _mapped(n)(theta, U[:, 0], U[:, 1], self.offset, self.v_max, self.omega_max)
        return tuple(np.asarray(o, dtype=float).ravel() for o in out)

    def rates(self, theta: np.ndarray, U: np.ndarray) -> tuple[np.ndarray, ...]:
        """(ṗ (n, 2), θ̇, v, ω, α): the reference point's motion under the saturated command."""
        v, w, alpha = self.commands(theta, U)
        c, s = np.cos(theta), np.sin(theta)
        pdot = np.column_stack([v * c - self.offset * w * s, v * s + self.offset * w * c])
        return pdot, w, v, w, alpha

    def axle(self, P: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """Axle centres of robots whose reference points are ``P``."""
        return P - self.offset * np.column_stack([np.cos(theta), np.sin(theta)])


def wrap_angle(a: np.ndarray) -> np.ndarray:
    """Angles wrapped into (−π, π]."""
    return np.arctan2(np.sin(a), np.cos(a))


@dataclass(frozen=True)
class FixedSpeed:
    """A vehicle at constant speed whose heading a PI(D) loop steers towards a look-ahead
    waypoint w = q + L·u/‖u‖ along the controller's direction u (Secs. 2.1.2, 3.2.1).

    Heading error e = wrap(atan2(w − q) − θ); ω = sat(k_p e + k_i ∫e + k_d ė_f), with ė_f
    from a first-order filter of time constant τ_d (e_f' = (e − e_f)/τ_d) and conditional
    integration (∫e is frozen while ω is saturated in the direction of e: no wind-up).
    When ‖u‖ < ``u_stop`` the vehicle stops (speed 0, ω 0): the controller has nothing to
    say, so a truck parks rather than circles.
    """

    speed: float
    lookahead: float
    kp: float
    ki: float
    kd: float
    tau_d: float
    omega_max: float
    u_stop: float = 1e-9

    def waypoints(self, P: np.ndarray, U: np.ndarray) -> np.ndarray:
        """The look-ahead waypoints q + L·u/‖u‖ (q itself where ‖u‖ is below ``u_stop``)."""
        nu = np.linalg.norm(U, axis=1)
        d = np.where(nu[:, None] > self.u_stop, U / np.maximum(nu, 1e-300)[:, None], 0.0)
        return P + self.lookahead * d

    def rates(
        self, P: np.ndarray, Z: np.ndarray, U: np.ndarray, speed: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(q̇, ż, ω, saturated) for states Z = (θ, ∫e, e_f) (n, 3) and commands U (n, 2);
        ``speed`` overrides the constant speed per vehicle (0 stops it)."""
        theta, integ, ef = Z[:, 0], Z[:, 1], Z[:, 2]
        W = self.waypoints(P, U)
        dx, dy = W[:, 0] - P[:, 0], W[:, 1] - P[:, 1]
        active = np.hypot(dx, dy) > 0
        e = np.where(active, wrap_angle(np.arctan2(dy, dx) - theta), 0.0)
        de = wrap_angle(e - ef) / self.tau_d
        raw = self.kp * e + self.ki * integ + self.kd * de
        w = np.clip(raw, -self.omega_max, self.omega_max)
        sat = np.abs(raw) > self.omega_max
        grow = ~(sat & (e * raw > 0))
        v = np.full(len(P), self.speed) if speed is None else np.asarray(speed, dtype=float)
        v = np.where(active, v, 0.0)
        w = np.where(active, w, 0.0)
        qdot = np.column_stack([v * np.cos(theta), v * np.sin(theta)])
        zdot = np.column_stack([w, np.where(grow & active, e, 0.0), de])
        return qdot, zdot, w, sat & active


def initial_headings(n: int, heading: float | list[float] | None, seed: int | None) -> np.ndarray:
    """Initial headings: one angle for all, one per robot, or seeded uniform on [−π, π)."""
    if seed is not None:
        return np.random.default_rng(seed).uniform(-math.pi, math.pi, n)
    if heading is None:
        return np.zeros(n)
    if isinstance(heading, list):
        return np.asarray(heading, dtype=float)
    return np.full(n, float(heading))


class Carrier:
    """The team's vehicles in the simulator: extra state Z per robot (θ for unicycles;
    θ, ∫e, e_f for fixed-speed vehicles; none for point robots), the map from the
    controllers' holonomic commands U to the controlled point's velocity, and counts of
    saturated commands (counted once per integration step, at its first stage)."""

    def __init__(self, sc: Scenario, n: int) -> None:
        v = sc.vehicle
        self.model = v.model
        self.n = n
        self.nz = {"point": 0, "unicycle": 1, "fixed_speed": 3}[v.model]
        self._theta0 = v.headings(n) if self.nz else np.zeros(0)
        self.unicycle: Unicycle | None = None
        self.fixed: FixedSpeed | None = None
        if v.model == "unicycle":
            self.unicycle = Unicycle(
                _num(v.offset, "offset"),
                _num(v.body_radius, "body_radius"),
                _num(v.v_max, "v_max"),
                _num(v.omega_max, "omega_max"),
            )
        elif v.model == "fixed_speed":
            self.fixed = FixedSpeed(
                *(
                    _num(getattr(v, k), k)
                    for k in ("speed", "lookahead", "kp", "ki", "kd", "tau_d", "omega_max")
                )
            )
        self.commands = 0
        self.saturated = 0
        self.alpha_max = 1.0
        self.max_v = 0.0
        self.max_omega = 0.0

    def initial(self) -> np.ndarray:
        Z = np.zeros((self.n, self.nz))
        if self.nz:
            Z[:, 0] = self._theta0
        return Z

    @staticmethod
    def heading(Z: np.ndarray) -> np.ndarray:
        return wrap_angle(Z[:, 0])

    def apply(
        self, P: np.ndarray, Z: np.ndarray, U: np.ndarray, live: np.ndarray, count: bool
    ) -> tuple[np.ndarray, np.ndarray]:
        """(ṗ, ż) of live robots carrying out U; failed robots do not move or turn."""
        if self.model == "point":
            return U, Z
        Pd, Zd = np.zeros_like(P), np.zeros_like(Z)
        k = np.nonzero(live)[0]
        if self.unicycle is not None:
            pd, w, v, _, alpha = self.unicycle.rates(Z[k, 0], U[k])
            Pd[k], Zd[k, 0] = pd, w
            sat = alpha > 1.0 + 1e-12
            if count and len(k):
                self.alpha_max = max(self.alpha_max, float(alpha.max()))
        else:
            assert self.fixed is not None
            pd, zd, w, sat = self.fixed.rates(P[k], Z[k], U[k])
            Pd[k], Zd[k] = pd, zd
            v = np.hypot(pd[:, 0], pd[:, 1])
        if count and len(k):
            self.commands += len(k)
            self.saturated += int(np.count_nonzero(sat))
            self.max_v = max(self.max_v, float(np.abs(v).max()))
            self.max_omega = max(self.max_omega, float(np.abs(w).max()))
        return Pd, Zd

    def summary(self) -> dict[str, object]:
        out: dict[str, object] = {"model": self.model}
        if self.model == "point":
            return out
        out.update(
            commands=self.commands,
            saturated=self.saturated,
            max_abs_v=self.max_v,
            max_abs_omega=self.max_omega,
        )
        if self.unicycle is not None:
            u = self.unicycle
            out.update(
                offset=u.offset,
                body_radius=u.body_radius,
                disk_radius=u.disk_radius,
                v_max=u.v_max,
                omega_max=u.omega_max,
                alpha_max=self.alpha_max,
            )
        if self.fixed is not None:
            f = self.fixed
            out.update(
                speed=f.speed,
                lookahead=f.lookahead,
                kp=f.kp,
                ki=f.ki,
                kd=f.kd,
                tau_d=f.tau_d,
                omega_max=f.omega_max,
            )
        return out


__all__ = [
    "Carrier",
    "FixedSpeed",
    "Unicycle",
    "initial_headings",
    "unicycle_function",
    "wrap_angle",
]
