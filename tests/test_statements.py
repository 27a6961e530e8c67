"""The thesis's statements as claims (#20): Lemma 5.3.1 as printed is REFUTED by an exact
equilibrium that an independent fraction-arithmetic checker replays; tampering with the
witness is detected; the corrected reading and the g = 0 case are PROVED."""

from __future__ import annotations

import copy

from proofs.ch5_statements import check_equilibrium_witness, claims, lemma_as_printed
from shapeverify.engine import verify


def test_lemma_5_3_1_witness_replays_exactly():
    out = lemma_as_printed()
    assert out["holds"] is False
    w = out["witness"]
    ok, msg = check_equilibrium_witness(w)
    assert ok, msg
    assert w["u_1"] == ["0", "0"] and w["grad_1_phiS"] == ["1/256", "0"]


def test_tampered_witness_is_rejected():
    w = lemma_as_printed()["witness"]
    for key, value in (("R", "2"), ("R", "1023/511"), ("k", 3), ("v", ["0", "1", "0", "0"])):
        bad = copy.deepcopy(w)
        bad[key] = value
        ok, _ = check_equilibrium_witness(bad)
        assert not ok, (key, value)
    bad = copy.deepcopy(w)
    bad["q2"] = ["-3", "0"]
    assert not check_equilibrium_witness(bad)[0]


def test_lemma_5_3_1_verdicts():
    got = {c.id: verify(c, seed=0).verdict.name for c in claims()}
    assert got["5.3.1/statement/as-printed"] == "REFUTED"
    assert got["5.3.1/statement/corrected/N=2"] == "PROVED"
    assert got["5.3.1/statement/no-pairs/N=3"] == "PROVED"
