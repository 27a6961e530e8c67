"""Verdicts and the evidence behind them (DESIGN.md, "Verdicts are evidence").

* PROVED — an exact derivation (:class:`Derivation`) whose steps replay, or a
  certificate; re-checked by :mod:`shapeverify.engine.recheck`.
* REFUTED — a concrete counterexample (:class:`Counterexample`): exact values
  for every symbol (and concrete members for every unspecified function),
  re-evaluated in high precision.
* UNKNOWN — everything else, with what was tried (:class:`Attempt`).
"""

from __future__ import annotations

import enum
import hashlib
import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import sympy as sp

if TYPE_CHECKING:
    from .claims import Claim


class Verdict(enum.Enum):
    PROVED = "PROVED"
    REFUTED = "REFUTED"
    UNKNOWN = "UNKNOWN"


def digest(expr: Any) -> str:
    """A short stable fingerprint of a sympy object (sha256 of its srepr).

    sympy numbers its Dummy symbols (the bound variables of Subs/Derivative) from a random
    start in each process, and srepr prints that number; each ``dummy_index=…`` is replaced
    by the Dummy's rank of first appearance, so the same derivation has the same
    fingerprints in every process and under every PYTHONHASHSEED."""
    text = sp.srepr(expr)
    if "dummy_index=" in text:
        ranks: dict[str, int] = {}

        def rank(m: re.Match[str]) -> str:
            return f"dummy_index={ranks.setdefault(m.group(1), len(ranks))}"

        text = _DUMMY_INDEX.sub(rank, text)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


_DUMMY_INDEX = re.compile(r"dummy_index=(-?\d+)")


def short(expr: Any, limit: int = 300) -> str:
    s = str(expr)
    return s if len(s) <= limit else s[: limit - 3] + "..."


@dataclass
class Step:
    """One rewriting step: the operation's name and a fingerprint of its result."""

    op: str
    result: str
    fingerprint: str
    note: str = ""

    def to_json(self) -> dict[str, str]:
        d = {"op": self.op, "result": self.result, "fingerprint": self.fingerprint}
        if self.note:
            d["note"] = self.note
        return d


@dataclass
class Derivation:
    """An exact derivation: a named strategy and the steps it took.

    ``facts`` holds the per-factor sign reasons of a sign proof, or the
    certificate of a PSD proof; ``replay`` is what the re-checker needs.
    """

    strategy: str
    steps: list[Step]
    conclusion: str
    facts: list[str] = field(default_factory=list)
    replay: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {
            "strategy": self.strategy,
            "steps": [s.to_json() for s in self.steps],
            "conclusion": self.conclusion,
            "facts": self.facts,
        }


@dataclass
class Counterexample:
    """A point (exact values) and, for unspecified functions, concrete members."""

    point: dict[str, str]
    functions: dict[str, str]
    value: str
    precision_digits: int
    explanation: str
    seed: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "point": self.point,
            "functions": self.functions,
            "value": self.value,
            "precision_digits": self.precision_digits,
            "explanation": self.explanation,
            "seed": self.seed,
        }
        d.update(self.extra)
        return d


@dataclass
class Attempt:
    """What one strategy did, for the record (shown for every verdict)."""

    strategy: str
    outcome: str
    seconds: float
    detail: str = ""

    def to_json(self) -> dict[str, Any]:
        return {
            "strategy": self.strategy,
            "outcome": self.outcome,
            "seconds": round(self.seconds, 4),
            "detail": self.detail,
        }


@dataclass
class Result:
    """The verdict on one claim with its evidence."""

    claim: Claim
    verdict: Verdict
    summary: str
    derivation: Derivation | None = None
    counterexample: Counterexample | None = None
    attempts: list[Attempt] = field(default_factory=list)
    seconds: float = 0.0
    recheck: str = ""

    @property
    def evidence(self) -> str:
        """The kind of evidence behind the verdict, as the report names it."""
        if self.verdict is Verdict.UNKNOWN:
            kind = getattr(self.claim, "evidence_kind", None)
            return (
                f"{kind}; UNKNOWN"
                if kind and "no statistical" not in self.summary
                else ("none (UNKNOWN)")
            )
        if self.derivation is not None:
            return {
                "certified-bnb": "certified (interval branch-and-bound, re-checked)",
                "packing": "certified (Arb packing certificate)",
                "computation": "exact computation (replayed)",
                "psd-minors": "certified (Arb-enclosed minors)",
                "composition": "exact (composed from PROVED steps; the argument recorded)",
                "decision-procedure": "decision procedure (z3 nlsat), not independently re-checked",
                "critical-factor": "exact (∇ = curve·V, re-derived), V ≠ 0 by "
                + next(
                    (
                        f[len("V ≠ 0 evidence: ") :]
                        for f in self.derivation.facts
                        if f.startswith("V ≠ 0 evidence: ")
                    ),
                    "a region proof",
                ),
            }.get(self.derivation.strategy, "exact (replayed derivation)")
        cx = self.counterexample
        if cx is not None and cx.extra.get("evidence"):
            return f"{cx.extra['evidence']} (re-checked)"
        return "exact counterexample (Arb, re-checked at 100 digits)"

    def to_json(self) -> dict[str, Any]:
        return {
            "id": self.claim.id,
            "title": self.claim.title,
            "kind": self.claim.kind,
            "thesis_statement": self.claim.thesis_statement,
            "evidence": self.evidence,
            "statement_latex": self.claim.latex(),
            "provenance": self.claim.provenance,
            "assumptions": list(self.claim.assumptions),
            "literal": self.claim.literal,
            "erratum_of": self.claim.erratum_of,
            "note": self.claim.note,
            "verdict": self.verdict.value,
            "summary": self.summary,
            "derivation": self.derivation.to_json() if self.derivation else None,
            "counterexample": self.counterexample.to_json() if self.counterexample else None,
            "attempts": [a.to_json() for a in self.attempts],
            "recheck": self.recheck,
            "seconds": round(self.seconds, 4),
        }
