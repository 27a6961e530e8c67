"""One entry point for every planner, and the pictures of plans.

Methods
-------
``exact``            the exact portfolio (:func:`solve_exact`): polished heuristics and a
                     beam search for an incumbent; the MILP first when no configuration
                     measures two pairs (k = 2); then the A* with the pair and triple
                     bounds, dominance pruning and a bounded memory; beyond 62 pairs the
                     root bound and the MILP when its model fits the memory cap.
``dp``               the A* dynamic program alone.
``milp``             the exploration MILP: ``solver="bc"`` SCIP branch-and-cut on the
                     covering tour with lazy connectivity cuts (PySCIPOpt), or the compact
                     multi-commodity-flow model through cvxpy with ``"highs"`` / ``"scip"``
                     (:mod:`shapeverify.planners.milp_flow`), reduced first to the walks cheaper
                     than
                     the portfolio's incumbent (:mod:`shapeverify.planners.milp_fixing`).
``greedy``           the seed's greedy rule (Sec. 3.1.2); ``greedy-weighted`` per pair.
``beam``             beam search (width 200) over the A*'s states, ranked by f = g + h.
``tsp-lkh`` / ``tsp-ortools`` / ``tsp-christofides``   k = 2 (Algorithm 1).
``two-phase-lkh`` / ``two-phase-ortools`` / ``two-phase-christofides`` / ``two-phase-nn2opt``
                     k ≥ 3: set cover, then a TSP order.

>>> from shapeverify.planners.instances import seed_small
>>> from shapeverify.planners.solve import solve
>>> solve(seed_small(3), "exact").cost
4.0
"""

from __future__ import annotations

import threading
import time
from pathlib import Path
from typing import Any

from . import exact, heuristics
from .astar import DEFAULT_MAX_STATES, DEFAULT_MEMORY_MB
from .bounds import root_bound
from .errors import PlannerError
from .exploration import ExplorationGraph, build
from .instance import Instance
from .milp_flow import lp_bound
from .plan import STOPS, Plan
from .tours import reduce_configs

#: measured resident bytes per edge of the covering-tour MILP in SCIP (10.7 GB for the
#: 3·10⁶ edges of urban n = 40, k = 3, 70 pairs); decides whether the model is built
MILP_BYTES_PER_EDGE = 3600


#: above this many configurations and pairs the exact portfolio computes the flow LP's
#: bound beside the A* (decided by a size, not a time).  The LP's core is not free: on
#: this 2-core machine it slows the A* by 14 % (memory traffic).  Measured on urban
#: k = 3, 60 s: at |L1| = 30 (about 790 configurations; seeds 1, 2, 30) the LP finished
#: for seeds 1 and 2, whose optima the A* alone proves in 5 s and 16 s, and not for
#: seed 30, whose proof (57 s alone) it cost; at |L1| = 40 (1,459; seed 40) it brings
#: the gap from 2.8 % (the A* alone) to 0.7 %.  Below the threshold the A* runs alone.
LP_CONFIGS = 1200
LP_PAIRS = 24


class _LPBound:
    """:func:`shapeverify.planners.milp_flow.lp_bound` in a daemon thread (HiGHS releases the GIL,
    so
    it runs on its own core while the A* searches); ``result`` waits for it."""

    def __init__(self, g: ExplorationGraph, time_limit: float) -> None:
        self._out: tuple[float, dict] = (0.0, {"lp_status": "not finished", "seconds": 0.0})
        self._thread = threading.Thread(target=self._run, args=(g, time_limit), daemon=True)
        self._thread.start()

    def _run(self, g: ExplorationGraph, time_limit: float) -> None:
        try:
            self._out = lp_bound(g, time_limit)
        except Exception as exc:  # a failed bound is no bound (0), never a wrong one
            self._out = (0.0, {"lp_status": f"failed: {exc}", "seconds": 0.0})

    def result(self, timeout: float) -> tuple[float, dict]:
        self._thread.join(timeout)
        return self._out if not self._thread.is_alive() else (0.0, {"lp_status": "not finished"})


def one_pair_per_move(g: ExplorationGraph) -> bool:
    """True when no configuration measures two pairs the start does not (k = 2, the
    seed's TSP case): the covering tour is then a generalised TSP, where branch-and-cut
    is strong and the A*'s pair bounds are weak, so the portfolio runs the MILP first."""
    todo = g.full & ~g.cover[g.start]
    return all((g.cover[c] & todo).bit_count() <= 1 for c in reduce_configs(g))


def milp_memory_mb(g: ExplorationGraph) -> float:
    """The covering-tour MILP's memory in MiB, estimated from its edge count (the
    configurations left after dominance reduction; deterministic)."""
    n = len(reduce_configs(g)) + 1  # the open path's dummy node
    return n * (n - 1) / 2 * MILP_BYTES_PER_EDGE / 2**20


def milp_oversize(g: ExplorationGraph, memory_mb: float) -> str | None:
    """Why the covering-tour MILP may not be built within ``memory_mb`` MiB
    (:func:`milp_memory_mb`), or None when it fits."""
    need = milp_memory_mb(g)
    if need <= memory_mb:
        return None
    return (
        f"the MILP over {len(reduce_configs(g))} configurations would need about "
        f"{need:,.0f} MiB, more than the {memory_mb:g} MiB allowed (--max-memory)"
    )


#: the methods: name → what it is (``plan solve --method``, ``plan compare``)
REGISTRY: dict[str, str] = {
    "exact": "the exact portfolio: polished heuristics, then the A* (MILP beyond 62 pairs)",
    "dp": "the A* over (covered pairs, configuration) alone",
    "milp": "the MILP from the best heuristic's plan: --solver bc (SCIP branch-and-cut) "
    "| highs | scip (flow model reduced to cheaper walks, cvxpy)",
    "greedy": "the seed's greedy rule (Sec. 3.1.2)",
    "greedy-weighted": "greedy by pairs covered per unit cost",
    "beam": "beam search (width 200) over the A*'s states",
    "tsp-lkh": "k = 2: open-path TSP over the pairs' configurations, LKH (elkai)",
    "tsp-ortools": "k = 2: the same TSP with OR-Tools",
    "tsp-christofides": "k = 2: the same TSP with Christofides (networkx)",
    "two-phase-lkh": "k ≥ 3: greedy set cover, then an LKH tour",
    "two-phase-ortools": "k ≥ 3: greedy set cover, then an OR-Tools tour",
    "two-phase-christofides": "k ≥ 3: greedy set cover, then a Christofides tour",
    "two-phase-nn2opt": "k ≥ 3: greedy set cover, then nearest neighbour + 2-opt",
}
METHODS = tuple(REGISTRY)
HEURISTICS = tuple(m for m in METHODS if m not in ("exact", "dp", "milp"))


def solve(
    inst: Instance | ExplorationGraph,
    method: str = "exact",
    time_limit: float = 60.0,
    solver: str = "bc",
    max_states: int | None = None,
    warm: Plan | None = None,
    memory_mb: float | None = None,
) -> Plan:
    """Plan an exploration with one method (Sec. 3.1, Algorithms 1–3).

    Parameters
    ----------
    inst : Instance or ExplorationGraph
        The instance (roadmap, radio pairs L1, k robots, start, return rule), or its
        configuration graph G_k.
    method : str
        A name of :data:`REGISTRY`; an unknown name is refused with the list of choices.
    time_limit : float
        Wall-clock limit in seconds (stop ``time_limit``; depends on the machine).
    solver : str
        The MILP back-end: ``"bc"`` (SCIP branch-and-cut), ``"highs"`` or ``"scip"``.
    max_states : int, optional
        The A*'s work budget (``exact`` and ``dp``; stop ``node_limit``): the same plan
        and bound on every machine.
    warm : Plan, optional
        A known plan (``exact``, ``dp``, ``milp``;
        :func:`shapeverify.planners.plan.plan_from_json`),
        the incumbent when cheaper than the portfolio's own: the result is never worse.
    memory_mb : float, optional
        The A*'s store in MiB (default :data:`shapeverify.planners.astar.DEFAULT_MEMORY_MB`): past
        it
        the frontier is truncated with a recorded floor, so the bound stays proven (stop
        ``memory_limit``); it also decides whether the MILP model is built.

    Returns
    -------
    Plan
        ``optimal`` only when a solver or the A* proved it; otherwise the best plan found
        with its proven lower bound and the stop's cause.
    """
    g = inst if isinstance(inst, ExplorationGraph) else build(inst)
    if method not in METHODS:
        raise PlannerError(f"unknown method {method!r}; choose one of {', '.join(METHODS)}")
    budget: dict[str, Any] = {} if max_states is None else {"max_states": max_states}
    if memory_mb is not None:
        budget["memory_mb"] = memory_mb
    if max_states is not None and max_states < 1:
        raise PlannerError(f"max_states must be at least 1, got {max_states}")
    if warm is not None and method not in ("exact", "dp", "milp"):
        raise PlannerError(
            f"a warm start goes with an exact method (exact, dp, milp), not {method!r}"
        )
    from shapeverify.interrupts import check

    check()
    plan = _solve(g, method, time_limit, solver, budget, warm, memory_mb)
    check()  # a solver that caught Ctrl-C returned as if at a limit: the interrupt goes on
    return plan


def _solve(
    g: ExplorationGraph,
    method: str,
    time_limit: float,
    solver: str,
    budget: dict[str, Any],
    warm: Plan | None,
    memory_mb: float | None,
) -> Plan:
    """One method of :func:`solve`, its arguments checked."""
    if method == "dp":
        return exact.solve_dp(g, time_limit, incumbent=warm, **budget)
    if method == "milp":
        # the flow model (highs, scip) has its own size guard (planners.milp_flow)
        too_big = milp_oversize(g, memory_mb or DEFAULT_MEMORY_MB) if solver == "bc" else None
        if too_big is not None:
            raise PlannerError(
                f"{too_big}; raise --max-memory, or use method 'exact' (best heuristic with "
                "a proven bound)"
            )
        start = best_heuristic(g)  # the flow model is reduced to plans cheaper than it
        if warm is not None and warm.cost < start.cost:
            start = warm
        return exact.solve_milp(g, time_limit, solver, warm=start)
    if method == "exact":
        return solve_exact(g, time_limit, solver, warm=warm, **budget)
    if method == "beam":
        return exact.beam_search(g, 200, time_limit=max(time_limit, 600.0))
    if method in ("greedy", "greedy-weighted"):
        return heuristics.greedy(g, weighted=method.endswith("weighted"))
    if method.startswith("tsp-"):
        return heuristics.tsp_path(g, method[4:], time_limit=min(time_limit, 30.0))
    return heuristics.two_phase(g, method[len("two-phase-") :], time_limit=min(time_limit, 30.0))


#: the weighted A* among the incumbent's candidates (:func:`best_heuristic`): its weight,
#: its work budget in states generated (deterministic; about 350 MB of store at most) and
#: the largest G_k it runs on.  Urban k = 3, |L1| = 30, seeds 1–4 and 30: the polished
#: weight-2 plan is 1.2–12.5 % below the other heuristics' best (seed 30: 670.8 against
#: 678.7, which brings the portfolio's proof from 51 s to 39 s of A*); at |L1| = 40
#: (1,459 configurations) it spent 7 s without completing a plan, hence the size limit
#: (the same number as LP_CONFIGS by measurement, not by design)
WEIGHTED_A_STAR = 2.0
WEIGHTED_STATES = 2_000_000
WEIGHTED_MAX_CONFIGS = 1200


def best_heuristic(g: ExplorationGraph, beam_width: int | None = None) -> Plan:
    """The cheapest of the greedy rules, the two-phase method and (up to 62 pairs) a beam
    search over the A*'s states and a weighted A* (f = g + 2h, :data:`WEIGHTED_STATES`
    states at most, on G_k up to :data:`WEIGHTED_MAX_CONFIGS` configurations), each
    polished by local search and re-planned window by window
    (:func:`shapeverify.planners.heuristics.window_polish`).  The beam is 50 wide up to 20 pairs
    (the
    MOUT sizes, where the A* finishes in well under a second and the incumbent only
    prunes) and 200 above, so the portfolio's plan is never worse than the ``beam``
    method's (at |L1| = 24 the 50-wide beam left it 1.7 % above).  Every part has a
    budget of work, not of time, so the plan is the same on every machine.
    """
    if beam_width is None:
        beam_width = 50 if len(g.pairs) <= 20 else 200
    plans = [heuristics.greedy(g), heuristics.greedy(g, weighted=True)]
    plans.append(heuristics.two_phase(g, "nn2opt"))
    if len(g.pairs) <= 62:
        try:  # bounded work (deterministic); skipped only if it passes its guard
            plans.append(exact.beam_search(g, beam_width))
        except PlannerError:
            pass
        if len(g.configs) <= WEIGHTED_MAX_CONFIGS:
            w = exact.solve_dp(
                g, 600.0, max_states=WEIGHTED_STATES, weight=WEIGHTED_A_STAR
            )  # the state budget binds; the time limit is a guard
            if w.status == "heuristic":  # a complete plan (else the budget ran out first)
                plans.append(w)
    # every candidate polished and re-planned by windows, the cheapest kept (a candidate
    # that polishes worse can re-plan better: urban |L1| = 30, seed 30)
    done = [heuristics.window_polish(g, heuristics.polish(g, p)) for p in plans]
    return min(done, key=lambda q: (q.cost, q.method))


def solve_exact(
    g: ExplorationGraph,
    time_limit: float = 60.0,
    solver: str = "bc",
    max_states: int = DEFAULT_MAX_STATES,
    warm: Plan | None = None,
    memory_mb: float = DEFAULT_MEMORY_MB,
) -> Plan:
    """The exact portfolio (measured in ``benchmarks/bench_planners.py``).

    1. An incumbent: the best of the polished heuristics and a beam search
       (:func:`best_heuristic`).
    2. With at most 62 pairs: when no configuration measures two pairs
       (:func:`one_pair_per_move`, the k = 2 TSP case), the MILP first with half the time
       left, which usually proves it; then the A* over (covered pairs, configuration) with
       the two- and three-pair bounds, pruned by the incumbent, for the rest of the budget: it
       proves optimality itself (a complete state is reached, or nothing beats the
       incumbent), or its least open f is the reported bound.  On a G_k of more than
       :data:`LP_CONFIGS` configurations and :data:`LP_PAIRS` pairs the flow LP's safe bound
       (:func:`shapeverify.planners.milp_flow.lp_bound`) runs beside it on a second core, with the
       same time limit: the larger bound is reported, and it proves the best plan
       optimal when it reaches its cost.
    3. Otherwise, the one-, two- and three-pair bound at the start
       (:func:`shapeverify.planners.bounds.root_bound`, valid for any number of pairs), and the
       covering-path MILP with ``solver`` (default: SCIP branch-and-cut) warm-started with
       the incumbent when its model fits ``memory_mb`` (:func:`milp_oversize`); else the
       incumbent with the root bound, status ``memory_limit``.
    """
    t0 = time.perf_counter()

    def left() -> float:
        return max(0.5, time_limit - (time.perf_counter() - t0))

    if g.cover[g.start] == g.full:
        return Plan("exact", [g.start], 0.0, "optimal", 0.0, 0.0, {"note": "nothing to move for"})
    inc = best_heuristic(g)
    if warm is not None and warm.cost < inc.cost - 1e-9:
        inc = warm
    dt = time.perf_counter() - t0
    stages: list[str] = [f"incumbent {inc.method} {inc.cost:.6g} ({dt:.2f} s)"]
    if len(g.pairs) <= 62:
        milp_bound = None
        if one_pair_per_move(g) and milp_oversize(g, memory_mb) is None:
            # the seed's TSP case (Algorithm 1): branch-and-cut is strong, the A* is not
            m = exact.solve_milp(g, left() / 2, solver, warm=inc)
            stages.append(f"MILP {m.method} ({m.seconds:.2f} s): {m.status}")
            if m.status == "optimal":
                m.method = f"exact({m.method})"
                m.seconds = time.perf_counter() - t0
                m.details["stages"] = stages
                return m
            milp_bound = m.lower_bound
            if m.cost < inc.cost - 1e-9:
                inc = m
        # on a large G_k the flow LP's safe bound runs on a second core beside the A*
        # (HiGHS releases the GIL); it is far above the A*'s there (urban |L1| = 40)
        large = len(g.configs) > LP_CONFIGS and len(g.pairs) > LP_PAIRS
        lp_job = _LPBound(g, left()) if large else None
        p = exact.solve_dp(g, left(), max_states=max_states, incumbent=inc, memory_mb=memory_mb)
        stages.append(f"A* ({p.seconds:.2f} s, {p.details.get('expanded')} expanded): {p.status}")
        lp = None
        if lp_job is not None and p.status != "optimal":
            lp, info = lp_job.result(left() + 5.0)
            stages.append(f"LP bound {lp:.6g} ({info.get('seconds', 0):.2f} s, "
                          f"{info.get('lp_status')}; beside the A*)")  # fmt: skip
            best = p if p.cost < inc.cost - 1e-9 else inc
            if lp >= best.cost - 1e-9 * max(1.0, best.cost):
                return Plan(
                    f"exact({best.method}, LP bound)", list(best.sequence), best.cost,
                    "optimal", best.cost, time.perf_counter() - t0, {"stages": stages},
                )  # fmt: skip
        bounds = [b for b in (p.lower_bound, milp_bound, lp) if b is not None]
        bound = max(bounds) if bounds else None
    else:
        root, terms = root_bound(g)
        stages.append(f"root bound {root:.6g} ({terms} bound at the start)")
        too_big = milp_oversize(g, memory_mb)
        if too_big is not None:
            p = Plan(
                "exact",
                list(inc.sequence),
                inc.cost,
                "memory_limit",
                root,
                time.perf_counter() - t0,
                {"stop": f"memory: {too_big}; the bound is the {terms} bound at the start"},
            )
            stages.append("MILP skipped (memory)")
        else:
            p = exact.solve_milp(g, left(), solver, warm=inc)
            stages.append(f"MILP {p.method} ({p.seconds:.2f} s): {p.status}")
        bound = max(root, p.lower_bound) if p.lower_bound is not None else root
    if p.status == "optimal":
        p.method = "exact(A*)" if p.method == "dp" else f"exact({p.method})"
        p.seconds = time.perf_counter() - t0
        p.details["stages"] = stages
        return p
    q = p if p.cost < inc.cost - 1e-9 else Plan(p.method, list(inc.sequence), inc.cost, "", None)
    q.lower_bound = min(bound, q.cost) if bound is not None else None
    q.status = p.status if p.status in STOPS else "time_limit"
    q.method = "exact(best found)"
    q.seconds = time.perf_counter() - t0
    q.details = {**p.details, "stages": stages, "incumbent": inc.method}
    return q


def plot_plan(g: ExplorationGraph, plan: Plan, out: Path) -> Path:
    """Save :func:`plan_figure` to ``out``."""
    from shapeverify.reports.style import save

    return save(plan_figure(g, plan), out)


def plan_figure(g: ExplorationGraph, plan: Plan, ax: Any = None) -> Any:
    """The plan on the roadmap: roads, radiomap pairs (dashed) and each robot's route;
    drawn on ``ax`` if given (else a new Figure), returns the matplotlib Figure (in the
    project style, :mod:`shapeverify.reports.style`)."""
    from shapeverify.reports.style import styled

    return styled(_plan_figure)(g, plan, ax)


def _plan_figure(g: ExplorationGraph, plan: Plan, ax: Any = None) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx

    from shapeverify.reports.style import plain

    from .exploration import robot_waypoints

    inst = g.instance
    G = inst.graph()
    pos = dict(inst.nodes)
    if all(p == (0.0, 0.0) for p in pos.values()):
        pos = nx.spring_layout(G, seed=1)
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 7))
    else:
        fig = ax.figure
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
            label=plain(f"robot {r + 1} from {wps[0]}"),
        )
        ax.plot(xs[0], ys[0], "x", color=colours[r % len(colours)], ms=10, mew=2)
    ax.set_title(plain(f"{inst.name}: {plan.describe()}"), fontsize=9)
    from matplotlib.lines import Line2D

    # every mark explained; below the roadmap, never over a node or a route
    extra = [
        Line2D([], [], color="0.75", lw=3, label="road (roadmap edge)"),
        Line2D([], [], color="tab:purple", ls="--", lw=1.2, label="radiomap pair to measure"),
        Line2D([], [], color="k", ls="", marker="x", ms=8, mew=2, label="robot's start"),
    ]
    handles = ax.get_legend_handles_labels()[0] + extra
    ax.legend(
        handles=handles,
        fontsize=8,
        loc="upper center",
        bbox_to_anchor=(0.5, -0.06),
        ncol=2,
        frameon=False,
    )
    ax.set_aspect("equal")
    ax.set_xlabel("x (roadmap coordinate unit)")
    ax.set_ylabel("y (roadmap coordinate unit)")
    ax.tick_params(left=True, bottom=True, labelleft=True, labelbottom=True)
    fig.tight_layout()
    return fig
