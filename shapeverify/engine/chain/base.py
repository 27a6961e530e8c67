"""The strategy interface and the context a chain runs in.

A :class:`Strategy` is small, like one of cvxpy's reductions: ``accepts`` says whether it
applies to a claim, ``run`` either decides the claim (a :class:`~..verdict.Result`) or
passes it on (``None``, with what it tried left in the record), and ``recheck`` is the
independent check its evidence must pass before a verdict is given — a derivation goes
through :func:`~shapeverify.engine.recheck.recheck_derivation`, a counterexample through
:func:`~shapeverify.engine.recheck.recheck_counterexample`, both written without the
search code.  :mod:`shapeverify.engine.chain` composes the strategies in order.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..budget import Outcome, run_with_budget
from ..claims import Claim
from ..recheck import recheck_counterexample, recheck_derivation
from ..registry import Run, guard_note, safe
from ..search import describe
from ..verdict import Attempt, Counterexample, Derivation, Result, Verdict


class Context(Run):
    """One verification: the record of :class:`~shapeverify.engine.registry.Run` (the
    claim, its attempts, the Result it ends with), plus the claim's guard and seed, the
    engine's verify (for sub-claims a strategy reduces to) and what earlier strategies
    leave for later ones (``state``; e.g. the decision procedure's derivation for the
    branch-and-bound to upgrade)."""

    def __init__(
        self, claim: Claim, budget: float, seed: int, verify: Callable[..., Result]
    ) -> None:
        super().__init__(claim)
        self.budget, self.seed, self.verify = budget, seed, verify
        self.state: dict[str, Any] = {}
        #: appended to the final UNKNOWN summary (what would help next time)
        self.hint = ""

    def note(self, strategy: str, outcome: str, seconds: float, detail: str = "") -> None:
        self.attempts.append(Attempt(strategy, outcome, seconds, detail))

    def tried(self) -> str:
        return ", ".join(f"{a.strategy}: {a.outcome}" for a in self.attempts)


class Strategy:
    """One way to decide a claim (see the module docstring)."""

    #: the name in the record of attempts
    name: str = "strategy"

    def accepts(self, claim: Claim) -> bool:  # pragma: no cover - every strategy overrides
        raise NotImplementedError

    def run(self, ctx: Context) -> Result | None:  # pragma: no cover - overridden
        raise NotImplementedError

    def recheck(self, claim: Claim, evidence: Derivation | Counterexample) -> tuple[bool, str]:
        """The independent re-check of this strategy's evidence (exceptions fail it)."""
        if isinstance(evidence, Derivation):
            return safe(recheck_derivation, claim, evidence)
        return safe(recheck_counterexample, claim, evidence)

    def budgeted(self, ctx: Context, fn: Callable[..., Any], *args: Any) -> Outcome | None:
        """``fn(*args)`` in a forked process under the claim's guard; None (with the
        timeout or error in the record) when it did not return."""
        out = run_with_budget(fn, args, ctx.budget)
        if out.ok:
            return out
        ctx.note(self.name, "timeout" if out.timed_out else "error", out.seconds, guard_note(out))
        return None

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name}>"


class ProofStrategy(Strategy):
    """An exact strategy: ``fn(claim)`` returns a derivation or None, run in a forked
    process under the guard; PROVED only after the derivation's re-check."""

    def __init__(self, name: str, fn: Callable[[Any], Any], accepts: Callable[[Claim], bool]):
        self.name, self.fn, self._accepts = name, fn, accepts

    def accepts(self, claim: Claim) -> bool:
        return self._accepts(claim)

    def run(self, ctx: Context) -> Result | None:
        out = self.budgeted(ctx, self.fn, ctx.claim)
        if out is None:
            return None
        if isinstance(out.value, Derivation):
            ok, msg = self.recheck(ctx.claim, out.value)
            if ok:
                ctx.note(self.name, "proved", out.seconds)
                return ctx.done(
                    Verdict.PROVED, out.value.conclusion, derivation=out.value, recheck=msg
                )
            ctx.note(self.name, "derivation failed re-check", out.seconds, msg)
        else:
            ctx.note(self.name, "did not apply / no proof found", out.seconds)
        return None


class SearchStrategy(Strategy):
    """A counterexample search: ``searcher(claim, seed, *args)`` returns (counterexample
    or None, statistics); REFUTED only after the counterexample's exact re-check."""

    def __init__(
        self,
        name: str,
        searcher: Callable[..., Any],
        accepts: Callable[[Claim], bool],
        args: tuple[Any, ...] = (),
        quiet_miss: bool = False,
    ):
        self.name, self.searcher, self._accepts, self.args = name, searcher, accepts, args
        self.quiet_miss = quiet_miss  # a miss leaves no "failed re-check" attempt

    def accepts(self, claim: Claim) -> bool:
        return self._accepts(claim)

    def searcher_for(self, claim: Claim) -> Callable[..., Any]:
        return self.searcher

    def run(self, ctx: Context) -> Result | None:
        out = self.budgeted(ctx, self.searcher_for(ctx.claim), ctx.claim, ctx.seed, *self.args)
        if out is None:
            return None
        cex, stats = out.value
        if cex is None:
            ctx.note(self.name, "no counterexample", out.seconds, describe(stats))
            return None
        ok, msg = self.recheck(ctx.claim, cex)
        if ok:
            ctx.note(self.name, "counterexample", out.seconds, describe(stats))
            return ctx.done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
        if self.quiet_miss:  # a cheap first look: the full search runs later
            ctx.note(self.name, "no counterexample", out.seconds, describe(stats))
        else:
            ctx.note(self.name, "counterexample failed re-check", out.seconds, msg)
        return None
