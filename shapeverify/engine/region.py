"""Region sign claims and the interval arithmetic their certificates are written in.

A :class:`RegionSign` claim says ``expr > 0`` (or ``≥``, ``<``, ``≤``) at every point of a
region R = {x ∈ B : g_k(x) ≥ 0 for all k} (B a box in ℝⁿ).  The helpers here enclose an
expression on a box with Arb balls (through the one compiler,
:mod:`shapeverify.engine.arb_compile`) and read an enclosure's sign; they are shared by the
search (:mod:`shapeverify.engine.certified`) and the independent checker
(:mod:`shapeverify.engine.certificate_check`), which share nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from typing import ClassVar

import flint
import sympy as sp

from ..errors import ClaimError
from .arb_compile import DPS, compile_arb
from .claims import Sign

Box = tuple[tuple[Fraction, Fraction], ...]


# -- interval evaluation ------------------------------------------------------------------


def arb_q(q: Fraction) -> flint.arb:
    return flint.arb(flint.fmpq(q.numerator, q.denominator))


def arb_interval(lo: Fraction, hi: Fraction) -> flint.arb:
    return arb_q(lo).union(arb_q(hi))


def ok_sign(b: flint.arb, rel: str) -> bool:
    if not b.is_finite():
        return False
    return {">0": b > 0, ">=0": b >= 0, "<0": b < 0, "<=0": b <= 0}[rel]


def bad_sign(b: flint.arb, rel: str) -> bool:
    if not b.is_finite():
        return False
    return {
        ">0": b <= 0 and b.upper() <= 0 and not (b > 0),
        ">=0": b < 0,
        "<0": b.lower() >= 0,
        "<=0": b > 0,
    }[rel]


# -- the claim ----------------------------------------------------------------------------


@dataclass
class RegionSign(Sign):
    """``expr rel 0`` on {x ∈ box : every constraint ≥ 0}, decided by interval B&B.

    A :class:`~shapeverify.engine.claims.Sign` claim whose domain is a box with
    inequality constraints, so that it can be certified (not only sampled).
    """

    rel: str = ">0"
    variables: tuple[sp.Symbol, ...] = ()
    box: tuple[tuple[object, object], ...] = ()
    constraints: tuple[sp.Expr, ...] = ()
    max_boxes: int = 200_000
    #: the decision procedure's work budget (z3 rlimit units) for this claim
    rlimit: int = 1_000_000
    min_width: float = 1e-6
    #: unused (budgets count boxes); kept so older claim definitions still load
    budget: float | None = None
    #: the full chain (user claims): exact sign proof first, then branch-and-bound, then
    #: the counterexample search on the region; the ledger's region claims go straight to
    #: the branch-and-bound (their certificates are the evidence the report shows)
    exact_first: bool = False
    kind: ClassVar[str] = "region-sign"

    def check(self) -> None:
        super().check()
        if len(self.variables) != len(self.box):
            raise ClaimError(f"claim {self.id}: one interval per variable is needed")

    def free_symbols(self) -> list[sp.Symbol]:
        """The region's variables as well as the expression's: a point of the region
        names every coordinate, also one the expression does not depend on."""
        syms = set(super().free_symbols()) | set(self.variables)
        return sorted(syms, key=lambda s: s.name)

    def exprs(self) -> list[sp.Expr]:
        return [self.expr, *self.constraints]

    def latex(self) -> str:
        return super().latex() + r" \text{ on the region}"

    def root_box(self) -> Box:
        return tuple((Fraction(str(lo)), Fraction(str(hi))) for lo, hi in self.box)


def enclose_box(fn: Callable, box: Box) -> flint.arb:
    return fn([arb_interval(lo, hi) for lo, hi in box])


def ball_text(b: flint.arb) -> str:
    old = flint.ctx.dps
    flint.ctx.dps = DPS
    try:
        return b.str(12, radius=True)
    finally:
        flint.ctx.dps = old


def branches(claim: RegionSign, syms: list[sp.Symbol]) -> list[Callable]:
    """A top-level Max (for > / ≥) or Min (for < / ≤) is a disjunction: a box is settled
    when any one branch shows the sign (the others may be wide or undefined there)."""
    e = claim.expr
    if (isinstance(e, sp.Max) and claim.rel in (">0", ">=0")) or (
        isinstance(e, sp.Min) and claim.rel in ("<0", "<=0")
    ):
        return [compile_arb(a, syms) for a in e.args]
    return []
