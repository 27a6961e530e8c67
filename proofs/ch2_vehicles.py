"""Sec. 2.1.2 of the seed: the SCARABs as holonomic disks by offset-point feedback linearisation.

The reference point p = (x + l cos θ, y + l sin θ) of a unicycle (ẋ = v cos θ,
ẏ = v sin θ, θ̇ = ω) moves as ṗ = M(θ)[v, ω]ᵀ with M(θ) = [[cos θ, −l sin θ],
[sin θ, l cos θ]].  The claims: det M = l (so M is invertible exactly when l ≠ 0), the
inverse used by :mod:`shapeverify.sim.vehicles` is M's inverse, and with [v, ω]ᵀ = M⁻¹u the
reference point's velocity is u — the commanded holonomic velocity of Eq. (2.1) — exactly.
The last step from "ṗ = u" to "the robot stays in the disk of radius l + r about p" is
the triangle inequality (every body point is within r of the axle, the axle is l from p);
it is recorded as an argument, not machine-checked.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity
from shapeverify.engine.claims import along_flow, time_derivative
from shapeverify.model.vehicles import (
    ELL,
    OM,
    TH,
    UX,
    UY,
    VV,
    XA,
    YA,
    offset_inverse,
    offset_matrix,
    reference_point,
)

SEC = "Sec. 2.1.2, offset-point feedback linearisation (unnumbered equation)"


def claims() -> list[Claim]:
    M, Minv = offset_matrix(), offset_inverse()
    dom = Domain(description="θ real, l ≠ 0 (the offset of the reference point from the axle)")
    err = M * Minv - sp.eye(2)
    p = reference_point()
    states = (XA, YA, TH)
    # the unicycle under the command (v, ω) = M⁻¹ u
    vw = Minv * sp.Matrix([UX, UY])
    rates = (vw[0] * sp.cos(TH), vw[0] * sp.sin(TH), vw[1])
    out: list[Claim] = [
        Identity.equal(
            "2.1.2/offset-map-determinant",
            M.det(),
            ELL,
            title="det M(θ) = l: the offset-point map is invertible exactly when l ≠ 0",
            provenance=SEC,
            domain=dom,
        ),
        Identity(
            id="2.1.2/offset-map-inverse",
            title="M(θ) · M(θ)⁻¹ = I for M⁻¹ = [[cos θ, sin θ], [−sin θ/l, cos θ/l]]",
            provenance=SEC,
            domain=dom,
            expr=sum((e**2 for e in err), sp.Integer(0)),
            note="Stated as the sum of squares of the entries of M M⁻¹ − I, which is 0 "
            "exactly when every entry is.",
        ),
        *(
            Identity.equal(
                f"2.1.2/reference-point-velocity{suffix}",
                time_derivative(p[k], states, rates),
                u,
                title=f"ṗ_{c} = u_{c} along the unicycle under (v, ω) = M(θ)⁻¹ u",
                provenance=SEC,
                domain=dom,
            )
            for k, (suffix, c, u) in enumerate((("", "x", UX), ("-y", "y", UY)))
        ),
        along_flow(
            "2.1.2/offset-map-forward",
            p[0] ** 2 + p[1] ** 2,
            states,
            (VV * sp.cos(TH), VV * sp.sin(TH), OM),
            2 * (p.T * M * sp.Matrix([VV, OM]))[0],
            title="d/dt ‖p‖² = 2 pᵀ M(θ)[v, ω]ᵀ along any (v, ω): ṗ = M(θ)[v, ω]ᵀ",
            provenance=SEC,
            domain=dom,
            note="The chain rule through p(x, y, θ) with the unicycle's ẋ, ẏ, θ̇ gives the "
            "printed M(θ) (tested on the scalar ‖p‖², whose rate is linear in ṗ).",
        ),
    ]
    return out
