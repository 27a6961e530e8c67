"""Secs. 4.2.3–4.2.4 of the seed: the switching functions σ₋, σ₊ and N_i, T_i, N̄_i.

Literal σ₋(w) = 1/(1 + e^{−t1(w − t2)}) as printed; N_i ≤ 0 always (a sum of
−1/d^{p1}), so a robot with no higher-priority neighbour has f(N_i) = σ₋(0) =
1/(1 + e^{t1 t2}) ≈ 0.018 for the t1 = t2 = 2 of Fig. 4.3 — it barely moves.
The corrected σ₋(w) = 1/(1 + e^{−t1(w + t2)}) (the mirror image of σ₊) gives
σ₋(0) ≈ 0.98.  N̄_i as printed sums −1/d_ij^{p1} over k ≠ j: its terms do not
depend on the robots k it ranges over (d_ij for d_ik is a typo).
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Limit, Sign
from shapeverify.model.navigation import sigma_minus, sigma_plus

SEC3, SEC4 = "Sec. 4.2.3", "Sec. 4.2.4"

w = sp.Symbol("w", real=True)
t1, t2 = sp.symbols("t_1 t_2", positive=True)
d = sp.Symbol("d", positive=True)
dij, dik = sp.symbols("d_ij d_ik", positive=True)
p1 = sp.Symbol("p_1", positive=True, integer=True)


def claims() -> list[Claim]:
    out: list[Claim] = []
    dom = Domain({t1: (0.1, 5), t2: (0.1, 5)}, description="t1, t2 > 0")
    sm = sigma_minus(w, t1, t2)
    smc = sigma_minus(w, t1, t2, corrected=True)
    sp_ = sigma_plus(w, t1, t2)
    for lim, val, label in ((-sp.oo, 0, "−∞"), (sp.oo, 1, "+∞")):
        out.append(
            Limit(
                id=f"4.2.3/sigma-minus-limit{label}",
                title=f"σ₋(w) → {val} as w → {label}",
                provenance=f"{SEC3}, definition of σ₋",
                expr=sm,
                var=w,
                point=lim,
                value=val,
                direction="+" if lim == -sp.oo else "-",
                domain=dom,
            )
        )
    for lim, val, label in ((sp.oo, 0, "+∞"), (-sp.oo, 1, "−∞")):
        out.append(
            Limit(
                id=f"4.2.4/sigma-plus-limit{label}",
                title=f"σ₊(w) → {val} as w → {label}",
                provenance=f"{SEC4}, definition of σ₊",
                expr=sp_,
                var=w,
                point=lim,
                value=val,
                direction="-" if lim == sp.oo else "+",
                domain=dom,
            )
        )
    out.append(
        Sign(
            id="4.2.3/N-nonpositive",
            title="N_i ≤ 0 (each term −1/d_ij^{p1} is negative)",
            provenance=f"{SEC3}, Eq. (4.4)",
            expr=-1 / dij**p1 - 1 / dik**p1,
            rel="<0",
            domain=Domain(
                {dij: (0.01, 20), dik: (0.01, 20), p1: (2, 6)},
                description="two neighbours at distances d > 0",
            ),
        )
    )
    out.append(
        Sign(
            id="4.2.3/no-neighbour-full-speed",
            title="a robot with no higher-priority neighbour is not slowed: f(0) = σ₋(0) ≥ 1/2",
            provenance=f"{SEC3}, Eqs. (4.6)–(4.7) with N_i = 0 (empty sum), Fig. 4.2(c)",
            expr=sm.subs(w, 0) - sp.Rational(1, 2),
            rel=">=0",
            domain=dom,
            assumptions=("N_i = 0 when no neighbour has higher priority (empty sum in Eq. (4.4))",),
            note="Under the printed σ₋, σ₋(0) = 1/(1 + e^{t1 t2}) < 1/2 for all t1, t2 > 0 "
            "(≈ 0.018 at t1 = t2 = 2): free robots crawl at 2 % of the speed of Fig. 4.2(c).",
        )
    )
    out.append(
        Sign(
            id="4.2.3/no-neighbour-full-speed/corrected",
            title="with σ₋(w) = 1/(1 + e^{−t1(w + t2)}), f(0) − 1/2 > 0",
            provenance=f"{SEC3} (corrected σ₋)",
            expr=smc.subs(w, 0) - sp.Rational(1, 2),
            rel=">0",
            domain=dom,
            literal=False,
            erratum_of="4.2.3/no-neighbour-full-speed",
            note="The corrected σ₋ mirrors σ₊ of Sec. 4.2.4: it switches off for w < −t2.",
        )
    )
    for corrected, suffix in ((False, ""), (True, "/corrected")):
        f = sigma_minus(-1 / d**2, t1, t2, corrected=corrected)
        out.append(
            Limit(
                id=f"4.2.3/f-vanishes-at-contact{suffix}",
                title="f(N_i) → 0 as d_ij → 0 (p1 = 2)" + (" (corrected σ₋)" if corrected else ""),
                provenance=f"{SEC3}; used in the proof of Prop. 4.3.1",
                expr=f,
                var=d,
                point=sp.Integer(0),
                direction="+",
                value=0,
                domain=dom,
                literal=not corrected,
            )
        )
    # N̄_i: the printed sum uses d_ij for every k
    nbar_lit = -1 / dij**2 - 1 / dij**2
    nbar_cor = -1 / dij**2 - 1 / dik**2
    out.append(
        Limit(
            id="4.2.4/Nbar-grows-near-k",
            title="N̄_i → −∞ as robot i approaches a neighbour k ≠ j (d_ik → 0), as printed",
            provenance=f"{SEC4}, definition of N̄_i (p1 = 2, two neighbours j, k)",
            expr=nbar_lit,
            var=dik,
            point=sp.Integer(0),
            direction="+",
            value=-sp.oo,
            domain=Domain({dij: (0.1, 10)}),
            assumptions=("f(N̄_i) must slow i near the robots k it sums over, as the text says",),
            note="As printed every term of N̄_i is −1/d_ij^{p1}: it ignores the distances d_ik.",
        )
    )
    out.append(
        Limit(
            id="4.2.4/Nbar-grows-near-k/corrected",
            title="with d_ik in N̄_i, N̄_i → −∞ as d_ik → 0",
            provenance=f"{SEC4} (corrected N̄_i)",
            expr=nbar_cor,
            var=dik,
            point=sp.Integer(0),
            direction="+",
            value=-sp.oo,
            domain=Domain({dij: (0.1, 10)}),
            literal=False,
            erratum_of="4.2.4/Nbar-grows-near-k",
        )
    )
    return out
