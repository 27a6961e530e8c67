"""Pair flows of the exploration MILP (planners/milp_pairs.py): every one of them keeps
the optimum (checked against brute force with all of them at once), the separation finds
the MOUT root LP's violated pair, and one pair flow closes that root gap."""

from __future__ import annotations

import itertools
from dataclasses import replace

import highspy
import numpy as np
import pytest
from test_planners import brute_force, own_rule_optimum, tiny

from shapeverify.planners.exploration import build
from shapeverify.planners.instances import mout
from shapeverify.planners.lp_form import LinearForm, highs_lp
from shapeverify.planners.milp_flow import build_model, flow_milp, strengthen
from shapeverify.planners.milp_lp import linear_form
from shapeverify.planners.milp_pairs import max_flow
from shapeverify.planners.solve import solve

GUARD_S = 120.0  # a wall-clock guard far above what these take


def _solve(L: LinearForm, integer: bool) -> tuple[float, np.ndarray]:
    """min cᵀw over L by HiGHS directly (simplex, or its MILP with zero gap)."""
    lp = highs_lp(L)
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", GUARD_S)
    if integer:
        kinds = [highspy.HighsVarType.kInteger] * L.n_int
        kinds += [highspy.HighsVarType.kContinuous] * (len(L.c) - L.n_int)
        lp.integrality_ = kinds
        h.setOptionValue("mip_rel_gap", 0.0)
        h.setOptionValue("mip_abs_gap", 0.0)
    h.passModel(lp)
    h.run()
    assert h.modelStatusToString(h.getModelStatus()) == "Optimal"
    return float(h.getInfo().objective_function_value), np.asarray(h.getSolution().col_value)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("k", [2, 3])
@pytest.mark.parametrize("rule", ["open", "set", "own"])
def test_all_pair_flows_at_once_keep_the_brute_force_optimum(seed: int, k: int, rule: str) -> None:
    """The pair rows are valid: with a pair flow for *every* pair of pairs (and no single
    commodity) the MILP's optimum is still the brute-force one, and the optimal walk
    carries a full unit in every pair's layered graph."""
    inst = tiny(seed, k, back=rule != "open", pairs=4, rule="set" if rule == "open" else rule)
    g = build(inst)
    truth = own_rule_optimum(inst) if rule == "own" else brute_force(g)
    m = build_model(g)
    every = list(itertools.combinations(range(len(m.covers)), 2))
    assert every, "the instance must leave at least two pairs to pair"
    strong = replace(m, commodities=[], pairs=every)
    value, w = _solve(linear_form(strong), integer=True)
    assert value == pytest.approx(truth, rel=1e-9)
    x = np.round(w[: len(m.tail)])
    for t, u in every:
        assert max_flow(m, x, t, u) == pytest.approx(1.0, abs=1e-7)
    lp, _ = _solve(linear_form(strong), integer=False)
    assert lp <= truth * (1 + 1e-9)


def test_one_pair_flow_closes_the_mout_root_gap() -> None:
    """MOUT |L1| = 14: the root LP is two half-walks (a pair's max flow 0.5); the pair flow
    that separation adds lifts the LP from 4 % below the optimum to it."""
    g = build(mout(14))
    opt = solve(g, "dp", time_limit=GUARD_S)
    assert opt.status == "optimal"
    m = build_model(g)
    plain, _ = _solve(linear_form(m), integer=False)
    strong_m, added = strengthen(m, limit=1)
    assert len(added) == 1 and added[0][0] <= 0.75  # measured: 0.5 (two half-walks)
    assert strong_m.pairs == [(added[0][1], added[0][2])]
    assert set(strong_m.pairs[0]).isdisjoint(strong_m.commodities)  # subsumed, dropped
    strong, _ = _solve(linear_form(strong_m), integer=False)
    assert plain < 0.97 * opt.cost
    assert strong >= opt.cost * (1 - 1e-3)  # measured: the optimum itself
    assert strong <= opt.cost * (1 + 1e-9)


def test_flow_milp_reports_its_pair_flows_and_the_plain_model_still_proves() -> None:
    g = build(mout(12))
    opt = solve(g, "dp", time_limit=GUARD_S).cost
    with_pairs = flow_milp(g, GUARD_S)
    plain = flow_milp(g, GUARD_S, pair_flows=0)
    assert with_pairs.status == plain.status == "optimal"
    assert with_pairs.cost == pytest.approx(opt, rel=1e-9)
    assert plain.cost == pytest.approx(opt, rel=1e-9)
    assert with_pairs.details["pair_flows"] >= 1 and plain.details["pair_flows"] == 0
    assert plain.details["pair_flows_added"] == []
