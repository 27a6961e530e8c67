"""Exploration instances (Sec. 3.1 of the seed): roadmap G1, radiomap R = (V1, L1), k robots.

JSON format
-----------
.. code-block:: json

    {"name": "mout", "robots": 3, "start": [1, 2, 3], "cost": "euclidean",
     "return_to_start": false,
     "nodes": [{"id": 1, "x": 0.0, "y": 0.0}, ...],
     "roadmap": [[1, 2], [2, 3], ...],
     "radiomap": [[1, 5], [2, 6], ...]}

``cost`` is ``"hops"`` (each roadmap edge costs 1, as in Figs. 3.2–3.5) or
``"euclidean"`` (edge length from the node coordinates, as at the MOUT site).
Node ids are integers or strings.  GraphML import: :func:`from_graphml` (node
attributes ``x``, ``y``; roadmap edges have ``kind="road"``, radiomap edges
``kind="radio"``).

Every mistake -- a disconnected roadmap, a radiomap pair naming an unknown node or a
node with itself, k out of range, a bad start -- is a :class:`PlannerError` that names
what is wrong.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np

from .errors import PlannerError

NodeId = int | str


@dataclass
class Instance:
    """A validated exploration instance."""

    name: str
    robots: int
    start: tuple[NodeId, ...]
    nodes: dict[NodeId, tuple[float, float]]
    roadmap: list[tuple[NodeId, NodeId]]
    radiomap: list[tuple[NodeId, NodeId]]
    cost: str = "hops"
    return_to_start: bool = False
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        validate(self)

    # -- graphs ------------------------------------------------------------------------------
    def graph(self) -> nx.Graph:
        """The roadmap G1 with edge weights ``w`` (1 or Euclidean length)."""
        g = nx.Graph()
        g.add_nodes_from(self.nodes)
        for a, b in self.roadmap:
            if self.cost == "hops":
                w = 1.0
            else:
                (xa, ya), (xb, yb) = self.nodes[a], self.nodes[b]
                w = math.hypot(xa - xb, ya - yb)
            g.add_edge(a, b, w=w)
        return g

    def node_list(self) -> list[NodeId]:
        return list(self.nodes)

    def distances(self) -> np.ndarray:
        """All-pairs shortest-path distances on G1, indexed like :meth:`node_list`."""
        g = self.graph()
        order = self.node_list()
        idx = {v: i for i, v in enumerate(order)}
        D = np.full((len(order), len(order)), np.inf)
        for src, lengths in nx.all_pairs_dijkstra_path_length(g, weight="w"):
            for dst, d in lengths.items():
                D[idx[src], idx[dst]] = d
        return D

    def pairs(self) -> list[frozenset[NodeId]]:
        """L1 as unordered pairs, duplicates removed, in input order."""
        seen: list[frozenset[NodeId]] = []
        for a, b in self.radiomap:
            p = frozenset((a, b))
            if p not in seen:
                seen.append(p)
        return seen

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "robots": self.robots,
            "start": list(self.start),
            "cost": self.cost,
            "return_to_start": self.return_to_start,
            "nodes": [{"id": k, "x": v[0], "y": v[1]} for k, v in self.nodes.items()],
            "roadmap": [list(e) for e in self.roadmap],
            "radiomap": [list(e) for e in self.radiomap],
            "meta": self.meta,
        }


def validate(inst: Instance) -> None:
    """Raise :class:`PlannerError` naming the first problem found."""
    where = f"instance '{inst.name}'"
    if not inst.nodes:
        raise PlannerError(f"{where}: no nodes")
    if inst.cost not in ("hops", "euclidean"):
        raise PlannerError(f"{where}: cost must be 'hops' or 'euclidean', got {inst.cost!r}")
    if not isinstance(inst.robots, int) or inst.robots < 2:
        raise PlannerError(
            f"{where}: robots = {inst.robots!r}; need k ≥ 2 robots to measure a pair"
        )
    if inst.robots > len(inst.nodes):
        raise PlannerError(
            f"{where}: robots = {inst.robots} but the roadmap has only "
            f"{len(inst.nodes)} nodes (configurations use distinct nodes)"
        )
    for a, b in inst.roadmap:
        for v in (a, b):
            if v not in inst.nodes:
                raise PlannerError(f"{where}: roadmap edge [{a}, {b}] names unknown node {v!r}")
        if a == b:
            raise PlannerError(f"{where}: roadmap edge [{a}, {b}] is a self-loop")
    g = nx.Graph()
    g.add_nodes_from(inst.nodes)
    g.add_edges_from(inst.roadmap)
    if not nx.is_connected(g):
        comps = sorted((sorted(map(str, c)) for c in nx.connected_components(g)), key=len)
        raise PlannerError(
            f"{where}: the roadmap is disconnected ({len(comps)} components; "
            f"smallest: {comps[0][:8]}); robots could not reach every node"
        )
    if not inst.radiomap:
        raise PlannerError(f"{where}: the radiomap has no pairs to measure")
    for a, b in inst.radiomap:
        for v in (a, b):
            if v not in inst.nodes:
                raise PlannerError(f"{where}: radiomap pair [{a}, {b}] names unknown node {v!r}")
        if a == b:
            raise PlannerError(f"{where}: radiomap pair [{a}, {b}] pairs a node with itself")
    if len(inst.start) != inst.robots:
        raise PlannerError(f"{where}: start has {len(inst.start)} nodes but robots = {inst.robots}")
    if len(set(inst.start)) != len(inst.start):
        raise PlannerError(
            f"{where}: start {list(inst.start)} repeats a node; robots start on distinct nodes"
        )
    for v in inst.start:
        if v not in inst.nodes:
            raise PlannerError(f"{where}: start names unknown node {v!r}")
    if inst.cost == "euclidean":
        for v, (x, y) in inst.nodes.items():
            if not (math.isfinite(x) and math.isfinite(y)):
                raise PlannerError(f"{where}: node {v!r} has non-finite coordinates")


def from_dict(data: dict[str, Any], source: str = "<instance>") -> Instance:
    """Build an :class:`Instance` from the JSON structure (see the module docstring)."""
    try:
        nodes = {}
        for k, n in enumerate(data["nodes"]):
            if "id" not in n:
                raise PlannerError(f"{source}: nodes[{k}] has no 'id'")
            nodes[n["id"]] = (float(n.get("x", 0.0)), float(n.get("y", 0.0)))
        return Instance(
            name=str(data.get("name", Path(source).stem)),
            robots=data["robots"],
            start=tuple(data["start"]),
            nodes=nodes,
            roadmap=[(e[0], e[1]) for e in data["roadmap"]],
            radiomap=[(e[0], e[1]) for e in data["radiomap"]],
            cost=data.get("cost", "hops"),
            return_to_start=bool(data.get("return_to_start", False)),
            meta=dict(data.get("meta", {})),
        )
    except KeyError as exc:
        raise PlannerError(
            f"{source}: missing key {exc.args[0]!r} (need robots, start, nodes, roadmap, radiomap)"
        ) from None
    except (TypeError, ValueError, IndexError) as exc:
        if isinstance(exc, PlannerError):
            raise
        raise PlannerError(f"{source}: malformed instance: {exc}") from None


def load(path: str | Path) -> Instance:
    """Load a JSON instance (or GraphML when the suffix is .graphml)."""
    p = Path(path)
    if not p.exists():
        raise PlannerError(f"{p}: no such instance file")
    if p.suffix.lower() == ".graphml":
        return from_graphml(p)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise PlannerError(f"{p}: not valid JSON: {exc}") from None
    return from_dict(data, str(p))


def from_graphml(path: Path, robots: int = 3, start: list[NodeId] | None = None) -> Instance:
    """Import a GraphML file: node attributes x, y; edge attribute kind = road | radio.

    Graph attributes ``robots``, ``start`` (comma separated), ``cost`` are honoured.
    """
    g = nx.read_graphml(path)
    nodes = {n: (float(d.get("x", 0.0)), float(d.get("y", 0.0))) for n, d in g.nodes(data=True)}
    road = [(a, b) for a, b, d in g.edges(data=True) if d.get("kind", "road") == "road"]
    radio = [(a, b) for a, b, d in g.edges(data=True) if d.get("kind") == "radio"]
    k = int(g.graph.get("robots", robots))
    st = start or [s.strip() for s in str(g.graph.get("start", "")).split(",") if s.strip()]
    if not st:
        st = list(nodes)[:k]
    return Instance(
        name=path.stem,
        robots=k,
        start=tuple(st),
        nodes=nodes,
        roadmap=road,
        radiomap=radio,
        cost=str(g.graph.get("cost", "hops")),
    )
