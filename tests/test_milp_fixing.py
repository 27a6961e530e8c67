"""Reduced-cost fixing of the flow MILP against an incumbent (planners/milp_fixing.py): it
never loses a plan cheaper than the incumbent — checked against brute force with the
optimum, a poor heuristic and a plan far above as incumbents, with and without a cost
granularity — triple flows keep the optimum, and the geometric roadmap whose MILP took
20 s is reduced to a few dozen arcs."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest
from test_milp_pairs import _solve
from test_planners import brute_force, own_rule_optimum, tiny

from shapeverify.planners import exact, heuristics
from shapeverify.planners.exploration import build
from shapeverify.planners.instances import random_instance
from shapeverify.planners.milp_fixing import cost_step
from shapeverify.planners.milp_flow import build_model, flow_milp
from shapeverify.planners.milp_lp import linear_form
from shapeverify.planners.milp_pairs import layered, max_flow
from shapeverify.planners.plan import Plan, covers_all, plan_cost

GUARD_S = 120.0  # a wall-clock guard far above what these take


def _plan(g, seq: list[int], method: str) -> Plan:  # type: ignore[no-untyped-def]
    return Plan(method, seq, plan_cost(g, seq), "heuristic", None, 0.0, {})


def _far_plan(g) -> Plan:  # type: ignore[no-untyped-def]
    """A covering plan well above the optimum: greedy, then a detour to every
    configuration that measures anything, in index order."""
    seq = list(heuristics.greedy(g).sequence)
    seq += [c for c in range(len(g.configs)) if g.cover[c] and c != seq[-1]][:6]
    return _plan(g, seq, "far")


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("k", [2, 3])
@pytest.mark.parametrize("rule", ["open", "set", "own"])
@pytest.mark.parametrize("cost", ["euclidean", "hops"])
def test_fixing_against_any_incumbent_keeps_the_brute_force_optimum(
    seed: int, k: int, rule: str, cost: str
) -> None:
    """With the optimum, the greedy plan or a far costlier plan as incumbent, the flow
    MILP (fixing, set flows, reduced MILP) proves the brute-force optimum; hop costs have
    a granularity of 1, so there a plan is proven as soon as the bound passes cost − 1."""
    inst = replace(
        tiny(seed, k, back=rule != "open", pairs=4, rule="set" if rule == "open" else rule),
        cost=cost,
    )
    g = build(inst)
    truth = own_rule_optimum(inst) if rule == "own" else brute_force(g)
    opt = exact.solve_dp(g, time_limit=GUARD_S)
    assert opt.cost == pytest.approx(truth, rel=1e-9)
    for inc in (opt, heuristics.greedy(g), _far_plan(g)):
        p = flow_milp(g, GUARD_S, incumbent=inc)
        assert p.status == "optimal", (inc.method, p.details)
        assert p.cost == pytest.approx(truth, rel=1e-9), (inc.method, p.cost, truth)
        assert covers_all(g, p.sequence) and plan_cost(g, p.sequence) == pytest.approx(p.cost)
        assert p.lower_bound is not None and p.lower_bound <= truth * (1 + 1e-9)
        if cost == "hops":
            assert p.details["fixing"]["cost_step"] >= 1.0


def test_all_triple_flows_at_once_keep_the_brute_force_optimum() -> None:
    """The set-flow rows for three pairs are valid: with one for every triple (and no
    single commodity) the MILP's optimum is the brute-force one, and the optimal walk
    carries a full unit in every triple's layered graph."""
    for seed, k, back in [(0, 3, False), (1, 2, True), (2, 3, True), (3, 3, False)]:
        g = build(tiny(seed, k, back=back, pairs=4))
        truth = brute_force(g)
        m = build_model(g)
        every = list(itertools.combinations(range(len(m.covers)), 3))
        assert every
        strong = replace(m, commodities=[], pairs=every)
        value, w = _solve(linear_form(strong), integer=True)
        assert value == pytest.approx(truth, rel=1e-9)
        x = np.round(w[: len(m.tail)])
        for P in every:
            assert max_flow(m, x, *P) == pytest.approx(1.0, abs=1e-7)


def test_a_pair_flow_is_the_three_layer_graph_and_sets_need_two_pairs() -> None:
    g = build(tiny(4, 3, pairs=4))
    m = build_model(g)
    lay = layered(m, 0, 1)
    assert lay.layers == 3 and lay.in_row.max() < 3 * m.nodes
    tri = layered(m, 0, 1, 2)
    assert tri.layers == 7 and len(tri.arc) > len(lay.arc)
    with pytest.raises(ValueError, match="two or more distinct"):
        layered(m, 1)
    with pytest.raises(ValueError, match="two or more distinct"):
        layered(m, 1, 1)


def test_cost_step_is_the_common_divisor_of_integer_costs_only() -> None:
    assert cost_step(np.array([[0.0, 10.0], [20.0, 30.0]])) == 10.0
    assert cost_step(np.array([[0.0, 3.0], [4.0, 0.0]])) == 1.0
    assert cost_step(np.array([[0.0, 1.5], [3.0, 0.0]])) == 0.0
    assert cost_step(np.array([[0.0, 10.0 + 1e-12]])) == 0.0  # not exactly integral
    assert cost_step(np.zeros((2, 2))) == 0.0


def test_the_geometric_twelve_node_roadmap_is_reduced_and_proven() -> None:
    """Seed 12: the root LP is 265.64 against the optimum 268.96; with the optimum as
    incumbent the triple rounds lift the bound to it and fixing leaves under 60 of the
    825 arcs (measured: 38), whose MILP proves that nothing is cheaper."""
    g = build(random_instance("geometric", 12, 3, pairs=12, seed=12))
    opt = exact.solve_dp(g, time_limit=GUARD_S)
    assert opt.status == "optimal"
    assert len(build_model(g).tail) == 825
    p = flow_milp(g, GUARD_S, incumbent=opt)
    assert p.status == "optimal" and p.cost == pytest.approx(opt.cost, rel=1e-9)
    fx = p.details["fixing"]
    assert fx["arcs_before"] == 825 and p.details["arcs"] < 60
    assert any(r.get("sets_added") for r in fx["rounds"])
    assert fx["rounds"][0]["bound"] < 0.99 * opt.cost  # the root LP alone is 1.2 % below
    assert fx["lp_bound"] <= opt.cost * (1 + 1e-9)  # a proven bound never passes the optimum
    assert fx["lp_bound"] >= opt.cost * (1 - 1e-6)  # the rounds lifted it to the optimum


def test_the_lp_bound_with_a_cost_step_proves_a_grid_incumbent() -> None:
    """Grid roadmaps have move costs in multiples of 10: the root LP bound 152.05 proves
    the incumbent 160 optimal (no plan costs 150 or less), without a MILP."""
    g = build(random_instance("grid", 12, 3, pairs=12, seed=12))
    opt = exact.solve_dp(g, time_limit=GUARD_S)
    p = flow_milp(g, GUARD_S, incumbent=opt)
    assert p.status == "optimal" and p.cost == opt.cost == pytest.approx(160.0)
    assert p.details["fixing"]["cost_step"] == 10.0
    assert "LP bound" in p.details["proof"]
    # grid 10: a costlier incumbent is not proven by the bound; the MILP finds the optimum
    g = build(random_instance("grid", 10, 3, pairs=10, seed=10))
    opt = exact.solve_dp(g, time_limit=GUARD_S)
    worse = _far_plan(g)
    assert worse.cost > opt.cost + 10
    q = flow_milp(g, GUARD_S, incumbent=worse)
    assert q.status == "optimal" and q.cost == pytest.approx(opt.cost) == 120.0
    assert "proof" not in q.details and q.sequence != worse.sequence
