"""Limits: sympy's Gruntz limit compared with the claimed value
(:func:`~shapeverify.engine.strategies.prove_limit`).

PROVED when the computed limit equals the claim and the derivation re-checks; REFUTED
when it differs — at simple exact parameter values inside the domain
(:func:`limit_witness`) when it depends on parameters — after the counterexample's
re-check; otherwise the chain ends UNKNOWN here.
"""

from __future__ import annotations

from typing import Any

import sympy as sp

from ..arb_eval import ball_str, certain_sign
from ..claims import Limit
from ..strategies import limits_differ, prove_limit
from ..verdict import Counterexample, Result, Verdict
from .base import Context, Strategy

_WITNESS = [sp.Integer(v) for v in (2, 3, 5, 1, 7)] + [sp.Rational(1, 2), sp.Rational(3, 2)]


def limit_witness(claim: Limit, L: sp.Expr) -> dict[sp.Symbol, sp.Expr] | None:
    """Simple exact parameter values in the claim's domain at which the computed limit L
    (which depends on parameters) certainly differs from the claimed value."""
    syms = sorted(L.free_symbols | sp.S(claim.value).free_symbols, key=lambda s: s.name)
    for k in range(len(_WITNESS)):
        pt: dict[sp.Symbol, sp.Expr] = {}
        for j, s in enumerate(syms):
            lo, hi = claim.domain.interval(s)
            cands = [v for v in _WITNESS[k:] + _WITNESS[:k] if lo <= float(v) <= hi]
            if not cands:
                break
            pt[s] = cands[j % len(cands)]
        if len(pt) != len(syms):
            continue
        if any(certain_sign(sp.S(c).subs(pt)) != 1 for c in claim.domain.constraints):
            continue
        if certain_sign((L - claim.value).subs(pt)) != 0:
            return pt
    return None


class LimitStrategy(Strategy):
    name = "limit"

    def accepts(self, claim: Any) -> bool:
        return isinstance(claim, Limit)

    def run(self, ctx: Context) -> Result:
        claim = ctx.claim
        assert isinstance(claim, Limit)
        out = self.budgeted(ctx, prove_limit, claim)
        if out is None:
            return ctx.done(Verdict.UNKNOWN, "limit could not be decided")
        deriv, L = out.value
        ctx.note(self.name, "computed", out.seconds, f"limit = {L}")
        if deriv is not None:
            ok, msg = self.recheck(claim, deriv)
            if ok:
                return ctx.done(Verdict.PROVED, f"the limit is {L}", derivation=deriv, recheck=msg)
            ctx.note("recheck", "failed", 0.0, msg)
        elif L.free_symbols and (pt := limit_witness(claim, L)) is not None:
            gap = (L - claim.value).subs(pt)
            cex = Counterexample(
                point={k.name: str(v) for k, v in pt.items()},
                functions={},
                value=ball_str(gap),
                precision_digits=60,
                explanation=(
                    f"the limit is {L}; at {', '.join(f'{k} = {v}' for k, v in pt.items())} "
                    f"it is {L.subs(pt)}, not {claim.value}"
                ),
            )
            if (res := self._refute(ctx, L, cex)) is not None:
                return res
        elif limits_differ(L, claim.value):
            cex = Counterexample(
                point={},
                functions={},
                value=ball_str(L) if not L.free_symbols else str(L),
                precision_digits=60,
                explanation=f"the limit is {L}, not {claim.value}",
            )
            if (res := self._refute(ctx, L, cex)) is not None:
                return res
        return ctx.done(Verdict.UNKNOWN, "limit could not be decided")

    def _refute(self, ctx: Context, L: sp.Expr, cex: Counterexample) -> Result | None:
        ok, msg = self.recheck(ctx.claim, cex)
        if not ok:
            return None
        assert isinstance(ctx.claim, Limit)
        return ctx.done(
            Verdict.REFUTED,
            f"the limit is {L}, not {ctx.claim.value}",
            counterexample=cex,
            recheck=msg,
        )


LIMIT = LimitStrategy()
