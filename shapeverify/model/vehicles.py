"""The unicycle's offset-point model of Sec. 2.1.2, in sympy: the only place it is written.

p = (x + l cos θ, y + l sin θ) moves as ṗ = M(θ) [v, ω]ᵀ with
M(θ) = [[cos θ, −l sin θ], [sin θ, l cos θ]] (the unnumbered equation of Sec. 2.1.2), and
the wrapper [v, ω]ᵀ = M(θ)⁻¹ u divided by α = max(1, |v|/v_max, |ω|/ω_max).  The
simulator's CasADi function and the generated C wrapper (:mod:`shapeverify.sim.vehicles`,
:mod:`shapeverify.codegen.emit`) and the ledger's claims (``proofs/ch2_vehicles.py``) are
derived from it.
"""

from __future__ import annotations

import sympy as sp

TH = sp.Symbol("theta", real=True)
ELL = sp.Symbol("l", real=True, nonzero=True)
VV, OM = sp.Symbol("v", real=True), sp.Symbol("omega", real=True)
UX, UY = sp.Symbol("u_x", real=True), sp.Symbol("u_y", real=True)
XA, YA = sp.Symbol("x_a", real=True), sp.Symbol("y_a", real=True)
VMAX, WMAX = sp.Symbol("v_max", positive=True), sp.Symbol("omega_max", positive=True)


def offset_matrix(l: sp.Expr = ELL, th: sp.Expr = TH) -> sp.Matrix:
    """M(θ) of Sec. 2.1.2: ṗ = M(θ) [v, ω]ᵀ for the point p offset by l from the axle."""
    return sp.Matrix([[sp.cos(th), -l * sp.sin(th)], [sp.sin(th), l * sp.cos(th)]])


def offset_inverse(l: sp.Expr = ELL, th: sp.Expr = TH) -> sp.Matrix:
    """M(θ)⁻¹ (sympy's inverse, simplified): [[cos θ, sin θ], [−sin θ / l, cos θ / l]]."""
    return sp.simplify(offset_matrix(l, th).inv())


def reference_point(
    x: sp.Expr = XA, y: sp.Expr = YA, th: sp.Expr = TH, l: sp.Expr = ELL
) -> sp.Matrix:
    """p = (x + l cos θ, y + l sin θ): the reference point ahead of the axle centre."""
    return sp.Matrix([x + l * sp.cos(th), y + l * sp.sin(th)])


def unicycle_model() -> dict[str, sp.Expr]:
    """The wrapper that turns a holonomic command u at p into (v, ω), saturated.

    ``v_raw, omega_raw`` = M(θ)⁻¹ u; ``alpha`` = max(1, |v_raw|/v_max, |ω_raw|/ω_max);
    ``v, omega`` = (v_raw, ω_raw)/α.
    """
    raw = offset_inverse() * sp.Matrix([UX, UY])
    alpha = sp.Max(1, sp.Abs(raw[0]) / VMAX, sp.Abs(raw[1]) / WMAX)
    return {
        "v_raw": raw[0],
        "omega_raw": raw[1],
        "alpha": alpha,
        "v": raw[0] / alpha,
        "omega": raw[1] / alpha,
    }
