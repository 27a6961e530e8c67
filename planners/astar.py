"""The exact A* over (covered pairs, configuration), with a bounded memory.

A state is the set of L1 pairs measured so far (a bit mask) and the configuration of
G_k the team stands in; a move goes to a configuration that measures a new pair and
costs the assignment cost of the move.  h(c, mask) is :class:`shapeverify.planners.bounds.PairBound`
(the largest of the one-, two- and three-pair bounds over the unmeasured pairs), which
is admissible because costs are metric, so the first complete state taken from the
queue is optimal.

**Dominance.**  At one configuration, a state that measured a strict superset of another's
pairs for no more cost dominates it (:class:`ParetoFronts`); a dominated state taken from
the queue is not expanded.  On random urban roadmaps (k = 3) 84–92 % of the stored states
are dominated; the check cuts the A*'s time 3–10× at |L1| = 20 (same optima, tested).

**Memory.**  A stored state costs about :data:`BYTES_PER_STATE` bytes (its cost and
parent entries and its queue entry; re-measured by ``benchmarks/bench_planners.py``), so
``memory_mb`` is turned into a number of stored states — a deterministic cap, the same
on every machine.  When the store reaches it, the frontier is *truncated*: the open
states of largest f are forgotten until half the cap is free, and the least f among them
becomes the **floor** F.  Every plan through a forgotten state costs at least its f ≥ F,
so from then on:

* no state with f ≥ F is stored (it cannot lead to a plan cheaper than F);
* a complete state taken from the queue costs less than F and at most every open f: it
  is still proven optimal;
* a complete plan found at or above F is kept as the incumbent (never lost) but not
  proven; when the queue runs dry the result is the incumbent with bound min(F, its
  cost), proven optimal only when its cost is at most F.

Expanded (closed) states are never forgotten, because later states point to them.  The
dominance fronts are rebuilt from the stored states after each truncation, so they stay
within the cap as well.
When they alone fill the cap, the search stops with status ``memory_limit``.

**Speed.**  From :data:`COMPILED_MIN_CONFIGS` configurations on, the whole loop runs
compiled by numba over flat arrays (:mod:`shapeverify.planners.astar_loop`): the same search, state
for state (tested), with each child first bounded by its parent's leading bound entries
read at its own configuration.  Urban |L1| = 30 (seed 30) is proven by the portfolio in
45.8 s (42.8 s of A*, 829,115 expansions), where the Python loop with a compiled expansion
took 231 s
(``benchmarks/bench_planners.py``).

**Stops** each name their cause, with the least f still open (and F) as a proven lower
bound: ``node_limit`` (``max_states`` states generated; deterministic), ``memory_limit``
(deterministic) and ``time_limit`` (wall clock: depends on the machine).  This is the
frontier truncation of SMA* (Russell, "Efficient memory-bounded search methods", ECAI
1992) with the backed-up values replaced by one floor, which is all a bound needs.
"""

from __future__ import annotations

import heapq
import time

import numpy as np

from . import astar_loop
from .bounds import PairBound, pair_bounds
from .errors import PlannerError
from .exploration import ExplorationGraph
from .plan import Plan, covers_all
from .tours import reduce_configs

#: measured resident bytes per stored state on CPython 3.11–3.13 (the cost and parent
#: dict entries, the queue's tuple and the dominance front entry; 355 B + 16 B measured
#: on urban n = 24, 10⁶ states)
BYTES_PER_STATE = 380
#: wall-clock seconds a frontier truncation takes per open state, conservatively (10 s
#: for 11·10⁶ open states measured on urban n = 40): a truncation that would overrun
#: ``time_limit`` is not started, the search stops with ``time_limit`` instead
TRUNCATE_SECONDS_PER_ENTRY = 1.5e-6
#: the default memory for the A*'s store, in MiB (the issue's 4 GB envelope)
DEFAULT_MEMORY_MB = 4096.0
#: the default work budget, in states generated: far enough that the time limit or the
#: memory cap (with frontier truncation) decides first on this machine
DEFAULT_MAX_STATES = 50_000_000


#: the compiled loop is used from this many kept configurations on; below, the Python
#: loop is about as fast and numba's one-time compilation (about 3.4 s, then read from
#: its cache) is not paid (urban |L1| = 20, 322 configurations: the A* takes 0.6 s)
COMPILED_MIN_CONFIGS = 600
#: queue pops of the compiled loop between two looks at the clock (about 0.1 s)
COMPILED_POPS = 2000


class ParetoFronts:
    """Per configuration, the (covered pairs, cost) of the stored states.

    (m, c) with cost g is *dominated* by (m', c) with cost g' when m' ⊋ m and g' ≤ g:
    every continuation of the first is a continuation of the second that measures at
    least as much for no more, so the second's best plan is no worse, and the first is
    neither stored nor expanded (checked when it is generated, and again when it is
    taken from the queue, against states stored since).  Sound under frontier truncation
    too: a plan through a dominated state costs at least its dominator's f, which is
    either still open or counted in the floor.  Each configuration's front is a pair of
    growing numpy arrays (amortised O(1) insertion, one vectorised test per check).
    """

    def __init__(self) -> None:
        self.masks: dict[int, np.ndarray] = {}
        self.costs: dict[int, np.ndarray] = {}
        self.used: dict[int, int] = {}

    def dominated(self, c: int, mask: int, cost: float) -> bool:
        n = self.used.get(c, 0)
        if not n:
            return False
        M, G = self.masks[c][:n], self.costs[c][:n]
        return bool((((M & mask) == mask) & (M != mask) & (G <= cost + 1e-12)).any())

    def add(self, c: int, mask: int, cost: float) -> None:
        n = self.used.get(c, 0)
        if n == 0 and c not in self.masks:
            self.masks[c] = np.empty(8, dtype=np.int64)
            self.costs[c] = np.empty(8)
        elif n == len(self.masks[c]):
            self.masks[c] = np.concatenate([self.masks[c], np.empty(n, dtype=np.int64)])
            self.costs[c] = np.concatenate([self.costs[c], np.empty(n)])
        self.masks[c][n] = mask
        self.costs[c][n] = cost
        self.used[c] = n + 1

    def size(self) -> int:
        return sum(self.used.values())

    def rebuild(self, best: dict[int, float], nc: int) -> None:
        """Keep only the stored states (after a truncation), so the fronts' memory stays
        within the cap too; dropping entries only prunes less, which is always sound."""
        keys = np.fromiter(best.keys(), dtype=np.int64, count=len(best))
        costs = np.fromiter(best.values(), dtype=float, count=len(best))
        cs, masks = keys % nc, keys // nc
        order = np.argsort(cs, kind="stable")
        cs, masks, costs = cs[order], masks[order], costs[order]
        cuts = np.flatnonzero(np.diff(cs)) + 1
        self.masks, self.costs, self.used = {}, {}, {}
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, len(cs)], strict=True):
            if b > a:
                c = int(cs[a])
                self.masks[c], self.costs[c] = masks[a:b].copy(), costs[a:b].copy()
                self.used[c] = int(b - a)


def state_cap(memory_mb: float) -> int:
    """The number of stored states ``memory_mb`` MiB allows (at least 1,000)."""
    if not memory_mb > 0:
        raise PlannerError(f"memory_mb must be a positive number of MiB, got {memory_mb}")
    return max(1000, int(memory_mb * 2**20 / BYTES_PER_STATE))


def solve_dp(
    g: ExplorationGraph,
    time_limit: float = 60.0,
    max_states: int = DEFAULT_MAX_STATES,
    incumbent: Plan | None = None,
    pair_bound: bool = True,
    weight: float = 1.0,
    triple: bool | None = None,
    memory_mb: float = DEFAULT_MEMORY_MB,
    dominance: bool = True,
    compiled: bool = True,
) -> Plan:
    """Exact A* over (covered pairs, configuration) with an admissible bound.

    Parameters
    ----------
    g : ExplorationGraph
        The instance's configuration graph G_k (Sec. 3.1, Algorithms 1–3).
    time_limit : float
        Wall-clock guard in seconds (stop ``time_limit``; depends on the machine).
    max_states : int
        Work budget: states generated (stop ``node_limit``; deterministic).
    incumbent : Plan, optional
        A plan (a heuristic): prunes every state whose f exceeds its cost; if nothing
        cheaper exists it is returned as proven optimal.
    pair_bound, triple : bool
        Use the two-pair bound (default) and the three-pair bound (by default when its
        table has at most 3·10⁷ entries), :mod:`shapeverify.planners.bounds`.
    weight : float
        > 1 runs weighted A* (f = g + w·h): a plan within a factor w of the optimum,
        reported as a heuristic, without a bound.
    memory_mb : float
        The store's memory in MiB, turned into a state cap by :data:`BYTES_PER_STATE`
        (frontier truncation, see the module docstring; stop ``memory_limit``).
    dominance : bool
        Prune states dominated at the same configuration (:class:`ParetoFronts`).
    compiled : bool
        Run the loop compiled (:mod:`shapeverify.planners.astar_loop`) when numba is installed and
        G_k keeps at least :data:`COMPILED_MIN_CONFIGS` configurations: the same states,
        bounds, pruning, truncations and counts as the Python loop (tested), so the same
        search.

    Returns
    -------
    Plan
        ``optimal`` with its cost as bound, or the best plan known with a proven lower
        bound and the stop's cause in ``details["stop"]``.
    """
    t0 = time.perf_counter()
    C = g.cost_matrix()
    P = len(g.pairs)
    if P > 62:
        raise PlannerError(
            f"the A* keeps covered pairs in a 64-bit mask: {P} pairs is too many (at most 62);"
            " use method 'milp'"
        )
    if max_states < 1:
        raise PlannerError(f"max_states must be at least 1, got {max_states}")
    cap = state_cap(memory_mb)
    keep = np.array(reduce_configs(g), dtype=np.int64)
    cov_keep = np.array(g.cover, dtype=np.int64)[keep]
    back = g.instance.return_to_start
    _, R2 = pair_bounds(g)
    full = g.full
    exact = weight == 1.0
    inc_seq: list[int] | None = None
    ub = np.inf
    if incumbent is not None and covers_all(g, incumbent.sequence):
        inc_seq, ub = list(incumbent.sequence), float(incumbent.cost)
    inc_from = "incumbent"

    def slack() -> float:
        return 1e-9 * max(1.0, ub if np.isfinite(ub) else 1.0)

    if triple is None:
        triple = len(g.configs) * P * (P - 1) * (P - 2) // 6 <= 30_000_000
    hvec = PairBound(g, R2, pair_bound, triple)
    fast = compiled and astar_loop.AVAILABLE and len(keep) >= COMPILED_MIN_CONFIGS

    NC = len(g.configs)  # states are keyed by the integer mask·NC + configuration
    DONE = 1 << P  # flag bit of a return-to-start plan's terminal state
    start = (int(g.cover[g.start]), int(g.start))
    skey = start[0] * NC + start[1]
    best: dict[int, float] = {skey: 0.0}
    parent: dict[int, int | None] = {skey: None}
    closed: set[int] = set()
    h0 = float(hvec(np.array([g.start]), np.array([start[0]], dtype=np.int64))[0])
    heap: list[tuple[float, float, int, int]] = [(h0, 0.0, start[0], start[1])]
    expanded = generated = pruned = truncations = forgotten = dominated = 0
    fronts = ParetoFronts()
    store: astar_loop.Store | None = None  # the compiled loop's arrays
    floor = np.inf  # least f of a forgotten state: every plan through one costs ≥ floor

    def path(key: int) -> list[int]:
        seq: list[int] = []
        node: int | None = key
        while node is not None:
            seq.append(node % NC)
            node = parent[node]
        return seq[::-1]

    def details(**kw: object) -> dict[str, object]:
        d: dict[str, object] = {
            "expanded": expanded,
            "generated": generated,
            "states": len(best) if store is None else int(store.ints[astar_loop.N_LIVE]),
            "state_cap": cap,
            "pruned_by_incumbent": pruned,
            "dominated": dominated,
            "front_entries": fronts.size() if store is None else int(store.ints[astar_loop.FRONT]),
        }
        if truncations:
            d.update(truncations=truncations, forgotten=forgotten, floor=floor)
        return {**d, **kw}

    def result(status: str, bound: float | None, **kw: object) -> Plan:
        seq, cost = (inc_seq, ub) if inc_seq is not None else ([int(g.start)], np.inf)
        method = "dp" if exact else f"dp-w{weight:g}"
        if not exact:
            status = "heuristic" if status == "optimal" else status
            bound = None
        elif status != "optimal" and inc_seq is not None and inc_from == "A*":
            kw.setdefault("note", "best complete plan the A* reached; not proven")
        return Plan(
            method, list(seq), float(cost), status, bound, time.perf_counter() - t0, details(**kw)
        )

    def truncate() -> bool:
        """Forget the open states of largest f until half the cap is free; False when
        the closed states alone fill it."""
        nonlocal heap, floor, truncations, forgotten
        target = cap // 2
        heap.sort()
        kept = len(heap)
        while kept and len(best) > target:
            f, cst, mask, c = heap[kept - 1]
            if mask & DONE:  # a complete plan: kept (it is cheap to hold and decides)
                break
            kept -= 1
            key = mask * NC + c
            if best.get(key) == cst:  # the state's live entry, not a superseded one
                floor = min(floor, f)
                forgotten += 1
                if key not in closed:
                    del best[key]
                    del parent[key]
        heap = heap[:kept]
        heapq.heapify(heap)
        if dominance:
            fronts.rebuild(best, NC)
        truncations += 1
        return len(best) <= int(0.9 * cap)

    budget_stop = f"state budget ({max_states} states; deterministic)"
    clock_stop = f"wall-clock limit ({time_limit:g} s; depends on the machine)"
    short_stop = f"{clock_stop}: too little time left to truncate the frontier"
    memory_stop = f"memory ({memory_mb:g} MiB ≈ {cap} states; the expanded states fill it)"
    if fast:  # the same loop over flat arrays, compiled (planners.astar_loop)
        L = astar_loop
        store = L.Store(NC, P)
        store.add_start(start[0], start[1], h0)
        store.flts[L.UB] = ub
        # the scan reads half the bytes with 32-bit masks (up to 31 pairs; the same bits)
        sorted_m = hvec.sorted_m.astype(np.int32) if P <= 31 else hvec.sorted_m
        static = (
            C, keep, cov_keep, sorted_m, hvec.sorted_v, hvec.order, hvec.flat_t, hvec.pm,
            hvec.home, full, DONE, back,
            int(g.start), cap, max_states, dominance, float(weight), COMPILED_POPS,
        )  # fmt: skip

        def sync() -> float:
            """Read the compiled loop's counters and incumbent; the least f still open."""
            nonlocal expanded, generated, pruned, dominated, truncations, forgotten
            nonlocal floor, inc_seq, ub, inc_from
            ints = store.ints
            expanded, generated = int(ints[L.EXPANDED]), int(ints[L.GENERATED])
            pruned, dominated = int(ints[L.PRUNED]), int(ints[L.DOMINATED])
            truncations, forgotten = int(ints[L.TRUNCATIONS]), int(ints[L.FORGOTTEN])
            floor = float(store.flts[L.FLOOR])
            if ints[L.INC_ASTAR]:
                inc_seq, ub, inc_from = store.incumbent(), float(store.flts[L.UB]), "A*"
            return min(store.heap_top(), floor, ub)

        while True:
            code = L.run(*store.arrays(), store.inc_path, *static)
            lb = sync()
            if code == L.GROW:
                store.grow(len(keep))
            elif code == L.NODE_LIMIT:
                return result("node_limit", lb, stop=budget_stop)
            elif code == L.OPTIMAL:
                return result("optimal", ub)
            elif code == L.EMPTY:
                break
            elif time.perf_counter() - t0 > time_limit:
                return result("time_limit", lb, stop=clock_stop)
            elif code == L.CAP:
                left = time_limit - (time.perf_counter() - t0)
                if left < TRUNCATE_SECONDS_PER_ENTRY * int(store.ints[L.HEAP_N]):
                    return result("time_limit", lb, stop=short_stop)
                fits = L.truncate(*store.arrays(), cap, DONE, dominance)
                lb = sync()
                if not fits:
                    return result("memory_limit", lb, stop=memory_stop)
    while heap and not fast:
        if generated >= max_states:
            return result("node_limit", min(heap[0][0], floor, ub), stop=budget_stop)
        if time.perf_counter() - t0 > time_limit:
            return result("time_limit", min(heap[0][0], floor, ub), stop=clock_stop)
        if len(best) > cap:
            left = time_limit - (time.perf_counter() - t0)
            if left < TRUNCATE_SECONDS_PER_ENTRY * len(heap):  # it would overrun the limit
                return result("time_limit", min(heap[0][0], floor, ub), stop=short_stop)
            if not truncate():
                lb = min(heap[0][0] if heap else np.inf, floor, ub)
                return result("memory_limit", lb, stop=memory_stop)
        if not heap:
            break
        _, cst, mask, c = heapq.heappop(heap)
        if mask & DONE:  # terminal state of a return-to-start plan
            if cst < ub - slack():
                inc_seq, ub, inc_from = path((mask & ~DONE) * NC + c), cst, "A*"
            return result("optimal", ub)
        key = mask * NC + c
        if cst > best.get(key, np.inf) + 1e-12:
            continue
        if dominance and fronts.dominated(c, mask, cst):  # a better state came later
            dominated += 1
            continue
        if mask == full:
            if back:
                total = cst + float(C[c, g.start])
                if total < floor and total < ub + slack():
                    heapq.heappush(heap, (total, total, mask | DONE, c))
                elif total < ub - slack():  # complete, but not below the floor: keep it
                    inc_seq, ub, inc_from = path(key), total, "A*"
                continue
            if cst < ub - slack():
                inc_seq, ub, inc_from = path(key), cst, "A*"
            if cst < floor:  # nothing open or forgotten is cheaper
                return result("optimal", ub)
            continue
        expanded += 1
        closed.add(key)
        new = cov_keep | mask
        sel = np.nonzero(new != mask)[0]
        ds, nm = keep[sel], new[sel]
        nc = cst + C[c, ds]
        hs = hvec(ds, nm)
        lo = nc + hs  # admissible: every plan through the child costs at least this
        fs = nc + weight * hs if not exact else lo
        live = (lo <= ub + slack()) & (lo < floor)
        pruned += int(len(fs) - live.sum())
        for d, m_, cc, ff in zip(
            ds[live].tolist(), nm[live].tolist(), nc[live].tolist(), fs[live].tolist(), strict=True
        ):
            k2 = m_ * NC + d
            if cc < best.get(k2, np.inf) - 1e-12:
                if dominance:
                    fronts.add(d, m_, cc)
                best[k2] = cc
                parent[k2] = key
                generated += 1
                heapq.heappush(heap, (ff, cc, m_, d))
    # the queue ran dry: every plan cheaper than the incumbent went through a pruned
    # or forgotten state, so min(floor, ub) is a proven bound
    if inc_seq is None:
        if np.isfinite(floor):
            return result(
                "memory_limit",
                floor,
                stop=f"memory ({memory_mb:g} MiB ≈ {cap} states): the frontier was truncated",
            )
        raise PlannerError("the dynamic program found no plan (is some pair uncoverable?)")
    if ub <= floor + slack():
        note = (
            "A* exhausted: no plan is cheaper than the incumbent"
            if inc_from == "incumbent"
            else "A* exhausted below the truncation floor"
        )
        return result("optimal", ub, note=note)
    return result(
        "memory_limit",
        min(floor, ub),
        stop=f"memory ({memory_mb:g} MiB ≈ {cap} states): the frontier was truncated",
    )
