"""Translate sympy expressions of the model into CasADi expressions (never retyped).

:func:`to_casadi` walks a sympy expression tree and rebuilds it with CasADi's symbolic
operations (SX or MX), so that the controller CasADi evaluates -- and later generates C
code from -- is the same expression the proof engine checked.  Supported nodes: numbers,
π, e, symbols (mapped by the caller), + − × ÷, integer/rational/symbolic powers, exp, log,
sqrt, sin, cos, tan, atan, atan2, sinh, cosh, tanh, Abs, sign, Max, Min.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import casadi as ca
import sympy as sp

from .errors import ModelError

_UNARY = {
    sp.exp: ca.exp,
    sp.log: ca.log,
    sp.sin: ca.sin,
    sp.cos: ca.cos,
    sp.tan: ca.tan,
    sp.atan: ca.atan,
    sp.sinh: ca.sinh,
    sp.cosh: ca.cosh,
    sp.tanh: ca.tanh,
    sp.Abs: ca.fabs,
    sp.sign: ca.sign,
    sp.asin: ca.asin,
    sp.acos: ca.acos,
}


def to_casadi(expr: sp.Expr, mapping: Mapping[sp.Symbol, Any]) -> Any:
    """The CasADi expression of ``expr`` with symbols replaced per ``mapping``."""
    cache: dict[sp.Basic, Any] = {}

    def tr(e: sp.Basic) -> Any:
        if e in cache:
            return cache[e]
        out = _tr(e)
        cache[e] = out
        return out

    def _tr(e: sp.Basic) -> Any:
        if isinstance(e, sp.Symbol):
            if e not in mapping:
                raise ModelError(f"symbol {e} has no CasADi counterpart; map it")
            return mapping[e]
        if e.is_Integer or e.is_Rational or e.is_Float:
            return float(e)
        if e is sp.pi:
            return float(sp.pi)
        if e is sp.E:
            return float(sp.E)
        if isinstance(e, sp.Add):
            acc = tr(e.args[0])
            for a in e.args[1:]:
                acc = acc + tr(a)
            return acc
        if isinstance(e, sp.Mul):
            acc = tr(e.args[0])
            for a in e.args[1:]:
                acc = acc * tr(a)
            return acc
        if isinstance(e, sp.Pow):
            b, x = e.args
            if x == sp.Rational(1, 2):
                return ca.sqrt(tr(b))
            if x == sp.Rational(-1, 2):
                return 1.0 / ca.sqrt(tr(b))
            if x.is_Integer:
                n = int(x)
                if n == -1:
                    return 1.0 / tr(b)
                if n < 0:
                    return 1.0 / ca.constpow(tr(b), -n)
                return ca.constpow(tr(b), n)
            if x.is_Rational and x.q == 2:  # b^(p/2) = sqrt(b)^p: no pow() call
                n = abs(int(x.p))
                root = ca.sqrt(tr(b))
                val = root if n == 1 else ca.constpow(root, n)
                return 1.0 / val if x < 0 else val
            if x.is_Number:
                return ca.power(tr(b), float(x))
            return ca.power(tr(b), tr(x))
        if isinstance(e, (sp.Max, sp.Min)):
            is_max = isinstance(e, sp.Max)
            acc = tr(e.args[0])
            for a in e.args[1:]:
                acc = ca.fmax(acc, tr(a)) if is_max else ca.fmin(acc, tr(a))
            return acc
        if isinstance(e, sp.atan2):
            return ca.atan2(tr(e.args[0]), tr(e.args[1]))
        for cls, fn in _UNARY.items():
            if isinstance(e, cls):
                return fn(tr(e.args[0]))
        if isinstance(e, sp.Piecewise):
            raise ModelError("Piecewise expressions are not translated; rewrite the model")
        raise ModelError(f"cannot translate {type(e).__name__} to CasADi: {str(e)[:80]}")

    if isinstance(expr, sp.MatrixBase):
        return ca.vertcat(*[tr(e) for e in expr])
    return tr(sp.S(expr))
