"""Benchmark: exact planners against heuristics, in one run, on this machine.

Writes ``benchmarks/results/planners.json`` with, side by side:

* MOUT-scale (13 nodes, k = 3, |L1| = 12..20): time to proven optimality (target ≤ 10 s),
  greedy's gap;
* random roadmaps n = 20, 30, 40 (k = 3, |L1| ≈ n): status and gap after the time limit;
* exact TSP on the TSPLIB files (published optimum proven?) next to LKH (elkai), OR-Tools
  and Christofides gaps and times;
* exact covering tour (GTSP) on the GTSPLIB files against the published optima.

Run: ``python benchmarks/bench_planners.py [--limit 60] [--only mout,random,tsp,gtsp]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from planners import exact, heuristics, tsplib
from planners.exploration import build
from planners.instances import mout as mout_instance
from planners.instances import random_instance
from planners.solve import solve

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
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


def bench_mout(limit: float) -> list[dict]:
    rows = []
    for L in (12, 14, 16, 18, 20):
        g = build(mout_instance(L))
        t0 = time.perf_counter()
        p = solve(g, "exact", time_limit=limit)
        dt = time.perf_counter() - t0
        gr = solve(g, "greedy")
        rows.append(
            {
                "pairs": L,
                "configurations": len(g.configs),
                "status": p.status,
                "cost": p.cost,
                "bound": p.lower_bound,
                "seconds": round(dt, 3),
                "method": p.method,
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
        gr = solve(g, "greedy")
        rows.append(
            {
                "n": n,
                "pairs": len(g.pairs),
                "configurations": len(g.configs),
                "status": p.status,
                "cost": p.cost,
                "bound": p.lower_bound,
                "gap": p.gap,
                "seconds": round(dt, 3),
                "greedy_cost": gr.cost,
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
        r = exact.covering_tour_milp(C, [[i] for i in range(n)], root=0, time_limit=limit)
        row = {
            "instance": name,
            "n": n,
            "published": opt,
            "exact_cost": r.cost,
            "exact_status": r.status,
            "exact_bound": r.lower_bound,
            "exact_seconds": round(time.perf_counter() - t0, 3),
            "rounds": r.rounds,
            "proved_published": r.status == "optimal" and r.cost == opt,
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
        r = exact.covering_tour_milp(
            C, t.clusters or [], root=None, time_limit=limit, partition=True
        )
        rows.append(
            {
                "instance": name,
                "n": len(C),
                "clusters": len(t.clusters or []),
                "published": opt,
                "cost": r.cost,
                "status": r.status,
                "bound": r.lower_bound,
                "seconds": round(time.perf_counter() - t0, 3),
                "rounds": r.rounds,
                "cuts": r.cuts,
                "proved_published": r.status == "optimal" and r.cost == opt,
            }
        )
        print("gtsp", rows[-1])
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--limit", type=float, default=60.0)
    ap.add_argument("--only", default="mout,random,tsp,gtsp")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "planners.json")
    a = ap.parse_args()
    parts = a.only.split(",")
    out = {"benchmark": "planners", "machine": platform.platform(), "limit_seconds": a.limit}
    for name, fn in (
        ("mout", bench_mout),
        ("random", bench_random),
        ("tsp", bench_tsp),
        ("gtsp", bench_gtsp),
    ):
        if name in parts:
            out[name] = fn(a.limit)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1, default=str) + "\n")


if __name__ == "__main__":
    main()
