"""Region claims of Secs. 4.2 and 5.2, certified by interval branch-and-bound (Arb).

* Critical points of φ (Eq. (4.2)) for the seed's stars in W (R0 = 50): by the
  **factorisation** ∇φ = γ G / (γ² + β0)² with G = 2β0∇γ − γ∇β0 (an exact identity for
  any boundary), ∇φ = 0 exactly where γ = 0 (on ∂S) or G = 0.  In polar coordinates
  about the centre, q·G = 2r(R0² − r(a0 + b0 cos(c0 t))) for these stars; a certificate
  shows q·G > 0 on r ∈ [1/2, R0], so G ≠ 0 there.  Hence every critical point of φ in
  W ∖ B_{1/2}(q_c) lies on ∂S.  At q_c itself φ is not differentiable
  (4.2.2/phi-analytic), which the disk around the centre excludes.
* The same for f = s² of Sec. 5.2.2 and the superellipse of Fig. 5.1 (a = b = 7,
  r = 2.5): ∇f = 2γ∇γ and q·∇s = 2.5 (|x/7|^{2.5} + |y/7|^{2.5}) > 0 off the origin
  (Euler's relation for the homogeneous s).
* Assumption 2 (|ρ_min| > R) of Sec. 4.2.1 for each star scenario:
  R |r² + 2r′² − r r″| < (r² + r′²)^{3/2} for all θ, with ρ_min bracketed rigorously.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity
from shapeverify.engine.certified import RegionSign, bracket_min
from shapeverify.navigation import grad, phi_of

from .common import R0, SPEC_S, S, s0

STARS = {"5": ("fig4_8, fig4_14, fig5_3", 6), "6": ("fig4_9", 3), "4": ("fig4_10", 6)}


def curvature_parts(c0: int, a0: int = 20, b0: int = 1) -> tuple[sp.Symbol, sp.Expr, sp.Expr]:
    th = sp.Symbol("theta", real=True)
    r = a0 + b0 * sp.cos(c0 * th)  # sin(c0 θ + π/2)
    r1, r2 = sp.diff(r, th), sp.diff(r, th, 2)
    return th, r**2 + 2 * r1**2 - r * r2, r**2 + r1**2


def rho_min_bracket(c0: int) -> tuple[float, float]:
    """Rigorous bracket of |ρ_min| = 1 / max |κ| for the star with c0 lobes."""
    th, num, den = curvature_parts(c0)
    kap = -sp.Abs(num) / den ** sp.Rational(3, 2)  # min of −|κ| = −max |κ|
    lo, hi = bracket_min(kap, th, -4, 4, tol=1e-6)
    return 1.0 / -lo, 1.0 / -hi


def claims() -> list[Claim]:
    out: list[Claim] = []
    x, y = sp.symbols("x y", real=True)
    g = S(x, y) - s0
    b0 = R0**2 - x**2 - y**2
    G = 2 * b0 * grad(g) - g * grad(b0)
    phi = phi_of(g, b0)
    for k in (0, 1):
        out.append(
            Identity.equal(
                f"4.2.2/critical-points/factorisation/{'xy'[k]}",
                grad(phi)[k] * (g**2 + b0) ** 2,
                g * G[k],
                title=f"∇φ (γ² + β0)² = γ (2β0∇γ − γ∇β0) ({'xy'[k]}-component), any boundary",
                provenance="Eq. (4.2); the factorisation step for the critical points",
                functions=(SPEC_S,),
                literal=False,
                domain=Domain(
                    {x: (-30, 30), y: (-30, 30), R0: (45, 60)}, constraints=(R0**2 - x**2 - y**2,)
                ),
            )
        )
    rr = sp.Symbol("r", positive=True)
    t = sp.Symbol("t", real=True)
    for c0, (scen, _R) in STARS.items():
        c = int(c0)
        gam = sp.sqrt(x**2 + y**2) - 20 - sp.expand_trig(sp.cos(c * sp.atan2(y, x)))
        bb = 2500 - x**2 - y**2
        Gs = 2 * bb * grad(gam) - gam * grad(bb)
        qG = (Gs[0] * x + Gs[1] * y).subs({x: rr * sp.cos(t), y: rr * sp.sin(t)}, simultaneous=True)
        polar = 2 * rr * (2500 - rr * (20 + sp.cos(c * t)))
        out.append(
            Identity.equal(
                f"4.2.2/critical-points/star{c0}/polar-form",
                qG,
                polar,
                title=f"q·G in polar coordinates for the {c0}-lobe star (R0 = 50)",
                provenance="Eq. (4.2), Figs. 4.1, 4.9, 4.10",
                literal=False,
                domain=Domain({rr: (0.5, 50), t: (-3.1, 3.1)}),
            )
        )
        out.append(
            RegionSign(
                id=f"4.2.2/critical-points/star{c0}",
                expr=polar,
                rel=">0",
                variables=(rr, t),
                box=((sp.Rational(1, 2), 50), (-4, 4)),
                title=f"{c0}-lobe star: every critical point of φ in W ∖ B_1/2(q_c) lies on ∂S "
                "(q·G > 0 on 1/2 ≤ r ≤ R0)",
                provenance="Sec. 4.2.2 and Prop. 4.3.4 ('∇φ = 0 iff q ∈ ∂S'); scenarios " + scen,
                assumptions=("R0 = 50, a0 = 20, b0 = 1", "t ranges over [−4, 4] ⊃ [−π, π]"),
                note="Factorisation: ∇φ = γG/(γ²+β0)²; G ≠ 0 since q·G > 0; so ∇φ = 0 ⟺ γ = 0.",
            )
        )
    # superellipse, f = s² (Sec. 5.2.2, Fig. 5.1)
    s = sp.Abs(x / 7) ** sp.Rational(5, 2) + sp.Abs(y / 7) ** sp.Rational(5, 2) - 1
    qgs = sp.diff(s, x) * x + sp.diff(s, y) * y
    hom = sp.Rational(5, 2) * (s + 1)
    out.append(
        Identity.equal(
            "5.2.2/superellipse/euler",
            qgs,
            hom,
            title="q·∇s = 2.5 (|x/7|^2.5 + |y/7|^2.5) for Piet Hein's superellipse (Euler)",
            provenance="Sec. 5.2.2, Fig. 5.1",
            literal=False,
            domain=Domain({x: (-15, 15), y: (-15, 15)}),
        )
    )
    out.append(
        RegionSign(
            id="5.2.2/superellipse/critical-points",
            expr=hom,
            rel=">0",
            variables=(x, y),
            box=((-15, 15), (-15, 15)),
            constraints=(x**2 + y**2 - sp.Rational(1, 100),),
            title="f = s² of the superellipse: ∇f = 2γ∇s vanishes only on ∂S (off a 0.1-disk "
            "around the centre)",
            provenance="Sec. 5.2.2 ('s polar at q̂': a unique minimum), Fig. 5.1",
            note="∇s ≠ 0 because q·∇s > 0; so ∇f = 0 ⟺ γ = 0 away from the centre.",
        )
    )
    # Assumption 2: |ρ_min| > R
    for c0, (scen, R) in STARS.items():
        th, num, den = curvature_parts(int(c0))
        lo, hi = rho_min_bracket(int(c0))
        out.append(
            RegionSign(
                id=f"4.2.1/assumption-2/star{c0}",
                expr=R * sp.Abs(num) - den ** sp.Rational(3, 2),
                rel="<0",
                variables=(th,),
                box=((-4, 4),),
                title=f"Assumption 2, |ρ_min| > R = {R}, for the {c0}-lobe star ({scen})",
                provenance="Sec. 4.2.1, Assumption 2 (and Sec. 5.2.1)",
                assumptions=(f"influence range R = {R} as in the scenario files",),
                note=f"|ρ_min| ∈ [{lo:.6f}, {hi:.6f}] (rigorous bracket): margin over R is "
                f"{lo - R:.4f}.",
            )
        )
    return out
