"""Claim kinds that bring their own strategy: one registry the runner and the re-checker
consult, so a kind's module depends on the engine's core and never the other way round.

A :class:`Kind` names the claim class, how to verify a claim of it and how to re-check its
evidence.  ``verify`` receives a :class:`Chain` — the engine's own
:func:`~shapeverify.engine.verify` (for the sub-claims a strategy reduces to, e.g. a region
sign claim behind a critical-point claim) and the general re-checker (for the sub-claims'
derivations) — and ``recheck_derivation`` receives the general re-checker: passed in, not
imported, so there is no import cycle between a kind and the runner.  Kinds register
themselves when their module is imported; the engine's package imports every shipped kind.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from .claims import Claim
from .verdict import Attempt, Result, Verdict


@dataclass(frozen=True)
class Chain:
    """What a kind's strategy may call back into: the chain's verify (for sub-claims) and
    the general re-checkers (for derivations and counterexamples)."""

    verify: Callable[..., Any]
    recheck_derivation: Callable[..., tuple[bool, str]]
    recheck_counterexample: Callable[..., tuple[bool, str]]


def safe(fn: Callable[..., tuple[bool, str]], *args: Any) -> tuple[bool, str]:
    """Run a re-check; an exception in it fails the re-check (never the report)."""
    try:
        return fn(*args)
    except Exception as exc:
        return False, f"re-check raised {type(exc).__name__}: {exc}"


def guard_note(out: Any) -> str:
    """What a strategy stopped by the wall-clock guard (or an error) leaves in the record."""
    return (
        f"wall-clock guard ({out.error}); raise it with --guard SECONDS"
        if out.timed_out
        else out.error[:300]
    )


class Run:
    """One verification's record: its attempts and the Result it ends with."""

    def __init__(self, claim: Claim) -> None:
        self.claim = claim
        self.attempts: list[Attempt] = []
        self.t0 = time.perf_counter()

    def done(self, verdict: Verdict, summary: str, **kw: Any) -> Result:
        return Result(self.claim, verdict, summary, attempts=self.attempts,
                      seconds=time.perf_counter() - self.t0, **kw)  # fmt: skip


@dataclass(frozen=True)
class Kind:
    """A claim class with its strategy (``verify``) and its re-checks."""

    claim_type: type[Claim]
    #: (claim, guard seconds, seed, the chain) → Result
    verify: Callable[[Any, float, int, Chain], Any]
    #: (claim, derivation, the general derivation re-checker) → (ok, message)
    recheck_derivation: Callable[[Any, Any, Callable[..., Any]], tuple[bool, str]] | None = None
    #: (claim, counterexample) → (ok, message)
    recheck_counterexample: Callable[[Any, Any], tuple[bool, str]] | None = None


_KINDS: list[Kind] = []


def register(kind: Kind) -> Kind:
    """Add a kind (idempotent for the same claim class)."""
    if not any(k.claim_type is kind.claim_type for k in _KINDS):
        _KINDS.append(kind)
    return kind


def kind_of(claim: Claim) -> Kind | None:
    """The registered kind of a claim, or None (the runner's built-in chain handles it)."""
    for k in _KINDS:
        if isinstance(claim, k.claim_type):
            return k
    return None
