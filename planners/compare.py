"""Exact-versus-heuristic comparison of planners, written as reports/planners.{json,md,html}.

For each instance every applicable method runs (exact portfolio, the seed's greedy and its
weighted variant, the TSP heuristics for k = 2, the two-phase heuristics for k ≥ 3); the
report gives cost, proven bound, gap to the exact optimum (when proven), time, a plot
of the exact plan, and a short discussion of where greedy loses and by how much.  A
heuristic never beats a proven optimum; the comparison checks it and says so.
"""

from __future__ import annotations

import base64
import html
import json
import os
import platform
import shutil
import tempfile
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from shapeverify.safety import ReportSet, check_name, names_unique, out_path

from .exploration import build, sequence_of
from .instance import Instance
from .plan import plan_cost
from .solve import plot_plan, solve


def methods_for(inst: Instance, quick: bool = False) -> list[str]:
    base = ["exact", "greedy", "greedy-weighted", "beam"]
    if inst.robots == 2:
        return base + (
            ["tsp-lkh", "tsp-christofides"]
            if quick
            else ["tsp-lkh", "tsp-ortools", "tsp-christofides"]
        )
    return base + (
        ["two-phase-lkh", "two-phase-nn2opt"]
        if quick
        else ["two-phase-lkh", "two-phase-ortools", "two-phase-christofides"]
    )


#: the cross-check's time limit per instance, in seconds (its stop is reported, and a bound
#: it proves is still checked against the optimum)
CROSS_CHECK_S = 10.0


def cross_check(g: Any, ex: Any, time_limit: float) -> tuple[Any, dict[str, Any]]:
    """An independent exact method on the same instance: the flow MILP (cvxpy + HiGHS,
    :mod:`shapeverify.planners.milp_flow`) when the portfolio's A* decided, the A* alone when a
    MILP did.

    Returns the plan and the verdict of the comparison: ``agree`` when both prove the
    same optimum, ``consistent`` when the second stops with a positive bound ≤ the first's
    optimum and a plan ≥ it, ``inconclusive`` when it stops without a bound above 0 (it
    checked nothing), ``DISAGREE`` (loud, with both numbers) otherwise.  The time limit
    stops the second method's search; its model building and incumbent are not counted
    in it, so the row's wall time can be longer.
    """
    from .errors import PlannerError

    other = "dp" if "milp" in ex.method else "milp"
    try:
        # the MILP side is the multi-commodity-flow model through cvxpy + HiGHS
        q = solve(g, other, time_limit=min(time_limit, CROSS_CHECK_S), solver="highs")
    except PlannerError as exc:
        return None, {"method": other, "verdict": "not run", "why": str(exc)}
    tol = 1e-6 * max(1.0, abs(ex.cost))
    out: dict[str, Any] = {"method": q.method, "status": q.status, "cost": q.cost,
                           "lower_bound": q.lower_bound,
                           "seconds": round(q.seconds, 3)}  # fmt: skip
    if ex.status != "optimal":
        out["verdict"] = "no optimum to check"
    elif q.status == "optimal":
        out["verdict"] = "agree" if abs(q.cost - ex.cost) <= tol else "DISAGREE"
    elif q.cost < ex.cost - tol or (q.lower_bound is not None and q.lower_bound > ex.cost + tol):
        out["verdict"] = "DISAGREE"
    elif q.lower_bound is None or q.lower_bound <= 0:
        out["verdict"] = "inconclusive"
    else:
        out["verdict"] = "consistent"
    return q, out


def compare(
    instances: list[Instance],
    out_dir: Path,
    time_limit: float = 60.0,
    quick: bool = False,
    stem: str = "planners",
    progress: Any = None,
) -> dict[str, Any]:
    """Every applicable method on every instance (module docstring); ``progress(line)`` is
    told each result as it comes (the CLI prints it on stderr)."""
    check_name(stem, "report name")
    from shapeverify.safety import check_no_links, ensure_out_dir, exec_mode

    ensure_out_dir(out_dir)
    final_figs = out_dir / f"{stem}_figures"
    check_no_links(final_figs / "_")
    names_unique([i.name for i in instances], "instance name")
    # the figures are drawn into a staging folder that replaces the old one only with the
    # reports: an interrupt leaves the previous report set and its figures whole
    fig_dir = Path(tempfile.mkdtemp(prefix=f".{stem}_figures.", dir=out_dir))
    try:
        data = _compare(instances, out_dir, fig_dir, stem, time_limit, quick, progress)
        with ReportSet(out_dir) as rs:
            rs.add(f"{stem}.json", json.dumps(data, indent=1, default=str) + "\n")
            rs.add(f"{stem}.md", _markdown(data))
            rs.add(f"{stem}.html", _html(data, out_dir, fig_dir))
            if final_figs.is_dir() and not final_figs.is_symlink():
                shutil.rmtree(final_figs)
            os.chmod(fig_dir, exec_mode())
            os.replace(fig_dir, final_figs)
    finally:
        shutil.rmtree(fig_dir, ignore_errors=True)
    return data


def _compare(
    instances: list[Instance],
    out_dir: Path,
    fig_dir: Path,
    stem: str,
    time_limit: float,
    quick: bool,
    progress: Any = None,
) -> dict[str, Any]:
    """The rows of :func:`compare` (figures drawn into ``fig_dir``)."""
    say = progress or (lambda line: None)
    rows: list[dict[str, Any]] = []
    t_all = time.perf_counter()
    for inst in instances:
        g = build(inst)
        plans = {}
        for m in methods_for(inst, quick):
            try:
                p = solve(g, m, time_limit=time_limit)
                plans[m] = p
                say(f"{inst.name}: {m} cost {p.cost:.6g} ({p.status}, {p.seconds:.1f} s)")
            except Exception as exc:
                rows.append({"instance": inst.name, "method": m, "error": str(exc)})
                say(f"{inst.name}: {m} failed: {exc}")
        ex = plans.get("exact")
        opt = ex.cost if ex is not None and ex.status == "optimal" else None
        check = None
        if ex is not None and not quick:
            q, check = cross_check(g, ex, time_limit)
            if q is not None:
                plans[f"{q.method} (cross-check)"] = q
        fig = plot_plan(g, ex, out_path(fig_dir, f"{inst.name}.png")) if ex is not None else None
        for m, p in plans.items():
            row = {
                "instance": inst.name,
                "k": inst.robots,
                "pairs": len(g.pairs),
                "configurations": len(g.configs),
                "method": m if m.endswith("(cross-check)") else p.method,
                "status": p.status,
                "cost": p.cost,
                "lower_bound": p.lower_bound,
                "gap_to_own_bound": p.gap,
                "seconds": round(p.seconds, 3),
                "gap_to_optimum": (p.cost - opt) / opt if opt else None,
                "beats_proven_optimum": bool(opt is not None and p.cost < opt - 1e-6),
                "plan": p.to_json(g),
                "figure": f"{stem}_figures/{fig.name}" if fig and m == "exact" else None,
            }
            if m == "exact" and check is not None:
                row["cross_check"] = check
            rows.append(row)
        seed_plan = inst.meta.get("seed_plan")
        seq = sequence_of(g, [tuple(c) for c in seed_plan]) if seed_plan else None
        if seq is not None:
            # (with fewer pairs some published configurations measure nothing: skipped)
            sc = plan_cost(g, seq)
            rows.append(
                {
                    "instance": inst.name,
                    "k": inst.robots,
                    "method": "seed's published plan",
                    "status": "published",
                    "cost": sc,
                    "lower_bound": None,
                    "seconds": None,
                    "gap_to_optimum": (sc - opt) / opt if opt else None,
                    "beats_proven_optimum": bool(opt is not None and sc < opt - 1e-6),
                    "pairs": len(g.pairs),
                    "configurations": len(g.configs),
                }
            )
    data = {
        "title": "shapeverify — exact versus heuristic exploration planners",
        "versions": versions(),
        "machine": platform.platform(),
        "time_limit_s": time_limit,
        "elapsed_s": round(time.perf_counter() - t_all, 2),
        "rows": rows,
        "discussion": discussion(rows),
    }
    return data


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for p in ("cvxpy", "highspy", "pyscipopt", "networkx", "scipy", "elkai", "ortools"):
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = "not installed"
    return out


def discussion(rows: list[dict[str, Any]]) -> list[str]:
    """Where greedy loses, and by how much (from the rows)."""
    lines = []
    greedy = [
        r for r in rows if r.get("method") == "greedy" and r.get("gap_to_optimum") is not None
    ]
    if greedy:
        worst = max(greedy, key=lambda r: r["gap_to_optimum"])
        avg = sum(r["gap_to_optimum"] for r in greedy) / len(greedy)
        lines.append(
            f"The seed's greedy rule is on average {100 * avg:.1f} % above the proven "
            f"optimum over {len(greedy)} instance(s); worst {100 * worst['gap_to_optimum']:.1f} % "
            f"on {worst['instance']}."
        )
        lines.append(
            "Greedy loses where the cheapest next configuration measures one pair "
            "and leaves stragglers behind: the team later travels back for them. "
            "Weighting by cost per new pair helps on some instances, not all."
        )
    beam = [
        r
        for r in rows
        if str(r.get("method", "")).startswith("beam") and r.get("gap_to_optimum") is not None
    ]
    if beam:
        worst = max(beam, key=lambda r: r["gap_to_optimum"])
        lines.append(
            f"Beam search over the A*'s states (ranked by cost so far plus the admissible "
            f"bound) is within {100 * worst['gap_to_optimum']:.1f} % of the optimum on all "
            f"{len(beam)} instance(s) with a proven optimum; it seeds the exact method."
        )
    checks = [(r["instance"], r["cross_check"]) for r in rows if r.get("cross_check")]
    if checks:
        bad = [(i, c) for i, c in checks if c["verdict"] == "DISAGREE"]
        agree = sum(c["verdict"] == "agree" for _, c in checks)
        slow = max((c.get("seconds") or 0.0) for _, c in checks)
        lines.append(
            f"Independent cross-check (the MILP where the A* decided, the A* where the MILP "
            f"did; its search stops at {CROSS_CHECK_S:g} s, model building not counted, so "
            f"the slowest took {slow:.1f} s in all): {agree} of {len(checks)} instance(s) "
            f"proven again with the same optimum, "
            f"{sum(c['verdict'] == 'consistent' for _, c in checks)} consistent (a positive "
            "bound at or below the optimum and no cheaper plan), "
            f"{sum(c['verdict'] == 'inconclusive' for _, c in checks)} inconclusive (stopped "
            "before proving a bound above 0)."
            if not bad
            else f"DISAGREEMENT between two exact methods on {len(bad)} instance(s) — a bug: "
            + "; ".join(f"{i}: {c}" for i, c in bad)
        )
    beat = [r for r in rows if r.get("beats_proven_optimum")]
    lines.append(
        "No heuristic beat a proven optimum."
        if not beat
        else f"WARNING: {len(beat)} row(s) beat a proven optimum — a bug: {beat[:2]}"
    )
    seed = [
        r
        for r in rows
        if r.get("method") == "seed's published plan" and r.get("gap_to_optimum") is not None
    ]
    for r in seed:
        lines.append(
            f"On {r['instance']} the seed's published sequence costs {r['cost']:.1f} "
            f"with our costs, {100 * r['gap_to_optimum']:.1f} % above our proven "
            "optimum (our site layout only resembles the seed's)."
        )
    return lines


def _fmt(v: Any) -> str:
    if v is None:
        return "—"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def _markdown(d: dict[str, Any]) -> str:
    out = [
        f"# {d['title']}",
        "",
        f"Time limit per method {d['time_limit_s']} s; total "
        f"{d['elapsed_s']} s. Versions: " + ", ".join(f"{k} {v}" for k, v in d["versions"].items()),
        "",
        "| instance | k | pairs | configs | method | status | cost | bound | gap to optimum | s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in d["rows"]:
        if "error" in r:
            out.append(f"| {r['instance']} | | | | {r['method']} | error: {r['error']} | | | | |")
            continue
        g = r.get("gap_to_optimum")
        out.append(
            f"| {r['instance']} | {r['k']} | {r['pairs']} | {r['configurations']} | "
            f"{r['method']} | {r['status']} | {_fmt(r['cost'])} | "
            f"{_fmt(r['lower_bound'])} | {'—' if g is None else f'{100 * g:.2f} %'} | "
            f"{_fmt(r['seconds'])} |"
        )
    out += ["", "## Discussion", ""] + [f"- {x}" for x in d["discussion"]] + [""]
    return "\n".join(out)


def _html(d: dict[str, Any], out_dir: Path, fig_dir: Path | None = None) -> str:
    rows = []
    for r in d["rows"]:
        if "error" in r:
            rows.append(
                f"<tr><td>{html.escape(r['instance'])}</td><td colspan=9>"
                f"{html.escape(r['method'])}: {html.escape(r['error'])}</td></tr>"
            )
            continue
        g = r.get("gap_to_optimum")
        rows.append(
            "<tr>"
            + "".join(
                f"<td>{html.escape(x)}</td>"
                for x in (
                    r["instance"],
                    str(r["k"]),
                    str(r["pairs"]),
                    str(r["configurations"]),
                    r["method"],
                    r["status"],
                    _fmt(r["cost"]),
                    _fmt(r["lower_bound"]),
                    "—" if g is None else f"{100 * g:.2f} %",
                    _fmt(r["seconds"]),
                )
            )
            + "</tr>"
        )
    figs = []
    for r in d["rows"]:
        if r.get("figure"):
            png = (
                (fig_dir / Path(r["figure"]).name) if fig_dir is not None else out_dir / r["figure"]
            ).read_bytes()
            figs.append(
                f"<figure><img src='data:image/png;base64,"
                f"{base64.b64encode(png).decode()}' alt='plan'><figcaption>"
                f"{html.escape(r['instance'])}: exact plan</figcaption></figure>"
            )
    disc = "".join(f"<li>{html.escape(x)}</li>" for x in d["discussion"])
    return f"""<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{html.escape(d["title"])}</title><style>
body{{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em}}
table{{border-collapse:collapse;width:100%;font-size:.9em}}td,th{{border:1px solid #ccd;
padding:.25em .5em}}th{{background:#f1f3f7}}figure{{display:inline-block;width:48%;margin:.5%}}
img{{max-width:100%}}</style></head><body><h1>{html.escape(d["title"])}</h1>
<p>Time limit per method {d["time_limit_s"]} s; total {d["elapsed_s"]} s.</p>
<nav aria-label="Contents"><b>Contents</b><ul><li><a href="#results">Results</a></li>
<li><a href="#discussion">Discussion</a></li><li><a href="#plans">Plans</a></li></ul></nav>
<h2 id="results">Results</h2>
<table><tr><th>instance</th><th>k</th><th>pairs</th><th>configs</th><th>method</th>
<th>status</th><th>cost</th><th>bound</th><th>gap to optimum</th><th>s</th></tr>
{"".join(rows)}</table><h2 id="discussion">Discussion</h2><ul>{disc}</ul>
<h2 id="plans">Plans</h2>{"".join(figs)}
</body></html>
"""
