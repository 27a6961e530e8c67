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
            D[i, j] = D[j, i] = int(RRR * math.acos(0.5 * ((1 + q1) * q2 - (1 - q1) * q3)) + 1)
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
        if section == "NODE_COORD_SECTION":
            coords.append((float(parts[1]), float(parts[2])))
        elif section == "GTSP_SET_SECTION":
            ids = [int(v) for v in parts[1:]]
            if ids and ids[-1] == -1:
                ids = ids[:-1]
            clusters.append([i - 1 for i in ids])
    if not coords:
        raise PlannerError(f"{p}: no NODE_COORD_SECTION found")
    return TSPInstance(
        head.get("NAME", p.stem),
        head.get("TYPE", "TSP"),
        np.array(coords),
        head.get("EDGE_WEIGHT_TYPE", "EUC_2D"),
        clusters or None,
    )
