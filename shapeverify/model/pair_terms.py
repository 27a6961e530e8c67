"""Pair terms and potentials of the seed, in sympy: the only place they are written.

* ρ = ‖q_i − q_j‖ and d_ij = ρ − (r_i + r_j), the gap between two disks (Sec. 4.2.3);
* the pair term −1/d_ij^{p1} of the priority sums N_i and T_i (Eqs. (4.4)–(4.5));
* the potentials g_ij of Eq. (5.4) (repulsion 1/r^k) and Eq. (5.5) (proximity
  1/(Δ − r)^k), r = ‖q_i − q_j‖;
* β_j = d_ij/√(d_ij² + β0) of Eq. (4.8), with β0 as printed (at q_i) or at q_j.

The user laws' CasADi functions (:mod:`shapeverify.user_law`), the C kernels and the ledger's claims
(:mod:`proofs`) take these expressions and translate or differentiate them.
"""

from __future__ import annotations

import sympy as sp

XI, YI, XJ, YJ = sp.symbols("x_i y_i x_j y_j", real=True)
RI, RJ = sp.symbols("r_i r_j", positive=True)
W, T1, T2 = (
    sp.Symbol("w", real=True),
    sp.Symbol("t_1", positive=True),
    sp.Symbol("t_2", positive=True),
)
DELTA = sp.Symbol("Delta", positive=True)


def center_distance() -> sp.Expr:
    """ρ = ‖q_i − q_j‖, the distance between two robots' centres."""
    return sp.sqrt((XI - XJ) ** 2 + (YI - YJ) ** 2)


def distance() -> sp.Expr:
    """d_ij = ‖q_i − q_j‖ − (r_i + r_j) (Sec. 4.2.3)."""
    return center_distance() - (RI + RJ)


def pair_term(p1: int, d: sp.Expr | None = None) -> sp.Expr:
    """−1/d_ij^{p1} (Eqs. (4.4)–(4.5)); ``d`` defaults to :func:`distance`."""
    return -1 / (distance() if d is None else d) ** p1


def potential(kind: str, k: int, r: sp.Expr | None = None) -> sp.Expr:
    """g_ij of Eq. (5.4) (``"5.4"``: 1/r^k) or Eq. (5.5) (``"5.5"``: 1/(Δ − r)^k), with
    r = ‖q_i − q_j‖ unless given."""
    if r is None:
        r = center_distance()
    return 1 / r**k if kind == "5.4" else 1 / (DELTA - r) ** k


def beta0_obstacle(literal: bool) -> sp.Expr:
    """β0 of Eq. (4.8)'s β_j: R0² − ‖q_i‖² as printed (``literal``) or R0² − ‖q_j‖²."""
    R0s = sp.Symbol("R_0", positive=True)
    return R0s**2 - (XI**2 + YI**2 if literal else XJ**2 + YJ**2)


def beta_of(d: sp.Expr, b0: sp.Expr) -> sp.Expr:
    """β_j = d_ij/√(d_ij² + β0) of Eq. (4.8) in terms of d_ij and β0."""
    return d / sp.sqrt(d**2 + b0)


def beta_obstacle(literal: bool) -> sp.Expr:
    """β_j = d_ij/√(d_ij² + β0) of Eq. (4.8); β0 = R0² − ‖q_i‖² as printed (``literal``) or
    R0² − ‖q_j‖² (β0 at the immobile robot, the corrected form of the ledger's
    4.3.1/vorticity-perpendicular)."""
    return beta_of(distance(), beta0_obstacle(literal))
