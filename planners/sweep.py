"""Planner benchmark sweeps over many seeded random roadmaps, run as a campaign.

One task per roadmap (family, n, k, seed): the roadmap is drawn from its seed
(:func:`shapeverify.planners.instances.random_instance`), the exact portfolio runs with its time
limit
and the heuristics run beside it; the task's row says, per method, the cost, status, proven
bound and time, and the gap of each heuristic to the exact plan (to the optimum when it is
proven, else to the exact method's best plan, flagged).  Tasks go through
:mod:`shapeverify.campaigns.runner` (in-process, process pool or Dask) and stream to a JSON-lines
file; ``resume`` skips the roadmaps already there.  Timings depend on how many tasks share
the machine: the summary states the runner.
"""

from __future__ import annotations

import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .compare import methods_for, versions
from .errors import PlannerError
from .exploration import build
from .instances import random_instance
from .solve import solve

FAMILIES = ("grid", "geometric", "urban")


def _task(args: tuple[str, int, int, int, int | None, float, bool]) -> dict[str, Any]:
    family, n, k, seed, pairs, time_limit, quick = args
    t0 = time.perf_counter()
    inst = random_instance(family, n, k, pairs=pairs, seed=seed)
    g = build(inst)
    methods: dict[str, dict[str, Any]] = {}
    for m in methods_for(inst, quick):
        try:
            p = solve(g, m, time_limit=time_limit)
        except PlannerError as exc:
            methods[m] = {"error": str(exc)}
            continue
        methods[m] = {
            "method": p.method,
            "cost": p.cost,
            "status": p.status,
            "lower_bound": p.lower_bound,
            "seconds": round(p.seconds, 4),
        }
    ex = methods.get("exact", {})
    ref = ex.get("cost")
    proven = ex.get("status") == "optimal"
    for r in methods.values():
        if ref and "cost" in r:
            r["gap_to_exact"] = (r["cost"] - ref) / ref
    return {
        "key": [family, n, k, seed],
        "instance": inst.name,
        "pairs": len(g.pairs),
        "configurations": len(g.configs),
        "exact_proven": proven,
        "methods": methods,
        "seconds": round(time.perf_counter() - t0, 3),
    }


def sweep(
    families: tuple[str, ...] | list[str],
    sizes: tuple[int, ...] | list[int],
    k: int,
    count: int,
    seed0: int = 0,
    pairs: int | None = None,
    time_limit: float = 10.0,
    quick: bool = True,
    runner: Any = None,
    rows_file: Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run the sweep; returns the rows and per-(family, n) summaries."""
    from shapeverify.campaigns.runner import SerialRunner, run_tasks

    bad = [f for f in families if f not in FAMILIES]
    if bad:
        raise PlannerError(f"unknown roadmap families {bad}; choose from {', '.join(FAMILIES)}")
    if count < 1 or not sizes or min(sizes) < 4 or k < 2:
        raise PlannerError("a sweep needs count ≥ 1, sizes ≥ 4 and k ≥ 2")
    tasks = [
        ((f, n, k, s), (f, n, k, s, pairs, time_limit, quick))
        for f in families
        for n in sizes
        for s in range(seed0, seed0 + count)
    ]
    t0 = time.perf_counter()
    rows, resumed = run_tasks(
        _task,
        [(list(key), payload) for key, payload in tasks],
        runner,
        key="key",
        rows_file=rows_file,
        resume=resume,
        progress=progress,
    )
    ordered = list(rows.values())
    summary = []
    for f in families:
        for n in sizes:
            grp = [r for r in ordered if r["key"][0] == f and r["key"][1] == n]
            entry: dict[str, Any] = {
                "family": f,
                "n": n,
                "roadmaps": len(grp),
                "exact_proven": sum(r["exact_proven"] for r in grp),
                "exact_seconds_median": statistics.median(
                    r["methods"]["exact"]["seconds"]
                    for r in grp
                    if "seconds" in r["methods"].get("exact", {})
                )
                if grp
                else None,
            }
            for m in {m for r in grp for m in r["methods"]} - {"exact"}:
                gaps = [
                    r["methods"][m]["gap_to_exact"]
                    for r in grp
                    if r["exact_proven"] and "gap_to_exact" in r["methods"].get(m, {})
                ]
                if gaps:
                    entry[m] = {
                        "median_gap": statistics.median(gaps),
                        "max_gap": max(gaps),
                        "optimal_share": sum(g <= 1e-9 for g in gaps) / len(gaps),
                        "over": len(gaps),
                    }
            summary.append(entry)
    return {
        "versions": versions(),
        "runner": (runner or SerialRunner()).describe(),
        "families": list(families),
        "sizes": list(sizes),
        "k": k,
        "count": count,
        "seeds": [seed0, seed0 + count - 1],
        "pairs": pairs,
        "time_limit_s": time_limit,
        "quick_methods": quick,
        "resumed": resumed,
        "seconds": round(time.perf_counter() - t0, 2),
        "summary": summary,
        "rows": ordered,
    }


def markdown(rep: dict[str, Any]) -> str:
    lines = [
        "# Planner sweep: exact versus heuristics on seeded random roadmaps",
        "",
        f"k = {rep['k']}, {rep['count']} roadmaps per family and size (seeds "
        f"{rep['seeds'][0]}..{rep['seeds'][1]}), |L1| = {rep['pairs'] or 'n'}, time limit "
        f"{rep['time_limit_s']} s per method; run on {rep['runner']} in {rep['seconds']} s "
        "(times are measured with the runner's parallel load). Gaps are to the proven "
        "optimum, over the roadmaps where the exact method proved it.",
        "",
        "| family | n | proven optimal | exact median s | method | median gap | max gap "
        "| share optimal |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for e in rep["summary"]:
        ms = sorted(k for k in e if isinstance(e[k], dict))
        first = True
        for m in ms or [""]:
            head = (
                f"| {e['family']} | {e['n']} | {e['exact_proven']}/{e['roadmaps']} "
                f"| {e['exact_seconds_median']:.3g} "
                if first
                else "| | | | "
            )
            first = False
            if not m:
                lines.append(head + "| — | — | — | — |")
                continue
            s = e[m]
            lines.append(
                head + f"| {m} | {100 * s['median_gap']:.1f} % | {100 * s['max_gap']:.1f} % "
                f"| {100 * s['optimal_share']:.0f} % |"
            )
    return "\n".join(lines) + "\n"


def write(rep: dict[str, Any], out_dir: Path, stem: str = "planner_sweep") -> list[Path]:
    from shapeverify.safety import ReportSet, check_name, ensure_out_dir

    check_name(stem, "report name")
    ensure_out_dir(out_dir)
    with ReportSet(out_dir) as rs:
        pj = rs.add(f"{stem}.json", json.dumps(rep, indent=1, default=str) + "\n")
        pm = rs.add(f"{stem}.md", markdown(rep))
    return [pj, pm]
