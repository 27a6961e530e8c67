"""Benchmark: the whole claims ledger, and exact rewriting versus sympy's simplify.

Writes ``benchmarks/results/prove.json``.  Two measurements, in one run:

1. wall time of verifying the whole ledger (as ``shapeverify prove`` does) with one job
   and with ``--jobs`` parallel jobs, interleaved, repeated ``--repeats`` times: medians
   and the ratio, and a check that both give the same verdicts, derivation fingerprints
   and counterexamples; then the whole ``prove`` (reports and certificate pictures
   included) with ``--jobs``.  Target (#17): ≤ 30 s wall on this 2-core machine;
2. for the ledger's identity claims, the time of the engine's first rewriting pipeline
   (doit → together → cancel) next to a baseline of ``sympy.simplify`` on the same
   expression (capped at ``--cap`` seconds in a child process); per-claim ratios and their
   median.  The issue target is the ledger in under 60 s (aim 30 s) on a 2-core machine.

Run: ``python benchmarks/bench_prove.py [--repeats 2] [--cap 20] [--jobs 2] [--no-simplify]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import sympy as sp

from shapeverify.engine import Identity, verify_all
from shapeverify.engine.budget import run_with_budget
from shapeverify.engine.rewrite import apply
from shapeverify.proofs import ledger


def _pipeline(e: sp.Expr) -> bool:
    return apply(["doit", "together", "cancel"], e)[-1] == 0


def _simplify(e: sp.Expr) -> bool:
    return sp.simplify(e.doit()) == 0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--cap", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--no-simplify", dest="simplify", action="store_false")
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "prove.json")
    a = ap.parse_args()

    def fingerprint(results: list) -> list:
        return [
            (
                r.claim.id,
                r.verdict.value,
                None if r.derivation is None else [st.fingerprint for st in r.derivation.steps],
                None if r.counterexample is None else r.counterexample.point,
            )
            for r in results
        ]

    walls: dict[int, list[float]] = {1: [], a.jobs: []}
    prints = {}
    for _ in range(a.repeats):
        for j in (1, a.jobs):
            t0 = time.perf_counter()
            res = verify_all(ledger.all_claims(), seed=20261212, jobs=j)
            walls[j].append(time.perf_counter() - t0)
            prints[j] = fingerprint(res)
    same = prints[1] == prints[a.jobs]
    counts = {
        v: sum(1 for r in res if r.verdict.value == v) for v in ("PROVED", "REFUTED", "UNKNOWN")
    }
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "shapeverify.cli", "prove", "-o", tmp, "-j", str(a.jobs)],
            check=True,
            capture_output=True,
        )
        prove_wall = time.perf_counter() - t0
    rows = []
    for c in ledger.all_claims() if a.simplify else []:
        if not isinstance(c, Identity):
            continue
        p = run_with_budget(_pipeline, (c.expr,), a.cap)
        s = run_with_budget(_simplify, (c.expr,), a.cap)
        rows.append(
            {
                "id": c.id,
                "pipeline_s": round(p.seconds, 4),
                "pipeline_zero": bool(p.ok and p.value),
                "simplify_s": round(s.seconds, 4),
                "simplify_timed_out": s.timed_out,
                "simplify_zero": bool(s.ok and s.value),
                "ratio_simplify_over_pipeline": round(s.seconds / max(p.seconds, 1e-6), 2),
            }
        )
    ratios = [r["ratio_simplify_over_pipeline"] for r in rows]
    out = {
        "benchmark": "prove",
        "machine": {"platform": platform.platform(), "python": platform.python_version()},
        "sympy": sp.__version__,
        "ledger": {
            "claims": len(res),
            "verdicts": counts,
            "repeats": a.repeats,
            "jobs": a.jobs,
            "wall_seconds_j1": [round(w, 2) for w in walls[1]],
            f"wall_seconds_j{a.jobs}": [round(w, 2) for w in walls[a.jobs]],
            "median_wall_seconds_j1": round(statistics.median(walls[1]), 2),
            f"median_wall_seconds_j{a.jobs}": round(statistics.median(walls[a.jobs]), 2),
            "speedup": round(statistics.median(walls[1]) / statistics.median(walls[a.jobs]), 2),
            "same_results_for_every_jobs": same,
            "shapeverify_prove_wall_seconds": round(prove_wall, 2),
            "target_seconds": 30,
        },
        "rewrite_vs_simplify": {
            "identities": len(rows),
            "cap_seconds": a.cap,
            "median_ratio": statistics.median(ratios) if ratios else None,
            "simplify_timeouts": sum(r["simplify_timed_out"] for r in rows),
            "pipeline_proves": sum(r["pipeline_zero"] for r in rows),
            "simplify_proves": sum(r["simplify_zero"] for r in rows),
            "rows": rows,
        },
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    if not a.simplify and a.out.exists():  # keep the earlier rewrite-vs-simplify figures
        prev = json.loads(a.out.read_text()).get("rewrite_vs_simplify")
        if prev and prev.get("rows"):
            out["rewrite_vs_simplify"] = {**prev, "note": "from an earlier run (--no-simplify)"}
    a.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: out[k] for k in ("ledger",)}, indent=1))
    print({k: v for k, v in out["rewrite_vs_simplify"].items() if k != "rows"})


if __name__ == "__main__":
    main()
