"""Where the critical points of a function lie (issue #18, Sec. 4.2.2's kind of claim).

A :class:`CriticalSet` claim says: every critical point of ``expr`` (∇expr = 0) in the
region lies on the curve ``curve = 0``.  Sec. 4.2.2 claims this of the shape navigation
function φ of Eq. (4.2): off the centre, φ's critical points in W are the minima on ∂S
(γ = 0).  The engine decides it by these routes, in order:

1. **factor** (exact): ∇expr = curve · V with V computed by exact cancellation, the
   identity re-checked exactly, and ‖V‖² > 0 on the region proved through the full region
   chain (exact sign, z3, certified branch-and-bound) — then ∇expr = 0 only where
   curve = 0.
2. **decision procedure**: for algebraic claims, z3 shows that "in the region, ∇expr = 0
   and curve ≠ 0" is unsatisfiable (evidence named as not independently re-checked).
3. **refutation** (certified): a seeded multistart Newton search for a critical point off
   the curve, then the Krawczyk test in Arb: a box X around the candidate with
   K(X) = m − Y·∇expr(m) + (I − Y·H(X))(X − m) inside X holds a unique critical point;
   the box lies strictly in the region and the curve's enclosure on it excludes 0.  The
   box is the counterexample; the re-check repeats the test from the recorded box.

A search that finds nothing never refutes: the verdict is then UNKNOWN.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import ClassVar

import numpy as np
import sympy as sp

from ..errors import ClaimError
from .certified import RegionSign
from .claims import Claim
from .registry import Chain, Kind, Run, register
from .verdict import Counterexample, Derivation, Result, Step, Verdict, digest

#: work budget of the refutation search: starts of Newton's method, iterations each
NEWTON_STARTS = 64
NEWTON_ITERS = 40


@dataclass
class CriticalSet(Claim):
    """∇expr = 0 on the region ⟹ curve = 0 (the region: box ∩ {constraints ≥ 0})."""

    expr: sp.Expr = sp.Integer(0)
    curve: sp.Expr = sp.Integer(0)
    variables: tuple[sp.Symbol, ...] = ()
    box: tuple[tuple[object, object], ...] = ()
    constraints: tuple[sp.Expr, ...] = ()
    max_boxes: int = 200_000
    kind: ClassVar[str] = "critical-set"

    def check(self) -> None:
        super().check()
        if len(self.variables) != 2 or len(self.box) != 2:
            raise ClaimError(f"claim {self.id}: a critical-set claim is about f(x, y) on a box")

    def exprs(self) -> list[sp.Expr]:
        return [self.expr, self.curve, *self.constraints]

    def latex(self) -> str:
        return (
            rf"\nabla({sp.latex(self.expr)}) = 0 \Rightarrow {sp.latex(self.curve)} = 0"
            r"\text{ on the region}"
        )

    def gradient(self) -> tuple[sp.Expr, sp.Expr]:
        x, y = self.variables
        return sp.diff(self.expr, x), sp.diff(self.expr, y)

    def region_sign(self, e: sp.Expr, cid: str) -> RegionSign:
        return RegionSign(
            id=cid,
            title=f"{self.title}: {cid}",
            provenance=self.provenance,
            expr=e,
            rel=">0",
            variables=self.variables,
            box=self.box,
            constraints=self.constraints,
            domain=self.domain,
            max_boxes=self.max_boxes,
            exact_first=True,
        )


def cofactor(claim: CriticalSet) -> tuple[sp.Expr, sp.Expr] | None:
    """V with ∇expr = curve·V exactly (V free of a division by the curve), or None."""
    c = sp.S(claim.curve)
    if c.is_number:
        return None
    out = []
    for g in claim.gradient():
        v = sp.cancel(sp.together(g / c))
        _, den = sp.fraction(v)
        if not den.is_number:
            # V must not divide by the curve (else it is undefined on it): the curve and
            # the denominator share no factor
            try:
                if (
                    sp.gcd(sp.Poly(den, *claim.variables), sp.Poly(c, *claim.variables)).degree()
                    > 0
                ):
                    return None
            except sp.PolynomialError:
                if den.has(c):
                    return None
        if sp.cancel(sp.together(g - c * v)) != 0:
            return None
        out.append(v)
    return out[0], out[1]


def krawczyk(
    claim: CriticalSet, centre: tuple[Fraction, Fraction], radius: Fraction
) -> tuple[bool, str]:
    """The Krawczyk test of ∇expr on the box centre ± radius, with the region and curve
    checks (:func:`shapeverify.engine.krawczyk.krawczyk`)."""
    from .arb_compile import compile_arb
    from .krawczyk import ball_box
    from .krawczyk import krawczyk as krawczyk_test

    syms = list(claim.variables)
    X = ball_box(centre, radius)
    for (lo, hi), c in zip(claim.box, centre, strict=True):
        if not (Fraction(str(lo)) < c - radius and c + radius < Fraction(str(hi))):
            return False, "the box is not inside the region's bounding box"
    for g in claim.constraints:
        b = compile_arb(sp.S(g), syms)(X)
        if not (b.is_finite() and b > 0):
            return False, "the box is not strictly inside the region"
    cb = compile_arb(sp.S(claim.curve), syms)(X)
    if not (cb.is_finite() and (cb > 0 or cb < 0)):
        return False, "the curve's enclosure on the box contains 0"
    ok, why = krawczyk_test(claim.gradient(), syms, centre, radius)
    if not ok:
        return False, why
    return True, (
        f"Krawczyk test: K(X) ⊂ int X for the box {float(centre[0]):.12g} ± {float(radius):.2g}, "
        f"{float(centre[1]):.12g} ± {float(radius):.2g} (a unique critical point), strictly in "
        f"the region, curve enclosure {cb.str(6, radius=True)} excludes 0"
    )


def _newton_candidates(claim: CriticalSet, seed: int) -> list[np.ndarray]:
    x, y = claim.variables
    gx, gy = claim.gradient()
    H = sp.Matrix([[sp.diff(gx, x), sp.diff(gx, y)], [sp.diff(gy, x), sp.diff(gy, y)]])
    # The derivative of sign/Abs carries DiracDelta, zero off a null set: these Newton
    # steps only *propose* candidates (each is then certified or dropped), so reading it
    # as 0 is safe here, and numpy has no DiracDelta to call.
    H = H.replace(sp.DiracDelta, lambda *a: sp.S.Zero)
    fg = sp.lambdify((x, y), [gx, gy], "numpy")
    fH = sp.lambdify((x, y), H, "numpy")
    fc = [sp.lambdify((x, y), sp.S(g), "numpy") for g in claim.constraints]
    rng = np.random.default_rng(seed)
    (x0, x1), (y0, y1) = ((float(lo), float(hi)) for lo, hi in claim.box)
    out = []
    # a 9 × 9 grid over the box (its centre among them), then seeded random starts
    grid = [np.array([a, b]) for a in np.linspace(x0, x1, 9) for b in np.linspace(y0, y1, 9)]
    starts = grid + [
        np.array([rng.uniform(x0, x1), rng.uniform(y0, y1)]) for _ in range(NEWTON_STARTS)
    ]
    with np.errstate(all="ignore"):
        for p in starts:
            for _ in range(NEWTON_ITERS):
                try:
                    g = np.array(fg(*p), dtype=float)
                    step = np.linalg.solve(np.array(fH(*p), dtype=float), g)
                except (np.linalg.LinAlgError, ValueError, TypeError, ZeroDivisionError):
                    break
                if not np.all(np.isfinite(step)):
                    break
                p = p - step
                if np.linalg.norm(step) < 1e-14 * (1 + np.linalg.norm(p)):
                    if x0 < p[0] < x1 and y0 < p[1] < y1 and all(float(f(*p)) > 0 for f in fc):
                        out.append(p.copy())
                    break
    return out


def refute(claim: CriticalSet, seed: int) -> Counterexample | None:
    """A certified critical point off the curve, or None (see the module docstring)."""
    for p in _newton_candidates(claim, seed):
        centre = (Fraction(float(p[0])), Fraction(float(p[1])))
        scale = max(1.0, abs(float(p[0])), abs(float(p[1])))
        for r in (1e-9, 1e-7, 1e-5):
            radius = Fraction(r * scale)
            ok, msg = krawczyk(claim, centre, radius)
            if ok:
                return Counterexample(
                    point={s.name: str(c) for s, c in zip(claim.variables, centre, strict=True)},
                    functions={},
                    value=f"∇ = 0 in the box of radius {float(radius):.2g}",
                    precision_digits=30,
                    explanation=f"a critical point off the curve: {msg}",
                    seed=seed,
                    extra={
                        "evidence": "certified (Krawczyk interval Newton test, Arb)",
                        "radius": str(radius),
                    },
                )
    return None


def recheck_refutation(claim: CriticalSet, cex: Counterexample) -> tuple[bool, str]:
    centre = tuple(Fraction(cex.point[s.name]) for s in claim.variables)
    return krawczyk(claim, (centre[0], centre[1]), Fraction(cex.extra["radius"]))


def verify_critical(claim: CriticalSet, budget: float, seed: int, chain: Chain) -> Result:
    """The three routes of the module docstring, in order (``chain``: the engine's verify
    and re-checker, for the region sign claim ‖V‖² > 0)."""
    from .decide import decide
    from .verdict import Attempt

    rec = Run(claim)
    attempts, done = rec.attempts, rec.done

    V = cofactor(claim)
    if V is not None:
        sub = claim.region_sign(V[0] ** 2 + V[1] ** 2, f"{claim.id}/cofactor-nonzero")
        r = chain.verify(sub, budget, seed)
        attempts.append(Attempt("factor", f"‖V‖² > 0: {r.verdict.value}", r.seconds, r.evidence))
        if r.verdict is Verdict.PROVED and r.derivation is not None:
            d = Derivation(
                "critical-factor",
                [
                    Step("cofactor", f"∇e = ({sp.sstr(claim.curve)[:60]})·V", digest(sp.Tuple(*V))),
                    Step("‖V‖² > 0", r.summary[:160], digest(sub.expr)),
                ],
                "∇e = curve·V with V ≠ 0 on the region: critical points only on the curve",
                [f"V ≠ 0 evidence: {r.evidence}", *r.derivation.facts[:3]],
                replay={"sub": sub, "sub_derivation": r.derivation},
            )
            ok, msg = recheck_critical(claim, d, chain.recheck_derivation)
            if ok:
                return done(Verdict.PROVED, d.conclusion, derivation=d, recheck=msg)
            attempts.append(Attempt("factor", "re-check failed", 0.0, msg))
    else:
        attempts.append(Attempt("factor", "did not apply (no exact cofactor)", 0.0))
    gx, gy = claim.gradient()
    rs = claim.region_sign(gx**2 + gy**2, f"{claim.id}/gradient")
    dec = decide(rs, nonzero=(claim.curve,))
    attempts.append(Attempt("decision-procedure", dec.status, 0.0, dec.detail))
    if dec.status == "proved":
        d = Derivation(
            "decision-procedure",
            [Step("z3 nlsat", dec.detail, f"{dec.rlimit_used:016d}")],
            "no critical point off the curve in the region (decision procedure, z3 nlsat); "
            "not independently re-checked",
            [f"z3 nlsat, rlimit {dec.rlimit_used:,} used"],
        )
        ok, msg = recheck_critical(claim, d, chain.recheck_derivation)
        if ok:
            return done(Verdict.PROVED, d.conclusion, derivation=d, recheck=msg)
    cex = refute(claim, seed)
    attempts.append(
        Attempt(
            "krawczyk",
            "counterexample" if cex else "no certified critical point off the curve",
            0.0,
            f"81 grid and {NEWTON_STARTS} seeded Newton starts",
        )
    )
    if cex is not None:
        ok, msg = recheck_refutation(claim, cex)
        if ok:
            return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
    tried = ", ".join(f"{a.strategy}: {a.outcome}" for a in attempts)
    return done(Verdict.UNKNOWN, f"not decided ({tried})")


def recheck_critical(
    claim: CriticalSet, d: Derivation, recheck_derivation: Callable[..., tuple[bool, str]]
) -> tuple[bool, str]:
    """Re-check a critical-set derivation: the cofactor re-derived and its identity exact,
    the sub-claim's derivation re-checked by the general checker (passed in)."""
    if d.strategy == "decision-procedure":
        from .decide import decide

        gx, gy = claim.gradient()
        dec = decide(claim.region_sign(gx**2 + gy**2, "g"), nonzero=(claim.curve,))
        return dec.status == "proved", f"re-run of z3 nlsat: {dec.status}"
    V = cofactor(claim)
    if V is None or digest(sp.Tuple(*V)) != d.steps[0].fingerprint:
        return False, "the cofactor does not re-derive"
    sub = d.replay["sub"]
    if sp.simplify(sub.expr - (V[0] ** 2 + V[1] ** 2)) != 0:
        return False, "the sub-claim is not ‖V‖² > 0"
    ok, msg = recheck_derivation(sub, d.replay["sub_derivation"])
    return ok, f"cofactor re-derived (∇e − curve·V = 0 exactly); ‖V‖² > 0: {msg}"


register(
    Kind(
        CriticalSet,
        verify_critical,
        recheck_derivation=recheck_critical,
        recheck_counterexample=recheck_refutation,
    )
)
