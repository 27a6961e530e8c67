"""Boundaries ∂S and the workspace W of the seed, as sympy objects.

Every boundary is described, as in Sec. 4.2.2 of the seed, by an implicit
function and a level: ∂S = {s(x, y) − s0 = 0}, with γ = s − s0 < 0 inside S and
γ > 0 outside.  Sec. 5.2.2 writes the same curve as s(x, y) = 0; there the
shape function is f = γ² (see :mod:`shapeverify.navigation`).

The split into ``s`` and ``s0`` matters for the modified navigation function of
Eq. (4.11), which uses s − b·s0: for the seed's star (Fig. 4.1) we take
s = r − b0 sin(c0 θ + d0) and s0 = a0, so that γ = r − (a0 + b0 sin(c0 θ + d0))
exactly as printed.

The workspace is W = {‖q‖ ≤ R0} with β0 = R0² − ‖q‖² (Sec. 4.1, Sec. 4.2.2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..errors import ModelError
from ..expr_parser import parse_expression

#: The planar coordinates used by every boundary.
X, Y = sp.symbols("x y", real=True)


def polar(center: tuple[sp.Expr, sp.Expr]) -> tuple[sp.Expr, sp.Expr]:
    """Return (r, θ) of (x, y) about ``center`` as sympy expressions (θ = atan2)."""
    cx, cy = center
    return sp.sqrt((X - cx) ** 2 + (Y - cy) ** 2), sp.atan2(Y - cy, X - cx)


def _exact(v: float | int | sp.Expr) -> sp.Expr:
    if isinstance(v, sp.Expr):
        return v
    if isinstance(v, int):
        return sp.Integer(v)
    return sp.Rational(repr(float(v)))


@dataclass(frozen=True)
class Boundary:
    """A closed curve ∂S = {s(x, y) − s0 = 0} with s − s0 < 0 inside.

    Attributes
    ----------
    name:
        Short kind name (``"circle"``, ``"star"``, ...).
    s:
        The implicit function s(x, y) (sympy, in :data:`X`, :data:`Y`).
    s0:
        The level of ∂S.
    center:
        An interior point q_c (the star's centre; used for θ_i in Eq. (4.5)).
    params:
        The defining parameters, for reports.
    """

    name: str
    s: sp.Expr
    s0: sp.Expr
    center: tuple[sp.Expr, sp.Expr]
    params: Mapping[str, object] = field(default_factory=dict)
    parts: tuple[Boundary, ...] = ()

    @property
    def gamma(self) -> sp.Expr:
        """γ = s(x, y) − s0 (Sec. 4.2.2)."""
        return self.s - self.s0

    def gamma_numeric(self):
        """Vectorised γ(x, y) for numpy arrays."""
        return sp.lambdify((X, Y), self.gamma, modules="numpy")

    def inside(self, x: float, y: float) -> bool:
        """True if (x, y) is strictly inside S (γ < 0), evaluated in high precision."""
        return bool(sp.N(self.gamma.subs({X: _exact(x), Y: _exact(y)}), 30) < 0)

    def curves(self, n: int = 400) -> list[np.ndarray]:
        """The closed curves of ∂S (one per part of a union), each ``(n, 2)``."""
        if self.parts:
            return [c for p in self.parts for c in p.curves(n)]
        return [self.sample_boundary(n)]

    def sample_boundary(self, n: int = 400) -> np.ndarray:
        """Points on ∂S found by bisection of γ along rays from the centre.

        Valid for star-shaped sets about :attr:`center` (the seed's assumption);
        for a union, the parts' points are concatenated.  Returns ``(m, 2)``.
        """
        if self.parts:
            return np.vstack([p.sample_boundary(n) for p in self.parts])
        g = self.gamma_numeric()
        cx, cy = (float(c) for c in self.center)
        th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
        dx, dy = np.cos(th), np.sin(th)
        lo = np.full(n, 1e-9)
        hi = np.ones(n)
        for _ in range(60):  # grow hi until outside
            out = g(cx + hi * dx, cy + hi * dy) > 0
            if np.all(out):
                break
            hi = np.where(out, hi, hi * 2)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            outside = g(cx + mid * dx, cy + mid * dy) > 0
            hi = np.where(outside, mid, hi)
            lo = np.where(outside, lo, mid)
        r = 0.5 * (lo + hi)
        return np.column_stack([cx + r * dx, cy + r * dy])


def circle(center: Sequence[float] = (0.0, 0.0), radius: float = 1.0) -> Boundary:
    """Circle: s = ‖q − c‖, s0 = R (the form of Prop. 5.3.4's proof)."""
    if radius <= 0:
        raise ModelError(f"circle radius must be positive, got {radius}")
    c = (_exact(center[0]), _exact(center[1]))
    r, _ = polar(c)
    return Boundary("circle", r, _exact(radius), c, {"center": list(center), "radius": radius})


def ellipse(
    center: Sequence[float] = (0.0, 0.0), a: float = 1.0, b: float = 1.0, angle: float = 0.0
) -> Boundary:
    """Ellipse with semi-axes a, b rotated by ``angle``: s = (x'/a)² + (y'/b)², s0 = 1."""
    if a <= 0 or b <= 0:
        raise ModelError(f"ellipse semi-axes must be positive, got a={a}, b={b}")
    c = (_exact(center[0]), _exact(center[1]))
    th = _exact(angle)
    xr = sp.cos(th) * (X - c[0]) + sp.sin(th) * (Y - c[1])
    yr = -sp.sin(th) * (X - c[0]) + sp.cos(th) * (Y - c[1])
    s = (xr / _exact(a)) ** 2 + (yr / _exact(b)) ** 2
    return Boundary(
        "ellipse", s, sp.Integer(1), c, {"center": list(center), "a": a, "b": b, "angle": angle}
    )


def superellipse(
    center: Sequence[float] = (0.0, 0.0), a: float = 7.0, b: float = 7.0, r: float = 2.5
) -> Boundary:
    """Piet Hein's superellipse ``|x/a|^r + |y/b|^r − 1`` (Fig. 5.1: a = b = 7, r = 2.5)."""
    if a <= 0 or b <= 0 or r <= 0:
        raise ModelError(f"superellipse needs a, b, r > 0, got a={a}, b={b}, r={r}")
    c = (_exact(center[0]), _exact(center[1]))
    re = _exact(r)
    s = sp.Abs((X - c[0]) / _exact(a)) ** re + sp.Abs((Y - c[1]) / _exact(b)) ** re
    return Boundary(
        "superellipse", s, sp.Integer(1), c, {"center": list(center), "a": a, "b": b, "r": r}
    )


def star_radius(
    theta: sp.Expr,
    a0: float | sp.Expr = 20,
    b0: float | sp.Expr = 1,
    c0: float | sp.Expr = 5,
    d0: float | sp.Expr = sp.pi / 2,
) -> sp.Expr:
    """r(θ) = a0 + b0 sin(c0 θ + d0): the seed's star ∂S in polar form about its centre
    (Figs. 4.1, 4.8–4.10; the zero set of :func:`star`'s γ).  The region proofs use this
    (and its derivatives) instead of retyping the curve."""
    a0e, b0e, c0e, d0e = (_exact(v) for v in (a0, b0, c0, d0))
    return a0e + b0e * sp.sin(c0e * theta + d0e)


def beta0_of(R0: float | sp.Expr, x: sp.Expr = X, y: sp.Expr = Y) -> sp.Expr:
    """β0 = R0² − ‖q‖² of the workspace W (Sec. 4.2.2) at q = (x, y): the one place the
    formula is written (:attr:`Workspace.beta0`, the proofs and the controllers use it)."""
    return _exact(R0) ** 2 - x**2 - y**2


def star(
    a0: float | sp.Expr = 20,
    b0: float | sp.Expr = 1,
    c0: float | sp.Expr = 5,
    d0: float | sp.Expr = sp.pi / 2,
    center: Sequence[float] = (0.0, 0.0),
) -> Boundary:
    """The seed's star r − (a0 + b0 sin(c0 θ + d0)) = 0 (Figs. 4.1, 4.8–4.10, 4.12).

    Encoded as s = r − b0 sin(c0 θ + d0), s0 = a0 (see the module docstring).
    Star-shaped about its centre when ``a0 > |b0|``.
    """
    a0e, b0e, c0e, d0e = (_exact(v) for v in (a0, b0, c0, d0))
    if not bool(a0e > abs(b0e)):
        raise ModelError(f"star needs a0 > |b0| (else r can be negative); got a0={a0}, b0={b0}")
    c = (_exact(center[0]), _exact(center[1]))
    r, th = polar(c)
    s = r - b0e * sp.sin(c0e * th + d0e)
    return Boundary(
        "star",
        s,
        a0e,
        c,
        {"a0": str(a0e), "b0": str(b0e), "c0": str(c0e), "d0": str(d0e), "center": list(center)},
    )


def from_expression(
    text: str,
    center: Sequence[float] = (0.0, 0.0),
    level: str | float = 0,
    name: str = "expression",
) -> Boundary:
    """A boundary from a user's expression in x, y (or r, θ about ``center``).

    The text is parsed by :func:`~shapeverify.expr_parser.parse_expression` with
    the variables ``x``, ``y``, ``r``, ``theta``; ∂S is {expr − level = 0} and the
    expression must be negative inside.
    """
    c = (_exact(center[0]), _exact(center[1]))
    r, th = polar(c)
    expr = parse_expression(text, {"x": X, "y": Y, "r": r, "theta": th})
    lev = parse_expression(str(level), {}) if isinstance(level, str) else _exact(level)
    b = Boundary(
        name, expr, lev, c, {"expression": text, "level": str(level), "center": list(center)}
    )
    cx, cy = (float(v) for v in c)
    g0 = float(sp.N(b.gamma.subs({X: c[0] + sp.Rational(1, 10**6), Y: c[1]}), 20))
    if not g0 < 0:
        raise ModelError(
            f"expression boundary '{text}' is not negative near its centre ({cx}, {cy}): "
            f"γ = {g0:.4g}; give s with s − level < 0 inside S, or set 'center' to an "
            "interior point"
        )
    return b


#: Smoothing of a part's gauge at its centre in :func:`part_length` (relative to the
#: part's size): √(s + ε²) instead of √s keeps the length form analytic there.
GAUGE_EPS = sp.Rational(1, 10)


def part_length(part: Boundary) -> sp.Expr:
    """A length-like signed function of one convex part: zero exactly on its ∂S,
    negative inside, growing linearly with the distance far from it.

    * circle (s = r, s0 = R): γ = r − R itself;
    * ellipse (s homogeneous of degree 2 about its centre, s0 = 1):
      ℓ(√(s + ε²) − √(1 + ε²)), ℓ = √(ab);
    * superellipse (degree p = its exponent): ℓ((s + εᵖ)^(1/p) − (1 + εᵖ)^(1/p)).

    s ↦ (s + εᵖ)^(1/p) is increasing, so the zero set is exactly {s = 1} and the sign
    is γ's; ε = :data:`GAUGE_EPS` keeps the root smooth at the centre, where s = 0.
    Near the curve the value is about the signed distance (exactly so on the axes for
    ε → 0), far away it is about ‖q − c‖ instead of growing like ‖q − c‖ᵖ — which is
    what lets :func:`union` pull robots in from between the regions.
    """
    if part.name == "circle":
        return part.gamma
    if part.name in ("ellipse", "superellipse"):
        p = sp.Integer(2) if part.name == "ellipse" else _exact(float(part.params["r"]))
        a, b = (_exact(float(part.params[k])) for k in ("a", "b"))
        ell = sp.sqrt(a * b)
        e = GAUGE_EPS**p
        return ell * ((part.s + e) ** (1 / p) - (part.s0 + e) ** (1 / p))
    raise ModelError(
        f"a union part must be a circle, an ellipse or a superellipse, got '{part.name}'"
    )


def harmonic_union_gamma(ells: Sequence[sp.Expr]) -> sp.Expr:
    """γ = Π_k ℓ_k / √(Σ_j Π_{k≠j} ℓ_k²) of the harmonic union (γ² = 1/Σ_k ℓ_k⁻²), in any
    expressions ℓ_k — the parts' length forms in :func:`union`, plain symbols in the
    ledger's claims about it (``proofs/ch5_analysis.py``)."""
    den = sp.Add(
        *[sp.Mul(*[ell**2 for k, ell in enumerate(ells) if k != j]) for j in range(len(ells))]
    )
    return sp.Mul(*ells) / sp.sqrt(den)


def union(parts: Sequence[Boundary], scale: float = 10.0, form: str = "harmonic") -> Boundary:
    """Union of disjoint convex regions (Sec. 5.4, Fig. 5.4; the seed gives no formula).

    ``form = "harmonic"`` (the default): with ℓ_k = :func:`part_length` of part k,

        γ = Π_k ℓ_k / √(Σ_j Π_{k≠j} ℓ_k²),   so   f = γ² = 1 / Σ_k ℓ_k⁻²,

    the harmonic soft minimum of the parts' shape functions ℓ_k².  It is zero exactly on
    the union of the boundaries, negative inside exactly one region and positive outside
    all of them (for disjoint regions the denominator never vanishes: two ℓ's are never
    zero at once).  Near part k, f = ℓ_k²(1 + O(ℓ_k²)) behaves like that part alone, and
    far from all parts it grows like the nearest part's ℓ², so −∇f keeps pulling: the
    saturated product below is flat there (Fig. 5.4(a) did not converge by t = 400).

    ``form = "saturated"``: the earlier γ = Π_k γ_k / √(L² + γ_k²) (L = ``scale``) —
    smooth and bounded, but its force decays like ‖q‖⁻³ away from quadratic γ_k's.

    The centre reported is the first part's centre.
    """
    if len(parts) < 2:
        raise ModelError("a union needs at least two parts")
    if form == "saturated":
        prod = sp.Integer(1)
        for p in parts:
            prod = prod * p.gamma / sp.sqrt(_exact(scale) ** 2 + p.gamma**2)
    elif form == "harmonic":
        prod = harmonic_union_gamma([part_length(p) for p in parts])
    else:
        raise ModelError(f"union form must be 'harmonic' or 'saturated', got {form!r}")
    return Boundary(
        "union",
        prod,
        sp.Integer(0),
        parts[0].center,
        {"parts": [p.name for p in parts], "form": form},
        tuple(parts),
    )


@dataclass(frozen=True)
class Workspace:
    """The workspace W = {‖q‖ ≤ R0} (Sec. 4.1) with β0 = R0² − ‖q‖²."""

    R0: sp.Expr

    def __post_init__(self) -> None:
        if not bool(self.R0 > 0):
            raise ModelError(f"workspace radius R0 must be positive, got {self.R0}")

    @staticmethod
    def of(R0: float | sp.Expr) -> Workspace:
        return Workspace(_exact(R0))

    @property
    def beta0(self) -> sp.Expr:
        """β0 = R0² − ‖q‖² (Sec. 4.2.2)."""
        return beta0_of(self.R0)


def check_inside_workspace(boundary: Boundary, ws: Workspace, n: int = 720) -> float:
    """Return the margin min(R0 − ‖q‖) over sampled points of ∂S; raise if ∂S leaves W.

    The seed assumes ∂S lies inside W (Assumption 6 asks for min d(∂S, ∂W) > 2Nr).
    """
    pts = boundary.sample_boundary(n)
    margin = float(ws.R0) - float(np.max(np.hypot(pts[:, 0], pts[:, 1])))
    if margin <= 0:
        raise ModelError(
            f"boundary '{boundary.name}' reaches outside the workspace R0 = {float(ws.R0)} "
            f"(by {-margin:.3g}); enlarge R0"
        )
    return margin


def check_star_shaped(boundary: Boundary, ws: Workspace, n_rays: int = 360, n_r: int = 600) -> None:
    """Refuse a boundary that is not star-shaped about its centre inside W.

    Eq. (4.2) and Sec. 4.2 need every ray from the centre to cross ∂S once: γ < 0 on the
    ray up to ∂S and > 0 beyond it.  A self-intersecting or multi-component level set (a
    figure eight, two loops) has rays with 0 or several sign changes of γ.  This is an
    input check on ``n_rays`` rays × ``n_r`` radii (sampled, not a proof: the ledger's
    certified claims are the proofs); it raises :class:`ModelError` naming the first bad
    direction.
    """
    g = sp.lambdify((X, Y), boundary.gamma, "numpy")
    cx, cy = (float(v) for v in boundary.center)
    R0 = float(ws.R0)
    reach = R0 + math.hypot(cx, cy)
    th = np.linspace(0.0, 2 * np.pi, n_rays, endpoint=False)
    r = np.linspace(reach * 1e-4, reach, n_r)
    TH, RR = np.meshgrid(th, r, indexing="ij")
    PX, PY = cx + RR * np.cos(TH), cy + RR * np.sin(TH)
    inside_w = np.hypot(PX, PY) <= R0
    with np.errstate(all="ignore"):
        G = np.broadcast_to(np.asarray(g(PX, PY), dtype=float), PX.shape)
    for k in range(n_rays):
        v = G[k][inside_w[k]]
        v = v[np.isfinite(v)]
        s = np.sign(v[np.abs(v) > 1e-12 * max(1.0, float(np.max(np.abs(v), initial=0.0)))])
        changes = int(np.count_nonzero(np.diff(s) != 0))
        if changes != 1 or (len(s) and s[0] > 0):
            ang = math.degrees(float(th[k]))
            raise ModelError(
                f"boundary '{boundary.name}' is not star-shaped about its centre "
                f"({cx:g}, {cy:g}): the ray at {ang:.1f}° meets ∂S {changes} time(s) inside W "
                "(a self-intersecting or multi-part curve); shape navigation functions "
                "(Eq. (4.2)) need exactly one crossing per ray — fix the expression or its "
                "'center'"
            )
