"""Benchmark: certified branch-and-bound versus the sampling density it replaces.

Writes ``benchmarks/results/certified.json``: for each region claim of the ledger, the
median time (over ``--repeats``) to build and re-check the certificate, the number of
boxes and the depth, and -- as the comparison the issue asks for -- the number of
floating-point samples a uniform grid would need to reach the resolution of the smallest
box of the certificate (area / smallest box area).  Sampling never proves anything; the
number says how much evaluation a "dense enough" sampling argument would cost.  The
target: the seed star's critical-point claim in ≤ 5 s.  dReal, the usual tool for this,
does not install on Python 3.11 here, so it is not run.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from fractions import Fraction
from pathlib import Path

from shapeverify.engine.certified import RegionSign, branch_and_bound, check_certificate
from shapeverify.proofs import regions


def _smallest(node: dict) -> Fraction:
    if "children" in node:
        return min(_smallest(c) for c in node["children"])
    v = Fraction(1)
    for a, b in node["box"]:
        v *= Fraction(b) - Fraction(a)
    return v


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument(
        "--out", type=Path, default=Path(__file__).parent / "results" / "certified.json"
    )
    a = ap.parse_args()
    rows = []
    for c in regions.claims():
        if not isinstance(c, RegionSign):
            continue
        times, checks = [], []
        cert = None
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            cert = branch_and_bound(c, 30.0)
            times.append(time.perf_counter() - t0)
            t1 = time.perf_counter()
            ok, _ = check_certificate(c, cert.to_json())
            checks.append(time.perf_counter() - t1)
        assert cert is not None
        box_vol = Fraction(1)
        for lo, hi in c.root_box():
            box_vol *= hi - lo
        small = _smallest(cert.to_json()["tree"])
        rows.append(
            {
                "claim": c.id,
                "proved": not cert.undecided and ok,
                "boxes": cert.leaves,
                "depth": cert.depth,
                "median_bnb_seconds": round(statistics.median(times), 5),
                "median_check_seconds": round(statistics.median(checks), 5),
                "equivalent_grid_samples": float(box_vol / small),
                "ratio_samples_per_box": float(box_vol / small) / cert.leaves,
            }
        )
        print(rows[-1])
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(
        json.dumps(
            {
                "benchmark": "certified",
                "repeats": a.repeats,
                "target_star_seconds": 5,
                "rows": rows,
            },
            indent=1,
        )
        + "\n"
    )


if __name__ == "__main__":
    main()
