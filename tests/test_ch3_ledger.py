"""Chapter 3 in the ledger (#20): exact computations with replayable evidence, and a
refutation whose witness plans the independent plan check re-verifies."""

from __future__ import annotations

import copy

from shapeverify.engine import Verdict, verify_all
from shapeverify.engine.computed import recheck_proof, run
from shapeverify.proofs import ch3_exploration


def test_chapter_3_statements_have_verdicts() -> None:
    res = {r.claim.id: r for r in verify_all(ch3_exploration.claims(), seed=1)}
    assert res["3.1.2/algorithm-1/open-path-TSP"].verdict is Verdict.PROVED
    assert res["3.1.2/G3-example-optimum"].verdict is Verdict.PROVED
    assert res["3.1.3/MOUT-published-sequence-covers"].verdict is Verdict.PROVED
    g = res["3.1.3/greedy-within-10-percent"]
    assert g.verdict is Verdict.REFUTED
    w = g.counterexample.extra["witness"]
    assert ch3_exploration.check_greedy_witness(w)[0]
    forged = copy.deepcopy(w)
    forged["better"]["cost"] = forged["better"]["cost"] / 2  # the recorded cost was edited
    assert not ch3_exploration.check_greedy_witness(forged)[0]


def test_a_proof_replays_only_with_the_same_evidence() -> None:
    c = next(c for c in ch3_exploration.claims() if c.id == "3.1.2/algorithm-2/G3-vertices")
    d = run(c)["digest"]
    assert recheck_proof(c, d)[0]
    assert not recheck_proof(c, "0" * 16)[0]
