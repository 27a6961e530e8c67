"""Algorithm 4's mission properties as ledger claims (issue #20, Chapter 3).

A :class:`MissionProperty` claim states one property of :mod:`shapeverify.links.checks`
for a shipped mission.  Its strategy runs the mission's seeded Monte-Carlo repetitions
(``runs`` seeds from ``seed0``):

* REFUTED when a run violates the property: the counterexample names the seed, the robot
  and the time, and the re-check runs that one seed again (the mission simulation is
  discrete-time and seeded, so the replay is exact) and finds the same violation;
* otherwise UNKNOWN with the share of runs in which it held — a finite campaign is
  evidence, not a proof, so a mission property is never PROVED.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any, ClassVar

import sympy as sp

from ..engine.claims import Claim
from ..engine.registry import Kind, Run, register
from ..engine.statistical import wilson
from ..engine.verdict import Counterexample, Result, Verdict
from ..errors import ClaimError


@dataclass
class MissionProperty(Claim):
    """A property of Algorithm 4 on a mission's seeded repetitions."""

    mission: Path = Path()
    property: str = ""
    runs: int = 10
    seed0: int = 0
    kind: ClassVar[str] = "mission-property"
    evidence_kind: ClassVar[str] = "statistical (seeded Monte-Carlo runs of the mission)"

    def check(self) -> None:
        from .checks import CHECKS

        super().check()
        if self.property not in CHECKS:
            raise ClaimError(f"claim {self.id}: unknown mission property {self.property!r}")
        if self.runs < 1:
            raise ClaimError(f"claim {self.id}: at least one run is needed")

    def exprs(self) -> list[sp.Expr]:
        return []

    def latex(self) -> str:
        from .checks import CHECKS

        return r"\text{" + CHECKS[self.property][0] + "}"


@lru_cache(maxsize=64)
def _run(path: Path, digest: str, seed: int) -> Any:
    # one run serves every property of the mission in this process; keyed by the file's
    # digest too, so an edited mission file is never answered from the cache
    from .mission import load_mission, run_mission

    return run_mission(load_mission(path), seed)


def _violation(claim: MissionProperty, seed: int) -> dict[str, Any] | None:
    from .checks import CHECKS

    digest = hashlib.sha256(claim.mission.read_bytes()).hexdigest()
    return CHECKS[claim.property][1](_run(claim.mission, digest, seed))


def verify_mission_property(
    claim: MissionProperty, budget: float, seed: int, chain: Any = None
) -> Result:
    """Run the repetitions; REFUTED with the first violating seed, else UNKNOWN."""
    from .checks import CHECKS, applicable
    from .mission import load_mission

    rec = Run(claim)
    m = load_mission(claim.mission)
    if claim.property not in applicable(m):
        return rec.done(Verdict.UNKNOWN, f"{claim.property} does not apply to this mission")
    seeds = range(claim.seed0, claim.seed0 + claim.runs)
    bad = None
    held = 0
    for s in seeds:
        v = _violation(claim, s)
        if v is None:
            held += 1
        elif bad is None:
            bad = (s, v)
    if bad is not None:
        s, v = bad
        where = ", ".join(f"{k} = {x}" for k, x in v.items())
        cex = Counterexample(
            point={"seed": str(s)},
            functions={},
            value=where,
            precision_digits=0,
            explanation=f"seed {s} violates '{CHECKS[claim.property][0]}': {where} "
            f"({claim.runs - held} of {claim.runs} runs violate it); replay: shapeverify "
            f"simulate {claim.mission.stem} --seed {s}",
            seed=s,
            extra={
                "evidence": "seeded mission run, replayed exactly",
                "violation": v,
                "runs": claim.runs,
                "held": held,
            },
        )
        ok, msg = recheck_mission_property(claim, cex)
        if ok:
            return rec.done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
    lo, hi = wilson(held, claim.runs)
    return rec.done(
        Verdict.UNKNOWN,
        f"held in all {held} of {claim.runs} seeded runs (seeds {claim.seed0}–"
        f"{claim.seed0 + claim.runs - 1}; Wilson 95 % [{100 * lo:.0f}, {100 * hi:.0f}] %): "
        "evidence, not a proof",
    )


def recheck_mission_property(claim: MissionProperty, cex: Counterexample) -> tuple[bool, str]:
    """Run the recorded seed again and compare the violation."""
    s = int(cex.point["seed"])
    v = _violation(claim, s)
    if v is None:
        return False, f"seed {s} shows no violation when run again"
    if v != cex.extra.get("violation"):
        return False, f"seed {s} shows a different violation when run again: {v}"
    return True, f"seed {s} run again: the same violation"


register(
    Kind(
        MissionProperty,
        verify_mission_property,
        recheck_counterexample=recheck_mission_property,
    )
)
