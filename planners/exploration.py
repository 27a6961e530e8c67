"""The multi-robot exploration graph G_k of Sec. 3.1.2 (Algorithms 1–3, any k).

A configuration is a set of k distinct roadmap nodes that measures at least one L1
pair (Algorithm 2, generalised); it covers every L1 pair among its nodes.  The
cost to move between two configurations is the least total distance travelled by
interchangeable robots: the optimal assignment of robots to target nodes over the
all-pairs shortest-path distances of G1 (Algorithm 3).  Assignment costs are
computed for all configuration pairs at once by enumerating the k! bijections
(vectorised) for k ≤ 4, and with :func:`scipy.optimize.linear_sum_assignment`
beyond; both are exact.  Configurations are generated from the L1 pairs outward
(each pair extended by k − 2 other nodes), so the k-subsets that measure nothing
are never built.

Return rule.  Without a return, robots are interchangeable at every move and the
per-move optimal assignment is optimal for the whole sequence.  With ``return_to_start``
and ``return_rule = "own"`` (the default, as in the seed) each robot must end at its own
start, which couples the assignments along the whole sequence; G_k is then built over
*labelled* configurations — slot r holds robot r — so that every method (exact search,
MILP, heuristics) optimises the executed cost exactly: a move costs Σ_r d(p_r, p'_r)
and the way home Σ_r d(p_r, start_r).  ``return_rule = "set"`` keeps interchangeable
robots and returns the team to the start nodes in the cheapest assignment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations, permutations

import numpy as np
from scipy.optimize import linear_sum_assignment

from .errors import PlannerError
from .instance import Instance, NodeId

#: Refuse exploration graphs larger than this many configurations (memory of C×C costs).
MAX_CONFIGS = 20000


@dataclass
class ExplorationGraph:
    """G_k: configurations, their coverage (bit masks over L1) and move costs."""

    instance: Instance
    nodes: list[NodeId]
    D: np.ndarray
    pairs: list[frozenset[NodeId]]
    configs: list[tuple[int, ...]]
    cover: list[int]
    start: int
    #: configurations are ordered tuples, slot r = robot r (``return_rule = "own"``)
    labelled: bool = False
    _cost: np.ndarray | None = field(default=None, repr=False)

    @property
    def k(self) -> int:
        return self.instance.robots

    @property
    def full(self) -> int:
        return (1 << len(self.pairs)) - 1

    def size(self) -> dict[str, int]:
        n = len(self.configs)
        return {
            "configurations": n,
            "edges": n * (n - 1) // 2,
            "pairs": len(self.pairs),
            "roadmap_nodes": len(self.nodes),
        }

    def label(self, c: int) -> tuple[NodeId, ...]:
        return tuple(self.nodes[i] for i in self.configs[c])

    def cost_matrix(self) -> np.ndarray:
        """Symmetric C×C move costs (computed once)."""
        if self._cost is None:
            cf = np.array(self.configs, dtype=int)
            if self.labelled:  # robot r stays robot r: Σ_r d(a_r, b_r), no assignment
                tot = np.zeros((len(cf), len(cf)))
                for r in range(cf.shape[1]):
                    tot += self.D[cf[:, r][:, None], cf[:, r][None, :]]
                self._cost = tot
            else:
                self._cost = assignment_costs(self.D, cf)
        return self._cost

    def move_cost(self, a: int, b: int) -> float:
        return float(self.cost_matrix()[a, b])

    def covered_pairs(self, c: int) -> list[frozenset[NodeId]]:
        return [p for j, p in enumerate(self.pairs) if self.cover[c] >> j & 1]


def assignment_costs(D: np.ndarray, configs: np.ndarray) -> np.ndarray:
    """Least total travel between every two configurations (rows of ``configs``)."""
    n, k = configs.shape
    if k <= 4:
        best = np.full((n, n), np.inf)
        for perm in permutations(range(k)):
            tot = np.zeros((n, n))
            for a, b in zip(range(k), perm, strict=True):
                tot += D[configs[:, a][:, None], configs[:, b][None, :]]
            best = np.minimum(best, tot)
        return best
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1, n):
            sub = D[np.ix_(configs[i], configs[j])]
            r, c = linear_sum_assignment(sub)
            out[i, j] = out[j, i] = sub[r, c].sum()
    return out


def build(inst: Instance) -> ExplorationGraph:
    """Build G_k for the instance (Algorithms 1–3 generalised to any k)."""
    nodes = inst.node_list()
    idx = {v: i for i, v in enumerate(nodes)}
    D = inst.distances()
    pairs = inst.pairs()
    k = inst.robots
    n = len(nodes)
    pair_bits = {frozenset((idx[a], idx[b])): j for j, p in enumerate(pairs) for a, b in [tuple(p)]}
    confs: set[tuple[int, ...]] = set()
    for p in pair_bits:
        a, b = sorted(p)
        rest = [v for v in range(n) if v not in (a, b)]
        for extra in combinations(rest, k - 2):
            confs.add(tuple(sorted((a, b, *extra))))
            if len(confs) > MAX_CONFIGS:
                raise PlannerError(
                    f"instance '{inst.name}': G_{k} has more than {MAX_CONFIGS} configurations;"
                    " use fewer robots, a smaller roadmap or the heuristics"
                )
    labelled = bool(inst.return_to_start and inst.return_rule == "own")
    if labelled:
        # every assignment of the k robots to a configuration's nodes (slot r = robot r)
        confs = {perm for c in confs for perm in permutations(c)}
        start = tuple(idx[v] for v in inst.start)
        if len(confs) + 1 > MAX_CONFIGS:
            raise PlannerError(
                f"instance '{inst.name}': with return_rule = 'own' G_{k} has "
                f"{len(confs)} labelled configurations (more than {MAX_CONFIGS}); use "
                "return_rule = 'set', fewer robots or a smaller roadmap"
            )
    else:
        start = tuple(sorted(idx[v] for v in inst.start))
    confs.add(start)
    configs = sorted(confs)

    def cov(c: tuple[int, ...]) -> int:
        m = 0
        for a, b in combinations(c, 2):
            j = pair_bits.get(frozenset((a, b)))
            if j is not None:
                m |= 1 << j
        return m

    cover = [cov(c) for c in configs]
    return ExplorationGraph(
        inst, nodes, D, pairs, configs, cover, configs.index(start), labelled=labelled
    )


def sequence_of(g: ExplorationGraph, node_sets: list[tuple[NodeId, ...]]) -> list[int] | None:
    """The configuration indices of a sequence of node sets (a published plan), starting
    from the start configuration; on a labelled graph the robots' assignment along the
    whole sequence is chosen jointly (a shortest path over the labelled variants of each
    set, with the way home).  ``None`` if a set is not a configuration of ``g``."""
    by_set: dict[tuple, list[int]] = {}
    for c in range(len(g.configs)):
        by_set.setdefault(tuple(sorted(map(str, g.label(c)))), []).append(c)
    layers = []
    for ns in node_sets:
        key = tuple(sorted(map(str, ns)))
        if key not in by_set:
            return None
        layers.append(by_set[key])
    if not g.labelled:
        seq = [layer[0] for layer in layers]
        return seq if seq[:1] == [g.start] else [g.start, *seq]
    C = g.cost_matrix()
    cost = {g.start: 0.0}
    back: list[dict[int, int]] = []
    for layer in layers:
        nxt, arg = {}, {}
        for c in layer:
            a = min(cost, key=lambda p, c=c: cost[p] + float(C[p, c]))
            nxt[c], arg[c] = cost[a] + float(C[a, c]), a
        back.append(arg)
        cost = nxt
    last = min(cost, key=lambda c: cost[c] + float(C[c, g.start]))
    seq = [last]
    for arg in reversed(back[1:]):
        seq.append(arg[seq[-1]])
    seq.append(back[0][seq[-1]])
    seq.reverse()
    return seq if seq[1] != g.start else seq[1:]


def robot_waypoints(g: ExplorationGraph, sequence: list[int]) -> list[list[NodeId]]:
    """Each robot's own waypoints (robots labelled by their start nodes, in start order),
    such that their total travel is the plan's cost exactly (:func:`plan_cost`).

    Labelled graphs (``return_rule = "own"``) carry the robots' identities in the
    configurations, and each robot's start is its last waypoint.  Otherwise the robots
    follow the optimal assignment at each move (optimal for the whole sequence, the
    robots being interchangeable) and, with ``return_rule = "set"``, return to the start
    nodes in the cheapest assignment.
    """
    inst = g.instance
    if g.labelled:
        paths = [[g.nodes[g.configs[c][r]] for c in sequence] for r in range(g.k)]
        if not sequence or g.configs[sequence[0]] != g.configs[g.start]:
            paths = [[inst.start[r], *p] for r, p in enumerate(paths)]
        for r in range(g.k):
            paths[r].append(inst.start[r])
        return paths
    idx = {v: i for i, v in enumerate(g.nodes)}
    pos = [idx[v] for v in inst.start]
    paths = [[v] for v in inst.start]

    def move(target: list[int]) -> None:
        nonlocal pos
        sub = g.D[np.ix_(pos, target)]
        r, col = linear_sum_assignment(sub)
        new = [0] * len(pos)
        for a, b in zip(r, col, strict=True):
            new[a] = target[b]
        pos = new
        for rb, v in enumerate(pos):
            paths[rb].append(g.nodes[v])

    for c in sequence[1:]:
        move(list(g.configs[c]))
    if inst.return_to_start:
        move([idx[v] for v in inst.start])
    return paths


def per_robot_travel(g: ExplorationGraph, waypoints: list[list[NodeId]]) -> list[float]:
    idx = {v: i for i, v in enumerate(g.nodes)}
    return [
        float(sum(g.D[idx[a], idx[b]] for a, b in zip(w, w[1:], strict=False))) for w in waypoints
    ]
