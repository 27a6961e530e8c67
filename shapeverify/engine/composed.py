"""Statements composed from other claims (issue #20: a proposition from its PROVED steps).

A :class:`Composed` claim names the claims it rests on (``steps``, by id) and records the
composing argument in words (``argument``): the short reasoning that turns the steps into
the statement, which the engine does not machine-check.  Its verdict is decided by
:func:`compose` after its steps have been verified in the same run:

* PROVED when every step is PROVED; the derivation lists the steps with their verdicts and
  evidence and states the argument as *argued, not machine-checked*;
* UNKNOWN otherwise, naming the steps that are not PROVED (or missing), or — when every
  step is PROVED — the recorded ``gaps``: what the argument needs that no claim
  establishes (a nonsmooth LaSalle argument, a point where the field is undefined).  A
  composition never REFUTES: a refuted step refutes that step, not the statement, which
  may hold for another reason.

Verified alone (without its steps), a composed claim is UNKNOWN.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import ClassVar

import sympy as sp

from .claims import Claim
from .verdict import Derivation, Result, Step, Verdict


@dataclass
class Composed(Claim):
    """``steps``: the ids of the claims the statement rests on; ``argument``: how they
    compose (recorded, argued rather than machine-checked)."""

    steps: tuple[str, ...] = ()
    argument: str = ""
    statement: str = ""
    #: what the composing argument needs but no claim establishes: with any gap the
    #: statement stays UNKNOWN even when every step is PROVED (the report names the gaps)
    gaps: tuple[str, ...] = ()
    kind: ClassVar[str] = "composed"

    def exprs(self) -> list[sp.Expr]:
        return []

    def latex(self) -> str:
        return r"\text{" + self.statement.replace("_", r"\_")[:200] + "}"

    def check(self) -> None:
        super().check()
        if not self.steps:
            raise ValueError(f"composed claim {self.id}: no steps")
        if not self.argument:
            raise ValueError(f"composed claim {self.id}: no composing argument")


def compose(results: Sequence[Result]) -> list[Result]:
    """The results with every composed claim decided from its steps' results (in place of
    the placeholder UNKNOWN that :func:`shapeverify.engine.verify` gives it alone)."""
    by_id = {r.claim.id: r for r in results if not isinstance(r.claim, Composed)}
    out = []
    for r in results:
        c = r.claim
        if not isinstance(c, Composed):
            out.append(r)
            continue
        missing = [s for s in c.steps if s not in by_id]
        weak = [s for s in c.steps if s in by_id and by_id[s].verdict is not Verdict.PROVED]
        if missing or weak:
            why = []
            if missing:
                why.append(f"not in this run: {', '.join(missing)}")
            if weak:
                why.append(
                    "not PROVED: " + ", ".join(f"{s} ({by_id[s].verdict.value})" for s in weak)
                )
            out.append(
                Result(c, Verdict.UNKNOWN, "its steps do not all hold: " + "; ".join(why),
                       attempts=r.attempts, seconds=r.seconds)
            )  # fmt: skip
            continue
        if c.gaps:
            out.append(
                Result(
                    c,
                    Verdict.UNKNOWN,
                    f"all {len(c.steps)} steps PROVED, but the argument is not closed: "
                    + "; ".join(c.gaps),
                    attempts=r.attempts,
                    seconds=r.seconds,
                )
            )
            continue
        steps = [
            Step(
                op=f"step {s}",
                result=f"{by_id[s].verdict.value}: {by_id[s].claim.title}",
                fingerprint=by_id[s].evidence,
            )
            for s in c.steps
        ]
        deriv = Derivation(
            strategy="composition",
            steps=steps,
            conclusion=c.argument,
            facts=["the composing argument is argued, not machine-checked"],
        )
        out.append(
            Result(
                c,
                Verdict.PROVED,
                f"composed from {len(steps)} PROVED steps",
                derivation=deriv,
                attempts=r.attempts,
                seconds=r.seconds,
                recheck="every step PROVED in this run (each with its own re-check)",
            )
        )
    return out
