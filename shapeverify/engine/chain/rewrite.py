"""Identities by rewriting (:func:`~shapeverify.engine.strategies.prove_identity`): the
rewriting pipelines down to exactly 0, first with the claim's unspecified functions of
plain symbols split off (``rewrite-split``), then as written (``rewrite``)."""

from __future__ import annotations

from ..claims import Claim, Identity
from ..strategies import prove_identity, prove_identity_split, split_atoms
from .base import ProofStrategy
from .predicates import identity


def _splittable(claim: Claim) -> bool:
    return isinstance(claim, Identity) and bool(split_atoms(claim.expr))


REWRITE_SPLIT = ProofStrategy("rewrite-split", prove_identity_split, _splittable)
REWRITE = ProofStrategy("rewrite", prove_identity, identity)
