"""shapeverify: verify, simulate and ship decentralized multi-robot controllers.

The symbolic model (:mod:`shapeverify.model.boundaries`, :mod:`shapeverify.model.navigation`)
is the single source of truth; the proof engine (:mod:`shapeverify.engine`)
checks the seed's claims on it.
"""

__version__ = "0.1.0"
