"""Certified branch-and-bound: certificates re-check, tampering is caught, false claims never
prove, and the certificates committed beside the report replay."""

from __future__ import annotations

import copy
import json
from fractions import Fraction
from pathlib import Path

import pytest
import sympy as sp

from shapeverify.engine import Verdict, verify
from shapeverify.engine.certified import RegionSign, branch_and_bound, check_certificate
from shapeverify.engine.packing import Packing, check_packing
from shapeverify.proofs import ledger

x, y = sp.symbols("x y", real=True)
ROOT = Path(__file__).resolve().parents[1]


def disk_claim() -> RegionSign:
    return RegionSign(
        id="disk",
        title="",
        provenance="test",
        expr=4 - x**2 - y**2,
        rel=">0",
        variables=(x, y),
        box=((-2, 2), (-2, 2)),
        constraints=(3 - x**2 - y**2,),
    )


def _leaves(node: dict) -> list[dict]:
    if "children" in node:
        return [leaf for c in node["children"] for leaf in _leaves(c)]
    return [node]


def test_certificate_proves_and_checks() -> None:
    c = disk_claim()
    cert = branch_and_bound(c, 5.0)
    assert not cert.undecided and cert.leaves > 1
    ok, msg = check_certificate(c, json.loads(json.dumps(cert.to_json())))
    assert ok, msg
    kinds = {leaf["leaf"] for leaf in _leaves(cert.to_json()["tree"])}
    assert kinds == {"sign", "outside"}
    r = verify(c)
    assert r.verdict is Verdict.PROVED


def test_tampered_certificates_are_rejected() -> None:
    c = disk_claim()
    good = branch_and_bound(c, 5.0).to_json()
    # a box removed: drop one child of the first split
    bad = copy.deepcopy(good)
    bad["tree"]["children"] = bad["tree"]["children"][:1]
    assert not check_certificate(c, bad)[0]
    # an enclosure altered
    bad = copy.deepcopy(good)
    leaf = next(lf for lf in _leaves(bad["tree"]) if lf["leaf"] == "sign")
    leaf["enclosure"] = "[1.00000000000 +/- 1.00e-12]"
    ok, msg = check_certificate(c, bad)
    assert not ok and "enclosure" in msg
    # a split moved off the midpoint
    bad = copy.deepcopy(good)
    bad["tree"]["at"] = "1/3"
    assert not check_certificate(c, bad)[0]
    # an outside leaf that is not outside
    bad = copy.deepcopy(good)
    leaf = next(lf for lf in _leaves(bad["tree"]) if lf["leaf"] == "sign")
    leaf["leaf"], leaf["constraint"] = "outside", 0
    assert not check_certificate(c, bad)[0]


def test_false_only_on_a_tiny_sub_box_is_never_proved() -> None:
    c = RegionSign(
        id="tiny",
        title="",
        provenance="test",
        expr=(x - sp.Rational(3, 10)) ** 2 + (y - sp.Rational(7, 10)) ** 2 - sp.Rational(1, 10**6),
        rel=">0",
        variables=(x, y),
        box=((0, 1), (0, 1)),
        max_boxes=20000,
    )
    r = verify(c)
    assert r.verdict in (Verdict.REFUTED, Verdict.UNKNOWN)
    if r.verdict is Verdict.REFUTED:
        px, py = (sp.Rational(r.counterexample.point[k]) for k in ("x", "y"))
        assert (px - sp.Rational(3, 10)) ** 2 + (py - sp.Rational(7, 10)) ** 2 <= sp.Rational(
            1, 10**6
        )


def test_a_disjunction_is_settled_branch_by_branch_and_never_proved_when_false() -> None:
    # max(x − 1/2, 1/2 − x, 1/x) > 0 on [−1, 1]: at x = 0 the third branch is undefined, the
    # first two cover every other point except x = 1/2, where only 1/x helps
    good = RegionSign(
        id="or", title="", provenance="test", expr=sp.Max(x - sp.Rational(1, 2),
        sp.Rational(1, 2) - x, 1 / x), rel=">0", variables=(x,), box=((-1, 1),),
    )  # fmt: skip
    r = verify(good)
    assert r.verdict is Verdict.PROVED
    cert = r.derivation.replay["certificate"]
    assert check_certificate(good, cert)[0]
    # tampering with a leaf's branch number is caught
    bad = copy.deepcopy(cert)
    node = bad["tree"]
    while "children" in node:
        node = node["children"][1]
    node["branch"] = 7
    assert not check_certificate(good, bad)[0]
    # false at x = 1/2 exactly (all branches ≤ 0 only there if 1/x is dropped): never PROVED
    false = RegionSign(
        id="or-false", title="", provenance="test", expr=sp.Max(x - sp.Rational(1, 2),
        sp.Rational(1, 2) - x), rel=">0", variables=(x,), box=((-1, 1),), max_boxes=5000,
    )  # fmt: skip
    assert verify(false).verdict is not Verdict.PROVED


def test_false_only_at_one_boundary_point_is_never_proved() -> None:
    c = RegionSign(
        id="edge",
        title="",
        provenance="test",
        expr=x * (2 - x),
        rel=">0",
        variables=(x,),
        box=((0, 1),),
        max_boxes=5000,
    )
    r = verify(c)
    assert r.verdict is not Verdict.PROVED
    assert "undecided" in r.summary or r.verdict is Verdict.REFUTED


def test_committed_certificates_replay() -> None:
    claims = {c.id: c for c in ledger.all_claims() if isinstance(c, RegionSign | Packing)}
    report = json.loads((ROOT / "reports" / "verification.json").read_text())
    n = packings = 0
    for entry in report["claims"]:
        if entry.get("certificate"):
            cert = json.loads((ROOT / "reports" / entry["certificate"]["file"]).read_text())
            c = claims[entry["id"]]
            if isinstance(c, Packing):
                ok, msg = check_packing(c, cert["angles"])
                assert len(cert["angles"]) >= c.count
                packings += 1
            else:
                ok, msg = check_certificate(c, cert)
            assert ok, f"{entry['id']}: {msg}"
            n += 1
    assert n >= 11 and packings >= 4


def _star_packing(count: int, radius: int = 2) -> Packing:
    t = sp.Symbol("t", real=True)
    r = 20 + sp.cos(5 * t)
    return Packing(
        id="test/packing", title="t", provenance="test", curve=(r * sp.cos(t), r * sp.sin(t)),
        var=t, radius=sp.Integer(radius), count=count,
    )  # fmt: skip


def test_packing_verdicts_and_tampered_certificates() -> None:
    ok = verify(_star_packing(21))
    assert ok.verdict is Verdict.PROVED and ok.derivation is not None
    angles = list(ok.derivation.replay["angles"])
    assert check_packing(_star_packing(21), angles)[0]
    # a centre moved onto its neighbour's circle, or the circles enlarged: rejected
    moved = angles.copy()
    moved[3] = str((Fraction(angles[2]) + Fraction(angles[3])) / 2)
    assert not check_packing(_star_packing(21), moved)[0]
    assert not check_packing(_star_packing(21, radius=3), angles)[0]
    # a certificate with a centre removed no longer covers 31 circles
    d = copy.deepcopy(ok.derivation)
    d.replay["angles"] = angles[:-1]
    from shapeverify.engine.recheck import recheck_derivation

    assert not recheck_derivation(_star_packing(31), d)[0]
    # more circles than L / 2d = 31.9: refuted by the length enclosure
    no = verify(_star_packing(32))
    assert no.verdict is Verdict.REFUTED and "length" in no.counterexample.explanation
    # radius 7: the procedure places 8, the length allows 9 — the 9th is undecided
    assert verify(_star_packing(8, 7)).verdict is Verdict.PROVED
    assert verify(_star_packing(9, 7)).verdict is Verdict.UNKNOWN


@pytest.mark.parametrize(
    "cid",
    [
        "4.2.2/critical-points/star5",
        "4.2.1/assumption-2/star6",
        "5.2.2/superellipse/critical-points",
        "4.2.1/assumption-3/star5",
        "4.2.1/assumption-1/fig4_10",
    ],
)
def test_seed_region_claims_prove(cid: str) -> None:
    c = next(c for c in ledger.all_claims() if c.id == cid)
    assert verify(c).verdict is Verdict.PROVED
