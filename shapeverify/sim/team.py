"""What both simulation backends share (the CasADi team of :mod:`shapeverify.sim.simulate`
and the generated-C team of :mod:`shapeverify.sim.fastsim`): the result type, the contact
metric d_ij, the graph slots of Eq. (5.3), the start checks and the standing-assumption
warnings.  Neither backend imports the other for these.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ..errors import ScenarioError
from ..model.boundaries import Boundary, Workspace
from ..scenario import Scenario


@dataclass(frozen=True)
class Outcome:
    """How a run ended, computed once (:meth:`SimResult.outcome`) and printed the same by
    ``simulate``, ``--check``, ``compare-vehicles``, ``figures``, the reports and the API.

    ``status`` is ``"converged"`` (every live robot within the convergence tolerance of
    ∂S at the end, first from ``converged_at`` on), ``"contact"`` (the run stopped on a
    contact d_ij ≤ 0), ``"stopped"`` (another safety event ended it) or
    ``"not converged"``.  ``min_separation`` is the least d_ij over the whole run, the
    contact that stopped it included (the recorded metrics alone sample it)."""

    status: str
    t_end: float
    converged_at: float | None
    min_separation: float
    event: dict[str, Any] | None = None
    max_dist_to_boundary: float | None = None

    def describe(self) -> str:
        """One phrase: ``converged at t = 120`` / ``contact at t = 142.8 between robots 3
        and 4 (d_ij = -8.5e-06); the run stops there`` / ``not converged by t = 300 …``."""
        if self.status == "contact" and self.event is not None:
            r = self.event.get("robots") or ["?", "?"]
            return (
                f"contact at t = {self.t_end:.4g} between robots {r[0]} and {r[1]} "
                f"(d_ij = {self.event.get('d_ij', float('nan')):.3g}); the run stops there"
            )
        if self.status == "stopped" and self.event is not None:
            return f"stopped at t = {self.t_end:.4g}: {self.event.get('message', '')}"
        if self.status == "converged" and self.converged_at is not None:
            return f"converged at t = {self.converged_at:.4g}"
        far = (
            f" (largest distance to ∂S {self.max_dist_to_boundary:.3g})"
            if self.max_dist_to_boundary is not None
            else ""
        )
        return f"not converged by t = {self.t_end:.4g}{far}"

    def to_json(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "t_end": self.t_end,
            "converged_at": self.converged_at,
            "min_separation": self.min_separation,
            "summary": self.describe(),
        }


@dataclass
class SimResult:
    scenario: str
    law: str
    t: np.ndarray
    traj: np.ndarray  # (steps, N, 2)
    metrics: dict[str, list[float]]
    events: list[dict[str, Any]] = field(default_factory=list)
    converged_at: float | None = None
    seconds: float = 0.0
    steps: int = 0
    settings: dict[str, Any] = field(default_factory=dict)
    #: headings θ (steps, N) of unicycles and fixed-speed vehicles (None for point robots)
    headings: np.ndarray | None = None

    def path_lengths(self) -> np.ndarray:
        """Each robot's path length over the recorded trajectory (the controlled point)."""
        if len(self.traj) < 2:
            return np.zeros(self.traj.shape[1])
        return np.sum(np.linalg.norm(np.diff(self.traj, axis=0), axis=2), axis=0)

    def outcome(self) -> Outcome:
        """How the run ended (:class:`Outcome`): the one place its status is decided."""
        t_end = float(self.t[-1]) if len(self.t) else 0.0
        gaps = [float(g) for g in self.metrics.get("min_gap", []) if g == g]
        stop = next((e for e in self.events if e.get("kind") not in ("switch",)), None)
        if stop is not None and stop.get("d_ij") is not None:
            gaps.append(float(stop["d_ij"]))
        min_sep = min(gaps) if gaps else math.inf
        dists = self.metrics.get("max_dist_to_boundary") or []
        last = float(dists[-1]) if dists else None
        if stop is not None:
            t_stop = float(stop.get("t", t_end))
            kind = "contact" if stop.get("kind") == "contact" else "stopped"
            return Outcome(kind, t_stop, None, min_sep, stop, last)
        tol = self.settings.get("converge_tol")
        ok = self.converged_at is not None and (tol is None or last is None or last < tol)
        return Outcome(
            "converged" if ok else "not converged",
            t_end,
            self.converged_at if ok else None,
            min_sep,
            None,
            last,
        )

    def to_json(self) -> dict[str, Any]:
        extra: dict[str, Any] = {}
        if self.headings is not None:
            extra["final_headings"] = self.headings[-1].round(6).tolist()
        return {
            "scenario": self.scenario,
            "law": self.law,
            "steps": self.steps,
            "wall_seconds": round(self.seconds, 3),
            "robot_steps_per_second": round(
                self.steps * self.traj.shape[1] / max(self.seconds, 1e-9)
            ),
            "converged_at": self.converged_at,
            "outcome": self.outcome().to_json(),
            "events": self.events,
            "settings": self.settings,
            "final_positions": self.traj[-1].round(6).tolist(),
            **extra,
            "metrics": {k: [round(float(x), 8) for x in v] for k, v in self.metrics.items()},
            "t": [round(float(x), 6) for x in self.t],
        }


def min_gap(P: np.ndarray, radii: np.ndarray) -> tuple[float, tuple[int, int] | None]:
    """The least d_ij = ‖q_i − q_j‖ − (r_i + r_j) over the team, and that pair.

    Uses each robot's 8 nearest neighbours (exact for equal radii, and for any radii
    whenever the closest pair is among them, which the disks' sizes make the rule)."""
    n = len(P)
    if n < 2:
        return math.inf, None
    k = min(9, n)
    dist, idx = cKDTree(P).query(P, k=k)
    d = dist[:, 1:] - radii[:, None] - radii[idx[:, 1:]]
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    return float(d[i, j]), (int(i), int(idx[i, j + 1]))


def energy_function(sc: Scenario, n: int) -> Callable[..., float] | None:
    """E of Eq. (5.8) for a ``law = "5.3"`` scenario, ``E(P, V, gamma_values)``, with each
    edge counted once (the ledger's erratum ``5.3.2/Edot``: as printed, Σ_i Σ_j counts every
    edge twice and Ė ≠ −c vᵀv): E = Σ_i f(q_i) + Σ_edges g_ij + ½ vᵀv, f = γ², the
    repulsive g of Eq. (5.4) over the pairs within the sensing range (centre to centre; the
    law itself uses at most K nearest) and the attractive g of Eq. (5.5) over the edges of
    G^d.  The potentials are lambdified from :func:`shapeverify.model.pair_terms.potential`.
    ``None`` for the other laws (a user law has no E of its own)."""
    c = sc.controller
    if c.law != "5.3":
        return None
    import sympy as sp

    from ..model.pair_terms import DELTA, potential

    rho = sp.Symbol("rho", positive=True)
    g54 = sp.lambdify(rho, potential("5.4", c.k1, rho), "numpy")
    g55 = sp.lambdify((rho, DELTA), potential("5.5", c.k2, rho), "numpy")
    rep = c.interaction in ("5.4", "sum")
    att = c.interaction in ("5.5", "sum")
    R = float(sc.robots.sensing_range or float(c.delta) * 2)
    Delta = float(c.Delta)
    A = graph_slots(sc, n, 2) if att else np.full((n, 2), -1)
    edges = np.array(sorted({(min(i, j), max(i, j)) for i in range(n) for j in A[i] if j >= 0}))

    def E(P: np.ndarray, V: np.ndarray, gamma_values: np.ndarray) -> float:
        e = float(np.sum(gamma_values**2) + 0.5 * np.sum(V**2))
        with np.errstate(all="ignore"):
            if rep and len(P) > 1:
                ij = cKDTree(P).query_pairs(R, output_type="ndarray")
                if len(ij):
                    e += float(np.sum(g54(np.hypot(*(P[ij[:, 0]] - P[ij[:, 1]]).T))))
            if att and len(edges):
                r = np.hypot(*(P[edges[:, 0]] - P[edges[:, 1]]).T)
                e += float(np.sum(g55(r, Delta)))
        return e

    return E


def graph_slots(sc: Scenario, n: int, ka: int = 2) -> np.ndarray:
    """The desired graph G^d of Eq. (5.5) as an (n, ka) table of neighbour indices (−1 for
    none): the path 0–1–…–(n−1) (``graph = "path"``) or an explicit edge list."""
    c = sc.controller
    A = np.full((n, ka), -1)
    if c.graph == "path":
        for i in range(n):
            if i > 0:
                A[i, 0] = i - 1
            if i < n - 1:
                A[i, 1] = i + 1
    elif isinstance(c.graph, list):
        deg = np.zeros(n, dtype=int)
        for a, b2 in c.graph:
            for u, w in ((a, b2), (b2, a)):
                if deg[u] >= ka:
                    raise ScenarioError(
                        f"explicit graphs with degree > {ka} are not supported (robot {u})"
                    )
                A[u, deg[u]] = w
                deg[u] += 1
    return A


def check_start(sc: Scenario, b: Boundary, ws: Workspace, P: np.ndarray) -> None:
    """Refuse starts the seed's analysis excludes: overlapped robots, robots outside W."""
    r = float(sc.robots.radius)
    R0 = float(ws.R0)
    bad = np.nonzero(~np.all(np.isfinite(P), axis=1))[0]
    if len(bad):
        raise ScenarioError(
            f"{sc.meta.name}: robot {int(bad[0])} starts at a non-finite position "
            f"{P[int(bad[0])].tolist()}; give finite coordinates"
        )
    out = np.nonzero(np.hypot(P[:, 0], P[:, 1]) > R0)[0]
    if len(out):
        i = int(out[0])
        raise ScenarioError(
            f"{sc.meta.name}: robot {i} starts at {P[i].round(3).tolist()}, "
            f"outside the workspace ‖q‖ ≤ R0 = {R0} by "
            f"{np.hypot(*P[i]) - R0:.3g}"
        )
    gap, pair = min_gap(P, np.full(len(P), r))
    if gap <= 0:
        raise ScenarioError(
            f"{sc.meta.name}: robots {pair} start overlapped (d_ij = {gap:.3g} "
            "≤ 0); the seed's analysis assumes disjoint disks"
        )
    c = sc.controller
    if c.law == "5.3" and c.interaction in ("5.5", "sum"):
        # Sec. 5.2.1: G^d must be a subgraph of the initial proximity graph; g of Eq. (5.5)
        # is singular at ‖q_ij‖ = Δ and undefined beyond it
        A = graph_slots(sc, len(P), 2)
        Delta = float(c.Delta)
        for i in range(len(P)):
            for j in A[i]:
                if j > i and np.hypot(*(P[i] - P[j])) >= Delta:
                    raise ScenarioError(
                        f"{sc.meta.name}: robots {i} and {j} are linked in G^d but start "
                        f"{np.hypot(*(P[i] - P[j])):.3g} apart, not closer than Delta = "
                        f"{Delta:g} (Sec. 5.2.1: G^d must be a subgraph of the initial "
                        "proximity graph); move them closer or use layout order = 'angle'"
                    )


def _max_curvature(c: np.ndarray) -> float:
    """The largest curvature 1/ρ of the closed polyline ``c`` (circumradius of three
    consecutive points)."""
    if len(c) < 3:
        return 0.0
    a, b, d = np.roll(c, 1, axis=0), c, np.roll(c, -1, axis=0)
    ab, bd, ad = b - a, d - b, d - a
    cross = np.abs(ab[:, 0] * ad[:, 1] - ab[:, 1] * ad[:, 0])
    den = np.hypot(*ab.T) * np.hypot(*bd.T) * np.hypot(*ad.T)
    with np.errstate(all="ignore"):
        k = np.where(den > 0, 2.0 * cross / den, 0.0)
    k = k[np.isfinite(k)]
    return float(k.max()) if len(k) else 0.0


def assumption_warnings(sc: Scenario) -> list[str]:
    """The seed's standing assumptions of Sec. 4.2.1 that a first-order scenario breaks,
    each with its margin (numeric estimates on 4000 samples of ∂S, not proofs; the ledger
    brackets ρ_min rigorously for the shipped stars):

    * Assumption 1: N robots of radius r fit on ∂S, N < N_max = ⌊L(∂S)/(2r)⌋;
    * Assumption 2: the influence range is below the smallest radius of curvature,
      R < |ρ_min| with κ = |γ_x²γ_yy − 2γ_xγ_yγ_xy + γ_y²γ_xx| / ‖∇γ‖³ on ∂S.
    """

    if sc.controller.law == "5.3":
        return []

    b = sc.build_boundary()
    out = []
    r = float(sc.robots.radius)
    curves = b.curves(4000)
    L = sum(float(np.sum(np.hypot(*np.diff(np.vstack([c, c[:1]]), axis=0).T))) for c in curves)
    n_max = int(L // (2 * r))
    if sc.robots.count >= n_max:
        out.append(
            f"Assumption 1 (N < N_max): N = {sc.robots.count} robots of radius {r:g} do not fit "
            f"on ∂S (length {L:.4g}, N_max = {n_max}) — by {sc.robots.count - n_max + 1}"
        )
    R = sc.robots.influence_range
    if R is not None:
        # the curvature of each sampled closed curve, from the circle through every three
        # consecutive samples: linear work whatever the size of γ's expression (its
        # symbolic second derivatives took minutes on a product of 79 sines)
        kmax = max((_max_curvature(c) for c in curves), default=0.0)
        if kmax > 0 and 1 / kmax <= float(R):
            out.append(
                f"Assumption 2 (|ρ_min| > R): the smallest radius of curvature of ∂S is about "
                f"{1 / kmax:.3g} ≤ R = {float(R):g} — by {float(R) - 1 / kmax:.3g}"
            )
    return out
