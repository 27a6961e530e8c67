"""The A*'s admissible bounds over (covered pairs, configuration).

Costs are metric (assignment costs of shortest paths on the roadmap), so a lower bound
on what is still to pay from a configuration is the cheapest way through covers of the
pairs not yet measured.  :func:`pair_bounds` gives it for one and two pairs,
:func:`triple_bounds` for three, and :class:`PairBound` evaluates the maximum over the
unmeasured ones for many states at once.  Used by the A* (:mod:`shapeverify.planners.astar`) and
the beam search (:mod:`shapeverify.planners.exact`).
"""

from __future__ import annotations

import functools

import numpy as np

from .exploration import ExplorationGraph


def pair_bounds(g: ExplorationGraph) -> tuple[np.ndarray, np.ndarray]:
    """The A*'s admissible tables (costs are metric: assignment costs of shortest paths).

    ``R1[t, c]`` — the least cost from configuration c to a configuration covering pair t
    (plus the way home with ``return_to_start``): every completion from c pays it.
    ``R2[c, t, u]`` — the least cost from c through covers of both t and u, in either
    order (a single configuration may cover both), plus the way home: every completion
    that still has t and u to measure pays it, by the triangle inequality.
    """
    C = g.cost_matrix()
    P = len(g.pairs)
    n = C.shape[0]
    tail = C[:, g.start] if g.instance.return_to_start else np.zeros(n)
    cov = np.array(g.cover, dtype=object)
    members = [np.nonzero([(int(m) >> t) & 1 for m in cov])[0] for t in range(P)]
    R1 = np.stack(
        [
            (C[:, K] + tail[K][None, :]).min(axis=1) if len(K) else np.full(n, np.inf)
            for K in members
        ]
    )  # (P, n)
    R2 = np.empty((n, P, P))
    for t, K in enumerate(members):
        if not len(K):
            R2[:, t, :] = np.inf
            continue
        # through a cover e of t first, then the cheapest completion for u from e
        R2[:, t, :] = (C[:, K][:, None, :] + R1[:, K][None, :, :]).min(axis=2)
    R2 = np.minimum(R2, R2.transpose(0, 2, 1))
    return R1, R2


def triple_bounds(
    g: ExplorationGraph, R2f: np.ndarray, ti: np.ndarray, ui: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """R3[c, (t, u, v)] for t < u < v: the least cost from c through covers of all three
    pairs (and home) — the first cover reached is of one of them, at some e, and from e
    the other two cost at least R2[e, ·, ·].  Returns (R3 (n, T3), the triples' bit masks).
    """
    C = g.cost_matrix()
    P = len(g.pairs)
    n = C.shape[0]
    pidx = {(int(a), int(b)): k for k, (a, b) in enumerate(zip(ti, ui, strict=True))}
    triples = [(t, u, v) for t in range(P) for u in range(t + 1, P) for v in range(u + 1, P)]
    R3 = np.full((n, len(triples)), np.inf)
    by_first: list[tuple[list[int], list[int]]] = [([], []) for _ in range(P)]
    for k, (t, u, v) in enumerate(triples):
        for first, a, b in ((t, u, v), (u, t, v), (v, t, u)):
            by_first[first][0].append(k)
            by_first[first][1].append(pidx[(a, b)])
    cov = g.cover
    for t in range(P):
        A = np.full((n, R2f.shape[1]), np.inf)
        for e in (i for i in range(n) if cov[i] >> t & 1):
            np.minimum(A, C[:, e][:, None] + R2f[e][None, :], out=A)
        ks, ps = by_first[t]
        if ks:
            k_arr, p_arr = np.array(ks), np.array(ps)
            R3[:, k_arr] = np.minimum(R3[:, k_arr], A[:, p_arr])
    bits = np.int64(1) << np.arange(P, dtype=np.int64)
    masks = np.array([bits[t] | bits[u] | bits[v] for t, u, v in triples], dtype=np.int64)
    return R3, masks


class PairBound:
    """h(c, mask) for many states at once: max of R2[c, t, u] over unmeasured t ≤ u.

    R2's diagonal is R1 (and R1 ≥ the way home), so this is the bound of
    :func:`solve_dp`.  Each configuration's entries are sorted once, largest first, with
    their pairs as a bit mask: the first entry whose pairs are all unmeasured is the
    maximum.  A state is scanned in chunks of growing length (the first :attr:`FIRST`
    entries for every state at once, then 4× longer chunks for the states not yet
    decided), so a state deep in the search, whose largest entries mostly involve
    measured pairs, costs a few chunks instead of a scan of every entry — the same
    maximum; the A* did 5.4× the expansions per second at urban |L1| = 30 (``bench_planners``).
    """

    #: entries scanned for every state before the longer chunks
    FIRST = 48

    def __init__(
        self, g: ExplorationGraph, R2: np.ndarray, pair_bound: bool = True, triple: bool = False
    ) -> None:
        P = len(g.pairs)
        C = g.cost_matrix()
        bits = np.int64(1) << np.arange(P, dtype=np.int64)
        ti, ui = np.triu_indices(P) if pair_bound else (np.arange(P), np.arange(P))
        self.flat = R2[:, ti, ui]  # (n, T)
        self.pm = bits[ti] | bits[ui]  # (T,) the two pairs of each entry as a bit mask
        if triple and pair_bound and P >= 3:
            R3, m3 = triple_bounds(g, self.flat, ti, ui)
            self.flat = np.concatenate([self.flat, R3], axis=1)
            self.pm = np.concatenate([self.pm, m3])
        # every configuration's entries, largest first (the index type fits T)
        itype = np.int32 if self.flat.shape[1] < 2**31 else np.int64
        order = np.argsort(-self.flat, axis=1, kind="stable").astype(itype)
        self.sorted_v = np.take_along_axis(self.flat, order, axis=1)
        self.sorted_m = self.pm[order]
        self.order = order  # each sorted entry's index in ``flat``
        back = g.instance.return_to_start
        self.home = C[:, g.start] if back else np.zeros(C.shape[0])

    @functools.cached_property
    def flat_t(self) -> np.ndarray:
        """``flat`` transposed (T, n): one entry's bound at every configuration, contiguous."""
        return np.ascontiguousarray(self.flat.T)

    def __call__(self, ds: np.ndarray, masks: np.ndarray) -> np.ndarray:
        """h for configurations ``ds`` with measured-pair ``masks``."""
        h = np.full(len(ds), -np.inf)
        todo = np.arange(len(ds))
        T = self.sorted_v.shape[1]
        a, width = 0, self.FIRST
        while len(todo) and a < T:
            b = min(T, a + width)
            rows = ds[todo]
            ok = (self.sorted_m[rows, a:b] & masks[todo, None]) == 0  # all its pairs unmeasured
            first = ok.argmax(axis=1)
            hit = ok[np.arange(len(todo)), first]
            h[todo[hit]] = self.sorted_v[rows[hit], a + first[hit]]
            todo = todo[~hit]
            a, width = b, 4 * width
        return np.maximum(h, self.home[ds])


def root_bound(g: ExplorationGraph, max_entries: int = 50_000_000) -> tuple[float, str]:
    """A proven lower bound on every plan from the start, for any number of pairs.

    The largest of R1 and R2 (:func:`pair_bounds`) at the start configuration over the
    pairs it does not measure, computed row by row (no bit masks, so it holds beyond
    62 pairs), and, when n·T² ≤ ``max_entries`` for the T pairs left, of the three-pair bound
    R3 = min over the first cover e reached of C[s, e] + R2[e, ·, ·] (as in
    :func:`triple_bounds`).  Returns (bound, which terms it used).
    """
    C = g.cost_matrix()
    P = len(g.pairs)
    n = C.shape[0]
    s = int(g.start)
    todo = [t for t in range(P) if not (g.cover[s] >> t) & 1]
    if not todo:
        return 0.0, "nothing to measure"
    tail = C[:, s] if g.instance.return_to_start else np.zeros(n)
    members = [np.array([i for i in range(n) if (g.cover[i] >> t) & 1], dtype=int) for t in todo]
    if any(len(K) == 0 for K in members):
        return float("inf"), "a pair no configuration measures"
    R1 = np.stack([(C[:, K] + tail[K][None, :]).min(axis=1) for K in members])  # (T, n)
    best = float(R1[:, s].max())
    used = "one-pair"
    # R2 at the start: through a cover e of t first, then the cheapest completion for u
    R2s = np.stack([(C[s, K][:, None] + R1[:, K].T).min(axis=0) for K in members])  # (T, T)
    R2s = np.minimum(R2s, R2s.T)
    if R2s.size:
        best, used = max(best, float(R2s.max())), "one- and two-pair"
    T = len(todo)
    if T >= 3 and n * T * T <= max_entries:
        # R2 at every configuration e (the A*'s table, restricted to the pairs left), then
        # the cheapest first cover of one of a triple
        R2 = pair_bounds(g)[1][np.ix_(np.arange(n), todo, todo)]
        # A[t, u, v] = min over covers e of t of C[s, e] + R2[e, u, v]
        A = np.stack([(C[s, K][:, None, None] + R2[K]).min(axis=0) for K in members])
        t_, u_, v_ = np.array(
            [(t, u, v) for t in range(T) for u in range(t + 1, T) for v in range(u + 1, T)]
        ).T
        R3 = np.minimum(np.minimum(A[t_, u_, v_], A[u_, t_, v_]), A[v_, t_, u_])
        best, used = max(best, float(R3.max())), "one-, two- and three-pair"
    return best, used
