"""Zero sets: expr = factor^m · w / d with w and d of strict sign
(:func:`~shapeverify.engine.strategies.prove_zeroset`)."""

from __future__ import annotations

from ..strategies import prove_zeroset
from .base import ProofStrategy
from .predicates import zeroset

ZEROSET = ProofStrategy("zeroset", prove_zeroset, zeroset)
