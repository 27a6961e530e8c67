"""Planners: G_k on hand-worked examples, exact = brute force, heuristics ≥ optimum, bad input."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

from shapeverify.planners import exact, heuristics, tsplib
from shapeverify.planners.errors import PlannerError
from shapeverify.planners.exploration import assignment_costs, build, robot_waypoints
from shapeverify.planners.instance import Instance, from_dict, load
from shapeverify.planners.instances import MOUT_SEED_PLAN, mout, random_instance, seed_small
from shapeverify.planners.plan import covers_all, plan_cost
from shapeverify.planners.solve import solve

#: vendored TSPLIB/GTSPLIB instances (provenance and checksums: data/README.md, data/SHA256SUMS)
DATA = Path(__file__).resolve().parents[1] / "data"


def brute_force(g) -> float:
    """Least cost over all orders of all subsets of configurations (tiny instances only).

    Held–Karp over subsets: best[S, j] = cheapest path from the start visiting exactly
    the configurations S and ending at j; the answer is the least best[S, j] (plus the
    way home) over the S that measure every pair.  Independent of the A*'s bounds.
    """
    cands = [c for c in range(len(g.configs)) if c != g.start and g.cover[c]]
    C = g.cost_matrix()
    back = g.instance.return_to_start
    if g.cover[g.start] == g.full:
        return 0.0
    m = len(cands)
    best: dict[tuple[int, int], float] = {
        (1 << i, i): float(C[g.start, cands[i]]) for i in range(m)
    }
    for S in range(1, 1 << m):
        for j in range(m):
            if not S >> j & 1 or (S, j) not in best:
                continue
            for i in range(m):
                if S >> i & 1:
                    continue
                key = (S | 1 << i, i)
                v = best[(S, j)] + float(C[cands[j], cands[i]])
                if v < best.get(key, np.inf):
                    best[key] = v
    out = np.inf
    for (S, j), v in best.items():
        mask = g.cover[g.start]
        for i in range(m):
            if S >> i & 1:
                mask |= g.cover[cands[i]]
        if mask == g.full:
            out = min(out, v + (float(C[cands[j], g.start]) if back else 0.0))
    return out


def tiny(
    seed: int, k: int, back: bool = False, n: int = 6, pairs: int = 3, rule: str = "set"
) -> Instance:
    rng = np.random.default_rng(seed)
    while True:
        gr = nx.gnp_random_graph(n, 0.5, seed=int(rng.integers(1 << 30)))
        if nx.is_connected(gr):
            break
    pts = {i: (float(rng.uniform(0, 10)), float(rng.uniform(0, 10))) for i in range(n)}
    allp = list(itertools.combinations(range(n), 2))
    L = [allp[i] for i in rng.choice(len(allp), pairs, replace=False)]
    return Instance(
        f"tiny{seed}",
        k,
        tuple(range(k)),
        pts,
        list(gr.edges()),
        L,
        cost="euclidean",
        return_to_start=back,
        return_rule=rule,
    )


def own_rule_optimum(inst: Instance) -> float:
    """The least executed cost when every robot must end at its own start, by Dijkstra
    over (measured pairs, robot r's node for each r) on the roadmap's shortest-path
    metric, moving to any k-tuple of distinct nodes — shares no code with G_k."""
    import heapq

    nodes = list(inst.nodes)
    D = dict(nx.all_pairs_dijkstra_path_length(inst.graph(), weight="w"))
    pairs = [frozenset(p) for p in {frozenset(p) for p in inst.radiomap}]
    full = (1 << len(pairs)) - 1

    def cov(pos: tuple) -> int:
        return sum(1 << j for j, p in enumerate(pairs) if p <= set(pos))

    tuples = list(itertools.permutations(nodes, inst.robots))
    s0 = tuple(inst.start)
    best = {(cov(s0), s0): 0.0}
    heap = [(0.0, cov(s0), s0)]
    out = np.inf
    while heap:
        c, m, pos = heapq.heappop(heap)
        if c > best.get((m, pos), np.inf) or c >= out:
            continue
        if m == full:
            out = min(out, c + sum(D[a][b] for a, b in zip(pos, s0, strict=True)))
            continue
        for nxt in tuples:
            m2 = m | cov(nxt)
            if m2 == m:
                continue
            c2 = c + sum(D[a][b] for a, b in zip(pos, nxt, strict=True))
            if c2 < best.get((m2, nxt), np.inf):
                best[(m2, nxt)] = c2
                heapq.heappush(heap, (c2, m2, nxt))
    return out


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("k", [2, 3])
def test_own_start_return_is_optimised_and_executed_as_reported(seed: int, k: int) -> None:
    """#22: with each robot back to its own start (the seed's rule, the default), the
    reported optimum is the executed routes' total, equals an independent optimum, and
    is never below the interchangeable-robot (set-return) optimum."""
    from shapeverify.planners.check import check_plan

    own = tiny(seed, k, back=True, rule="own")
    g = build(own)
    assert g.labelled
    p = solve(g, "exact", time_limit=60)
    assert p.status == "optimal"
    assert p.cost == pytest.approx(own_rule_optimum(own), rel=1e-9)
    rep = check_plan(p.to_json(g), own)
    assert rep["ok"], rep["problems"]
    assert sum(p.to_json(g)["per_robot_travel"]) == pytest.approx(p.cost, rel=1e-12)
    for m in ("greedy", "beam"):
        h = solve(g, m)
        assert check_plan(h.to_json(g), own)["ok"] and h.cost >= p.cost - 1e-9
    setp = solve(build(tiny(seed, k, back=True, rule="set")), "exact", time_limit=60)
    assert setp.status == "optimal" and setp.cost <= p.cost + 1e-9
    assert check_plan(setp.to_json(build(tiny(seed, k, back=True, rule="set"))),
                      tiny(seed, k, back=True, rule="set"))["ok"]  # fmt: skip


def test_plan_check_catches_a_wrong_plan() -> None:
    from shapeverify.planners.check import check_plan

    inst = tiny(1, 2, back=True, rule="own")
    g = build(inst)
    data = solve(g, "exact", time_limit=60).to_json(g)
    data["cost"] = data["cost"] - 1.0
    assert any("reports" in pr for pr in check_plan(data, inst)["problems"])
    data = solve(g, "exact", time_limit=60).to_json(g)
    data["robots"][0]["waypoints"][-1] = data["robots"][1]["waypoints"][0]
    assert not check_plan(data, inst)["ok"]


def test_gk_hand_worked_seed_example() -> None:
    g2 = build(seed_small(2))
    assert g2.size()["pairs"] == 4
    # G2 of Algorithm 1: configurations are exactly the L1 pairs (plus nothing else)
    assert sorted(tuple(sorted(g2.label(c))) for c in range(len(g2.configs))) == [
        (1, 5),
        (2, 3),
        (2, 6),
        (3, 4),
    ]
    idx = {tuple(sorted(g2.label(c))): c for c in range(len(g2.configs))}
    assert g2.move_cost(idx[(2, 6)], idx[(1, 5)]) == 2  # "equal to 2" in the text
    p2 = solve(g2, "exact")
    assert p2.cost == 6 and p2.status == "optimal"  # {1',4',2',3'}, cost 6
    g3 = build(seed_small(3))
    for c in [(1, 5, 6), (2, 3, 6), (3, 4, 5), (3, 4, 6)]:
        assert c in [tuple(sorted(g3.label(i))) for i in range(len(g3.configs))]
    p3 = solve(g3, "exact")
    assert p3.cost == 4 and [g3.label(c) for c in p3.sequence] == [(1, 5, 6), (2, 3, 6), (3, 4, 6)]


def test_assignment_costs_match_linear_sum_assignment() -> None:
    rng = np.random.default_rng(0)
    D = rng.uniform(0, 10, (8, 8))
    D = D + D.T
    np.fill_diagonal(D, 0)
    confs = np.array(list(itertools.combinations(range(8), 3))[:30])
    A = assignment_costs(D, confs)
    for i in range(0, 30, 7):
        for j in range(0, 30, 5):
            sub = D[np.ix_(confs[i], confs[j])]
            r, c = linear_sum_assignment(sub)
            assert A[i, j] == pytest.approx(sub[r, c].sum())


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [2, 3])
def test_exact_matches_brute_force(seed: int, k: int) -> None:
    inst = tiny(seed, k, back=seed % 2 == 1)
    g = build(inst)
    bf = brute_force(g)
    dp = exact.solve_dp(g)
    assert dp.status == "optimal" and dp.cost == pytest.approx(bf)
    milp = exact.solve_milp(g, time_limit=8)
    assert milp.cost >= bf - 1e-6
    if milp.status == "optimal":
        assert milp.cost == pytest.approx(bf)
    for p in (dp, milp):
        assert covers_all(g, p.sequence) and p.sequence[0] == g.start


@pytest.mark.parametrize("seed", range(3))
def test_k2_against_held_karp(seed: int) -> None:
    """k = 2 is an open-path TSP over the pairs: compare with a Held–Karp DP."""
    inst = tiny(seed, 2, pairs=5, n=7)
    g = build(inst)
    s = g.cover[g.start]
    nodes = [c for c in range(len(g.configs)) if c != g.start and g.cover[c] & ~s]
    C = g.cost_matrix()
    # Held–Karp over the pair-configurations, open path from the start
    best = {(1 << i, i): C[g.start, nodes[i]] for i in range(len(nodes))}
    for size in range(2, len(nodes) + 1):
        for sub in itertools.combinations(range(len(nodes)), size):
            m = sum(1 << i for i in sub)
            for j in sub:
                best[(m, j)] = min(
                    best[(m ^ (1 << j), i)] + C[nodes[i], nodes[j]] for i in sub if i != j
                )
    full = (1 << len(nodes)) - 1
    hk = min(best[(full, j)] for j in range(len(nodes)))
    assert solve(g, "exact").cost == pytest.approx(hk)
    assert exact.solve_milp(g, 60).cost == pytest.approx(hk)
    bc = exact.solve_milp(g, 60, "bc")
    assert bc.status == "optimal" and bc.cost == pytest.approx(hk)


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("k", [2, 3])
def test_branch_and_cut_and_astar_variants_match_brute_force(seed: int, k: int) -> None:
    """SCIP branch-and-cut, the A* with an incumbent, weighted A*, beam search, polish."""
    g = build(tiny(seed, k, back=seed % 2 == 0))
    bf = brute_force(g)
    bc = exact.solve_milp(g, 30, "bc")
    assert bc.status == "optimal" and bc.cost == pytest.approx(bf)
    assert bc.lower_bound == pytest.approx(bf)
    greedy = heuristics.greedy(g)
    dp = exact.solve_dp(g, incumbent=greedy)
    assert dp.status == "optimal" and dp.cost == pytest.approx(bf)
    one = exact.solve_dp(g, pair_bound=False)
    assert one.status == "optimal" and one.cost == pytest.approx(bf)
    for tri in (False, True):
        d3 = exact.solve_dp(g, triple=tri)
        assert d3.status == "optimal" and d3.cost == pytest.approx(bf)
    w = exact.solve_dp(g, weight=1.5)
    assert w.status == "heuristic" and bf - 1e-9 <= w.cost <= 1.5 * bf + 1e-9
    beam = exact.beam_search(g, width=3)
    pol = heuristics.polish(g, greedy)
    for p in (bc, dp, w, beam, pol):
        assert covers_all(g, p.sequence) and p.sequence[0] == g.start
        assert p.cost >= bf - 1e-9 and p.cost == pytest.approx(plan_cost(g, p.sequence))
    assert pol.cost <= greedy.cost + 1e-12


def test_pair_bound_is_admissible_on_every_state() -> None:
    """h(c, mask) (two- and three-pair bounds) never exceeds the true cost-to-go, computed
    by brute force, and the three-pair bound is the larger somewhere."""
    checked = stronger = 0
    for seed in range(4):
        g = build(tiny(seed, 3, back=seed % 2 == 1, n=6, pairs=4))
        _, R2 = exact.pair_bounds(g)
        hs = [exact.PairBound(g, R2), exact.PairBound(g, R2, triple=True)]
        C = g.cost_matrix()
        cands = [c for c in range(len(g.configs)) if g.cover[c]]
        back = g.instance.return_to_start
        for c in range(len(g.configs)):
            for mask in range(g.full):  # every strict subset of the pairs as measured
                mask |= g.cover[c]
                if mask == g.full:
                    continue
                togo = np.inf
                for r in range(1, 4):
                    for sub in itertools.permutations(cands, r):
                        m = mask
                        for d in sub:
                            m |= g.cover[d]
                        if m != g.full:
                            continue
                        seq = [c, *sub]
                        cost = sum(C[a, b] for a, b in itertools.pairwise(seq))
                        togo = min(togo, cost + (C[seq[-1], g.start] if back else 0.0))
                hv = [float(h(np.array([c]), np.array([mask], dtype=np.int64))[0]) for h in hs]
                assert max(hv) <= togo + 1e-9, (seed, c, mask, hv, togo)
                assert hv[1] >= hv[0] - 1e-12
                stronger += int(hv[1] > hv[0] + 1e-9)
                checked += int(np.isfinite(togo))
    assert checked > 100  # states whose cost-to-go (≤ 3 more moves) was found
    assert stronger > 0


def _brute_tour(C: np.ndarray, covers: list[list[int]], partition: bool) -> float:
    n = len(C)
    best = np.inf
    for r in range(1, n + 1):
        for S in itertools.combinations(range(n), r):
            ok = all(
                (len(set(S) & set(K)) == 1) if partition else (set(S) & set(K)) for K in covers
            )
            if not ok:
                continue
            for perm in itertools.permutations(S[1:]):
                best = min(best, exact.tour_cost(C, [S[0], *perm]))
    return best


@pytest.mark.parametrize("seed", range(4))
def test_branch_and_cut_covering_tour_and_gtsp_small(seed: int) -> None:
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, 100, (9, 2))
    C = np.round(np.linalg.norm(pts[:, None] - pts[None], axis=2))
    clusters = [list(range(0, 3)), list(range(3, 5)), list(range(5, 7)), list(range(7, 9))]
    from shapeverify.planners.branch_cut import covering_tour_bc

    r = covering_tour_bc(C, clusters, partition=True, time_limit=30)
    assert r.status == "optimal" and r.cost == pytest.approx(_brute_tour(C, clusters, True))
    assert sorted(len(set(r.order) & set(K)) for K in clusters) == [1, 1, 1, 1]
    covers = [list(rng.choice(9, 3, replace=False)) for _ in range(4)]
    r = covering_tour_bc(C, covers, time_limit=30)
    assert r.status == "optimal" and r.cost == pytest.approx(_brute_tour(C, covers, False))
    assert exact.tour_cost(C, r.order) == pytest.approx(r.cost)


def test_branch_and_cut_reports_time_limit_honestly() -> None:
    """A budget far too small to prove 20kroA100's 9711 (12 s here): never 'optimal'
    unless the bound matches; a kept tour is feasible and no better than the optimum."""
    t = tsplib.read(DATA / "gtsplib" / "20kroA100.gtsp")
    from shapeverify.planners.branch_cut import covering_tour_bc

    C, clusters = t.matrix(), t.clusters or []
    r = covering_tour_bc(C, clusters, partition=True, time_limit=0.5)
    if r.status == "optimal":  # only on a machine ~25x faster than this one
        assert r.cost == 9711 and r.lower_bound == 9711
    else:
        assert r.status == "time_limit"
        assert r.lower_bound is None or r.lower_bound <= 9711 + 1e-6
    if r.order:
        assert r.cost >= 9711 and exact.tour_cost(C, r.order) == pytest.approx(r.cost)
        assert sorted(len(set(r.order) & set(K)) for K in clusters) == [1] * len(clusters)


def test_the_incumbent_is_the_cheapest_of_its_polished_candidates() -> None:
    """Urban |L1| = 24 (seed 24): the beam's polished plan costs 537.16, the weighted A*'s
    504.36 once polished and re-planned by windows; the portfolio's incumbent must be the
    latter, a valid plan, and the same on a second call (work budgets, not time)."""
    from shapeverify.planners.solve import best_heuristic

    g = build(random_instance("urban", 24, 3, pairs=24, seed=24))
    b = best_heuristic(g)
    assert covers_all(g, b.sequence) and b.cost == pytest.approx(plan_cost(g, b.sequence))
    assert b.method.startswith("dp-w2"), b.method
    beam = heuristics.window_polish(g, heuristics.polish(g, exact.beam_search(g, 200)))
    assert b.cost < beam.cost - 1.0, (b.cost, beam.cost)
    again = best_heuristic(g)
    assert again.sequence == b.sequence and again.cost == b.cost


def test_heuristics_never_beat_the_optimum() -> None:
    for inst in [
        seed_small(2),
        seed_small(3),
        mout(12),
        tiny(3, 3, n=7, pairs=4),
        random_instance("grid", 9, 2, pairs=6, seed=1),
    ]:
        g = build(inst)
        opt = solve(g, "exact", time_limit=60)
        assert opt.status == "optimal"
        methods = ["greedy", "greedy-weighted", "beam"] + (
            ["tsp-lkh", "tsp-ortools", "tsp-christofides"]
            if inst.robots == 2
            else [
                "two-phase-lkh",
                "two-phase-ortools",
                "two-phase-christofides",
                "two-phase-nn2opt",
            ]
        )
        for m in methods:
            p = solve(g, m)
            assert covers_all(g, p.sequence), m
            assert p.cost >= opt.cost - 1e-6, (inst.name, m, p.cost, opt.cost)
            assert p.status == "heuristic"


def test_mout_instance_and_seed_plan() -> None:
    g = build(mout(16))
    idx = {tuple(sorted(g.label(c))): c for c in range(len(g.configs))}
    seed_seq = [idx[c] for c in MOUT_SEED_PLAN]
    assert covers_all(g, seed_seq)  # the published sequence measures our radiomap
    opt = solve(g, "exact", time_limit=60)
    assert opt.status == "optimal"
    assert opt.cost <= plan_cost(g, seed_seq) + 1e-9
    wps = robot_waypoints(g, opt.sequence)
    assert [w[0] for w in wps] == [1, 2, 3]
    assert sum(opt.to_json(g)["per_robot_travel"]) == pytest.approx(opt.cost)


def test_return_to_start_waypoints() -> None:
    g = build(mout(12, return_to_start=True))
    p = solve(g, "greedy")
    for w in robot_waypoints(g, p.sequence):
        assert w[-1] == w[0]
    assert sum(p.to_json(g)["per_robot_travel"]) == pytest.approx(p.cost)


def test_exact_tsp_and_gtsp_small_files() -> None:
    t = tsplib.read(DATA / "tsplib" / "burma14.tsp")
    r = exact.covering_tour_milp(t.matrix(), [[i] for i in range(14)], root=0, time_limit=60)
    assert r.status == "optimal" and r.cost == 3323 and r.lower_bound == 3323
    t = tsplib.read(DATA / "tsplib" / "ulysses16.tsp")
    r = exact.covering_tour_milp(t.matrix(), [[i] for i in range(16)], root=0, time_limit=60)
    assert r.status == "optimal" and r.cost == 6859
    # LKH and Christofides on the same matrix never beat the proven optimum
    for m in ("lkh", "christofides"):
        order = heuristics.order_tour(t.matrix(), m, start=0)
        assert exact.tour_cost(t.matrix(), order) >= 6859
    g = tsplib.read(DATA / "gtsplib" / "11eil51.gtsp")
    assert g.clusters is not None and len(g.clusters) == 11


def test_time_limit_reports_gap_not_optimal() -> None:
    g = build(random_instance("urban", 16, 3, pairs=16, seed=2))
    p = exact.solve_milp(g, time_limit=2.0, warm=heuristics.greedy(g))
    assert p.status in ("time_limit", "optimal")
    if p.status != "optimal":
        assert p.cost < np.inf and covers_all(g, p.sequence)  # the best plan is kept


BAD = {
    "name": "b",
    "robots": 3,
    "start": [1, 2, 3],
    "cost": "hops",
    "nodes": [{"id": i, "x": i, "y": 0} for i in range(1, 6)],
    "roadmap": [[1, 2], [2, 3], [3, 4], [4, 5]],
    "radiomap": [[1, 5], [2, 4]],
}


@pytest.mark.parametrize(
    "change,needle",
    [
        ({"roadmap": [[1, 2], [2, 3], [4, 5]]}, "disconnected"),
        ({"radiomap": [[1, 9]]}, "unknown node 9"),
        ({"radiomap": [[2, 2]]}, "with itself"),
        ({"robots": 9, "start": list(range(1, 10))}, "only 5 nodes"),
        ({"robots": 1, "start": [1]}, "k ≥ 2"),
        ({"start": [1, 1, 2]}, "repeats a node"),
        ({"start": [1, 2, 7]}, "unknown node 7"),
        ({"start": [1, 2]}, "start has 2 nodes"),
        ({"cost": "miles"}, "cost must be"),
    ],
)
def test_bad_instances_are_refused(change: dict, needle: str) -> None:
    with pytest.raises(PlannerError, match=needle):
        from_dict({**BAD, **change}, "bad.json")


def test_json_round_trip_and_cli(tmp_path: Path) -> None:
    from typer.testing import CliRunner

    from shapeverify.cli import app

    f = tmp_path / "i.json"
    f.write_text(json.dumps(seed_small(3).to_json()))
    assert load(f).pairs() == seed_small(3).pairs()
    res = CliRunner().invoke(
        app,
        [
            "plan",
            "solve",
            str(f),
            "-o",
            str(tmp_path / "out"),
            "--plot",
        ],
    )
    assert res.exit_code == 0, res.output
    (png,) = (tmp_path / "out").glob("plan_*.png")
    (pj,) = (tmp_path / "out").glob("plan_*.json")
    assert "proven optimal" in res.output and png.stem == pj.stem
    plan = json.loads(pj.read_text())["plan"]
    assert plan["status"] == "optimal" and plan["cost"] == 4
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**BAD, "radiomap": [[1, 9]]}))
    res = CliRunner().invoke(app, ["plan", "solve", str(bad)])
    assert res.exit_code == 2 and "unknown node 9" in res.output


def test_exact_beyond_62_pairs_uses_branch_and_cut() -> None:
    """More pairs than the A*'s 64-bit mask holds: the portfolio hands over to the MILP."""
    g = build(random_instance("grid", 20, 2, pairs=64, seed=3))
    assert len(g.pairs) > 62
    with pytest.raises(PlannerError, match="at most 62"):
        exact.solve_dp(g)
    p = solve(g, "exact", time_limit=60)
    assert covers_all(g, p.sequence) and p.sequence[0] == g.start
    assert p.cost == pytest.approx(plan_cost(g, p.sequence))
    assert "milp" in p.method or "best found" in p.method
    lkh = solve(g, "tsp-lkh")
    if p.status == "optimal":
        assert p.lower_bound == pytest.approx(p.cost)
        assert lkh.cost >= p.cost - 1e-6
    else:
        assert p.lower_bound is not None and p.lower_bound <= p.cost + 1e-9


def test_cli_plan_json_tsplib_check_and_method_messages(tmp_path: Path) -> None:
    """#22: --json on stdout, TSPLIB/GTSPLIB files given to plan solve, a plan written with
    -o read back by plan check (and as an instance), error messages naming real methods."""
    import json as _json

    from typer.testing import CliRunner

    from shapeverify.cli import app

    r = CliRunner()
    res = r.invoke(app, ["plan", "solve", str(DATA / "tsplib" / "burma14.tsp"), "--json"])
    assert res.exit_code == 0, res.output
    d = _json.loads(res.output)
    assert d["tour"]["status"] == "optimal" and d["tour"]["cost"] == 3323
    res = r.invoke(app, ["plan", "solve", "mout_L12", "--method", "greedy", "--plot", "-o",
                         str(tmp_path / "plans")])  # fmt: skip
    assert res.exit_code == 0, res.output
    (plan,) = (tmp_path / "plans").glob("plan_*.json")
    assert len(list((tmp_path / "plans").glob("plan_*.png"))) == 1
    res = r.invoke(app, ["plan", "check", str(plan)])
    assert res.exit_code == 0 and res.output.startswith("OK"), res.output
    res = r.invoke(app, ["plan", "solve", str(plan), "--method", "greedy", "--json"])
    assert res.exit_code == 0 and _json.loads(res.output)["plan"]["status"] == "heuristic"
    bad = _json.loads(plan.read_text())
    bad["plan"]["cost"] = bad["plan"]["cost"] / 2
    plan.write_text(_json.dumps(bad))
    res = r.invoke(app, ["plan", "check", str(plan)])
    assert res.exit_code == 1 and "FAIL" in res.output
    res = r.invoke(app, ["plan", "solve", "mout_L12", "--method", "tsp-lkh"])
    assert res.exit_code == 2 and "two-phase-lkh" in res.output and "two_phase" not in res.output


def test_beam_search_is_bounded_by_work_not_the_clock() -> None:
    """The beam's plan is fixed by the instance (levels ≤ pairs); its wall-clock limit is a
    guard that fails closed (an error, never a partial plan that depends on load)."""
    from shapeverify.planners.instances import mout

    g = build(mout(16))
    a, b = exact.beam_search(g, 50), exact.beam_search(g, 50, time_limit=1e6)
    assert a.sequence == b.sequence and a.details["levels"] <= len(g.pairs)
    with pytest.raises(PlannerError, match="guard"):
        exact.beam_search(g, 50, time_limit=-1.0)


def test_a_star_work_budget_gives_the_same_bound_everywhere() -> None:
    """--max-states stops the A* by work: the same bound and stop cause on every run (the
    wall-clock limit is set far away so it cannot decide)."""
    from shapeverify.planners.instances import mout
    from shapeverify.planners.solve import solve

    g = build(mout(16))
    a = solve(g, "dp", time_limit=1e6, max_states=2000)
    b = solve(g, "dp", time_limit=1e6, max_states=2000)
    assert a.status == b.status == "node_limit"
    assert a.lower_bound == b.lower_bound and a.details["states"] == b.details["states"]
    assert "state budget" in a.details["stop"] and "no plan found yet" in a.describe()
    with pytest.raises(PlannerError, match="max_states"):
        solve(g, "dp", max_states=0)


def test_warm_start_reads_a_written_plan_back(tmp_path: Path) -> None:
    """#22: a plan written by ``plan solve -o`` is read back by ``--warm-start``: re-checked
    against the instance, mapped onto G_k with its cost recomputed, and the exact search
    never returns worse; a plan of another instance or with a forged cost is refused."""
    from typer.testing import CliRunner

    from shapeverify.cli import app
    from shapeverify.planners.plan import plan_from_json

    r = CliRunner()
    res = r.invoke(app, ["plan", "solve", "mout_L12", "--method", "greedy", "-o", str(tmp_path)])
    assert res.exit_code == 0, res.output
    path = tmp_path / "plan_mout_L12.json"
    data = json.loads(path.read_text())
    g = build(mout(12))
    warm = plan_from_json(g, data)
    assert warm.cost == pytest.approx(data["plan"]["cost"]) and covers_all(g, warm.sequence)
    # one A* state: the portfolio cannot improve much, but never returns worse than warm
    p = solve(g, "exact", max_states=1, warm=warm)
    assert p.cost <= warm.cost + 1e-9
    out = r.invoke(app, ["plan", "solve", "mout_L12", "--warm-start", str(path), "--json"])
    assert out.exit_code == 0, out.output
    assert json.loads(out.stdout)["plan"]["status"] == "optimal"
    other = r.invoke(app, ["plan", "solve", "seed_small", "--warm-start", str(path)])
    assert other.exit_code == 2 and "--warm-start" in other.output
    data["plan"]["cost"] = 1.0
    forged = tmp_path / "forged.json"
    forged.write_text(json.dumps(data))
    bad = r.invoke(app, ["plan", "solve", "mout_L12", "--warm-start", str(forged)])
    assert bad.exit_code == 2 and "fails plan check" in " ".join(bad.output.split())
    with pytest.raises(PlannerError, match="configuration"):
        plan_from_json(g, {"configurations": [["no", "such", "nodes"]]})


def test_blossom_separation_cuts_the_classic_fractional_2_matching() -> None:
    """#22: two triangles at x = 1/2 joined by a perfect matching at x = 1 satisfy every
    degree equation and every subtour cut, but not the blossom inequality with handle
    {0, 1, 2} and the three matching edges as teeth (x(δ(H)) − 2x(T) = −3 < 1 − 3); the
    separator finds it, only on a TSP (every node its own cover set)."""
    from shapeverify.planners.branch_cut import _Separator

    n = 6
    iu, ju = np.triu_indices(n, 1)
    x = np.zeros(len(iu))
    val = {(0, 1): 0.5, (0, 2): 0.5, (1, 2): 0.5, (3, 4): 0.5, (3, 5): 0.5, (4, 5): 0.5,
           (0, 3): 1.0, (1, 4): 1.0, (2, 5): 1.0}  # fmt: skip
    for (a, b), v in val.items():
        x[np.nonzero((iu == a) & (ju == b))[0][0]] = v
    deg = np.bincount(np.r_[iu, ju], weights=np.r_[x, x], minlength=n)
    assert np.allclose(deg, 2)
    sep = _Separator(n, iu, ju, [[i] for i in range(n)], [0], rooted=True)
    assert sep.tsp
    cuts = sep.blossoms(x)
    assert cuts, "the violated blossom is found"
    H, _, const, teeth = cuts[0]
    assert const == -2.0 and len(teeth) == 3
    d = sep.delta(H)
    assert x[d].sum() - 2 * x[teeth].sum() < const
    # not a TSP (a cover set with two nodes): no blossoms, they would not be valid
    assert not _Separator(n, iu, ju, [[0, 1], *[[i] for i in range(2, n)]], [0], True).tsp


def test_a_star_memory_cap_truncates_the_frontier_and_keeps_the_bound_proven() -> None:
    """#22: past its memory cap (counted in states, so deterministic) the A* forgets the
    open states of largest f and records their least f as a floor.  Below the floor it
    still proves the optimum (the same plan as without a cap); when the cap is too small
    to reach it, the stop is named ``memory_limit`` and its bound is a true lower bound."""
    from shapeverify.planners.astar import BYTES_PER_STATE, state_cap
    from shapeverify.planners.instances import mout, random_instance
    from shapeverify.planners.solve import solve

    g = build(random_instance("urban", 16, 3, seed=2, return_to_start=True))
    ref = exact.solve_dp(g, 1e6)
    assert ref.status == "optimal" and "truncations" not in ref.details
    tiny = 0.4  # MiB: about 1,100 states
    assert state_cap(tiny) == int(tiny * 2**20 / BYTES_PER_STATE)
    cut = exact.solve_dp(g, 1e6, memory_mb=tiny)
    assert cut.status == "optimal" and cut.details["truncations"] >= 1
    assert cut.cost == pytest.approx(ref.cost, abs=1e-9) and covers_all(g, cut.sequence)
    assert cut.details["states"] <= state_cap(tiny) + 200  # one expansion's children over
    # the dominance fronts are rebuilt from the stored states, so they stay within it too
    assert cut.details["front_entries"] <= state_cap(tiny) + 200

    g16 = build(mout(20))
    opt = exact.solve_dp(g16, 1e6).cost
    stop = exact.solve_dp(g16, 1e6, memory_mb=tiny)
    assert stop.status == "memory_limit" and "frontier was truncated" in stop.details["stop"]
    assert stop.lower_bound is not None and 0 < stop.lower_bound <= opt + 1e-9
    again = exact.solve_dp(g16, 1e6, memory_mb=tiny)
    assert (again.status, again.lower_bound) == (stop.status, stop.lower_bound)
    # the portfolio's incumbent survives a memory stop: a covering plan, never worse
    p = solve(g16, "exact", memory_mb=tiny)
    assert covers_all(g16, p.sequence) and p.cost >= opt - 1e-9
    assert p.status in ("optimal", "memory_limit") and p.lower_bound <= opt + 1e-9
    with pytest.raises(PlannerError, match="memory_mb"):
        exact.solve_dp(g16, memory_mb=0)


def test_a_star_does_not_start_a_truncation_that_would_overrun_its_time_limit(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """#22: a frontier truncation takes time proportional to the open states (10 s at 11·10⁶
    on urban n = 40, which ran a 60 s limit to 70 s); when the time left is shorter than its
    estimate the A* stops with ``time_limit`` and a proven bound instead.  The estimate is
    made huge here, so the outcome does not depend on the machine."""
    from shapeverify.planners import astar
    from shapeverify.planners.instances import mout

    g = build(mout(20))
    opt = exact.solve_dp(g, 1e6)
    monkeypatch.setattr(astar, "TRUNCATE_SECONDS_PER_ENTRY", 1e9)
    inc = heuristics.greedy(g)
    p = exact.solve_dp(g, 1e6, memory_mb=0.4, incumbent=inc)
    assert p.status == "time_limit" and "truncate" in p.details["stop"]
    assert "truncations" not in p.details
    assert p.lower_bound is not None and p.lower_bound <= opt.cost + 1e-9
    assert p.cost == pytest.approx(inc.cost) and covers_all(g, p.sequence)


def test_cli_max_memory_names_the_stop() -> None:
    """``plan solve --max-memory`` reaches the A*; a cap too small to prove says so."""
    from typer.testing import CliRunner

    from shapeverify.cli import app

    r = CliRunner().invoke(
        app, ["plan", "solve", "mout_L20", "--method", "dp", "--max-memory", "0.4", "--json"]
    )
    assert r.exit_code == 0, r.output
    plan = json.loads(r.stdout)["plan"]
    assert plan["status"] == "memory_limit" and plan["details"]["truncations"] >= 1


def test_root_bound_matches_the_a_star_bound_and_holds_beyond_62_pairs() -> None:
    """#22: the mask-free root bound equals the A*'s h at the start (one-, two- and
    three-pair terms), so it is the same proven bound, and it exists for > 62 pairs."""
    import numpy as np

    from shapeverify.planners.bounds import PairBound, pair_bounds, root_bound
    from shapeverify.planners.instances import mout, random_instance

    for inst in (mout(12), random_instance("urban", 16, 3, seed=2, return_to_start=True)):
        g = build(inst)
        h = PairBound(g, pair_bounds(g)[1], True, True)(
            np.array([g.start]), np.array([g.cover[g.start]], dtype=np.int64)
        )[0]
        rb, terms = root_bound(g)
        assert rb == pytest.approx(float(h), rel=1e-12) and terms.endswith("three-pair")
        assert rb <= exact.solve_dp(g, 1e6).cost + 1e-9


def test_more_than_62_pairs_gets_a_proven_bound_or_an_optimum() -> None:
    """#22: beyond the A*'s 62 pairs the portfolio reports the root bound (never SCIP's
    -1e20), runs the MILP only when its model fits the memory cap, and names the stop;
    k = 2 is the seed's TSP case, where the MILP goes first and proves the optimum."""
    from shapeverify.planners.bounds import root_bound
    from shapeverify.planners.instances import random_instance
    from shapeverify.planners.solve import milp_memory_mb, one_pair_per_move, solve

    g = build(random_instance("urban", 30, 2, pairs=63, seed=0))
    assert len(g.pairs) == 63 and one_pair_per_move(g)
    opt = solve(g, "exact", time_limit=60)
    assert opt.status == "optimal" and opt.method == "exact(milp-bc)"
    small = solve(g, "exact", time_limit=60, memory_mb=0.001)
    assert small.status == "memory_limit" and "--max-memory" in small.details["stop"]
    assert small.lower_bound == pytest.approx(root_bound(g)[0])
    assert 0 < small.lower_bound <= opt.cost and covers_all(g, small.sequence)
    assert milp_memory_mb(g) > 0.001
    with pytest.raises(PlannerError, match="max-memory"):
        solve(g, "milp", memory_mb=0.001)


def test_k2_portfolio_is_never_worse_than_the_milp() -> None:
    """#22: on a k = 2 instance the A* alone stalls (27 % gap after 60 s) where SCIP
    branch-and-cut proves the optimum in a second; the portfolio runs it first."""
    from shapeverify.planners.instances import random_instance
    from shapeverify.planners.solve import solve

    g = build(random_instance("urban", 20, 2, pairs=63, seed=0))
    m = solve(g, "milp", time_limit=60)
    p = solve(g, "exact", time_limit=60)
    assert m.status == p.status == "optimal"
    assert p.cost == pytest.approx(m.cost, abs=1e-9)


def test_dominance_keeps_the_optimum_and_cuts_the_search() -> None:
    """#22: a state dominated at its configuration (a strict superset of its pairs already
    reached for no more) is never expanded.  The optimum is the same with and without the
    pruning on every instance, and the search is smaller."""
    from shapeverify.planners.astar import ParetoFronts, solve_dp
    from shapeverify.planners.instances import mout, random_instance

    f = ParetoFronts()
    f.add(3, 0b0111, 10.0)
    assert f.dominated(3, 0b0011, 10.0) and f.dominated(3, 0b0001, 12.0)
    assert not f.dominated(3, 0b0011, 9.0)  # cheaper: not dominated
    assert not f.dominated(3, 0b0111, 11.0)  # the same pairs: the cost check's business
    assert not f.dominated(3, 0b1000, 20.0) and not f.dominated(4, 0b0001, 20.0)
    for inst in (mout(16), random_instance("urban", 16, 3, seed=2, return_to_start=True),
                 random_instance("urban", 14, 3, seed=1)):  # fmt: skip
        g = build(inst)
        plain = solve_dp(g, 1e6, dominance=False)
        pruned = solve_dp(g, 1e6)
        assert plain.status == pruned.status == "optimal"
        assert pruned.cost == pytest.approx(plain.cost, abs=1e-9)
        assert covers_all(g, pruned.sequence)
        assert pruned.details["expanded"] <= plain.details["expanded"]
        assert pruned.details["generated"] <= plain.details["generated"]


GUARD_BEAM_S = 300.0  # a wall-clock guard far above the beam's work bound


@pytest.mark.parametrize("weight", [1.0, 1.5])
def test_the_compiled_loop_is_the_same_search(weight: float) -> None:
    """The compiled loop (planners.astar_loop) pops, bounds, prunes and stores the same
    states as the Python loop: the same counts, bound and plan under one work budget,
    with and without an incumbent, weighted or not — on urban |L1| = 30 (795
    configurations, above COMPILED_MIN_CONFIGS)."""
    from shapeverify.planners import astar_loop
    from shapeverify.planners.astar import COMPILED_MIN_CONFIGS, solve_dp
    from shapeverify.planners.heuristics import greedy
    from shapeverify.planners.instances import random_instance
    from shapeverify.planners.solve import solve
    from shapeverify.planners.tours import reduce_configs

    assert astar_loop.AVAILABLE, "numba is a dependency: the tests install it"
    g = build(random_instance("urban", 30, 3, pairs=30, seed=30))
    assert len(reduce_configs(g)) >= COMPILED_MIN_CONFIGS
    beam = solve(g, "beam", time_limit=GUARD_BEAM_S)  # bounded by work; 708.8, ~1 s
    for inc in (None, greedy(g), beam):
        runs = [
            solve_dp(g, 1e6, max_states=40_000, incumbent=inc, weight=weight, compiled=flag)
            for flag in (True, False)
        ]
        assert runs[0].status == runs[1].status == "node_limit"
        assert runs[0].cost == runs[1].cost and runs[0].lower_bound == runs[1].lower_bound
        assert runs[0].sequence == runs[1].sequence
        assert runs[0].details == runs[1].details  # every counter
        if inc is beam:  # the incumbent's pruning is compared too, not only its absence
            assert runs[0].details["pruned_by_incumbent"] > 0


@pytest.mark.parametrize("memory_mb", [4096.0, 0.3])
def test_the_compiled_loop_proves_the_same_optima_and_truncates_alike(
    memory_mb: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Forced on small instances, the compiled loop reaches the same stop, plan, bound
    and counters as the Python loop — to the optimum, with a return to the start (its
    terminal states), and under a 1,000-state cap, where both truncate their frontiers
    at the same states (the same floor and number forgotten)."""
    from shapeverify.planners import astar
    from shapeverify.planners.instances import random_instance

    monkeypatch.setattr(astar, "COMPILED_MIN_CONFIGS", 0)
    truncated = 0
    for inst in (mout(16), random_instance("urban", 16, 3, seed=2, return_to_start=True),
                 random_instance("urban", 14, 3, seed=1)):  # fmt: skip
        g = build(inst)
        a, b = (astar.solve_dp(g, 1e6, memory_mb=memory_mb, compiled=f) for f in (True, False))
        assert a.status == b.status and a.sequence == b.sequence
        assert a.cost == b.cost and a.lower_bound == b.lower_bound
        assert a.details == b.details
        if a.status == "optimal":
            assert covers_all(g, a.sequence)
            assert a.cost == pytest.approx(plan_cost(g, a.sequence), abs=1e-9)
        truncated += int(a.details.get("truncations", 0))
    if memory_mb < 1:  # the cap was reached: truncation itself was compared
        assert truncated > 0


def test_the_portfolio_is_never_worse_than_the_shipped_beam() -> None:
    """#22: on urban n = 24 (seed 1) the exact portfolio once returned 473.1 where the
    ``beam`` method finds 465.0; its incumbent now includes the same 200-wide beam, so
    even when the A* is stopped at once its plan is no worse."""
    from shapeverify.planners.instances import random_instance
    from shapeverify.planners.solve import solve

    g = build(random_instance("urban", 24, 3, seed=1))
    beam = solve(g, "beam")
    p = solve(g, "exact", max_states=1000)
    assert p.status == "node_limit" and covers_all(g, p.sequence)
    assert p.cost <= beam.cost + 1e-9 and p.lower_bound <= p.cost


def test_plan_compare_cross_checks_the_optimum_with_a_second_exact_method(tmp_path: Path) -> None:
    """#22: ``plan compare`` proves each optimum again with the other exact method (the
    MILP where the A* decided, the A* where the MILP did) and says ``agree``; a forged
    optimum below the truth is a loud DISAGREE, not a silent pass."""
    import dataclasses

    from shapeverify.planners.compare import compare, cross_check
    from shapeverify.planners.instances import seed_small
    from shapeverify.planners.solve import solve

    data = compare([seed_small(2), seed_small(3)], tmp_path, time_limit=10)
    checks = [r["cross_check"] for r in data["rows"] if r.get("cross_check")]
    assert [c["verdict"] for c in checks] == ["agree", "agree"]
    assert {c["method"] for c in checks} == {"dp", "milp-flow-highs"}
    assert any("proven again with the same optimum" in x for x in data["discussion"])
    g = build(seed_small(3))
    ex = solve(g, "exact")
    forged = dataclasses.replace(ex, cost=ex.cost - 1.0, lower_bound=ex.cost - 1.0)
    assert cross_check(g, forged, 10)[1]["verdict"] == "DISAGREE"


def test_window_repair_is_exact_and_window_polish_never_worse() -> None:
    """#22: the window repair's dynamic program, given the whole plan as its window
    (from the start, every pair to measure, home when there is a return), finds the A*'s
    optimum on small instances under every return rule; window_polish keeps a covering
    plan, never raises its cost, and lowers the greedy plan's cost on urban n = 24."""
    from shapeverify.planners.heuristics import _window_path, window_polish
    from shapeverify.planners.instances import random_instance
    from shapeverify.planners.tours import reduce_configs

    for seed in range(6):
        back = seed % 3 != 0
        inst = tiny(seed, 3, back=back, n=6, pairs=4, rule="own" if seed % 3 == 2 else "set")
        g = build(inst)
        cand = np.array(reduce_configs(g), dtype=np.int64)
        cov = np.array([g.cover[c] for c in cand], dtype=np.int64)
        need = g.full & ~g.cover[g.start]
        found = _window_path(g.cost_matrix(), cand, cov, need, g.start, g.start if back else None)
        assert found is not None
        opt = exact.solve_dp(g, 1e6)
        assert opt.status == "optimal"
        assert found[0] == pytest.approx(opt.cost, abs=1e-9)
        assert covers_all(g, [g.start, *found[1]])
        assert plan_cost(g, [g.start, *found[1]]) == pytest.approx(found[0], abs=1e-9)
    g = build(random_instance("urban", 24, 3, seed=24))
    gr = heuristics.polish(g, heuristics.greedy(g))
    w = window_polish(g, gr)
    assert covers_all(g, w.sequence) and w.sequence[0] == g.start
    assert w.cost == pytest.approx(plan_cost(g, w.sequence), abs=1e-9)
    assert w.cost < gr.cost - 1e-6 and w.details["window_moves"] >= 1
