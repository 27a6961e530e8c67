"""The shipped example instance (``examples/warehouse.json``, string node ids, Euclidean
costs, k = 2): two independent exact methods prove the same optimum, the independent plan
checker accepts the plan, and no heuristic beats the proven optimum."""

from __future__ import annotations

from pathlib import Path

import pytest

from shapeverify.planners.check import check_plan
from shapeverify.planners.exploration import build
from shapeverify.planners.instance import load
from shapeverify.planners.solve import solve

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "warehouse.json"


def test_example_instance_optimum_is_proved_twice_and_checks():
    inst = load(EXAMPLE)
    g = build(inst)
    a = solve(g, "exact")
    m = solve(g, "milp", solver="highs")
    assert a.status == "optimal" and m.status == "optimal"
    assert a.cost == pytest.approx(62.0) and m.cost == pytest.approx(a.cost)
    rep = check_plan(a.to_json(g), inst)
    assert rep["ok"], rep
    assert rep["cost"] == pytest.approx(a.cost)
    for method in ("greedy", "tsp-christofides", "tsp-ortools"):
        h = solve(g, method)
        assert check_plan(h.to_json(g), inst)["ok"]
        assert h.cost >= a.cost - 1e-9
