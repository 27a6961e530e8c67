"""Exact methods: the covering tour / covering path MILP (cvxpy + HiGHS or SCIP) and an
exact A* dynamic program over (covered pairs, configuration).

The covering tour problem on an explicit symmetric matrix C with cover sets: choose
nodes y_i and tour edges x_ij (undirected) of least total cost such that every
element is covered by a chosen node.  The TSP (every node its own element) and the
generalized TSP (every node covers its cluster) are special cases; the radio-map
exploration is the case where the nodes are the configurations of G_k and the
elements the L1 pairs.  An *open path* from a fixed start is a tour through a
zero-cost dummy node fixed next to the start (networkx's ``cycle=False`` only drops
the heaviest edge of a tour, which is not the same).

Formulation (undirected, Dantzig–Fulkerson–Johnson style)::

    min Σ c_e x_e
    Σ_{e ∋ i} x_e = 2 y_i                     (degree)
    Σ_{i covers t} y_i ≥ 1                     (every element covered)
    y_root = 1                                 (the start, when there is one)
    x(δ(S)) ≥ 2 y_i       root ∉ S, i ∈ S      (generalized subtour elimination, rooted)
    x(δ(S)) ≥ 2 (y_i + y_j − 1)  i ∈ S, j ∉ S  (the same without a root)

cvxpy has no lazy-constraint callbacks, so the cuts are added in rounds: the LP
relaxation is strengthened first (cuts from the components of the fractional
support), then the MILP is re-solved with the cuts violated by its integer
solution until one connected tour remains.  Every round solved to optimality is a
relaxation, so its objective is a proven lower bound; every integer solution is
patched into a feasible tour (nearest neighbour + 2-opt on its chosen nodes), an
upper bound.  Optimality is claimed only when the solver reports ``optimal`` for a
round whose solution is a single tour.

Size: the covering-tour MILP (cvxpy rounds), the A* and the beam search over (covered pairs,
configuration) share the pair and triple bounds and the state encoding.
"""

from __future__ import annotations

import time

import cvxpy as cp
import networkx as nx
import numpy as np
import scipy.sparse as sps

from .astar import solve_dp  # noqa: F401  (re-exported)
from .bounds import PairBound, pair_bounds, triple_bounds  # noqa: F401  (re-exported)
from .errors import PlannerError
from .exploration import ExplorationGraph
from .plan import Plan, covers_all, plan_cost
from .tours import (  # noqa: F401  (re-exported: the names exact.* had before)
    TourResult,
    cover_sets,
    nearest_neighbour,
    patch_tour,
    tour_cost,
    tour_from_edges,
    two_opt,
)
from .tours import reduce_configs as _reduce
from .tours import tour_from_edges as _tour_from_edges

SOLVERS = {"highs": cp.HIGHS, "scip": "SCIP"}
#: the exact MILP back-ends: cvxpy rounds (HiGHS, SCIP) or SCIP branch-and-cut (PySCIPOpt)
BACKENDS = ("bc", *SOLVERS)


def covering_tour_milp(
    C: np.ndarray,
    covers: list[list[int]],
    *,
    root: int | None = None,
    time_limit: float = 60.0,
    solver: str = "highs",
    warm_order: list[int] | None = None,
    verbose: bool = False,
    force_edges: list[tuple[int, int]] | None = None,
    partition: bool = False,
) -> TourResult:
    """Solve the covering tour problem exactly (see the module docstring).

    ``partition=True`` (the GTSP: the cover sets partition the nodes and, costs being
    metric, each is visited exactly once) uses Σ_{i∈K} y_i = 1 and cluster-aggregated
    cuts x(δ(S)) ≥ 2 (Σ_{i∈S∩K} y_i + Σ_{j∈K0∖S} y_j − 1) with K0 the smallest cluster
    as the "root".
    """
    t0 = time.perf_counter()
    n = C.shape[0]
    if solver not in SOLVERS:
        raise PlannerError(f"solver must be one of {sorted(SOLVERS)}, got {solver!r}")
    if solver == "scip" and "SCIP" not in cp.installed_solvers():
        raise PlannerError("SCIP is not installed for cvxpy: pip install pyscipopt")
    iu, ju = np.triu_indices(n, 1)
    m = len(iu)
    cost = C[iu, ju]
    inc = sps.csr_matrix(
        (np.ones(2 * m), (np.r_[iu, ju], np.r_[np.arange(m), np.arange(m)])), shape=(n, m)
    )
    cov_rows, cov_cols = [], []
    for t, nodes in enumerate(covers):
        if not nodes:
            raise PlannerError(f"element {t} can be covered by no node: the instance is infeasible")
        cov_rows += [t] * len(nodes)
        cov_cols += list(nodes)
    A_cov = sps.csr_matrix((np.ones(len(cov_rows)), (cov_rows, cov_cols)), shape=(len(covers), n))
    edge_index = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(iu, ju, strict=True))}

    def delta(S: set[int]) -> np.ndarray:
        Sa = np.zeros(n, dtype=bool)
        Sa[list(S)] = True
        return np.nonzero(Sa[iu] != Sa[ju])[0]

    cut_x: list[np.ndarray] = []
    cut_y: list[dict[int, float]] = []
    cut_c: list[float] = []
    seen: set[tuple[object, ...]] = set()

    root_set = min(covers, key=len) if (partition and root is None) else None

    def add_cuts(x: np.ndarray, y: np.ndarray, comps: list[set[int]]) -> int:
        added = 0
        if root_set is not None:
            for S in comps:
                d = delta(S)
                outside_root = [j for j in root_set if j not in S]
                for t, K in enumerate(covers):
                    inS = [i for i in K if i in S]
                    if not inS:
                        continue
                    rhs = 2 * (sum(y[i] for i in inS) + sum(y[j] for j in outside_root) - 1)
                    key: tuple[object, ...] = (frozenset(S), "K", t)
                    if key in seen or x[d].sum() >= rhs - 1e-6:
                        continue
                    seen.add(key)
                    coef: dict[int, float] = {}
                    for i in inS:
                        coef[i] = coef.get(i, 0.0) + 2.0
                    for j in outside_root:
                        coef[j] = coef.get(j, 0.0) + 2.0
                    cut_x.append(d)
                    cut_y.append(coef)
                    cut_c.append(-2.0)
                    added += 1
            return added
        chosen = [i for i in range(n) if y[i] > 0.5]
        for S in comps:
            if root is not None and root in S:
                continue
            d = delta(S)
            for i in S:
                if y[i] <= 1e-6:
                    continue
                if root is not None:
                    key = (frozenset(S), i)  # type: ignore[assignment]
                    if key in seen or x[d].sum() >= 2 * y[i] - 1e-6:
                        continue
                    seen.add(key)
                    cut_x.append(d)
                    cut_y.append({i: 2.0})
                    cut_c.append(0.0)
                    added += 1
                else:
                    outside = [j for j in chosen if j not in S]
                    if not outside:
                        continue
                    j = outside[0]
                    key = (frozenset(S), i, j)  # type: ignore[assignment]
                    if key in seen or x[d].sum() >= 2 * (y[i] + y[j] - 1) - 1e-6:
                        continue
                    seen.add(key)
                    cut_x.append(d)
                    cut_y.append({i: 2.0, j: 2.0})
                    cut_c.append(-2.0)
                    added += 1
        return added

    def build(integer: bool) -> tuple[cp.Problem, cp.Variable, cp.Variable]:
        x = cp.Variable(m, boolean=integer)
        y = cp.Variable(n, boolean=integer)
        cons = [inc @ x == 2 * y, (A_cov @ y == 1) if partition else (A_cov @ y >= 1)]
        if not integer:
            cons += [x >= 0, x <= 1, y >= 0, y <= 1]
        if root is not None:
            cons.append(y[root] == 1)
        for a, b in force_edges or []:
            cons.append(x[edge_index[(min(a, b), max(a, b))]] == 1)
        if cut_x:
            rows, cols, vals = [], [], []
            yr, yc, yv = [], [], []
            for r, (d, yy) in enumerate(zip(cut_x, cut_y, strict=True)):
                rows += [r] * len(d)
                cols += list(d)
                vals += [1.0] * len(d)
                for i, v in yy.items():
                    yr.append(r)
                    yc.append(i)
                    yv.append(v)
            G = sps.csr_matrix((vals, (rows, cols)), shape=(len(cut_x), m))
            H = sps.csr_matrix((yv, (yr, yc)), shape=(len(cut_x), n))
            cons.append(G @ x - H @ y >= np.array(cut_c))
        return cp.Problem(cp.Minimize(cost @ x), cons), x, y

    def components(xv: np.ndarray, yv: np.ndarray, thr: float) -> list[set[int]]:
        gr = nx.Graph()
        gr.add_nodes_from(i for i in range(n) if yv[i] > 1e-6)
        for e in np.nonzero(xv > thr)[0]:
            gr.add_edge(int(iu[e]), int(ju[e]))
        return [set(c) for c in nx.connected_components(gr)]

    path_end = None
    if force_edges and root is not None:
        a, b = force_edges[0]
        path_end = b if a == root else a  # the dummy of an open path

    def patch(chosen: list[int]) -> list[int]:
        return patch_tour(C, chosen, root if root is not None else min(chosen), path_end)

    best_order = list(warm_order) if warm_order else None
    best_cost = tour_cost(C, best_order) if best_order else np.inf
    lb: float | None = None
    log: list[str] = []
    rounds = 0

    def left() -> float:
        return time_limit - (time.perf_counter() - t0)

    opts = {"verbose": verbose}
    # LP phase: strengthen the relaxation with component cuts of fractional solutions
    for _ in range(30):
        if left() <= 0:
            break
        prob, x, y = build(False)
        try:
            prob.solve(solver=SOLVERS[solver] if solver == "highs" else cp.HIGHS, **opts)
        except cp.error.SolverError as exc:
            log.append(f"LP failed: {exc}")
            break
        rounds += 1
        if prob.status != "optimal":
            log.append(f"LP status {prob.status}")
            break
        lb = max(lb or -np.inf, float(prob.value))
        xv, yv = np.asarray(x.value), np.asarray(y.value)
        added = 0
        for thr in (1e-6, 0.3, 0.5, 0.7):
            comps = components(xv, yv, thr)
            if len(comps) > 1:
                added += add_cuts(xv, yv, comps)
        if added == 0:
            break
    log.append(f"LP phase: bound {lb}, {len(cut_x)} cuts")
    status = "time_limit"
    while left() > 0:
        prob, x, y = build(True)
        kw: dict = dict(opts)
        # zero gaps: a round's "optimal" is then its proven optimum, so a valid bound
        # (HiGHS's default relative gap of 1e-4 would let "optimal" sit above it)
        if solver == "highs":
            kw.update(time_limit=max(left(), 0.5), mip_rel_gap=0.0, mip_abs_gap=0.0)
        else:
            kw["scip_params"] = {"limits/time": max(left(), 0.5), "limits/gap": 0.0,
                                 "misc/catchctrlc": False}  # fmt: skip
        try:
            prob.solve(solver=SOLVERS[solver], **kw)
        except cp.error.SolverError as exc:
            log.append(f"MILP failed: {exc}")
            status = "failed" if best_order is None else "time_limit"
            break
        rounds += 1
        if prob.status not in ("optimal", "optimal_inaccurate", "user_limit"):
            log.append(f"MILP status {prob.status}")
            status = "failed" if prob.status in ("infeasible", "unbounded") else "time_limit"
            break
        if x.value is None:
            break
        xv, yv = np.round(np.asarray(x.value)), np.round(np.asarray(y.value))
        proven = prob.status == "optimal"
        if proven:
            lb = max(lb or -np.inf, float(prob.value))
        chosen = [i for i in range(n) if yv[i] > 0.5]
        if not chosen:
            log.append(f"MILP returned no usable solution (status {prob.status})")
            status = "time_limit"
            break
        order = patch(chosen)
        oc = tour_cost(C, order)
        if oc < best_cost - 1e-9:
            best_order, best_cost = order, oc
        comps = components(xv, yv, 0.5)
        if len(comps) == 1 and proven:
            if abs(oc - float(prob.value)) > 1e-6 * max(1.0, abs(oc)):
                # the integer solution is one tour: its cost is the objective
                order = _tour_from_edges(xv, iu, ju, chosen, root)
                oc = tour_cost(C, order)
                if oc < best_cost:
                    best_order, best_cost = order, oc
            status = "optimal"
            best_cost = min(best_cost, oc)
            break
        if not proven:
            log.append(f"MILP hit the time limit with status {prob.status}")
            status = "time_limit"
            break
        add_cuts(xv, yv, comps)
    if best_order is None:
        return TourResult(
            [], np.inf, "failed", lb, rounds, len(cut_x), time.perf_counter() - t0, log
        )
    if status == "optimal" and lb is not None and best_cost > lb + 1e-6 * max(1, abs(lb)):
        status = "time_limit"  # defensive: never claim optimal without matching bound
    if status == "optimal":
        lb = best_cost
    if root is not None and best_order[0] != root:
        k = best_order.index(root)
        best_order = best_order[k:] + best_order[:k]
    return TourResult(
        best_order, best_cost, status, lb, rounds, len(cut_x), time.perf_counter() - t0, log
    )


# -- the exploration problem -------------------------------------------------------------


def solve_milp(
    g: ExplorationGraph, time_limit: float = 60.0, solver: str = "highs", warm: Plan | None = None
) -> Plan:
    """Least-cost covering path (or tour, with ``return_to_start``) on G_k by the MILP.

    ``solver``: ``"bc"`` (SCIP branch-and-cut on the covering tour over all configuration
    pairs, :mod:`shapeverify.planners.branch_cut`), or ``"highs"`` / ``"scip"`` (the compact
    multi-commodity-flow model through cvxpy, :mod:`shapeverify.planners.milp_flow`).  A ``warm``
    plan cheaper than what the solver found is returned instead, with the solver's bound;
    the flow model is first reduced to the walks cheaper than it
    (:mod:`shapeverify.planners.milp_fixing`), and returns it when it finds nothing cheaper."""
    if solver not in BACKENDS:
        raise PlannerError(f"solver must be one of {', '.join(BACKENDS)}, got {solver!r}")
    t0 = time.perf_counter()
    if solver in SOLVERS:
        from .milp_flow import flow_milp

        # the incumbent is flow_milp's own: it never returns a costlier plan
        return flow_milp(g, time_limit, solver, incumbent=warm)
    if g.cover[g.start] == g.full:
        return Plan(
            "milp",
            [g.start],
            0.0,
            "optimal",
            0.0,
            time.perf_counter() - t0,
            {"note": "the start configuration measures every pair"},
        )
    keep = _reduce(g)
    C = g.cost_matrix()[np.ix_(keep, keep)]
    root = keep.index(g.start)
    open_path = not g.instance.return_to_start
    if open_path:  # a zero-cost dummy node next to the start turns the path into a tour
        n = len(keep)
        C2 = np.zeros((n + 1, n + 1))
        C2[:n, :n] = C
        C = C2
        dummy = n
    covers = cover_sets(g, keep)
    if open_path:
        covers.append([dummy])  # the dummy is always on the tour
    warm_order = None
    if warm is not None and warm.sequence and all(c in keep for c in warm.sequence):
        warm_order = [keep.index(c) for c in warm.sequence] + ([dummy] if open_path else [])
    if solver == "bc":
        from .branch_cut import covering_tour_bc

        res = covering_tour_bc(
            C,
            covers,
            root=root,
            time_limit=time_limit,
            warm_order=warm_order,
            force_edges=[(root, dummy)] if open_path else [],
        )
    else:
        res = covering_tour_milp(
            C,
            covers,
            root=root,
            time_limit=time_limit,
            solver=solver,
            warm_order=warm_order,
            force_edges=[(root, dummy)] if open_path else [],
        )
    if res.status == "failed" or not res.order:
        if warm is not None:
            return Plan(
                "milp",
                warm.sequence,
                warm.cost,
                "time_limit",
                res.lower_bound,
                time.perf_counter() - t0,
                {"log": res.log, "note": "kept warm start"},
            )
        raise PlannerError(f"the MILP found no plan in {time_limit} s: {res.log[-1:]}")
    order = res.order
    if open_path:
        k = order.index(dummy)
        order = order[k + 1 :] + order[:k]
        if order[0] != root:
            order = order[::-1]
    seq = [keep[i] for i in order]
    cost = plan_cost(g, seq)
    if not covers_all(g, seq):  # pragma: no cover - defensive
        raise PlannerError("internal error: the MILP plan does not cover every pair")
    return Plan(
        f"milp-{solver}",
        seq,
        cost,
        res.status,
        res.lower_bound,
        time.perf_counter() - t0,
        {"rounds": res.rounds, "cuts": res.cuts, "nodes_in_model": len(keep), "log": res.log},
    )


def beam_search(g: ExplorationGraph, width: int = 200, time_limit: float = 600.0) -> Plan:
    """A heuristic plan by beam search over (covered pairs, configuration).

    Level by level, every state in the beam moves to each configuration that measures a
    new pair; the ``width`` states of least f = g + h (the A*'s bound) are kept (one per
    (mask, configuration), the cheapest).  Complete states are collected; the cheapest
    plan found is returned (a heuristic: states outside the beam are discarded).

    The work is bounded by the instance (at most one level per pair, ``width`` states per
    level), so the plan does not depend on the machine or its load; ``time_limit`` is a
    wall-clock *guard* only: past it the search fails with :class:`PlannerError` instead of
    returning whatever a loaded machine reached.
    """
    t0 = time.perf_counter()
    C = g.cost_matrix()
    P = len(g.pairs)
    if P > 62:
        raise PlannerError(f"beam search keeps covered pairs in 64 bits: {P} pairs > 62")
    keep = np.array(_reduce(g), dtype=np.int64)
    cov_keep = np.array(g.cover, dtype=np.int64)[keep]
    hvec = PairBound(g, pair_bounds(g)[1])
    back = g.instance.return_to_start
    full = g.full
    beam: list[tuple[int, int, float, tuple[int, ...]]] = [
        (int(g.cover[g.start]), int(g.start), 0.0, (int(g.start),))
    ]
    best_seq: tuple[int, ...] | None = None
    best_cost = np.inf
    levels = 0
    while beam:
        if time.perf_counter() - t0 > time_limit:
            raise PlannerError(
                f"beam search passed its wall-clock guard of {time_limit:g} s at level "
                f"{levels}; raise the time limit or use method 'exact'/'greedy'"
            )
        levels += 1
        cand: dict[tuple[int, int], tuple[float, float, tuple[int, ...]]] = {}
        for mask, c, cst, seq in beam:
            if mask == full:
                tot = cst + (float(C[c, g.start]) if back else 0.0)
                if tot < best_cost - 1e-12:
                    best_cost, best_seq = tot, seq
                continue
            new = cov_keep | mask
            sel = np.nonzero(new != mask)[0]
            ds, nm = keep[sel], new[sel]
            nc = cst + C[c, ds]
            fs = nc + hvec(ds, nm)
            order = np.argsort(fs, kind="stable")[:width]
            for j in order.tolist():
                if fs[j] >= best_cost - 1e-12:
                    break
                key = (int(nm[j]), int(ds[j]))
                old = cand.get(key)
                if old is None or nc[j] < old[1] - 1e-12:
                    cand[key] = (float(fs[j]), float(nc[j]), (*seq, int(ds[j])))
        ranked = sorted(cand.items(), key=lambda kv: (kv[1][0], kv[0]))[:width]
        beam = [(m_, d, v[1], v[2]) for (m_, d), v in ranked]
    if best_seq is None:
        raise PlannerError(f"beam search found no plan in {time_limit} s")
    plan_seq = list(best_seq)
    return Plan(
        f"beam{width}",
        plan_seq,
        plan_cost(g, plan_seq),
        "heuristic",
        None,
        time.perf_counter() - t0,
        {"width": width, "levels": levels},
    )
