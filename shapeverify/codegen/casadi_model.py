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
    """Pseudo-angle: strictly increasing in θ ∈ [0, 2π), values in [0, 4)."""
    cx, cy = (float(c) for c in m.boundary.center)
    dx, dy = x - cx, y - cy
    a = ca.fabs(dx) + ca.fabs(dy)
    return ca.if_else(dy >= 0, 1 - dx / a, 3 + dx / a)


def theta(m: ShapeModel, x: ca.SX, y: ca.SX) -> ca.SX:
    """θ ∈ [0, 2π) about the boundary's centre (Eq. (4.5))."""
    cx, cy = (float(c) for c in m.boundary.center)
    t = ca.atan2(y - cy, x - cx)
    return ca.if_else(t < 0, t + 2 * math.pi, t)


def ahead_on_circle(m: ShapeModel, xi: ca.SX, yi: ca.SX, xj: ca.SX, yj: ca.SX) -> ca.SX:
    """j ahead of i on the circle: (q_i − c) × (q_j − c) > 0."""
    cx, cy = (float(c) for c in m.boundary.center)
    return (xi - cx) * (yj - cy) - (yi - cy) * (xj - cx) > 0
