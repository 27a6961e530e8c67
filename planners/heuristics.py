"""Heuristics: the seed's greedy rule, TSP heuristics for k = 2, a two-phase method for k ≥ 3.

* :func:`greedy` — Sec. 3.1.2: "at any configuration, the next configuration chosen is the
  one that increases the number of edges measured in L1 and requires the least amount of
  moves to reach".  Ties are broken by more new pairs, then by the lowest configuration
  index (deterministic).  ``weighted=True`` instead minimises move cost per new pair.
* :func:`tsp_path` — k = 2 (Algorithm 1): the open-path TSP over the L1 pairs from the
  start, with LKH-3 (``elkai``), OR-Tools routing, or networkx's Christofides.  The open
  path from a fixed start is solved properly: a dummy node d with cost 0 to the start and
  the same large cost B to every other node, so that every optimal tour enters d from the
  start and leaves it to the path's end (the constant B is paid once by every such tour).
* :func:`two_phase` — k ≥ 3: a greedy set cover of the L1 pairs by configurations, then a
  TSP order of the chosen configurations by the same heuristics.
"""

from __future__ import annotations

import time
from collections.abc import Iterator

import networkx as nx
import numpy as np

from .errors import PlannerError
from .exploration import ExplorationGraph
from .plan import Plan, covers_all, plan_cost
from .tours import nearest_neighbour, two_opt
from .tours import reduce_configs as _reduce


def greedy(g: ExplorationGraph, weighted: bool = False) -> Plan:
    """The seed's greedy rule (see the module docstring)."""
    t0 = time.perf_counter()
    C = g.cost_matrix()
    mask, cur, seq = g.cover[g.start], g.start, [g.start]
    while mask != g.full:
        best = None
        for d in range(len(g.configs)):
            gain = bin(g.cover[d] & ~mask).count("1")
            if gain == 0:
                continue
            key = (C[cur, d] / gain, -gain, d) if weighted else (C[cur, d], -gain, d)
            if best is None or key < best[0]:
                best = (key, d)
        if best is None:
            raise PlannerError("greedy: some pair can be measured by no configuration")
        cur = best[1]
        seq.append(cur)
        mask |= g.cover[cur]
    name = "greedy-weighted" if weighted else "greedy"
    return Plan(
        name,
        seq,
        plan_cost(g, seq),
        "heuristic",
        None,
        time.perf_counter() - t0,
        {
            "tie_break": "least move cost, then most new pairs, then lowest index"
            if not weighted
            else "least cost per new pair, then most new pairs"
        },
    )


# -- TSP heuristics on an explicit matrix --------------------------------------------------


def _scale(C: np.ndarray) -> tuple[np.ndarray, float]:
    """Integer matrix for solvers that need integers (scaled so that rounding is tiny)."""
    mx = float(np.max(C)) if C.size else 1.0
    s = 1.0 if np.allclose(C, np.round(C)) else 1e6 / max(mx, 1e-9)
    return np.round(C * s).astype(np.int64), s


def order_tour(
    C: np.ndarray,
    method: str,
    start: int | None = 0,
    open_path: bool = False,
    seed: int = 0,
    time_limit: float = 10.0,
) -> list[int]:
    """A heuristic tour (closed) or open path from ``start`` over all nodes of C.

    For an open path a dummy node d is added with cost 0 to ``start`` and a constant
    B > n·max(C) to every other node; an optimal tour then uses d–start and one d–end edge,
    and cutting it at d gives the optimal open path (dropping the heaviest edge of a tour,
    as networkx's ``cycle=False`` does, is not the same).
    """
    n = C.shape[0]
    if n <= 2:
        order = list(range(n))
        if start is not None and order and order[0] != start:
            order.remove(start)
            order.insert(0, start)
        return order
    if open_path:
        s0 = start if start is not None else 0
        big = n * float(np.max(C)) + 1.0
        M = np.full((n + 1, n + 1), big)
        M[:n, :n] = C
        M[n, n] = 0.0
        M[n, s0] = M[s0, n] = 0.0
        dummy = n
    else:
        M, dummy = C, None
    if method == "lkh":
        import elkai

        Mi, _ = _scale(M)
        tour = elkai.DistanceMatrix(Mi.tolist()).solve_tsp(runs=10)
        tour = tour[:-1] if len(tour) > 1 and tour[0] == tour[-1] else tour
    elif method == "ortools":
        tour = _ortools(M, time_limit, seed)
    elif method == "christofides":
        gr = nx.Graph()
        for i in range(M.shape[0]):
            for j in range(i + 1, M.shape[0]):
                gr.add_edge(i, j, weight=float(M[i, j]))
        tour = nx.approximation.christofides(gr, weight="weight")[:-1]
    elif method == "nn2opt":
        tour = two_opt(
            M, nearest_neighbour(M, list(range(M.shape[0])), start if start is not None else 0)
        )
    else:
        raise PlannerError(
            f"unknown TSP heuristic {method!r}; use lkh, ortools, christofides or nn2opt"
        )
    tour = [int(v) for v in tour]
    if dummy is not None:
        k = tour.index(dummy)
        tour = tour[k + 1 :] + tour[:k]
        if start is not None and tour[0] != start:
            if tour[-1] == start:
                tour = tour[::-1]
            else:  # a heuristic left the start away from the dummy: repair by 2-opt
                k = tour.index(start)
                tour = two_opt(C, tour[k:] + tour[:k], fixed_first=True, closed=False)
    elif start is not None:
        k = tour.index(start)
        tour = tour[k:] + tour[:k]
    return tour


def _ortools(M: np.ndarray, time_limit: float, seed: int) -> list[int]:
    from ortools.constraint_solver import pywrapcp, routing_enums_pb2

    Mi, _ = _scale(M)
    n = M.shape[0]
    mgr = pywrapcp.RoutingIndexManager(n, 1, 0)
    routing = pywrapcp.RoutingModel(mgr)

    def dist(i: int, j: int) -> int:
        return int(Mi[mgr.IndexToNode(i), mgr.IndexToNode(j)])

    cb = routing.RegisterTransitCallback(dist)
    routing.SetArcCostEvaluatorOfAllVehicles(cb)
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    # guided local search never stops by itself; on small tours a greedy descent reaches its
    # local optimum and returns at once instead of running to the time limit
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GREEDY_DESCENT
        if n <= 12
        else routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH
    )
    # guided local search: 1 s + 0.1 s per node, at most the time limit (its quality
    # settles long before; running it to a 60 s limit on every tour bought nothing)
    params.time_limit.FromMilliseconds(int(1000 * min(time_limit, 1.0 + 0.1 * n)))
    sol = routing.SolveWithParameters(params)
    if sol is None:
        raise PlannerError("OR-Tools found no tour")
    idx, tour = routing.Start(0), []
    while not routing.IsEnd(idx):
        tour.append(mgr.IndexToNode(idx))
        idx = sol.Value(routing.NextVar(idx))
    return tour


def tsp_path(g: ExplorationGraph, method: str = "lkh", time_limit: float = 5.0) -> Plan:
    """k = 2 (Algorithm 1): the open-path TSP over the configurations of the L1 pairs."""
    t0 = time.perf_counter()
    if g.k != 2:
        raise PlannerError(
            f"the tsp-* methods are for k = 2 robots (Algorithm 1); this instance has "
            f"k = {g.k}: use --method two-phase-lkh (or two-phase-ortools, "
            "two-phase-christofides, two-phase-nn2opt), greedy, beam or exact"
        )
    s = g.cover[g.start]
    nodes = [g.start] + [
        c
        for c in range(len(g.configs))
        if c != g.start and bin(g.cover[c]).count("1") == 1 and not g.cover[c] & s
    ]
    C = g.cost_matrix()[np.ix_(nodes, nodes)]
    order = order_tour(
        C, method, start=0, open_path=not g.instance.return_to_start, time_limit=time_limit
    )
    seq = [nodes[i] for i in order]
    return Plan(
        f"tsp-{method}",
        seq,
        plan_cost(g, seq),
        "heuristic",
        None,
        time.perf_counter() - t0,
        {"nodes": len(nodes)},
    )


def two_phase(g: ExplorationGraph, method: str = "lkh", time_limit: float = 5.0) -> Plan:
    """k ≥ 3: greedy set cover of the pairs by configurations, then a TSP order."""
    t0 = time.perf_counter()
    C = g.cost_matrix()
    mask = g.cover[g.start]
    chosen: list[int] = []
    while mask != g.full:
        best = None
        for d in range(len(g.configs)):
            gain = bin(g.cover[d] & ~mask).count("1")
            if gain:
                # most new pairs; ties by distance to the configurations chosen so far
                near = min(C[d, c] for c in [g.start, *chosen])
                key = (-gain, near, d)
                if best is None or key < best[0]:
                    best = (key, d)
        if best is None:
            raise PlannerError("two-phase: some pair can be measured by no configuration")
        chosen.append(best[1])
        mask |= g.cover[best[1]]
    nodes = [g.start, *chosen]
    sub = C[np.ix_(nodes, nodes)]
    order = order_tour(
        sub, method, start=0, open_path=not g.instance.return_to_start, time_limit=time_limit
    )
    seq = [nodes[i] for i in order]
    assert covers_all(g, seq)
    return Plan(
        f"two-phase-{method}",
        seq,
        plan_cost(g, seq),
        "heuristic",
        None,
        time.perf_counter() - t0,
        {"set_cover_size": len(chosen)},
    )


# -- local search on a plan -----------------------------------------------------------------


def _reorderings(seq: list[int]) -> Iterator[list[int]]:
    """The start kept first: every or-opt move (one configuration moved elsewhere), then
    every 2-opt move (a segment reversed), in index order."""
    n = len(seq)
    for i in range(1, n):
        rest = seq[:i] + seq[i + 1 :]
        for p in range(1, n):
            if p != i:
                yield rest[:p] + [seq[i]] + rest[p:]
    for i in range(1, n - 1):
        for j in range(i + 1, n):
            yield seq[:i] + seq[i : j + 1][::-1] + seq[j + 1 :]


def polish(g: ExplorationGraph, plan: Plan, max_passes: int = 50) -> Plan:
    """Improve a covering plan by local search; never returns a worse plan.

    Moves, each applied when it lowers the cost and keeps every pair measured: drop a
    configuration; replace one (or two consecutive ones) by a single configuration;
    move one configuration elsewhere in the order (or-opt); reverse a segment (2-opt).
    The start stays first; with ``return_to_start`` the way home is part of the cost.
    Deterministic: the first improving move in index order is taken.
    """
    t0 = time.perf_counter()
    cand, cov_c = _candidates(g, plan, "polish")
    C = g.cost_matrix()
    cov = g.cover
    full = g.full
    back = g.instance.return_to_start
    seq = list(plan.sequence)

    def cost(s: list[int]) -> float:
        return plan_cost(g, s)

    def nxt(s: list[int], j: int) -> int | None:
        return s[j] if j < len(s) else (g.start if back else None)

    moves = 0
    for _ in range(max_passes):
        improved = False
        cur = cost(seq)
        pre, suf = _prefix_suffix(cov, seq)
        # drop / replace a run of one or two configurations by at most one configuration
        for span in (1, 2):
            for i in range(1, len(seq) - span + 1):
                rest = pre[i] | suf[i + span]
                a, b = seq[i - 1], nxt(seq, i + span)
                old = sum(C[seq[j], seq[j + 1]] for j in range(i - 1, i + span - 1))
                old += C[seq[i + span - 1], b] if b is not None else 0.0
                if rest == full:  # dropping the run keeps every pair measured
                    new = C[a, b] if b is not None else 0.0
                    if new < old - 1e-9:
                        seq = seq[:i] + seq[i + span :]
                        improved = True
                        break
                need = full & ~rest
                ok = np.array([(int(m) & need) == need for m in cov_c])
                if not ok.any():
                    continue
                ds = cand[ok]
                new_c = C[a, ds] + (C[ds, b] if b is not None else 0.0)
                j = int(np.argmin(new_c))
                if new_c[j] < old - 1e-9:
                    seq = seq[:i] + [int(ds[j])] + seq[i + span :]
                    improved = True
                    break
            if improved:
                break
        if not improved:  # or-opt: move one configuration elsewhere; 2-opt: reverse a segment
            for s3 in _reorderings(seq):
                if cost(s3) < cur - 1e-9:
                    seq, improved = s3, True
                    break
        if not improved:
            break
        moves += 1
    return _improved(
        g, plan, seq, t0, "polish", {"polish_moves": moves, "polished_from": plan.cost}
    )


def _candidates(g: ExplorationGraph, plan: Plan, step: str) -> tuple[np.ndarray, np.ndarray]:
    """The configurations a local search ``step`` may use
    (:func:`shapeverify.planners.tours.reduce_configs`)
    and their covered-pair masks (int64, or Python integers beyond 62 pairs), after checking
    that ``plan`` measures every pair."""
    if not covers_all(g, plan.sequence):
        raise PlannerError(f"{step}: the plan does not measure every pair")
    cand = np.array(_reduce(g), dtype=np.int64)
    masks = [g.cover[c] for c in cand]
    return cand, np.array(masks, dtype=np.int64 if g.full < 2**63 else object)


def _prefix_suffix(cov: list[int], seq: list[int]) -> tuple[list[int], list[int]]:
    """The pairs measured by ``seq[:i]`` (``pre[i]``) and by ``seq[i:]`` (``suf[i]``)."""
    pre, suf = [0] * (len(seq) + 1), [0] * (len(seq) + 1)
    for i, c in enumerate(seq):
        pre[i + 1] = pre[i] | cov[c]
    for i in range(len(seq) - 1, -1, -1):
        suf[i] = suf[i + 1] | cov[seq[i]]
    return pre, suf


def _improved(
    g: ExplorationGraph, plan: Plan, seq: list[int], t0: float, step: str, info: dict
) -> Plan:
    """``seq`` as the plan a local search ``step`` made of ``plan``: checked to cover every
    pair, and ``plan`` itself if ``seq`` were not cheaper (never: every step lowers it)."""
    if not covers_all(g, seq):  # pragma: no cover - every step keeps the cover
        raise PlannerError(f"internal error: {step} lost a pair")
    out_cost = plan_cost(g, seq)
    if out_cost > plan.cost + 1e-9:  # pragma: no cover - every step lowers the cost
        return plan
    return Plan(
        f"{plan.method}+{step}",
        seq,
        out_cost,
        "heuristic",
        None,
        plan.seconds + time.perf_counter() - t0,
        {**plan.details, **info},
    )


#: work allowed per window of :func:`window_polish`: K² · 2^b for K candidate
#: configurations and b pairs to re-cover (a count of operations, so the same on every
#: machine)
WINDOW_WORK = 4_000_000


def _window_path(
    C: np.ndarray, cand: np.ndarray, cand_cov: np.ndarray, need: int, a: int, b: int | None
) -> tuple[float, list[int]] | None:
    """The cheapest run of configurations from ``a`` to ``b`` (to anywhere when ``b`` is
    None) that measures every pair of ``need``: a dynamic program over (pairs of ``need``
    measured, configuration), masks in increasing order (a useful move only adds pairs,
    costs being metric).  None when it is over :data:`WINDOW_WORK`."""
    bits = [t for t in range(need.bit_length()) if need >> t & 1]
    if not bits:
        return (float(C[a, b]) if b is not None else 0.0), []
    cm = np.zeros(len(cand), dtype=np.int64)
    for j, t in enumerate(bits):
        cm |= ((cand_cov >> t) & 1).astype(np.int64) << j
    use = cm != 0
    K, km = cand[use], cm[use]
    nk, M = len(K), 1 << len(bits)
    if nk * nk * M > WINDOW_WORK:
        return None
    CK = C[np.ix_(K, K)]
    dist = np.full((M, nk), np.inf)
    par_c = np.full((M, nk), -1, dtype=np.int64)
    par_m = np.full((M, nk), -1, dtype=np.int64)
    idx = np.arange(nk)
    first = C[a, K]
    np.minimum.at(dist, (km, idx), first)
    for m in range(1, M - 1):
        row = dist[m]
        if not np.isfinite(row).any():
            continue
        tot = row[:, None] + CK  # from c (rows) to d (columns)
        arg = tot.argmin(axis=0)
        val = tot[arg, idx]
        nm = m | km
        better = (nm != m) & (val < dist[nm, idx] - 1e-12)
        d = idx[better]
        dist[nm[d], d] = val[d]
        par_c[nm[d], d] = arg[d]
        par_m[nm[d], d] = m
    end = dist[M - 1] + (C[K, b] if b is not None else 0.0)
    j = int(np.argmin(end))
    if not np.isfinite(end[j]):
        return None
    run, m, c = [], M - 1, j
    while c >= 0:  # a first move has no parent (par_c = par_m = −1)
        run.append(int(K[c]))
        m, c = int(par_m[m, c]), int(par_c[m, c])
    return float(end[j]), run[::-1]


def window_polish(g: ExplorationGraph, plan: Plan, widths: tuple[int, ...] = (2, 3, 4, 5)) -> Plan:
    """Re-plan windows of a covering plan exactly; never returns a worse plan.

    For a window of ``w`` consecutive configurations (``w`` in ``widths``), the pairs
    that only the window measures are re-covered by the cheapest run of configurations
    between the window's neighbours (:func:`_window_path`, exact within its work budget
    :data:`WINDOW_WORK`), which may be longer or shorter than ``w``.  This is the exact
    "destroy and repair" neighbourhood of large neighbourhood search (Shaw, CP 1998) with
    the repair solved by dynamic programming; first improvement in index order, so the
    result is deterministic.  On the benchmark's urban roadmaps it lowered the portfolio's
    polished plan from 564.5 to 537.2 at |L1| = 24 (optimum 481.2) and from 974.1 to 949.1
    at |L1| = 40; contiguous windows do not reach plans that reorder the whole route.
    """
    t0 = time.perf_counter()
    cand, cand_cov = _candidates(g, plan, "window_polish")
    C = g.cost_matrix()
    cov = g.cover
    full = g.full
    back = g.instance.return_to_start
    seq = list(plan.sequence)
    moves = 0
    for _ in range(200):
        improved = False
        L = len(seq)
        pre, suf = _prefix_suffix(cov, seq)
        for w in widths:
            for i in range(1, L - w + 1):
                a = seq[i - 1]
                b = seq[i + w] if i + w < L else (g.start if back else None)
                need = full & ~(pre[i] | suf[i + w])
                run = seq[i : i + w]
                old = sum(float(C[x, y]) for x, y in zip([a, *run[:-1]], run, strict=True))
                old += float(C[run[-1], b]) if b is not None else 0.0
                found = _window_path(C, cand, cand_cov, need, a, b)
                if found is not None and found[0] < old - 1e-9:
                    seq = seq[:i] + found[1] + seq[i + w :]
                    improved = True
                    break
            if improved:
                break
        if not improved:
            break
        moves += 1
    return _improved(
        g, plan, seq, t0, "windows", {"window_moves": moves, "windows_from": plan.cost}
    )
