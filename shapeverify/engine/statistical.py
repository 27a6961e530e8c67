"""Statistical evidence for asymptotic statements (issue #20, *statistical*).

A statement about t → ∞ (a team converges to ∂S, it never deadlocks) is neither proved nor
refuted by any finite simulation: a run that has not converged by its horizon may still
converge later.  A :class:`Statistical` claim therefore is always UNKNOWN; what it adds
is the evidence of a falsification campaign, stated so that a reader can weigh it:

* the campaign file is vendored in the repository and pinned by its SHA-256; a file that
  does not match is reported as such and contributes nothing (tampering is detected);
* the counts are recomputed from the per-run rows (seed, team size, failed robots, the
  violations observed), never read from the file's own summary, and restricted to the
  rows that meet the statement's hypotheses (``where``);
* the share of runs in which the property held by the horizon is given with its Wilson
  95 % interval, with the seeds, the ranges and the horizon.

A certified counterexample (a stable equilibrium off ∂S, :mod:`.equilibrium`) is what
would turn such a statement REFUTED; this kind never does.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import sympy as sp

from ..errors import ClaimError
from .claims import Claim
from .registry import Kind, Run, register
from .verdict import Result, Verdict


@dataclass
class Statistical(Claim):
    """The figures of a vendored campaign for an asymptotic property (always UNKNOWN)."""

    data: Path = Path()
    sha256: str = ""
    #: the property of the campaign's rows (a key of a row's ``violations``)
    property: str = ""
    #: the rows that meet the statement's hypotheses: row field → required value
    where: dict[str, Any] = field(default_factory=dict)
    statement: str = ""
    kind: ClassVar[str] = "statistical"
    evidence_kind: ClassVar[str] = "statistical (campaign figures; not a proof or refutation)"

    def check(self) -> None:
        super().check()
        if not self.property or len(self.sha256) != 64:
            raise ClaimError(f"claim {self.id}: a property and the file's SHA-256 are needed")

    def exprs(self) -> list[sp.Expr]:
        return []

    def latex(self) -> str:
        return r"\text{" + self.statement.replace("_", r"\_")[:200] + "}"


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """The Wilson score interval of a binomial share k/n (95 % by default)."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def figures(claim: Statistical) -> dict[str, Any]:
    """The campaign's figures for the claim, recomputed from its rows; raises ClaimError
    when the file is missing or does not match its recorded digest."""
    try:
        raw = claim.data.read_bytes()
    except OSError as exc:
        raise ClaimError(f"campaign file {claim.data}: {exc.strerror}") from None
    got = hashlib.sha256(raw).hexdigest()
    if got != claim.sha256:
        raise ClaimError(
            f"campaign file {claim.data.name} does not match its recorded SHA-256 "
            f"({got[:12]}… ≠ {claim.sha256[:12]}…): it was changed after it was vendored"
        )
    d = json.loads(raw)
    rows = [r for r in d["rows"] if all(r.get(k) == v for k, v in claim.where.items())]
    held = [r for r in rows if not any(v["property"] == claim.property for v in r["violations"])]
    lo, hi = wilson(len(held), len(rows))
    return {
        "runs": len(rows),
        "held": len(held),
        "share": len(held) / len(rows) if rows else float("nan"),
        "wilson95": (lo, hi),
        "seeds": d.get("seeds"),
        "ranges": d.get("ranges"),
        "scenario": d.get("scenario"),
        "campaign_runs": len(d["rows"]),
    }


def verify_statistical(claim: Statistical, budget: float, seed: int, chain: Any = None) -> Result:
    rec = Run(claim)
    try:
        f = figures(claim)
    except ClaimError as exc:
        return rec.done(Verdict.UNKNOWN, f"no statistical evidence: {exc}")
    where = ", ".join(f"{k} = {v}" for k, v in claim.where.items()) or "all runs"
    lo, hi = f["wilson95"]
    horizon = (f["ranges"] or {}).get("t_final")
    summary = (
        f"asymptotic: no finite run decides it. Campaign {f['scenario']} (seeds "
        f"{f['seeds'][0]}–{f['seeds'][1]}, {f['campaign_runs']} runs; here {where}): "
        f"'{claim.property}' held by the horizon t = {horizon:g} in {f['held']} of "
        f"{f['runs']} runs ({100 * f['share']:.1f} %, Wilson 95 % [{100 * lo:.1f}, "
        f"{100 * hi:.1f}] %); no certified counterexample"
    )
    return rec.done(Verdict.UNKNOWN, summary)


register(Kind(Statistical, verify_statistical))
