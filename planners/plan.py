"""Plans: a sequence of configurations with its cost, proof status and bounds."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from .exploration import ExplorationGraph, per_robot_travel, robot_waypoints

#: Status words.  Only ``optimal`` claims optimality, and only when a solver proved it
#: (or the exact dynamic program finished).
#: The stops of an exact search, each with a proven bound: ``time_limit`` (wall clock),
#: ``node_limit`` (a work budget) and ``memory_limit`` (a memory cap), the last two
#: deterministic.
STOPS = ("time_limit", "node_limit", "memory_limit")
STATUSES = ("optimal", "feasible", *STOPS, "heuristic", "failed")


@dataclass
class Plan:
    method: str
    sequence: list[int]
    cost: float
    status: str
    lower_bound: float | None = None
    seconds: float = 0.0
    details: dict[str, Any] = field(default_factory=dict)

    @property
    def gap(self) -> float | None:
        """Relative gap (cost − bound)/cost, when a bound is known."""
        if self.lower_bound is None:
            return None
        if self.cost <= 0:
            return 0.0
        return max(0.0, (self.cost - self.lower_bound) / self.cost)

    def describe(self) -> str:
        if self.status == "optimal":
            return f"{self.method}: cost {self.cost:.6g}, proven optimal"
        if self.lower_bound is not None and not math.isfinite(self.cost):
            return f"{self.method}: no plan found yet, bound {self.lower_bound:.6g} ({self.status})"
        if self.lower_bound is not None:
            return (
                f"{self.method}: best found {self.cost:.6g}, bound {self.lower_bound:.6g}, "
                f"gap {100 * (self.gap or 0):.2f} % ({self.status})"
            )
        return f"{self.method}: cost {self.cost:.6g} ({self.status}, no bound)"

    def to_json(self, g: ExplorationGraph) -> dict[str, Any]:
        wps = robot_waypoints(g, self.sequence)
        return {
            "method": self.method,
            "status": self.status,
            "cost": self.cost,
            "lower_bound": self.lower_bound,
            "gap": self.gap,
            "seconds": round(self.seconds, 4),
            "configurations": [list(g.label(c)) for c in self.sequence],
            "robots": [{"start": w[0], "waypoints": w} for w in wps],
            "per_robot_travel": per_robot_travel(g, wps),
            "details": self.details,
        }


def plan_cost(g: ExplorationGraph, seq: list[int]) -> float:
    C = g.cost_matrix()
    tot = float(sum(C[a, b] for a, b in zip(seq, seq[1:], strict=False)))
    if g.instance.return_to_start and seq:
        tot += float(C[seq[-1], g.start])
    return tot


def covers_all(g: ExplorationGraph, seq: list[int]) -> bool:
    m = 0
    for c in seq:
        m |= g.cover[c]
    return m == g.full


def plan_from_json(g: ExplorationGraph, data: dict[str, Any]) -> Plan:
    """A plan written by ``plan solve -o`` / ``--json`` (its ``plan`` object, or the whole
    file) read back on the exploration graph ``g``: each configuration is matched to a
    configuration of G_k by its robots' nodes (in robot order; for interchangeable robots,
    ``return_rule = "set"``, as a set).  The cost is recomputed from ``g``, never taken from
    the file; a plan that does not start at the start configuration or does not measure
    every pair is refused.  Re-check the file against the instance with
    :func:`shapeverify.planners.check.check_plan` first for a full independent verification."""
    from .errors import PlannerError

    d = data.get("plan", data)
    try:
        confs = [tuple(c) for c in d["configurations"]]
    except (KeyError, TypeError) as exc:
        raise PlannerError(f"not a plan: no 'configurations' list ({exc})") from None

    def typed(v: Any) -> tuple[str, Any]:  # node "1" is not node 1
        return (type(v).__name__, v)

    exact = {tuple(map(typed, g.label(c))): c for c in range(len(g.configs))}
    loose = {tuple(sorted(map(typed, g.label(c)))): c for c in range(len(g.configs))}
    seq = []
    for i, conf in enumerate(confs):
        key = tuple(map(typed, conf))
        c = exact.get(key)
        if c is None and g.instance.return_rule != "own":
            c = loose.get(tuple(sorted(key)))
        if c is None:
            raise PlannerError(
                f"step {i}: configuration {list(conf)} is not a configuration of this instance "
                f"(robots on distinct roadmap nodes, {g.instance.robots} robots)"
            )
        seq.append(c)
    if not seq or seq[0] != g.start:
        raise PlannerError("the plan does not start at the instance's start configuration")
    if not covers_all(g, seq):
        raise PlannerError("the plan does not measure every radiomap pair of the instance")
    cost = plan_cost(g, seq)
    return Plan("warm start", seq, cost, "feasible", None, 0.0, {"source": "plan file"})
