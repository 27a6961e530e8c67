"""Benchmark: falsification-campaign throughput on the three runners, in one run.

In-process (:class:`SerialRunner`), a local process pool (:class:`ProcessPoolRunner`, 2
spawned workers) and a Dask ``LocalCluster`` (:class:`DaskRunner`, 2 single-threaded
workers), on the same seeded instances of Fig. 4.10's setting (N 10–30, 0–3 failed robots,
t = 300, the c backend), without shrinking.  Reports instances per second (median of
``--repeats``), the pool's and Dask's start-up cost, and Dask's per-task overhead measured
on a task that does nothing.  Writes ``benchmarks/results/campaign.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
import tomllib
from pathlib import Path

from shapeverify import __version__
from shapeverify.campaigns.falsify import (
    DaskRunner,
    ProcessPoolRunner,
    Ranges,
    SerialRunner,
    campaign,
)
from shapeverify.scenario import resolve_scenario


def _noop(x: int) -> int:
    return x


def _short(x: int) -> int:
    """About 1 ms of arithmetic: a task far below Dask's per-task overhead."""
    acc = 0
    for k in range(20_000):
        acc = (acc + k * x) % 1_000_003
    return acc


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "campaign.json")
    a = ap.parse_args()
    base = tomllib.loads(Path(resolve_scenario("fig4_10")).read_text())
    rg = Ranges(n=(10, 30), failed=(0, 3), t_final=300)
    campaign(base, 2, 0, rg, SerialRunner(), do_shrink=False)  # compile the c library once
    rows = {}
    ref = None
    for name, make in (
        ("serial", SerialRunner),
        ("pool", lambda: ProcessPoolRunner(2)),
        ("dask_local", lambda: DaskRunner(None, 2)),
    ):
        walls = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            rep = campaign(base, a.instances, 0, rg, make(), do_shrink=False)
            walls.append(time.perf_counter() - t0)
        same = [(r["seed"], r.get("violations")) for r in rep["rows"]]
        ref = ref or same
        rows[name] = {
            "seconds_median": round(statistics.median(walls), 2),
            "instances_per_s": round(a.instances / statistics.median(walls), 1),
            "same_results_as_serial": same == ref,
        }
        print(name, rows[name], flush=True)
    t0 = time.perf_counter()
    n_noop = 2000
    out = list(DaskRunner(None, 2).map(_noop, range(n_noop)))
    total = time.perf_counter() - t0
    t0 = time.perf_counter()
    list(DaskRunner(None, 2).map(_noop, range(10)))
    startup = time.perf_counter() - t0
    per_task = (total - startup) / (n_noop - 10)
    # batching: 1 ms tasks, one per Dask task or 50 per Dask task (same results)
    batching = {}
    want = [_short(x) for x in range(2000)]
    serial = time.perf_counter()
    [_short(x) for x in range(2000)]
    serial = time.perf_counter() - serial
    for b in (1, 50):
        t0 = time.perf_counter()
        got = list(DaskRunner(None, 2, batch=b).map(_short, range(2000)))
        batching[f"batch_{b}"] = {
            "seconds": round(time.perf_counter() - t0, 2),
            "same_results": got == want,
        }
    batching["serial_seconds"] = round(serial, 2)
    res = {
        "benchmark": "campaign",
        "shapeverify": __version__,
        "machine": platform.platform(),
        "instances": a.instances,
        "setting": "fig4_10, N 10-30, 0-3 failed, t_final 300, c backend, no shrinking",
        "runners": rows,
        "dask_startup_seconds": round(startup, 2),
        "dask_per_task_overhead_ms": round(1e3 * per_task, 3),
        "noop_results_ok": out == list(range(n_noop)),
        "batching_2000_tasks_of_1ms": batching,
        "note": "a campaign instance takes about 0.2-0.6 s here, far above the per-task "
        "overhead, so campaigns run one instance per task; below ~20 ms a task, --batch "
        "pays (see batching_2000_tasks_of_1ms, Dask start-up included)",
    }
    print(res, flush=True)
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(res, indent=1) + "\n")


if __name__ == "__main__":
    main()
