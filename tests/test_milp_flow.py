"""#22: the multi-commodity-flow MILP through cvxpy (HiGHS, SCIP) proves the exploration
problem's optimum independently of the A*, under every return rule, and says so honestly
when it stops early."""

from __future__ import annotations

import numpy as np
import pytest
from test_planners import brute_force, own_rule_optimum, tiny

from shapeverify.planners.check import check_plan
from shapeverify.planners.errors import PlannerError
from shapeverify.planners.exploration import build
from shapeverify.planners.instances import mout, random_instance
from shapeverify.planners.lp_form import safe_bound
from shapeverify.planners.milp_flow import backbone, build_model, flow_milp, lp_bound
from shapeverify.planners.milp_lp import linear_form
from shapeverify.planners.solve import solve

#: a wall-clock guard far above what these instances take (≤ 1 s here), so the outcome
#: does not depend on the machine's load
GUARD_S = 120.0


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("k", [2, 3])
@pytest.mark.parametrize("rule", ["open", "set", "own"])
def test_flow_milp_proves_the_brute_force_optimum(seed: int, k: int, rule: str) -> None:
    inst = tiny(seed, k, back=rule != "open", rule="set" if rule == "open" else rule)
    g = build(inst)
    p = flow_milp(g, GUARD_S)
    truth = own_rule_optimum(inst) if rule == "own" else brute_force(g)
    assert p.status == "optimal"
    assert p.cost == pytest.approx(truth, rel=1e-9)
    assert p.lower_bound <= truth + 1e-9 and p.lower_bound >= truth * (1 - 1e-9)
    rep = check_plan(p.to_json(g), inst)
    assert rep["ok"], rep["problems"]


@pytest.mark.parametrize("kind, n", [("urban", 8), ("urban", 10), ("grid", 8), ("geometric", 8)])
def test_flow_milp_agrees_with_the_a_star(kind: str, n: int) -> None:
    """Two exact methods that share no search code prove the same optimum."""
    inst = random_instance(kind, n, 3, pairs=n, seed=n)
    g = build(inst)
    a = solve(g, "dp", time_limit=GUARD_S)
    m = solve(g, "milp", solver="highs", time_limit=GUARD_S)
    assert a.status == m.status == "optimal"
    assert m.cost == pytest.approx(a.cost, rel=1e-9)
    assert m.method == "milp-flow-highs"
    assert check_plan(m.to_json(g), inst)["ok"]


def test_flow_milp_through_scip_proves_the_same_optimum() -> None:
    inst = tiny(3, 3, back=True, rule="own")
    g = build(inst)
    s = flow_milp(g, GUARD_S, "scip")
    assert s.status == "optimal" and s.method == "milp-flow-scip"
    assert s.cost == pytest.approx(own_rule_optimum(inst), rel=1e-9)


def test_an_early_stop_keeps_a_valid_bound_and_a_feasible_plan() -> None:
    """Whatever the machine does within a 1 s limit, the bound never exceeds the optimum
    and the plan is a real one (or none, with no claim)."""
    g = build(mout(16))
    opt = solve(g, "dp", time_limit=GUARD_S)
    assert opt.status == "optimal"
    p = flow_milp(g, 1.0)
    assert p.status in ("optimal", "time_limit")
    if p.lower_bound is not None:
        assert p.lower_bound <= opt.cost * (1 + 1e-9)
    if np.isfinite(p.cost):
        assert p.cost >= opt.cost * (1 - 1e-9)
        assert check_plan(p.to_json(g), g.instance)["ok"]
    if p.status == "optimal":
        assert p.cost == pytest.approx(opt.cost, rel=1e-9)


def test_the_backbone_drops_only_arcs_with_an_equal_detour() -> None:
    g = build(random_instance("urban", 10, 3, pairs=10, seed=10))
    C = g.cost_matrix()
    keep = backbone(C)
    assert keep.sum() < 0.5 * (len(C) ** 2 - len(C))  # it does drop most arcs
    for a, b in zip(*np.nonzero(~keep & ~np.eye(len(C), dtype=bool)), strict=True):
        via = C[a, :] + C[:, b]
        via[[a, b]] = np.inf
        assert via.min() <= C[a, b] * (1 + 1e-12)
    m = build_model(g)
    # every pair left has its cover row; the commodities are the undominated ones
    assert len(m.covers) == bin(g.full & ~g.cover[g.start]).count("1")
    assert 0 < len(m.commodities) <= len(m.covers)


def test_a_model_too_large_is_refused_with_a_way_out(monkeypatch: pytest.MonkeyPatch) -> None:
    import shapeverify.planners.milp_flow as mf

    monkeypatch.setattr(mf, "MAX_FLOW_VARIABLES", 10)
    g = build(random_instance("urban", 8, 3, pairs=8, seed=8))
    with pytest.raises(PlannerError, match=r"flow variables.*--solver bc"):
        mf.flow_milp(g, GUARD_S)


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("rule", ["open", "own"])
def test_the_lp_bound_never_exceeds_the_optimum(seed: int, rule: str) -> None:
    inst = tiny(seed, 3, back=rule != "open", rule="set" if rule == "open" else rule)
    g = build(inst)
    truth = own_rule_optimum(inst) if rule == "own" else brute_force(g)
    b, info = lp_bound(g, GUARD_S)
    assert 0.0 <= b <= truth * (1 + 1e-12)
    assert info["lp_status"] == "Optimal"


def test_the_lp_bound_is_tight_where_the_lp_is() -> None:
    """Urban |L1| = 20: the flow LP's optimum is the plan optimum (355.80); the safe bound
    from PDLP's multipliers is within PDLP's tolerance of it, far above the A*'s root bound."""
    from shapeverify.planners.bounds import root_bound

    g = build(random_instance("urban", 20, 3, pairs=20, seed=20))
    b, _ = lp_bound(g, GUARD_S)
    assert 355.80 <= b <= 355.804885071429 * (1 + 1e-12)
    assert b > root_bound(g)[0] + 50


def test_any_multipliers_give_a_valid_bound() -> None:
    """Fail closed: the safe bound of arbitrary (random, wrong-signed, huge) multipliers is
    still at most the LP's optimum, so a stopped or inaccurate LP solve cannot overclaim."""
    g = build(mout(12))
    m = build_model(g)
    L = linear_form(m)
    lp = 257.9115  # the LP optimum of this model (HiGHS simplex, to 4 decimals)
    rng = np.random.default_rng(7)
    for scale in (1e-3, 1.0, 1e3):
        for _ in range(5):
            lam = rng.normal(0, scale, size=len(L.lo))
            assert safe_bound(L, lam) <= lp
    b, _ = lp_bound(g, GUARD_S)
    assert lp - 1e-3 <= b <= lp
    # the LP's own multipliers, perturbed: the bound degrades, never overshoots
    import highspy

    from shapeverify.planners.lp_form import highs_lp

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.passModel(highs_lp(L))
    h.run()
    star = np.asarray(h.getSolution().row_dual)
    assert safe_bound(L, star) == pytest.approx(lp, abs=1e-3)
    near = [safe_bound(L, star * (1 + rng.normal(0, 1e-4, len(star)))) for _ in range(5)]
    assert all(v <= lp for v in near) and max(near) > 0.9 * lp


def test_the_portfolio_takes_the_lp_bound_beside_a_stopped_a_star(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The exact portfolio runs the LP bound beside the A* on large G_k (here forced on a
    small one): with the A* stopped by its state budget (deterministic), the reported
    bound is the LP's, far above the A*'s, and still below the optimum."""
    import shapeverify.planners.solve as ps

    monkeypatch.setattr(ps, "LP_CONFIGS", 0)
    monkeypatch.setattr(ps, "LP_PAIRS", 0)
    g = build(random_instance("urban", 20, 3, pairs=20, seed=20))
    p = ps.solve_exact(g, GUARD_S, max_states=200)
    opt = 355.804885071429  # the A*'s proven optimum (test_the_lp_bound_is_tight_where...)
    # the safe bound sits within PDLP's tolerance (~1e-7) of the optimum: short of the
    # 1e-9 that would prove the incumbent optimal, unless a machine's PDLP converges closer
    assert p.status in ("node_limit", "optimal")
    assert p.status == "node_limit" or p.cost == pytest.approx(opt, rel=1e-9)
    assert any(s.startswith("LP bound") for s in p.details["stages"])
    assert 355.80 <= p.lower_bound <= opt * (1 + 1e-12)
    alone = solve(g, "dp", max_states=200, time_limit=GUARD_S)
    assert alone.lower_bound < p.lower_bound - 10
