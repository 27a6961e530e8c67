"""Sec. 4.2.2 of the seed: the shape navigation function φ (Eq. (4.2)), ψ and ∇×ψ.

The four listed properties of φ, the orthogonality ∇φ ⊥ ∇×ψ used in the proof
of Prop. 4.3.4 (and its clockwise variant of the footnote), and the facts that
make Eq. (4.3) circulate along ∂S.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity, Limit, Sign, ZeroSet
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import curl_z, grad, phi_of, psi_of

from .common import (
    BETA0,
    BETA0_POS,
    GAMMA,
    GAMMA_NZ,
    R0,
    SPEC_S,
    S,
    s0,
    seed_model,
)

SEC = "Sec. 4.2.2"


def claims() -> list[Claim]:
    out: list[Claim] = []
    phi_ab = phi_of(GAMMA, BETA0_POS)

    out.append(
        Sign(
            id="4.2.2/phi-psd",
            title="φ is positive semi-definite (inside W)",
            provenance=f"{SEC}, first property of φ in Eq. (4.2)",
            expr=phi_ab,
            rel=">=0",
            domain=Domain(description="γ real, β0 > 0 (the interior of W); any boundary"),
            assumptions=(
                "φ = γ²/(γ² + β0) as a function of the numbers γ and β0",
                "q in the interior of W, so β0 = R0² − ‖q‖² > 0",
            ),
        )
    )
    out.append(
        ZeroSet(
            id="4.2.2/phi-zero-iff-boundary",
            title="φ = 0 if and only if s(x, y) − s0 = 0",
            provenance=f"{SEC}, second property of φ",
            expr=phi_ab,
            factor=GAMMA,
            domain=Domain(description="γ real, β0 > 0 (interior of W); any boundary"),
            assumptions=("interior of W (β0 > 0)",),
        )
    )
    out.append(
        Identity.equal(
            "4.2.2/phi-one-on-dW",
            phi_of(GAMMA_NZ, sp.Integer(0)),
            sp.Integer(1),
            title="φ(∂W) = 1 (uniformly maximal)",
            provenance=f"{SEC}, third property of φ",
            domain=Domain(description="on ∂W (β0 = 0), where γ ≠ 0 because ∂S ⊂ int W"),
            assumptions=("∂S does not meet ∂W, so γ ≠ 0 on ∂W",),
        )
    )
    # the same on the seed's star, with ∂W parametrised
    m = seed_model()
    t = sp.Symbol("t", real=True)
    on_w = m.phi.subs({bd.X: 50 * sp.cos(t), bd.Y: 50 * sp.sin(t)}, simultaneous=True)
    out.append(
        Identity.equal(
            "4.2.2/phi-one-on-dW/star",
            on_w,
            sp.Integer(1),
            title="φ = 1 on ∂W for the seed's star (R0 = 50)",
            provenance=f"{SEC}, Fig. 4.1",
            domain=Domain({t: (-3.14159, 3.14159)}, description="q = 50 (cos t, sin t)"),
        )
    )
    # real analytic: continuity at the star's centre fails
    h = sp.Symbol("h", positive=True)
    jump = m.phi.subs({bd.X: h, bd.Y: 0}) - m.phi.subs({bd.X: -h, bd.Y: 0})
    out.append(
        Limit(
            id="4.2.2/phi-analytic",
            title="φ is real analytic (on all of W, as printed)",
            provenance=f"{SEC}, fourth property of φ",
            expr=jump,
            var=h,
            point=sp.Integer(0),
            direction="+",
            value=sp.Integer(0),
            assumptions=(
                "tested as a necessary condition: continuity of φ at the star's centre "
                "along the x-axis",
            ),
            note="For the star γ = r − (a0 + b0 sin(c0 θ + d0)) depends on the direction θ at "
            "r = 0, so φ jumps at the centre: the property fails there.",
        )
    )
    r = sp.sqrt(bd.X**2 + bd.Y**2)
    cos5 = sp.expand_trig(sp.cos(5 * sp.atan2(bd.Y, bd.X)))
    out.append(
        Identity.equal(
            "4.2.2/phi-analytic/corrected",
            m.gamma,
            r - 20 - cos5,
            title="φ is real analytic on W ∖ {q_c}: γ of the star is free of atan2",
            provenance=f"{SEC}, fourth property of φ (corrected set)",
            literal=False,
            erratum_of="4.2.2/phi-analytic",
            domain=Domain({bd.X: (-50, 50), bd.Y: (-50, 50)}, description="q ∈ W ∖ {q_c}"),
            assumptions=("q ≠ q_c (r > 0)",),
            note="With integer c0, sin(c0 θ + d0) is a polynomial in x/r and y/r, so γ — and φ, "
            "whose denominator γ² + β0 is positive on W (β0 > 0 inside, γ ≠ 0 on ∂W) — is "
            "real analytic on W ∖ {q_c}; only r = √(x² + y²) fails to be analytic, at q_c.",
        )
    )

    # orthogonality, generic boundary S(x, y)
    x, y = bd.X, bd.Y
    g = S(x, y) - s0
    b0 = bd.beta0_of(R0, x, y)
    phi_g, psi_g = phi_of(g, b0), psi_of(g, b0)
    dom = Domain(
        {x: (-40, 40), y: (-40, 40), R0: (45, 60)},
        constraints=(b0,),
        description="q in the interior of W",
    )
    out.append(
        Identity.perpendicular(
            "4.2.2/grad-phi-perp-curl-psi",
            grad(phi_g),
            curl_z(psi_g),
            title="∇φ ⊥ ∇×ψ for any boundary s(x, y) − s0",
            functions=(SPEC_S,),
            domain=dom,
            provenance=f"{SEC}; used in the proof of Prop. 4.3.4",
            note="The reason: φ = ψ² (next claim), so ∇φ = 2ψ∇ψ and ∇ψ ⊥ ∇×ψ.",
        )
    )
    out.append(
        Identity.equal(
            "4.2.2/phi-is-psi-squared",
            phi_of(GAMMA, BETA0_POS),
            psi_of(GAMMA, BETA0_POS) ** 2,
            title="φ = ψ_z² (the sub-structure behind the orthogonality)",
            provenance=SEC,
            domain=Domain(description="γ real, β0 > 0"),
        )
    )
    out.append(
        Identity.perpendicular(
            "4.2.2/grad-phi-perp-curl-psi/clockwise",
            grad(phi_g),
            -curl_z(psi_g),
            title="∇φ ⊥ (+∇×ψ): the clockwise variant of the footnote",
            functions=(SPEC_S,),
            domain=dom,
            provenance=f"{SEC}, footnote 1",
        )
    )
    out.append(
        Identity.perpendicular(
            "4.2.2/grad-phi-perp-curl-psi/star",
            m.grad_phi(),
            m.curl_psi(),
            title="∇φ ⊥ ∇×ψ for the seed's star (R0 = 50)",
            provenance=f"{SEC}, Fig. 4.2",
            domain=Domain(
                {x: (-45, 45), y: (-45, 45)},
                constraints=(bd.beta0_of(50, x, y),),
                description="q in the interior of W, R0 = 50",
            ),
        )
    )
    # circulation along ∂S: at γ = 0, ∂φ vanishes and ∂ψ/∂γ = 1/√β0 ≠ 0
    out.append(
        Identity.equal(
            "4.2.2/grad-phi-zero-on-boundary",
            sp.diff(phi_of(GAMMA, BETA0_POS), GAMMA).subs(GAMMA, 0) ** 2
            + sp.diff(phi_of(GAMMA, BETA0_POS), BETA0_POS).subs(GAMMA, 0) ** 2,
            sp.Integer(0),
            title="∇φ = 0 on ∂S (both partial derivatives of φ(γ, β0) vanish at γ = 0)",
            provenance=f"{SEC}: the descent term of Eq. (4.3) vanishes on ∂S",
            domain=Domain(description="γ = 0, β0 > 0"),
        )
    )
    out.append(
        Identity.equal(
            "4.2.2/curl-nonzero-on-boundary",
            sp.diff(psi_of(GAMMA, BETA0_POS), GAMMA).subs(GAMMA, 0),
            1 / sp.sqrt(BETA0_POS),
            title="on ∂S, ∇×ψ = (∇γ)^⊥ / √β0: a nonzero tangent velocity wherever ∇γ ≠ 0",
            provenance=f"{SEC}: 'on the boundary each agent has a non-zero tangent velocity'",
            domain=Domain(description="γ = 0, β0 > 0"),
            assumptions=("∂S is regular (∇γ ≠ 0 on ∂S), as Sec. 4.1 assumes",),
            note="∂ψ/∂β0 = −γ/(2(γ²+β0)^{3/2}) vanishes at γ = 0, so only the ∇γ term remains.",
        )
    )
    _ = BETA0
    return out
