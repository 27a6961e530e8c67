"""A decision procedure for real-algebraic sign claims: z3's nonlinear real arithmetic.

Issue #18 asks for "at least the strength of a decision procedure on polynomial claims".
A :class:`~shapeverify.engine.certified.RegionSign` claim whose expression and region are
*algebraic* in the region's variables (polynomials, rational functions, rational powers
such as ``sqrt``, ``Abs``, ``Min``/``Max`` and algebraic constants such as ``sqrt(3)``)
is translated into a query for z3's ``nlsat`` procedure, a complete decision procedure
for the first-order theory of the reals (cylindrical algebraic decomposition guided by
conflict-driven search).

Each operation that is not polynomial gets a fresh variable with its defining equation:
``u = a/b`` becomes ``u·b = 1`` (with the side condition ``b ≠ 0``), ``s = b^(p/q)``
becomes ``s ≥ 0, s^q = b^p`` (side condition ``b ≥ 0``), ``|a|`` becomes ``t ≥ 0,
t² = a²``.  Evidence rules (``Fail closed``):

* **refutation** — the query "strictly inside the region and the relation fails" is
  satisfiable; z3's model (rational, or an algebraic number approximated by a rational to
  40 digits) becomes an exact rational point that the engine's own re-check replays at
  100 digits.  Nothing of z3's answer is trusted but the point.
* **proof** — the query "in the closed region and the relation fails" is unsatisfiable
  *and* every side condition holds on the region (each its own unsatisfiable query), so
  the expression is defined everywhere on it.  z3 returns no certificate we can check,
  so the verdict's evidence is named "decision procedure (z3 nlsat), not independently
  re-checked"; the runner first tries to upgrade it to an interval certificate.

Budgets count work: every query runs under z3's deterministic resource limit
(``rlimit``, :data:`RLIMIT`), never a wall-clock timeout, so the same claim gives the same
answer on any machine and under any load.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import sympy as sp

#: z3's deterministic resource budget per query (its ``rlimit`` units, not seconds)
RLIMIT = 1_000_000


class NotAlgebraic(ValueError):
    """The claim leaves the real-algebraic fragment (a transcendental function or
    constant, a non-rational exponent): the decision procedure does not apply."""


@dataclass
class Query:
    """A claim translated for z3: the variables, the definitions of the auxiliary
    variables, the region, the negated relation and the side conditions."""

    z3: Any
    #: a fresh z3 context per claim: its resource counter starts at 0, so the work a
    #: query may use does not depend on what ran before it in the process
    ctx: Any
    variables: list[Any]
    definitions: list[Any] = field(default_factory=list)
    #: (description, z3 formula that must hold on the region for the claim to be defined,
    #: how many definitions precede it: the ones its check may use)
    side: list[tuple[str, Any, int]] = field(default_factory=list)
    closed_region: list[Any] = field(default_factory=list)
    open_region: list[Any] = field(default_factory=list)
    violation: Any = None


class _Translator:
    def __init__(self, z3: Any, env: dict[sp.Symbol, Any], q: Query) -> None:
        self.z3, self.env, self.q, self.ctx = z3, env, q, q.ctx
        self.n = 0
        self.memo: dict[sp.Expr, Any] = {}

    def fresh(self, what: str) -> Any:
        self.n += 1
        return self.z3.Real(f"_{what}{self.n}", self.ctx)

    def side(self, what: str, cond: Any) -> None:
        # checked with the definitions made so far only: the one that follows imposes it
        self.q.side.append((what, cond, len(self.q.definitions)))

    def rat(self, v: sp.Rational) -> Any:
        return self.z3.RealVal(f"{v.p}/{v.q}", self.ctx)

    def __call__(self, e: sp.Expr) -> Any:
        if e in self.memo:
            return self.memo[e]
        out = self._tr(e)
        self.memo[e] = out
        return out

    def _tr(self, e: sp.Expr) -> Any:
        z3 = self.z3
        if e.is_Symbol:
            if e not in self.env:
                raise NotAlgebraic(f"the symbol {e} is not a variable of the region")
            return self.env[e]
        if e.is_Rational:
            return self.rat(sp.Rational(e))
        if e.is_Float:
            return self.rat(sp.Rational(e))  # its exact binary value
        if e.is_Add:
            return z3.Sum([self(a) for a in e.args])
        if e.is_Mul:
            return z3.Product([self(a) for a in e.args])
        if e.is_Pow:
            b, ex = e.args
            if not ex.is_Rational:
                raise NotAlgebraic(f"the exponent {ex} is not rational")
            ex = sp.Rational(ex)
            base = self(b)
            if ex.q == 1 and ex >= 0:
                if ex.p == 0:
                    return self.rat(sp.S.One)
                return base ** int(ex.p) if ex.p > 1 else base
            p, qd = int(ex.p), int(ex.q)
            if qd == 1:  # b^(-n): u·b = 1
                u = self.fresh("inv")
                self.side(f"{sp.sstr(b)} ≠ 0", base != 0)
                self.q.definitions.append(u * base == 1)
                return u ** (-p) if -p > 1 else u
            # b^(p/q): s ≥ 0 (q even) with s^q = b^|p|, then s or 1/s
            s = self.fresh("root")
            ap = abs(p)
            powb = base**ap if ap > 1 else base
            if qd % 2 == 0:
                self.side(f"{sp.sstr(b)} ≥ 0", base >= 0)
                self.q.definitions += [s >= 0, s**qd == powb]
            else:
                self.q.definitions.append(s**qd == powb)
            if p > 0:
                return s
            u = self.fresh("inv")
            self.side(f"{sp.sstr(b)} ≠ 0", base != 0)
            self.q.definitions.append(u * s == 1)
            return u
        if isinstance(e, sp.Abs):
            a = self(e.args[0])
            t = self.fresh("abs")
            self.q.definitions += [t >= 0, t * t == a * a]
            return t
        if isinstance(e, sp.Min | sp.Max):
            args = [self(a) for a in e.args]
            m = self.fresh("minmax")
            le = (lambda a: m <= a) if isinstance(e, sp.Min) else (lambda a: m >= a)
            self.q.definitions += [le(a) for a in args]
            self.q.definitions.append(z3.Or([m == a for a in args]))
            return m
        if e.is_number and e.is_algebraic:
            # an algebraic constant sympy did not reduce to the forms above
            raise NotAlgebraic(f"the constant {e} is not in a supported algebraic form")
        raise NotAlgebraic(f"{type(e).__name__} ({sp.sstr(e)[:60]}) is not algebraic")


def _negated(z3: Any, v: Any, rel: str) -> Any:
    return {">=0": v < 0, ">0": v <= 0, "<=0": v > 0, "<0": v >= 0}[rel]


def translate(claim: Any, nonzero: tuple[sp.Expr, ...] = ()) -> Query:
    """The query of a region sign claim (``expr rel 0`` on the box ∩ {g ≥ 0}); with
    ``nonzero``, only where each of those expressions is ≠ 0.

    Raises :class:`NotAlgebraic` when the claim is outside the algebraic fragment."""
    import z3

    ctx = z3.Context()
    q = Query(z3=z3, ctx=ctx, variables=[])
    env = {s: z3.Real(s.name, ctx) for s in claim.variables}
    q.variables = [env[s] for s in claim.variables]
    tr = _Translator(z3, env, q)
    for s, (lo, hi) in zip(claim.variables, claim.box, strict=True):
        lo_q, hi_q = (Fraction(str(v)) for v in (lo, hi))
        lo_z = z3.RealVal(f"{lo_q.numerator}/{lo_q.denominator}", ctx)
        hi_z = z3.RealVal(f"{hi_q.numerator}/{hi_q.denominator}", ctx)
        q.closed_region += [env[s] >= lo_z, env[s] <= hi_z]
        q.open_region += [env[s] > lo_z, env[s] < hi_z]
    for g in claim.constraints:
        gz = tr(sp.S(g))
        q.closed_region.append(gz >= 0)
        q.open_region.append(gz > 0)
    e = sp.S(claim.expr)
    if (isinstance(e, sp.Min) and claim.rel in (">=0", ">0")) or (
        isinstance(e, sp.Max) and claim.rel in ("<=0", "<0")
    ):
        # min(a, b, …) ≥ 0 fails iff one of them fails: no auxiliary variable for the min
        q.violation = z3.Or([_negated(z3, tr(a), claim.rel) for a in e.args])
    else:
        q.violation = _negated(z3, tr(e), claim.rel)
    if nonzero:
        q.violation = z3.And(q.violation, *[tr(sp.S(e)) != 0 for e in nonzero])
    return q


@dataclass
class Decision:
    """What the procedure found: ``status`` is ``proved`` (unsat, side conditions hold),
    ``counterexample`` (``point`` a rational point strictly inside the region),
    ``unknown`` (the resource budget ran out, or a side condition failed: ``detail``) or
    ``not-applicable``."""

    status: str
    detail: str
    point: dict[str, str] | None = None
    rlimit_used: int = 0


def _solver(z3: Any, ctx: Any, rlimit: int) -> Any:
    s = z3.SolverFor("QF_NRA", ctx=ctx)
    s.set("rlimit", rlimit)
    s.set("random_seed", 0)
    return s


def _check(q: Query, facts: list[Any], rlimit: int) -> tuple[str, Any, int]:
    z3 = q.z3
    s = _solver(z3, q.ctx, rlimit)
    s.add(*facts)
    r = s.check()
    used = 0
    for k, v in s.statistics():
        if k == "rlimit count":
            used = int(v)
    if r == z3.unsat:
        return "unsat", None, used
    if r == z3.sat:
        return "sat", s.model(), used
    return "unknown", s.reason_unknown(), used


def _rational(z3: Any, val: Any) -> Fraction:
    if z3.is_rational_value(val):
        f = val.as_fraction()
        return Fraction(f.numerator, f.denominator)
    if z3.is_algebraic_value(val):
        approx = val.approx(40)
        f = approx.as_fraction()
        return Fraction(f.numerator, f.denominator)
    raise ValueError(f"z3 returned a non-numeric value {val}")


def decide(claim: Any, rlimit: int | None = None, nonzero: tuple[sp.Expr, ...] = ()) -> Decision:
    """Decide a region sign claim with z3 (see the module docstring for the rules); with
    ``nonzero``, the claim restricted to where those expressions are ≠ 0.  ``rlimit``
    defaults to the claim's own (``claim.rlimit``) or :data:`RLIMIT`."""
    if rlimit is None:
        rlimit = int(getattr(claim, "rlimit", RLIMIT))
    try:
        q = translate(claim, nonzero)
    except NotAlgebraic as exc:
        return Decision("not-applicable", str(exc))
    z3 = q.z3
    used = 0
    st, model, u = _check(q, [*q.open_region, *q.definitions, q.violation], rlimit)
    used += u
    if st == "sat":
        point = {}
        for s, v in zip(claim.variables, q.variables, strict=True):
            point[s.name] = str(_rational(z3, model.eval(v, model_completion=True)))
        return Decision("counterexample", "z3 model inside the region", point, used)
    if st == "unknown":
        return Decision("unknown", f"z3: {model} (rlimit {rlimit:,})", None, used)
    st, model, u = _check(q, [*q.closed_region, *q.definitions, q.violation], rlimit)
    used += u
    if st != "unsat":
        why = "a violation on the region's boundary only" if st == "sat" else f"z3: {model}"
        return Decision("unknown", why, None, used)
    for what, cond, ndefs in q.side:
        st, _, u = _check(q, [*q.closed_region, *q.definitions[:ndefs], z3.Not(cond)], rlimit)
        used += u
        if st != "unsat":
            return Decision(
                "unknown",
                f"side condition {what} not shown on the region (z3: {st}): the expression "
                "may be undefined there",
                None,
                used,
            )
    sides = f"; {len(q.side)} side condition(s) hold" if q.side else ""
    return Decision("proved", f"unsatisfiable violation{sides}", None, used)
