"""Readers for TSPLIB (EUC_2D, GEO) and GTSPLIB files, with TSPLIB's distance rules."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import PlannerError


@dataclass
class TSPInstance:
    name: str
    kind: str
    coords: np.ndarray
    edge_weight_type: str
    clusters: list[list[int]] | None = None

    def matrix(self) -> np.ndarray:
        if self.edge_weight_type == "EUC_2D":
            d = self.coords[:, None, :] - self.coords[None, :, :]
            return np.floor(np.sqrt((d**2).sum(-1)) + 0.5)
        if self.edge_weight_type == "GEO":
            return _geo(self.coords)
        raise PlannerError(f"{self.name}: EDGE_WEIGHT_TYPE {self.edge_weight_type} not supported")


#: Largest coordinate magnitude and node count a TSPLIB file may hold.
MAX_COORD = 1e9
MAX_TSP_NODES = 5000
#: The edge weight types this reader computes.
WEIGHT_TYPES = ("EUC_2D", "GEO")


def _geo(c: np.ndarray) -> np.ndarray:
    def rad(v: float) -> float:
        deg = int(v)
        return math.pi * (deg + 5.0 * (v - deg) / 3.0) / 180.0

    lat = np.array([rad(x) for x in c[:, 0]])
    lon = np.array([rad(y) for y in c[:, 1]])
    n = len(c)
    D = np.zeros((n, n))
    RRR = 6378.388
    for i in range(n):
        for j in range(i + 1, n):
            q1 = math.cos(lon[i] - lon[j])
            q2 = math.cos(lat[i] - lat[j])
            q3 = math.cos(lat[i] + lat[j])
            arg = min(1.0, max(-1.0, 0.5 * ((1 + q1) * q2 - (1 - q1) * q3)))
            D[i, j] = D[j, i] = int(RRR * math.acos(arg) + 1)
    return D


def read(path: str | Path) -> TSPInstance:
    """Read a .tsp or .gtsp file (node ids 1..n become 0..n−1)."""
    p = Path(path)
    lines = p.read_text().splitlines()
    head: dict[str, str] = {}
    coords: list[tuple[float, float]] = []
    clusters: list[list[int]] = []
    section = None
    for raw in lines:
        line = raw.strip()
        if not line or line == "EOF":
            continue
        if line.endswith("_SECTION") or line in ("NODE_COORD_SECTION", "GTSP_SET_SECTION"):
            section = line.rstrip(":").strip()
            continue
        if section is None and ":" in line:
            k, v = line.split(":", 1)
            head[k.strip().upper()] = v.strip()
            continue
        parts = line.split()
        try:
            if section == "NODE_COORD_SECTION":
                if len(parts) < 3:
                    raise ValueError("a node line is 'id x y'")
                xy = (float(parts[1]), float(parts[2]))
                if not all(math.isfinite(v) and abs(v) <= MAX_COORD for v in xy):
                    raise ValueError(f"coordinates must be finite numbers up to {MAX_COORD:g}")
                coords.append(xy)
            elif section == "GTSP_SET_SECTION":
                ids = [int(v) for v in parts[1:]]
                if ids and ids[-1] == -1:
                    ids = ids[:-1]
                clusters.append([i - 1 for i in ids])
        except ValueError as exc:
            raise PlannerError(f"{p}: line {raw.strip()[:60]!r}: {exc}") from None
        if len(coords) > MAX_TSP_NODES:
            raise PlannerError(f"{p}: more than {MAX_TSP_NODES} nodes")
    kind = head.get("EDGE_WEIGHT_TYPE", "EUC_2D")
    if kind not in WEIGHT_TYPES:
        raise PlannerError(
            f"{p}: EDGE_WEIGHT_TYPE {kind[:20]!r} is not supported; use one of "
            + ", ".join(WEIGHT_TYPES)
        )
    if kind == "GEO" and any(abs(a) > 90 or abs(b) > 180 for a, b in coords):
        raise PlannerError(f"{p}: GEO coordinates are latitude (|·| ≤ 90) and longitude (≤ 180)")
    n = len(coords)
    for c in clusters:
        bad = [i + 1 for i in c if not 0 <= i < n]
        if bad:
            raise PlannerError(
                f"{p}: GTSP_SET_SECTION names node {bad[0]}, but the nodes are 1..{n}"
            )
    if not coords:
        raise PlannerError(f"{p}: no NODE_COORD_SECTION found")
    return TSPInstance(
        "".join(ch for ch in head.get("NAME", p.stem) if 32 <= ord(ch) < 127)[:64] or "tsp",
        head.get("TYPE", "TSP"),
        np.array(coords),
        kind,
        clusters or None,
    )
