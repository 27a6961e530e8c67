"""Counterexample search: seeded sampling and local optimisation, exact confirmation.

The search evaluates the claim in floating point (numpy) at seeded random
points of the domain -- and, for claims with unspecified functions, for seeded
concrete members of each function class -- then polishes the most violating
points with Nelder–Mead.  A candidate becomes a counterexample only after

1. its coordinates are made exact rationals (and shrunk to the simplest
   rationals that still violate, in the spirit of Hypothesis's shrinking),
2. it is checked to lie in the domain exactly, and
3. the claim's expression at that exact point is enclosed rigorously (Arb
   balls, 60+ digits; :mod:`shapeverify.engine.arb_eval`) and the enclosure
   excludes the claimed relation.

Floating-point evidence alone never refutes, and no number of passing samples
ever proves.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import sympy as sp
from scipy.optimize import minimize

from .arb_eval import ball_str, certain_sign
from .claims import PSD, Claim, Identity, Sign
from .domain import exact_rational, rationalize
from .verdict import Counterexample


@dataclass
class SearchStats:
    points: int = 0
    instantiations: int = 0
    candidates: int = 0
    worst: float = 0.0


def instantiate(claim: Claim, expr: sp.Expr, members: dict[Any, sp.Lambda]) -> sp.Expr:
    """Replace every unspecified function by its concrete member and evaluate derivatives."""
    out = expr
    for func, lam in members.items():
        out = out.replace(func, lam)
    return out.doit()


def _violation_value(kind: str, rel: str, v: np.ndarray) -> np.ndarray:
    """How much the claim is violated at values v (> 0 means violated)."""
    if kind == "identity":
        return np.abs(v)
    return {">=0": -v, ">0": -v, "<=0": v, "<0": v}[rel]


def exact_zero(value: sp.Expr) -> bool:
    """True if ``value`` uses rational arithmetic only and is exactly 0."""
    if value.free_symbols or value.atoms(sp.Function):
        return False
    if any(not p.exp.is_Integer for p in value.atoms(sp.Pow)):
        return False
    return bool(value.doit() == 0)


def _exact_confirms(kind: str, rel: str, value: sp.Expr) -> bool:
    if rel in (">0", "<0") and exact_zero(value):
        return True  # an exact 0 violates a strict sign
    s = certain_sign(value)
    if kind == "identity":
        return s != 0
    return sign_violates(s, rel)


def sign_violates(s: int, rel: str) -> bool:
    """A rigorous sign s (+1 / −1 / 0 = undecided) contradicts ``expr rel 0``."""
    return {">=0": s == -1, ">0": s == -1, "<=0": s == 1, "<0": s == 1}[rel]


def at_point(expr: sp.Expr, pt: dict[sp.Symbol, sp.Expr]) -> sp.Expr:
    """Substitute exact values *without* sympy's automatic evaluation (which can factor
    huge integers for rational powers); the result is meant for Arb enclosure."""
    with sp.evaluate(False):
        return expr.xreplace(pt)


def _exact_point(
    syms: list[sp.Symbol], x: np.ndarray, claim: Claim | None = None
) -> dict[sp.Symbol, sp.Expr]:
    """Exact coordinates for a float point: the simplest rational near each coordinate
    that lies inside the coordinate's interval (compared exactly against the interval's
    float bounds); failing that, the float's own exact rational value, which is inside
    whenever the float is."""
    pt: dict[sp.Symbol, sp.Expr] = {}
    for s, v in zip(syms, x, strict=True):
        if s.is_integer:
            pt[s] = sp.Integer(round(v))
            continue
        if claim is None:
            pt[s] = rationalize(float(v), 10**4)
            continue
        lo, hi = (exact_rational(b) for b in claim.domain.interval(s))
        cand = [rationalize(float(v), den) for den in (10**4, 10**8, 10**12)]
        inside = [c for c in cand if lo <= c <= hi]
        pt[s] = inside[0] if inside else min(max(exact_rational(float(v)), lo), hi)
    return pt


def _shrink(syms: list[sp.Symbol], pt: dict[sp.Symbol, sp.Expr], ok: Any) -> dict:
    """Simplest rationals per coordinate that keep the violation (Hypothesis-like)."""
    best = dict(pt)
    for s in syms:
        v = float(best[s])
        for scale in (1, 2, 10, 100, 1000):
            cand = sp.Rational(round(v * scale), scale)
            if cand == best[s]:
                break
            trial = dict(best)
            trial[s] = cand
            if ok(trial):
                best = trial
                break
    return best


def search_scalar(
    claim: Identity | Sign, seed: int, n_points: int = 1000, n_functions: int = 3, polish: int = 8
) -> tuple[Counterexample | None, SearchStats]:
    """Search for a counterexample to an identity or sign claim."""
    rng = np.random.default_rng(seed)
    kind = claim.kind
    rel = getattr(claim, "rel", "==")
    syms = claim.free_symbols()
    stats = SearchStats()
    specs = list(claim.functions)
    n_inst = n_functions if specs else 1
    for inst in range(n_inst):
        members = {sp_.func: sp_.members(rng, 1)[0] for sp_ in specs}
        expr = instantiate(claim, claim.expr, members)
        stats.instantiations += 1
        esyms = [s for s in syms if s in expr.free_symbols]
        fn = sp.lambdify(esyms, expr, modules="numpy")
        pts = claim.domain.sample(syms, rng, n_points)
        if len(pts) == 0:
            continue
        cols = [syms.index(s) for s in esyms]
        with np.errstate(all="ignore"):
            vals = (
                np.asarray(fn(*pts[:, cols].T), dtype=float)
                if esyms
                else np.full(len(pts), float(sp.N(expr)))
            )
        vals = np.broadcast_to(vals, (len(pts),))
        stats.points += len(pts)
        finite = np.isfinite(vals)
        viol = np.where(finite, _violation_value(kind, rel, vals), -np.inf)
        scale = 1.0 + np.nanmax(np.abs(vals[finite])) if finite.any() else 1.0
        stats.worst = max(stats.worst, float(np.max(viol)) if len(viol) else 0.0)
        order = _spread(np.argsort(-viol), pts, syms, claim, polish)
        for k in order:
            if viol[k] <= (1e-9 * scale if kind == "identity" else 0.0):
                # nothing violating here: try local optimisation for sign claims
                if kind == "identity":
                    continue
            tries = [pts[k].copy()]
            if kind != "identity" and esyms:
                tries.insert(0, _polish(fn, cols, pts[k].copy(), claim, syms, rel))
            for x0 in tries:
                stats.candidates += 1
                cex = _confirm(claim, kind, rel, syms, x0, expr, members, seed, inst)
                if cex is not None:
                    return cex, stats
    return None, stats


def _spread(
    order: np.ndarray, pts: np.ndarray, syms: list[sp.Symbol], claim: Claim, k: int
) -> list[int]:
    """The k most violating points, greedily kept at least 5 % of the box apart (so
    that local polishing starts from different places)."""
    span = np.array(
        [max(claim.domain.interval(s)[1] - claim.domain.interval(s)[0], 1e-12) for s in syms]
    )
    chosen: list[int] = []
    for i in order:
        if len(chosen) == k:
            break
        if all(np.max(np.abs(pts[i] - pts[j]) / span) > 0.05 for j in chosen):
            chosen.append(int(i))
    return chosen


def _polish(
    fn: Any, cols: list[int], x0: np.ndarray, claim: Claim, syms: list[sp.Symbol], rel: str
) -> np.ndarray:
    lo = np.array([claim.domain.interval(s)[0] for s in syms])
    hi = np.array([claim.domain.interval(s)[1] for s in syms])
    sgn = 1.0 if rel in (">=0", ">0") else -1.0
    cons = [
        sp.lambdify(syms, c, modules="numpy")
        for c in claim.domain.constraints
        if c.free_symbols <= set(syms)
    ]

    def obj(z: np.ndarray) -> float:
        zc = np.clip(z, lo, hi)
        with np.errstate(all="ignore"):
            if any(not float(cf(*zc)) > 0 for cf in cons):
                return 1e300  # stay inside the domain
            v = float(np.asarray(fn(*zc[cols])))
        return sgn * v if np.isfinite(v) else 1e300

    try:
        res = minimize(
            obj, x0, method="Nelder-Mead", options={"maxiter": 300, "xatol": 1e-10, "fatol": 1e-14}
        )
        return np.clip(res.x, lo, hi)
    except (ValueError, FloatingPointError):  # pragma: no cover
        return x0


def _confirm(
    claim: Claim,
    kind: str,
    rel: str,
    syms: list[sp.Symbol],
    x: np.ndarray,
    expr: sp.Expr,
    members: dict[Any, sp.Lambda],
    seed: int,
    inst: int,
) -> Counterexample | None:
    pt = _exact_point(syms, x, claim)

    def ok(p: dict[sp.Symbol, sp.Expr]) -> bool:
        if not claim.domain.contains_exact(p):
            return False
        return _exact_confirms(kind, rel, at_point(expr, p))

    if not ok(pt):
        return None
    pt = _shrink(syms, pt, ok)
    val = at_point(expr, pt)
    ball = ball_str(val, 30)
    what = "is nonzero" if kind == "identity" else f"violates {_REL_TEXT[rel]}"
    return Counterexample(
        point={s.name: str(v) for s, v in pt.items()},
        functions={str(f): _lambda_text(lam) for f, lam in members.items()},
        value=ball,
        precision_digits=60,
        explanation=f"the value at this exact point {what}: Arb enclosure {ball}",
        seed=seed,
        extra={"instantiation": inst},
    )


_REL_TEXT = {">=0": "≥ 0", ">0": "> 0", "<=0": "≤ 0", "<0": "< 0"}


def _lambda_text(lam: sp.Lambda) -> str:
    args = ", ".join(str(a) for a in lam.variables)
    return f"({args}) -> {lam.expr}"


def search_psd(
    claim: PSD, seed: int, n_points: int = 300
) -> tuple[Counterexample | None, SearchStats]:
    """Find a point and vector v with vᵀ M v < 0 (rigorously enclosed)."""
    rng = np.random.default_rng(seed)
    syms = claim.free_symbols()
    syms = [s for s in syms if any(s in e.free_symbols for e in claim.matrix)]
    stats = SearchStats(instantiations=1)
    M = claim.matrix
    fn = sp.lambdify(syms, M, modules="numpy")
    pts = claim.domain.sample(syms, rng, n_points) if syms else np.zeros((1, 0))
    stats.points = len(pts)
    best: list[tuple[float, np.ndarray, np.ndarray]] = []
    for p in pts:
        with np.errstate(all="ignore"):
            A = np.asarray(fn(*p), dtype=float)
        if not np.all(np.isfinite(A)):
            continue
        A = 0.5 * (A + A.T)
        w, V = np.linalg.eigh(A)
        best.append((float(w[0]) / (1.0 + float(np.max(np.abs(w)))), p, V[:, 0]))
    best.sort(key=lambda t: t[0])
    for rel_eig, p, v in best[:5]:
        if rel_eig >= 0:
            break
        stats.candidates += 1
        pt = _exact_point(syms, p, claim)
        if not claim.domain.contains_exact(pt):
            continue
        vv = sp.Matrix([rationalize(float(c / np.max(np.abs(v))), 10**4) for c in v])
        q = (vv.T * M.subs(pt) * vv)[0, 0]  # matrices are small: evaluate normally
        if certain_sign(q) == -1:
            ball = ball_str(q, 30)
            return Counterexample(
                point={s.name: str(val) for s, val in pt.items()},
                functions={},
                value=ball,
                precision_digits=60,
                explanation=f"vᵀ M v < 0 at this point with v = {list(map(str, vv))}: {ball}",
                seed=seed,
                extra={"vector": [str(c) for c in vv]},
            ), stats
    if best:
        stats.worst = -best[0][0]
    return None, stats


def describe(stats: SearchStats) -> str:
    return (
        f"{stats.points} sampled points, {stats.instantiations} function instantiation(s), "
        f"{stats.candidates} candidate(s) checked exactly; worst float violation "
        f"{stats.worst:.3g}"
    )
