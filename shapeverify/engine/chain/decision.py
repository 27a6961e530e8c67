"""z3's nonlinear real arithmetic on an algebraic region claim
(:mod:`shapeverify.engine.decide`), for region claims with ``exact_first``.

A model of z3 becomes an exact rational point, REFUTED only when the exact replay and
the counterexample re-check confirm it.  An unsat answer is not a verdict here: it is left
in ``ctx.state["decided"]`` for the branch-and-bound (:mod:`.bnb`) to upgrade into a
re-checked interval certificate, or to accept on the procedure's word, named as such.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from ..certified import RegionSign, refute_from_undecided
from ..decide import decide
from ..verdict import Counterexample, Derivation, Result, Step, Verdict
from .base import Context, Strategy
from .predicates import region_exact_first


def region_point(
    claim: RegionSign, pt: dict[str, str], why: str = "", extra: dict[str, Any] | None = None
) -> Counterexample:
    """The counterexample of a point strictly inside the region (from
    :func:`refute_from_undecided`, with its enclosed value under ``_value``)."""
    value = pt.pop("_value")
    return Counterexample(
        point=pt,
        functions={},
        value=value,
        precision_digits=30,
        explanation=f"at this exact point inside the region the value is {value}, which "
        f"violates {claim.rel}{why}",
        extra=extra or {},
    )


class Decision(Strategy):
    name = "decision-procedure"

    def accepts(self, claim: Any) -> bool:
        return region_exact_first(claim)

    def run(self, ctx: Context) -> Result | None:
        claim = ctx.claim
        assert isinstance(claim, RegionSign)
        out = self.budgeted(ctx, decide, claim)
        if out is None:
            return None
        dec = out.value
        work = f"z3 nlsat, rlimit {dec.rlimit_used:,} used"
        if dec.status == "counterexample" and dec.point is not None:
            q = tuple((Fraction(dec.point[s.name]),) * 2 for s in claim.variables)
            pt = refute_from_undecided(claim, [q])
            if pt is not None:
                cex = region_point(
                    claim,
                    pt,
                    " (a model of z3's nonlinear arithmetic, replayed exactly)",
                    {"evidence": "exact counterexample from a decision procedure's model"},
                )
                ok, msg = self.recheck(claim, cex)
                if ok:
                    ctx.note(self.name, "counterexample", out.seconds, work)
                    return ctx.done(
                        Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg
                    )
            ctx.note(self.name, "model not confirmed by the exact replay", out.seconds, work)
            return None
        if dec.status == "proved":
            ctx.note(self.name, "proved", out.seconds, work)
            ctx.state["decided"] = Derivation(
                "decision-procedure",
                [Step("z3 nlsat", dec.detail, f"{dec.rlimit_used:016d}")],
                "no point of the region violates the relation (decision procedure, z3 "
                f"nlsat: {dec.detail}); not independently re-checked",
                [work, "evidence: decision procedure (z3), not independently re-checked"],
            )
            return None
        ctx.note(self.name, dec.status, out.seconds, dec.detail)
        return None


DECISION = Decision()
