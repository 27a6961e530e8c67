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
``return_to_start`` with ``return_rule`` ``"own"`` (default: each robot back to its own
start, as in the seed) or ``"set"`` (the team back on the start nodes, any robot on any).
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
from typing import Annotated, Any, Literal

import networkx as nx
import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    ValidationError,
)

from shapeverify.safety import UnsafeInputError, check_name, is_safe_name

from .errors import PlannerError

NodeId = int | str

#: size bounds of an instance (an accident, not a real site, beyond these): the planners'
#: distance tables grow with the square of the nodes (20,000 nodes took 3.3 GB and more
#: than 300 s before any search) and G_k with the pairs
MAX_NODES = 2_000
MAX_EDGES = 20_000
MAX_PAIRS = 2_000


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
    #: with ``return_to_start``: ``"own"`` — each robot ends at its own start, as the seed
    #: does ("we assigned each robot its starting position as its last waypoint", Sec. 3.1)
    #: — or ``"set"``: the team ends on the start nodes in any assignment
    return_rule: str = "own"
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
            "return_rule": self.return_rule,
            "nodes": [{"id": k, "x": v[0], "y": v[1]} for k, v in self.nodes.items()],
            "roadmap": [list(e) for e in self.roadmap],
            "radiomap": [list(e) for e in self.radiomap],
            "meta": self.meta,
        }


def validate(inst: Instance) -> None:
    """Raise :class:`PlannerError` naming the first problem found."""
    where = f"instance {inst.name!r}"
    if not is_safe_name(inst.name):
        try:
            check_name(inst.name, "instance name")
        except UnsafeInputError as exc:
            raise PlannerError(str(exc)) from None
    if not inst.nodes:
        raise PlannerError(f"{where}: no nodes")
    for what, n, cap in (
        ("nodes", len(inst.nodes), MAX_NODES),
        ("roadmap edges", len(inst.roadmap), MAX_EDGES),
        ("radiomap pairs", len(inst.radiomap), MAX_PAIRS),
    ):
        if n > cap:
            raise PlannerError(
                f"{where}: {n} {what}, more than the {cap} an instance may have (the "
                "planners' tables grow with their square); split the site"
            )
    if inst.return_rule not in ("own", "set"):
        raise PlannerError(
            f"{where}: return_rule must be 'own' (each robot to its own start) or 'set' "
            f"(the team to the start nodes), got {inst.return_rule!r}"
        )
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


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


NodeKey = StrictInt | Annotated[str, Field(min_length=1, max_length=64)]


class _NodeSpec(_Strict):
    id: NodeKey
    x: StrictFloat
    y: StrictFloat


class _InstanceSpec(_Strict):
    """The JSON instance format, read strictly: unknown keys, string booleans, missing
    coordinates, repeated node ids and pairs that are not pairs are errors."""

    format: Literal[1] = 1
    name: str | None = None
    robots: StrictInt = Field(le=16)  # k ≥ 2 is checked by validate() with its reason
    start: list[NodeKey]
    cost: str = "hops"  # "hops" | "euclidean", checked by validate() with its reason
    return_to_start: StrictBool = False
    return_rule: Literal["own", "set"] = "own"
    nodes: list[_NodeSpec] = Field(min_length=1, max_length=MAX_NODES)
    roadmap: list[tuple[NodeKey, NodeKey]] = Field(max_length=MAX_EDGES)
    radiomap: list[tuple[NodeKey, NodeKey]] = Field(max_length=MAX_PAIRS)
    meta: dict[str, Any] = Field(default_factory=dict)


def safe_stem(source: str) -> str:
    stem = "".join(
        ch if ch.isascii() and (ch.isalnum() or ch in "_-") else "_" for ch in Path(source).stem
    )[:64]
    return stem if stem and stem[0].isalnum() else f"instance_{stem}"[:64]


def from_dict(data: Any, source: str = "<instance>") -> Instance:
    """Build an :class:`Instance` from the JSON structure (see the module docstring)."""
    if not isinstance(data, dict):
        raise PlannerError(f"{source}: an instance is a JSON object, got {type(data).__name__}")
    try:
        spec = _InstanceSpec.model_validate(data)
    except ValidationError as exc:
        lines = [f"{source}: {exc.error_count()} problem(s) in the instance:"]
        for err in exc.errors()[:10]:
            loc = ".".join(str(x) for x in err["loc"]) or "(top level)"
            msg = err["msg"]
            if err["type"] == "extra_forbidden":
                msg = "unknown key (check the spelling)"
            elif err["type"] == "missing":
                msg = "required key is missing"
            lines.append(f"  - {loc}: {msg}")
        raise PlannerError("\n".join(lines)) from None
    nodes: dict[NodeId, tuple[float, float]] = {}
    for k, n in enumerate(spec.nodes):
        if n.id in nodes:
            raise PlannerError(f"{source}: nodes[{k}] repeats the node id {n.id!r}")
        nodes[n.id] = (float(n.x), float(n.y))
    return Instance(
        name=spec.name if spec.name is not None else safe_stem(source),
        robots=spec.robots,
        start=tuple(spec.start),
        nodes=nodes,
        roadmap=[(a, b) for a, b in spec.roadmap],
        radiomap=[(a, b) for a, b in spec.radiomap],
        cost=spec.cost,
        return_to_start=spec.return_to_start,
        return_rule=spec.return_rule,
        meta=dict(spec.meta),
    )


def load(path: str | Path) -> Instance:
    """Load a JSON instance (or GraphML when the suffix is .graphml)."""
    p = Path(path)
    if not p.exists():
        raise PlannerError(f"{p}: no such instance file")
    if p.suffix.lower() == ".graphml":
        return from_graphml(p)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise PlannerError(f"{p}: not a UTF-8 text file ({exc.__class__.__name__})") from None
    except json.JSONDecodeError as exc:
        raise PlannerError(f"{p}: not valid JSON: {exc}") from None
    except RecursionError:
        raise PlannerError(f"{p}: JSON nested too deeply") from None
    if isinstance(data, dict) and "instance" in data and "plan" in data:
        data = data["instance"]  # a plan file of `plan solve -o`: read its instance back
    return from_dict(data, str(p))


def _graphml_bool(v: Any, what: str, source: str) -> bool:
    if isinstance(v, bool):
        return v
    if isinstance(v, str) and v.strip().lower() in ("true", "false"):
        return v.strip().lower() == "true"  # GraphML's own boolean literals
    raise PlannerError(f"{source}: graph attribute {what} must be true or false, got {v!r}")


def from_graphml(path: Path, robots: int = 3, start: list[NodeId] | None = None) -> Instance:
    """Import a GraphML file.

    Nodes need attributes ``x`` and ``y``; each edge has ``kind = "road"`` (the default) or
    ``"radio"``; the same two nodes may be joined by both (a multigraph is read, so a road
    that is also a radio pair keeps both).  Graph attributes: ``robots`` (integer),
    ``start`` (node ids, comma separated), ``cost`` (``hops`` | ``euclidean``),
    ``return_to_start`` (boolean), ``return_rule`` (``own`` | ``set``), ``name``.
    """
    src = str(path)
    try:
        g = nx.read_graphml(path, force_multigraph=True)
    except Exception as exc:  # networkx raises several types for malformed XML
        raise PlannerError(f"{src}: not a readable GraphML file: {exc}") from None
    nodes: dict[NodeId, tuple[float, float]] = {}
    for n, d in g.nodes(data=True):
        try:
            x, y = d["x"], d["y"]
        except KeyError as exc:
            raise PlannerError(f"{src}: node {n!r} has no {exc.args[0]!r} attribute") from None
        if isinstance(x, bool) or isinstance(y, bool):
            raise PlannerError(f"{src}: node {n!r}: x and y must be numbers")
        try:
            nodes[n] = (float(x), float(y))
        except (TypeError, ValueError):
            raise PlannerError(f"{src}: node {n!r}: x and y must be numbers") from None
        if not (math.isfinite(nodes[n][0]) and math.isfinite(nodes[n][1])):
            raise PlannerError(f"{src}: node {n!r} has non-finite coordinates")
    road, radio = [], []
    for a, b, d in g.edges(data=True):
        kind = d.get("kind", "road")
        if kind == "road":
            road.append((a, b))
        elif kind == "radio":
            radio.append((a, b))
        else:
            raise PlannerError(f"{src}: edge {a!r}-{b!r} has kind {kind!r}; use road or radio")
    try:
        k = g.graph.get("robots", robots)
        if isinstance(k, bool) or int(k) != float(k):
            raise ValueError
        k = int(k)
    except (TypeError, ValueError):
        raise PlannerError(f"{src}: graph attribute robots must be an integer") from None
    st = start or [s.strip() for s in str(g.graph.get("start", "")).split(",") if s.strip()]
    if not st:
        st = list(nodes)[:k]
    name = g.graph.get("name") or safe_stem(src)
    return Instance(
        name=str(name),
        robots=k,
        start=tuple(st),
        nodes=nodes,
        roadmap=road,
        radiomap=radio,
        cost=str(g.graph.get("cost", "hops")),
        return_to_start=_graphml_bool(
            g.graph.get("return_to_start", False), "return_to_start", src
        ),
        return_rule=str(g.graph.get("return_rule", "own")),
    )
