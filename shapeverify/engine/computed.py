"""Statements about finite objects decided by exact computation (issue #20: Chapter 3).

A :class:`Computed` claim carries a deterministic computation over a finite object (a
roadmap, its exploration graph G_k, a published plan) with integer or otherwise exact
data.  The computation returns whether the statement holds and its evidence:

* PROVED when it holds; the evidence (counts, the optima of two independent exact
  methods that must agree, …) is recorded with its digest, and the re-check runs the
  computation again and must reproduce the same evidence exactly;
* REFUTED only with a witness that an independent checker accepts (for a plan: the
  re-check of :mod:`shapeverify.planners.check`, which shares no code with the planners);
* UNKNOWN when the computation cannot decide (a solver stopped without a proof).

The evidence kind is "exact computation"; the report states what was computed.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import sympy as sp

from .budget import run_with_budget
from .claims import Claim
from .registry import Chain, Kind, Run, guard_note, register, safe
from .verdict import Attempt, Counterexample, Derivation, Result, Step, Verdict


@dataclass
class Computed(Claim):
    """``compute()`` → ``{"holds": bool | None, "evidence": {...}, "witness": {...}?}``;
    ``check_witness(witness)`` → (ok, message) re-checks a refutation independently."""

    compute: Callable[[], dict[str, Any]] | None = None
    check_witness: Callable[[dict[str, Any]], tuple[bool, str]] | None = None
    statement: str = ""
    kind: ClassVar[str] = "computed"
    extra: dict[str, Any] = field(default_factory=dict)

    def exprs(self) -> list[sp.Expr]:
        return []

    def latex(self) -> str:
        return r"\text{" + self.statement.replace("_", r"\_")[:200] + "}"


def digest(evidence: dict[str, Any]) -> str:
    blob = json.dumps(evidence, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:16]


def run(claim: Computed) -> dict[str, Any]:
    if claim.compute is None:
        raise ValueError(f"claim {claim.id}: no computation")
    out = claim.compute()
    out["digest"] = digest(out.get("evidence", {}))
    return out


def recheck_proof(claim: Computed, recorded_digest: str) -> tuple[bool, str]:
    again = run(claim)
    if again.get("holds") is not True:
        return False, "the recomputation does not confirm the statement"
    if again["digest"] != recorded_digest:
        return False, "the recomputation gives different evidence (digest differs)"
    return True, f"recomputed: the same evidence (digest {recorded_digest})"


def verify_computed(claim: Computed, budget: float, seed: int, chain: Chain) -> Result:
    """Exact computation (:mod:`.computed`): PROVED with replayable evidence, REFUTED with
    an independently re-checked witness, UNKNOWN when the computation cannot decide."""
    rec = Run(claim)
    attempts, done = rec.attempts, rec.done
    out = run_with_budget(run, (claim,), budget)
    if not out.ok:
        attempts.append(Attempt("computation", "error", out.seconds, guard_note(out)))
        return done(Verdict.UNKNOWN, f"the computation did not finish ({out.error[:80]})")
    res = out.value
    ev = res.get("evidence", {})
    detail = "; ".join(f"{k} = {v}" for k, v in ev.items())[:300]
    attempts.append(Attempt("computation", "computed", out.seconds, detail))
    if res.get("holds") is True:
        d = Derivation(
            "computation",
            [Step("exact computation", detail, res["digest"])],
            res.get("conclusion", claim.statement),
            [f"{k}: {v}" for k, v in ev.items()],
            replay={"digest": res["digest"], "evidence": ev},
        )
        ok, msg = safe(chain.recheck_derivation, claim, d)
        if ok:
            return done(Verdict.PROVED, d.conclusion, derivation=d, recheck=msg)
        return done(Verdict.UNKNOWN, f"the recomputation disagrees: {msg}")
    if res.get("holds") is False and res.get("witness") is not None:
        cex = Counterexample(
            point={},
            functions={},
            value=str(res.get("value", "")),
            precision_digits=0,
            explanation=res.get("conclusion", "the computation refutes the statement"),
            extra={"evidence": "exact computation", "witness": res["witness"], **ev},
        )
        ok, msg = safe(chain.recheck_counterexample, claim, cex)
        if ok:
            return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
        attempts.append(Attempt("computation", "witness rejected", 0.0, msg))
    return done(Verdict.UNKNOWN, f"not decided by the computation ({detail})")


def _recheck_derivation(claim: Computed, d: Derivation, _general: Any) -> tuple[bool, str]:
    return recheck_proof(claim, d.replay["digest"])


def _recheck_witness(claim: Computed, cex: Counterexample) -> tuple[bool, str]:
    if claim.check_witness is None or "witness" not in cex.extra:
        return False, "no witness checker"
    return claim.check_witness(cex.extra["witness"])


register(Kind(Computed, verify_computed, _recheck_derivation, _recheck_witness))
