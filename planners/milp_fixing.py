"""Reduced-cost fixing of the flow MILP against an incumbent, with rounds of set flows.

Given a plan of cost U (the incumbent), the flow MILP of :mod:`shapeverify.planners.milp_flow`
only has
to look for walks that cost less.  Any row multipliers λ of its LP relaxation prove, for
every feasible w (weak duality over boxed variables,
:func:`shapeverify.planners.lp_form.safe_bound`),

    cᵀw ≥ B + Σ_j r_j w_j − Σ_j min(lb_j r_j, ub_j r_j),      r = c − Mᵀλ,

so a binary column j with lb_j = 0 and B + r_j > T cannot be 1 in a walk that costs at
most T (Nemhauser & Wolsey, *Integer and Combinatorial Optimization*, 1988, "reduced-cost
fixing"; Concorde's edge elimination is the same argument on the TSP).  Here:

* **T** is what a walk representing a plan cheaper than U can cost: U (1 + δ), δ the
  backbone's detour tolerance; with a cost **granularity** d — every move cost an integer
  multiple of d, as on grid roadmaps, so every plan costs a multiple of d — a cheaper plan
  costs at most U − d and T = (U − d)(1 + δ).
* **arcs** x_a with B + r_a > T are removed.
* **configurations** y_v with B + r_v > T are removed with every arc into or out of them:
  any walk through v may count v (y_v = 1 is feasible as soon as in(v) ≥ 1), so a walk
  through v costs more than T.
* **set flows** (:mod:`shapeverify.planners.milp_pairs`): the fixing is repeated after adding, in
  rounds, the flows for the pairs and triples of pairs the LP violates most; each round
  raises B, so more is removed.  On the geometric roadmap of 12 nodes (seed 12) three
  rounds (six triple flows) lift the LP from 265.64 to the optimum, 268.96, and the MILP
  left has 38 arcs of 825.

When B > T no cheaper plan exists: the incumbent is optimal (and the LP's multipliers are
the certificate).  Otherwise the reduced model holds every plan cheaper than U, so its
MILP's optimum — or the incumbent, when the reduced MILP has no solution cheaper than U —
is the optimum, and min(U, its dual bound) is a lower bound.  The LPs are solved by HiGHS's
interior-point method without crossover, within an iteration budget (work, not time): an
inexact λ gives a weaker B and less fixing, never a wrong one.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from math import gcd
from typing import TYPE_CHECKING

import numpy as np

from . import milp_pairs
from .lp_form import run_lp, safe_bound
from .milp_lp import linear_form

if TYPE_CHECKING:  # pragma: no cover
    from .milp_flow import FlowModel

#: at most this many LP solves, each followed by fixing and (but the last) separation
ROUNDS = 4
#: set flows added per round, and the max flow below which a set is added
SETS_PER_ROUND = 3
SET_VIOLATION = 0.95
#: interior-point iterations per LP (the work budget)
IPM_ITERATIONS = milp_pairs.ROOT_IPM_ITERATIONS
#: rounds go on only while the bound is within this fraction of the incumbent: the set
#: flows raise it by a few per cent at most (geometric 12: 1.2 %, MOUT 12: 0.5 %), so
#: further away they only cost LP time (greedy incumbents: 3 s more for nothing removed)
ROUND_GAP = 0.02


@dataclass
class Fixed:
    """What :func:`fix` did: the reduced model (None when the LP bound alone shows that
    no plan is cheaper than the incumbent), the best LP bound, the most a cheaper plan's
    walk may cost, and a row per round."""

    model: FlowModel | None
    bound: float
    target: float
    rounds: list[dict[str, object]] = field(default_factory=list)


def cost_step(C: np.ndarray) -> float:
    """The granularity d of the move costs ``C``: the largest d such that every entry is an
    integer multiple of d, when all are integers (exactly, as on grid roadmaps with integer
    lengths, whose sums are exact in floats); 0 when they are not."""
    vals = np.unique(C[np.isfinite(C)])
    vals = vals[vals > 0]
    if len(vals) == 0 or vals.max() >= 2.0**50 or not np.all(vals == np.round(vals)):
        return 0.0
    d = 0
    for v in vals.astype(np.int64):
        d = gcd(d, int(v))
    return float(d)


def _remove(
    m: FlowModel, arcs: np.ndarray, nodes: np.ndarray
) -> tuple[FlowModel | None, np.ndarray]:
    """``m`` without the arcs flagged in ``arcs`` and without the configurations flagged
    in ``nodes`` (their arcs and their place in the cover sets), and the mask of ``m``'s
    arcs kept; None for the model when a pair is left without a cover (no walk of the
    reduced model measures it)."""
    keep = ~(arcs | nodes[m.tail] | nodes[m.head])
    covers = [[v for v in K if not nodes[v]] for K in m.covers]
    if any(not K for K in covers):
        return None, keep
    reduced = replace(m, tail=m.tail[keep], head=m.head[keep], cost=m.cost[keep], covers=covers)
    return reduced, keep


def fix(
    m: FlowModel,
    incumbent: float,
    step: float,
    time_limit: float,
    first: object | None = None,
    tol: float = 1e-12,
) -> Fixed:
    """Reduced-cost fixing of ``m`` against a plan of cost ``incumbent``, in rounds with
    set flows (module docstring).

    Parameters
    ----------
    m : FlowModel
        The flow model (with any pair flows already added).
    incumbent : float
        The cost of a known plan (a heuristic's).
    step : float
        The cost granularity (:func:`cost_step`), 0 for none.
    time_limit : float
        A wall-clock guard for each LP; the iteration budget is the limit.
    first : highspy.HighsSolution, optional
        A solution of ``m``'s LP already at hand (the root LP of
        :func:`shapeverify.planners.milp_flow.strengthen`), used for the first round.
    tol : float
        The backbone's detour tolerance δ (:data:`shapeverify.planners.milp_flow.DETOUR_TOL`).

    Returns
    -------
    Fixed
        The reduced model — the arcs and configurations left, with ``m``'s own pair flows
        and commodities — or None when no plan can be cheaper than the incumbent."""
    U = float(incumbent)
    target = (U - step if step > 0 else U) * (1 + tol * m.nodes)
    out = Fixed(m, 0.0, target)
    given = (m.pairs, m.commodities)  # the MILP gets these back: see the end
    for rnd in range(ROUNDS):
        L = linear_form(m)
        status = "the root LP of strengthen"
        if rnd == 0 and first is not None:
            sol = first
        else:
            h = run_lp(
                L, time_limit, solver="ipm", run_crossover="off",
                ipm_iteration_limit=IPM_ITERATIONS,
            )  # fmt: skip
            sol, status = h.getSolution(), h.modelStatusToString(h.getModelStatus())
        lam = np.asarray(sol.row_dual, dtype=float)
        w = np.asarray(sol.col_value, dtype=float)
        if lam.shape != L.lo.shape or not np.all(np.isfinite(lam)) or w.shape != L.c.shape:
            out.rounds.append({"round": rnd, "note": "the LP returned no usable solution"})
            break
        B = safe_bound(L, lam)
        out.bound = max(out.bound, B)
        r = L.c - L.M.T @ lam
        # the round-off of each r_j, on top of the margin safe_bound took for B
        err = 1e-12 * (np.abs(L.c) + abs(L.M).T @ np.abs(lam)) + 1e-9 * max(1.0, U)
        A, N = L.n_x, L.n_int - L.n_x
        row: dict[str, object] = {"round": rnd, "bound": B, "arcs": A, "lp_status": status}
        if B > target + 1e-9 * max(1.0, U):
            out.model = None
            out.rounds.append({**row, "proved": True})
            return out
        free = target - B
        arcs = (L.lb[:A] == 0) & (r[:A] - err[:A] > free)
        nodes = (L.lb[A : A + N] == 0) & (r[A : A + N] - err[A : A + N] > free)
        if m.dummy is not None:
            nodes[m.dummy] = False
        reduced, keep = _remove(m, arcs, nodes)
        row.update(arcs_removed=int(arcs.sum()), configurations_removed=int(nodes.sum()))
        if reduced is None:
            out.model = None
            out.rounds.append({**row, "proved": True})
            return out
        m = reduced
        out.model = m
        if rnd == ROUNDS - 1 or free > ROUND_GAP * max(1.0, U):
            out.rounds.append(row)  # last round, or too far from the incumbent to close
            break
        found = milp_pairs.separate(m, w[:A][keep], SETS_PER_ROUND, SET_VIOLATION, sizes=(2, 3))
        row["sets_added"] = [[round(f, 6), *P] for f, P in found]
        out.rounds.append(row)
        if not found:
            break
        sets = [P for _, P in found]
        inside = {t for P in sets for t in P}
        m = replace(
            m, commodities=[t for t in m.commodities if t not in inside], pairs=m.pairs + sets
        )
        out.model = m
    if out.model is not None:
        # the set flows of the rounds served the bound; the MILP on what is left runs
        # with the model's own rows (on a model fixing did not shrink, nine triple flows
        # made HiGHS's LPs several times slower)
        out.model = replace(out.model, pairs=given[0], commodities=given[1])
    return out
