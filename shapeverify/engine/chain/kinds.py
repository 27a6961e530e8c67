"""Claims decided elsewhere: registered claim kinds (:mod:`shapeverify.engine.registry`),
each with its own strategy and re-checks, and composed statements, whose verdict comes
from their steps' verdicts (:func:`shapeverify.engine.composed.compose`)."""

from __future__ import annotations

from typing import Any

from ..composed import Composed
from ..recheck import recheck_counterexample, recheck_derivation
from ..registry import Chain, kind_of
from ..verdict import Result, Verdict
from .base import Context, Strategy


class ComposedStrategy(Strategy):
    name = "composed"

    def accepts(self, claim: Any) -> bool:
        return isinstance(claim, Composed)

    def run(self, ctx: Context) -> Result:
        return ctx.done(
            Verdict.UNKNOWN,
            "a composed claim is decided from its steps' verdicts (run it with its steps "
            "through verify_all)",
        )


class RegisteredKind(Strategy):
    name = "kind"

    def accepts(self, claim: Any) -> bool:
        return kind_of(claim) is not None

    def run(self, ctx: Context) -> Result:
        kind = kind_of(ctx.claim)
        assert kind is not None
        return kind.verify(
            ctx.claim,
            ctx.budget,
            ctx.seed,
            Chain(ctx.verify, recheck_derivation, recheck_counterexample),
        )


COMPOSED = ComposedStrategy()
REGISTERED_KIND = RegisteredKind()
