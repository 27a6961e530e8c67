"""The engine as a chain of strategies (:class:`~.base.Strategy`: accepts, run, recheck).

:data:`CHAIN` is tried in order; the first strategy that returns a result decides the
claim, and a claim no strategy decides is UNKNOWN with every attempt listed.  Each claim
family meets its strategies in this order:

* composed statements — decided from their steps (:mod:`.kinds`);
* region sign claims — the exact sign proof and z3 (with ``exact_first``), the certified
  branch-and-bound, then (with ``exact_first``) the counterexample search;
* registered kinds (trajectories, critical points, equilibria, packings, statistics,
  computed values) — their own strategy (:mod:`.kinds`);
* limits — sympy's Gruntz limit (:mod:`.limit`);
* identities and sign claims — a quick counterexample look, the exact rewriting or sign
  proof, then the full search; PSD claims — the certificate, the minors, the search;
  zero sets — the factorisation.

Every PROVED goes through the independent re-check of its derivation and every REFUTED
through that of its counterexample (:mod:`shapeverify.engine.recheck`), named by the
strategy's ``recheck``.  Like cvxpy's reductions, a new strategy is one module with one
object, inserted in :data:`CHAIN`.
"""

from __future__ import annotations

from collections.abc import Callable

from ..claims import Claim
from ..verdict import Result, Verdict
from .base import Context, ProofStrategy, SearchStrategy, Strategy
from .bnb import BRANCH_AND_BOUND, DECIDED_BOXES
from .decision import DECISION
from .kinds import COMPOSED, REGISTERED_KIND
from .limit import LIMIT, limit_witness
from .psd import PSD_CERTIFICATE, PSD_MINORS
from .rewrite import REWRITE, REWRITE_SPLIT
from .search import QUICK_SEARCH, REGION_SEARCH, SEARCH
from .sign import REGION_SIGN, SIGN
from .zeroset import ZEROSET

#: the strategies in the order they are tried (see the module docstring)
CHAIN: tuple[Strategy, ...] = (
    COMPOSED,
    REGION_SIGN,
    DECISION,
    BRANCH_AND_BOUND,
    REGION_SEARCH,
    REGISTERED_KIND,
    LIMIT,
    QUICK_SEARCH,
    REWRITE_SPLIT,
    REWRITE,
    SIGN,
    PSD_CERTIFICATE,
    PSD_MINORS,
    ZEROSET,
    SEARCH,
)


def run_chain(
    claim: Claim,
    budget: float,
    seed: int,
    verify: Callable[..., Result],
    chain: tuple[Strategy, ...] = CHAIN,
) -> Result:
    """Try the strategies that accept ``claim`` in order; UNKNOWN if none decides it."""
    ctx = Context(claim, budget, seed, verify)
    for strategy in chain:
        if strategy.accepts(claim) and (res := strategy.run(ctx)) is not None:
            return res
    return ctx.done(Verdict.UNKNOWN, f"not decided ({ctx.tried() or 'nothing applies'}){ctx.hint}")


def strategies_for(claim: Claim, chain: tuple[Strategy, ...] = CHAIN) -> list[str]:
    """The names of the strategies that accept ``claim``, in the order they run."""
    return [s.name for s in chain if s.accepts(claim)]


__all__ = [
    "CHAIN",
    "DECIDED_BOXES",
    "Context",
    "ProofStrategy",
    "SearchStrategy",
    "Strategy",
    "limit_witness",
    "run_chain",
    "strategies_for",
]
