"""The thesis's statements as claims (#20): Lemma 5.3.1 as printed is REFUTED by an exact
equilibrium that an independent fraction-arithmetic checker replays; tampering with the
witness is detected; the corrected reading and the g = 0 case are PROVED."""

from __future__ import annotations

import copy

from shapeverify.engine import verify
from shapeverify.proofs.ch5_statements import check_equilibrium_witness, claims, lemma_as_printed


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


def _claims_for_composition():
    import sympy as sp

    from shapeverify.engine import Identity, Sign
    from shapeverify.engine.composed import Composed

    x = sp.Symbol("x", real=True)
    good = Identity(id="good", title="t", provenance="-", expr=sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)
    bad = Sign(id="bad", title="t", provenance="-", expr=x, rel=">0")

    def comp(cid, steps):
        return Composed(id=cid, title=cid, provenance="-", steps=steps, argument="a ∧ b ⇒ c")

    return good, bad, comp


def test_composed_claims_follow_their_steps_and_never_refute():
    from shapeverify.engine import verify, verify_all

    good, bad, comp = _claims_for_composition()
    both = comp("both-good", ("good",))
    with_bad = comp("with-bad", ("good", "bad"))
    missing = comp("missing", ("good", "absent"))
    got = {r.claim.id: r for r in verify_all([good, bad, both, with_bad, missing], seed=0)}
    assert got["bad"].verdict.name == "REFUTED"
    assert got["both-good"].verdict.name == "PROVED"
    assert "composed" in got["both-good"].evidence
    assert got["with-bad"].verdict.name == "UNKNOWN" and "bad (REFUTED)" in got["with-bad"].summary
    assert got["missing"].verdict.name == "UNKNOWN" and "absent" in got["missing"].summary
    assert verify(both).verdict.name == "UNKNOWN"  # alone, without its steps


def test_prop_4_3_3_is_composed_from_proved_steps():
    from shapeverify.engine import verify_all
    from shapeverify.proofs import ledger

    want = {"4.3.3/statement/star5"}
    claims = ledger.all_claims()
    comp = next(c for c in claims if c.id in want)
    run = [c for c in claims if c.id in want or c.id in comp.steps]
    got = {r.claim.id: r for r in verify_all(run, seed=20261212, jobs=1)}
    r = got["4.3.3/statement/star5"]
    assert r.verdict.name == "PROVED", r.summary
    assert [s.op for s in r.derivation.steps] == [f"step {s}" for s in comp.steps]


def test_a_gap_keeps_a_composed_statement_unknown():
    from shapeverify.engine import verify_all
    from shapeverify.engine.composed import Composed

    good, _, _ = _claims_for_composition()
    gap = Composed(id="gap", title="t", provenance="-", steps=("good",), argument="a ⇒ b",
                   gaps=("b needs a nonsmooth LaSalle argument",))  # fmt: skip
    r = {x.claim.id: x for x in verify_all([good, gap], seed=0)}["gap"]
    assert r.verdict.name == "UNKNOWN" and "nonsmooth LaSalle" in r.summary


def test_prop_5_3_5_refuted_by_a_certified_stable_equilibrium() -> None:
    """#20 *certified*: a Krawczyk box holding a unique equilibrium, its Hessian positive
    definite on the box, the robots off ∂S; the re-check repeats it from the recorded box
    and a tampered box fails."""
    from fractions import Fraction

    from shapeverify.engine import Verdict, verify
    from shapeverify.engine.recheck import recheck_counterexample
    from shapeverify.proofs.ch5_statements import equilibrium_statements

    (claim,) = equilibrium_statements()
    r = verify(claim)
    assert r.verdict is Verdict.REFUTED
    assert "Krawczyk" in r.evidence
    cx = r.counterexample
    assert float(Fraction(cx.point["x_1"])) > 3 and float(Fraction(cx.point["x_2"])) < -3
    assert recheck_counterexample(claim, cx)[0]
    # tampering with the recorded box: moved by 10⁻⁶, it holds no equilibrium
    bad = type(cx)(**{**cx.__dict__, "point": {**cx.point, "x_1": str(
        Fraction(cx.point["x_1"]) + Fraction(1, 10**6))}})  # fmt: skip
    assert not recheck_counterexample(claim, bad)[0]
    # the Newton search from the robots *on* ∂S at the minor axis finds no stable
    # equilibrium there (the robots 4 apart are pushed along the boundary): never PROVED
    from dataclasses import replace

    other = replace(claim, guesses=((0.0, 2.0, 0.0, -2.0),))
    assert verify(other).verdict is not Verdict.PROVED


def test_statistical_evidence_is_recounted_and_tamper_evident(tmp_path) -> None:
    """#20 *statistical*: the figures come from the campaign's rows (not its summary), the
    verdict stays UNKNOWN, and a changed campaign file contributes nothing."""
    import json
    from dataclasses import replace

    from shapeverify.engine import Verdict, verify
    from shapeverify.engine.statistical import figures, wilson
    from shapeverify.proofs.ch4_dynamic import statistical_claims

    conv = statistical_claims()[0]
    f = figures(conv)
    rows = json.loads(conv.data.read_text())["rows"]
    m1 = [r for r in rows if r["failed"] == 1]
    ok = [r for r in m1 if all(v["property"] != "converges" for v in r["violations"])]
    assert (f["runs"], f["held"]) == (len(m1), len(ok)) == (243, 23)
    r = verify(conv)
    assert r.verdict is Verdict.UNKNOWN and "23 of 243" in r.summary
    lo, hi = wilson(23, 243)
    assert lo < 23 / 243 < hi and abs(lo - 0.064) < 0.002 and abs(hi - 0.138) < 0.002
    # tampering: one run's violation removed; the digest no longer matches
    d = json.loads(conv.data.read_text())
    d["rows"][0]["violations"] = []
    bad = tmp_path / "campaign.json"
    bad.write_text(json.dumps(d))
    r2 = verify(replace(conv, data=bad))
    assert r2.verdict is Verdict.UNKNOWN
    assert "does not match its recorded SHA-256" in r2.summary
    assert r2.evidence == "none (UNKNOWN)"


def test_algorithm_4_property_refuted_by_a_seeded_run_that_replays() -> None:
    """#20 Chapter 3: a mission property violated in one seeded run is REFUTED; the re-check
    runs that seed again; a wrong seed or a different violation fails it."""
    from dataclasses import replace

    from shapeverify.engine import Verdict, verify
    from shapeverify.engine.recheck import recheck_counterexample
    from shapeverify.proofs.ch3_links import claims

    by_id = {c.id: c for c in claims()}
    c = by_id["3.2/algorithm-4/perimeter_rate_fig3_16/below_min_bounded"]
    r = verify(c)
    assert r.verdict is Verdict.REFUTED
    cx = r.counterexample
    assert cx.point == {"seed": "6"} and cx.extra["violation"]["robot"] == "r3"
    assert recheck_counterexample(c, cx)[0]
    assert not recheck_counterexample(c, replace(cx, point={"seed": "0"}))[0]
    assert not recheck_counterexample(
        c, replace(cx, extra={**cx.extra, "violation": {**cx.extra["violation"], "to": 1.0}})
    )[0]
    # fewer runs (seeds 0–5) see no violation: UNKNOWN with the share, never PROVED
    r2 = verify(replace(c, runs=6))
    assert r2.verdict is Verdict.UNKNOWN and "6 of 6" in r2.summary
