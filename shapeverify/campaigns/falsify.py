"""Falsification campaigns: seeded randomised instances of a scenario, searched for
violations of the seed's propositions, with shrunk counterexamples that replay exactly.

An *instance* is the base scenario with the team size N, the initial layout, and the
failed (immobile) robots drawn from a seed (:func:`instance`).  Each run is checked for:

``no_contact`` (Prop. 4.3.1, safety)
    no d_ij ≤ 0 — the simulator halves the step before it reports a contact;
``separating_when_close`` (Prop. 4.3.1)
    whenever two robots are closer than ``close`` (a fraction of the radius),
    (q_i − q_j)ᵀ(v_i − v_j) > 0 — velocities from consecutive recorded states;
``no_deadlock`` (Prop. 4.3.3, liveness; an observation)
    at the end no live robot off ∂S (farther than the convergence tolerance) is at rest;
``converges`` (Props. 4.3.4–4.3.5, 5.3.4–5.3.6; an observation)
    at the end every live robot is within the tolerance of ∂S;
``proximity_kept`` (P2, Eq. (5.3) with Eq. (5.5))
    graph neighbours stay closer than Δ.

The asymptotic claims cannot be refuted by a finite run: their "violations" are reported
as observations (with the same replay files), never as counterexamples.  A violation of a
safety property becomes a counterexample: the instance is made explicit (positions written
out), then shrunk — Hypothesis-style, greedily — to fewer robots and a shorter horizon
while the same property still fails; it is stored with the SHA-256 of its trajectory, and
``shapeverify replay FILE`` re-runs it and checks the hash bit for bit.  Instances run
through :mod:`shapeverify.campaigns.runner` (in-process, a local process pool or Dask), one task
per seed, streamed to a results file that ``--resume`` continues.

Size: a campaign, its shrinking and its replayable counterexample files share the instance
encoding; the scheduler and progress live in shapeverify.campaigns.runner.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from .._version import __version__
from ..errors import ScenarioError
from ..safety import atomic_write_text, out_path
from ..scenario import Scenario, scenario_from_dict
from ..sim.simulate import SimResult, simulate
from .runner import (  # noqa: F401  (re-exported: the runners of every campaign)
    CampaignError,
    DaskRunner,
    ProcessPoolRunner,
    Runner,
    SerialRunner,
    run_tasks,
    runner_for,
)

#: safety properties are refuted by a finite run; the asymptotic ones (liveness,
#: convergence) cannot be: a run that has not converged by t_final is an *observation*
PROPERTIES = {
    "no_contact": "safety",
    "separating_when_close": "safety",
    "proximity_kept": "safety",
    "no_deadlock": "observation",
    "converges": "observation",
}


# --------------------------------------------------------------------------- instances


@dataclass(frozen=True)
class Ranges:
    """What a campaign randomises (``None``: keep the base scenario's value)."""

    n: tuple[int, int] | None = None
    failed: tuple[int, int] | None = None
    t_final: float | None = None


def _float(v: Any) -> float:
    from ..expr_parser import parse_number

    return float(parse_number(v)) if isinstance(v, str) else float(v)


def instance(base: dict[str, Any], seed: int, ranges: Ranges) -> dict[str, Any]:
    """The scenario dict of one seeded instance of ``base``."""
    rng = np.random.default_rng(seed)
    d = copy.deepcopy(base)
    rob = d["robots"]
    r = _float(rob["radius"])
    if ranges.n is not None:
        rob["count"] = int(rng.integers(ranges.n[0], ranges.n[1] + 1))
        rob.pop("positions", None)
    lay = rob.get("layout")
    if lay is not None:
        lay["seed"] = int(rng.integers(0, 2**31 - 1))
    n = int(rob["count"])
    if ranges.failed is not None:
        k = int(rng.integers(ranges.failed[0], ranges.failed[1] + 1))
        k = min(k, max(n - 1, 0))
        radii = [
            math.hypot(*map(_float, f["position"]))
            for f in base.get("failed", [])
            if f.get("position")
        ]
        lo, hi = (min(radii), max(radii)) if radii else _failed_band(d, r)
        placed: list[tuple[float, float]] = []
        tries = 0
        while len(placed) < k and tries < 1000:
            tries += 1
            rr, a = rng.uniform(lo, hi), rng.uniform(0, 2 * math.pi)
            p = (rr * math.cos(a), rr * math.sin(a))
            if all(math.dist(p, q) > 2 * r + 0.5 for q in placed):
                placed.append(p)
        d["failed"] = [
            {"index": i, "at_time": 0.0, "position": [round(x, 6), round(y, 6)]}
            for i, (x, y) in enumerate(placed)
        ]
    if ranges.t_final is not None:
        d.setdefault("simulation", {})["t_final"] = ranges.t_final
    d["meta"] = dict(d["meta"], name=f"{base['meta']['name']}_i{seed}")
    return d


def _failed_band(d: dict[str, Any], r: float) -> tuple[float, float]:
    sc = scenario_from_dict(d)
    b = sc.build_boundary()
    R = float(sc.robots.influence_range or 4 * r)
    outer = float(np.max(np.hypot(*np.vstack(b.curves(400)).T)))
    lay = sc.robots.layout
    r_min = float(lay.r_min) if lay is not None and lay.r_min is not None else outer + 4 * R
    return outer + R + r + 0.5, max(outer + R + r + 1.0, r_min - 2 * r - 0.5)


# --------------------------------------------------------------------------- properties


def check(d: dict[str, Any], res: SimResult, sc: Scenario | None = None) -> list[dict[str, Any]]:
    """The property violations of one run (first occurrence of each)."""
    sc = sc if sc is not None else scenario_from_dict(d)
    out: list[dict[str, Any]] = []
    r = float(sc.robots.radius)
    failed = {int(f["index"]) for f in d.get("failed", [])}
    live = np.array([i not in failed for i in range(res.traj.shape[1])])
    for e in res.events:
        if e["kind"] == "contact":
            out.append(
                {
                    "property": "no_contact",
                    "t": e["t"],
                    "robots": e["robots"],
                    "detail": e["message"],
                }
            )
            break
    close = 0.25 * r
    T, P = res.t, res.traj
    for k in range(1, len(T)):
        tree = cKDTree(P[k])
        pairs = tree.query_pairs(2 * r + close, output_type="ndarray")
        if len(pairs) == 0:
            continue
        V = (P[k] - P[k - 1]) / max(T[k] - T[k - 1], 1e-12)
        i, j = pairs[:, 0], pairs[:, 1]
        dq, dv = P[k][i] - P[k][j], V[i] - V[j]
        bad = np.sum(dq * dv, axis=1) <= 0
        if np.any(bad):
            a = int(np.argmax(bad))
            out.append(
                {
                    "property": "separating_when_close",
                    "t": float(T[k]),
                    "robots": [int(i[a]), int(j[a])],
                    "detail": f"d_ij = {np.hypot(*dq[a]) - 2 * r:.3g} < {close:.3g} and "
                    f"(q_i - q_j)·(v_i - v_j) = {float(np.sum(dq[a] * dv[a])):.3g} ≤ 0",
                }
            )
            break
    if any(v["property"] == "no_contact" for v in out):
        return out
    tol = float(sc.simulation.get("converge_tol", 0.5 * r))
    b = sc.build_boundary()
    curve = np.vstack(b.curves(1500))
    dist, _ = cKDTree(curve).query(P[-1])
    if len(T) >= 3:
        k0 = max(0, len(T) - 1 - max(1, (len(T) - 1) // 10))
        speed = np.hypot(*(P[-1] - P[k0]).T) / max(T[-1] - T[k0], 1e-12)
        gain = float(sc.simulation.get("gain", 1.0))
        idle = live & (speed < 1e-3 * gain) & (dist > tol)
        if np.any(idle):
            i0 = int(np.argmax(idle))
            out.append(
                {
                    "property": "no_deadlock",
                    "t": float(T[-1]),
                    "robots": [i0],
                    "detail": f"robot {i0} at rest {dist[i0]:.3g} from ∂S",
                }
            )
    if np.any(live & (dist > tol)):
        worst = int(np.argmax(np.where(live, dist, -1)))
        out.append(
            {
                "property": "converges",
                "t": float(T[-1]),
                "robots": [worst],
                "detail": f"robot {worst} is {dist[worst]:.3g} from ∂S at t = {T[-1]:.4g} "
                f"(tol {tol:.3g})",
            }
        )
    c = sc.controller
    if c.law == "5.3" and c.interaction in ("5.5", "sum") and c.graph == "path":
        gap = np.hypot(*(P[:, 1:] - P[:, :-1]).transpose(2, 0, 1))
        over = np.argwhere(gap >= float(c.Delta))
        if len(over):
            k, i = (int(v) for v in over[0])
            out.append(
                {
                    "property": "proximity_kept",
                    "t": float(T[k]),
                    "robots": [i, i + 1],
                    "detail": f"‖q_i − q_j‖ = {gap[k, i]:.3g} ≥ Δ = {float(c.Delta):g}",
                }
            )
    return out


def trajectory_hash(res: SimResult) -> str:
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(res.t, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(res.traj, dtype=np.float64).tobytes())
    return h.hexdigest()


#: the simulation backend of campaigns ("auto": generated C where the law allows it);
#: counterexample files record the backend they were found with, and replay uses it
BACKEND = "auto"


def run(d: dict[str, Any], backend: str | None = None) -> tuple[SimResult, list[dict[str, Any]]]:
    sc = scenario_from_dict(d, d["meta"]["name"])
    res = simulate(sc, record_every=1, backend=backend or d.get("_backend", BACKEND))
    return res, check(d, res, sc)


def _run_seed(args: tuple[dict[str, Any], int, Ranges]) -> dict[str, Any]:
    base, seed, ranges = args
    d = instance(base, seed, ranges)
    t0 = time.perf_counter()
    try:
        res, viol = run(d)
    except ScenarioError as exc:  # an instance the seed's analysis excludes
        return {"seed": seed, "skipped": str(exc), "seconds": time.perf_counter() - t0}
    return {
        "seed": seed,
        "n": int(d["robots"]["count"]),
        "failed": len(d.get("failed", [])),
        "violations": viol,
        "steps": res.steps,
        "seconds": time.perf_counter() - t0,
    }


# --------------------------------------------------------------------------- shrinking


def explicit(d: dict[str, Any]) -> dict[str, Any]:
    """The instance with its initial positions written out (so robots can be removed)."""
    sc = scenario_from_dict(d)
    P = sc.initial_positions().astype(float)
    for f in d.get("failed", []):
        if f.get("position") is not None:
            P[int(f["index"])] = [_float(f["position"][0]), _float(f["position"][1])]
    e = copy.deepcopy(d)
    e["robots"].pop("layout", None)
    e["robots"]["positions"] = [[float(x), float(y)] for x, y in P]
    return e


def _without(d: dict[str, Any], drop: set[int]) -> dict[str, Any]:
    e = copy.deepcopy(d)
    pos = e["robots"]["positions"]
    keep = [i for i in range(len(pos)) if i not in drop]
    remap = {old: new for new, old in enumerate(keep)}
    e["robots"]["positions"] = [pos[i] for i in keep]
    e["robots"]["count"] = len(keep)
    e["failed"] = [
        dict(f, index=remap[int(f["index"])])
        for f in e.get("failed", [])
        if int(f["index"]) in remap
    ]
    return e


def _shrink_task(args: tuple[int, dict[str, Any], str]) -> dict[str, Any]:
    """One shrinking candidate (a campaign task): does it still violate the property?"""
    k, c, prop = args
    try:
        _, viol = run(c)
    except ScenarioError:
        return {"k": k, "violation": None}
    return {"k": k, "violation": next((v for v in viol if v["property"] == prop), None)}


def shrink(
    d: dict[str, Any],
    prop: str,
    budget: int = 60,
    runner: Runner | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> tuple[dict[str, Any], dict[str, Any], int]:
    """A smaller instance (fewer robots, shorter horizon) that still violates ``prop``.

    Delta debugging over the robots that are not part of the violation, at most
    ``budget`` runs (a work budget: the result does not depend on the machine).  The
    candidates of a round are evaluated together on ``runner`` (the campaign's
    scheduler); the first failing candidate *in order* is taken, so the result and the run
    count are those of the serial search whatever the runner.  ``progress(runs, budget)``
    after each round.  Ctrl-C stops the search and returns the smallest instance so far
    (the caller marks it)."""
    runner = runner or SerialRunner()
    cur = explicit(d)
    runs = 0

    def first_failing(cands: list[dict[str, Any]]) -> tuple[int, dict[str, Any] | None]:
        """(index of the first candidate that violates prop, its violation) or (-1, None).
        A round's candidates (up to the budget left) run as one batch on the runner; the
        runs are counted as the serial search would count them."""
        nonlocal runs
        batch = cands[: max(0, budget - runs)]
        if not batch:
            return -1, None
        rows, _ = run_tasks(
            _shrink_task, [(k, (k, c, prop)) for k, c in enumerate(batch)], runner, key="k"
        )
        for k in range(len(batch)):
            v = rows[k]["violation"]
            if v is not None:
                runs += k + 1
                if progress is not None:
                    progress(runs, budget)
                return k, v
        runs += len(batch)
        if progress is not None:
            progress(runs, budget)
        return -1, None

    _, v = first_failing([cur])
    if v is None:
        raise ScenarioError(f"the instance does not violate {prop} when made explicit")
    try:
        if prop in ("no_contact", "separating_when_close", "proximity_kept"):
            dt = float(cur.get("simulation", {}).get("dt", 0.1))
            c2 = copy.deepcopy(cur)
            c2.setdefault("simulation", {})["t_final"] = float(v["t"]) + 2 * dt
            k, v2 = first_failing([c2])
            if v2 is not None:
                cur, v = c2, v2
        chunk = max(1, len(cur["robots"]["positions"]) // 2)
        while chunk >= 1 and runs < budget:
            n = len(cur["robots"]["positions"])
            keep = set(v["robots"])
            cands = [i for i in range(n) if i not in keep]
            drops = [set(cands[a : a + chunk]) for a in range(0, len(cands), chunk)]
            smaller = [_without(cur, dr) for dr in drops if dr]
            k, v2 = first_failing(smaller)
            if v2 is not None:
                cur, v = smaller[k], v2
            else:
                chunk //= 2
    except KeyboardInterrupt:
        cur = dict(cur, _shrink_interrupted=True)
    return cur, v, runs


# --------------------------------------------------------------------------- campaigns


def _row_problem(r: dict[str, Any]) -> str | None:
    """What is wrong with a stored instance row (``None`` if nothing)."""
    if not isinstance(r.get("seconds"), int | float):
        return "no 'seconds'"
    if "skipped" in r:
        return None
    for k in ("n", "failed", "steps"):
        if not isinstance(r.get(k), int):
            return f"no integer {k!r}"
    v = r.get("violations")
    if not isinstance(v, list) or not all(isinstance(x, dict) and "property" in x for x in v):
        return "'violations' must be a list of objects with a 'property'"
    return None


def campaign(
    base: dict[str, Any],
    instances: int,
    seed0: int = 0,
    ranges: Ranges | None = None,
    runner: Runner | None = None,
    do_shrink: bool = True,
    progress: Callable[[int, int], None] | None = None,
    rows_file: Path | None = None,
    resume: bool = False,
    shrink_budget: int = 60,
    shrink_progress: Callable[[str, int, int], None] | None = None,
) -> dict[str, Any]:
    """Run ``instances`` seeded instances; counts per property and shrunk counterexamples.
    ``progress(done, total)`` is called as instances finish; the shrinking runs on the
    same ``runner``, at most ``shrink_budget`` runs per property, and reports
    ``shrink_progress(property, runs, budget)``.  A Ctrl-C while shrinking keeps the
    smallest instance so far (marked ``shrink_interrupted``) and skips the remaining
    shrinks.

    ``rows_file``: every instance's result is appended to this JSON-lines file as soon as it
    arrives; with ``resume`` the seeds already there are not run again (a campaign killed
    half way loses only the instances in flight)."""
    ranges = ranges or Ranges()
    t0 = time.perf_counter()
    seeds = range(seed0, seed0 + instances)
    done, already = run_tasks(
        _run_seed,
        [(s, (base, s, ranges)) for s in seeds],
        runner,
        key="seed",
        rows_file=rows_file,
        resume=resume,
        progress=progress,
        check=_row_problem,
    )
    rows = [done[s] for s in seeds]
    ran = [r for r in rows if "skipped" not in r]
    counts = {
        p: sum(1 for r in ran if any(v["property"] == p for v in r["violations"]))
        for p in PROPERTIES
    }
    cex = []
    interrupted = False
    for p in PROPERTIES:
        first = next((r for r in ran if any(v["property"] == p for v in r["violations"])), None)
        if first is None:
            continue
        d = instance(base, first["seed"], ranges)
        entry: dict[str, Any] = {
            "property": p,
            "kind": "counterexample" if PROPERTIES[p] == "safety" else "observation",
            "seed": first["seed"],
            "instance": explicit(d),
        }
        if do_shrink and not interrupted:
            prog = (lambda r, b, p=p: shrink_progress(p, r, b)) if shrink_progress else None
            small, v, nruns = shrink(d, p, shrink_budget, runner, prog)
            interrupted = bool(small.pop("_shrink_interrupted", False))
            entry.update({"shrunk": small, "violation": v, "shrink_runs": nruns})
            if interrupted:
                entry["shrink_interrupted"] = True
        else:
            entry["violation"] = next(v for v in first["violations"] if v["property"] == p)
        res, _ = run(entry.get("shrunk", entry["instance"]))
        entry["trajectory_sha256"] = trajectory_hash(res)
        entry["backend"] = res.settings.get("backend", "casadi")
        cex.append(entry)
    return {
        "scenario": base["meta"]["name"],
        "shapeverify": __version__,
        "instances": instances,
        "seeds": [seed0, seed0 + instances - 1],
        "ranges": ranges.__dict__,
        "ran": len(ran),
        "skipped": len(rows) - len(ran),
        "violations": counts,
        "held": {p: len(ran) - counts[p] for p in PROPERTIES},
        "counterexamples": cex,
        "seconds": round(time.perf_counter() - t0, 2),
        "runner": (runner or SerialRunner()).describe(),
        "resumed": already,
        "shrink_budget": shrink_budget,
        "shrink_interrupted": interrupted,
        "instance_seconds_median": float(np.median([r["seconds"] for r in rows])) if rows else 0.0,
        "rows": rows,
    }


def write_counterexamples(report: dict[str, Any], out_dir: Path) -> list[Path]:
    from ..safety import ensure_out_dir

    ensure_out_dir(out_dir)
    paths = []
    for c in report["counterexamples"]:
        p = out_path(out_dir, f"cex_{report['scenario']}_{c['property']}_seed{c['seed']}.json")
        body = {
            "property": c["property"],
            "violation": c["violation"],
            "scenario": c.get("shrunk", c["instance"]),
            "trajectory_sha256": c["trajectory_sha256"],
            "backend": res_backend(c),
            "kind": c["kind"],
            "found_by": {
                "campaign": report["scenario"],
                "seed": c["seed"],
                "ranges": report["ranges"],
            },
        }
        atomic_write_text(p, json.dumps(body, indent=1) + "\n")
        c["file"] = str(p)
        c["replay"] = f"shapeverify replay {p}"
        paths.append(p)
    return paths


def res_backend(c: dict[str, Any]) -> str:
    """The backend a counterexample's trajectory hash was computed with."""
    return str(c.get("backend", BACKEND))


def shipped_counterexamples() -> list[str]:
    """The names of the counterexamples that ship with the package (the ledger's)."""
    from ..proofs import ch4_dynamic

    return sorted(p.stem for p in ch4_dynamic.DATA.glob("cex_*.json"))


def shipped_counterexample(path: str | Path) -> Path:
    """``path`` itself, or the shipped counterexample of that name
    (``cex_fig4_10_no_contact_seed12``), so the command works from any folder."""
    p = Path(path)
    if p.exists() or isinstance(path, Path):
        return p
    from ..proofs import ch4_dynamic

    cand = ch4_dynamic.DATA / f"{str(path).removesuffix('.json')}.json"
    return cand if cand.name.startswith("cex_") and cand.is_file() else p


def replay(path: str | Path) -> dict[str, Any]:
    """Re-run a stored counterexample; it must show the same violation and trajectory."""
    p = shipped_counterexample(path)
    try:
        body = json.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CampaignError(
            f"{p}: no such counterexample file (nor a shipped one: "
            f"{', '.join(shipped_counterexamples())})"
        ) from None
    except (OSError, UnicodeDecodeError, ValueError, RecursionError) as exc:
        raise CampaignError(f"{p}: not a counterexample file ({type(exc).__name__})") from None
    if (
        not isinstance(body, dict)
        or not isinstance(body.get("scenario"), dict)
        or not isinstance(body.get("property"), str)
        or not isinstance(body.get("trajectory_sha256"), str)
        or body.get("backend", "casadi") not in ("casadi", "c", "auto")
    ):
        raise CampaignError(
            f"{p}: not a counterexample file (it needs 'property', 'scenario', "
            "'trajectory_sha256' and a 'backend' of casadi or c, as `falsify` writes them)"
        )
    res, viol = run(body["scenario"], body.get("backend", "casadi"))
    h = trajectory_hash(res)
    same = next((v for v in viol if v["property"] == body["property"]), None)
    return {
        "property": body["property"],
        "reproduced": same is not None,
        "violation": same,
        "bit_for_bit": h == body["trajectory_sha256"],
        "trajectory_sha256": h,
    }
