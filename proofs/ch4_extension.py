"""Sec. 4.5 of the seed: the modified navigation function φ̂ (Eqs. (4.11)–(4.12)).

φ̂ = γ̂² / [γ̂^{2κ} + β0]^κ as printed.  On ∂W (β0 = 0) this is γ̂^{2 − 2κ²}, which
is 1 only for κ = 1: the printed outer exponent should be 1/κ (the
Rimon–Koditschek form), which makes φ̂(∂W) = 1 for every κ.  Sec. 4.5 also says
the stability results carry over with φ̂ in place of φ; that needs
∇φ̂ ⊥ ∇×ψ̂, which holds when φ̂ is a function of ψ̂ (κ = 1) and fails for
κ ≠ 1 in either form.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, FunctionSpec, Identity
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import curl_z, grad, phi_hat, psi_hat

from .common import R0

SEC = "Sec. 4.5, Eqs. (4.11)–(4.12)"

gh = sp.Symbol("gammahat", real=True, nonzero=True)
kappa = sp.Symbol("kappa", positive=True)
G = sp.Function("Ghat", real=True)  # an arbitrary γ̂(x, y)
SPEC_G = FunctionSpec(G, 2, "arbitrary")


def claims() -> list[Claim]:
    out: list[Claim] = []
    dom = Domain({gh: (0.2, 5), kappa: (0.3, 4)}, description="γ̂ ≠ 0 on ∂W, κ > 0")
    out.append(
        Identity.equal(
            "4.5/phi-hat-one-on-dW",
            phi_hat(gh, sp.Integer(0), kappa),
            sp.Integer(1),
            title="φ̂(∂W) = 1 for φ̂ of Eq. (4.12) as printed (outer exponent κ)",
            provenance=SEC,
            domain=dom,
            assumptions=("φ̂ is to be a navigation function like φ (uniformly maximal on ∂W)",),
            note="Printed: φ̂|∂W = γ̂²/(γ̂^{2κ})^κ = γ̂^{2−2κ²}, equal to 1 only if κ = 1.",
        )
    )
    out.append(
        Identity.equal(
            "4.5/phi-hat-one-on-dW/corrected",
            phi_hat(gh, sp.Integer(0), kappa, corrected=True),
            sp.Integer(1),
            title="φ̂(∂W) = 1 with the outer exponent 1/κ",
            provenance=SEC,
            domain=dom,
            literal=False,
            erratum_of="4.5/phi-hat-one-on-dW",
        )
    )
    x, y = bd.X, bd.Y
    b0 = bd.beta0_of(R0, x, y)
    g = G(x, y)
    wdom = Domain(
        {x: (-30, 30), y: (-30, 30), R0: (45, 60)},
        constraints=(b0,),
        description="q in the interior of W",
    )
    for k, label in ((sp.Integer(1), "1"), (sp.Integer(2), "2")):
        for corrected in (False, True):
            ph = phi_hat(g, b0, k, corrected=corrected)
            cid = f"4.5/grad-phi-hat-perp-curl-psi-hat/kappa={label}" + (
                "/corrected" if corrected else ""
            )
            out.append(
                Identity.perpendicular(
                    cid,
                    grad(ph),
                    curl_z(psi_hat(g, b0)),
                    title=f"∇φ̂ ⊥ ∇×ψ̂ (κ = {label}, {'corrected' if corrected else 'printed'} φ̂)",
                    provenance=SEC + ": 'V̇ is simply given by (4.10)' with φ̂",
                    functions=(SPEC_G,),
                    domain=wdom,
                    literal=not corrected,
                    note="Holds when φ̂ is a function of ψ̂ alone, i.e. κ = 1."
                    if label == "1"
                    else "For κ ≠ 1, φ̂ is not a function of ψ̂: the descent and circulation "
                    "fields are not orthogonal and (4.10) does not carry over.",
                )
            )
    return out
