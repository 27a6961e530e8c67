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
    return validated_claims() + statistical_claims()


def validated_claims() -> list[Claim]:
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


#: the Fig. 4.10 campaign (1000 seeded instances of Eq. (4.8)), vendored from
#: reports/falsify/falsify_fig4_10.json (commit 8cc169a, `shapeverify falsify fig4_10
#: --instances 1000`), pinned by its digest
CAMPAIGN = DATA / "campaign_fig4_10.json"
CAMPAIGN_SHA256 = "ae648294f70d19ba3a48b9a3cbef2679a952723c781700a1efd85f95db039762"


def statistical_claims() -> list[Claim]:
    """Prop. 4.3.5's asymptotic conclusions with the campaign's figures (UNKNOWN)."""
    from shapeverify.engine.statistical import Statistical

    common = {
        "data": CAMPAIGN,
        "sha256": CAMPAIGN_SHA256,
        "where": {"failed": 1},
        "provenance": "Prop. 4.3.5 (M = 1); the Fig. 4.10 falsification campaign, "
        "proofs/data/campaign_fig4_10.json",
        "thesis_statement": "Prop. 4.3.5 (statistical evidence)",
    }
    return [
        Statistical(
            id="4.3.5/statistical/converges/fig4_10-M=1",
            title="Prop. 4.3.5: under Eq. (4.8) with one immobile robot (M = 1) the team "
            "converges asymptotically to ∂S — the campaign's runs with M = 1",
            property="converges",
            statement="Prop. 4.3.5: convergence to ∂S under Eq. (4.8), M = 1",
            note="'converges' is checked at the horizon (every robot within 1 of ∂S); the "
            "campaign's starts are random in an annulus outside S, as the proposition "
            "assumes (s(q_i⁰) > s0). The campaign's shrunk observation (seed 0) is a "
            "single robot 1.02 from ∂S at t = 300: a run unconverged at the horizon is no "
            "evidence of a limit off ∂S.",
            **common,
        ),
        Statistical(
            id="4.3.5/statistical/no-deadlock/fig4_10-M=1",
            title="Prop. 4.3.5: no robot comes to rest off ∂S (no deadlock) — the campaign's "
            "runs with M = 1",
            property="no_deadlock",
            statement="Prop. 4.3.5: no deadlock under Eq. (4.8), M = 1",
            **common,
        ),
    ]
