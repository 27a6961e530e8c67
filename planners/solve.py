"""One entry point for every planner, and the pictures of plans.

Methods
-------
``exact``            the exact portfolio: A* dynamic program first (optimal when it
                     finishes); if it runs out of time, the MILP warm-started with the
                     best heuristic plan, reporting the best bound either found.
``dp``               the A* dynamic program alone.
``milp``             the covering-path MILP (cvxpy; ``solver="highs"`` or ``"scip"``).
``greedy``           the seed's greedy rule (Sec. 3.1.2); ``greedy-weighted`` per pair.
``tsp-lkh`` / ``tsp-ortools`` / ``tsp-christofides``   k = 2 (Algorithm 1).
``two-phase-lkh`` / ``two-phase-ortools`` / ``two-phase-christofides`` / ``two-phase-nn2opt``
                     k ≥ 3: set cover, then a TSP order.

>>> from planners.instances import seed_small
>>> from planners.solve import solve
>>> solve(seed_small(3), "exact").cost
4.0
"""

from __future__ import annotations

import time
from pathlib import Path

from . import exact, heuristics
from .errors import PlannerError
from .exploration import ExplorationGraph, build
from .instance import Instance
from .plan import Plan

HEURISTICS = (
    "greedy",
    "greedy-weighted",
    "tsp-lkh",
    "tsp-ortools",
    "tsp-christofides",
    "two-phase-lkh",
    "two-phase-ortools",
    "two-phase-christofides",
    "two-phase-nn2opt",
)
METHODS = ("exact", "dp", "milp", *HEURISTICS)


def solve(
    inst: Instance | ExplorationGraph,
    method: str = "exact",
    time_limit: float = 60.0,
    solver: str = "highs",
) -> Plan:
    """Plan with one method; bad method names are refused with the list of choices."""
    g = inst if isinstance(inst, ExplorationGraph) else build(inst)
    if method not in METHODS:
        raise PlannerError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    if method == "dp":
        return exact.solve_dp(g, time_limit)
    if method == "milp":
        warm = heuristics.greedy(g)
        return exact.solve_milp(g, time_limit, solver, warm=warm)
    if method == "exact":
        t0 = time.perf_counter()
        p = exact.solve_dp(g, time_limit=0.5 * time_limit)
        if p.status == "optimal":
            p.method = "exact(dp)"
            return p
        warm = min((heuristics.greedy(g), heuristics.two_phase(g, "nn2opt")), key=lambda q: q.cost)
        left = max(1.0, time_limit - (time.perf_counter() - t0))
        q = exact.solve_milp(g, left, solver, warm=warm)
        if p.lower_bound is not None and (q.lower_bound is None or p.lower_bound > q.lower_bound):
            q.lower_bound = p.lower_bound
        q.method = f"exact(dp→{q.method})"
        q.seconds = time.perf_counter() - t0
        return q
    if method in ("greedy", "greedy-weighted"):
        return heuristics.greedy(g, weighted=method.endswith("weighted"))
    if method.startswith("tsp-"):
        return heuristics.tsp_path(g, method[4:])
    return heuristics.two_phase(g, method[len("two-phase-") :])


def plot_plan(g: ExplorationGraph, plan: Plan, out: Path) -> Path:
    """The plan on the roadmap: roads, radiomap pairs (dashed) and each robot's route."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx

    from .exploration import robot_waypoints

    inst = g.instance
    G = inst.graph()
    pos = dict(inst.nodes)
    if all(p == (0.0, 0.0) for p in pos.values()):
        pos = nx.spring_layout(G, seed=1)
    fig, ax = plt.subplots(figsize=(7, 7))
    nx.draw_networkx_edges(G, pos, ax=ax, edge_color="0.75", width=3)
    R = nx.Graph()
    R.add_edges_from(tuple(p) for p in g.pairs)
    nx.draw_networkx_edges(R, pos, ax=ax, edge_color="tab:purple", style="dashed", width=1.2)
    nx.draw_networkx_nodes(G, pos, ax=ax, node_color="white", edgecolors="k", node_size=320)
    nx.draw_networkx_labels(G, pos, ax=ax, font_size=8)
    colours = ["tab:red", "tab:blue", "tab:green", "tab:orange", "tab:brown", "tab:cyan"]
    for r, wps in enumerate(robot_waypoints(g, plan.sequence)):
        pts = []
        for a, b in zip(wps, wps[1:], strict=False):
            pts += nx.shortest_path(G, a, b, weight="w")
        if not pts:
            pts = [wps[0]]
        off = 0.012 * (r - 1) * max(1.0, max(abs(v) for p in pos.values() for v in p))
        xs = [pos[v][0] + off for v in pts]
        ys = [pos[v][1] + off for v in pts]
        ax.plot(
            xs,
            ys,
            "-",
            color=colours[r % len(colours)],
            lw=1.8,
            alpha=0.8,
            label=f"robot {r + 1} from {wps[0]}",
        )
        ax.plot(xs[0], ys[0], "x", color=colours[r % len(colours)], ms=10, mew=2)
    ax.set_title(f"{inst.name}: {plan.describe()}", fontsize=9)
    ax.legend(fontsize=8, loc="best")
    ax.set_aspect("equal")
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    return out
