"""Counterexample searches, each REFUTED only after the exact re-check of its point.

* ``quick-search`` — a cheap first look (40 points, one round) before the exact
  strategies of an identity or sign claim: false claims are common (literal forms of the
  seed) and exact rewriting of a nonzero expression is the slow path.
* ``search`` — the seeded, work-budgeted search after the exact strategies (identity,
  sign, PSD; and region claims with ``exact_first`` after the branch-and-bound).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ..claims import PSD, Claim
from ..search import search_psd, search_scalar
from .base import SearchStrategy
from .predicates import region_exact_first, scalar, searchable


class Search(SearchStrategy):
    """The full search; PSD claims get the eigenvalue search."""

    def searcher_for(self, claim: Claim) -> Callable[..., Any]:
        return search_psd if isinstance(claim, PSD) else search_scalar


QUICK_SEARCH = SearchStrategy("quick-search", search_scalar, scalar, (40, 1, 1), quiet_miss=True)
SEARCH = Search("search", search_scalar, searchable)
REGION_SEARCH = SearchStrategy("search", search_scalar, region_exact_first)
