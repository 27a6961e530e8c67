"""Lemma 5.3.1 of the seed as a statement (issue #20), beside the steps of its proof in
:mod:`shapeverify.proofs.ch5_analysis`.

As printed: *the equilibrium points of N robots with dynamics (5.1), shape function f and
control (5.3) satisfy the necessary condition for the shape discrepancy function φ_S to be
at an extremum*, that is ∇φ_S(q) = 0 (Eq. (5.7)).  The proof shows only that the *sum*
Σ_i ∇_i φ_S = Σ_i 2 s(q_i)∇s(q_i) vanishes (the pair terms cancel by ∇_i g_ij = −∇_j g_ij)
and then writes ∇φ_S as that sum; but ∇φ_S ∈ R^{2N} has the blocks ∇_i φ_S = ∇f(q_i),
which at an equilibrium balance the pair forces, ∇f(q_i) = −Σ_j ∇_i g_ij, and need not
vanish.

* ``5.3.1/statement/as-printed`` — REFUTED by an exact equilibrium: two robots on the
  x-axis at (±a, 0) around the circle s = ‖q‖ of radius R (Prop. 5.3.4's form) with the
  repulsion g = 1/ρ^k of Eq. (5.4).  With a = 2, k = 4 and R = a − k/(2 (2a)^{k+1}) =
  1023/512 both u_i are exactly 0 at v = 0, while ∇_1 φ_S = 2(a − R)(1, 0) = (1/256, 0).
  The witness is rational; the checker re-evaluates it in exact fractions.
* ``5.3.1/statement/corrected/N=n`` — PROVED (exact): at v = 0, Σ_i u_i + Σ_i ∇_i φ_S ≡ 0
  for an arbitrary s and arbitrary pair potentials, so at every equilibrium the sum of the
  blocks of ∇φ_S vanishes (∇φ_S is orthogonal to common translations of the team).
* ``5.3.1/statement/no-pairs/N=n`` — PROVED (exact): with g_ij = 0 (Prop. 5.3.4's setting)
  u_i|_{v=0} = −∇_i φ_S, so equilibria satisfy ∇φ_S = 0 as printed.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import sympy as sp

from shapeverify.engine import Claim, Identity
from shapeverify.engine.computed import Computed
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import ShapeModel
from shapeverify.model.pair_terms import XI, XJ, YI, YJ, potential

from .ch5_analysis import team, team_domain

#: the counterexample's data: robots at (±A, 0), g = 1/ρ^K of Eq. (5.4)
A, K = Fraction(2), 4
#: the circle's radius that makes (±A, 0) an equilibrium: 2(A − R) = K (2A)^{−K−1}
RADIUS = A - Fraction(K, 2 * (2 * A) ** (K + 1))


def _equilibrium() -> dict[str, Any]:
    """u_1, u_2 at v = 0 and ∇_1 φ_S for the witness, exactly, from the model's f = γ²
    (:class:`shapeverify.model.navigation.ShapeModel`) and g of Eq. (5.4)
    (:func:`shapeverify.model.pair_terms.potential`)."""
    R = sp.Rational(RADIUS.numerator, RADIUS.denominator)
    model = ShapeModel(bd.circle(radius=R), bd.Workspace.of(10))
    f = model.shape_function
    g = potential("5.4", K)  # in x_i, y_i, x_j, y_j
    a = sp.Rational(A.numerator, A.denominator)
    q = {1: (a, sp.Integer(0)), 2: (-a, sp.Integer(0))}
    out: dict[str, Any] = {}
    for i, j in ((1, 2), (2, 1)):
        at = {XI: q[i][0], YI: q[i][1], XJ: q[j][0], YJ: q[j][1]}
        grad_f = [sp.diff(f, s).subs({bd.X: q[i][0], bd.Y: q[i][1]}) for s in (bd.X, bd.Y)]
        grad_g = [sp.diff(g, s).subs(at) for s in (XI, YI)]
        u = [sp.nsimplify(sp.simplify(-grad_f[k] - grad_g[k])) for k in (0, 1)]
        out[f"u_{i}"] = [str(sp.Rational(c)) for c in u]
        out[f"grad_{i}_phiS"] = [str(sp.Rational(sp.simplify(c))) for c in grad_f]
    return out


def lemma_as_printed() -> dict[str, Any]:
    ev = _equilibrium()
    at_rest = all(sp.Rational(c) == 0 for i in (1, 2) for c in ev[f"u_{i}"])
    grad_zero = all(sp.Rational(c) == 0 for i in (1, 2) for c in ev[f"grad_{i}_phiS"])
    witness = {
        "boundary": "circle s = |q| centred at the origin",
        "R": str(RADIUS),
        "k": K,
        "q1": [str(A), "0"],
        "q2": [str(-A), "0"],
        "v": ["0", "0", "0", "0"],
        **ev,
    }
    holds = None if not at_rest else grad_zero
    return {"holds": holds, "evidence": ev, "witness": witness}


def check_equilibrium_witness(w: dict[str, Any]) -> tuple[bool, str]:
    """Independent exact re-check in :class:`fractions.Fraction` (no sympy, no model code):
    for robots at (±a, 0) on the x-axis, f = (|q| − R)² has ∇f(q_1) = 2(a − R)(1, 0) and
    g = ρ^{−k} with ρ = 2a has ∇_1 g = −k ρ^{−k−1}(1, 0); u_1 = −∇f(q_1) − ∇_1 g, and u_2 is
    its mirror image.  The witness is an equilibrium with ∇φ_S ≠ 0 iff u_1 = 0 and a ≠ R."""
    try:
        R, k = Fraction(w["R"]), int(w["k"])
        a = Fraction(w["q1"][0])
        if Fraction(w["q2"][0]) != -a or Fraction(w["q1"][1]) != 0 or Fraction(w["q2"][1]) != 0:
            return False, "the witness is not the symmetric pair (±a, 0)"
        if any(Fraction(x) != 0 for x in w["v"]):
            return False, "the witness is not at rest"
    except (KeyError, ValueError, TypeError, ZeroDivisionError) as exc:
        return False, f"malformed witness: {exc}"
    if a <= 0 or k < 1:
        return False, "need a > 0 and k ≥ 1"
    grad_f = 2 * (a - R)
    grad_g = -k / (2 * a) ** (k + 1)
    u1 = -grad_f - grad_g
    if u1 != 0:
        return False, f"not an equilibrium: u_1 = ({u1}, 0)"
    if grad_f == 0:
        return False, "∇φ_S = 0 at the witness: no counterexample"
    return True, (
        f"exact (fractions): robots at (±{a}, 0), R = {R}, g = 1/ρ^{k}: u_1 = u_2 = 0 at v = 0 "
        f"but ∇_1 φ_S = ({grad_f}, 0) ≠ 0"
    )


def claims() -> list[Claim]:
    out: list[Claim] = [
        Computed(
            id="5.3.1/statement/as-printed",
            title="Lemma 5.3.1 as printed: every equilibrium of (5.1)/(5.3) satisfies "
            "∇φ_S(q) = 0 (Eq. (5.7))",
            provenance="Lemma 5.3.1, Eq. (5.7)",
            compute=lemma_as_printed,
            check_witness=check_equilibrium_witness,
            statement="equilibria of (5.3) satisfy ∇φ_S = 0",
            assumptions=(
                "instance: the circle s = ‖q‖ of radius R = 1023/512 (Prop. 5.3.4's form), "
                "N = 2, G^d complete, g of Eq. (5.4) with k = 4",
            ),
            note="At an equilibrium ∇f(q_i) = −Σ_j ∇_i g_ij: only the sum over i vanishes.",
        )
    ]
    for n in (2, 3):
        q, v, fi, _, u, _, _, specs = team(n)
        at_rest = {s: 0 for i in v for s in v[i]}
        phiS = sum(fi.values(), sp.Integer(0))
        usum = [sum((u[i][k] for i in q), sp.Integer(0)).subs(at_rest) for k in (0, 1)]
        gsum = [sum((sp.diff(phiS, q[i][k]) for i in q), sp.Integer(0)) for k in (0, 1)]
        out.append(
            Identity.equal(
                f"5.3.1/statement/corrected/N={n}",
                usum[0] + gsum[0],
                sp.Integer(0),
                title=f"Lemma 5.3.1 corrected: at v = 0, Σ_i u_i = −Σ_i ∇_i φ_S, so equilibria "
                f"have Σ_i ∇_i φ_S = 0 (x-component; y by symmetry), N = {n}",
                provenance="Lemma 5.3.1 (corrected reading)",
                functions=specs,
                domain=team_domain(n),
                literal=False,
                erratum_of="5.3.1/statement/as-printed",
                note="Composition: u_i = 0 for all i ⇒ Σ_i ∇_i φ_S = −Σ_i u_i = 0 (the identity "
                "is exact for arbitrary s and g_ij).",
            )
        )
        q0, v0, fi0, _, u0, _, _, specs0 = team(n, edges=[])
        rest0 = {s: 0 for i in v0 for s in v0[i]}
        phiS0 = sum(fi0.values(), sp.Integer(0))
        out.append(
            Identity.equal(
                f"5.3.1/statement/no-pairs/N={n}",
                u0[1][0].subs(rest0),
                -sp.diff(phiS0, q0[1][0]),
                title=f"Lemma 5.3.1 with g_ij = 0 (Prop. 5.3.4's setting): u_i|v=0 = −∇_i φ_S, "
                f"so equilibria have ∇φ_S = 0 (robot 1, x; the others alike), N = {n}",
                provenance="Lemma 5.3.1, Prop. 5.3.4",
                functions=specs0,
                domain=team_domain(n),
            )
        )
    return out + convergence_statements() + topology_statements() + equilibrium_statements()


#: the instance of the certified equilibrium: the ellipse (x/3)² + (y/2)² = 1 (smooth,
#: star-shaped, least radius of curvature b²/a = 4/3 > δ = 1), two robots, g = 1/ρ⁴
ELLIPSE_A, ELLIPSE_B, G_K = 3, 2, 4


def equilibrium_statements() -> list[Claim]:
    """Prop. 5.3.5's conclusion as printed, decided by a certified stable equilibrium
    (:mod:`shapeverify.engine.equilibrium`): with g of Eq. (5.4), which is small but never
    zero beyond δ, two robots near the ends of an ellipse's major axis repel each other
    off ∂S into a locally exponentially stable equilibrium."""
    from shapeverify.engine.equilibrium import StableEquilibriaOn

    x1, y1, x2, y2 = sp.symbols("x_1 y_1 x_2 y_2", real=True)
    ell = bd.ellipse(a=ELLIPSE_A, b=ELLIPSE_B)
    s1 = ell.gamma.subs({bd.X: x1, bd.Y: y1}, simultaneous=True)
    s2 = ell.gamma.subs({bd.X: x2, bd.Y: y2}, simultaneous=True)
    g = potential("5.4", k=G_K, r=sp.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2))
    P = s1**2 + s2**2 + g
    a = float(ELLIPSE_A)
    return [
        StableEquilibriaOn(
            id="5.3.5/statement/as-printed/ellipse-N=2",
            title="Prop. 5.3.5 as printed: with only repulsive forces (Eq. (5.4)) the team can "
            "be in stable equilibrium only with every q_i on ∂S (ellipse a = 3, b = 2, N = 2, "
            "k₁ = 4, c = 1)",
            provenance="Prop. 5.3.5, Eqs. (5.3), (5.4); Assumptions 1–3 hold (N = 2 < N_max, "
            "least radius of curvature 4/3 > δ = 1, a convex S)",
            thesis_statement="Prop. 5.3.5 (as printed, g of Eq. (5.4) never 0: an ellipse)",
            potential=P,
            variables=(x1, y1, x2, y2),
            on=(s1, s2),
            damping=sp.Integer(1),
            guesses=((a, 0.0, -a, 0.0),),
            expect="REFUTED",
            literal=True,
            note="g = 1/ρ^k₁ is 'negligible' beyond δ but never 0: at the ends of the major "
            "axis the robots, 6 apart, still push each other outwards to γ ≈ 3.9·10⁻⁴, and "
            "the Hessian of Σf + g is positive definite there, so with damping c > 0 the "
            "equilibrium is locally exponentially stable. The corrected reading — a "
            "repulsion of compact support (g = 0 for ρ ≥ δ) — keeps the equilibrium on ∂S; "
            "it is not machine-checked here.",
        )
    ]


def convergence_statements() -> list[Claim]:
    """Props. 5.3.2 and 5.3.4 as statements: their steps are PROVED, their composing
    arguments have recorded gaps (UNKNOWN, the gaps named)."""
    from shapeverify.engine.composed import Composed

    return [
        Composed(
            id="5.3.2/statement/N=3",
            title="Prop. 5.3.2: from Ω_0 the team converges to an invariant set of extremal "
            "points of φ_S (N = 3)",
            provenance="Prop. 5.3.2",
            steps=(
                "5.3.2/Edot/N=3/corrected",
                "5.3.2/Edot/general-N/edge",
                "5.3.2/Edot/general-N/robot",
                "5.3.2/speed-bound/corrected",
                "5.3.1/statement/corrected/N=3",
            ),
            argument=(
                "E (each edge once) has Ė = −c vᵀv ≤ 0, so Ω_0 = {E ≤ e0} is forward "
                "invariant; bounded since f is radially unbounded and ‖v‖² ≤ 2E; by LaSalle "
                "the trajectories approach the largest invariant set in {v = 0}, whose points "
                "are equilibria with Σ_i ∇_i φ_S = 0 (the corrected Lemma 5.3.1)."
            ),
            statement="Prop. 5.3.2 with E counting each edge once",
            gaps=(
                "as printed E counts every edge twice and Ė ≠ −c vᵀv (5.3.2/Edot/N=3 "
                "REFUTED): this composes the corrected E only",
                "with the repulsive g of Eq. (5.4) the sensed graph switches and E jumps by "
                "g_ij when an edge appears or disappears: Ė = −c vᵀv holds between switches",
                "f = γ² is not differentiable at the boundary's centre q_c, where the field "
                "is undefined; trajectories through q_c are outside the argument",
                "its conclusion 'minimize the shape discrepancy' needs more than the "
                "extremum condition, and only Σ_i ∇_i φ_S = 0 holds (Lemma 5.3.1 REFUTED as "
                "printed)",
            ),
        ),
        Composed(
            id="5.3.4/statement/superellipse/N=3",
            title="Prop. 5.3.4: with g_ij = 0 the team converges to ∂S (Fig. 5.1's "
            "superellipse, N = 3)",
            provenance="Prop. 5.3.4",
            steps=(
                "5.3.2/Edot/N=3/corrected",
                "5.3.1/statement/no-pairs/N=3",
                "5.2.2/superellipse/critical-points",
            ),
            argument=(
                "With g = 0 the law is smooth off q_c: Ė = −c vᵀv, Ω_0 compact, so by "
                "LaSalle the team approaches the equilibria, where ∇f(q_i) = 0 for each i "
                "(Lemma 5.3.1 with g = 0), i.e. q_i ∈ ∂S by the critical points of f."
            ),
            statement="Prop. 5.3.4 for the superellipse",
            gaps=(
                "f = γ² is not differentiable at the centre q_c (γ is a cone there) and the "
                "critical-point certificate excludes a 0.1-disk about it: a trajectory that "
                "passes through that disk is outside the argument",
                "for a general star the seed argues by a diffeomorphism to a circle; that "
                "it maps the critical points of f_star to those of f_circle needs f_star to "
                "be a function of f_circle composed with it, which is not shown",
            ),
        ),
    ]


def topology_statements() -> list[Claim]:
    """Props. 5.3.5 and 5.3.6 as statements: their hypotheses are claims of the ledger, the
    stability arguments are recorded gaps (UNKNOWN, named)."""
    from shapeverify.engine.composed import Composed

    return [
        Composed(
            id="5.3.5/statement/fig5_3",
            title="Prop. 5.3.5: with only repulsive forces (5.4), a stable equilibrium has "
            "every robot on ∂S (Fig. 5.3's star and team)",
            provenance="Prop. 5.3.5",
            steps=(
                "5.2.1/assumption-1/fig5_3/corrected",
                "5.2.1/assumption-3/star5/delta",
                "5.3.1/statement/corrected/N=3",
            ),
            argument=(
                "At an equilibrium off ∂S take the robot q_N of largest θ; its repulsive "
                "neighbours push it towards larger θ, which ∇f can balance only if ρ_min < δ "
                "or a corridor narrower than δ exists, both excluded by the assumptions."
            ),
            statement="Prop. 5.3.5 for Fig. 5.3",
            gaps=(
                "'the net force pushes q_N in the general direction of (q_N − q̂)^⊥' is not "
                "quantified: the radial components of the repulsion and of ∇f are not bounded",
                "'the radius of curvature increases monotonically away from the boundary' (for "
                "the level sets of s) is asserted, not shown",
                "stability (as opposed to equilibrium) is never established: no Hessian or "
                "Lyapunov argument is given for the configurations excluded",
                "Assumption 1 holds only with circles of radius δ/2 (as printed, with δ, it "
                "fails for Fig. 5.3's 40 robots: 5.2.1/assumption-1/fig5_3 REFUTED)",
            ),
        ),
        Composed(
            id="5.3.6/statement/tree",
            title="Prop. 5.3.6: with attractive forces (5.5) on a tree G^d and a convex S, a "
            "stable equilibrium has every robot on ∂S",
            provenance="Prop. 5.3.6",
            steps=(
                "5.3.3/hessian-P-on-boundary/5.5",
                "5.3.1/statement/corrected/N=3",
            ),
            argument=(
                "At an equilibrium ∇_i f = −Σ_j ∇_i g_ij; the robot of largest f, if outside ∂S, "
                "would need a neighbour of larger f; inside, a tree has a vertex whose "
                "perturbation breaks the balance; leaf by leaf ∇_i g_ij = 0."
            ),
            statement="Prop. 5.3.6",
            gaps=(
                "'any perturbation of q_d and its neighbours breaks the equality (5.10)' shows "
                "a perturbation leaves the equilibrium, not that the equilibrium is unstable",
                "the case s(q_N) < 0 (the team inside S) has no quantitative argument; the "
                "Hessian of P is PSD only on ∂S (5.3.3/hessian-P-on-boundary/5.5) and not "
                "near it (5.3.3/hessian-P-near-boundary/5.5 REFUTED)",
            ),
        ),
    ]
