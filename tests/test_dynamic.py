"""Validated simulation (#20): a trajectory counterexample is REFUTED only when an
independent, error-controlled re-integration confirms it; its replay file is checked."""

from __future__ import annotations

import copy
import json
from pathlib import Path

from proofs import ch4_dynamic
from shapeverify.engine.dynamic import revalidate

ROOT = Path(__file__).resolve().parents[1]


def _committed() -> dict:
    rep = json.loads((ROOT / "reports" / "verification.json").read_text())
    return next(c for c in rep["claims"] if c["id"].startswith("4.3.1/collision-avoidance/"))


def test_prop_4_3_1_under_eq_4_8_is_refuted_by_validated_simulation() -> None:
    entry = _committed()
    assert entry["verdict"] == "REFUTED"
    cx = entry["counterexample"]
    assert cx["evidence"] == "validated simulation"
    assert cx["worst_gap"] < -1000 * cx["error_estimate"] and cx["worst_gap"] < -1e-3


def test_the_replay_re_integrates_to_the_same_violation_and_tampering_is_detected() -> None:
    claim = ch4_dynamic.claims()[0]
    recorded = _committed()["counterexample"]
    ok, msg = revalidate(claim, recorded)
    assert ok, msg
    bad = copy.deepcopy(claim)
    bad.scenario["robots"]["positions"][3][0] += 0.5  # the replay file was edited
    assert not revalidate(bad, recorded)[0]
    forged = dict(recorded, worst_gap=-5.0)  # the recorded violation was edited
    assert not revalidate(claim, forged)[0]
