"""Independent re-check of an exploration plan against its instance (``plan check``).

Shares nothing with the planners but the instance reader: distances come from
networkx's Dijkstra on the roadmap, coverage and cost from the plan's per-robot
waypoints.  A plan passes when

* every robot starts at its start node, and all robots have one waypoint per step;
* at every step the robots stand on distinct roadmap nodes;
* every radiomap pair is measured at some step (both of its nodes occupied);
* each robot's travel is the sum of shortest-path distances between its waypoints, and
  the total equals the plan's reported cost (relative 1e-9);
* the return rule holds: with ``return_to_start`` and ``return_rule = "own"`` every robot
  ends at its own start; with ``"set"`` the robots end on the start nodes.
"""

from __future__ import annotations

import math
from collections import Counter
from typing import Any

import networkx as nx

from .errors import PlannerError
from .instance import Instance


def _typed(v: Any) -> tuple[str, Any]:
    """A node id with its type: node ``"1"`` is not node ``1``."""
    return (type(v).__name__, v)


def check_plan(plan: dict[str, Any], inst: Instance) -> dict[str, Any]:
    """Re-verify ``plan`` (the ``plan`` object of ``plan solve --json`` / ``-o``);
    returns ``{"ok": bool, "problems": [...], "cost": recomputed, "reported": ...}``."""
    problems: list[str] = []
    try:
        robots = [list(r["waypoints"]) for r in plan["robots"]]
        reported = float(plan["cost"])
    except (KeyError, TypeError, ValueError) as exc:
        raise PlannerError(f"not a plan: missing or malformed field ({exc})") from None
    g = inst.graph()
    known = set(inst.nodes)
    for r, w in enumerate(robots):
        bad = [v for v in w if v not in known]
        if bad:
            raise PlannerError(f"robot {r}: waypoint {bad[0]!r} is not a node of the instance")
    if len(robots) != inst.robots:
        problems.append(f"{len(robots)} robots in the plan, {inst.robots} in the instance")
    steps = {len(w) for w in robots}
    if len(steps) != 1:
        problems.append(f"robots have different numbers of waypoints: {sorted(steps)}")
    m = min(steps) if steps else 0
    for r, w in enumerate(robots):
        if r < len(inst.start) and (not w or w[0] != inst.start[r]):
            problems.append(f"robot {r} does not start at its start node {inst.start[r]!r}")
    measured: set[frozenset] = set()
    wanted = set(inst.pairs())
    for i in range(m):
        here = [w[i] for w in robots]
        if len(set(here)) != len(here):
            problems.append(f"step {i}: two robots on one node {here}")
        occ = set(here)
        measured |= {p for p in wanted if p <= occ}
    missing = wanted - measured
    if missing:
        eg = sorted(next(iter(missing)), key=str)
        problems.append(f"{len(missing)} radiomap pair(s) never measured, e.g. {eg}")
    dist: dict[Any, dict[Any, float]] = {}

    def d(a: Any, b: Any) -> float:
        if a not in dist:
            dist[a] = nx.single_source_dijkstra_path_length(g, a, weight="w")
        return float(dist[a][b])

    travel = [sum(d(a, b) for a, b in zip(w, w[1:], strict=False)) for w in robots]
    total = sum(travel)
    if not math.isclose(total, reported, rel_tol=1e-9, abs_tol=1e-9):
        problems.append(f"the waypoints travel {total:.9g} in all, the plan reports {reported:.9g}")
    if inst.return_to_start and m:
        ends = [w[-1] for w in robots]
        if inst.return_rule == "own":
            wrong = [r for r, v in enumerate(ends) if r < len(inst.start) and v != inst.start[r]]
            if wrong:
                problems.append(f"robots {wrong} do not end at their own start (return_rule own)")
        elif Counter(map(_typed, ends)) != Counter(map(_typed, inst.start)):
            problems.append("the robots do not end on the start nodes (return_rule set)")
    return {
        "ok": not problems,
        "problems": problems,
        "cost": total,
        "reported": reported,
        "per_robot_travel": travel,
        "pairs": len(wanted),
        "steps": m,
    }
