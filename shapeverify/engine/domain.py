"""Domains of claims and the unspecified functions they may contain.

A :class:`Domain` gives, for every free symbol of a claim, an interval to
sample from (the symbol's sympy assumptions -- ``positive``, ``real`` -- are
what exact proofs may use; the intervals are what the counterexample search
samples), plus optional constraints ``g(point) > 0`` that sampled points must
satisfy (a disk, an annulus, "inside W").

A :class:`FunctionSpec` states the class of an unspecified function (sympy
``Function`` such as f(N_i), g(T_i), g_ij(r)): ``arbitrary``, ``positive``,
``unit`` (values in (0, 1)), ``nonnegative``, ``even``.  The search refutes a
universal claim by exhibiting a concrete member of the class
(:meth:`FunctionSpec.members`) -- a genuine counterexample.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np
import sympy as sp

from ..errors import ClaimError


@dataclass(frozen=True)
class FunctionSpec:
    """An unspecified function of a claim and its stated properties."""

    func: sp.FunctionClass
    nargs: int = 1
    kind: str = "arbitrary"

    KINDS = ("arbitrary", "positive", "nonnegative", "unit", "even")

    def __post_init__(self) -> None:
        if self.kind not in self.KINDS:
            raise ClaimError(
                f"function {self.func}: kind must be one of {self.KINDS}, got {self.kind!r}"
            )

    def members(self, rng: np.random.Generator, count: int) -> list[sp.Lambda]:
        """Seeded concrete members of the class, as exact sympy Lambdas."""
        ts = sp.symbols(f"u0:{self.nargs}", real=True)
        out: list[sp.Lambda] = []
        for _ in range(count):
            a = [sp.Rational(int(rng.integers(-30, 31)), 10) for _ in range(self.nargs)]
            b = sp.Rational(int(rng.integers(-20, 21)), 10)
            lin = sum((ai * ti for ai, ti in zip(a, ts, strict=True)), sp.Integer(0)) + b
            if self.kind == "even":
                body = sum((ti**2 for ti in ts), sp.Integer(0))
                lin = a[0] * body + b
                body_e: sp.Expr = lin + sp.Rational(int(rng.integers(1, 9)), 4) * body**2
                out.append(sp.Lambda(ts, body_e))
                continue
            if self.kind == "unit":
                body_u: sp.Expr = 1 / (1 + sp.exp(lin))
            elif self.kind == "positive":
                body_u = sp.exp(lin) + sp.Rational(1, 10)
            elif self.kind == "nonnegative":
                body_u = lin**2
            else:
                body_u = (
                    lin
                    + sp.Rational(int(rng.integers(-10, 11)), 10) * sp.sin(lin)
                    + sp.Rational(int(rng.integers(-5, 6)), 10) * lin**2
                )
            out.append(sp.Lambda(ts, body_u))
        return out


@dataclass(frozen=True)
class Domain:
    """Where a claim is stated: sampling intervals and constraints.

    Parameters
    ----------
    intervals:
        symbol -> (lo, hi) to sample from; symbols not listed default to
        [-default, default] (or (0, default] for positive symbols).
    constraints:
        expressions that must be > 0 at every point of the domain.
    description:
        human-readable statement of the domain (for reports).
    """

    intervals: Mapping[sp.Symbol, tuple[float, float]] = field(default_factory=dict)
    constraints: tuple[sp.Expr, ...] = ()
    description: str = "all real values allowed by the symbols' assumptions"
    default: float = 10.0

    def interval(self, s: sp.Symbol) -> tuple[float, float]:
        if s in self.intervals:
            return self.intervals[s]
        if s.is_positive:
            return (1e-3, self.default)
        if s.is_nonnegative:
            return (0.0, self.default)
        if s.is_negative:
            return (-self.default, -1e-3)
        return (-self.default, self.default)

    def sample(self, symbols: Sequence[sp.Symbol], rng: np.random.Generator, n: int) -> np.ndarray:
        """``(m, len(symbols))`` points satisfying the constraints (m ≤ n).

        Symbols that occur only in the constraints are sampled too and dropped.
        """
        want = list(symbols)
        extra = sorted(
            {
                s
                for c in self.constraints
                for s in c.free_symbols
                if isinstance(s, sp.Symbol) and s not in want
            },
            key=lambda s: s.name,
        )
        allsyms = want + extra
        lo = np.array([self.interval(s)[0] for s in allsyms], dtype=float)
        hi = np.array([self.interval(s)[1] for s in allsyms], dtype=float)
        pts = lo + (hi - lo) * rng.random((n, len(allsyms)))
        for k, s in enumerate(allsyms):
            if s.is_integer:
                pts[:, k] = np.round(pts[:, k])
        if self.constraints and len(allsyms):
            ok = np.ones(n, dtype=bool)
            for c in self.constraints:
                fn = sp.lambdify(allsyms, c, modules="numpy")
                with np.errstate(all="ignore"):
                    val = np.asarray(fn(*pts.T), dtype=float)
                ok &= np.broadcast_to(val > 0, ok.shape)
            pts = pts[ok]
        return pts[:, : len(want)]

    def contains_exact(self, point: dict[sp.Symbol, sp.Expr]) -> bool:
        """Whether an exact point lies in the domain, decided exactly: each interval's
        float bounds are converted to the rationals they are (no slack), rational
        coordinates are compared in exact arithmetic and other exact numbers by a
        rigorous Arb sign (undecided means "not shown inside": fail closed); the
        symbols' assumptions (positive, nonnegative, negative, integer) and the
        constraints (Arb sign > 0) are checked too."""
        from .arb_eval import certain_sign

        for s, v in point.items():
            lo, hi = self.interval(s)
            if not (_le_exact(exact_rational(lo), v) and _le_exact(v, exact_rational(hi))):
                return False
            if s.is_positive and not _lt_exact(sp.Integer(0), v):
                return False
            if s.is_nonnegative and not _le_exact(sp.Integer(0), v):
                return False
            if s.is_negative and not _lt_exact(v, sp.Integer(0)):
                return False
            if s.is_integer and not (isinstance(v, sp.Integer)):
                return False
        for c in self.constraints:
            with sp.evaluate(False):
                val = c.xreplace(point)
            if val.free_symbols:
                # a constraint on symbols the claim does not use: satisfiable by choice
                continue
            if certain_sign(val) != 1:
                return False
        return True


def exact_rational(v: float) -> sp.Rational:
    """The rational a float *is* (``0.3333333333333333`` is not 1/3)."""
    fr = Fraction(v)
    return sp.Rational(fr.numerator, fr.denominator)


def _le_exact(a: sp.Expr, b: sp.Expr) -> bool:
    """a ≤ b shown exactly (rationals) or rigorously (Arb); undecided is False."""
    if isinstance(a, sp.Rational) and isinstance(b, sp.Rational):
        return bool(a <= b)
    from .arb_eval import certain_sign

    d = b - a
    return d == 0 or certain_sign(d) == 1


def _lt_exact(a: sp.Expr, b: sp.Expr) -> bool:
    if isinstance(a, sp.Rational) and isinstance(b, sp.Rational):
        return bool(a < b)
    from .arb_eval import certain_sign

    return certain_sign(b - a) == 1


def rationalize(v: float, max_den: int = 10**6) -> sp.Rational:
    """An exact rational close to ``v`` (so that the counterexample is exact)."""
    fr = Fraction(v).limit_denominator(max_den)
    return sp.Rational(fr.numerator, fr.denominator)
