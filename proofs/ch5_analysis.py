"""Sec. 5.3 of the seed: equilibria, Lemma 5.3.1, Props. 5.3.2 and 5.3.3.

The team of N second-order robots (Eq. (5.1)) under Eq. (5.3), u_i = −∇_i f(q_i) − c v_i
− Σ_{j: A^d_ij = 1} ∇_i g_ij, with f = s², an arbitrary boundary function s (an unspecified
S(x, y)) and arbitrary pair potentials g_ij(‖q_ij‖) (one per edge of a symmetric G^d).
−∇_i f − c v_i is not retyped: it is the field term of the law that runs (fig5_3_iv's
data form, :func:`field_rates`) at γ ↦ S(q_i); the running laws' pair terms are instances
of the g_ij (:mod:`shapeverify.proofs.ch5_pair_instances`).

Errata found here:

* E of Eq. (5.8) sums g_ij over ordered pairs (i, j) with A^d_ij = 1, i.e. twice
  per edge, while u_i uses each ∇_i g_ij once; then Ė = −c vᵀv + Σ_edges ġ_ij,
  not −c vᵀv.  Counting each edge once (½ Σ_i Σ_j) gives Ė = −c vᵀv exactly.
* Lemma 5.3.1 prints Σ_i u_i = Σ_i s(q_i)∇s(q_i); at v = 0 the sum is
  −2 Σ_i s(q_i)∇s(q_i) (the conclusion (5.7) is unaffected).
* H_φ^II in (5.9) has s(q_i)H(q_i) on its diagonal; the Hessian of f = s² is
  2∇s∇sᵀ + 2sH (irrelevant on ∂S, where s = 0).
* The speed bound ‖v‖ ≤ √e0 / c from E ≤ e0 should read ‖v‖ ≤ √(2 e0).
"""

from __future__ import annotations

from itertools import combinations

import sympy as sp

from shapeverify.engine import PSD, Claim, Domain, FunctionSpec, Identity, Sign, along_flow
from shapeverify.laws_as_data import data_form
from shapeverify.scenario import load_scenario, resolve_scenario

from .ch5_pair_instances import pair_term_claims
from .ch5_potentials import g54
from .common import SPEC_S, S, robot, velocity

SEC = "Sec. 5.3"
c = sp.Symbol("c", positive=True)

#: −∇f(q_i) − c v_i, f = γ², as fig5_3_iv's data form writes it; the claims evaluate it at
#: γ ↦ S(q_i) and c > 0, and add the pair terms over arbitrary g_ij below
_PARSED = data_form(load_scenario(resolve_scenario("fig5_3_iv"))).user_law().parsed()
FIELD, NAMES = _PARSED[0], _PARSED[4]
RATES_FROM = (
    "rates: −∇f − c v from fig5_3_iv's data form (the law the simulators and the C run) at "
    "γ ↦ S(q_i); the pair terms −Σ∇_i g_ij over arbitrary g_ij, of which every shipped "
    "scenario's pair terms are instances (claims 5.3/<scenario>/…-is-minus-grad-g)"
)


def field_rates(qi: tuple[sp.Symbol, sp.Symbol], vi: tuple[sp.Symbol, sp.Symbol]) -> list[sp.Expr]:
    """−∇_i f(q_i) − c v_i of Eq. (5.3) from the data form's field term (:data:`FIELD`)."""
    s_i = S(*qi)
    at = {NAMES["gamma"]: s_i, NAMES["gamma_x"]: sp.diff(s_i, qi[0]),
          NAMES["gamma_y"]: sp.diff(s_i, qi[1]), NAMES["vx"]: vi[0], NAMES["vy"]: vi[1],
          NAMES["c"]: c}  # fmt: skip
    out = [e.xreplace(at) for e in FIELD]
    left = set().union(*(e.free_symbols for e in out)) & set(NAMES.values())
    if left:
        raise ValueError(f"Eq. (5.3)'s data form reads names the claims do not give: {left}")
    return out


def _pair_functions(n: int) -> dict[tuple[int, int], sp.FunctionClass]:
    return {(i, j): sp.Function(f"g{i}{j}") for i, j in combinations(range(1, n + 1), 2)}


def team(n: int, edges: list[tuple[int, int]] | None = None):
    """States, the closed loop's rates, the potential pieces for N robots (complete G^d)."""
    edges = edges if edges is not None else list(combinations(range(1, n + 1), 2))
    gf = _pair_functions(n)
    q = {i: robot(i) for i in range(1, n + 1)}
    v = {i: velocity(i) for i in range(1, n + 1)}
    dist = {
        e: sp.sqrt((q[e[0]][0] - q[e[1]][0]) ** 2 + (q[e[0]][1] - q[e[1]][1]) ** 2) for e in edges
    }
    gij = {e: gf[e](dist[e]) for e in edges}
    fi = {i: S(*q[i]) ** 2 for i in q}
    rates: list[sp.Expr] = []
    states: list[sp.Symbol] = []
    u_all = {}
    for i in q:
        u = []
        field = field_rates(q[i], v[i])
        for k in (0, 1):
            gsum = sum((sp.diff(gij[e], q[i][k]) for e in edges if i in e), sp.Integer(0))
            u.append(field[k] - gsum)
        u_all[i] = u
        states += [q[i][0], q[i][1]]
        rates += [v[i][0], v[i][1]]
    for i in q:
        states += [v[i][0], v[i][1]]
        rates += u_all[i]
    specs = (SPEC_S, *(FunctionSpec(gf[e], 1, "arbitrary") for e in edges))
    return q, v, fi, gij, u_all, states, rates, specs


def team_domain(n: int) -> Domain:
    iv = {}
    for i in range(1, n + 1):
        for s in (*robot(i), *velocity(i)):
            iv[s] = (-5.0, 5.0)
    iv[c] = (0.1, 4.0)
    return Domain(iv, description=f"{n} robots, any positions and velocities, c > 0")


def claims() -> list[Claim]:
    out: list[Claim] = []
    for n in (2, 3):
        q, v, fi, gij, u, states, rates, specs = team(n)
        kinetic = sum((v[i][0] ** 2 + v[i][1] ** 2 for i in q), sp.Integer(0)) / 2
        phiS = sum(fi.values(), sp.Integer(0))
        E_lit = phiS + 2 * sum(gij.values(), sp.Integer(0)) + kinetic  # Σ_i Σ_j: twice per edge
        E_cor = phiS + sum(gij.values(), sp.Integer(0)) + kinetic
        vv = 2 * kinetic
        out.append(
            along_flow(
                f"5.3.2/Edot/N={n}",
                E_lit,
                states,
                rates,
                -c * vv,
                "==",
                title=f"Ė = −c vᵀv for E of Eq. (5.8) as printed (Σ_i Σ_j g_ij), N = {n}",
                provenance="Prop. 5.3.2, Eq. (5.8)",
                functions=specs,
                domain=team_domain(n),
                assumptions=(
                    "G^d complete and symmetric: A^d_ij = A^d_ji = 1",
                    "g_ij arbitrary functions of ‖q_ij‖, s arbitrary, f = s²",
                    RATES_FROM,
                ),
                note="The double sum counts every edge twice while u_i uses ∇_i g_ij once.",
            )
        )
        out.append(
            along_flow(
                f"5.3.2/Edot/N={n}/corrected",
                E_cor,
                states,
                rates,
                -c * vv,
                "==",
                title=f"Ė = −c vᵀv with each edge counted once (½ Σ_i Σ_j g_ij), N = {n}",
                provenance="Prop. 5.3.2, Eq. (5.8) (corrected)",
                functions=specs,
                domain=team_domain(n),
                literal=False,
                erratum_of=f"5.3.2/Edot/N={n}",
                assumptions=(RATES_FROM,),
            )
        )
        # Lemma 5.3.1 at v = 0
        at_rest = {s: 0 for i in v for s in v[i]}
        usum = [sum((u[i][k] for i in q), sp.Integer(0)).subs(at_rest) for k in (0, 1)]
        ssum = [
            sum((S(*q[i]) * sp.diff(S(*q[i]), q[i][k]) for i in q), sp.Integer(0)) for k in (0, 1)
        ]
        out.append(
            Identity.equal(
                f"5.3.1/sum-u/N={n}",
                usum[0],
                ssum[0],
                title=f"at v = 0, Σ_i u_i = Σ_i s(q_i)∇s(q_i) (x-component, as printed), N = {n}",
                provenance="Lemma 5.3.1",
                functions=specs,
                domain=team_domain(n),
            )
        )
        out.append(
            Identity.equal(
                f"5.3.1/sum-u/N={n}/corrected",
                usum[0],
                -2 * ssum[0],
                title=f"at v = 0, Σ_i u_i = −2 Σ_i s(q_i)∇s(q_i) (x-component), N = {n}",
                provenance="Lemma 5.3.1 (corrected)",
                functions=specs,
                domain=team_domain(n),
                literal=False,
                erratum_of=f"5.3.1/sum-u/N={n}",
                note="The pair terms cancel by ∇_i g_ij = −∇_j g_ij; the conclusion (5.7) holds.",
            )
        )
    # general N by the pair structure: per-robot and per-edge parts of Ė vanish
    q, v, fi, gij, u, states, rates, specs = team(2)
    (x1, y1), (x2, y2) = q[1], q[2]
    (a1, b1), (a2, b2) = v[1], v[2]
    e12 = (1, 2)
    edge_part = (
        sp.diff(gij[e12], x1) * a1
        + sp.diff(gij[e12], y1) * b1
        + sp.diff(gij[e12], x2) * a2
        + sp.diff(gij[e12], y2) * b2
        - a1 * sp.diff(gij[e12], x1)
        - b1 * sp.diff(gij[e12], y1)
        - a2 * sp.diff(gij[e12], x2)
        - b2 * sp.diff(gij[e12], y2)
    )
    out.append(
        Identity.equal(
            "5.3.2/Edot/general-N/edge",
            edge_part,
            sp.Integer(0),
            title="for any N: the terms of Ė of one edge (ġ_ij and −v_iᵀ∇_i g_ij − v_jᵀ∇_j g_ij) "
            "cancel",
            provenance="Prop. 5.3.2 (corrected E), pair structure",
            functions=specs,
            domain=team_domain(2),
            literal=False,
            note="Ė is linear in the edge potentials: Ė = Σ_i (robot part) + Σ_edges (edge part); "
            "with the robot part −c‖v_i‖² (next claim) this gives Ė = −c vᵀv for every N "
            "and every symmetric G^d.",
        )
    )
    robot_part = (
        sp.diff(fi[1], x1) * a1
        + sp.diff(fi[1], y1) * b1
        + a1 * (-sp.diff(fi[1], x1) - c * a1)
        + b1 * (-sp.diff(fi[1], y1) - c * b1)
    )
    out.append(
        Identity.equal(
            "5.3.2/Edot/general-N/robot",
            robot_part,
            -c * (a1**2 + b1**2),
            title="for any N: the terms of Ė of one robot sum to −c‖v_i‖²",
            provenance="Prop. 5.3.2, pair structure",
            functions=(SPEC_S,),
            domain=team_domain(2),
            literal=False,
        )
    )
    # speed bound in Ω0
    gpos = sp.Symbol("G", nonnegative=True)  # Σ g_ij ≥ 0 for (5.4), (5.5)
    s1, s2 = sp.symbols("s_1 s_2", real=True)
    E = s1**2 + s2**2 + gpos + (a1**2 + b1**2 + a2**2 + b2**2) / 2
    out.append(
        Sign(
            id="5.3.2/speed-bound",
            expr=E / c**2 - (a1**2 + b1**2 + a2**2 + b2**2),
            rel=">=0",
            title="E ≤ e0 implies ‖v‖ ≤ √e0 / c (as printed; tested at e0 = E)",
            provenance="Prop. 5.3.2, proof (compactness of Ω0)",
            domain=Domain(
                {c: (0.5, 4), a1: (-3, 3), b1: (-3, 3), a2: (-3, 3), b2: (-3, 3)},
                description="two robots; s(q_i) = s_i; Σg = G ≥ 0",
            ),
            assumptions=("g_ij ≥ 0 as for Eqs. (5.4), (5.5)",),
        )
    )
    out.append(
        Sign(
            id="5.3.2/speed-bound/corrected",
            expr=2 * E - (a1**2 + b1**2 + a2**2 + b2**2),
            rel=">=0",
            title="E ≤ e0 implies ‖v‖² ≤ 2E ≤ 2 e0",
            literal=False,
            erratum_of="5.3.2/speed-bound",
            provenance="Prop. 5.3.2, proof (corrected bound)",
            domain=Domain(description="s_i real, G ≥ 0, velocities real"),
        )
    )
    # equilibria (5.6), (5.10), (5.11)
    q, v, fi, gij, u, states, rates, specs = team(3, edges=[(1, 2), (2, 3)])  # a path: tree
    at_rest = {s: 0 for i in v for s in v[i]}
    x3 = q[3][0]
    out.append(
        Identity.equal(
            "5.3/eq-5.6",
            u[2][0].subs(at_rest),
            -sp.diff(fi[2], q[2][0])
            - sum((sp.diff(gij[e], q[2][0]) for e in gij if 2 in e), sp.Integer(0)),
            title="(5.6): at v = 0 the closed loop's v̇_i is −∇f(q_i) − Σ_j ∇_i g_ij",
            provenance="Eq. (5.6)",
            functions=specs,
            domain=team_domain(3),
        )
    )
    out.append(
        Identity.equal(
            "5.3/eq-5.10",
            sp.diff(fi[2], q[2][0]),
            -sum((sp.diff(gij[e], q[2][0]) for e in gij if 2 in e), sp.Integer(0))
            - u[2][0].subs(at_rest),
            title="(5.10): u_i = 0 at rest ⟺ ∇_i f = −Σ_j ∇_i g_ij",
            provenance="Eq. (5.10)",
            functions=specs,
            domain=team_domain(3),
        )
    )
    out.append(
        Identity.equal(
            "5.3/eq-5.11",
            sp.diff(fi[3], x3),
            -sp.diff(gij[(2, 3)], x3) - u[3][0].subs(at_rest),
            title="(5.11): for the leaf u = 3 of the path 1–2–3, u_3 = 0 at rest ⟺ "
            "∇_3 f = −∇_3 g_32",
            provenance="Eq. (5.11), proof of Prop. 5.3.6",
            functions=specs,
            domain=team_domain(3),
        )
    )
    out.extend(_hessian_claims())
    out.extend(_union_claims())
    out.extend(pair_term_claims())
    out.append(_hessian_55_on_boundary())
    return out


def _hessian_55_on_boundary() -> PSD:
    """Prop. 5.3.3 for two robots with Eq. (5.5): H_P on ∂S with a certificate."""
    p1, q1, p2, q2 = sp.symbols("p_1 q_1 p_2 q_2", real=True)  # ∇s(q_1), ∇s(q_2)
    r, e = sp.Symbol("r", positive=True), sp.Symbol("e", positive=True)
    cc, ss = sp.symbols("c s", real=True)
    k2 = 4
    h1, h2 = k2 / e ** (k2 + 1), k2 * (k2 + 1) / e ** (k2 + 2)
    u, up = sp.Matrix([cc, ss]), sp.Matrix([-ss, cc])
    H = h2 * (u * u.T) + (h1 / r) * (up * up.T)
    M = sp.zeros(4, 4)
    a1, a2 = sp.Matrix([p1, q1]), sp.Matrix([p2, q2])
    M[0:2, 0:2] = 2 * a1 * a1.T + H
    M[2:4, 2:4] = 2 * a2 * a2.T + H
    M[0:2, 2:4] = -H
    M[2:4, 0:2] = -H
    z = sp.zeros(2, 1)
    cert = [
        (sp.Integer(2), sp.Matrix.vstack(a1, z)),
        (sp.Integer(2), sp.Matrix.vstack(z, a2)),
        (h2, sp.Matrix.vstack(u, -u)),
        (h1 / r, sp.Matrix.vstack(up, -up)),
    ]
    return PSD(
        id="5.3.3/hessian-P-on-boundary/5.5",
        matrix=M,
        certificate=cert,
        title="Hessian of P = φ_S + g_12 (Eq. (5.5)) is PSD on ∂S for ‖q_12‖ < Δ",
        provenance="Prop. 5.3.3 with g_ij of Eq. (5.5), N = 2",
        domain=Domain(
            {r: (0.1, 9), e: (0.1, 9), cc: (-1, 1), ss: (-1, 1)},
            description="both robots on ∂S (s = 0): H_f = 2∇s∇sᵀ; r = ‖q_12‖, "
            "e = Δ − r > 0, u = (c, s) unit",
        ),
        assumptions=(
            "H_f on ∂S from 5.3.3/hessian-f (s = 0)",
            "pair block structure from 5.3.3/pair-hessian",
            "radial Hessian of (5.5) from 5.2.2/radial-hessian and its derivatives",
        ),
        literal=False,
    )


def _hessian_claims() -> list[Claim]:
    out: list[Claim] = []
    x, y = sp.symbols("x y", real=True)
    s = S(x, y)
    Hf = sp.hessian(s**2, (x, y))
    gs = sp.Matrix([sp.diff(s, x), sp.diff(s, y)])
    Hs = sp.hessian(s, (x, y))
    dom = Domain({x: (-5, 5), y: (-5, 5)}, description="any point (x, y)")
    out.append(
        Identity.equal(
            "5.3.3/hessian-f/00",
            Hf[0, 0],
            (2 * gs * gs.T + s * Hs)[0, 0],
            title="Hessian of f = s²: 2∇s∇sᵀ + s H (entry (0,0), as printed in (5.9))",
            provenance="Prop. 5.3.3, Eq. (5.9), H_φ^I and H_φ^II",
            functions=(SPEC_S,),
            domain=dom,
        )
    )
    out.append(
        Identity.equal(
            "5.3.3/hessian-f/00/corrected",
            Hf[0, 0],
            (2 * gs * gs.T + 2 * s * Hs)[0, 0],
            title="Hessian of f = s²: 2∇s∇sᵀ + 2 s H (entry (0,0))",
            provenance="Prop. 5.3.3, Eq. (5.9) (corrected)",
            functions=(SPEC_S,),
            domain=dom,
            literal=False,
            erratum_of="5.3.3/hessian-f/00",
            note="On ∂S (s = 0) both forms give 2∇s∇sᵀ, so Prop. 5.3.3's argument stands.",
        )
    )
    # pair Hessian block structure for a generic radial potential
    (x1, y1), (x2, y2) = robot(1), robot(2)
    gfun = sp.Function("g12")
    g = gfun(sp.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2))
    H4 = sp.hessian(g, (x1, y1, x2, y2))
    pdom = Domain(
        {x1: (-5, 5), y1: (-5, 5), x2: (-5, 5), y2: (-5, 5)},
        constraints=((x1 - x2) ** 2 + (y1 - y2) ** 2 - sp.Rational(1, 100),),
        description="two robots, q_1 ≠ q_2",
    )
    for (a, b), (cc, d) in (((0, 0), (2, 2)), ((0, 1), (2, 3)), ((0, 0), (0, 2)), ((0, 1), (0, 3))):
        sign = 1 if (cc, d) in ((2, 2), (2, 3)) else -1
        out.append(
            Identity.equal(
                f"5.3.3/pair-hessian/{a}{b}-{cc}{d}",
                H4[cc, d],
                sign * H4[a, b],
                title=f"H_g_ij = [[H, −H], [−H, H]]: entry ({cc},{d}) = {'' if sign > 0 else '−'}"
                f"entry ({a},{b})",
                provenance="Prop. 5.3.3, the matrices H_g_ij of (5.9)",
                functions=(FunctionSpec(gfun, 1, "arbitrary"),),
                domain=pdom,
                literal=False,
                note="So vᵀ H_g_ij v = wᵀ H w with w = v_i − v_j: H_g_ij is PSD iff H is.",
            )
        )
    # two robots on the seed's star with Eq. (5.4): the Hessian of P is not PSD
    from shapeverify.model import boundaries as bd

    star = bd.star()
    gam = star.gamma
    P = (
        gam.subs({bd.X: x1, bd.Y: y1}, simultaneous=True) ** 2
        + gam.subs({bd.X: x2, bd.Y: y2}, simultaneous=True) ** 2
        + g54(sp.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2))
    )
    HP = sp.hessian(P, (x1, y1, x2, y2)).subs({x1: 21, y1: 0, x2: -19, y2: 0})
    HP = HP.applyfunc(lambda e: sp.nsimplify(sp.simplify(e)))
    out.append(
        PSD(
            id="5.3.3/hessian-P-on-boundary/5.4",
            matrix=HP,
            title="Hessian of P = φ_S + g_12 (Eq. (5.4)) is PSD on ∂S: robots at (21, 0) and "
            "(−19, 0) on the seed's star",
            provenance="Prop. 5.3.3 with g_ij of Eq. (5.4)",
            domain=Domain(
                description="the fixed configuration q_1 = (21, 0), q_2 = (−19, 0), both on ∂S"
            ),
            assumptions=(
                "Prop. 5.3.3 assumes convex g_ij; (5.4) is not convex (5.2.2/convex/5.4)",
            ),
            note="Both normals of ∂S are along the x-axis there; moving the robots in opposite "
            "directions along y leaves φ_S at second order and lowers g_12.",
        )
    )
    return out


def _union_claims() -> list[Claim]:
    """The seed's remark after Prop. 5.3.3 ("Lemma 5.3.1 and Propositions 5.3.2 and 5.3.3
    can be extended to include boundaries defined by a collection of disjoint convex
    regions"), for the union shape function the seed leaves out and the toolkit uses:
    f = F(ℓ_1, ℓ_2, ℓ_3) = 1/Σ_k ℓ_k⁻² (``boundaries.harmonic_union_gamma`` squared, three
    parts as in Fig. 5.4).  With ℓ_k the parts' length forms, H_f = Σ F_ab ∇ℓ_a∇ℓ_bᵀ +
    Σ F_a H_ℓa; on ∂S_1 (ℓ_1 = 0, the other ℓ's nonzero because the regions are disjoint)
    every first and second partial of F vanishes except F_11 = 2, so H_f = 2∇ℓ_1∇ℓ_1ᵀ —
    the form Prop. 5.3.3's argument uses for a single boundary.  By symmetry the same holds
    on ∂S_2 and ∂S_3."""
    from shapeverify.model import boundaries as bd

    L1, L2, L3 = sp.symbols("ell_1 ell_2 ell_3", real=True)
    F = bd.harmonic_union_gamma([L1, L2, L3]) ** 2
    F = sp.cancel(sp.together(F))
    dom = Domain(
        {L2: (sp.Rational(1, 10), 10), L3: (sp.Rational(1, 10), 10)},
        description="on ∂S_1 (ℓ_1 = 0) with the other parts' ℓ_2, ℓ_3 nonzero (disjoint "
        "regions; F depends on them only through their squares)",
    )
    on1 = {L1: 0}
    common = {
        "provenance": "Sec. 5.3, the remark after Prop. 5.3.3 (disjoint convex regions)",
        "domain": dom,
        "literal": False,
        "assumptions": ("f = 1/Σ_k ℓ_k⁻² (the toolkit's union shape function; the seed "
                        "gives none)",),
    }  # fmt: skip
    out: list[Claim] = [
        Identity.equal(
            "5.3.3/union/f-zero-on-boundary",
            F.subs(on1),
            sp.Integer(0),
            title="union shape function f = 1/Σ ℓ_k⁻² vanishes on ∂S_1",
            **common,  # type: ignore[arg-type]
        )
    ]
    for a in (L1, L2, L3):
        out.append(
            Identity.equal(
                f"5.3.3/union/grad/{a}",
                sp.diff(F, a).subs(on1),
                sp.Integer(0),
                title=f"∂f/∂{a} = 0 on ∂S_1 (so ∇f = 0 there)",
                **common,  # type: ignore[arg-type]
            )
        )
    for a, b in ((L1, L1), (L1, L2), (L1, L3), (L2, L2), (L2, L3), (L3, L3)):
        want = sp.Integer(2) if (a, b) == (L1, L1) else sp.Integer(0)
        out.append(
            Identity.equal(
                f"5.3.3/union/hessian/{a}-{b}",
                sp.diff(F, a, b).subs(on1),
                want,
                title=f"∂²f/∂{a}∂{b} = {want} on ∂S_1: H_f = 2∇ℓ_1∇ℓ_1ᵀ there",
                **common,  # type: ignore[arg-type]
            )
        )
    return out
