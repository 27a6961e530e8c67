"""Certified branch-and-bound: certificates re-check, tampering is caught, false claims never
prove, and the certificates committed beside the report replay."""

from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
import sympy as sp

from proofs import ledger
from shapeverify.engine import Verdict, verify
from shapeverify.engine.certified import RegionSign, branch_and_bound, check_certificate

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
    r = verify(c, budget=5.0)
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
    r = verify(c, budget=5.0)
    assert r.verdict in (Verdict.REFUTED, Verdict.UNKNOWN)
    if r.verdict is Verdict.REFUTED:
        px, py = (sp.Rational(r.counterexample.point[k]) for k in ("x", "y"))
        assert (px - sp.Rational(3, 10)) ** 2 + (py - sp.Rational(7, 10)) ** 2 <= sp.Rational(
            1, 10**6
        )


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
    r = verify(c, budget=3.0)
    assert r.verdict is not Verdict.PROVED
    assert "undecided" in r.summary or r.verdict is Verdict.REFUTED


def test_committed_certificates_replay() -> None:
    claims = {c.id: c for c in ledger.all_claims() if isinstance(c, RegionSign)}
    report = json.loads((ROOT / "reports" / "verification.json").read_text())
    n = 0
    for entry in report["claims"]:
        if entry.get("certificate"):
            cert = json.loads((ROOT / "reports" / entry["certificate"]["file"]).read_text())
            ok, msg = check_certificate(claims[entry["id"]], cert)
            assert ok, f"{entry['id']}: {msg}"
            n += 1
    assert n >= 7


@pytest.mark.parametrize(
    "cid",
    [
        "4.2.2/critical-points/star5",
        "4.2.1/assumption-2/star6",
        "5.2.2/superellipse/critical-points",
    ],
)
def test_seed_region_claims_prove(cid: str) -> None:
    c = next(c for c in ledger.all_claims() if c.id == cid)
    assert verify(c, budget=8.0).verdict is Verdict.PROVED
