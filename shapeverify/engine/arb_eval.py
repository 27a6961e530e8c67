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
    """The expression has a node the evaluator does not know."""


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
                return eb**n
            return flint.arb(1) / (eb ** (-n))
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
        a = _enc(e.args[0])
        if a >= 0:
            return a
        if a <= 0:
            return -a
        return flint.arb(0).union(-a.lower() if -a.lower() > a.upper() else a.upper())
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
        return _enc(e)
    finally:
        flint.ctx.dps = old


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
