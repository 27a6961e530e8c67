"""Benchmark: exact planners against heuristics and against the previous exact methods,
in one run, on this machine.

Writes ``benchmarks/results/planners.json`` with, side by side:

* MOUT-scale (13 nodes, k = 3, |L1| = 12..20): median time to proven optimality of the
  exact portfolio (target ≤ 10 s, stretch ≤ 1 s) over ``--repeat`` runs, next to the
  baseline (the A* with the single-pair bound and no incumbent), greedy's gap;
* random roadmaps n = 20, 30, 40 (k = 3, |L1| ≈ n): status and gap after the time limit,
  next to the same baseline;
* exact TSP on the TSPLIB files by SCIP branch-and-cut and by cvxpy rounds (HiGHS), both
  reported (the published optimum counts as proven when either proves it), next to LKH
  (elkai), OR-Tools and Christofides gaps and times;
* exact covering tour (GTSP) on the GTSPLIB files, branch-and-cut against cvxpy rounds;
* the exploration MILPs on urban, grid and geometric roadmaps of 8–12 nodes and MOUT
  |L1| = 12–16: the multi-commodity-flow model through cvxpy (HiGHS, SCIP) next to SCIP
  branch-and-cut, each checked against the A*'s optimum (``--limit`` per solve).

Run: ``python benchmarks/bench_planners.py [--limit 60] [--only mout,random,milp,tsp,gtsp]``;
parts not run are kept from the existing results file.
"""

from __future__ import annotations

import argparse
import json
import platform
import resource
import statistics
import time
from pathlib import Path

from shapeverify.planners import astar, exact, heuristics, tsplib
from shapeverify.planners.branch_cut import covering_tour_bc
from shapeverify.planners.exploration import build
from shapeverify.planners.instances import mout as mout_instance
from shapeverify.planners.instances import random_instance
from shapeverify.planners.milp_flow import flow_milp
from shapeverify.planners.solve import solve

#: vendored TSPLIB/GTSPLIB instances (provenance and checksums: data/README.md, data/SHA256SUMS)
DATA = Path(__file__).resolve().parents[1] / "data"
TSP_OPT = {
    "eil51": 426,
    "berlin52": 7542,
    "st70": 675,
    "eil76": 538,
    "pr76": 108159,
    "kroA100": 21282,
    "rat99": 1211,
    "ulysses16": 6859,
    "burma14": 3323,
}
GTSP_OPT = {
    "11eil51": 174,
    "11berlin52": 4040,
    "14st70": 316,
    "16eil76": 209,
    "16pr76": 64925,
    "20rat99": 497,
    "20kroA100": 9711,
}


def bench_mout(limit: float, repeat: int = 3) -> list[dict]:
    rows = []
    for L in (12, 14, 16, 18, 20):
        g = build(mout_instance(L))
        g.cost_matrix()
        times, p = [], None
        for _ in range(repeat):
            t0 = time.perf_counter()
            p = solve(g, "exact", time_limit=limit)
            times.append(time.perf_counter() - t0)
        assert p is not None
        base = exact.solve_dp(g, time_limit=limit, pair_bound=False, dominance=False)
        gr = solve(g, "greedy")
        med = statistics.median(times)
        rows.append(
            {
                "pairs": L,
                "configurations": len(g.configs),
                "status": p.status,
                "cost": p.cost,
                "bound": p.lower_bound,
                "seconds_median": round(med, 3),
                "seconds_all": [round(t, 3) for t in times],
                "method": p.method,
                "stages": p.details.get("stages"),
                "search": {k: p.details.get(k) for k in ("expanded", "generated", "dominated")},
                "baseline": "A*, single-pair bound, no incumbent, no dominance (session 1)",
                "baseline_status": base.status,
                "baseline_bound": base.lower_bound,
                "baseline_seconds": round(base.seconds, 3),
                "speedup_vs_baseline": round(base.seconds / med, 1)
                if base.status == "optimal"
                else None,
                "greedy_cost": gr.cost,
                "greedy_gap": (gr.cost - p.cost) / p.cost if p.status == "optimal" else None,
                "target_seconds": 10,
            }
        )
        print("mout", rows[-1])
    return rows


def bench_random(limit: float) -> list[dict]:
    rows = []
    for n in (20, 30, 40):
        g = build(random_instance("urban", n, 3, pairs=n, seed=n))
        t0 = time.perf_counter()
        p = solve(g, "exact", time_limit=limit)
        dt = time.perf_counter() - t0
        # the process's peak so far (this run and the sizes before it): an upper bound
        peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        # the same portfolio with the A*'s Python loop (before the compiled loop)
        keep_min = astar.COMPILED_MIN_CONFIGS
        astar.COMPILED_MIN_CONFIGS = 1 << 62
        try:
            q = solve(g, "exact", time_limit=limit)
        finally:
            astar.COMPILED_MIN_CONFIGS = keep_min
        base = exact.solve_dp(g, time_limit=limit, pair_bound=False, dominance=False)
        gr = solve(g, "greedy")
        rows.append(
            {
                "n": n,
                "seed": n,
                "pairs": len(g.pairs),
                "configurations": len(g.configs),
                "status": p.status,
                "cost": p.cost,
                "bound": p.lower_bound,
                "gap": p.gap,
                "seconds": round(dt, 3),
                "stages": p.details.get("stages"),
                "peak_rss_mib_so_far": round(peak_mib, 1),
                "search": {k: p.details.get(k) for k in ("expanded", "generated", "dominated")},
                "python_loop": {
                    "status": q.status,
                    "cost": q.cost,
                    "bound": q.lower_bound,
                    "gap": q.gap,
                    "expanded": q.details.get("expanded"),
                },
                "baseline": "A*, single-pair bound, no incumbent, no dominance (session 1)",
                "baseline_status": base.status,
                "baseline_bound": base.lower_bound,
                "baseline_seconds": round(base.seconds, 3),
                "greedy_cost": gr.cost,
                "greedy_gap_to_best": (gr.cost - p.cost) / p.cost,
            }
        )
        print("random", rows[-1])
    return rows


def bench_tsp(limit: float) -> list[dict]:
    rows = []
    for name, opt in TSP_OPT.items():
        t = tsplib.read(DATA / "tsplib" / f"{name}.tsp")
        C = t.matrix()
        n = len(C)
        t0 = time.perf_counter()
        r = covering_tour_bc(C, [[i] for i in range(n)], root=0, time_limit=limit)
        t_bc = time.perf_counter() - t0
        t0 = time.perf_counter()
        b = exact.covering_tour_milp(C, [[i] for i in range(n)], root=0, time_limit=limit)
        t_cvx = time.perf_counter() - t0
        row = {
            "instance": name,
            "n": n,
            "published": opt,
            "bc_cost": r.cost,
            "bc_status": r.status,
            "bc_bound": r.lower_bound,
            "bc_seconds": round(t_bc, 3),
            "cvxpy_rounds_cost": b.cost,
            "cvxpy_rounds_status": b.status,
            "cvxpy_rounds_bound": b.lower_bound,
            "cvxpy_rounds_seconds": round(t_cvx, 3),
            "cvxpy_rounds": b.rounds,
            "proved_published": any(q.status == "optimal" and q.cost == opt for q in (r, b)),
            "proved_by": [m for m, q in (("bc", r), ("cvxpy", b)) if q.status == "optimal"],
        }
        for m in ("lkh", "ortools", "christofides"):
            t1 = time.perf_counter()
            order = heuristics.order_tour(C, m, start=0, time_limit=5.0)
            c = exact.tour_cost(C, order)
            row[f"{m}_cost"] = c
            row[f"{m}_gap"] = (c - opt) / opt
            row[f"{m}_seconds"] = round(time.perf_counter() - t1, 3)
        rows.append(row)
        print("tsp", row)
    return rows


def bench_gtsp(limit: float) -> list[dict]:
    rows = []
    for name, opt in GTSP_OPT.items():
        t = tsplib.read(DATA / "gtsplib" / f"{name}.gtsp")
        C = t.matrix()
        t0 = time.perf_counter()
        r = covering_tour_bc(C, t.clusters or [], time_limit=limit, partition=True)
        t_bc = time.perf_counter() - t0
        t0 = time.perf_counter()
        b = exact.covering_tour_milp(
            C, t.clusters or [], root=None, time_limit=limit, partition=True
        )
        t_cvx = time.perf_counter() - t0
        rows.append(
            {
                "instance": name,
                "n": len(C),
                "clusters": len(t.clusters or []),
                "published": opt,
                "method": "SCIP branch-and-cut (PySCIPOpt)",
                "cost": r.cost,
                "status": r.status,
                "bound": r.lower_bound,
                "seconds": round(t_bc, 3),
                "bb_nodes": r.rounds,
                "cuts": r.cuts,
                "proved_published": r.status == "optimal" and r.cost == opt,
                "baseline": "cvxpy + HiGHS, cuts in rounds (session 1)",
                "baseline_status": b.status,
                "baseline_cost": b.cost,
                "baseline_bound": b.lower_bound,
                "baseline_seconds": round(t_cvx, 3),
            }
        )
        print("gtsp", rows[-1])
    return rows


#: the MILP rows: every kind at 8, 10 and 12 roadmap nodes (seed = n), and MOUT |L1| 12–16
MILP_SET = [(kind, n) for kind in ("urban", "grid", "geometric") for n in (8, 10, 12)] + [
    ("mout", L) for L in (12, 14, 16)
]


def bench_milp(limit: float) -> list[dict]:
    """The exploration MILPs on small instances, each against the A*'s proven optimum: the
    multi-commodity-flow model through cvxpy (HiGHS and SCIP from the portfolio's
    incumbent, HiGHS without an incumbent and without pair flows) and, as the baseline,
    SCIP branch-and-cut on the covering tour (the MILP before the flow model)."""
    rows = []
    for kind, n in MILP_SET:
        inst = mout_instance(n) if kind == "mout" else random_instance(kind, n, 3, pairs=n, seed=n)
        g = build(inst)
        a = exact.solve_dp(g, time_limit=600)
        row: dict = {
            "instance": inst.name,
            "configurations": len(g.configs),
            "pairs": len(g.pairs),
            "astar_status": a.status,
            "optimum": a.cost,
        }
        # the default (`plan solve --method milp`): the portfolio's incumbent, then the
        # flow model reduced to cheaper walks (planners/milp_fixing.py); the incumbent's
        # time is counted in the MILP's.  Beside it: the same model without an incumbent
        # (last session's default), without pair flows, and the covering-tour baseline
        runs = {
            "flow_highs": lambda g=g: solve(g, "milp", time_limit=limit, solver="highs"),
            "flow_highs_no_incumbent": lambda g=g: exact.solve_milp(g, limit, "highs"),
            "flow_highs_plain": lambda g=g: flow_milp(g, limit, "highs", pair_flows=0),
            "flow_scip": lambda g=g: solve(g, "milp", time_limit=limit, solver="scip"),
            "bc": lambda g=g: exact.solve_milp(g, limit, "bc"),
        }
        for tag, run in runs.items():
            t0 = time.perf_counter()
            p = run()
            dt = time.perf_counter() - t0
            agrees = p.status != "optimal" or abs(p.cost - a.cost) <= 1e-6 * a.cost
            row.update({
                f"{tag}_status": p.status, f"{tag}_cost": p.cost,
                f"{tag}_bound": p.lower_bound, f"{tag}_seconds": round(dt, 3),
                f"{tag}_agrees": bool(agrees),
            })  # fmt: skip
            if "pair_flows_added" in p.details:
                row[f"{tag}_pair_flows"] = p.details["pair_flows_added"]
            if "fixing" in p.details:
                fx = p.details["fixing"]
                row[f"{tag}_fixing"] = {
                    "incumbent": fx["incumbent"], "lp_bound": fx["lp_bound"],
                    "arcs": [fx["arcs_before"], p.details.get("arcs")],
                    "rounds": len(fx["rounds"]), "proof": p.details.get("proof"),
                }  # fmt: skip
        rows.append(row)
        print("milp", row, flush=True)
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=float, default=60.0)
    ap.add_argument("--only", default="mout,random,milp,tsp,gtsp")
    ap.add_argument("--repeat", type=int, default=3, help="MOUT runs per size (median)")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "planners.json")
    a = ap.parse_args()
    parts = a.only.split(",")
    out = json.loads(a.out.read_text()) if a.out.exists() else {}
    import pyscipopt

    out.update(
        {
            "benchmark": "planners",
            "machine": platform.platform(),
            "limit_seconds_last_run": a.limit,
            "versions": {
                "pyscipopt": pyscipopt.__version__,
                "scip": str(pyscipopt.Model().version()),
            },
        }
    )
    for name, fn in (
        ("mout", bench_mout),
        ("random", bench_random),
        ("milp", bench_milp),
        ("tsp", bench_tsp),
        ("gtsp", bench_gtsp),
    ):
        if name in parts:
            out[name] = fn(a.limit, a.repeat) if name == "mout" else fn(a.limit)
            out.setdefault("limit_seconds_by_part", {})[name] = a.limit
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1, default=str) + "\n")


if __name__ == "__main__":
    main()
