"""Shipped instances: the seed's small example, a MOUT-like site, seeded random roadmaps.

``seed_small`` (Figs. 3.3–3.5).  The text fixes: 6 roadmap nodes; L1 contains {1, 5}
and {2, 6}; moving {2, 6} → {1, 5} costs 2 hops; for k = 2 the optimal open path from
{1, 5} visits 1′ = {1, 5} then 4′ = {2, 6} and costs 6 over 4 pairs; for k = 3 the
optimal plan from {1, 5, 6} is {1, 5, 6}, {2, 3, 6}, {3, 4, 6} at cost 4, and
{3, 4, 5} measures a pair.  The figures are not in the text, so we *searched* all
connected roadmaps with 5–8 edges and radiomaps {1,5}, {2,6}, {3,4}, p4 for ones
that reproduce every stated number (with our own exact planner); the tree
1–2, 1–3, 1–5, 2–4, 5–6 with L1 = {1,5}, {2,6}, {3,4}, {2,3} is the first found.
The edge sets are our assumption; the numbers are the seed's.

``mout`` (Figs. 3.6–3.7).  13 nodes laid out like the MOUT site's main north–south
road with an east–west crossing (coordinates in metres over the 90 m × 120 m area),
the roadmap along the streets, and the radiomap along the two main roads (16 pairs;
``pairs=`` selects 12–20).  The seed's published plan is :data:`MOUT_SEED_PLAN`.

Random generators (seeded): ``grid``, ``geometric`` (random geometric graph, made
connected), ``urban`` (a jittered street grid with some blocks removed).
"""

from __future__ import annotations

import itertools
import math

import networkx as nx
import numpy as np

from .instance import Instance, NodeId

SEED_SMALL_ROADMAP: list[tuple[NodeId, NodeId]] = [(1, 2), (1, 3), (1, 5), (2, 4), (5, 6)]
SEED_SMALL_RADIOMAP: list[tuple[NodeId, NodeId]] = [(1, 5), (2, 6), (3, 4), (2, 3)]


def seed_small(k: int = 3) -> Instance:
    """The seed's example of Figs. 3.3–3.5 (hop costs), for k = 2 or 3."""
    start = (1, 5) if k == 2 else (1, 5, 6)
    nodes: dict[NodeId, tuple[float, float]] = {
        1: (0.0, 1.0),
        2: (1.0, 2.0),
        3: (1.0, 0.0),
        4: (2.0, 2.0),
        5: (-1.0, 1.0),
        6: (-2.0, 1.0),
    }
    return Instance(
        f"seed_small_k{k}",
        k,
        start,
        nodes,
        list(SEED_SMALL_ROADMAP),
        list(SEED_SMALL_RADIOMAP),
        cost="hops",
        meta={"source": "Figs. 3.3-3.5 (edges assumed; see planners.instances)"},
    )


MOUT_NODES: dict[NodeId, tuple[float, float]] = {
    1: (45.0, 5.0),
    2: (33.0, 16.0),
    3: (57.0, 16.0),
    4: (45.0, 28.0),
    5: (45.0, 44.0),
    6: (45.0, 58.0),
    7: (27.0, 68.0),
    8: (63.0, 68.0),
    9: (45.0, 78.0),
    10: (45.0, 93.0),
    11: (33.0, 104.0),
    12: (57.0, 104.0),
    13: (45.0, 115.0),
}
MOUT_ROADMAP: list[tuple[NodeId, NodeId]] = [
    (1, 2),
    (1, 3),
    (2, 4),
    (3, 4),
    (4, 5),
    (5, 6),
    (6, 7),
    (6, 8),
    (7, 9),
    (8, 9),
    (9, 10),
    (10, 11),
    (10, 12),
    (11, 13),
    (12, 13),
    (2, 3),
    (11, 12),
]
MOUT_RADIOMAP: list[tuple[NodeId, NodeId]] = [
    (1, 2),
    (1, 3),
    (2, 4),
    (3, 4),
    (4, 5),
    (5, 6),
    (6, 7),
    (6, 8),
    (7, 9),
    (8, 9),
    (7, 8),
    (9, 10),
    (10, 11),
    (10, 12),
    (11, 13),
    (12, 13),
    (2, 3),
    (11, 12),
    (6, 9),
    (4, 6),
]
MOUT_SEED_PLAN = [
    (1, 2, 3),
    (1, 2, 4),
    (2, 3, 4),
    (4, 5, 6),
    (6, 7, 9),
    (6, 8, 9),
    (7, 8, 9),
    (9, 10, 11),
    (10, 11, 12),
    (11, 12, 13),
]


def mout(pairs: int = 16, return_to_start: bool = False) -> Instance:
    """The MOUT-like site, k = 3, start {1, 2, 3}, Euclidean costs, 12 ≤ pairs ≤ 20."""
    if not 12 <= pairs <= len(MOUT_RADIOMAP):
        from .errors import PlannerError

        raise PlannerError(f"the MOUT site has 12 to {len(MOUT_RADIOMAP)} pairs, not {pairs}")
    return Instance(
        f"mout_L{pairs}" + ("_return" if return_to_start else ""),
        3,
        (1, 2, 3),
        dict(MOUT_NODES),
        list(MOUT_ROADMAP),
        MOUT_RADIOMAP[:pairs],
        cost="euclidean",
        return_to_start=return_to_start,
        meta={
            "source": "MOUT-like layout from the description of Figs. 3.6-3.7",
            "seed_plan": [list(c) for c in MOUT_SEED_PLAN],
        },
    )


def _pairs(rng: np.random.Generator, g: nx.Graph, count: int, local: bool) -> list:
    nodes = list(g.nodes)
    if local:  # pairs within two hops, like street segments to measure
        cand = [
            (a, b)
            for a, b in itertools.combinations(nodes, 2)
            if nx.shortest_path_length(g, a, b) <= 2
        ]
    else:
        cand = list(itertools.combinations(nodes, 2))
    idx = rng.choice(len(cand), size=min(count, len(cand)), replace=False)
    return [cand[i] for i in sorted(idx)]


def random_instance(
    kind: str,
    n: int,
    k: int = 3,
    pairs: int | None = None,
    seed: int = 0,
    return_to_start: bool = False,
) -> Instance:
    """A seeded random instance: kind = grid | geometric | urban; |L1| = pairs (default n)."""
    rng = np.random.default_rng(seed)
    if kind == "grid":
        w = max(2, int(math.ceil(math.sqrt(n))))
        g0 = nx.grid_2d_graph(w, int(math.ceil(n / w)))
        keep = list(g0.nodes)[:n]
        g = nx.convert_node_labels_to_integers(
            g0.subgraph(keep).copy(), first_label=1, label_attribute="xy"
        )
        pos = {v: (10.0 * d["xy"][0], 10.0 * d["xy"][1]) for v, d in g.nodes(data=True)}
    elif kind == "geometric":
        for _ in range(200):
            pts = rng.uniform(0, 100, size=(n, 2))
            r = 100 * math.sqrt(2.2 * math.log(max(n, 3)) / (math.pi * n))
            g = nx.random_geometric_graph(n, r, pos={i: tuple(p) for i, p in enumerate(pts)})
            if nx.is_connected(g):
                break
        else:  # pragma: no cover
            raise ValueError("could not draw a connected geometric graph")
        g = nx.relabel_nodes(g, {i: i + 1 for i in range(n)})
        pos = {i + 1: (float(pts[i, 0]), float(pts[i, 1])) for i in range(n)}
    elif kind == "urban":
        w = max(3, int(math.ceil(math.sqrt(n * 1.3))))
        h = max(3, int(math.ceil(1.3 * n / w)))
        g0 = nx.grid_2d_graph(w, h)
        order = list(g0.nodes)
        rng.shuffle(order)
        for v in order:
            if g0.number_of_nodes() <= n:
                break
            trial = g0.copy()
            trial.remove_node(v)
            if nx.is_connected(trial):
                g0 = trial
        g = nx.convert_node_labels_to_integers(g0, first_label=1, label_attribute="xy")
        pos = {
            v: (
                12.0 * d["xy"][0] + float(rng.normal(0, 1.5)),
                12.0 * d["xy"][1] + float(rng.normal(0, 1.5)),
            )
            for v, d in g.nodes(data=True)
        }
    else:
        raise ValueError(f"kind must be grid, geometric or urban, got {kind!r}")
    L = _pairs(rng, g, pairs if pairs is not None else n, local=kind != "geometric")
    start = tuple(sorted(g.nodes)[:k])
    return Instance(
        f"{kind}_n{n}_k{k}_s{seed}"
        + (f"_p{pairs}" if pairs is not None and pairs != n else "")
        + ("_return" if return_to_start else ""),
        k,
        start,
        pos,
        list(g.edges()),
        L,
        cost="euclidean",
        return_to_start=return_to_start,
        meta={"generator": kind, "seed": seed},
    )
