"""The A*'s whole search loop compiled by numba: the same search as the Python loop of
:func:`shapeverify.planners.astar.solve_dp`, state for state.

The Python loop keeps its store in dicts (cost and parent per state), a ``heapq`` list
and per-configuration numpy fronts; at urban |L1| = 30 two thirds of its time went to
the interpreter's work per child (dict lookups, tuples, heap pushes), not to the
compiled expansion.  Here the same data live in flat arrays:

* **states** — mask, configuration, cost, parent (an index) and flags (closed,
  forgotten), found by an open-addressing hash table on (mask, configuration);
* **the queue** — a binary heap over (f, g, mask, configuration), compared
  lexicographically as Python compares the tuples, so it pops the same entries in the
  same order (no two live entries are equal);
* **the dominance fronts** — each configuration's (mask, cost) entries in a chain of
  fixed-size blocks of one pool.

:func:`run` performs the Python loop's steps exactly (the same float operations in the
same order, the same tolerances) for at most ``budget`` queue pops and returns a code;
the driver (:func:`shapeverify.planners.astar.solve_dp`) checks the clock, grows the arrays
(:class:`Store`), truncates the frontier (:func:`truncate`, the module docstring of
:mod:`shapeverify.planners.astar`) and reads the result.  The state cap is the Python store's
(``BYTES_PER_STATE``), so both loops truncate at the same states; these arrays hold
about half of those bytes (174 B per stored state, growth slack included, on urban
|L1| = 30), so ``memory_mb`` is respected with room to spare.  Tested against the
Python loop: plans, bounds and every counter equal, with and without return to the
start, an incumbent, a weight and truncations.

numba compiles these functions once (about 3.4 s) and keeps the machine code in its
cache beside this file (``__pycache__``, as Python keeps bytecode); it reuses it only
for the same source file (modification time and size), numba version and CPU, and
recompiles otherwise.
"""

from __future__ import annotations

import numpy as np

try:
    import numba

    _jit = numba.njit(nogil=True, cache=True)
    AVAILABLE = True
except ImportError:  # pragma: no cover - numba is a dependency; a trimmed install
    AVAILABLE = False

    def _jit(f):  # type: ignore[no-untyped-def]
        return f


#: codes :func:`run` returns with
BUDGET, EMPTY, NODE_LIMIT, CAP, GROW, OPTIMAL = range(6)
#: entries of an expanded state's bound read at each child before its own scan
PRECHECK = 8
#: front entries per block of the pool
BLOCK = 64
#: slots of ``ints``: stored ids, live states, queue length, blocks used, counters, and
#: the incumbent's length and origin (1: found by the A*)
(
    N_IDS, N_LIVE, HEAP_N, N_BLOCKS, EXPANDED, GENERATED, PRUNED, DOMINATED, FRONT,
    TRUNCATIONS, FORGOTTEN, INC_LEN, INC_ASTAR,
) = range(13)  # fmt: skip
#: slots of ``flts``
UB, FLOOR = 0, 1
CLOSED, GONE = 1, 2  # state flags


@_jit
def _slot(mask, c, size_mask):  # type: ignore[no-untyped-def]
    x = np.uint64(mask) * np.uint64(0x9E3779B97F4A7C15)
    x ^= np.uint64(c) * np.uint64(0xC2B2AE3D27D4EB4F)
    x ^= x >> np.uint64(29)
    return np.int64(x & np.uint64(size_mask))


@_jit
def _find(table, s_mask, s_c, mask, c):  # type: ignore[no-untyped-def]
    """The state's id and its slot, or (-1, the empty slot where it would go)."""
    size_mask = len(table) - 1
    i = _slot(mask, c, size_mask)
    while True:
        sid = table[i]
        if sid < 0:
            return -1, i
        if s_mask[sid] == mask and s_c[sid] == c:
            return sid, i
        i = (i + 1) & size_mask


@_jit
def rehash(table, s_mask, s_c, s_flag, n_ids):  # type: ignore[no-untyped-def]
    """Fill ``table`` (all -1) with the ids of the states not forgotten."""
    for sid in range(n_ids):
        if not s_flag[sid] & GONE:
            _, i = _find(table, s_mask, s_c, s_mask[sid], s_c[sid])
            table[i] = sid


@_jit
def _less(hf, hg, hm, hc, i, j):  # type: ignore[no-untyped-def]
    if hf[i] != hf[j]:
        return hf[i] < hf[j]
    if hg[i] != hg[j]:
        return hg[i] < hg[j]
    if hm[i] != hm[j]:
        return hm[i] < hm[j]
    return hc[i] < hc[j]


@_jit
def _swap(hf, hg, hm, hc, i, j):  # type: ignore[no-untyped-def]
    hf[i], hf[j] = hf[j], hf[i]
    hg[i], hg[j] = hg[j], hg[i]
    hm[i], hm[j] = hm[j], hm[i]
    hc[i], hc[j] = hc[j], hc[i]


@_jit
def _push(hf, hg, hm, hc, n, f, g, m, c):  # type: ignore[no-untyped-def]
    hf[n], hg[n], hm[n], hc[n] = f, g, m, c
    i = n
    while i > 0:
        up = (i - 1) >> 1
        if not _less(hf, hg, hm, hc, i, up):
            break
        _swap(hf, hg, hm, hc, i, up)
        i = up
    return n + 1


@_jit
def _pop(hf, hg, hm, hc, n):  # type: ignore[no-untyped-def]
    """Move the least entry to slot n - 1 and restore the heap on the first n - 1."""
    n -= 1
    _swap(hf, hg, hm, hc, 0, n)
    i = 0
    while True:
        a = 2 * i + 1
        if a >= n:
            break
        b = a + 1
        m = b if b < n and _less(hf, hg, hm, hc, b, a) else a
        if not _less(hf, hg, hm, hc, m, i):
            break
        _swap(hf, hg, hm, hc, i, m)
        i = m
    return n


@_jit
def _front_add(pool_m, pool_g, blk, blk_min, head, tail, fill, ints, c, mask, cost):  # type: ignore[no-untyped-def]
    """Append (mask, cost) to configuration c's front; each block keeps the union of
    its masks and its least cost, which :func:`_dominated` uses to skip it."""
    b = tail[c]
    if b < 0 or fill[c] == BLOCK:
        nb = ints[N_BLOCKS]
        ints[N_BLOCKS] = nb + 1
        blk[nb, 0], blk[nb, 1], blk_min[nb] = -1, 0, np.inf
        if b < 0:
            head[c] = nb
        else:
            blk[b, 0] = nb
        tail[c] = nb
        fill[c] = 0
        b = nb
    at = b * BLOCK + fill[c]
    pool_m[at] = mask
    pool_g[at] = cost
    blk[b, 1] |= mask
    blk_min[b] = min(blk_min[b], cost)
    fill[c] += 1
    ints[FRONT] += 1


@_jit
def _dominated(pool_m, pool_g, blk, blk_min, head, tail, fill, c, mask, cost):  # type: ignore[no-untyped-def]
    """planners.astar.ParetoFronts.dominated, over the configuration's blocks; a block
    whose masks together miss a pair of ``mask``, or whose least cost is too high, holds
    no dominating entry and is skipped."""
    b = head[c]
    lim = cost + 1e-12
    while b >= 0:
        if (blk[b, 1] & mask) == mask and blk_min[b] <= lim:
            n = fill[c] if b == tail[c] else BLOCK
            base = b * BLOCK
            for e in range(base, base + n):
                M = pool_m[e]
                if (M & mask) == mask and M != mask and pool_g[e] <= lim:
                    return True
        b = blk[b, 0]
    return False


@_jit
def _record(s_c, s_par, sid, inc_path, ints):  # type: ignore[no-untyped-def]
    """Copy the configurations from the start to state ``sid`` into ``inc_path``."""
    n = 0
    node = sid
    while node >= 0:
        inc_path[n] = s_c[node]
        n += 1
        node = s_par[node]
    inc_path[:n] = inc_path[:n][::-1].copy()
    ints[INC_LEN] = n
    ints[INC_ASTAR] = 1


@_jit
def _slack(ub):  # type: ignore[no-untyped-def]
    """The incumbent's tolerance, as ``slack()`` in :func:`shapeverify.planners.astar.solve_dp`."""
    return 1e-9 * max(1.0, ub if np.isfinite(ub) else 1.0)


@_jit
def run(  # type: ignore[no-untyped-def]
    s_mask, s_c, s_cost, s_par, s_flag, table,
    hf, hg, hm, hc,
    pool_m, pool_g, blk, blk_min, head, tail, fill,
    ints, flts, inc_path,
    C, keep, cov_keep, sorted_m, sorted_v, order, flat_t, pm, home,
    full, done, back, start, cap, max_states, dominance, weight, budget,
):  # fmt: skip
    """The Python loop of :func:`shapeverify.planners.astar.solve_dp` for at most ``budget`` pops.

    Returns :data:`GROW` (an array may overflow in the next expansion: grow it and call
    again), :data:`NODE_LIMIT`, :data:`BUDGET` (check the clock and call again),
    :data:`CAP` (the store is over the cap: truncate), :data:`OPTIMAL` or :data:`EMPTY`.

    One step the Python loop does not take: each child is first bounded by the first
    :data:`PRECHECK` entries of its parent's bound that it still has to measure, read at
    its own configuration (``flat_t``).  Each is at most its h, so a child this prunes is
    one the full scan prunes too: the same decisions and counts.
    """
    nk = len(keep)
    T = sorted_m.shape[1]
    tops = np.empty(PRECHECK, np.int64)
    pops = 0
    while True:
        if ints[HEAP_N] == 0:
            return EMPTY
        if (
            ints[N_IDS] + nk + 1 > len(s_mask)
            or ints[HEAP_N] + nk + 1 > len(hf)
            or 2 * (ints[N_IDS] + nk + 1) > len(table)
            or ints[N_BLOCKS] + nk + 1 > len(blk)
        ):
            return GROW
        if ints[GENERATED] >= max_states:
            return NODE_LIMIT
        if pops >= budget:
            return BUDGET
        if ints[N_LIVE] > cap:
            return CAP
        pops += 1
        n = _pop(hf, hg, hm, hc, ints[HEAP_N])
        ints[HEAP_N] = n
        cst, mask, c = hg[n], hm[n], hc[n]
        ub = flts[UB]
        floor = flts[FLOOR]
        if mask & done:  # terminal state of a return-to-start plan
            if cst < ub - _slack(ub):
                sid, _ = _find(table, s_mask, s_c, mask & ~done, c)
                _record(s_c, s_par, sid, inc_path, ints)
                flts[UB] = cst
            return OPTIMAL
        sid, _ = _find(table, s_mask, s_c, mask, c)
        if sid < 0:  # not stored (cannot happen: a forgotten state's entries go with it)
            continue
        if cst > s_cost[sid] + 1e-12:
            continue
        if dominance and _dominated(pool_m, pool_g, blk, blk_min, head, tail, fill, c, mask, cst):
            ints[DOMINATED] += 1
            continue
        if mask == full:
            if back:
                total = cst + C[c, start]
                if total < floor and total < ub + _slack(ub):
                    ints[HEAP_N] = _push(hf, hg, hm, hc, n, total, total, mask | done, c)
                elif total < ub - _slack(ub):  # complete, but not below the floor
                    _record(s_c, s_par, sid, inc_path, ints)
                    flts[UB] = total
                continue
            if cst < ub - _slack(ub):
                _record(s_c, s_par, sid, inc_path, ints)
                flts[UB] = cst
            if cst < floor:
                return OPTIMAL
            continue
        ints[EXPANDED] += 1
        s_flag[sid] |= CLOSED
        lim = ub + _slack(ub)
        Crow = C[c]
        # the first entries that bound this state: a child that still has their pairs to
        # measure is bounded by them at its own configuration too (reads of flat_t's rows)
        ntop = 0
        for e in range(T):
            if (sorted_m[c, e] & mask) == 0:
                tops[ntop] = order[c, e]
                ntop += 1
                if ntop == len(tops):
                    break
        for i in range(nk):
            new = cov_keep[i] | mask
            if new == mask:
                continue
            d = keep[i]
            g = cst + Crow[d]
            pre = -np.inf
            for k in range(ntop):
                t = tops[k]
                if (pm[t] & new) == 0 and flat_t[t, d] > pre:
                    pre = flat_t[t, d]
            lo = g + pre  # ≤ g + h: if it is pruned, so is the child
            if not (lo <= lim and lo < floor):
                ints[PRUNED] += 1
                continue
            h = -np.inf
            for e in range(T):
                if (sorted_m[d, e] & new) == 0:
                    h = sorted_v[d, e]
                    break
            if home[d] > h:
                h = home[d]
            lo = g + h
            if not (lo <= lim and lo < floor):
                ints[PRUNED] += 1
                continue
            k2, slot = _find(table, s_mask, s_c, new, d)
            old = s_cost[k2] if k2 >= 0 else np.inf
            if g < old - 1e-12:
                if dominance:
                    _front_add(pool_m, pool_g, blk, blk_min, head, tail, fill, ints, d, new, g)
                if k2 < 0:
                    k2 = ints[N_IDS]
                    ints[N_IDS] = k2 + 1
                    ints[N_LIVE] += 1
                    s_mask[k2], s_c[k2], s_flag[k2] = new, d, 0
                    table[slot] = k2
                s_cost[k2] = g
                s_par[k2] = sid
                ints[GENERATED] += 1
                f = g + weight * h if weight != 1.0 else lo
                ints[HEAP_N] = _push(hf, hg, hm, hc, ints[HEAP_N], f, g, new, d)


@_jit
def truncate(  # type: ignore[no-untyped-def]
    s_mask, s_c, s_cost, s_par, s_flag, table,
    hf, hg, hm, hc,
    pool_m, pool_g, blk, blk_min, head, tail, fill,
    ints, flts, cap, done, dominance,
):  # fmt: skip
    """Forget the open states of largest f until half the cap is free (the Python
    loop's ``truncate``), compact the stored states and rebuild the table and the
    fronts; False when the closed states alone fill the cap."""
    n = ints[HEAP_N]
    order = np.argsort(hc[:n], kind="mergesort")  # lexicographic (f, g, mask, c)
    order = order[np.argsort(hm[:n][order], kind="mergesort")]
    order = order[np.argsort(hg[:n][order], kind="mergesort")]
    order = order[np.argsort(hf[:n][order], kind="mergesort")]
    hf[:n] = hf[:n][order]
    hg[:n] = hg[:n][order]
    hm[:n] = hm[:n][order]
    hc[:n] = hc[:n][order]
    target = cap // 2
    kept = n
    while kept and ints[N_LIVE] > target:
        if hm[kept - 1] & done:
            break
        kept -= 1
        sid, _ = _find(table, s_mask, s_c, hm[kept], hc[kept])
        if sid >= 0 and s_cost[sid] == hg[kept]:
            flts[FLOOR] = min(flts[FLOOR], hf[kept])
            ints[FORGOTTEN] += 1
            if not s_flag[sid] & CLOSED:
                s_flag[sid] |= GONE
                ints[N_LIVE] -= 1
    ints[HEAP_N] = kept  # a sorted prefix is a heap
    # compact: parents are closed states, never forgotten, so every parent survives
    new_id = np.full(ints[N_IDS], -1, np.int64)
    m = 0
    for sid in range(ints[N_IDS]):
        if not s_flag[sid] & GONE:
            new_id[sid] = m
            s_mask[m], s_c[m], s_cost[m] = s_mask[sid], s_c[sid], s_cost[sid]
            s_flag[m], s_par[m] = s_flag[sid], s_par[sid]
            m += 1
    for sid in range(m):
        if s_par[sid] >= 0:
            s_par[sid] = new_id[s_par[sid]]
    ints[N_IDS] = m
    table[:] = -1
    rehash(table, s_mask, s_c, s_flag, m)
    head[:] = -1
    tail[:] = -1
    fill[:] = 0
    ints[N_BLOCKS] = 0
    ints[FRONT] = 0
    if dominance:
        for sid in range(m):
            c, mask, cost = s_c[sid], s_mask[sid], s_cost[sid]
            _front_add(pool_m, pool_g, blk, blk_min, head, tail, fill, ints, c, mask, cost)
    ints[TRUNCATIONS] += 1
    return ints[N_LIVE] <= int(0.9 * cap)


def _grown(old: np.ndarray, rows: int) -> np.ndarray:
    new = np.empty((rows, *old.shape[1:]), old.dtype)
    new[: len(old)] = old
    return new


class Store:
    """The compiled loop's arrays, grown by the driver (:meth:`grow`) between calls."""

    def __init__(self, n_configs: int, n_pairs: int) -> None:
        size = 1 << 12
        self.s_mask = np.empty(size, np.int64)
        self.s_c = np.empty(size, np.int64)
        self.s_cost = np.empty(size)
        self.s_par = np.empty(size, np.int64)
        self.s_flag = np.zeros(size, np.uint8)
        self.table = np.full(2 * size, -1, np.int64)
        self.hf, self.hg = np.empty(size), np.empty(size)
        self.hm, self.hc = np.empty(size, np.int64), np.empty(size, np.int64)
        blocks = max(64, 2 * n_configs)
        self.pool_m = np.empty(blocks * BLOCK, np.int64)
        self.pool_g = np.empty(blocks * BLOCK)
        self.blk = np.empty((blocks, 2), np.int64)  # (next block, union of the masks)
        self.blk_min = np.empty(blocks)  # the least cost in the block
        self.head = np.full(n_configs, -1, np.int64)
        self.tail = np.full(n_configs, -1, np.int64)
        self.fill = np.zeros(n_configs, np.int64)
        self.ints = np.zeros(13, np.int64)
        self.flts = np.array([np.inf, np.inf])
        self.inc_path = np.empty(n_pairs + 2, np.int64)

    def arrays(self) -> tuple[np.ndarray, ...]:
        return (
            self.s_mask, self.s_c, self.s_cost, self.s_par, self.s_flag, self.table,
            self.hf, self.hg, self.hm, self.hc,
            self.pool_m, self.pool_g, self.blk, self.blk_min, self.head, self.tail, self.fill,
            self.ints, self.flts,
        )  # fmt: skip

    def add_start(self, mask: int, c: int, f: float) -> None:
        """The start state (id 0, no parent) and its queue entry."""
        self.s_mask[0], self.s_c[0], self.s_cost[0], self.s_par[0] = mask, c, 0.0, -1
        self.table[_slot(mask, c, len(self.table) - 1)] = 0
        self.hf[0], self.hg[0], self.hm[0], self.hc[0] = f, 0.0, mask, c
        self.ints[[N_IDS, N_LIVE, HEAP_N]] = 1

    def grow(self, children: int) -> None:
        """Double every array that the next expansion (``children`` at most) may overflow."""
        need = int(self.ints[N_IDS]) + children + 1
        if need > len(self.s_mask):
            for name in ("s_mask", "s_c", "s_cost", "s_par", "s_flag"):
                setattr(self, name, _grown(getattr(self, name), 2 * need))
        if 2 * need > len(self.table):  # at most half full
            self.table = np.full(1 << (4 * need - 1).bit_length(), -1, np.int64)
            rehash(self.table, self.s_mask, self.s_c, self.s_flag, int(self.ints[N_IDS]))
        heap = int(self.ints[HEAP_N]) + children + 1
        if heap > len(self.hf):
            for name in ("hf", "hg", "hm", "hc"):
                setattr(self, name, _grown(getattr(self, name), 2 * heap))
        blocks = int(self.ints[N_BLOCKS]) + children + 1
        if blocks > len(self.blk):
            self.pool_m = _grown(self.pool_m, 2 * blocks * BLOCK)
            self.pool_g = _grown(self.pool_g, 2 * blocks * BLOCK)
            self.blk, self.blk_min = _grown(self.blk, 2 * blocks), _grown(self.blk_min, 2 * blocks)

    def heap_top(self) -> float:
        return float(self.hf[0]) if self.ints[HEAP_N] else np.inf

    def incumbent(self) -> list[int] | None:
        """The best complete plan the compiled loop found, or None."""
        n = int(self.ints[INC_LEN])
        return self.inc_path[:n].tolist() if self.ints[INC_ASTAR] else None
