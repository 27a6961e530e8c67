"""Algorithm 4 (Sec. 3.2, reactive link maintenance) in the ledger (issue #20).

The properties that the mission checks test (:mod:`shapeverify.links.checks`), each on
the shipped missions it applies to, as :class:`~shapeverify.links.claims.MissionProperty`
claims: REFUTED by a seeded run that replays exactly, otherwise UNKNOWN with the share of
runs that held (a campaign is evidence, never a proof).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

from shapeverify.engine import Claim
from shapeverify.links.checks import CHECKS, applicable
from shapeverify.links.claims import MissionProperty
from shapeverify.links.mission import load_mission

MISSIONS = Path(str(resources.files("shapeverify") / "missions"))
#: seeded repetitions per mission and property (their seeds are 0 … RUNS − 1)
RUNS = 8
#: the missions in the ledger: every shipped one but the truck variant of mout_recon (the
#: same Algorithm 4 with a different vehicle model, four times the cost per run)
SKIP = {"mout_recon_trucks"}


def claims() -> list[Claim]:
    out: list[Claim] = []
    for p in sorted(MISSIONS.glob("*.toml")):
        if p.stem in SKIP:
            continue
        m = load_mission(p)
        for prop in applicable(m):
            out.append(
                MissionProperty(
                    id=f"3.2/algorithm-4/{p.stem}/{prop}",
                    title=f"Algorithm 4 on {p.stem}: {CHECKS[prop][0]}",
                    provenance=f"Sec. 3.2, Algorithm 4; mission shapeverify/missions/{p.name}",
                    mission=p,
                    property=prop,
                    runs=RUNS,
                    seed0=0,
                    assumptions=(f"{RUNS} seeded runs (seeds 0–{RUNS - 1}) of the mission",),
                )
            )
    return out
