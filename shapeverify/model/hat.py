"""Controller II's model of Fig. 4.13: φ̂, ψ̂ of Eqs. (4.11)–(4.12) about a failed robot, and
the test "in close proximity of ∂S" that triggers the switch (Sec. 4.5).

:class:`HatModel` has the interface of :class:`~shapeverify.model.navigation.ShapeModel`
(γ, φ, ψ, ∇φ, ∇×ψ) with the failed robot's (x_f, y_f, r_f) as the symbols
:data:`XF`, :data:`YF`, :data:`RF`; the user law's hat names (``phi_hat``, ``curl_hat_x``,
…, :mod:`shapeverify.user_law`) and the boundary-distance metric read it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp

from .boundaries import Boundary, Workspace, X, Y
from .navigation import curl_z, gamma_hat, grad, phi_hat, psi_hat

XF, YF, RF = sp.symbols("x_f y_f r_f", real=True)


@dataclass(frozen=True)
class HatModel:
    """φ̂, ψ̂ of Eqs. (4.11)–(4.12) about a failed robot at (x_f, y_f) of radius r_f, with
    the interface of :class:`~shapeverify.model.navigation.ShapeModel` used by the laws.

    ``orientation``: ``"literal"`` uses ψ̂ = γ̂/√(γ̂² + β0) as printed; γ̂ is *positive*
    inside Ŝ (a/(s − b s0) grows as s → b s0), the opposite sign of γ, so −∇×ψ̂ turns
    clockwise and a robot that switches reverses its direction of circulation.
    ``"corrected"`` uses −γ̂ in ψ̂, which keeps the counter-clockwise sense of Sec. 4.2.2.
    """

    boundary: Boundary
    workspace: Workspace
    a: float
    b: float
    c: float
    d: float
    kappa: float = 1.0
    form: str = "corrected"
    orientation: str = "corrected"

    @staticmethod
    def of_scenario(sc: Any, b: Boundary, ws: Workspace) -> HatModel:
        """The φ̂, ψ̂ model of a hybrid scenario's ``[controller]`` (a, b, c_hat, d, κ)."""
        c = sc.controller
        return HatModel(
            b, ws, float(c.a), float(c.b), float(c.c_hat), float(c.d), float(c.kappa),
            form=c.phi_hat_form, orientation=c.psi_hat_orientation,
        )  # fmt: skip

    @property
    def gamma(self) -> sp.Expr:
        q = lambda v: sp.nsimplify(v)  # noqa: E731
        return gamma_hat(self.boundary, (XF, YF), RF, q(self.a), q(self.b), q(self.c), q(self.d))

    @property
    def phi(self) -> sp.Expr:
        return phi_hat(
            self.gamma,
            self.workspace.beta0,
            sp.nsimplify(self.kappa),
            corrected=self.form == "corrected",
        )

    @property
    def psi(self) -> sp.Expr:
        g = self.gamma if self.orientation == "literal" else -self.gamma
        return psi_hat(g, self.workspace.beta0)

    def grad_phi(self) -> sp.Matrix:
        return grad(self.phi)

    def curl_psi(self) -> sp.Matrix:
        return curl_z(self.psi)


def near_boundary(boundary: Boundary, q: tuple[float, float], reach: float) -> tuple[bool, float]:
    """Whether a failed robot at q is "in close proximity of ∂S" (Sec. 4.5): the
    first-order distance |γ|/‖∇γ‖ to ∂S is at most ``reach``.  Returns (near, distance)."""
    g = boundary.gamma
    vals = {X: q[0], Y: q[1]}
    gv = float(g.subs(vals))
    gx, gy = (float(sp.diff(g, v).subs(vals)) for v in (X, Y))
    dist = abs(gv) / max(np.hypot(gx, gy), 1e-12)
    return dist <= reach, dist
