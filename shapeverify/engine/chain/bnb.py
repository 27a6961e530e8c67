"""The certified branch-and-bound of a region sign claim
(:func:`~shapeverify.engine.certified.branch_and_bound`): PROVED by a certificate that the
independent checker re-runs box by box, REFUTED by an exact point of an undecided box.

After the decision procedure proved the claim (``ctx.state["decided"]``) it first runs on
a smaller budget (:data:`DECIDED_BOXES`) to upgrade that answer to a re-checked
certificate, and otherwise accepts the procedure's word, named as such.  Without
``exact_first`` its answer ends the chain, UNKNOWN included.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from ..budget import run_with_budget
from ..certified import RegionSign, branch_and_bound, refute_from_undecided
from ..registry import guard_note
from ..verdict import Derivation, Result, Step, Verdict
from .base import Context, Strategy
from .decision import region_point
from .predicates import region

#: the box budget when the decision procedure has already proved the claim (the
#: branch-and-bound only upgrades the evidence to a re-checked certificate)
DECIDED_BOXES = 20_000


class BranchAndBound(Strategy):
    name = "certified-bnb"

    def accepts(self, claim: Any) -> bool:
        return region(claim)

    def run(self, ctx: Context) -> Result | None:
        claim = ctx.claim
        assert isinstance(claim, RegionSign)
        decided = ctx.state.get("decided")
        if decided is not None:
            quick = replace(claim, max_boxes=min(claim.max_boxes, DECIDED_BOXES))
            res = self.certify(ctx, quick)
            if res.verdict is Verdict.PROVED:
                return res
            ok, msg = self.recheck(claim, decided)
            if ok:
                return ctx.done(Verdict.PROVED, decided.conclusion, derivation=decided, recheck=msg)
            ctx.note("decision-procedure", "re-run disagrees", 0.0, msg)
        res = self.certify(ctx, claim)
        if res.verdict is not Verdict.UNKNOWN or not claim.exact_first:
            return res
        ctx.hint = "; raise the claim's max_boxes for a finer subdivision"
        return None

    def certify(self, ctx: Context, claim: RegionSign) -> Result:
        """One branch-and-bound run, its verdict (UNKNOWN with the reason when it does
        not decide)."""
        out = run_with_budget(branch_and_bound, (claim,), ctx.budget)
        if not out.ok:
            outcome = "timeout" if out.timed_out else "error"
            ctx.note(self.name, outcome, out.seconds, guard_note(out))
            return ctx.done(Verdict.UNKNOWN, f"branch-and-bound did not finish ({out.error[:80]})")
        cert = out.value
        detail = (
            f"{cert.leaves} boxes, depth {cert.depth}, {len(cert.undecided)} undecided "
            f"(volume {float(cert.undecided_volume):.3g})"
        )
        if not cert.undecided:
            d = Derivation(
                "certified-bnb",
                [Step("branch-and-bound", detail, f"{cert.leaves:016d}")],
                f"every box of the region shows the sign ({cert.leaves} boxes, depth "
                f"{cert.depth}); certificate re-checked",
                [detail],  # the time is the claim's, kept apart from the evidence
                replay={"certificate": cert.to_json()},
            )
            ok, msg = self.recheck(claim, d)
            ctx.note(self.name, "proved" if ok else "certificate rejected", out.seconds, detail)
            if ok:
                return ctx.done(Verdict.PROVED, d.conclusion, derivation=d, recheck=msg)
            return ctx.done(Verdict.UNKNOWN, f"certificate rejected by the checker: {msg}")
        pt = refute_from_undecided(claim, cert.undecided)
        if pt is not None:
            cex = region_point(claim, pt)
            ok, msg = self.recheck(claim, cex)
            ctx.note(self.name, "counterexample", out.seconds, detail)
            if ok:
                return ctx.done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
        ctx.note(self.name, "undecided boxes remain", out.seconds, detail)
        return ctx.done(Verdict.UNKNOWN, f"not decided: {detail}")


BRANCH_AND_BOUND = BranchAndBound()
