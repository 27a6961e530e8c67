"""A 10,000-instance falsification campaign on a Dask LocalCluster, driven through the CLI,
with a worker killed and the campaign interrupted and resumed on the way (issue #10).

1. ``shapeverify falsify fig4_10 --instances 10000 --scheduler local …`` starts;
2. once ``--kill-at`` rows are in the results file one Dask worker process is killed with
   SIGKILL (the nanny restarts it; its task is retried);
3. once ``--interrupt-at`` rows are in, the CLI gets SIGINT (Ctrl-C) and must exit 130,
   keeping every finished row;
4. the same command with ``--resume`` finishes the campaign;
5. checks: exactly one row per seed (nothing lost, nothing duplicated), and ``--sample``
   seeds drawn with a fixed seed re-run in-process give identical rows (team size,
   failed robots, violations, steps).

Writes ``benchmarks/results/campaign_10k.json`` (timings, throughput, what was killed and
when, the verdict counts, the in-process comparison); the campaign's own files go to
``--out`` (default ``runs/campaign_10k``, not committed: the rows file is several MB).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import psutil

from shapeverify import __version__
from shapeverify.campaigns.falsify import Ranges, _run_seed
from shapeverify.scenario import resolve_scenario

ROOT = Path(__file__).resolve().parents[1]


def _rows(path: Path) -> int:
    if not path.exists():
        return 0
    with path.open("rb") as fh:
        return sum(1 for ln in fh if ln.endswith(b"\n"))


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _workers(pid: int) -> list[psutil.Process]:
    """Dask worker processes: spawned children of the CLI (not the resource tracker)."""
    out = []
    for c in psutil.Process(pid).children(recursive=True):
        try:
            cmd = " ".join(c.cmdline())
        except psutil.Error:
            continue
        if "multiprocessing.spawn" in cmd or "spawn_main" in cmd:
            out.append(c)
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--instances", type=int, default=10_000)
    ap.add_argument("--kill-at", type=int, default=1500)
    ap.add_argument("--interrupt-at", type=int, default=5000)
    ap.add_argument("--sample", type=int, default=200)
    ap.add_argument("--t-final", type=float, default=50.0)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "campaign_10k")
    ap.add_argument(
        "--result", type=Path, default=ROOT / "benchmarks" / "results" / "campaign_10k.json"
    )
    a = ap.parse_args()
    a.out.mkdir(parents=True, exist_ok=True)
    opts = [
        "fig4_10", "--instances", str(a.instances), "--n-min", "10", "--n-max", "30",
        "--failed-min", "0", "--failed-max", "3", "--t-final", str(a.t_final),
        "--scheduler", "local", "--workers", "2", "--no-shrink", "-o", str(a.out),
    ]  # fmt: skip
    cmd = [sys.executable, "-m", "shapeverify.cli", "falsify", *opts]
    rows_file = a.out / "rows_fig4_10_seed0.jsonl"
    if rows_file.exists():
        rows_file.unlink()
    log: dict = {"command": " ".join(["shapeverify", "falsify", *opts])}
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    t0 = time.perf_counter()
    # the CLI's output goes to a file: a pipe nobody reads while we poll would fill up
    # (Dask logs a traceback when the worker is killed) and block the CLI
    log1 = (a.out / "first_run.log").open("w")
    # Ctrl-C must reach the CLI even when this driver runs in the background (a
    # non-interactive shell starts background jobs with SIGINT ignored, and Python keeps
    # an inherited SIG_IGN instead of raising KeyboardInterrupt)
    p = subprocess.Popen(
        cmd, stdout=log1, stderr=subprocess.STDOUT, env=env, preexec_fn=_default_sigint
    )
    killed = None
    while p.poll() is None:
        n = _rows(rows_file)
        if killed is None and n >= a.kill_at:
            ws = _workers(p.pid)
            if ws:
                ws[0].send_signal(signal.SIGKILL)
                killed = {"rows_before": n, "pid": ws[0].pid, "t": time.perf_counter() - t0}
        if killed is not None and n >= a.interrupt_at:
            p.send_signal(signal.SIGINT)
            break
        time.sleep(0.2)
    p.wait(timeout=300)
    log1.close()
    out1 = (a.out / "first_run.log").read_bytes()
    t1 = time.perf_counter()
    first = {
        "exit_code": p.returncode,
        "rows_after_interrupt": _rows(rows_file),
        "seconds": round(t1 - t0, 1),
        "output_tail": out1.decode(errors="replace").strip().splitlines()[-3:],
    }
    p2 = subprocess.run([*cmd, "--resume"], capture_output=True, text=True, env=env)
    t2 = time.perf_counter()
    second = {
        "exit_code": p2.returncode,
        "seconds": round(t2 - t1, 1),
        "output_tail": (p2.stdout + p2.stderr).strip().splitlines()[-12:],
    }
    rows = [json.loads(ln) for ln in rows_file.read_text().splitlines() if ln.strip()]
    seeds = [r["seed"] for r in rows]
    complete = sorted(seeds) == list(range(a.instances))
    # the same instances in-process
    base = tomllib.loads(Path(resolve_scenario("fig4_10")).read_text())
    rg = Ranges(n=(10, 30), failed=(0, 3), t_final=a.t_final)
    pick = sorted(np.random.default_rng(2026).choice(a.instances, a.sample, replace=False))
    by_seed = {r["seed"]: r for r in rows}
    keys = ("seed", "n", "failed", "violations", "steps", "skipped")
    mism = []
    t3 = time.perf_counter()
    for s in pick:
        ref = _run_seed((base, int(s), rg))
        if {k: ref.get(k) for k in keys} != {k: by_seed[int(s)].get(k) for k in keys}:
            mism.append(int(s))
    t4 = time.perf_counter()
    rep = json.loads((a.out / "falsify_fig4_10.json").read_text()) if p2.returncode == 0 else {}
    busy = sum(r["seconds"] for r in rows)
    log.update(
        {
            "shapeverify": __version__,
            "python": platform.python_version(),
            "machine": f"{platform.machine()}, {os.cpu_count()} cores",
            "instances": a.instances,
            "worker_killed": killed,
            "first_run": first,
            "resumed_run": second,
            "rows": len(rows),
            "unique_seeds": len(set(seeds)),
            "complete_without_duplicates": complete and len(seeds) == a.instances,
            "wall_seconds_total": round(t2 - t0, 1),
            "instances_per_second": round(a.instances / (t2 - t0), 2),
            "instance_seconds_median": float(np.median([r["seconds"] for r in rows])),
            "instance_seconds_sum": round(busy, 1),
            "in_process_comparison": {
                "sampled_seeds": len(pick),
                "mismatches": mism,
                "seconds": round(t4 - t3, 1),
            },
            "violations": rep.get("violations"),
            "ran": rep.get("ran"),
            "skipped": rep.get("skipped"),
            "counterexamples": [
                {k: c[k] for k in ("property", "kind", "seed", "trajectory_sha256")}
                for c in rep.get("counterexamples", [])
            ],
        }
    )
    a.result.parent.mkdir(parents=True, exist_ok=True)
    a.result.write_text(json.dumps(log, indent=1) + "\n")
    print(
        json.dumps(
            {
                k: log[k]
                for k in (
                    "rows",
                    "complete_without_duplicates",
                    "instances_per_second",
                    "violations",
                )
            },
            indent=1,
        )
    )
    ok = complete and not mism and first["exit_code"] == 130 and p2.returncode == 0 and killed
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
