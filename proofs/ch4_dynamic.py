"""Finite-time statements of Ch. 4 decided by validated simulation (issue #20).

Prop. 4.3.1 (collision avoidance) as printed holds for the controllers of Ch. 4 "for any
initial configuration without contacts".  The falsification campaign of Fig. 4.10
(Eq. (4.8), immobile robots) found trajectories that end in a contact, shrunk to two live
robots next to three failed ones (``reports/falsify/cex_fig4_10_no_contact_seed12.json``,
vendored here as ``proofs/data/``).  The claim below is Prop. 4.3.1's conclusion on that
instance; its verdict is REFUTED only if an independent, error-controlled re-integration
(:mod:`shapeverify.engine.dynamic`) confirms the overlap beyond the integration-error
estimate.
"""

from __future__ import annotations

import json
from pathlib import Path

from shapeverify.engine import Claim
from shapeverify.engine.dynamic import Trajectory

DATA = Path(__file__).resolve().parent / "data"


def claims() -> list[Claim]:
    cex = json.loads((DATA / "cex_fig4_10_no_contact_seed12.json").read_text(encoding="utf-8"))
    t_final = float(cex["scenario"]["simulation"]["t_final"])
    return [
        Trajectory(
            id="4.3.1/collision-avoidance/eq-4.8/fig4_10-seed12",
            title="Prop. 4.3.1 under Eq. (4.8): no two robots ever touch (d_ij > 0) on the "
            "shrunk Fig. 4.10 instance of campaign seed 12 (2 live robots, 3 immobile)",
            provenance="Prop. 4.3.1 (collision avoidance) with the vorticity term of Eq. (4.8), "
            "Sec. 4.3; instance from the Fig. 4.10 falsification campaign",
            scenario=cex["scenario"],
            property="no_contact",
            t_final=t_final,
            assumptions=(
                "the instance as recorded (explicit positions, Eq. (4.8) with the corrected "
                "σ₋, β0 at the immobile robot and N̄ with d_ik)",
                f"horizon [0, {t_final:g}]",
            ),
            note="The contact is reached in finite time, so one validated trajectory refutes "
            "the proposition for Eq. (4.8); the vorticity term pushes a live robot into a "
            "neighbour that the priority modulation slows too late.",
        )
    ]
