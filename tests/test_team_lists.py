"""#21: the C team integrator's neighbour search reuses candidate lists across steps (a
Verlet list of range + skin, rebuilt once some robot has moved skin/2): the neighbours it
picks are exactly the K nearest within range of the whole team, ties to the lower index,
and a long run gives bit for bit the trajectory of one-step calls (which build every step).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from shapeverify.scenario import horizon, load_scenario, resolve_scenario, scenario_from_dict
from shapeverify.sim import fastsim

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")


def brute_nearest(P: np.ndarray, rng: float, K: int) -> np.ndarray:
    """The K nearest within ``rng`` of every robot, sorted by (distance², index)."""
    n = len(P)
    out = np.full((n, K), -1)
    for i in range(n):
        ex, ey = P[:, 0] - P[i, 0], P[:, 1] - P[i, 1]
        d2 = ex * ex + ey * ey
        js = [j for j in np.lexsort((np.arange(n), d2)) if j != i and d2[j] <= rng * rng]
        out[i, : min(K, len(js))] = js[:K]
    return out


def _start(name: str):
    sc = load_scenario(resolve_scenario(name))
    P = np.ascontiguousarray(sc.initial_positions(), dtype=float)
    _, h = horizon(sc, None, None)
    return sc, P, h


@pytest.mark.parametrize("name", ["fig4_8", "fig4_10", "fig5_3_i"])
def test_reused_lists_give_the_trajectory_of_fresh_ones(name: str) -> None:
    sc, P0, h = _start(name)
    n = len(P0)
    team = fastsim.Team(sc, n, threads=1)
    second = sc.controller.law == "5.3"
    steps = 120
    A, VA = P0.copy(), (np.zeros_like(P0) if second else None)
    r = team.run(A, np.zeros(n, bool), h, steps, VA)
    assert r["steps"] == steps and not r["contact"]
    # the lists were reused (fewer builds than steps) and rebuilt as the robots moved
    assert 1 < r["list_builds"] < steps, r["list_builds"]
    B, VB = P0.copy(), (np.zeros_like(P0) if second else None)
    for _ in range(steps):
        rb = team.run(B, np.zeros(n, bool), h, 1, VB)
        assert rb["list_builds"] == 1
    assert np.array_equal(A, B)
    if second:
        assert np.array_equal(VA, VB)


def test_neighbours_are_the_k_nearest_with_ties_to_the_lower_index() -> None:
    """On a unit lattice every robot has 4 neighbours at 1 and 4 at √2: with K = 6 two
    of the four at √2 are taken, the two of lower index (an exact tie)."""
    g = np.arange(6, dtype=float)
    X, Y = np.meshgrid(g + 40.0, g)
    P = np.ascontiguousarray(np.c_[X.ravel(), Y.ravel()])
    n = len(P)
    sc = scenario_from_dict(
        {
            "format": 1,
            "meta": {"name": "lattice"},
            "boundary": {"type": "star"},
            "workspace": {"R0": 100.0},
            "robots": {
                "count": n,
                "radius": 0.25,
                "influence_range": 1.2,
                "positions": P.tolist(),
            },
            "controller": {"law": "4.3"},
        }
    )
    team = fastsim.Team(sc, n, K=6, threads=1)
    Q = P.copy()
    team.run(Q, np.zeros(n, bool), 1e-9, 1)
    got = team.idx.reshape(n, -1)[:, :6]
    assert np.array_equal(got, brute_nearest(P, team.range, 6))
    assert np.sum(got >= 0, axis=1).max() == 6  # the tie was at the K-th slot


def test_neighbours_after_many_steps_match_the_brute_force_search() -> None:
    """The neighbours of a step that reused lists built steps earlier (the step count is
    chosen where the last step did not rebuild) are the brute-force K nearest."""
    sc, P0, h = _start("fig4_10")
    n = len(P0)
    team = fastsim.Team(sc, n, threads=1)

    def run(steps: int) -> tuple[np.ndarray, int]:
        P = P0.copy()
        r = team.run(P, np.zeros(n, bool), h, steps)
        assert r["steps"] == steps
        return P, r["list_builds"]

    steps = next(s for s in range(200, 400) if run(s)[1] == run(s - 1)[1])
    _, builds = run(steps)
    last = team.idx.reshape(n, -1).copy()  # that step's neighbours, from reused lists
    start, _ = run(steps - 1)
    assert builds < steps
    assert np.array_equal(last, brute_nearest(start, team.range, team.K))
