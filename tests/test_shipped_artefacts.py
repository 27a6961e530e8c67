"""Shipped artefacts never go stale (#38): every counterexample, plan and certificate in
the repository is re-checked here, so a change that invalidates one fails the suite (the
branch-and-bound and packing certificates: tests/test_certified.py)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shapeverify.campaigns.falsify import replay
from shapeverify.planners.catalog import resolve
from shapeverify.planners.check import check_plan

ROOT = Path(__file__).resolve().parents[1]
CEX = sorted((ROOT / "reports" / "falsify").glob("cex_*.json")) + sorted(
    (ROOT / "proofs" / "data").glob("cex_*.json")
)


@pytest.mark.parametrize("path", CEX, ids=[f"{p.parent.name}/{p.name}" for p in CEX])
def test_every_shipped_counterexample_replays_bit_for_bit(path: Path) -> None:
    r = replay(path)
    body = json.loads(path.read_text())
    assert r["reproduced"], f"{path}: the violation no longer happens"
    assert r["bit_for_bit"], f"{path}: the trajectory changed; regenerate the file"
    assert r["violation"] == body["violation"]


def test_the_ledgers_copy_is_the_campaigns_file() -> None:
    a = ROOT / "proofs" / "data" / "cex_fig4_10_no_contact_seed12.json"
    b = ROOT / "reports" / "falsify" / "cex_fig4_10_no_contact_seed12.json"
    assert json.loads(a.read_text()) == json.loads(b.read_text())


def _plan_rows() -> list[dict]:
    data = json.loads((ROOT / "reports" / "planners.json").read_text())
    return [r for r in data["rows"] if r.get("plan") and r["plan"].get("robots")]


@pytest.mark.parametrize("row", _plan_rows(), ids=lambda r: f"{r['instance']}-{r['method']}")
def test_every_shipped_plan_checks_against_its_instance(row: dict) -> None:
    """The report's instance names resolve to the instances it planned (so a user can pass
    them back), and each plan passes the independent check with its stated cost."""
    inst = resolve(row["instance"])
    plan = {
        "robots": [{"waypoints": r["waypoints"]} for r in row["plan"]["robots"]],
        "cost": row["cost"],
    }
    res = check_plan(plan, inst)
    assert res["ok"], (row["instance"], row["method"], res["problems"])
