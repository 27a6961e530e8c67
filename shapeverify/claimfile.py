"""User claim files for ``shapeverify check CLAIMS.toml``.

A claim file states claims about the user's own boundary and controller.  All
expressions go through the safe parser (:mod:`shapeverify.expr_parser`).

Format
------
.. code-block:: toml

    format = 1
    # optional: a boundary and workspace, with the same keys as in scenario files;
    # they make the names gamma, phi, psi, f (= gamma**2) and beta0 available.
    [boundary]
    type = "star"
    [workspace]
    R0 = 50

    [[claim]]                      # an identity in x, y
    id = "pythagoras"
    kind = "identity"
    lhs = "sin(x)**2 + cos(x)**2"
    rhs = "1"                      # or: expr = "..." (meaning expr == 0)

    [[claim]]                      # a sign condition on a box or a disk
    id = "phi-nonneg"
    kind = "sign"
    expr = "phi"
    relation = ">=0"               # >=0 | >0 | <=0 | <0
    region = { disk = [0, 0, 45] } # or { box = [xmin, xmax, ymin, ymax] }

    [[claim]]                      # V-dot along a seed controller for N robots
    id = "vdot"
    kind = "derivative"
    controller = "4.3"             # 4.3 | 4.8 (need [boundary]) | 5.3 | user
    robots = 2
    V = "phi"                      # per robot, summed over the team (Eq. (4.9))
    relation = "=="                # == (with claimed) | <=0
    claimed = "-(phi_x**2 + phi_y**2)*fN"

    # every region claim may set max_boxes (the branch-and-bound's boxes) and rlimit (z3's
    # work units on algebraic claims): the work budgets the CLI names when they run out

    [[claim]]                      # gradient claims on a region (each an exact sign claim)
    id = "gamma-grows-outwards"
    kind = "monotone"              # monotone (along = x|y|r|theta, direction) |
    expr = "gamma"                 # lipschitz (L = 5: ‖∇expr‖ ≤ L) | no_critical_points
    along = "r"
    region = { annulus = [0, 0, 1, 45] }

    [[claim]]                      # every critical point of expr in the region is on a curve
    id = "phi-critical-on-boundary"
    kind = "critical_points"
    expr = "phi"
    on = "gamma"                   # the curve gamma = 0, i.e. the boundary
    region = { within = "W", minus_disk = [[0, 0, 1]] }

    [[claim]]                      # a limit, optionally with positive parameters
    id = "decay"
    kind = "limit"
    parameters = ["a"]
    expr = "a*x/(1 + x)"
    var = "x"
    at = "oo"                      # a number, oo or -oo; side = "+" | "-" for a finite one
    value = "a"

    [[claim]]                      # Hessian positive semidefinite at given points
    id = "convex"
    kind = "hessian_psd"
    expr = "x**4 + y**2"
    points = [[1, 0], [0.5, 2]]

Names
-----
Everywhere: ``x, y`` and ``r, theta`` (polar about the boundary's centre).  With a
``[boundary]``: ``gamma, phi, psi, f, beta0``.  In ``claimed`` of a 4.3 derivative:
``phi_x, phi_y`` (∇φ at the robot), ``fN`` = f(N_i), ``gT`` = g(T_i) (arbitrary
functions with values in (0, 1)).  ``controller = "hybrid"`` is Fig. 4.13's controller II
(Eq. (4.3) with φ̂, ψ̂ about a failed robot at free ``x_f, y_f`` in W; ``hat`` = {a, b, c,
d, kappa}); there ``phi_x, phi_y`` are ∇φ̂ and ``phi_hat``, ``psi_hat`` are named.  For
4.8 (``immobile`` robots at free positions ``a_k, b_k`` in W, ``beta`` = corrected |
literal, robot ``radius``) also ``vort_x, vort_y``: Σ_k h(H_ik)·∇×β_k, with h an
arbitrary function.  For 5.3 the per-robot V may also use ``vx, vy``
and ``f``; ``pair`` (an expression in ``rho``, the distance) adds Σ_edges pair(‖q_ij‖)
to V; ``interaction`` = none | 5.4 | 5.5 with ``k``, ``Delta`` and damping ``c``.

Size: the claim-file format is one schema (pydantic models for every claim kind and region)
plus the builders that turn each validated table into an engine claim; splitting schema from
builders would put each kind's rules in two places.
"""

from __future__ import annotations

import re
import tomllib
from fractions import Fraction
from itertools import combinations
from pathlib import Path
from typing import Any, Literal

import sympy as sp
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictFloat,
    StrictInt,
    ValidationError,
    model_validator,
)

from .engine import PSD, Claim, Domain, FunctionSpec, Identity, Sign, along_flow
from .engine.budget import GuardExpired, wall_guard
from .errors import ClaimError, ExpressionError, ScenarioError, ShapeverifyError
from .expr_parser import parse_expression, parse_number
from .model import boundaries as bd
from .model.navigation import ShapeModel, curl_z, grad
from .scenario import BoundarySpec, WorkspaceSpec

#: What a claim's id may be (:attr:`ClaimSpec.id`).
CLAIM_ID_PATTERN = r"^[A-Za-z0-9][A-Za-z0-9_.:/=+-]{0,119}$"


class _Strict(BaseModel):
    # unknown keys are errors, NaN/inf are not numbers, no bool-as-int
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Region(_Strict):
    """Where a claim is stated: one bounding shape (``box``, ``disk``, ``annulus`` or a
    convex ``polygon``; default: the workspace's bounding box), intersected with
    ``inside = "S"`` (γ < 0), ``outside = "S"`` (γ > 0), ``within = "W"`` (β0 > 0) and
    minus the disks of ``minus_disk``."""

    box: tuple[StrictFloat, StrictFloat, StrictFloat, StrictFloat] | None = None
    disk: tuple[StrictFloat, StrictFloat, StrictFloat] | None = None
    annulus: tuple[StrictFloat, StrictFloat, StrictFloat, StrictFloat] | None = None
    polygon: list[tuple[StrictFloat, StrictFloat]] | None = Field(None, max_length=64)
    inside: Literal["S"] | None = None
    outside: Literal["S"] | None = None
    within: Literal["W"] | None = None
    minus_disk: list[tuple[StrictFloat, StrictFloat, StrictFloat]] = Field(
        default_factory=list, max_length=16
    )

    @model_validator(mode="after")
    def _one(self) -> Region:
        shapes = [k for k in ("box", "disk", "annulus", "polygon") if getattr(self, k) is not None]
        if len(shapes) > 1:
            raise ValueError(
                f"give one bounding shape, not {' and '.join(shapes)} (intersect with "
                "inside/outside/within/minus_disk instead)"
            )
        if self.inside and self.outside:
            raise ValueError("region.inside and region.outside exclude each other")
        if self.box is not None:
            x0, x1, y0, y1 = self.box
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f"region.box = {list(self.box)} is empty; need x0 < x1, y0 < y1")
        if self.disk is not None and not self.disk[2] > 0:
            raise ValueError(f"region.disk radius must be > 0, got {self.disk[2]}")
        if self.annulus is not None and not 0 <= self.annulus[2] < self.annulus[3]:
            raise ValueError(
                f"region.annulus = [cx, cy, r_in, r_out] needs 0 ≤ r_in < r_out, got "
                f"{list(self.annulus)}"
            )
        if self.polygon is not None:
            _check_convex(self.polygon)
        for d in self.minus_disk:
            if not d[2] > 0:
                raise ValueError(f"region.minus_disk radius must be > 0, got {d[2]}")
        return self


def _check_convex(poly: list[tuple[float, float]]) -> None:
    if len(poly) < 3:
        raise ValueError("region.polygon needs at least 3 vertices")
    turns = []
    for k in range(len(poly)):
        (ax, ay), (bx, by), (cx, cy) = poly[k], poly[(k + 1) % len(poly)], poly[(k + 2) % len(poly)]
        turns.append((bx - ax) * (cy - by) - (by - ay) * (cx - bx))
    if not (all(t > 0 for t in turns) or all(t < 0 for t in turns)):
        raise ValueError(
            "region.polygon must be convex with its vertices in order (split a non-convex "
            "region into convex claims)"
        )


class ClaimSpec(_Strict):
    #: printed on terminals and in reports and part of file names: letters, digits and
    #: ``_ - . / : = +``, at most 120 characters (no control characters or spaces)
    id: str = Field(min_length=1, max_length=120, pattern=CLAIM_ID_PATTERN)
    kind: Literal[
        "identity",
        "sign",
        "derivative",
        "hessian_psd",
        "monotone",
        "lipschitz",
        "no_critical_points",
        "critical_points",
        "limit",
    ]
    #: critical_points: the curve (an expression, the curve is where it is 0) on which
    #: every critical point of expr in the region lies
    on: str | None = None
    #: limit: lim_{var → at (side)} expr == value; var is x, y or one of ``parameters``
    var: str | None = None
    at: str | None = None
    side: Literal["+", "-"] = "+"
    value: str | None = None
    #: limit: names of positive real parameters the expressions may use
    parameters: list[str] = Field(default_factory=list, max_length=8)
    #: monotone: the variable (x, y, r or theta) and the direction
    along: Literal["x", "y", "r", "theta"] | None = None
    direction: Literal["increasing", "decreasing"] = "increasing"
    #: lipschitz: the constant L (‖∇expr‖ ≤ L on the region)
    L: StrictFloat | StrictInt | str | None = None
    title: str = ""
    expr: str | None = None
    lhs: str | None = None
    rhs: str | None = None
    relation: str | None = None
    region: Region | None = None
    controller: Literal["4.3", "4.8", "hybrid", "5.3", "user"] | None = None
    #: controller = "hybrid": its controller II (Eq. (4.3) with φ̂, ψ̂ of Eqs. (4.11)–(4.12))
    #: about a failed robot at free (x_f, y_f) in W; a, b, c, d, κ of Eq. (4.11)–(4.12)
    hat: dict[Literal["a", "b", "c", "d", "kappa"], StrictFloat | StrictInt] = Field(
        default_factory=lambda: {"a": 50, "b": 0.8, "c": 21, "d": 12, "kappa": 1}
    )
    #: controller = "4.8": immobile robots (fixed at free positions a_k, b_k), β0 of β_k at
    #: the immobile robot ("corrected") or at q_i as printed ("literal"), robot radius
    immobile: StrictInt = Field(default=1, ge=0, le=3)
    beta: Literal["corrected", "literal"] = "corrected"
    radius: StrictFloat | StrictInt = 1
    #: controller = "user": the scenario whose [controller.user] law the claim is about
    #: (a path relative to the claim file's folder, inside it)
    scenario: str | None = None
    robots: StrictInt = Field(default=2, ge=1, le=6)
    V: str | None = None
    claimed: str | None = None
    pair: str | None = None
    interaction: Literal["none", "5.4", "5.5"] = "none"
    k: StrictInt = 4
    Delta: StrictFloat = 10.0
    c: StrictFloat | str = 1.0
    points: list[tuple[StrictFloat | str, StrictFloat | str]] | None = Field(None, max_length=1000)
    #: work budget of the certified branch-and-bound (boxes); raise it for hard regions
    max_boxes: StrictInt = Field(200_000, ge=1, le=5_000_000)
    #: work budget of the decision procedure (z3 rlimit units) on algebraic claims
    rlimit: StrictInt = Field(1_000_000, ge=1_000, le=100_000_000)


class ClaimFile(_Strict):
    format: Literal[1] = 1
    boundary: BoundarySpec | None = None
    workspace: WorkspaceSpec | None = None
    claim: list[ClaimSpec] = Field(min_length=1)


def _names(model: ShapeModel | None) -> dict[str, sp.Expr]:
    center = model.boundary.center if model else (sp.Integer(0), sp.Integer(0))
    r, th = bd.polar(center)
    names: dict[str, sp.Expr] = {"x": bd.X, "y": bd.Y, "r": r, "theta": th}
    if model is not None:
        names.update(
            {
                "gamma": model.gamma,
                "phi": model.phi,
                "psi": model.psi,
                "f": model.shape_function,
                "beta0": model.beta0,
            }
        )
    return names


def _q(v: float) -> sp.Rational:
    """A region bound exactly as written (the decimal the user typed)."""
    return sp.Rational(repr(float(v)))


def region_parts(
    region: Region | None, model: ShapeModel | None, ws_radius: float | None
) -> tuple[tuple[tuple[sp.Expr, sp.Expr], tuple[sp.Expr, sp.Expr]], list[sp.Expr], str]:
    """(bounding box, constraints g > 0, description) of a claim's region."""
    X, Y = bd.X, bd.Y
    rad = _q(ws_radius) if ws_radius else sp.Integer(10)
    cons: list[sp.Expr] = []
    words: list[str] = []
    reg = region or Region()
    if reg.box is not None:
        x0, x1, y0, y1 = (_q(v) for v in reg.box)
        box = ((x0, x1), (y0, y1))
        words.append(f"box {list(reg.box)}")
    elif reg.disk is not None or reg.annulus is not None:
        outer = (
            reg.disk if reg.disk is not None else (reg.annulus[0], reg.annulus[1], reg.annulus[3])
        )  # type: ignore[index]
        cx, cy, r_out = (_q(v) for v in outer)
        box = ((cx - r_out, cx + r_out), (cy - r_out, cy + r_out))
        cons.append(r_out**2 - (X - cx) ** 2 - (Y - cy) ** 2)
        if reg.annulus is not None:
            r_in = _q(reg.annulus[2])
            if r_in > 0:
                cons.append((X - cx) ** 2 + (Y - cy) ** 2 - r_in**2)
            words.append(f"annulus {list(reg.annulus)}")
        else:
            words.append(f"disk {list(reg.disk)}")  # type: ignore[arg-type]
    elif reg.polygon is not None:
        pts = [(_q(a), _q(b)) for a, b in reg.polygon]
        box = ((min(p[0] for p in pts), max(p[0] for p in pts)),
               (min(p[1] for p in pts), max(p[1] for p in pts)))  # fmt: skip
        area2 = sum(
            (b[0] - a[0]) * (b[1] + a[1]) for a, b in zip(pts, pts[1:] + pts[:1], strict=True)
        )
        sign = 1 if area2 < 0 else -1  # counter-clockwise: the interior is to the left
        for a, b in zip(pts, pts[1:] + pts[:1], strict=True):
            cons.append(sign * ((b[0] - a[0]) * (Y - a[1]) - (b[1] - a[1]) * (X - a[0])))
        words.append(f"polygon of {len(pts)} vertices")
    else:
        box = ((-rad, rad), (-rad, rad))
        if ws_radius:
            cons.append(rad**2 - X**2 - Y**2)
        words.append(f"|x|, |y| ≤ {rad}" + (" inside W" if ws_radius else ""))
    if reg.inside or reg.outside or reg.within:
        if model is None:
            raise ClaimError("region.inside/outside/within need a [boundary] and [workspace]")
        if reg.inside:
            cons.append(-model.gamma)
            words.append("inside S (γ < 0)")
        if reg.outside:
            cons.append(model.gamma)
            words.append("outside S (γ > 0)")
        if reg.within:
            cons.append(model.beta0)
            words.append("in W (β0 > 0)")
    for cx, cy, r in reg.minus_disk:
        cons.append((X - _q(cx)) ** 2 + (Y - _q(cy)) ** 2 - _q(r) ** 2)
        words.append(f"minus the disk ({cx}, {cy}, {r})")
    if reg.inside or reg.outside or reg.within or reg.minus_disk or reg.polygon is not None:
        _check_nonempty(box, cons, ", ".join(words))
    return box, cons, ", ".join(words)


def _check_nonempty(
    box: tuple[tuple[sp.Expr, sp.Expr], tuple[sp.Expr, sp.Expr]],
    cons: list[sp.Expr],
    words: str,
) -> None:
    """A region with no point is an error, not a vacuous PROVED: look for a point strictly
    inside on a 65 × 65 grid of the bounding box (then at its midpoints), confirmed
    exactly (Arb enclosures of every constraint > 0 at that rational point)."""
    import numpy as np

    from .engine.arb_compile import compile_arb
    from .engine.krawczyk import arb_q

    (x0, x1), (y0, y1) = box
    fs = [sp.lambdify((bd.X, bd.Y), g, "numpy") for g in cons]
    exact = [compile_arb(g, [bd.X, bd.Y]) for g in cons]
    for n in (64, 256):
        xs = [x0 + (x1 - x0) * sp.Rational(i, n) for i in range(n + 1)]
        ys = [y0 + (y1 - y0) * sp.Rational(j, n) for j in range(n + 1)]
        X, Y = np.meshgrid(np.array(xs, dtype=float), np.array(ys, dtype=float))
        ok = np.ones_like(X, dtype=bool)
        with np.errstate(all="ignore"):
            for f in fs:
                ok &= np.asarray(f(X, Y), dtype=float) > 0
        for j, i in zip(*np.nonzero(ok), strict=True):
            pt = [arb_q(_frac(xs[i])), arb_q(_frac(ys[j]))]
            if all(e(pt) > 0 for e in exact):
                return
    raise ClaimError(
        f"region ({words}) has no point: none of a 257 × 257 grid of its bounding box "
        "satisfies every condition — check inside/outside/within/minus_disk (a region "
        "thinner than the grid needs a tighter bounding shape)"
    )


def _frac(v: sp.Expr) -> Fraction:
    r = sp.Rational(v)
    return Fraction(int(r.p), int(r.q))


def _region_domain(
    region: Region | None, ws_radius: float | None, model: ShapeModel | None = None
) -> Domain:
    (bx, by), cons, words = region_parts(region, model, ws_radius)
    return Domain(
        {bd.X: (float(bx[0]), float(bx[1])), bd.Y: (float(by[0]), float(by[1]))},
        constraints=tuple(cons),
        description=words,
    )


def _parse(
    text: str | None, names: dict[str, sp.Expr], field: str, functions: Any = None
) -> sp.Expr:
    if text is None:
        raise ClaimError(f"field '{field}' is required for this kind of claim")
    try:
        return parse_expression(text, names, functions)
    except ExpressionError as exc:
        raise ClaimError(f"field '{field}': {exc}") from None


def _build(
    spec: ClaimSpec,
    model: ShapeModel | None,
    ws_radius: float | None,
    source: str,
    folder: Path | None = None,
) -> list[Claim]:
    names = _names(model)
    title = spec.title or spec.id
    prov = f"user claim file {source}"
    dom = _region_domain(spec.region, ws_radius, model)
    if spec.kind == "identity":
        if spec.expr is not None:
            e = _parse(spec.expr, names, "expr")
            return [Identity(id=spec.id, title=title, provenance=prov, expr=e, domain=dom)]
        lhs, rhs = _parse(spec.lhs, names, "lhs"), _parse(spec.rhs, names, "rhs")
        return [Identity.equal(spec.id, lhs, rhs, title=title, provenance=prov, domain=dom)]
    if spec.kind == "sign":
        rel = spec.relation or ">=0"
        if rel not in (">=0", ">0", "<=0", "<0"):
            raise ClaimError(f"field 'relation': must be >=0, >0, <=0 or <0, got {rel!r}")
        e = _parse(spec.expr, names, "expr")
        if e.free_symbols <= {bd.X, bd.Y} and e.free_symbols:
            return [_region_sign(spec, e, rel, model, ws_radius, title, prov, dom)]
        return [Sign(id=spec.id, title=title, provenance=prov, expr=e, rel=rel, domain=dom)]
    if spec.kind == "hessian_psd" and not spec.points and spec.region is None:
        raise ClaimError(
            "field 'points': give at least one [x, y] point, or a region for PSD on a region"
        )
    if spec.kind == "hessian_psd" and not spec.points:
        # PSD on a region: the 2×2 Hessian's principal minors, min(H_xx, H_yy, det H) ≥ 0,
        # through the same chain (exact sign, certified branch-and-bound, search)
        e = _parse(spec.expr, names, "expr")
        H = sp.hessian(e, (bd.X, bd.Y))
        minors = sp.Min(H[0, 0], H[1, 1], H.det())
        c = _region_sign(spec, minors, ">=0", model, ws_radius, title, prov, dom)
        c.note = "PSD of the 2×2 Hessian ⟺ H_xx ≥ 0, H_yy ≥ 0 and det H ≥ 0 (principal minors)"
        return [c]
    if spec.kind == "hessian_psd":
        e = _parse(spec.expr, names, "expr")
        H = sp.hessian(e, (bd.X, bd.Y))
        out: list[Claim] = []
        for k, (px, py) in enumerate(spec.points):
            try:
                pt = {bd.X: _exact(px), bd.Y: _exact(py)}
            except ExpressionError as exc:
                raise ClaimError(f"field 'points[{k}]': {exc}") from None
            out.append(
                PSD(
                    id=f"{spec.id}[{k}]",
                    title=f"{title} at ({px}, {py})",
                    provenance=prov,
                    matrix=H.subs(pt),
                    domain=Domain(description=f"the point ({px}, {py})"),
                )
            )
        return out
    if spec.kind == "critical_points":
        return [_critical_claim(spec, names, model, ws_radius, title, prov, dom)]
    if spec.kind == "limit":
        return [_limit_claim(spec, names, title, prov)]
    if spec.kind in ("monotone", "lipschitz", "no_critical_points"):
        return [_gradient_claim(spec, names, model, ws_radius, title, prov, dom)]
    if spec.controller == "user":
        return [_derivative_user(spec, _claim_scenario(spec, folder), title, prov)]
    if spec.scenario is not None:
        raise ClaimError("field 'scenario' is read with controller = 'user' only")
    return [_derivative(spec, model, title, prov)]


def _gradient_claim(
    spec: ClaimSpec,
    names: dict[str, sp.Expr],
    model: ShapeModel | None,
    ws_radius: float | None,
    title: str,
    prov: str,
    dom: Domain,
) -> Claim:
    """Claims about the gradient of ``expr`` on a region, each an exact reduction to a sign
    claim on that region (the full chain: exact sign, certified branch-and-bound, search):

    * ``monotone`` along x or y: ±∂e/∂x ≥ 0; along r or theta (polar about the boundary's
      centre): ±q̃·∇e ≥ 0 or ±q̃^⊥·∇e ≥ 0 with q̃ = q − c (r ∂/∂r and ∂/∂θ, the same sign
      for r > 0; the region must then exclude the centre);
    * ``lipschitz``: L² − ‖∇e‖² ≥ 0 (a bound on the gradient, hence a Lipschitz constant on
      convex regions);
    * ``no_critical_points``: ‖∇e‖² > 0."""
    if spec.region is None:
        raise ClaimError(f"field 'region': a {spec.kind} claim needs a region")
    e = _parse(spec.expr, names, "expr")
    if not e.free_symbols <= {bd.X, bd.Y}:
        raise ClaimError(f"field 'expr': a {spec.kind} claim is about a function of x and y")
    gx, gy = sp.diff(e, bd.X), sp.diff(e, bd.Y)
    if spec.kind == "monotone":
        if spec.along is None:
            raise ClaimError("field 'along': give x, y, r or theta")
        cx, cy = model.boundary.center if model else (sp.Integer(0), sp.Integer(0))
        dx, dy = bd.X - cx, bd.Y - cy
        rate = {"x": gx, "y": gy, "r": dx * gx + dy * gy, "theta": -dy * gx + dx * gy}
        sign = 1 if spec.direction == "increasing" else -1
        target, rel = sign * rate[spec.along], ">=0"
        what = f"{spec.direction} in {spec.along}"
    elif spec.kind == "lipschitz":
        if spec.L is None:
            raise ClaimError("field 'L': give the Lipschitz constant (‖∇expr‖ ≤ L)")
        L = _exact(spec.L)
        if not (L.is_real and L.is_nonnegative):
            raise ClaimError(f"field 'L': must be a nonnegative number, got {spec.L!r}")
        target, rel, what = L**2 - gx**2 - gy**2, ">=0", f"‖∇e‖ ≤ {spec.L}"
    else:
        target, rel, what = gx**2 + gy**2, ">0", "∇e ≠ 0"
    c = _region_sign(spec, target, rel, model, ws_radius, title, prov, dom)
    c.note = f"{spec.kind} ({what}) reduced exactly to a sign claim on the region"
    return c


def _critical_claim(
    spec: ClaimSpec,
    names: dict[str, sp.Expr],
    model: ShapeModel | None,
    ws_radius: float | None,
    title: str,
    prov: str,
    dom: Domain,
) -> Claim:
    """Every critical point of ``expr`` in the region lies on the curve ``on`` = 0
    (:class:`~shapeverify.engine.critical.CriticalSet`: an exact cofactor with a region
    proof, z3, or a certified critical point off the curve)."""
    from .engine.critical import CriticalSet

    if spec.region is None:
        raise ClaimError("field 'region': a critical_points claim needs a region")
    e = _parse(spec.expr, names, "expr")
    c = _parse(spec.on, names, "on")
    for what, v in (("expr", e), ("on", c)):
        if not v.free_symbols <= {bd.X, bd.Y}:
            raise ClaimError(f"field '{what}': a critical_points claim is about x and y only")
    return CriticalSet(**_on_region(spec, model, ws_radius, title, prov, dom), expr=e, curve=c)


_PARAM = re.compile(r"^[A-Za-z][A-Za-z0-9_]{0,30}$")


def _limit_claim(spec: ClaimSpec, names: dict[str, sp.Expr], title: str, prov: str) -> Claim:
    """lim_{var → at (side)} expr == value, with optional positive parameters."""
    from .engine.claims import Limit

    names = dict(names)
    for p in spec.parameters:
        if not _PARAM.match(p) or p in names:
            raise ClaimError(
                f"field 'parameters': {p!r} must be a new name (a letter, then letters, digits "
                "or _) that is not x, y, r, theta or a boundary function"
            )
        names[p] = sp.Symbol(p, positive=True)
    if spec.var is None or spec.var not in {"x", "y", *spec.parameters}:
        raise ClaimError("field 'var': the limit variable must be x, y or one of 'parameters'")
    var = names[spec.var]
    if spec.at is None:
        raise ClaimError("field 'at': give the limit point (a number, 'oo' or '-oo')")
    at = {"oo": sp.oo, "+oo": sp.oo, "-oo": -sp.oo}.get(spec.at.strip())
    if at is None:
        at = _parse(spec.at, {p: names[p] for p in spec.parameters}, "at")
    e = _parse(spec.expr, names, "expr")
    v = _parse(spec.value, names, "value")
    return Limit(
        id=spec.id,
        title=title,
        provenance=prov,
        expr=e,
        var=var,
        point=at,
        direction=spec.side,
        value=v,
    )


def _claim_scenario(spec: ClaimSpec, folder: Path | None) -> Any:
    """The scenario a user-law claim names: a relative path inside the claim file's folder."""
    from .scenario import load_scenario

    if spec.scenario is None:
        raise ClaimError(
            "field 'scenario': controller = 'user' names the scenario whose [controller.user] "
            'law the claim is about, e.g. scenario = "user_law.toml"'
        )
    base = (folder or Path(".")).resolve()
    rel = Path(spec.scenario)
    target = (base / rel).resolve()
    if rel.is_absolute() or ".." in rel.parts or not target.is_relative_to(base):
        raise ClaimError(
            f"field 'scenario': {spec.scenario!r} must be a relative path inside the claim "
            f"file's folder {base}"
        )
    try:
        sc = load_scenario(target)
    except ScenarioError as exc:
        raise ClaimError(f"field 'scenario': {exc}") from None
    if sc.controller.user is None:
        raise ClaimError(
            f"field 'scenario': {spec.scenario} has law = {sc.controller.law!r}, not a user law"
        )
    return sc


def _derivative_user(spec: ClaimSpec, sc: Any, title: str, prov: str) -> Claim:
    """V̇ along a user law (:func:`shapeverify.user_law_claims.team_law`) for ``robots``
    robots that all sense each other, at the scenario's parameter values (exact as written)
    and radius.  V and ``claimed`` are per-robot expressions summed over the team, over the
    boundary names, the field names of :data:`shapeverify.user_law_syntax.FIELD_NAMES` at each
    robot, the law's neighbour sums at each robot (written out over the others), the
    law's parameters and functions (σ₋, σ₊)."""
    from .expr_parser import parse_exact
    from .user_law import RI, VX, VY
    from .user_law_claims import team_law, team_sums
    from .user_law_syntax import USER_FUNCTIONS

    n = spec.robots
    rel = spec.relation or "<=0"
    if rel not in ("==", "<=0"):
        raise ClaimError(f"field 'relation': derivative claims take == or <=0, got {rel!r}")
    law = sc.user_law()
    u = sc.controller.user
    exact = {law.param_symbols[k]: parse_exact(v, what=k) for k, v in u.params.items()}
    radius = parse_exact(sc.robots.radius, what="radius")
    states, rates, sats = team_law(law, n)
    fix = {**exact, sp.Symbol("r", positive=True): radius}
    sums = [{k: v.xreplace(fix) for k, v in d.items()} for d in team_sums(law, n)]
    rates = [r.xreplace(fix) for r in rates]
    sats = [k.xreplace(fix) for k in sats]
    model = law.model
    V, claimed = sp.Integer(0), sp.Integer(0)
    for i in range(1, n + 1):
        xi, yi = sp.symbols(f"x_{i} y_{i}", real=True)
        vxi, vyi = sp.symbols(f"vx_{i} vy_{i}", real=True)
        sub = {bd.X: xi, bd.Y: yi}
        names = {k: v.subs(sub, simultaneous=True) for k, v in _names(model).items()}
        own = law._names(model, (xi, yi), radius)
        own.update({"vx": vxi, "vy": vyi, "sat": sats[i - 1]})
        names.update({k: v.xreplace({VX: vxi, VY: vyi, RI: radius}) for k, v in own.items()})
        names.update({k: law.param_symbols[k].xreplace(exact) for k in u.params})
        names.update(sums[i - 1])  # the law's neighbour sums at robot i
        if law.order == 1:
            names.pop("vx"), names.pop("vy")
        V += _parse(spec.V, names, "V", USER_FUNCTIONS)
        if rel == "==":
            claimed += _parse(spec.claimed, names, "claimed", USER_FUNCTIONS)
    rad = float(model.workspace.R0) * 0.95
    iv = {s: (-rad, rad) for s in states}
    cons = [sp.Float(rad) ** 2 - states[2 * k] ** 2 - states[2 * k + 1] ** 2 for k in range(n)]
    dom = Domain(iv, constraints=tuple(cons), description=f"{n} robots, all sensing each other")
    prov = f"{prov}; along the user law of scenario {sc.meta.name}"
    return _vdot(spec.id, V, states, rates, claimed, rel, title, prov, dom)


def _region_sign(
    spec: ClaimSpec,
    e: sp.Expr,
    rel: str,
    model: ShapeModel | None,
    ws_radius: float | None,
    title: str,
    prov: str,
    dom: Domain,
) -> Claim:
    """A sign claim in x, y on its region as a :class:`RegionSign`: the runner tries the
    exact sign proof, then certified branch-and-bound (certificate re-checked), then the
    counterexample search."""
    from .engine.certified import RegionSign

    common = _on_region(spec, model, ws_radius, title, prov, dom)
    return RegionSign(**common, expr=e, rel=rel, rlimit=spec.rlimit, exact_first=True)


def _on_region(
    spec: ClaimSpec,
    model: ShapeModel | None,
    ws_radius: float | None,
    title: str,
    prov: str,
    dom: Domain,
) -> dict[str, Any]:
    """The fields every claim about f(x, y) on the claim's region shares."""
    box, cons, words = region_parts(spec.region, model, ws_radius)
    return {
        "id": spec.id,
        "title": title,
        "provenance": prov,
        "variables": (bd.X, bd.Y),
        "box": box,
        "constraints": tuple(cons),
        "domain": dom,
        "max_boxes": spec.max_boxes,
        "assumptions": (f"region: {words}",),
    }


def _exact(v: float | str) -> sp.Expr:
    if isinstance(v, str):
        parse_number(v)
        return parse_expression(v, {})
    return sp.Rational(repr(float(v))) if isinstance(v, float) else sp.Integer(v)


def _derivative(spec: ClaimSpec, model: ShapeModel | None, title: str, prov: str) -> Claim:
    n = spec.robots
    rel = spec.relation or "<=0"
    if rel not in ("==", "<=0"):
        raise ClaimError(f"field 'relation': derivative claims take == or <=0, got {rel!r}")
    if spec.controller is None:
        raise ClaimError("field 'controller': give 4.3, 4.8, 5.3 or user")
    V = sp.Integer(0)
    states: list[sp.Symbol] = []
    rates: list[sp.Expr] = []
    claimed = sp.Integer(0)
    functions: list[FunctionSpec] = []
    iv: dict[sp.Symbol, tuple[float, float]] = {}
    cons: list[sp.Expr] = []
    rad = float(model.workspace.R0) * 0.95 if model else 10.0
    if spec.controller in ("4.3", "4.8", "hybrid"):
        if model is None:
            raise ClaimError(
                f"controller {spec.controller} needs a [boundary] and [workspace] table"
            )
        f, g = sp.Function("f"), sp.Function("g")
        functions += [FunctionSpec(f, 1, "unit"), FunctionSpec(g, 1, "unit")]
        vort = (
            _vorticity_48(spec, model, functions, iv, cons, rad)
            if spec.controller == "4.8"
            else None
        )
        field_model: Any = model
        if spec.controller == "hybrid":
            field_model = _hat_model(spec, model, iv, cons, rad)
        for i in range(1, n + 1):
            xi, yi = sp.symbols(f"x_{i} y_{i}", real=True)
            Ni, Ti = sp.symbols(f"N_{i} T_{i}", real=True)
            sub = {bd.X: xi, bd.Y: yi}
            phi = field_model.phi.subs(sub, simultaneous=True)
            psi = field_model.psi.subs(sub, simultaneous=True)
            gphi, cpsi = grad(phi, (xi, yi)), curl_z(psi, (xi, yi))
            u = -gphi * f(Ni) - cpsi * g(Ti)
            names = {k: v.subs(sub, simultaneous=True) for k, v in _names(model).items()}
            names.update({"phi_x": gphi[0], "phi_y": gphi[1], "fN": f(Ni), "gT": g(Ti)})
            if field_model is not model:
                names.update({"phi_hat": phi, "psi_hat": psi})
            if vort is not None:
                w = vort(i, xi, yi)
                u = u + w
                names.update({"vort_x": w[0], "vort_y": w[1]})
            V += _parse(spec.V, names, "V")
            if rel == "==":
                claimed += _parse(spec.claimed, names, "claimed")
            states += [xi, yi]
            rates += list(u)
            iv[xi], iv[yi] = (-rad, rad), (-rad, rad)
            cons.append(sp.Float(rad) ** 2 - xi**2 - yi**2)
    else:
        c = _exact(spec.c)
        qs = {i: sp.symbols(f"x_{i} y_{i}", real=True) for i in range(1, n + 1)}
        vs = {i: sp.symbols(f"vx_{i} vy_{i}", real=True) for i in range(1, n + 1)}
        rho = sp.Symbol("rho", positive=True)
        gexpr = {
            "none": sp.Integer(0),
            "5.4": 1 / rho**spec.k,
            "5.5": 1 / (_exact(spec.Delta) - rho) ** spec.k,
        }[spec.interaction]
        pair = _parse(spec.pair, {"rho": rho}, "pair") if spec.pair else sp.Integer(0)
        fshape = model.shape_function if model is not None else sp.Integer(0)
        edges = list(combinations(range(1, n + 1), 2))
        dist = {
            e: sp.sqrt((qs[e[0]][0] - qs[e[1]][0]) ** 2 + (qs[e[0]][1] - qs[e[1]][1]) ** 2)
            for e in edges
        }
        u_all = {}
        for i in qs:
            sub = {bd.X: qs[i][0], bd.Y: qs[i][1]}
            fi = fshape.subs(sub, simultaneous=True)
            u = []
            for k in (0, 1):
                gsum = sum(
                    (sp.diff(gexpr.subs(rho, dist[e]), qs[i][k]) for e in edges if i in e),
                    sp.Integer(0),
                )
                u.append(-sp.diff(fi, qs[i][k]) - c * vs[i][k] - gsum)
            u_all[i] = u
            names = {k: v.subs(sub, simultaneous=True) for k, v in _names(model).items()}
            names.update({"vx": vs[i][0], "vy": vs[i][1]})
            V += _parse(spec.V, names, "V")
            if rel == "==":
                claimed += _parse(spec.claimed, names, "claimed")
            states += [qs[i][0], qs[i][1]]
            rates += [vs[i][0], vs[i][1]]
            for s in (*qs[i], *vs[i]):
                iv[s] = (-rad, rad)
        for e in edges:
            V += pair.subs(rho, dist[e])
        for i in qs:
            states += list(vs[i])
            rates += u_all[i]
    dom = Domain(iv, constraints=tuple(cons), description=f"{n} robots")
    return _vdot(spec.id, V, states, rates, claimed, rel, title, prov, dom, tuple(functions))


def _hat_model(
    spec: ClaimSpec,
    model: ShapeModel,
    iv: dict[sp.Symbol, tuple[float, float]],
    cons: list[sp.Expr],
    rad: float,
) -> Any:
    """Controller II of Fig. 4.13 (:class:`shapeverify.model.hat.HatModel`): φ̂, ψ̂ about a
    failed robot at free (x_f, y_f) in W with the claim's robot radius."""
    from .model.hat import RF, XF, YF, HatModel

    h = {"a": 50, "b": 0.8, "c": 21, "d": 12, "kappa": 1, **spec.hat}
    hm = HatModel(model.boundary, model.workspace, float(h["a"]), float(h["b"]),
                  float(h["c"]), float(h["d"]), float(h["kappa"]))  # fmt: skip
    iv[XF], iv[YF] = (-rad, rad), (-rad, rad)
    cons.append(sp.Float(rad) ** 2 - XF**2 - YF**2)

    class _Fixed:  # the failed robot's radius fixed to the claim's
        phi = hm.phi.subs(RF, _exact(spec.radius))
        psi = hm.psi.subs(RF, _exact(spec.radius))

    return _Fixed


def _vorticity_48(
    spec: ClaimSpec,
    model: ShapeModel,
    functions: list[FunctionSpec],
    iv: dict[sp.Symbol, tuple[float, float]],
    cons: list[sp.Expr],
    rad: float,
) -> Any:
    """Eq. (4.8)'s vorticity around the immobile robots, from the model's β_k
    (:func:`shapeverify.model.pair_terms.beta_obstacle`): for robot i the sum over k of
    h(H_ik)·∇_i×β_k, with h an arbitrary function (the seed's σ₋σ₋ − fσ₊σ₊ has either
    sign) of a free argument H_ik; the immobile robots sit at free positions (a_k, b_k)."""
    from .model.pair_terms import RI, RJ, XI, XJ, YI, YJ, beta_obstacle

    h = sp.Function("h")
    functions.append(FunctionSpec(h, 1, "arbitrary"))
    r = _exact(spec.radius)
    R0 = sp.Symbol("R_0", positive=True)
    beta = beta_obstacle(spec.beta == "literal").subs(
        {R0: _exact(float(model.workspace.R0)), RI: r, RJ: r}, simultaneous=True
    )
    fixed = [sp.symbols(f"a_{k} b_{k}", real=True) for k in range(1, spec.immobile + 1)]
    for a, b in fixed:  # in the workspace, like the live robots
        iv[a], iv[b] = (-rad, rad), (-rad, rad)
        cons.append(sp.Float(rad) ** 2 - a**2 - b**2)

    def vort(i: int, xi: sp.Symbol, yi: sp.Symbol) -> sp.Matrix:
        w = sp.zeros(2, 1)
        for k, (a, b) in enumerate(fixed, start=1):
            bk = beta.subs({XI: xi, YI: yi, XJ: a, YJ: b}, simultaneous=True)
            Hik = sp.Symbol(f"H_{i}{k}", real=True)
            w += h(Hik) * sp.Matrix([sp.diff(bk, yi), -sp.diff(bk, xi)])
        return w

    return vort


def _vdot(
    cid: str,
    V: sp.Expr,
    states: list[sp.Symbol],
    rates: list[sp.Expr],
    claimed: sp.Expr,
    rel: str,
    title: str,
    prov: str,
    dom: Domain,
    functions: tuple[FunctionSpec, ...] = (),
) -> Claim:
    """V̇ along the rates: == claimed, or <= 0."""
    eq = rel == "=="
    bound = claimed if eq else sp.Integer(0)
    op = "==" if eq else "<="
    return along_flow(
        cid,
        V,
        states,
        rates,
        bound,
        op,
        title=title,
        provenance=prov,
        functions=functions,
        domain=dom,
    )


def _claim_id(raw: object) -> object:
    return raw.get("id", "?") if isinstance(raw, dict) else "?"


def load_claims(path: str | Path) -> list[Claim]:
    """Read a claim file; every mistake is a :class:`ClaimError` naming file, claim, field."""
    return load_claim_file(path)[0]


def load_claim_file(
    path: str | Path, guard: float | None = None
) -> tuple[list[Claim], ShapeModel | None]:
    """The claims of a claim file and its boundary model (``None`` without [boundary]).

    ``guard``: the wall-clock guard (``--guard``) for building each claim (a determinant
    of a large Hessian, a derivative along a law): one that takes longer is refused with
    a one-line error naming it, never a run that hangs."""
    p = Path(path)
    if not p.exists():
        raise ClaimError(f"{p}: no such claim file")
    try:
        data: dict[str, Any] = tomllib.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise ClaimError(f"{p}: not a UTF-8 text file ({exc.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ClaimError(f"{p}: not valid TOML: {exc}") from None
    except RecursionError:
        raise ClaimError(f"{p}: nested too deeply to be a claim file") from None
    try:
        cf = ClaimFile.model_validate(data)
    except ValidationError as exc:
        lines = [f"{p}: {exc.error_count()} problem(s):"]
        claims_raw = data.get("claim", []) if isinstance(data.get("claim"), list) else []
        for err in exc.errors():
            loc = list(err["loc"])
            where = ".".join(str(x) for x in loc)
            if loc[:1] == ["claim"] and len(loc) > 1 and isinstance(loc[1], int):
                cid = _claim_id(claims_raw[loc[1]]) if loc[1] < len(claims_raw) else "?"
                where = f"claim {loc[1]} (id {cid!r}), field {'.'.join(map(str, loc[2:]))}"
            msg = "unknown field" if err["type"] == "extra_forbidden" else err["msg"]
            lines.append(f"  - {where}: {msg}")
        raise ClaimError("\n".join(lines)) from None
    model = None
    ws_radius = None
    try:
        if cf.boundary is not None:
            ws = cf.workspace.build() if cf.workspace else bd.Workspace.of(100)
            model = ShapeModel(cf.boundary.build(), ws)
            ws_radius = float(ws.R0)
    except (ShapeverifyError, ScenarioError) as exc:
        raise ClaimError(f"{p}: [boundary]/[workspace]: {exc}") from None
    out: list[Claim] = []
    seen: set[str] = set()
    for k, spec in enumerate(cf.claim):
        if spec.id in seen:
            raise ClaimError(f"{p}: claim {k} (id {spec.id!r}): the id is used twice")
        seen.add(spec.id)
        try:
            with wall_guard(guard, "building it"):
                out.extend(_build(spec, model, ws_radius, str(p), p.parent))
        except ClaimError as exc:
            raise ClaimError(f"{p}: claim {k} (id {spec.id!r}): {exc}") from None
        except GuardExpired as exc:
            raise ClaimError(
                f"{p}: claim {k} (id {spec.id!r}): {exc}; simplify the claim or raise --guard"
            ) from None
        except (RecursionError, MemoryError) as exc:
            raise ClaimError(
                f"{p}: claim {k} (id {spec.id!r}): too large to build ({type(exc).__name__})"
            ) from None
    return out, model
