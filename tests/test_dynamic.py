"""Validated simulation (#20): a trajectory counterexample is REFUTED only when an
independent, error-controlled re-integration confirms it; its replay file is checked."""

from __future__ import annotations

import copy
import json
from pathlib import Path

from shapeverify.engine.dynamic import revalidate
from shapeverify.proofs import ch4_dynamic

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


def test_a_fresh_validation_refutes_with_a_margin_rounding_cannot_move() -> None:
    """The two re-integrations agree far below the violation (at rtol 1e-8 they did not:
    the margin was 565x, and a 1e-15 change of the law's rounding moved it)."""
    from shapeverify.engine.dynamic import validate

    ev = validate(ch4_dynamic.claims()[0])
    assert ev["refuted"], ev
    assert ev["worst_gap"] < -1e5 * ev["error_estimate"], ev
    assert 54.0 < ev["t_first_contact"] < 54.1 and ev["pair_worst"] == [3, 4]


def test_a_non_finite_gap_gives_no_verdict(monkeypatch) -> None:
    """Fail closed: a NaN gap (a NaN the integrator accepted) is an error, not a contact."""
    import numpy as np
    import pytest

    from shapeverify.engine import dynamic

    real = dynamic._all_pairs_gap
    calls = {"n": 0}

    def gap(P: np.ndarray, r: np.ndarray):
        calls["n"] += 1
        g, pr = real(P, r)
        return (float("nan") if calls["n"] == 100 else g), pr

    monkeypatch.setattr(dynamic, "_all_pairs_gap", gap)
    with pytest.raises(ValueError, match="finite"):
        dynamic.integrate(ch4_dynamic.claims()[0], dynamic.TOLERANCES[0])
