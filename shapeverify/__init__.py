"""shapeverify: verify, simulate and ship decentralized multi-robot controllers.

The symbolic model (:mod:`shapeverify.model.boundaries`, :mod:`shapeverify.model.navigation`)
is the single source of truth; the proof engine (:mod:`shapeverify.engine`) checks the
seed's claims on it.  The main entry points are re-exported here from
:mod:`shapeverify.api` (imported on first use, so ``import shapeverify`` stays light):

>>> import shapeverify as sv
>>> sv.load_scenario("fig4_8").meta.name
'fig4_8'
"""

from __future__ import annotations

from typing import Any

from ._version import __version__

__all__ = [
    "__version__",
    "check_claims",
    "check_plan",
    "circle",
    "codegen",
    "ellipse",
    "load_scenario",
    "plan",
    "plot",
    "scenario",
    "simulate",
    "star",
    "superellipse",
    "verify_identity",
]


def __getattr__(name: str) -> Any:
    if name in __all__ and name != "__version__":
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'shapeverify' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
