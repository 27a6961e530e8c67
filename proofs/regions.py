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

Size: the region claims of Secs. 4.2 and 5.2 each come with the polar or factorised form
that makes them certifiable; the forms share the star's model terms and are kept next to the
claims that use them.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity
from shapeverify.engine.certified import RegionSign, bracket_min
from shapeverify.engine.packing import Packing
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import grad, phi_hat, phi_of

from .common import R0, SPEC_S, S, s0

STARS = {"5": ("fig4_8, fig4_14, fig5_3", 6), "6": ("fig4_9", 3), "4": ("fig4_10", 6)}


def curvature_parts(c0: int, a0: int = 20, b0: int = 1) -> tuple[sp.Symbol, sp.Expr, sp.Expr]:
    """(θ, r² + 2r′² − r r″, r² + r′²) of the model's star r(θ) (:func:`bd.star_radius`)."""
    th = sp.Symbol("theta", real=True)
    r = bd.star_radius(th, a0=a0, b0=b0, c0=c0)  # a0 + b0 sin(c0 θ + π/2) = a0 + b0 cos c0θ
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
    x, y = bd.X, bd.Y
    g = S(x, y) - s0
    b0 = bd.beta0_of(R0, x, y)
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
                domain=Domain({x: (-30, 30), y: (-30, 30), R0: (45, 60)}, constraints=(b0,)),
            )
        )
    rr = sp.Symbol("r", positive=True)
    t = sp.Symbol("t", real=True)
    for c0, (scen, _R) in STARS.items():
        c = int(c0)
        gam = sp.expand_trig(bd.star(c0=c).gamma)  # the model's γ, cos(c θ) expanded
        bb = bd.beta0_of(50, x, y)
        Gs = 2 * bb * grad(gam) - gam * grad(bb)
        qG = (Gs[0] * x + Gs[1] * y).subs({x: rr * sp.cos(t), y: rr * sp.sin(t)}, simultaneous=True)
        polar = 2 * rr * (bd.beta0_of(50, 0, 0) - rr * bd.star_radius(t, c0=c))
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
    # Prop. 5.3.3 on a neighbourhood of ∂S
    out.extend(hessian_near_boundary())
    # Eq. (4.11)'s boundary and Assumption 2
    out.append(star_without_atan2())
    out.append(hat_boundary_assumption_2())
    # Eq. (4.12): where the minima of φ̂ are, for a range of κ
    out.extend(phi_hat_gradient_factorisation())
    out.extend(phi_hat_minima())
    # Assumption 1: N < N_max by the circle packing of Sec. 5.2.1's footnote
    for lobes, name, n, d, sec, lit in ASSUMPTION_1:
        out.append(assumption_1(lobes, name, n, d, sec, lit))
    # Assumption 3: no narrow corridors (Secs. 4.2.1 and 5.2.1)
    for lobes, name, rng, frac, sec in ASSUMPTION_3:
        out.append(assumption_3(lobes, name, rng, frac, sec))
    return out


#: (lobes, scenario, N, circle radius, section, literal): Ch. 4 packs the robots' disks
#: (radius r); the footnote of Sec. 5.2.1 packs circles of radius d = δ as printed, and the
#: robots' separation δ means circles of radius δ/2 (corrected)
ASSUMPTION_1: tuple[tuple[int, str, int, sp.Expr, str, bool], ...] = (
    (5, "fig4_8", 20, sp.Integer(2), "Sec. 4.2.1", True),
    (6, "fig4_9", 40, sp.Integer(1), "Sec. 4.2.1", True),
    (4, "fig4_10", 30, sp.Integer(2), "Sec. 4.2.1", True),
    (5, "fig5_3_i-iv", 40, sp.Integer(2), "Sec. 5.2.1", True),
    (5, "fig5_3_i-iv", 40, sp.Integer(1), "Sec. 5.2.1", False),
)


def assumption_1(c0: int, scen: str, n: int, d: sp.Expr, sec: str, literal: bool) -> Packing:
    """Assumption 1 (N < N_max) for a star scenario as the packing of N + 1 circles."""
    t = sp.Symbol("t", real=True)
    r = bd.star_radius(t, c0=c0)
    ch5 = sec.startswith("Sec. 5")
    ident = f"{sec[5:]}/assumption-1/{scen.split('_i')[0]}"
    if ch5:
        ident += "" if literal else "/corrected"
    what = (
        "circles of radius d = δ = 2 (as printed in the footnote)"
        if ch5 and literal
        else "circles of radius δ/2 = 1 (centres δ apart)"
        if ch5
        else f"the robots' disks (radius r = {d})"
    )
    return Packing(
        id=ident,
        curve=(r * sp.cos(t), r * sp.sin(t)),
        var=t,
        radius=d,
        count=n + 1,
        title=f"Assumption 1, N = {n} < N_max: {n + 1} disjoint {what} centred on the "
        f"{c0}-lobe star ({scen})",
        provenance=f"{sec}, Assumption 1; N_max by the circle packing of the footnote of "
        "Sec. 5.2.1",
        assumptions=("the star r = 20 + cos(c0 θ) (a0 = 20, b0 = 1, d0 = π/2)",),
        literal=literal,
        erratum_of=None if literal else f"{sec[5:]}/assumption-1/{scen.split('_i')[0]}",
        note=(
            "N_max is the footnote's greedy count from θ = 0; the certificate is its centres "
            "(pairwise > 2d apart, re-checked in Arb), the bound ⌊L/2d⌋ holds for any packing."
        ),
    )


#: (lobes, scenarios, range, k in π ρ0 / k, section): Ch. 4 uses R and π ρ0/3, Ch. 5 δ and π ρ0/2
ASSUMPTION_3: tuple[tuple[int, str, int, int, str], ...] = (
    (5, "fig4_8, fig4_14", 6, 3, "Sec. 4.2.1"),
    (6, "fig4_9", 3, 3, "Sec. 4.2.1"),
    (4, "fig4_10", 6, 3, "Sec. 4.2.1"),
    (5, "fig5_3_i-iv (delta = 2)", 2, 2, "Sec. 5.2.1"),
)


@cache
def assumption_3_margin(c0: int, R: int, frac: int, n: int = 1440) -> float:
    """A sampled (not rigorous) margin of Assumption 3: the least distance between boundary
    points whose shorter arc is at least π ρ0 / k, minus R (arc lengths by the trapezoid
    rule on n points)."""
    import numpy as np

    ts = sp.Symbol("theta", real=True)
    rs = bd.star_radius(ts, c0=c0)  # the model's curve and its derivatives, lambdified
    th = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r, r1, r2 = (
        np.broadcast_to(np.asarray(sp.lambdify(ts, e, "numpy")(th), dtype=float), th.shape)
        for e in (rs, sp.diff(rs, ts), sp.diff(rs, ts, 2))
    )
    speed = np.sqrt(r**2 + r1**2)
    rho = speed**3 / np.abs(r**2 + 2 * r1**2 - r * r2)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (speed + np.roll(speed, -1)) * 2 * np.pi / n)])
    L = cum[-1]
    P = np.column_stack([r * np.cos(th), r * np.sin(th)])
    arc = np.abs(cum[:n, None] - cum[None, :n])
    short = np.minimum(arc, L - arc)
    chord = np.linalg.norm(P[:, None, :] - P[None, :, :], axis=2)
    held = short >= np.pi * rho[:, None] / frac
    return float(chord[held].min() - R)


def assumption_3(c0: int, scen: str, R: int, frac: int, sec: str) -> RegionSign:
    """Assumption 3 as a certified sufficient condition over pairs of boundary points.

    Points q(θ0), q(θ0 + D) of the star r = 20 + cos(c0 θ).  The shorter arc between them is
    at most S·w, with S = √(441 + c0²) ≥ ‖q′(θ)‖ = √(r² + r′²) and w = π − ||D| − π| the
    wrapped angle (|D| ≤ 2π on the box).  The pair is constrained by the assumption only if
    that arc is ≥ π ρ0 / k, ρ0 = (r² + r′²)^{3/2} / |r² + 2r′² − r r″| at θ0.  So
    max(‖q0 − q‖² − R², π (r² + r′²)^{3/2} − k S w |r² + 2r′² − r r″|) > 0 everywhere
    implies the assumption (the first term: far enough; the second: not constrained).
    """
    t0, D = sp.Symbol("theta0", real=True), sp.Symbol("D", real=True)
    th, num, den = curvature_parts(c0)
    num0, den0 = num.subs(th, t0), den.subs(th, t0)
    ra, rb = bd.star_radius(t0, c0=c0), bd.star_radius(t0 + D, c0=c0)
    chord2 = ra**2 + rb**2 - 2 * ra * rb * sp.cos(D)
    S = sp.sqrt((20 + 1) ** 2 + c0**2)  # ‖q′‖² = r² + r′² ≤ (a0 + b0)² + (b0 c0)²
    w = sp.pi - sp.Abs(sp.Abs(D) - sp.pi)
    A = chord2 - R**2
    B = sp.pi * den0 ** sp.Rational(3, 2) - frac * S * w * sp.Abs(num0)
    expr = sp.Max(A, B)
    label = "R" if sec.startswith("Sec. 4") else "δ"
    return RegionSign(
        id=f"{sec[5:]}/assumption-3/star{c0}" + ("" if frac == 3 else "/delta"),
        expr=expr,
        rel=">0",
        variables=(t0, D),
        box=((-4, 4), (-4, 4)),
        title=f"Assumption 3 (no narrow corridors), {label} = {R}, π ρ0/{frac}: the "
        f"{c0}-lobe star ({scen})",
        provenance=f"{sec}, Assumption 3",
        assumptions=(
            "the star r = 20 + cos(c0 θ) about its centre (a0 = 20, b0 = 1, d0 = π/2)",
            f"{label} = {R} as in the scenario files",
        ),
        note=(
            "Certified sufficient condition: every pair of boundary points whose shorter arc "
            f"may reach π ρ0/{frac} (bounded above by √(441 + c0²)·wrapped angle) is more than "
            f"{label} apart. The bound on the arc is crude, so a failure here would be UNKNOWN, "
            "not a refutation. Sampled margin (an estimate, 1440 points): the closest "
            f"constrained pair is {assumption_3_margin(c0, R, frac):.3f} farther than {label}."
        ),
    )


def hessian_near_boundary() -> list[Claim]:
    """Prop. 5.3.3 off ∂S, for two robots on the seed's star with f = s² and g of Eq. (5.5).

    * As a neighbourhood statement the printed condition fails: with both robots 0.5 inside
      ∂S (and ‖q_12‖ ≈ 3 < Δ) the Hessian of P = f(q_1) + f(q_2) + g_12 has a negative
      eigenvalue — the tangential curvature 2 s tᵀH_s t of f = s² is negative inside for
      s < 0, and g_12 is blind to a common translation.  (With Eq. (5.4) it fails on ∂S
      already: 5.3.3/hessian-P-on-boundary/5.4.)
    * What holds, and is what stability of ∂S needs: the curvature of f across ∂S,
      nᵀH_f n = 2‖∇s‖² + 2 s nᵀH_s n (n = ∇s/‖∇s‖), is positive on the tube |s| ≤ 1/2 —
      certified below (multiplied by ‖∇s‖²).  With g_12 convex (Eq. (5.5),
      5.2.2/convex/5.5) the normal block of H_P is that positive diagonal plus a PSD
      matrix, hence positive definite on the tube (a linear-algebra step, not
      machine-checked).  The star's γ uses atan2; its derivatives are rational in (x, y)
      and the angle enters only through 2π-periodic functions, so atan2(y, x) is replaced
      by the parameter θ of the tube point ((20 + cos 5θ + σ)(cos θ, sin θ), γ = σ there).
    """
    from shapeverify.engine import PSD, Domain
    from shapeverify.model import boundaries as bd
    from shapeverify.model.pair_terms import DELTA, potential

    x1, y1, x2, y2 = sp.symbols("x_1 y_1 x_2 y_2", real=True)
    gam = bd.star().gamma
    r12 = sp.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2)
    P = (
        gam.subs({bd.X: x1, bd.Y: y1}, simultaneous=True) ** 2
        + gam.subs({bd.X: x2, bd.Y: y2}, simultaneous=True) ** 2
        + potential("5.5", 4, r12).subs(DELTA, 10)
    )
    at = {x1: sp.Rational(41, 2), y1: 0, x2: 20, y2: 3}
    HP = sp.hessian(P, (x1, y1, x2, y2)).subs(at)
    out: list[Claim] = [
        PSD(
            id="5.3.3/hessian-P-near-boundary/5.5",
            matrix=HP.applyfunc(sp.nsimplify),
            title="Hessian of P = f(q_1) + f(q_2) + g_12 (Eq. (5.5), k = 4, Δ = 10) is PSD near "
            "∂S: robots at (41/2, 0) and (20, 3), both about 0.5 inside the seed's star",
            provenance="Prop. 5.3.3 read on a neighbourhood of ∂S (the proof shows PSD on ∂S only)",
            domain=Domain(description="the fixed configuration q_1 = (41/2, 0), q_2 = (20, 3)"),
            note="Inside S, s < 0 turns the tangential curvature 2 s tᵀH_s t of f negative; g_12 "
            "does not see a common translation, so nothing compensates.",
        )
    ]
    th, sg = sp.Symbol("theta", real=True), sp.Symbol("sigma", real=True)
    X, Y = bd.X, bd.Y
    gx, gy = sp.diff(gam, X), sp.diff(gam, Y)
    hess = sp.hessian(gam, (X, Y))
    grad2 = gx**2 + gy**2
    quad = (sp.Matrix([[gx, gy]]) * hess * sp.Matrix([gx, gy]))[0, 0]
    rho = bd.star_radius(th) + sg
    pt = {X: rho * sp.cos(th), Y: rho * sp.sin(th)}
    E = 2 * grad2**2 + 2 * sg * quad
    E = E.subs(sp.atan2(Y, X), th).subs(pt, simultaneous=True)
    out.append(
        RegionSign(
            id="5.3.3/normal-curvature-tube/star5",
            expr=E,
            rel=">0",
            variables=(th, sg),
            box=((-4, 4), (sp.Rational(-1, 2), sp.Rational(1, 2))),
            title="across ∂S, ‖∇s‖² nᵀH_f n = 2‖∇s‖⁴ + 2 s ∇sᵀH_s∇s > 0 on the tube |s| ≤ 1/2 "
            "of the seed's star (f = s², corrected H_φ^II factor 2)",
            provenance="Prop. 5.3.3, Eq. (5.9), restricted to the directions normal to ∂S",
            literal=False,
            erratum_of="5.3.3/hessian-P-near-boundary/5.5",
            assumptions=(
                "the seed's star a0 = 20, b0 = 1, c0 = 5, d0 = π/2; the tube point "
                "(20 + cos 5θ + σ)(cos θ, sin θ), where s = σ",
            ),
            note="With g_12 convex (Eq. (5.5)), the normal block of H_P is this positive "
            "diagonal plus a PSD matrix: positive definite on the tube.",
        )
    )
    return out


def _hat_setting() -> tuple[sp.Symbol, sp.Symbol, sp.Expr, sp.Expr, sp.Expr]:
    """fig4_14's φ̂ setting: (x, y, s, ‖q − q_f‖², γ̂) with the seed's star written without
    atan2 — sin(5θ + π/2) = cos 5θ = Re (x + iy)⁵ / r⁵, the same s as ``bd.star()`` (claim
    4.2.2/star-without-atan2); this form encloses much tighter in Arb than the Chebyshev
    form of ``codegen.kernels.algebraic`` — and γ̂ of Eq. (4.11) with a = 50, b = 0.8,
    c = 21, d = 12 and the failed robot of radius 2 at (0, 23.5)."""
    from shapeverify.model import boundaries as bd
    from shapeverify.model.navigation import gamma_hat_of

    x, y = bd.X, bd.Y
    s = _star_without_atan2()
    d2 = x**2 + (y - sp.Rational(47, 2)) ** 2
    gh = gamma_hat_of(s, bd.star().s0, sp.sqrt(d2) - 2, 50, sp.Rational(4, 5), 21, 12)
    return x, y, s, d2, gh


def _star_without_atan2() -> sp.Expr:
    from shapeverify.model import boundaries as bd

    x, y = bd.X, bd.Y
    r2 = x**2 + y**2
    return sp.sqrt(r2) - (x**5 - 10 * x**3 * y**2 + 5 * x * y**4) / r2 ** sp.Rational(5, 2)


def star_without_atan2() -> Identity:
    """The rewrite that the φ̂ claims rely on, checked against the model's star."""
    from shapeverify.model import boundaries as bd

    x, y = bd.X, bd.Y
    return Identity.equal(
        "4.2.2/star-without-atan2",
        _star_without_atan2(),
        bd.star().s,
        title="s of the seed's star = r − Re (x + iy)⁵/r⁵ (sin(5θ + π/2) = cos 5θ)",
        provenance="Fig. 4.1; the form used by 4.5/hat-boundary and 4.5/phi-hat-minima",
        literal=False,
        domain=Domain({x: (-30, 30), y: (-30, 30)}, constraints=(x**2 + y**2 - 1,)),
    )


def hat_boundary_assumption_2() -> RegionSign:
    """Sec. 4.5 asks ∂Ŝ of Eq. (4.11) to satisfy the assumptions of Sec. 4.2; Assumption 2
    (|ρ_min| > R) fails for the seed's a = 50, b = 0.8, c = 21, d = 12 with fig4_14's
    failed robot (radius 2 at (0, 23.5)) and R = 6.

    The curvature of the level set γ̂ = 0 is |γ̂_x²γ̂_yy − 2γ̂_xγ̂_yγ̂_xy + γ̂_y²γ̂_xx| /
    ‖∇γ̂‖³; the claim R·|…| − ‖∇γ̂‖³ < 0 is stated on the thin tube |γ̂| ≤ 1/10 about ∂Ŝ in
    the box where ∂Ŝ leaves the star for the failed robot.  s is written without atan2:
    sin(5θ + π/2) = cos 5θ = (x⁵ − 10x³y² + 5xy⁴)/r⁵.
    """
    x, y, s, d2, gh = _hat_setting()
    bi = sp.sqrt(d2) - 2
    gx, gy = sp.diff(gh, x), sp.diff(gh, y)
    num = gx**2 * sp.diff(gh, y, 2) - 2 * gx * gy * sp.diff(gx, y) + gy**2 * sp.diff(gh, x, 2)
    den = (gx**2 + gy**2) ** sp.Rational(3, 2)
    R = 6
    return RegionSign(
        id="4.5/hat-boundary/assumption-2",
        expr=R * sp.Abs(num) - den,
        rel="<0",
        variables=(x, y),
        box=((sp.Rational(-13, 2), -6), (sp.Rational(203, 10), sp.Rational(208, 10))),
        constraints=(sp.Rational(1, 100) - gh**2, s - 17, bi - sp.Rational(1, 2)),
        title="∂Ŝ of Eq. (4.11) satisfies Assumption 2, |ρ_min| > R = 6 (a = 50, b = 0.8, "
        "c = 21, d = 12, failed robot at (0, 23.5)): on the tube |γ̂| ≤ 1/10 where ∂Ŝ leaves "
        "the star for the failed robot (the box [−6.5, −6] × [20.3, 20.8])",
        provenance="Sec. 4.5 ('∂Ŝ satisfies the assumptions outlined in Section 4.2'), "
        "Fig. 4.12(c), scenario fig4_14",
        assumptions=("R = 6, the influence range of fig4_14",),
        note="A contour estimate (1201² grid) puts ρ_min of ∂Ŝ at about 3.74, at "
        "(−6.25, 20.55): the neck between the star and the failed robot bends more sharply "
        "than R allows; R < 3.7 would be needed.",
    )


def phi_hat_gradient_factorisation() -> list[Identity]:
    """∇φ̂ = h G with G = 2κβ0∇γ̂ + 2γ̂q, h = γ̂ (γ̂^{2κ} + β0)^{−1/κ−1}/κ (corrected φ̂).

    By the chain rule ∇φ̂ = φ̂_γ̂ ∇γ̂ + φ̂_β0 ∇β0 with ∇β0 = −2q; the claim is its x
    component with γ̂_x a free value (the y component is the same identity with y), on
    each side of ∂Ŝ (γ̂ > 0 inside Ŝ, γ̂ < 0 outside; (γ̂²)^κ needs the sign).
    """
    kap = sp.Symbol("kappa", positive=True)
    B = sp.Symbol("beta_0", positive=True)
    gx, x = sp.symbols("gamma_x x", real=True)
    out = []
    for side, w in (
        ("inside", sp.Symbol("gammahat", positive=True)),
        ("outside", sp.Symbol("gammahat", negative=True)),
    ):
        D = (w**2) ** kap + B
        phi = phi_hat(w, B, kap, corrected=True)
        h = w * D ** (-1 / kap - 1) / kap
        out.append(
            Identity.equal(
                f"4.5/phi-hat-gradient-factorisation/{side}",
                sp.diff(phi, w) * gx + sp.diff(phi, B) * (-2 * x),
                h * (2 * kap * B * gx + 2 * w * x),
                title=f"∂φ̂/∂x = h (2κβ0 γ̂_x + 2γ̂ x), γ̂ {'>' if side == 'inside' else '<'} 0 "
                "(corrected φ̂ of Eq. (4.12))",
                provenance="Eq. (4.12); the factorisation behind 4.5/phi-hat-minima",
                literal=False,
                domain=Domain(
                    {
                        x: (-5, 5),
                        gx: (-5, 5),
                        B: (0.1, 10),
                        kap: (0.2, 3),
                        w: (0.1, 5) if side == "inside" else (-5, -0.1),
                    }
                ),
            )
        )
    return out


#: the κ range certified for φ̂'s minima (Eq. (4.12))
KAPPA = (sp.Rational(1, 10), sp.Integer(10))


def phi_hat_minima() -> list[RegionSign]:
    """Every local minimum of φ̂ (Eq. (4.12), corrected form) lies on ∂Ŝ, for every κ in
    [1/10, 10], for the seed's a = 50, b = 0.8, c = 21, d = 12 and fig4_14's failed robot
    (radius 2 at (0, 23.5)).

    Off ∂Ŝ, ∇φ̂ = h·G with G = 2κβ0∇γ̂ + 2γ̂q and h = γ̂ (γ̂^{2κ} + β0)^{−1/κ−1}/κ, whose
    sign is that of γ̂ (this factorisation is the κ-version of the one proved for φ).  So a
    critical point off ∂Ŝ has G = 0, i.e. (a) the tangential derivative x γ̂_y − y γ̂_x is
    0, and (b) κ = Q := −γ̂‖q‖² / (β0 q·∇γ̂); and there the Hessian is h·J_G, which is not
    positive semidefinite when −det(sym J_G) > 0 or −γ̂ tr J_G > 0 (J_G at κ = Q).  Near
    points where ∇γ̂ = 0, G ≠ 0 follows from γ̂²‖q‖² > κ_hi² β0² ‖∇γ̂‖².  The claim is the
    disjunction of these six conditions; each box of the subdivision is settled by one of
    them.

    The region is W minus the band s − b·s0 < 1 next to γ̂'s singular curve, minus the
    collar β_i < 1/2 about the failed robot, minus the layer ‖q‖² > 2499 at ∂W (there φ̂
    tends to its maximum 1).  Two pieces, in polar coordinates about the star's centre
    (angle scaled by 20, so boxes are about square) and about the failed robot (scaled by
    5, out to 6 from its centre).  s is the star's without atan2 (see :func:`_hat_setting`).
    """
    x, y, s, d2, gh = _hat_setting()
    r2 = x**2 + y**2
    b0 = bd.beta0_of(50, x, y)
    gx, gy = sp.diff(gh, x), sp.diff(gh, y)
    kap = sp.Symbol("kappa", positive=True)
    G = [2 * kap * b0 * gx + 2 * gh * x, 2 * kap * b0 * gy + 2 * gh * y]
    J = sp.Matrix([[sp.diff(g, v) for v in (x, y)] for g in G])
    Q = -gh * r2 / (b0 * (x * gx + y * gy))
    det = (J[0, 0] * J[1, 1] - ((J[0, 1] + J[1, 0]) / 2) ** 2).xreplace({kap: Q})
    tr = (J[0, 0] + J[1, 1]).xreplace({kap: Q})
    lo, hi = KAPPA
    branches = (
        (x * gy - y * gx) ** 2,
        lo - Q,
        Q - hi,
        gh**2 * r2 - hi**2 * b0**2 * (gx**2 + gy**2),
        -det,
        -gh * tr,
    )
    a, t = sp.Symbol("rho", positive=True), sp.Symbol("u", real=True)
    pieces = {
        "star-polar": (
            {x: a * sp.cos(t / 20), y: a * sp.sin(t / 20)},
            ((16, 50), (-64, 64)),
            (s - 17, d2 - 36, 2499 - r2),
            "ρ ∈ [16, 50] from the star's centre, outside 6 of the failed robot",
        ),
        "robot-polar": (
            {x: a * sp.cos(t / 5), y: sp.Rational(47, 2) + a * sp.sin(t / 5)},
            ((sp.Rational(5, 2), 6), (-16, 16)),
            (s - 17,),
            "2.5 ≤ ρ ≤ 6 from the failed robot's centre",
        ),
    }
    out = []
    for name, (sub, box, cons, where) in pieces.items():
        out.append(
            RegionSign(
                id=f"4.5/phi-hat-minima/{name}",
                # unevaluated: sympy's Max would spend seconds comparing the branches
                expr=sp.Max(*(e.xreplace(sub) for e in branches), evaluate=False),
                rel=">0",
                variables=(a, t),
                box=box,
                constraints=tuple(c.xreplace(sub) for c in cons),
                budget=60.0,
                title=f"all local minima of φ̂ lie on ∂Ŝ for every κ ∈ [{lo}, {hi}] "
                f"(a = 50, b = 0.8, c = 21, d = 12, failed robot at (0, 23.5)): {where}",
                provenance="Eq. (4.12) ('κ > 0 is chosen large enough to ensure all minima "
                "of φ̂ lie on ∂Ŝ'), Sec. 4.5, Fig. 4.12, scenario fig4_14",
                literal=False,
                assumptions=(
                    "φ̂ in the corrected form (outer exponent 1/κ, 4.5/phi-hat-one-on-dW)",
                    "W minus the band s − 0.8·20 < 1, the collar β_i < 1/2 and ‖q‖² > 2499",
                ),
                note="So the smallest κ with this property is at most 1/10 on the region "
                "(the seed's κ = 1 is inside the certified range). Numerically (1601² grid) "
                "no spurious minimum appears for κ ∈ [0.02, 3]; at κ = 0.01 a grid minimum "
                "shows at (−5.55, 16.1), next to the excluded band.",
            )
        )
    return out
