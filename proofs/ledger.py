"""The whole ledger of the seed's claims, in the order of the seed."""

from __future__ import annotations

from shapeverify.engine import Claim

from . import (
    ch2_radio,
    ch2_vehicles,
    ch4_dynamic,
    ch4_extension,
    ch4_navigation,
    ch4_obstacle,
    ch4_stability,
    ch4_switching,
    ch5_analysis,
    ch5_potentials,
    regions,
)

MODULES = (
    ch2_radio,
    ch2_vehicles,
    ch4_navigation,
    ch4_switching,
    ch4_obstacle,
    ch4_dynamic,
    ch4_stability,
    ch4_extension,
    ch5_potentials,
    ch5_analysis,
    regions,
)


def all_claims() -> list[Claim]:
    """Every claim of the ledger; ids are unique."""
    out: list[Claim] = []
    for m in MODULES:
        out.extend(m.claims())
    ids = [c.id for c in out]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise RuntimeError(f"duplicate claim ids in the ledger: {sorted(dup)}")
    return out
