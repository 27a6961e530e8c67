"""CasADi forms of the model's evaluation points and angular orders (shared by the
generated kernels, :mod:`shapeverify.codegen.kernels`, and the user laws'
CasADi function, :mod:`shapeverify.user_law`): where φ, ψ and f are evaluated (the
position projected into the workspace and out of a small disk about the boundary's
centre) and the order of θ about that centre (Eq. (4.5)).
"""

from __future__ import annotations

import math

import casadi as ca

from ..model.navigation import ShapeModel

#: centre saturation: positions closer than R_MIN to the star's centre are projected out
R_MIN = 1e-3


def radial_clamp(
    cx: float, cy: float, x: ca.SX, y: ca.SX, lo: float | ca.SX | None, hi: float | ca.SX | None
) -> tuple[ca.SX, ca.SX]:
    """Project (x, y) radially about (cx, cy) into lo ≤ r ≤ hi (at r = 0: onto (cx + lo, cy))."""
    dx, dy = x - cx, y - cy
    r = ca.sqrt(dx * dx + dy * dy)
    scale: ca.SX = ca.SX(1)
    if hi is not None:
        scale = ca.fmin(scale, hi / r)  # r = 0: hi/r = inf, scale stays 1
    if lo is not None:
        scale = ca.fmax(scale, lo / r)
        return (
            ca.if_else(r > 0, cx + dx * scale, cx + lo),
            ca.if_else(r > 0, cy + dy * scale, cy),
        )
    return cx + dx * scale, cy + dy * scale


def project(m: ShapeModel, x: ca.SX, y: ca.SX) -> tuple[ca.SX, ca.SX]:
    """The position at which φ, ψ, f are evaluated: into ‖q‖ ≤ R0, out of ‖q − c‖ < R_MIN."""
    x1, y1 = radial_clamp(0.0, 0.0, x, y, None, float(m.workspace.R0))
    cx, cy = (float(c) for c in m.boundary.center)
    return radial_clamp(cx, cy, x1, y1, R_MIN, None)


def theta_key(m: ShapeModel, x: ca.SX, y: ca.SX) -> ca.SX:
    """Pseudo-angle: strictly increasing in θ ∈ [0, 2π), values in [4, 8):
    5 − u (Δy ≥ 0) or 7 + u (Δy < 0), u = Δx/(|Δx| + |Δy|).

    The offset puts every key in one binade, [4, 8): the opposite point (−Δx, −Δy) has
    −u, so its key 7 − u rounds to exactly the key 5 − u plus 2 (rounding is invariant
    under a shift by an even number of ulps within a binade), and the difference of two
    keys is exact (Sterbenz), in float32 as in float64 — :func:`ahead_by_key` then has
    the exact ties of the cross product at opposite points."""
    cx, cy = (float(c) for c in m.boundary.center)
    dx, dy = x - cx, y - cy
    u = dx / (ca.fabs(dx) + ca.fabs(dy))
    return ca.if_else(dy >= 0, 5 - u, 7 + u)


def theta(m: ShapeModel, x: ca.SX, y: ca.SX) -> ca.SX:
    """θ ∈ [0, 2π) about the boundary's centre (Eq. (4.5))."""
    cx, cy = (float(c) for c in m.boundary.center)
    t = ca.atan2(y - cy, x - cx)
    return ca.if_else(t < 0, t + 2 * math.pi, t)


def ahead_on_circle(m: ShapeModel, xi: ca.SX, yi: ca.SX, xj: ca.SX, yj: ca.SX) -> ca.SX:
    """j ahead of i on the circle: (q_i − c) × (q_j − c) > 0."""
    cx, cy = (float(c) for c in m.boundary.center)
    return (xi - cx) * (yj - cy) - (yi - cy) * (xj - cx) > 0


def ahead_by_key(key_i: ca.SX, key_j: ca.SX) -> ca.SX:
    """:func:`ahead_on_circle` from the two robots' :func:`theta_key` values: the key p is
    strictly increasing on [0, 2π) and p(θ + π) = p(θ) + 2 (mod 4) (the opposite point
    has −Δx, −Δy), so θ_j ∈ (θ_i, θ_i + π) mod 2π ⇔ p_j − p_i ∈ (0, 2) ∪ (−4, −2), and
    both sides are false on the boundary (sin(θ_j − θ_i) = 0 ⇔ p_j − p_i ∈ {0, ±2}).
    In floats the keys' difference is exact and opposite points' keys differ by exactly
    2 (:func:`theta_key`), so exact ties are ties here as in the cross product; near a
    tie either rule's answer is rounding."""
    d = key_j - key_i
    return ca.logic_or(ca.logic_and(d > 0, d < 2), d < -2)
