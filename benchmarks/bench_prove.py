"""Benchmark: the whole claims ledger, and exact rewriting versus sympy's simplify.

Writes ``benchmarks/results/prove.json``.  Two measurements, in one run:

1. wall time of verifying the whole ledger (as ``shapeverify prove`` does), repeated
   ``--repeats`` times: median and spread;
2. for the ledger's identity claims, the time of the engine's first rewriting pipeline
   (doit → together → cancel) next to a baseline of ``sympy.simplify`` on the same
   expression (capped at ``--cap`` seconds in a child process); per-claim ratios and their
   median.  The issue target is the ledger in under 60 s (aim 30 s) on a 2-core machine.

Run: ``python benchmarks/bench_prove.py [--repeats 2] [--cap 20]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path

import sympy as sp

from proofs import ledger
from shapeverify.engine import Identity, verify_all
from shapeverify.engine.budget import run_with_budget
from shapeverify.engine.rewrite import apply


def _pipeline(e: sp.Expr) -> bool:
    return apply(["doit", "together", "cancel"], e)[-1] == 0


def _simplify(e: sp.Expr) -> bool:
    return sp.simplify(e.doit()) == 0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--cap", type=float, default=20.0)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "prove.json")
    a = ap.parse_args()

    walls = []
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        res = verify_all(ledger.all_claims(), budget=8.0, seed=20261212)
        walls.append(time.perf_counter() - t0)
    counts = {
        v: sum(1 for r in res if r.verdict.value == v) for v in ("PROVED", "REFUTED", "UNKNOWN")
    }
    rows = []
    for c in ledger.all_claims():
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
            "wall_seconds": [round(w, 2) for w in walls],
            "median_wall_seconds": round(statistics.median(walls), 2),
            "target_seconds": 60,
            "aim_seconds": 30,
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
    a.out.write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps({k: out[k] for k in ("ledger",)}, indent=1))
    print({k: v for k, v in out["rewrite_vs_simplify"].items() if k != "rows"})


if __name__ == "__main__":
    main()
