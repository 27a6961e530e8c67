"""Certified stable equilibria of damped second-order teams (issue #20, *certified*).

A :class:`StableEquilibriaOn` claim says: every stable equilibrium of the damped system

    q̇ = v,   v̇ = −∇P(q) − c·v      (c > 0; the form of Eq. (5.3) with P = Σ_i f(q_i) + Σ_edges g_ij)

lies on the set {q : on_k(q) = 0 for every k} (for Ch. 5: every robot on ∂S, γ(q_i) = 0).
No finite computation proves such a statement, but one certified equilibrium refutes it:

1. a box X (Krawczyk test, :mod:`shapeverify.engine.krawczyk`) that holds exactly one zero
   q* of ∇P — an equilibrium (q*, 0) of the closed loop;
2. the Hessian H of P positive definite on all of X: Gaussian elimination without pivoting
   on the Arb enclosure of H(X) has every pivot rigorously > 0 (the pivots are the ratios of
   the leading principal minors, so Sylvester's criterion holds for every matrix in the
   enclosure); then the linearisation [[0, I], [−H, −cI]] has the eigenvalues
   λ = (−c ± √(c² − 4μ))/2 for the eigenvalues μ > 0 of H, all with Re λ < 0: q* is
   locally exponentially stable;
3. some on_k's enclosure on X excludes 0: the equilibrium is off the set.

The box is the counterexample; the re-check repeats all three tests from the recorded box.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Any, ClassVar

import flint
import sympy as sp

from ..errors import ClaimError
from .claims import Claim
from .registry import Kind, Run, register
from .verdict import Attempt, Counterexample, Result, Verdict


@dataclass
class StableEquilibriaOn(Claim):
    """Every stable equilibrium of q̈ = −∇P − c q̇ satisfies on_k = 0 for all k."""

    potential: sp.Expr = sp.Integer(0)
    variables: tuple[sp.Symbol, ...] = ()
    on: tuple[sp.Expr, ...] = ()
    damping: sp.Expr = sp.Integer(1)
    #: starting points of the Newton search (float tuples, one value per variable)
    guesses: tuple[tuple[float, ...], ...] = ()
    kind: ClassVar[str] = "stable-equilibria"

    def check(self) -> None:
        super().check()
        if not self.variables or not self.on:
            raise ClaimError(f"claim {self.id}: variables and the set 'on' are needed")
        if not (sp.S(self.damping).is_number and sp.S(self.damping) > 0):
            raise ClaimError(f"claim {self.id}: the damping c must be a positive number")
        if any(len(g) != len(self.variables) for g in self.guesses):
            raise ClaimError(f"claim {self.id}: each guess needs one value per variable")

    def exprs(self) -> list[sp.Expr]:
        return [self.potential, *self.on]

    def latex(self) -> str:
        return (
            r"\text{every stable equilibrium of } \ddot q = -\nabla P - c\dot q"
            r"\text{ has } " + r",\ ".join(sp.latex(e) + " = 0" for e in self.on[:3])
        )

    def gradient(self) -> list[sp.Expr]:
        return [sp.diff(self.potential, s) for s in self.variables]


def _pd(H: list[list[flint.arb]]) -> tuple[bool, list[flint.arb]]:
    """Gaussian elimination without pivoting; (every pivot > 0, the pivots)."""
    n = len(H)
    A = [row[:] for row in H]
    pivots = []
    for k in range(n):
        p = A[k][k]
        pivots.append(p)
        if not (p.is_finite() and p > 0):
            return False, pivots
        for i in range(k + 1, n):
            f = A[i][k] / p
            for j in range(k, n):
                A[i][j] = A[i][j] - f * A[k][j]
    return True, pivots


def certify(
    claim: StableEquilibriaOn, centre: tuple[Fraction, ...], radius: Fraction
) -> tuple[bool, str]:
    """The three tests of the module docstring on the box centre ± radius."""
    from .arb_compile import compile_arb
    from .krawczyk import ball_box, krawczyk

    syms = list(claim.variables)
    ok, why = krawczyk(claim.gradient(), syms, centre, radius)
    if not ok:
        return False, f"Krawczyk: {why}"
    X = ball_box(centre, radius)
    grad = claim.gradient()
    H = [[compile_arb(sp.diff(g, s), syms)(X) for s in syms] for g in grad]
    pd, pivots = _pd(H)
    if not pd:
        return False, "the Hessian is not certified positive definite on the box"
    off = []
    for k, e in enumerate(claim.on):
        b = compile_arb(sp.S(e), syms)(X)
        if b.is_finite() and (b > 0 or b < 0):
            off.append(f"on[{k}] = {b.str(6, radius=True)}")
    if not off:
        return False, "every 'on' enclosure contains 0: the equilibrium may lie on the set"
    least = min(float(p.lower()) for p in pivots)
    return True, (
        f"{why}; Hessian positive definite on the box (least pivot ≥ {least:.3g}), so with "
        f"c = {claim.damping} every eigenvalue of the linearisation has Re < 0; off the set: "
        + ", ".join(off)
    )


def verify_equilibrium(
    claim: StableEquilibriaOn, budget: float, seed: int, chain: Any = None
) -> Result:
    """Newton from each guess, then :func:`certify`: REFUTED with the box, else UNKNOWN."""
    from .krawczyk import certify_zero, newton

    rec = Run(claim)
    attempts = rec.attempts
    syms = list(claim.variables)
    for k, g in enumerate(claim.guesses):
        p = newton(claim.gradient(), syms, g)
        if p is None:
            attempts.append(Attempt("newton", f"guess {k}: no convergence", 0.0))
            continue
        box = certify_zero(claim.gradient(), syms, p)
        if box is None:
            attempts.append(Attempt("krawczyk", f"guess {k}: no certified box", 0.0))
            continue
        centre, radius, _ = box
        ok, why = certify(claim, centre, radius)
        attempts.append(Attempt("krawczyk", f"guess {k}: {'certified' if ok else why}", 0.0))
        if not ok:
            continue
        cex = Counterexample(
            point={s.name: str(c) for s, c in zip(syms, centre, strict=True)},
            functions={},
            value=f"∇P = 0 in the box of radius {float(radius):.2g}, stable, off the set",
            precision_digits=30,
            explanation=f"a stable equilibrium off the set: {why}",
            seed=seed,
            extra={
                "evidence": "certified (Krawczyk box, interval Sylvester test, Arb)",
                "radius": str(radius),
            },
        )
        ok2, msg = recheck_equilibrium(claim, cex)
        if ok2:
            return rec.done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
    return rec.done(
        Verdict.UNKNOWN,
        "no certified stable equilibrium off the set from the given guesses (a statement "
        "about all stable equilibria is not proved by a search)",
    )


def recheck_equilibrium(claim: StableEquilibriaOn, cex: Any) -> tuple[bool, str]:
    centre = tuple(Fraction(cex.point[s.name]) for s in claim.variables)
    ok, why = certify(claim, centre, Fraction(cex.extra["radius"]))
    return ok, ("re-certified from the recorded box: " + why) if ok else why


register(Kind(StableEquilibriaOn, verify_equilibrium, recheck_counterexample=recheck_equilibrium))
