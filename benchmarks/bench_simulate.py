"""Benchmark: robot-steps per second of the Eq. (4.3) team — the c backend (generated C
controller and team integrator), CasADi + cKDTree, and three NumPy versions of the same
law in one run: all-pairs (naive), cKDTree + bincount and cKDTree + a numba pair loop (the
honest anchors: what a competent user would write).

Writes ``benchmarks/results/simulate.json``.  One "robot-step" is one RK4 step of one
robot (four evaluations of its control law).  The NumPy baseline evaluates Eq. (4.3)
with all-pairs distances (in row blocks, to bound memory) and the same φ, ∇φ, ∇×ψ
lambdified from the sympy model; both use the corrected σ₋, p1 = 2, t1 = t2 = 2.
Targets (#21, :data:`TARGETS`, checked into ``meets_targets``): at N = 10⁴, ≥ 3·10⁶
robot-steps/s on 2 idle cores, ≥ 5× the cKDTree + NumPy anchor and ≥ 3× the numba one in
CPU time per robot-step (per core).
Run: ``python benchmarks/bench_simulate.py [--sizes 100,1000,10000]``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import sympy as sp

from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import ShapeModel
from shapeverify.scenario import scenario_from_dict
from shapeverify.sim.teams import TeamUser, team_for


def _scenario(n: int, R0: float):
    return scenario_from_dict(
        {
            "format": 1,
            "meta": {"name": f"bench{n}"},
            "boundary": {"type": "star"},
            "workspace": {"R0": R0},
            "robots": {
                "count": n,
                "radius": 0.5,
                "influence_range": 2.0,
                "positions": [[0, 0]] * n,
            },
            "controller": {"law": "4.3"},
        }
    )


def positions(n: int, seed: int = 0, s: float = 1.5) -> tuple[np.ndarray, float]:
    """n robots of radius 0.5 on a jittered square lattice of spacing s in an annulus
    r ≥ 25 (no overlaps, so that no backend stops at a contact)."""
    rng = np.random.default_rng(seed)
    rad = math.sqrt(25**2 + n * s * s / math.pi * 1.1)
    g = np.arange(-rad, rad, s)
    X, Y = np.meshgrid(g, g)
    P = np.c_[X.ravel(), Y.ravel()]
    r = np.hypot(*P.T)
    P = P[(r >= 25) & (r <= rad)]
    P = P[rng.permutation(len(P))[:n]] + rng.uniform(-0.1, 0.1, (n, 2))
    return np.ascontiguousarray(P), rad * 1.05


def rk4_casadi(team: TeamUser, P: np.ndarray, steps: int, h: float) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        nb = team.neighbours(P)
        k1 = team.rates(P, *nb)
        k2 = team.rates(P + 0.5 * h * k1, *nb)
        k3 = team.rates(P + 0.5 * h * k2, *nb)
        k4 = team.rates(P + h * k3, *nb)
        P = P + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return time.perf_counter() - t0


def make_numpy(R0: float, R: float, r: float):
    phi, gphi, cpsi = _fields(R0)

    def sig(w: np.ndarray) -> np.ndarray:
        return 1.0 / (1.0 + np.exp(-2.0 * (w + 2.0)))

    def rates(P: np.ndarray) -> np.ndarray:
        n = len(P)
        ph = phi(P[:, 0], P[:, 1])
        th = np.mod(np.arctan2(P[:, 1], P[:, 0]), 2 * np.pi)
        N = np.zeros(n)
        T = np.zeros(n)
        for a in range(0, n, 1000):
            b = min(n, a + 1000)
            D = np.linalg.norm(P[a:b, None, :] - P[None, :, :], axis=2)
            d = D - 2 * r
            near = (D <= R + 1.0) & (D > 0)
            with np.errstate(divide="ignore"):
                term = np.where(near, -1.0 / d**2, 0.0)
            N[a:b] = np.sum(np.where(ph[None, :] < ph[a:b, None], term, 0.0), axis=1)
            T[a:b] = np.sum(np.where(th[None, :] > th[a:b, None], term, 0.0), axis=1)
        g = np.array(gphi(P[:, 0], P[:, 1]))
        c = np.array(cpsi(P[:, 0], P[:, 1]))
        return (-g * sig(N) - c * sig(T)).T

    return rates


def _fields(R0: float):
    m = ShapeModel(bd.star(), bd.Workspace.of(R0))
    x, y = bd.X, bd.Y
    return (
        sp.lambdify((x, y), m.phi, "numpy"),
        sp.lambdify((x, y), list(m.grad_phi()), "numpy"),
        sp.lambdify((x, y), list(m.curl_psi()), "numpy"),
    )


def make_kdtree(R0: float, R: float, r: float, pair_sums=None):
    """What a competent NumPy user writes: neighbour pairs from ``cKDTree.query_pairs``
    once per step (held over the four RK4 stages, like the CasADi backend), the pair sums
    of Eqs. (4.4)–(4.5) with ``np.bincount`` (or a numba loop, ``pair_sums``), the fields
    lambdified from the same sympy model."""
    from scipy.spatial import cKDTree

    phi, gphi, cpsi = _fields(R0)

    def sig(w: np.ndarray) -> np.ndarray:
        return 1.0 / (1.0 + np.exp(-2.0 * (w + 2.0)))

    def pairs(P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        ij = cKDTree(P).query_pairs(R + 1.0, output_type="ndarray")
        return np.r_[ij[:, 0], ij[:, 1]], np.r_[ij[:, 1], ij[:, 0]]

    def rates(P: np.ndarray, ij: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        n = len(P)
        i, j = ij
        ph = phi(P[:, 0], P[:, 1])
        th = np.mod(np.arctan2(P[:, 1], P[:, 0]), 2 * np.pi)
        if pair_sums is not None:
            N, T = pair_sums(P, i, j, ph, th, 2 * r)
        else:
            d = np.hypot(P[i, 0] - P[j, 0], P[i, 1] - P[j, 1]) - 2 * r
            term = -1.0 / d**2
            N = np.bincount(i, weights=np.where(ph[j] < ph[i], term, 0.0), minlength=n)
            T = np.bincount(i, weights=np.where(th[j] > th[i], term, 0.0), minlength=n)
        g = np.array(gphi(P[:, 0], P[:, 1]))
        c = np.array(cpsi(P[:, 0], P[:, 1]))
        return (-g * sig(N) - c * sig(T)).T

    return pairs, rates


def numba_pair_sums():
    """The pair sums as a numba-compiled loop (None when numba is not installed)."""
    try:
        import numba
    except ImportError:
        return None

    @numba.njit(cache=False, fastmath=False)
    def sums(P, i, j, ph, th, rr):  # pragma: no cover - compiled
        n = P.shape[0]
        N = np.zeros(n)
        T = np.zeros(n)
        for k in range(i.shape[0]):
            a, b = i[k], j[k]
            dx, dy = P[a, 0] - P[b, 0], P[a, 1] - P[b, 1]
            d = math.sqrt(dx * dx + dy * dy) - rr
            term = -1.0 / (d * d)
            if ph[b] < ph[a]:
                N[a] += term
            if th[b] > th[a]:
                T[a] += term
        return N, T

    return sums


def kdtree_step(pairs, rates, P: np.ndarray, h: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """One RK4 step of the cKDTree anchor (neighbour pairs from the start of the step)."""
    ij = pairs(P)
    k1 = rates(P, ij)
    k2 = rates(P + 0.5 * h * k1, ij)
    k3 = rates(P + 0.5 * h * k2, ij)
    k4 = rates(P + h * k3, ij)
    return P + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def rk4_kdtree(pairs, rates, P: np.ndarray, steps: int, h: float) -> float:  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()
    for _ in range(steps):
        P = kdtree_step(pairs, rates, P, h)
    return time.perf_counter() - t0


def rk4_numpy(rates, P: np.ndarray, steps: int, h: float) -> float:
    t0 = time.perf_counter()
    for _ in range(steps):
        k1 = rates(P)
        k2 = rates(P + 0.5 * h * k1)
        k3 = rates(P + 0.5 * h * k2)
        k4 = rates(P + h * k3)
        P = P + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return time.perf_counter() - t0


def rk4_c(team, P: np.ndarray, steps: int, h: float) -> float:
    P = P.copy()
    t0 = time.perf_counter()
    r = team.run(P, np.zeros(len(P), dtype=bool), h, steps)
    dt = time.perf_counter() - t0
    if r["contact"] or r["steps"] != steps:
        raise RuntimeError(f"the c backend stopped early: {r}")
    return dt


def cpu_and_wall(fn, *args) -> tuple[float, float]:  # type: ignore[no-untyped-def]
    """(wall seconds as the runner reports them, CPU seconds of this process — all its
    threads — over the same call)."""
    c0 = time.process_time()
    wall = fn(*args)
    return wall, time.process_time() - c0


def one_step_agreement(fast, pairs, krates, P: np.ndarray, h: float) -> float:  # type: ignore[no-untyped-def]
    """Largest |difference| after one RK4 step between the c backend and an anchor."""
    Pc = P.copy()
    fast.run(Pc, np.zeros(len(P), dtype=bool), h, 1)
    return float(np.max(np.abs(Pc - kdtree_step(pairs, krates, P, h))))


#: #21's targets at N = 10⁴ on this machine (2 idle cores; the ratios are of CPU time per
#: robot-step, i.e. per core), each the key of the N = 10⁴ row it is checked against
TARGETS = {
    "c_robot_steps_per_s": 3e6,
    "cpu_ratio_kdtree_numpy_over_c": 5.0,
    "cpu_ratio_kdtree_numba_over_c": 3.0,
}


def meets_targets(rows: list[dict]) -> dict[str, bool | None]:
    """Each target of :data:`TARGETS` against the N = 10⁴ row (None: not measured)."""
    row = next((r for r in rows if r["N"] == 10000), {})
    return {
        k: (row[k] >= goal) if isinstance(row.get(k), int | float) else None
        for k, goal in TARGETS.items()
    }


def _versions() -> dict[str, str]:
    import importlib.metadata as md

    out = {}
    for pkg in ("numpy", "scipy", "casadi", "numba", "shapeverify"):
        try:
            out[pkg] = md.version(pkg)
        except md.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", default="100,1000,10000,100000")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "simulate.json")
    a = ap.parse_args()
    rows = []
    import roofline
    from scipy.spatial import cKDTree

    from shapeverify.sim.fastsim import CFLAGS, Team

    # this CPU's throughput per operation class, measured once for every size's roofline
    ns = roofline.throughput(list(CFLAGS))
    for n in (int(s) for s in a.sizes.split(",")):
        P, R0 = positions(n)
        sc = _scenario(n, R0)
        row: dict = {"N": n}
        fast = Team(sc, n)
        csteps = max(2, int(400000 / n))
        rk4_c(fast, P, 1, 0.01)
        # interleaved with the same integrator on one thread where the default runs more:
        # their ratio shows whether the cores were free (a contended host gives ~1)
        one = Team(sc, n, threads=1) if fast.threads > 1 else None
        ccpu, c1 = [], []
        for _ in range(a.repeats):
            ccpu.append(cpu_and_wall(rk4_c, fast, P, csteps, 0.01))
            if one is not None:
                c1.append(rk4_c(one, P, csteps, 0.01))
        cc = [w for w, _ in ccpu]
        row["c_steps"] = csteps
        row["c_threads"] = fast.threads
        row["loadavg_1min"] = round(os.getloadavg()[0], 2)
        row["c_robot_steps_per_s"] = round(n * csteps / statistics.median(cc))
        row["c_cpu_ns_per_robot_step"] = round(
            1e9 * statistics.median(c for _, c in ccpu) / (n * csteps), 1
        )
        if c1:
            row["c_one_thread_robot_steps_per_s"] = round(n * csteps / statistics.median(c1))
            row["c_parallel_speedup"] = round(statistics.median(c1) / statistics.median(cc), 2)
        if n <= 10000:
            team = team_for(sc, sc.build_boundary(), K=8)  # Eq. (4.3) as data, as simulate
            steps = max(2, int(20000 / n))
            team.rates(P, *team.neighbours(P))  # build the map once
            ct = [rk4_casadi(team, P, steps, 0.01) for _ in range(a.repeats)]
            rates = make_numpy(R0, float(sc.robots.influence_range), 0.5)
            nsteps = max(1, min(steps, int(2000 / max(1, n // 100))))
            nt = [rk4_numpy(rates, P, nsteps, 0.01) for _ in range(a.repeats)]
            c_rate = n * steps / statistics.median(ct)
            n_rate = n * nsteps / statistics.median(nt)
            row.update(
                {
                    "casadi_steps": steps,
                    "numpy_steps": nsteps,
                    "casadi_robot_steps_per_s": round(c_rate),
                    "numpy_all_pairs_robot_steps_per_s": round(n_rate),
                    "speedup_casadi_over_numpy": round(c_rate / n_rate, 2),
                    "speedup_c_over_numpy": round(row["c_robot_steps_per_s"] / n_rate, 1),
                }
            )
        # the honest anchors: cKDTree + NumPy (bincount), and cKDTree + a numba pair loop
        ksteps = max(2, int(200000 / n))
        for label, sums in (("kdtree_numpy", None), ("kdtree_numba", numba_pair_sums())):
            if label == "kdtree_numba" and sums is None:
                row[label] = "numba not installed (pip install numba)"
                continue
            pairs, krates = make_kdtree(R0, 2.0, 0.5, sums)
            rk4_kdtree(pairs, krates, P, 1, 0.01)  # warm-up (numba compiles here)
            kcpu = [
                cpu_and_wall(rk4_kdtree, pairs, krates, P, ksteps, 0.01) for _ in range(a.repeats)
            ]
            kt = [w for w, _ in kcpu]
            k_rate = n * ksteps / statistics.median(kt)
            row[f"{label}_steps"] = ksteps
            row[f"{label}_robot_steps_per_s"] = round(k_rate)
            row[f"{label}_cpu_ns_per_robot_step"] = round(
                1e9 * statistics.median(c for _, c in kcpu) / (n * ksteps), 1
            )
            row[f"speedup_c_over_{label}"] = round(row["c_robot_steps_per_s"] / k_rate, 1)
            row[f"cpu_ratio_{label}_over_c"] = round(
                row[f"{label}_cpu_ns_per_robot_step"] / row["c_cpu_ns_per_robot_step"], 2
            )
            # the same law where both see every neighbour: the timing lattice (spacing 1.5)
            # gives some robots more than K = 8 neighbours in range, which the c backend caps
            P2, R2 = positions(n, s=2.0)
            pairs2, krates2 = make_kdtree(R2, 2.0, 0.5, sums)
            diff = one_step_agreement(Team(_scenario(n, R2), n), pairs2, krates2, P2, 0.01)
            row[f"{label}_one_step_max_diff"] = diff
            if diff > 1e-9:
                print(f"warning: {label} and the c backend differ by {diff:.3g} after one step")
        # the roofline line: divisions, roots, libm calls and flops per robot-step of the
        # generated kernels against this CPU's measured throughput (benchmarks/roofline.py)
        inrange = np.array([len(v) - 1 for v in cKDTree(P).query_ball_point(P, fast.range)])
        used = float(np.mean(np.minimum(inrange, 8)))
        counts = roofline.per_robot_step(sc, used)
        if ns:
            rl = roofline.bound(counts, ns)
            row["roofline"] = {
                "neighbour_slots_used_mean": round(used, 2),
                "ops_per_robot_step": counts,
                "ns_per_op_this_cpu": ns,
                **rl,
                "c_cpu_over_bound": round(row["c_cpu_ns_per_robot_step"] / rl["lower_bound_ns"], 2),
            }
        rows.append(row)
        print(rows[-1], flush=True)
    from shapeverify.scenario import load_scenario, resolve_scenario, shipped_scenarios
    from shapeverify.sim.simulate import simulate

    scen = []
    for name in shipped_scenarios():
        sc = load_scenario(resolve_scenario(name))
        simulate(sc, backend="auto")  # compiles the c library once (cached)
        walls = []
        for _ in range(3):
            res = simulate(sc, backend="auto")
            walls.append(res.seconds)
        scen.append(
            {
                "scenario": name,
                "backend": res.settings.get("backend"),
                "steps": res.steps,
                "wall_seconds_median": round(statistics.median(walls), 4),
                "events": [e["kind"] for e in res.events],
            }
        )
        print(scen[-1], flush=True)
    out = {
        "benchmark": "simulate",
        "machine": platform.platform(),
        "law": "Eq. (4.3)",
        "K": 8,
        "targets": TARGETS,
        "meets_targets": meets_targets(rows),
        "backends": {
            "c": "generated C controller + C team RK4, neighbour lists with a skin, OpenMP "
            "(fastsim.py)",
            "casadi": "CasADi map over robots + cKDTree (simulate.py)",
            "numpy": "all-pairs NumPy of the same law (the naive baseline)",
            "kdtree_numpy": "cKDTree.query_pairs + NumPy bincount pair sums (what a competent "
            "NumPy user writes; the honest anchor)",
            "kdtree_numba": "cKDTree.query_pairs + a numba-compiled pair loop",
        },
        "versions": _versions(),
        "statistic": "median of --repeats runs; ratios of medians",
        "rows": rows,
        "scenarios": scen,
        "scenario_target_seconds": 2.0,
    }
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
