"""Rigorous evaluation of constant sympy expressions with Arb balls (python-flint).

:func:`enclose` returns an :class:`flint.arb` ball guaranteed to contain the
exact value of a constant expression (numbers, π, e, + − × ÷, powers, sqrt,
exp, log, sin, cos, tan, atan, atan2, Abs).  :func:`certain_sign` then says
+1 / −1 when the ball excludes 0, and 0 when it cannot tell.  Used to decide
the sign of counterexample values and of numeric matrix minors without trusting
floating point.
"""

from __future__ import annotations

import flint
import sympy as sp


class NotEnclosable(ValueError):
    """The expression has a node the evaluator does not know, or its enclosure is not a
    finite ball (NaN, ±∞: a division by a ball containing 0, log of a ball reaching 0, …).
    Callers fail closed: no enclosure, no verdict."""


def _abs(a: flint.arb) -> flint.arb:
    """|a| as a ball, also for balls containing 0 (python-flint's ``abs`` keeps the
    midpoint's sign information loosely; this is the hull [0, max(|lo|, |hi|)] then)."""
    if a >= 0:
        return a
    if a <= 0:
        return -a
    hi = a.upper() if a.upper() > -a.lower() else -a.lower()
    # the hull [0, hi]; nonnegative_part() keeps its lower end exactly at 0 (the union's
    # radius rounding would put it a hair below, and "≥ 0" could never be shown)
    return flint.arb(0).union(hi).nonnegative_part()


def abs_ball(a: flint.arb) -> flint.arb:
    """|a| as a ball (see :func:`_abs`)."""
    return _abs(a)


def minmax(bs: list[flint.arb], big: bool) -> flint.arb:
    """A ball containing max(bs) (``big``) or min(bs); NaN if any ball is not finite.

    max(A, B) ∈ [max(lo), max(hi)]: any lower end is a valid lower bound of max(lo); for
    max(hi) keep every upper end not certainly below another one and take their union —
    mirrored for min.  When every ball is ≥ 0 (≤ 0) the result is clamped to it exactly
    (the unions' radius rounding would otherwise reach a hair past 0)."""
    if not all(b.is_finite() for b in bs):
        return flint.arb("nan")
    los, his = [b.lower() for b in bs], [b.upper() for b in bs]
    if big:
        lo = max(los, key=float)
        keep = [h for h in his if not any(h2 > h for h2 in his)]
        hi = keep[0]
        for h in keep[1:]:
            hi = hi.union(h)
        res = lo.union(hi)
    else:
        hi = min(his, key=float)
        keep = [x for x in los if not any(x2 < x for x2 in los)]
        lo = keep[0]
        for x in keep[1:]:
            lo = lo.union(x)
        res = lo.union(hi)
    if all(b >= 0 for b in bs):
        res = res.nonnegative_part()
    elif all(b <= 0 for b in bs):
        res = -((-res).nonnegative_part())
    return res


def ipow(b: flint.arb, n: int) -> flint.arb:
    """b**n for an integer n ≥ 0, correct for balls that straddle 0 (python-flint's
    ``arb ** int`` returns NaN there): even powers through |b| (tight), odd powers as
    b·|b|^(n−1) (monotone, so the hull of the endpoints' powers contains it)."""
    if n == 0:
        return flint.arb(1)
    if b > 0 or b < 0:
        return b**n
    m = _abs(b)
    acc = flint.arb(1)
    base, k = m, n - 1 if n % 2 else n
    while k:  # |b|**k by squaring (all factors ≥ 0)
        if k & 1:
            acc = acc * base
        base = base * base
        k >>= 1
    return acc if n % 2 == 0 else b * acc


def _arb_of_number(e: sp.Expr) -> flint.arb:
    if isinstance(e, sp.Integer):
        return flint.arb(int(e))
    if isinstance(e, sp.Rational):
        return flint.arb(int(e.p)) / flint.arb(int(e.q))
    if isinstance(e, sp.Float):
        m, ex = e._mpf_[1], e._mpf_[2]
        sign = -1 if e._mpf_[0] else 1
        return flint.arb(sign * int(m)) * flint.arb(2) ** int(ex)
    raise NotEnclosable(f"number {e!r}")


def _enc(e: sp.Expr) -> flint.arb:
    if e.is_Number:
        return _arb_of_number(e)
    if e is sp.pi:
        return flint.arb.pi()
    if e is sp.E:
        return flint.arb(1).exp()
    if isinstance(e, sp.Add):
        acc = flint.arb(0)
        for a in e.args:
            acc += _enc(a)
        return acc
    if isinstance(e, sp.Mul):
        acc = flint.arb(1)
        for a in e.args:
            acc *= _enc(a)
        return acc
    if isinstance(e, sp.Pow):
        b, x = e.args
        if x.is_Integer:
            eb = _enc(b)
            n = int(x)
            if n >= 0:
                return ipow(eb, n)
            return flint.arb(1) / ipow(eb, -n)
        if x == sp.Rational(1, 2):
            return _enc(b).sqrt()
        if x == sp.Rational(-1, 2):
            return flint.arb(1) / _enc(b).sqrt()
        eb = _enc(b)
        return (_enc(x) * eb.log()).exp()
    if isinstance(e, sp.exp):
        return _enc(e.args[0]).exp()
    if isinstance(e, sp.log):
        return _enc(e.args[0]).log()
    if isinstance(e, sp.sin):
        return _enc(e.args[0]).sin()
    if isinstance(e, sp.cos):
        return _enc(e.args[0]).cos()
    if isinstance(e, sp.tan):
        return _enc(e.args[0]).tan()
    if isinstance(e, sp.atan):
        return _enc(e.args[0]).atan()
    if isinstance(e, sp.atan2):
        return flint.arb.atan2(_enc(e.args[0]), _enc(e.args[1]))
    if isinstance(e, sp.Abs):
        return _abs(_enc(e.args[0]))
    if isinstance(e, sp.Max | sp.Min):
        return minmax([_enc(a) for a in e.args], isinstance(e, sp.Max))
    if isinstance(e, sp.sign):
        a = _enc(e.args[0])
        if a > 0:
            return flint.arb(1)
        if a < 0:
            return flint.arb(-1)
        raise NotEnclosable("sign of a ball containing 0")
    raise NotEnclosable(f"cannot enclose {type(e).__name__}: {str(e)[:80]}")


def enclose(e: sp.Expr, digits: int = 60) -> flint.arb:
    """An Arb ball containing the exact value of the constant expression ``e``."""
    if e.free_symbols:
        raise NotEnclosable(f"expression has free symbols {sorted(map(str, e.free_symbols))}")
    old = flint.ctx.dps
    try:
        flint.ctx.dps = digits
        b = _enc(e)
    finally:
        flint.ctx.dps = old
    if not b.is_finite():
        raise NotEnclosable(f"the enclosure is not finite ({b}): the value may be undefined")
    return b


def certain_sign(e: sp.Expr, digits: int = 60) -> int:
    """+1 or −1 if the ball of ``e`` excludes 0 (a rigorous sign), 0 if undecided."""
    for d in (digits, 2 * digits, 4 * digits):
        try:
            b = enclose(e, d)
        except (NotEnclosable, ZeroDivisionError, ValueError):
            return 0
        if b > 0:
            return 1
        if b < 0:
            return -1
    return 0


def ball_str(e: sp.Expr, digits: int = 30) -> str:
    """The ball of ``e`` as text (for reports)."""
    try:
        b = enclose(e, digits + 10)
        old = flint.ctx.dps
        try:
            flint.ctx.dps = digits + 10
            return b.str(digits, radius=True)
        finally:
            flint.ctx.dps = old
    except (NotEnclosable, ZeroDivisionError, ValueError) as exc:
        return f"(no enclosure: {exc})"
