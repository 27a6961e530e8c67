"""Sec. 4.2.4 and Prop. 4.3.1 of the seed: the vorticity term of Eq. (4.8).

The proof of Prop. 4.3.1 uses "(q_i − q_j) is always perpendicular to
∇_i × β_j" with β_j = d_ij / √(d_ij² + β0).  As printed, β0 = R0² − ‖q‖² is
evaluated at q = q_i, so β_j is not a function of ‖q_i − q_j‖ alone and the
perpendicularity fails.  Evaluating β0 at the immobile robot, β0(q_j) =
R0² − ‖q_j‖² (a constant for robot i), restores it: then β_j depends on q_i only
through d_ij and its curl is tangent to the circles around q_j.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import curl_z
from shapeverify.model.pair_terms import beta_of

from .common import R0, robot

SEC = "Sec. 4.2.4, proof of Prop. 4.3.1"


def claims() -> list[Claim]:
    xi, yi = robot(1)
    xj, yj = robot(2)
    rr = sp.Symbol("r_ij", positive=True)  # r_i + r_j
    dij = sp.sqrt((xi - xj) ** 2 + (yi - yj) ** 2) - rr
    qij = sp.Matrix([xi - xj, yi - yj])
    dom = Domain(
        {xi: (-30, 30), yi: (-30, 30), xj: (-30, 30), yj: (-30, 30), rr: (0.5, 4), R0: (45, 60)},
        constraints=(
            bd.beta0_of(R0, xi, yi),
            bd.beta0_of(R0, xj, yj),
            (xi - xj) ** 2 + (yi - yj) ** 2 - rr**2,
        ),
        description="robots i, j inside W, not overlapping (d_ij > 0)",
    )
    # β_j of Eq. (4.8) from the controllers' model: β0 at q_i as printed, at q_j corrected
    beta_lit = beta_of(dij, bd.beta0_of(R0, xi, yi))
    beta_cor = beta_of(dij, bd.beta0_of(R0, xj, yj))
    lit = Identity.perpendicular(
        "4.3.1/vorticity-perpendicular",
        qij,
        curl_z(beta_lit, (xi, yi)),
        title="(q_i − q_j)ᵀ(∇_i × β_j) = 0 with β0 = R0² − ‖q_i‖² (as printed)",
        provenance=SEC,
        domain=dom,
        assumptions=("β0 is the workspace function of Sec. 4.2.2 at the robot's own position",),
        note="β0(q_i) varies along the circles around q_j, so the curl has a radial part.",
    )
    cor = Identity.perpendicular(
        "4.3.1/vorticity-perpendicular/corrected",
        qij,
        curl_z(beta_cor, (xi, yi)),
        title="(q_i − q_j)ᵀ(∇_i × β_j) = 0 with β0 evaluated at the immobile robot j",
        provenance=SEC,
        domain=dom,
        literal=False,
        erratum_of="4.3.1/vorticity-perpendicular",
        note="Any β0 that is constant for robot i (e.g. β0(q_j)) works; then β_j = F(d_ij).",
    )
    return [lit, cor]
