"""Shared objects of the ledger: robot coordinates, abstract and concrete models.

Two levels of generality are used throughout:

* **generic** claims take the boundary function as an unspecified sympy
  ``Function`` S(x, y) (any smooth boundary), so a PROVED verdict covers every
  boundary the foundation can build;
* **concrete** claims use the seed's star (a0 = 20, b0 = 1, c0 = 5, d0 = π/2)
  in the workspace R0 = 50 of the shipped scenarios.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Domain, FunctionSpec
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import ShapeModel, curl_z, grad, phi_of, psi_of

#: Unspecified smooth boundary function s(x, y).
S = sp.Function("S", real=True)
SPEC_S = FunctionSpec(S, nargs=2, kind="arbitrary")

R0 = sp.Symbol("R_0", positive=True)
s0 = sp.Symbol("s_0", real=True)

#: Abstract γ and β0 (Eq. (4.2) as a function of two numbers).
GAMMA = sp.Symbol("gamma", real=True)
GAMMA_NZ = sp.Symbol("gamma", real=True, nonzero=True)
BETA0_POS = sp.Symbol("beta_0", positive=True)
BETA0 = sp.Symbol("beta_0", real=True)


def robot(i: int) -> tuple[sp.Symbol, sp.Symbol]:
    """Coordinates (x_i, y_i) of robot i."""
    return sp.symbols(f"x_{i} y_{i}", real=True)  # type: ignore[return-value]


def velocity(i: int) -> tuple[sp.Symbol, sp.Symbol]:
    """Velocity (vx_i, vy_i) of robot i (second-order robots, Eq. (5.1))."""
    return sp.symbols(f"vx_{i} vy_{i}", real=True)  # type: ignore[return-value]


def generic_phi_psi(i: int, R: sp.Expr = R0) -> tuple[sp.Expr, sp.Expr]:
    """φ and ψ_z of Sec. 4.2.2 at robot i for the generic boundary S − s0."""
    x, y = robot(i)
    g = S(x, y) - s0
    b0 = R**2 - x**2 - y**2
    return phi_of(g, b0), psi_of(g, b0)


def seed_model() -> ShapeModel:
    """The seed's star in the workspace R0 = 50."""
    return ShapeModel(bd.star(), bd.Workspace.of(50))


def at_robot(expr: sp.Expr, i: int) -> sp.Expr:
    """Rename the plane coordinates (x, y) of a model expression to robot i's."""
    x, y = robot(i)
    return expr.subs({bd.X: x, bd.Y: y}, simultaneous=True)


def grad_i(expr: sp.Expr, i: int) -> sp.Matrix:
    return grad(expr, robot(i))


def curl_i(expr: sp.Expr, i: int) -> sp.Matrix:
    return curl_z(expr, robot(i))


def workspace_domain(
    n: int, radius: float = 50.0, extra: dict | None = None, description: str = ""
) -> Domain:
    """Robots 1..n inside the open disk of the given radius (and R_0 = radius)."""
    intervals: dict[sp.Symbol, tuple[float, float]] = {}
    cons = []
    for i in range(1, n + 1):
        x, y = robot(i)
        intervals[x] = (-radius, radius)
        intervals[y] = (-radius, radius)
        cons.append(bd.beta0_of(R0, x, y))
    intervals[R0] = (radius, 1.2 * radius)
    if extra:
        intervals.update(extra)
    return Domain(
        intervals=intervals,
        constraints=tuple(cons),
        description=description or f"{n} robot(s) in the open workspace ‖q‖ < {radius}",
    )
