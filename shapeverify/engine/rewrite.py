"""Named, deterministic rewriting operations and the pipelines built from them.

A derivation is a sequence of operation *names* from :data:`OPS`; replaying the
names on the claim's own expression must reproduce every recorded fingerprint
and end at the recorded conclusion.  Only operations that are equivalence
preserving on the claim's domain are listed.

Pipelines are tried cheapest first.  ``simplify`` is last: on symbols declared
``real=True`` it can run for a minute, while ``cancel(together(·))`` finishes
in milliseconds (measured on the seed's star: 0.06 s for ∇φ · ∇×ψ).
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp


def _doit(e: sp.Expr) -> sp.Expr:
    return e.doit()


def _together(e: sp.Expr) -> sp.Expr:
    return sp.together(e)


def _cancel(e: sp.Expr) -> sp.Expr:
    return sp.cancel(e)


def _expand(e: sp.Expr) -> sp.Expr:
    return sp.expand(e)


def _expand_trig(e: sp.Expr) -> sp.Expr:
    return sp.expand_trig(e)


def _trigsimp(e: sp.Expr) -> sp.Expr:
    return sp.trigsimp(e)


def _radsimp(e: sp.Expr) -> sp.Expr:
    return sp.radsimp(e)


def _powsimp(e: sp.Expr) -> sp.Expr:
    return sp.powsimp(e, force=False)


def _factor_terms(e: sp.Expr) -> sp.Expr:
    return sp.factor_terms(e)


def _simplify(e: sp.Expr) -> sp.Expr:
    return sp.simplify(e)


def _abs_split(e: sp.Expr) -> sp.Expr:
    """|u|**(2m + f) → u**(2m) |u|**f for real u, rational exponent, 0 ≤ f < 2 (equal for
    every real u; sympy writes |u|**2 as u**2, so this puts both forms on one footing)."""

    def is_abs_pow(p: sp.Basic) -> bool:
        return (
            isinstance(p, sp.Pow)
            and isinstance(p.base, sp.Abs)
            and p.exp.is_Rational
            and p.exp > 2
            and bool(p.base.args[0].is_real)
        )

    def split(p: sp.Expr) -> sp.Expr:
        m = int(p.exp // 2)
        u = p.base.args[0]
        return u ** (2 * m) * sp.Abs(u) ** (p.exp - 2 * m)

    return e.replace(is_abs_pow, split)


def _numer(e: sp.Expr) -> sp.Expr:
    """Keep the numerator of together(e): e == 0 iff numerator == 0 where e is defined."""
    return sp.fraction(sp.together(e))[0]


#: The operations a derivation may name.
OPS: dict[str, Callable[[sp.Expr], sp.Expr]] = {
    "doit": _doit,
    "together": _together,
    "cancel": _cancel,
    "expand": _expand,
    "expand_trig": _expand_trig,
    "trigsimp": _trigsimp,
    "radsimp": _radsimp,
    "powsimp": _powsimp,
    "factor_terms": _factor_terms,
    "numerator": _numer,
    "abs_split": _abs_split,
    "simplify": _simplify,
}

#: Pipelines for identities (expr == 0), cheapest first.
IDENTITY_PIPELINES: list[list[str]] = [
    ["doit", "together", "cancel"],
    ["doit", "expand", "together", "cancel"],
    ["doit", "expand_trig", "together", "cancel"],
    ["doit", "numerator", "expand_trig", "expand", "trigsimp", "expand"],
    ["doit", "radsimp", "together", "cancel"],
    ["doit", "simplify"],
    ["doit", "abs_split", "simplify", "abs_split", "expand"],
]


def apply(ops: list[str], e: sp.Expr) -> list[sp.Expr]:
    """Apply the named operations in turn; return every intermediate result."""
    out = []
    cur = e
    for name in ops:
        cur = OPS[name](cur)
        out.append(cur)
    return out
