"""Sec. 5.2.2 of the seed: the interaction potentials g_ij of Eqs. (5.4) and (5.5).

* ∇_i g_ij = −∇_j g_ij for both (and for any g(‖q_ij‖)).
* The printed gradient form ∇_i g_ij = −(dg/d‖q_ij‖) q_ij has the wrong sign and
  lacks the factor 1/‖q_ij‖; the correct form is g'(‖q_ij‖) q_ij / ‖q_ij‖.
* Convexity in the robots' positions (needed by Prop. 5.3.3): the Hessian of a
  radial g(‖q‖) is g''(r) uuᵀ + (g'(r)/r)(I − uuᵀ) with u = q/r.  For (5.5),
  g' > 0 and g'' > 0 on 0 < r < Δ: convex there (certificate).  For (5.4),
  g'(r) = −k1 r^{−k1−1} < 0: the tangential curvature is negative, so (5.4) is
  not convex anywhere.
* (5.4) is repulsive and (5.5) attractive under u_i = −Σ ∇_i g_ij.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import PSD, Claim, Domain, FunctionSpec, Identity, Sign
from shapeverify.model.pair_terms import DELTA, potential

from .common import robot

SEC = "Sec. 5.2.2, Eqs. (5.4)–(5.5)"

k1, k2 = 4, 4  # Fig. 5.3
Delta = DELTA  # the controllers' Δ: g_ij below are the model's (model.pair_terms.potential)
gfun = sp.Function("g")
SPEC_g = FunctionSpec(gfun, 1, "arbitrary")


def g54(r: sp.Expr) -> sp.Expr:
    """Eq. (5.4): 1/r^k1 with k1 = 4 (the model's :func:`potential`)."""
    return potential("5.4", k1, r)


def g55(r: sp.Expr) -> sp.Expr:
    """Eq. (5.5): 1/(Δ − r)^k2 with k2 = 4 (the model's :func:`potential`)."""
    return potential("5.5", k2, r)


def claims() -> list[Claim]:
    out: list[Claim] = []
    xi, yi = robot(1)
    xj, yj = robot(2)
    r = sp.sqrt((xi - xj) ** 2 + (yi - yj) ** 2)
    qij = sp.Matrix([xi - xj, yi - yj])
    box = {xi: (-10, 10), yi: (-10, 10), xj: (-10, 10), yj: (-10, 10), Delta: (25, 40)}
    dom = Domain(
        box,
        constraints=((xi - xj) ** 2 + (yi - yj) ** 2 - sp.Rational(1, 100), Delta - r),
        description="0 < ‖q_ij‖ < Δ",
    )
    for name, gg, fns in (
        ("5.4", g54(r), ()),
        ("5.5", g55(r), ()),
        ("generic", gfun(r), (SPEC_g,)),
    ):
        gi = sp.Matrix([sp.diff(gg, xi), sp.diff(gg, yi)])
        gj = sp.Matrix([sp.diff(gg, xj), sp.diff(gg, yj)])
        for comp in (0, 1):
            out.append(
                Identity.equal(
                    f"5.2.2/grad-antisymmetric/{name}/{'xy'[comp]}",
                    gi[comp],
                    -gj[comp],
                    title=f"∇_i g_ij = −∇_j g_ij ({'xy'[comp]}-component), g of "
                    f"{'Eq. (' + name + ')' if name != 'generic' else 'any g(‖q_ij‖)'}",
                    provenance=SEC,
                    functions=fns,
                    domain=dom,
                )
            )
    rs = sp.Symbol("rho", positive=True)
    gprime = sp.diff(gfun(rs), rs).subs(rs, r)
    grad_i_generic = sp.Matrix([sp.diff(gfun(r), xi), sp.diff(gfun(r), yi)])
    out.append(
        Identity.equal(
            "5.2.2/grad-form",
            grad_i_generic[0],
            (-gprime * qij)[0],
            title="∇_i g_ij = −(dg_ij/d‖q_ij‖) q_ij (x-component, as printed)",
            provenance=SEC + ", text after Fig. 5.2",
            functions=(SPEC_g,),
            domain=dom,
        )
    )
    out.append(
        Identity.equal(
            "5.2.2/grad-form/corrected",
            grad_i_generic[0],
            (gprime * qij / r)[0],
            title="∇_i g_ij = (dg_ij/d‖q_ij‖) q_ij / ‖q_ij‖ (x-component)",
            provenance=SEC,
            functions=(SPEC_g,),
            domain=dom,
            literal=False,
            erratum_of="5.2.2/grad-form",
        )
    )
    # repulsive / attractive: the control term −∇_i g_ij along q_ij
    for name, gg, rel, word in (
        ("5.4", g54(r), ">0", "repulsive"),
        ("5.5", g55(r), "<0", "attractive"),
    ):
        gi = sp.Matrix([sp.diff(gg, xi), sp.diff(gg, yi)])
        X, Y = sp.symbols("X Y", real=True)
        rr, e = sp.Symbol("r", positive=True), sp.Symbol("e", positive=True)
        t = sp.Symbol("t", real=True)
        val = (
            (-(gi.T * qij))[0, 0]
            .subs({xi: X + xj, yi: Y + yj})
            .subs({X: rr * sp.cos(t), Y: rr * sp.sin(t)})
        )
        val = sp.trigsimp(sp.powsimp(sp.simplify(val)))
        if name == "5.5":
            val = val.subs(Delta, rr + e)
        out.append(
            Sign(
                id=f"5.2.2/{word}/{name}",
                expr=val,
                rel=rel,
                title=f"Eq. ({name}) is {word}: −∇_i g_ijᵀ q_ij {'>' if rel == '>0' else '<'} 0",
                provenance=SEC,
                domain=Domain(
                    {rr: (0.1, 9), e: (0.1, 9), t: (-3, 3)},
                    description="q_ij = r (cos t, sin t), r > 0"
                    + (", Δ = r + e, e > 0" if name == "5.5" else ""),
                ),
                assumptions=("positions written in polar form about robot j",),
            )
        )
    # convexity
    X, Y = sp.symbols("X Y", real=True)
    rr = sp.sqrt(X**2 + Y**2)
    hess_generic = sp.hessian(gfun(rr), (X, Y))
    gp = sp.diff(gfun(rs), rs).subs(rs, rr)
    gpp = sp.diff(gfun(rs), rs, 2).subs(rs, rr)
    u = sp.Matrix([X, Y]) / rr
    radial = gpp * (u * u.T) + (gp / rr) * (sp.eye(2) - u * u.T)
    cdom = Domain(
        {X: (-5, 5), Y: (-5, 5), Delta: (12, 20)},
        constraints=(X**2 + Y**2 - sp.Rational(1, 100), Delta**2 - X**2 - Y**2),
        description="0 < ‖q‖ < Δ, q = q_i − q_j",
    )
    for a, b in ((0, 0), (0, 1), (1, 1)):
        out.append(
            Identity.equal(
                f"5.2.2/radial-hessian/{a}{b}",
                hess_generic[a, b],
                radial[a, b],
                title=f"Hessian of g(‖q‖) = g'' uuᵀ + (g'/r)(I − uuᵀ), entry ({a},{b})",
                provenance=SEC + "; used for the convexity of Prop. 5.3.3",
                functions=(SPEC_g,),
                domain=cdom,
                literal=False,
            )
        )
    out.append(
        PSD(
            id="5.2.2/convex/5.4",
            matrix=sp.hessian(g54(rr), (X, Y)),
            title="g_ij of Eq. (5.4) is convex in q_ij (Hessian PSD), 0 < ‖q_ij‖",
            provenance=SEC + "; Prop. 5.3.3 asks for convex g_ij",
            domain=cdom,
            note="The tangential eigenvalue is g'(r)/r = −k1 r^{−k1−2} < 0.",
        )
    )
    rp, e = sp.Symbol("r", positive=True), sp.Symbol("e", positive=True)
    c, s_ = sp.symbols("c s", real=True)
    h1 = k2 / e ** (k2 + 1)  # g'(r) = k2 (Δ − r)^{−k2−1}, Δ − r = e
    h2 = k2 * (k2 + 1) / e ** (k2 + 2)
    uu = sp.Matrix([c, s_])
    uperp = sp.Matrix([-s_, c])
    Hpol = h2 * (uu * uu.T) + (h1 / rp) * (uperp * uperp.T)
    out.append(
        PSD(
            id="5.2.2/convex/5.5",
            matrix=Hpol,
            certificate=[(h2, uu), (h1 / rp, uperp)],
            title="g_ij of Eq. (5.5) is convex in q_ij for 0 < ‖q_ij‖ < Δ",
            provenance=SEC + "; Prop. 5.3.3 asks for convex g_ij",
            domain=Domain(
                {rp: (0.1, 9), e: (0.1, 9), c: (-1, 1), s_: (-1, 1)},
                description="r = ‖q_ij‖ > 0, e = Δ − r > 0, u = (c, s) unit",
            ),
            assumptions=(
                "the Hessian in the radial form proved by 5.2.2/radial-hessian",
                "g'(r) = k2 (Δ − r)^{−k2−1}, g''(r) = k2 (k2 + 1)(Δ − r)^{−k2−2}, k2 = 4",
            ),
            literal=False,
        )
    )
    for order, want, label in ((1, h1, "first"), (2, h2, "second")):
        out.append(
            Identity.equal(
                f"5.2.2/convex/5.5/derivative-{order}",
                sp.diff(g55(rp), rp, order).subs(Delta, rp + e),
                want,
                title=f"the {label} derivative of Eq. (5.5) used by the convexity certificate",
                provenance=SEC,
                domain=Domain({rp: (0.1, 9), e: (0.1, 9)}),
                literal=False,
            )
        )
    return out
