"""Chapter 3's statements about radio-map exploration (Sec. 3.1, Algorithms 1–3), decided
by exact computation (:mod:`shapeverify.engine.computed`).

Instances with hop costs (integer move counts, as in Figs. 3.2–3.5) keep every
comparison exact.  The optimum of the covering problem comes from the planners' A*
(proved optimal by it) and, independently, from a Held–Karp dynamic program written here
over the configurations; the two must agree exactly.  A refutation carries a plan that
:mod:`shapeverify.planners.check` re-verifies from the instance alone.
"""

from __future__ import annotations

from itertools import combinations
from typing import Any

from shapeverify.engine import Claim
from shapeverify.engine.computed import Computed

SEC = "Sec. 3.1"


def _hops(inst: Any) -> Any:
    from shapeverify.planners.instance import from_dict

    d = inst.to_json()
    d["cost"] = "hops"
    return from_dict(d)


def _k2_instances() -> list[Any]:
    from shapeverify.planners.instances import random_instance, seed_small

    return [seed_small(2)] + [
        _hops(random_instance("grid", 9, 2, pairs=6, seed=s)) for s in (1, 2, 3)
    ]


def _held_karp(g: Any, nodes: list[int], closed: bool = False) -> float:
    """The cheapest path from the start configuration through every configuration of
    ``nodes`` once (Algorithm 1's open path), exact over subsets."""
    C = g.cost_matrix()
    m = len(nodes)
    best = {(1 << i, i): float(C[g.start, nodes[i]]) for i in range(m)}
    for S in range(1, 1 << m):
        for j in range(m):
            v = best.get((S, j))
            if v is None:
                continue
            for i in range(m):
                if S >> i & 1:
                    continue
                key = (S | 1 << i, i)
                w = v + float(C[nodes[j], nodes[i]])
                if w < best.get(key, float("inf")):
                    best[key] = w
    full = (1 << m) - 1
    return min(best[(full, j)] + (float(C[nodes[j], g.start]) if closed else 0.0) for j in range(m))


def g2_vertices() -> dict[str, Any]:
    from shapeverify.planners.exploration import build

    rows = []
    for inst in _k2_instances():
        g = build(inst)
        confs = {frozenset(g.label(c)) for c in range(len(g.configs)) if c != g.start}
        pairs = set(inst.pairs())
        start_is_pair = frozenset(inst.start) in pairs
        rows.append(confs | ({frozenset(inst.start)} if start_is_pair else set()) == pairs)
    return {
        "holds": all(rows),
        "evidence": {"instances": len(rows), "equal": rows},
        "conclusion": f"V2 = the L1 pairs on all {len(rows)} instances",
    }


def g3_vertices() -> dict[str, Any]:
    from shapeverify.planners.exploration import build
    from shapeverify.planners.instances import mout, seed_small

    rows = {}
    for inst in (seed_small(3), mout(16)):
        g = build(inst)
        mine = {frozenset(g.label(c)) for c in range(len(g.configs))} - {frozenset(inst.start)}
        pairs = inst.pairs()
        brute = {
            frozenset(t)
            for t in combinations(inst.node_list(), 3)
            if any(p <= set(t) for p in pairs)
        }
        brute -= {frozenset(inst.start)}
        rows[inst.name] = [len(mine), len(brute), mine == brute]
    return {
        "holds": all(r[2] for r in rows.values()),
        "evidence": {k: f"{r[0]} configurations; brute force {r[1]}" for k, r in rows.items()},
        "conclusion": "V3 = every 3-subset of roadmap nodes that contains an L1 pair "
        "(Algorithm 2), by brute-force enumeration",
    }


def k2_open_path() -> dict[str, Any]:
    from shapeverify.planners.exploration import build
    from shapeverify.planners.solve import solve

    rows = []
    for inst in _k2_instances():
        g = build(inst)
        astar = solve(g, "dp", time_limit=60)
        nodes = [c for c in range(len(g.configs)) if c != g.start]
        hk = _held_karp(g, nodes)
        rows.append([inst.name, astar.status, astar.cost, hk])
    holds = all(r[1] == "optimal" and r[2] == r[3] for r in rows)
    return {
        "holds": holds if all(r[1] == "optimal" for r in rows) else None,
        "evidence": {r[0]: f"A* {r[2]:g} ({r[1]}), Held-Karp open path {r[3]:g}" for r in rows},
        "conclusion": "for k = 2 the least open path visiting every G2 vertex once (Algorithm 1) "
        f"costs exactly the optimal covering plan on all {len(rows)} hop-cost instances",
    }


def g3_example() -> dict[str, Any]:
    from shapeverify.planners.exploration import build
    from shapeverify.planners.instances import seed_small
    from shapeverify.planners.solve import solve

    g = build(seed_small(3))
    astar = solve(g, "dp", time_limit=60)
    cands = [c for c in range(len(g.configs)) if c != g.start and g.cover[c]]
    # Held–Karp over subsets of G3's vertices: the least cost of any order of any subset
    # that measures every pair (exact, independent of the A*'s bounds)
    C = g.cost_matrix()
    m = len(cands)
    best = {(1 << i, i): float(C[g.start, cands[i]]) for i in range(m)}
    opt = float("inf")
    for S in range(1, 1 << m):
        mask = g.cover[g.start]
        for i in range(m):
            if S >> i & 1:
                mask |= g.cover[cands[i]]
        for j in range(m):
            v = best.get((S, j))
            if v is None:
                continue
            if mask == g.full:
                opt = min(opt, v)
            for i in range(m):
                if not S >> i & 1:
                    key = (S | 1 << i, i)
                    w = v + float(C[cands[j], cands[i]])
                    if w < best.get(key, float("inf")):
                        best[key] = w
    return {
        "holds": astar.status == "optimal" and astar.cost == opt == 4.0,
        "evidence": {
            "A*": f"{astar.cost:g} ({astar.status})",
            "Held-Karp": f"{opt:g}",
            "plan": [list(g.label(c)) for c in astar.sequence],
        },
        "conclusion": "the optimal plan of the seed's k = 3 example costs 4 moves "
        "(A* and Held–Karp agree)",
    }


def mout_sequence() -> dict[str, Any]:
    from shapeverify.planners.exploration import build, sequence_of
    from shapeverify.planners.instances import MOUT_SEED_PLAN, mout
    from shapeverify.planners.plan import covers_all

    g = build(mout(16))
    seq = sequence_of(g, [tuple(c) for c in MOUT_SEED_PLAN])
    ok = seq is not None and covers_all(g, seq)
    return {
        "holds": ok,
        "evidence": {
            "configurations": len(MOUT_SEED_PLAN),
            "pairs": len(g.pairs),
            "all_configurations_of_G3": seq is not None,
        },
        "conclusion": f"the published {len(MOUT_SEED_PLAN)}-configuration sequence measures all "
        f"{len(g.pairs)} pairs of our MOUT-like radiomap",
    }


GREEDY_MARGIN = 0.10


def greedy_good() -> dict[str, Any]:
    from shapeverify.planners.exploration import build
    from shapeverify.planners.instances import mout
    from shapeverify.planners.solve import solve

    inst = mout(16)
    g = build(inst)
    greedy = solve(g, "greedy")
    opt = solve(g, "exact", time_limit=60)
    if opt.status != "optimal":
        return {"holds": None, "evidence": {"optimum": "not proven"}}
    holds = greedy.cost <= (1 + GREEDY_MARGIN) * opt.cost
    out: dict[str, Any] = {
        "holds": holds,
        "evidence": {
            "greedy": round(greedy.cost, 6),
            "optimum": round(opt.cost, 6),
            "ratio": round(greedy.cost / opt.cost, 4),
        },
        "value": f"greedy / optimum = {greedy.cost / opt.cost:.4f}",
        "conclusion": f"on the MOUT-like site (16 pairs) the greedy plan costs {greedy.cost:.1f} "
        f"against the proven optimum {opt.cost:.1f} ({100 * (greedy.cost / opt.cost - 1):.0f} % "
        "more): not within 10 %",
    }
    if not holds:
        out["witness"] = {
            "instance": inst.to_json(),
            "greedy": greedy.to_json(g),
            "better": opt.to_json(g),
        }
    return out


def check_greedy_witness(w: dict[str, Any]) -> tuple[bool, str]:
    """Both plans re-verified from the instance alone (planners.check); the better one
    must cost less than the greedy plan / 1.1."""
    from shapeverify.planners.check import check_plan
    from shapeverify.planners.instance import from_dict

    inst = from_dict(w["instance"])
    a, b = check_plan(w["greedy"], inst), check_plan(w["better"], inst)
    if not (a["ok"] and b["ok"]):
        return False, f"a plan fails its re-check: {a['problems'] + b['problems']}"
    if not b["cost"] * (1 + GREEDY_MARGIN) < a["cost"]:
        return False, "the better plan is not more than 10 % cheaper"
    more = 100 * (a["cost"] / b["cost"] - 1)
    return True, (
        f"plan check (networkx Dijkstra on the roadmap): greedy {a['cost']:.6g}, a covering "
        f"plan of {b['cost']:.6g}; the greedy plan costs {more:.1f} % more"
    )


def claims() -> list[Claim]:
    def c(id_: str, fn: Any, statement: str, title: str, prov: str, **kw: Any) -> Computed:
        return Computed(id=id_, title=title, provenance=prov, compute=fn, statement=statement, **kw)

    return [
        c(
            "3.1.2/algorithm-1/G2-vertices",
            g2_vertices,
            "V2 = L1 for k = 2",
            "Algorithm 1: the vertices of G2 are exactly the L1 pairs",
            f"{SEC}, Algorithm 1; seed example and three seeded grid roadmaps",
        ),
        c(
            "3.1.2/algorithm-2/G3-vertices",
            g3_vertices,
            "V3 = 3-subsets containing an L1 pair",
            "Algorithm 2: V3 holds every 3-subset of roadmap nodes that contains an L1 pair",
            f"{SEC}, Algorithm 2; seed example and the MOUT-like site",
        ),
        c(
            "3.1.2/algorithm-1/open-path-TSP",
            k2_open_path,
            "k = 2: least open path over V2 = optimal plan",
            "Algorithm 1: for k = 2 the minimum-cost open path visiting each G2 vertex once is "
            "an optimal exploration plan",
            f"{SEC}, Algorithm 1 ('compute minimum cost open path on G2')",
        ),
        c(
            "3.1.2/G3-example-optimum",
            g3_example,
            "optimal plan of the k = 3 example costs 4",
            "the seed's k = 3 example: an optimal plan from the start costs 4 moves",
            f"{SEC}, Figs. 3.4–3.5 ('the path {{1', 2', 4'}} with a total cost of 4')",
        ),
        c(
            "3.1.3/MOUT-published-sequence-covers",
            mout_sequence,
            "the published MOUT sequence measures every pair",
            "the seed's published MOUT plan measures every pair of our MOUT-like radiomap",
            f"{SEC}.3, the MOUT experiment's plan (our site only resembles the seed's)",
        ),
        c(
            "3.1.3/greedy-within-10-percent",
            greedy_good,
            "greedy ≤ 1.1 × optimum on the MOUT-like site",
            "the greedy plan of Sec. 3.1.2 is a good plan: within 10 % of the optimum on the "
            "MOUT-like site (16 pairs, k = 3)",
            f"{SEC}.2 ('a greedy algorithm is used'), read quantitatively",
            check_witness=check_greedy_witness,
            note="The seed calls the greedy plan good without a measure; 10 % is our reading.",
        ),
    ]
