"""Rigorous evaluation of constant sympy expressions with Arb balls (python-flint).

:func:`enclose` returns an :class:`flint.arb` ball guaranteed to contain the
exact value of a constant expression (numbers, π, e, + − × ÷, powers, sqrt,
exp, log, sin, cos, tan, atan, atan2, Abs; :func:`.arb_compile.compile_arb`, the one
compiler of the engine, with no symbols).  :func:`certain_sign` then says
+1 / −1 when the ball excludes 0, and 0 when it cannot tell.  Used to decide
the sign of counterexample values and of numeric matrix minors without trusting
floating point.
"""

from __future__ import annotations

import flint
import sympy as sp

from ..errors import ClaimError
from .arb_compile import NotEnclosable, abs_ball, compile_arb, ipow, minmax

__all__ = [
    "NotEnclosable",
    "abs_ball",
    "ball_str",
    "certain_sign",
    "compile_arb",
    "enclose",
    "ipow",
    "minmax",
]


def enclose(e: sp.Expr, digits: int = 60) -> flint.arb:
    """An Arb ball containing the exact value of the constant expression ``e``."""
    if e.free_symbols:
        raise NotEnclosable(f"expression has free symbols {sorted(map(str, e.free_symbols))}")
    try:
        b = compile_arb(e, [], digits)([])
    except ClaimError as exc:
        raise NotEnclosable(str(exc)) from None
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
