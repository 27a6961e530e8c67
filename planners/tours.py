"""Tours shared by the exact solvers and the heuristics: the result type, tour costs,
2-opt, nearest neighbour, tour patching, cycles from an LP's edges, and the configurations
worth visiting.  (Kept apart so that ``exact`` and ``branch_cut`` do not import each
other.)"""

from __future__ import annotations

from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from .exploration import ExplorationGraph


@dataclass
class TourResult:
    """A tour (node order, starting at the root when there is one) with its status."""

    order: list[int]
    cost: float
    status: str
    lower_bound: float | None
    rounds: int = 0
    cuts: int = 0
    seconds: float = 0.0
    log: list[str] = field(default_factory=list)


def tour_cost(C: np.ndarray, order: list[int], closed: bool = True) -> float:
    if len(order) < 2:
        return 0.0
    tot = float(sum(C[a, b] for a, b in zip(order, order[1:], strict=False)))
    return tot + (float(C[order[-1], order[0]]) if closed else 0.0)


def two_opt(
    C: np.ndarray,
    order: list[int],
    fixed_first: bool = True,
    closed: bool = True,
    max_rounds: int = 50,
) -> list[int]:
    """Plain 2-opt improvement of a tour (or open path) -- used to patch upper bounds."""
    best = list(order)
    n = len(best)
    if n < 4:
        return best
    for _ in range(max_rounds):
        improved = False
        for i in range(1 if fixed_first else 0, n - 1):
            for j in range(i + 1, n if closed else n - 1):
                a, b = best[i - 1], best[i]
                c, d = best[j], best[(j + 1) % n]
                if not closed and j == n - 1:
                    continue
                delta = C[a, c] + C[b, d] - C[a, b] - C[c, d]
                if delta < -1e-9:
                    best[i : j + 1] = reversed(best[i : j + 1])
                    improved = True
        if not improved:
            break
    return best


def nearest_neighbour(C: np.ndarray, nodes: list[int], first: int) -> list[int]:
    rest = set(nodes) - {first}
    order = [first]
    while rest:
        cur = order[-1]
        nxt = min(rest, key=lambda j: (C[cur, j], j))
        order.append(nxt)
        rest.remove(nxt)
    return order


def patch_tour(
    C: np.ndarray, chosen: list[int], first: int, path_end: int | None = None
) -> list[int]:
    """A tour through ``chosen`` starting at ``first``: nearest neighbour, then 2-opt.

    With ``path_end`` (the zero-cost dummy of an open path) the tour is an open path from
    ``first`` over the other nodes, closed through ``path_end`` at the end.
    """
    if path_end is not None:
        body = [i for i in chosen if i != path_end]
        order = nearest_neighbour(C, body, first)
        return two_opt(C, order, fixed_first=True, closed=False) + [path_end]
    return two_opt(C, nearest_neighbour(C, chosen, first), fixed_first=True)


def tour_from_edges(
    xv: np.ndarray, iu: np.ndarray, ju: np.ndarray, chosen: list[int], root: int | None
) -> list[int]:
    gr = nx.Graph()
    for e in np.nonzero(xv > 0.5)[0]:
        gr.add_edge(int(iu[e]), int(ju[e]))
    start = root if root is not None else chosen[0]
    if gr.number_of_nodes() < 3:
        return list(gr.nodes) or [start]
    cyc = [u for u, _ in nx.find_cycle(gr, source=start)]
    return cyc


def reduce_configs(g: ExplorationGraph) -> list[int]:
    """Configurations worth visiting: those that measure a pair the start does not."""
    s = g.cover[g.start]
    return [c for c in range(len(g.configs)) if c == g.start or (g.cover[c] & ~s)]


def cover_sets(g: ExplorationGraph, keep: list[int]) -> list[list[int]]:
    """For each pair the start does not measure, in pair order, the positions in ``keep``
    of the configurations that measure it (the cover sets of the MILPs)."""
    left = g.full & ~g.cover[g.start]
    return [
        [i for i, c in enumerate(keep) if g.cover[c] >> t & 1]
        for t in range(len(g.pairs))
        if left >> t & 1
    ]
