"""N_max by circle packing (footnote of Sec. 5.2.1), with a certificate and a rigorous bound.

The footnote's procedure: put a circle of radius d at a point of ∂S, walk counter-clockwise
to the point whose circle of radius d is tangent to the previous one, and repeat until the
next circle would meet the first; the number of circles is N_max.  A :class:`Packing`
claim says that ``count`` circles of radius d centred on the closed curve t ↦ (x(t), y(t)),
t ∈ [0, 2π], fit without overlapping — Assumption 1 (N < N_max) is the claim with
count = N + 1.  Its verdicts:

* PROVED with a certificate: the procedure's centres, as exact rationals t_k, whose pairwise
  distances all exceed 2d — re-checked in Arb ball arithmetic by :func:`check_packing`
  (no search: every pair is re-enclosed);
* REFUTED when count > L/(2d) with L the curve's length enclosed rigorously
  (``acb.integral``): consecutive centres of any such packing are ≥ 2d apart along the
  curve, so at most L/(2d) circles fit;
* UNKNOWN in between.

The procedure itself runs in floating point (it only proposes centres; the certificate is
what counts) with circles inflated by 1e-9 relative, so that tangent circles of the
procedure become certifiably disjoint after rounding the centres to rationals.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, ClassVar

import flint
import numpy as np
import sympy as sp

from ..errors import ClaimError
from .arb_compile import compile_acb
from .budget import run_with_budget
from .claims import Claim
from .registry import Chain, Kind, Run, register, safe
from .verdict import Attempt, Counterexample, Derivation, Result, Step, Verdict

DPS = 30


@dataclass
class Packing(Claim):
    """``count`` disjoint circles of radius ``radius`` centred on the closed curve."""

    curve: tuple[sp.Expr, sp.Expr] = (sp.Integer(0), sp.Integer(0))
    var: sp.Symbol = sp.Symbol("t", real=True)
    radius: sp.Expr = sp.Integer(1)
    count: int = 1
    kind: ClassVar[str] = "packing"

    def check(self) -> None:
        if not (sp.Rational(self.radius) > 0 and self.count >= 1):
            raise ClaimError(f"claim {self.id}: radius must be > 0 and count ≥ 1")
        extra = (set().union(*(e.free_symbols for e in self.curve))) - {self.var}
        if extra:
            raise ClaimError(f"claim {self.id}: the curve has free symbols {extra}")

    def exprs(self) -> list[sp.Expr]:
        return list(self.curve)

    def latex(self) -> str:
        return (
            rf"{self.count} \text{{ disjoint circles of radius }} {sp.latex(self.radius)}"
            r" \text{ centred on } \partial S"
        )


def curve_length(claim: Packing) -> flint.arb:
    """A rigorous enclosure of the curve's length ∫₀^{2π} ‖(x′, y′)‖ dt."""
    t = claim.var
    speed2 = sp.expand(sp.diff(claim.curve[0], t) ** 2 + sp.diff(claim.curve[1], t) ** 2)
    f = compile_acb(speed2, t, DPS)
    old = flint.ctx.dps
    flint.ctx.dps = DPS
    try:
        val = flint.acb.integral(
            lambda z, analytic: f(z).sqrt(analytic=analytic), 0, 2 * flint.arb.pi()
        )
        return val.real
    finally:
        flint.ctx.dps = old


def _numeric(claim: Packing) -> tuple[Callable[[float], np.ndarray], float]:
    t = claim.var
    fx = sp.lambdify(t, claim.curve[0], "math")
    fy = sp.lambdify(t, claim.curve[1], "math")
    return (lambda s: np.array([fx(s), fy(s)])), float(claim.radius)


def footnote_procedure(claim: Packing, inflate: float = 1e-9) -> list[Fraction]:
    """The footnote's circle placement from t = 0: rational centre parameters."""
    pos, d = _numeric(claim)
    two_d = 2 * d * (1 + inflate)
    ts = [0.0]
    first = pos(0.0)
    step = 2 * math.pi / 20000
    while True:
        t0, p0 = ts[-1], pos(ts[-1])
        t = t0
        while t < 2 * math.pi and np.linalg.norm(pos(t) - p0) < two_d:
            t += step
        if t >= 2 * math.pi:
            break
        lo, hi = t - step, t  # bisect the first crossing of ‖q(t) − q(t0)‖ = 2d
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if np.linalg.norm(pos(mid) - p0) < two_d:
                lo = mid
            else:
                hi = mid
        if np.linalg.norm(pos(hi) - first) < two_d or hi >= 2 * math.pi:
            break
        ts.append(hi)
    return [Fraction(x).limit_denominator(10**9) for x in ts]


def _arb(q: Fraction) -> flint.arb:
    return flint.arb(flint.fmpq(q.numerator, q.denominator))


def check_packing(claim: Packing, angles: list[str]) -> tuple[bool, str]:
    """Independent check (no search): every pair of centres is more than 2d apart."""
    t = claim.var
    fx = _compile_arb1(claim.curve[0], t)
    fy = _compile_arb1(claim.curve[1], t)
    old = flint.ctx.dps
    flint.ctx.dps = DPS
    try:
        pts = [(fx(_arb(Fraction(a))), fy(_arb(Fraction(a)))) for a in angles]
        d = sp.Rational(claim.radius)
        four_d2 = flint.arb(flint.fmpq(int(4 * d.p**2), int(d.q**2)))
        worst = None
        for i in range(len(pts)):
            for j in range(i + 1, len(pts)):
                gap = (pts[i][0] - pts[j][0]) ** 2 + (pts[i][1] - pts[j][1]) ** 2 - four_d2
                if not gap > 0:
                    return False, f"centres {i} and {j} are not certifiably more than 2d apart"
                if worst is None or float(gap.lower()) < float(worst.lower()):
                    worst = gap
        return True, (
            f"{len(pts)} centres, all {len(pts) * (len(pts) - 1) // 2} pairs re-enclosed: "
            f"least ‖q_i − q_j‖² − 4d² is {worst.str(6) if worst is not None else '—'}"
        )
    finally:
        flint.ctx.dps = old


def _compile_arb1(e: sp.Expr, var: sp.Symbol) -> Callable[[flint.arb], flint.arb]:
    from .certified import compile_arb

    f = compile_arb(e, [var])
    return lambda x: f([x])


def decide(claim: Packing) -> dict[str, Any]:
    """Run the procedure, certify it, bound N_max; the evidence for the runner."""
    angles = footnote_procedure(claim)
    ok, msg = check_packing(claim, [str(a) for a in angles])
    L = curve_length(claim)
    upper, too_many = _bound(claim, L)
    return {
        "exceeds_bound": too_many,
        "angles": [str(a) for a in angles],
        "procedure_count": len(angles),
        "certified": ok,
        "check": msg,
        "length": L.str(12, radius=True),
        "upper_bound": upper,
    }


def _bound(claim: Packing, L: flint.arb) -> tuple[int, bool]:
    """(⌊L/(2d)⌋ from the enclosure's upper end, whether count·2d > L is certain)."""
    d = sp.Rational(claim.radius)
    two_d = flint.arb(flint.fmpq(int(2 * d.p), int(d.q)))
    too_many = bool(two_d * claim.count > L)
    q = (L / two_d).upper()
    upper = math.floor(float(q))
    while two_d * (upper + 1) <= L.upper():  # float rounding may have cut one off
        upper += 1
    return upper, too_many


def recheck_length(claim: Packing, recorded: str) -> tuple[bool, str]:
    """Recompute the length enclosure; the refutation must follow from it."""
    L = curve_length(claim)
    upper, too_many = _bound(claim, L)
    return too_many, (
        f"length re-enclosed as {L.str(12, radius=True)} (recorded {recorded}): at most "
        f"{upper} circles of radius {claim.radius} fit, fewer than {claim.count}"
    )


def verify_packing(claim: Packing, budget: float, seed: int, chain: Chain) -> Result:
    """The footnote's circle packing, certified; or the rigorous length bound."""
    rec = Run(claim)
    attempts, done = rec.attempts, rec.done
    out = run_with_budget(decide, (claim,), budget)
    if not out.ok:
        attempts.append(Attempt("packing", "timeout" if out.timed_out else "error", out.seconds))
        return done(Verdict.UNKNOWN, f"packing did not finish ({out.error[:80]})")
    ev = out.value
    n, ub = ev["procedure_count"], ev["upper_bound"]
    detail = (
        f"the footnote's procedure places N_max = {n} circles (certified: {ev['certified']}); "
        f"length L ∈ {ev['length']}, so at most ⌊L/2d⌋ = {ub} fit"
    )
    attempts.append(Attempt("packing", "computed", out.seconds, detail))
    if ev["certified"] and n >= claim.count:
        d = Derivation(
            "packing",
            [Step("circle packing", detail, f"{n:016d}")],
            f"{n} ≥ {claim.count} circles of radius {claim.radius} fit (N_max = {n} ≤ {ub})",
            [detail, ev["check"]],
            replay={"angles": ev["angles"], "length": ev["length"], "upper_bound": ub},
        )
        ok, msg = safe(chain.recheck_derivation, claim, d)
        if ok:
            return done(Verdict.PROVED, d.conclusion, derivation=d, recheck=msg)
        return done(Verdict.UNKNOWN, f"packing certificate rejected: {msg}")
    if ev["exceeds_bound"]:
        cex = Counterexample(
            point={},
            functions={},
            value=ev["length"],
            precision_digits=DPS,
            explanation=f"the length of ∂S is {ev['length']}: at most {ub} disjoint circles "
            f"of radius {claim.radius} can be centred on it, fewer than {claim.count}",
            extra={"length": ev["length"], "upper_bound": ub, "procedure_count": n},
        )
        ok, msg = safe(chain.recheck_counterexample, claim, cex)
        if ok:
            return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
    return done(Verdict.UNKNOWN, f"not decided: {detail}")


def _recheck_certificate(claim: Packing, d: Derivation, _general: Any) -> tuple[bool, str]:
    angles = d.replay["angles"]
    if len(angles) < claim.count:
        return False, f"the certificate has {len(angles)} centres, fewer than {claim.count}"
    return check_packing(claim, angles)


def _recheck_bound(claim: Packing, cex: Counterexample) -> tuple[bool, str]:
    return recheck_length(claim, cex.value)


register(Kind(Packing, verify_packing, _recheck_certificate, _recheck_bound))
