"""Proposition 4.3.3 of the seed (liveness) as a statement, composed from PROVED steps
(issue #20).

As printed: *for any smooth star shape S, N robots with kinematics (4.1), control (4.3),
initial conditions s(q_i^0) > s0 and M = 1 have no configuration where q_i ∉ ∂S with
‖v_i‖ = 0 for all i ∉ Π.*  The printed proof argues through the priorities (the robot of
least φ is stopped only by a neighbour of smaller φ …).  A shorter argument settles it for
the seed's stars, from claims the ledger proves:

* σ₋ > 0 for every real argument (both the printed and the corrected σ₋), so
  f(N_i) = σ₋(N_i) > 0 at every configuration without contact (N_i finite);
* ∇φ ⊥ ∇×ψ (``4.2.2/grad-phi-perp-curl-psi``), so
  ‖u_i‖² = f(N_i)² ‖∇φ_i‖² + g(T_i)² ‖∇×ψ_i‖² ≥ f(N_i)² ‖∇φ_i‖²;
* ∇φ ≠ 0 off ∂S in W ∖ B_{1/2}(q_c) (``4.2.2/critical-points/star…``, certified).

Hence ‖v_i‖ = ‖u_i‖ > 0 for every robot off ∂S: the statement holds for the stars of
Figs. 4.8–4.10 (outside the disk of radius 1/2 about the centre, where φ is not
differentiable).  The composing argument is recorded and argued, not machine-checked.
What it does not give: a lower bound on the speed — σ₋(N_i) ≈ e^{t1 N_i} decays as robots
crowd, so the team can be arbitrarily slow (the falsify campaigns' no_deadlock check
measures stalls in practice).
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Sign
from shapeverify.engine.composed import Composed
from shapeverify.model.navigation import sigma_minus

STARS = {"5": "fig4_8, fig4_14", "6": "fig4_9", "4": "fig4_10"}

w = sp.Symbol("w", real=True)
t1, t2 = sp.symbols("t_1 t_2", positive=True)

ARGUMENT = (
    "For i ∉ Π, v_i = u_i = −∇φ_i f(N_i) − ∇×ψ_i g(T_i) with f = g = σ₋ (Eqs. (4.3), "
    "(4.6)–(4.7)). By the orthogonality step, ‖u_i‖² = f(N_i)²‖∇φ_i‖² + g(T_i)²‖∇×ψ_i‖² ≥ "
    "f(N_i)²‖∇φ_i‖². By the σ₋ step, f(N_i) > 0 for every finite N_i (no contact). By the "
    "critical-point step, ∇φ_i ≠ 0 for q_i ∈ W ∖ (∂S ∪ B_1/2(q_c)). Hence ‖v_i‖ > 0 for every "
    "robot i ∉ Π off ∂S there: no configuration has all of them at rest off ∂S."
)


def claims() -> list[Claim]:
    dom = Domain({t1: (0.1, 5), t2: (0.1, 5)}, description="t1, t2 > 0, any real w")
    out: list[Claim] = []
    for form, corrected in (("", False), ("/corrected", True)):
        out.append(
            Sign(
                id=f"4.3.3/sigma-minus-positive{form}",
                title=f"σ₋(w) > 0 for every real w ({'corrected' if corrected else 'as printed'})",
                provenance="Sec. 4.2.3, definition of σ₋ (a step of Prop. 4.3.3)",
                expr=sigma_minus(w, t1, t2, corrected=corrected),
                rel=">0",
                domain=dom,
                literal=not corrected,
            )
        )
    for c0, figs in STARS.items():
        out.append(
            Composed(
                id=f"4.3.3/statement/star{c0}",
                title=f"Prop. 4.3.3: no configuration with every robot i ∉ Π at rest off ∂S "
                f"({c0}-lobe star of {figs}, W ∖ B_1/2(q_c))",
                provenance="Prop. 4.3.3",
                steps=(
                    "4.3.3/sigma-minus-positive",
                    "4.3.3/sigma-minus-positive/corrected",
                    "4.2.2/grad-phi-perp-curl-psi",
                    f"4.2.2/critical-points/star{c0}",
                ),
                argument=ARGUMENT,
                statement=f"Prop. 4.3.3 for the {c0}-lobe star",
                assumptions=(
                    "every robot outside B_1/2(q_c), where φ is not differentiable",
                    "no contact (d_ij > 0), so N_i and T_i are finite",
                    "either σ₋ (printed or corrected)",
                ),
                note="Gives no lower bound on the speed: σ₋(N_i) decays exponentially as "
                "robots crowd.",
            )
        )
    return out + asymptotic_statements()


def asymptotic_statements() -> list[Claim]:
    """Convergence statements whose steps the ledger proves (or refutes) but whose
    composing argument has a recorded gap (so they stay UNKNOWN, with the gap named)."""
    return [
        Composed(
            id="4.3.5/statement/fig4_10",
            title="Prop. 4.3.5: under Eq. (4.8) with one immobile robot the team converges to "
            "∂S (Fig. 4.10's 4-lobe star)",
            provenance="Prop. 4.3.5",
            steps=(
                "4.3.1/vorticity-perpendicular/corrected",
                "4.3.1/collision-avoidance/eq-4.8/fig4_10-seed12",
                "4.3.3/statement/star4",
                "4.2.2/critical-points/star4",
            ),
            argument=(
                "V̇ = −Σ‖∇φ_i‖² f(N_i) − Σ ∇φ_iᵀ(vorticity terms); h(·) makes every robot leave "
                "the avoidance mode at a lower φ than it entered it, so V decreases overall and "
                "the team converges to ∂S as in Prop. 4.3.4."
            ),
            statement="Prop. 4.3.5 for Fig. 4.10",
            gaps=(
                "the seed never defines h(q_i, q_j) concretely; 'exits at a lower φ' is a design "
                "requirement, not a property of a given h",
                "the argument needs collision-free runs, and Prop. 4.3.1 fails under Eq. (4.8) "
                "(4.3.1/collision-avoidance/eq-4.8/fig4_10-seed12 REFUTED by a validated run)",
                "the nonsmooth LaSalle argument of Prop. 4.3.4 is needed here too",
            ),
        ),
        Composed(
            id="4.3.4/statement/star5",
            title="Prop. 4.3.4: under Eq. (4.3) the team converges to ∂S (5-lobe star)",
            provenance="Prop. 4.3.4",
            steps=(
                "4.3.4/Vdot/star/N=3",
                "4.3.4/Vdot-nonpositive",
                "4.3.3/sigma-minus-positive/corrected",
                "4.2.2/critical-points/star5",
                "4.2.2/phi-one-on-dW/star",
            ),
            argument=(
                "Each robot's own φ_i is non-increasing (φ̇_i = −‖∇φ_i‖² f(N_i) ≤ 0 by the "
                "orthogonality), so robots starting outside S stay in W and never enter S "
                "(φ = 0 only on ∂S); V = Σφ_i is non-increasing, and by LaSalle the team "
                "approaches {V̇ = 0} = {∇φ_i = 0 for all i} (f > 0), which is ∂S by the "
                "certified critical points."
            ),
            statement="Prop. 4.3.4 for the 5-lobe star",
            gaps=(
                "the closed loop is discontinuous where priorities switch (φ_j = φ_i in "
                "Eq. (4.4), θ_j = θ_i in Eq. (4.5)); LaSalle's invariance principle is used "
                "as in the seed without the nonsmooth (Filippov) analysis it then needs",
            ),
        ),
    ]
