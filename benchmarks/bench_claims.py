"""Benchmark: the claims benchmark of issue #18 — shapeverify against z3 alone.

Runs every claim of ``benchmarks/claims/*.toml`` (true claims about a circle, an ellipse,
a superellipse and the seed's star, written independently of the ledger: identities,
region signs, monotonicity, Lipschitz bounds, critical points, Hessians on regions and at
points) through the full chain (:func:`shapeverify.engine.verify`), and — in the same run,
on the same claims — z3's nonlinear real arithmetic alone, as a competent user would call
it: the claim's negation over the region handed to ``nlsat`` with the same deterministic
resource limit, "proved" on unsat.  z3 alone does not check that the expression is defined
on the region (a division by zero or a root of a negative number); shapeverify does.

Writes ``benchmarks/results/claims.json``: per claim the verdict, evidence and seconds of
each, and per class (identity, region sign, gradient kinds, critical points, Hessian) the
share PROVED and the median time.  Targets: ≥ 90 % PROVED, each claim under 10 s, and
shapeverify at least as strong as z3 alone on every class.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Any

import sympy as sp

from shapeverify.claimfile import load_claim_file
from shapeverify.engine import Verdict, verify
from shapeverify.engine.certified import RegionSign
from shapeverify.engine.claims import PSD, Identity, Limit
from shapeverify.engine.critical import CriticalSet
from shapeverify.engine.decide import RLIMIT, NotAlgebraic, _check, translate

HERE = Path(__file__).parent


def _class(claim: Any) -> str:
    note = getattr(claim, "note", "") or ""
    if isinstance(claim, Identity):
        return "identity"
    if isinstance(claim, CriticalSet):
        return "critical points"
    if isinstance(claim, PSD) or note.startswith("PSD"):
        return "hessian"
    if isinstance(claim, RegionSign) and note:
        return "gradient (monotone, lipschitz, no critical point)"
    if isinstance(claim, Limit):
        return "limit"
    return "region sign"


def z3_alone(claim: Any) -> str:
    """z3 nlsat on the claim's negation: proved (unsat), refuted (sat), unknown, n/a."""

    try:
        if isinstance(claim, RegionSign):
            q = translate(claim)
            facts = [*q.closed_region, *q.definitions, q.violation]
        elif isinstance(claim, CriticalSet):
            gx, gy = claim.gradient()
            q = translate(claim.region_sign(gx**2 + gy**2, "g"), (claim.curve,))
            facts = [*q.closed_region, *q.definitions, q.violation]
        elif isinstance(claim, Identity):
            # e == 0 everywhere: neither e > 0 nor e < 0 is satisfiable (on a large box)
            free = tuple(sorted(claim.expr.free_symbols, key=lambda s: s.name))
            out = []
            for rel in ("<=0", ">=0"):
                fake = RegionSign(
                    id="i", title="i", provenance="", expr=claim.expr, rel=rel, variables=free,
                    box=tuple((-(10**6), 10**6) for _ in free),
                )  # fmt: skip
                q = translate(fake)
                out.append(_check(q, [*q.closed_region, *q.definitions, q.violation], RLIMIT)[0])
            if out == ["unsat", "unsat"]:
                return "proved"
            return "refuted" if "sat" in out else "unknown"
        elif isinstance(claim, PSD):
            m = claim.matrix
            minors = [m[0, 0], m[1, 1], m.det()] if m.shape == (2, 2) else []
            if not minors:
                return "n/a"
            fake = RegionSign(
                id="p", title="p", provenance="", expr=sp.Min(*minors), rel=">=0",
                variables=(sp.Symbol("x"),), box=((0, 1),),
            )  # fmt: skip
            q = translate(fake)
            facts = [*q.closed_region, *q.definitions, q.violation]
        else:
            return "n/a"
    except NotAlgebraic:
        return "n/a"
    st, _, _ = _check(q, facts, RLIMIT)
    return {"unsat": "proved", "sat": "refuted"}.get(st, "unknown")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=HERE / "results" / "claims.json")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    rows = []
    for f in sorted((HERE / "claims").glob("*.toml")):
        claims, _ = load_claim_file(f)
        for c in claims:
            t0 = time.perf_counter()
            r = verify(c, seed=a.seed)
            t_sv = time.perf_counter() - t0
            t1 = time.perf_counter()
            z = z3_alone(c)
            t_z3 = time.perf_counter() - t1
            rows.append(
                {
                    "id": c.id,
                    "boundary": f.stem,
                    "class": _class(c),
                    "shapeverify": r.verdict.value,
                    "evidence": r.evidence,
                    "seconds": round(t_sv, 3),
                    "z3_alone": z,
                    "z3_seconds": round(t_z3, 3),
                }
            )
            print(f"{r.verdict.value:8s} {t_sv:7.2f} s  z3 {z:8s} {t_z3:6.2f} s  {c.id}")
    classes: dict[str, dict[str, Any]] = {}
    for cl in sorted({r["class"] for r in rows}):
        sub = [r for r in rows if r["class"] == cl]
        classes[cl] = {
            "claims": len(sub),
            "shapeverify_proved": sum(r["shapeverify"] == "PROVED" for r in sub),
            "z3_alone_proved": sum(r["z3_alone"] == "proved" for r in sub),
            "shapeverify_median_s": round(statistics.median(r["seconds"] for r in sub), 3),
            "z3_alone_median_s": round(statistics.median(r["z3_seconds"] for r in sub), 3),
        }
    n = len(rows)
    proved = sum(r["shapeverify"] == "PROVED" for r in rows)
    import z3

    out = {
        "benchmark": "claims (issue #18)",
        "claims": n,
        "proved": proved,
        "share_proved": round(proved / n, 3),
        "under_10_s": sum(r["seconds"] < 10 for r in rows),
        "z3_alone_proved": sum(r["z3_alone"] == "proved" for r in rows),
        "at_least_as_strong_on_every_class": all(
            v["shapeverify_proved"] >= v["z3_alone_proved"] for v in classes.values()
        ),
        "classes": classes,
        "rows": rows,
        "seed": a.seed,
        "z3_rlimit": RLIMIT,
        "versions": {
            "python": platform.python_version(),
            "sympy": sp.__version__,
            "z3": z3.get_version_string(),
        },
        "machine": platform.machine(),
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    tmp = a.out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(out, indent=2, ensure_ascii=False))
    tmp.replace(a.out)
    print(
        f"{proved}/{n} PROVED ({proved / n:.0%}), {out['under_10_s']} under 10 s; z3 alone "
        f"{out['z3_alone_proved']}/{n}; wrote {a.out}"
    )
    _ = Verdict


if __name__ == "__main__":
    main()
