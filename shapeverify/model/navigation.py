"""Shape navigation functions of the seed, built symbolically (sympy).

* φ of Eq. (4.2): φ = γ² / (γ² + β0), with γ = s − s0 and β0 = R0² − ‖q‖².
* ψ of Sec. 4.2.2: ψ = (0, 0, γ/√(γ² + β0)); the circulation input is −∇×ψ
  (counter-clockwise) or +∇×ψ (clockwise, the footnote of Sec. 4.2.2).
* f = γ² of Sec. 5.2.2 (the shape function of the second-order controller).
* γ̂ and φ̂ of Eqs. (4.11)–(4.12) for a failed robot near ∂S, in the literal
  form φ̂ = γ̂² / [γ̂^{2κ} + β0]^κ as printed and in the corrected form
  φ̂ = γ̂² / [γ̂^{2κ} + β0]^{1/κ} (the printed exponent κ breaks φ̂(∂W) = 1; see
  the ledger in :mod:`shapeverify.proofs.ch4_extension`).  γ̂^{2κ} is encoded as (γ̂²)^κ so
  that it is real for non-integer κ.

For a vector ψ = (0, 0, ψ_z) the curl is ∇×ψ = (∂ψ_z/∂y, −∂ψ_z/∂x, 0); only its
planar part is returned.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp

from .boundaries import Boundary, Workspace, X, Y


def grad(expr: sp.Expr, xs: tuple[sp.Symbol, sp.Symbol] = (X, Y)) -> sp.Matrix:
    """Planar gradient ∇expr as a 2×1 sympy Matrix."""
    return sp.Matrix([sp.diff(expr, xs[0]), sp.diff(expr, xs[1])])


def curl_z(psi_z: sp.Expr, xs: tuple[sp.Symbol, sp.Symbol] = (X, Y)) -> sp.Matrix:
    """Planar part of ∇×(0, 0, ψ_z) = (∂ψ_z/∂y, −∂ψ_z/∂x)."""
    return sp.Matrix([sp.diff(psi_z, xs[1]), -sp.diff(psi_z, xs[0])])


def phi_of(gamma: sp.Expr, beta0: sp.Expr) -> sp.Expr:
    """φ = γ²/(γ² + β0), Eq. (4.2), for any γ and β0 (also abstract symbols)."""
    return gamma**2 / (gamma**2 + beta0)


def psi_of(gamma: sp.Expr, beta0: sp.Expr) -> sp.Expr:
    """ψ_z = γ/√(γ² + β0), Sec. 4.2.2."""
    return gamma / sp.sqrt(gamma**2 + beta0)


def sigma_minus(w: sp.Expr, t1: sp.Expr, t2: sp.Expr, *, corrected: bool = False) -> sp.Expr:
    """σ₋(w) of Sec. 4.2.3.

    Literal (as printed): 1/(1 + exp(−t1 (w − t2))).  Under it a robot with no
    higher-priority neighbour (N_i = 0) moves at σ₋(0) = 1/(1 + e^{t1 t2}) of its
    speed (≈ 0.018 for t1 = t2 = 2).  Corrected: 1/(1 + exp(−t1 (w + t2))), the
    mirror image of σ₊, so that σ₋(0) = 1/(1 + e^{−t1 t2}) ≈ 1.
    """
    shift = t2 if corrected else -t2
    return 1 / (1 + sp.exp(-t1 * (w + shift)))


def sigma_plus(w: sp.Expr, t1: sp.Expr, t2: sp.Expr) -> sp.Expr:
    """σ₊(w) = 1/(1 + exp(t1 (w + t2))) of Sec. 4.2.4."""
    return 1 / (1 + sp.exp(t1 * (w + t2)))


@dataclass(frozen=True)
class ShapeModel:
    """All symbolic functions of one boundary in one workspace.

    This is the single source of truth later layers (proofs, CasADi, C code)
    are generated from.
    """

    boundary: Boundary
    workspace: Workspace

    @property
    def gamma(self) -> sp.Expr:
        return self.boundary.gamma

    @property
    def beta0(self) -> sp.Expr:
        return self.workspace.beta0

    @property
    def phi(self) -> sp.Expr:
        """φ of Eq. (4.2)."""
        return phi_of(self.gamma, self.beta0)

    @property
    def psi(self) -> sp.Expr:
        """ψ_z of Sec. 4.2.2."""
        return psi_of(self.gamma, self.beta0)

    @property
    def shape_function(self) -> sp.Expr:
        """f = s² of Sec. 5.2.2 (with s written as γ so that f = 0 on ∂S)."""
        return self.gamma**2

    def grad_phi(self) -> sp.Matrix:
        return grad(self.phi)

    def curl_psi(self) -> sp.Matrix:
        """∇×ψ (planar part)."""
        return curl_z(self.psi)

    def field_43(
        self, f: sp.Expr = sp.Integer(1), g: sp.Expr = sp.Integer(1), clockwise: bool = False
    ) -> sp.Matrix:
        """u of Eq. (4.3) for one robot: −∇φ f − ∇×ψ g (clockwise: + ∇×ψ g)."""
        sign = 1 if clockwise else -1
        return -self.grad_phi() * f + sign * self.curl_psi() * g

    def numeric(self, expr: sp.Expr | sp.Matrix) -> Callable[..., np.ndarray]:
        """Vectorised numpy evaluation of an expression in (x, y)."""
        return sp.lambdify((X, Y), expr, modules="numpy")


def gamma_hat(
    boundary: Boundary,
    failed: tuple[sp.Expr, sp.Expr],
    r_failed: sp.Expr,
    a: sp.Expr,
    b: sp.Expr,
    c: sp.Expr,
    d: sp.Expr,
) -> sp.Expr:
    """γ̂ = a/(s − b s0) + c/β_i − d, Eq. (4.11), with β_i = ‖q − q_i‖ − r_i."""
    beta_i = sp.sqrt((X - failed[0]) ** 2 + (Y - failed[1]) ** 2) - r_failed
    return gamma_hat_of(boundary.s, boundary.s0, beta_i, a, b, c, d)


def gamma_hat_of(
    s: sp.Expr, s0: sp.Expr, beta_i: sp.Expr, a: sp.Expr, b: sp.Expr, c: sp.Expr, d: sp.Expr
) -> sp.Expr:
    """γ̂ of Eq. (4.11) in terms of s, s0 and β_i (for the chain rule in code generation)."""
    return a / (s - b * s0) + c / beta_i - d


def phi_hat(gh: sp.Expr, beta0: sp.Expr, kappa: sp.Expr, *, corrected: bool = False) -> sp.Expr:
    """φ̂ of Eq. (4.12).

    Literal: γ̂² / [(γ̂²)^κ + β0]^κ.  Corrected: γ̂² / [(γ̂²)^κ + β0]^{1/κ}, the
    Rimon–Koditschek form that equals 1 on ∂W for every κ.
    """
    outer = 1 / kappa if corrected else kappa
    return gh**2 / ((gh**2) ** kappa + beta0) ** outer


def psi_hat(gh: sp.Expr, beta0: sp.Expr) -> sp.Expr:
    """ψ̂_z = γ̂/√(γ̂² + β0) (Sec. 4.5)."""
    return gh / sp.sqrt(gh**2 + beta0)
