"""Sign claims exactly (:func:`~shapeverify.engine.strategies.prove_sign`): one fraction,
transcendental atoms over-approximated by signed symbols, every factor's sign decided.

The same procedure is run at two places of the chain: for box sign claims after the
quick counterexample look, and for region claims that ask for it (``exact_first``) before
the decision procedure."""

from __future__ import annotations

from ..strategies import prove_sign
from .base import ProofStrategy
from .predicates import plain_sign, region_exact_first

SIGN = ProofStrategy("sign", prove_sign, plain_sign)
REGION_SIGN = ProofStrategy("sign", prove_sign, region_exact_first)
