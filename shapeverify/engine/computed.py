"""Statements about finite objects decided by exact computation (issue #20: Chapter 3).

A :class:`Computed` claim carries a deterministic computation over a finite object (a
roadmap, its exploration graph G_k, a published plan) with integer or otherwise exact
data.  The computation returns whether the statement holds and its evidence:

* PROVED when it holds; the evidence (counts, the optima of two independent exact
  methods that must agree, …) is recorded with its digest, and the re-check runs the
  computation again and must reproduce the same evidence exactly;
* REFUTED only with a witness that an independent checker accepts (for a plan: the
  re-check of :mod:`planners.check`, which shares no code with the planners);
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

from .claims import Claim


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
