"""The exploration problem (Sec. 3.1, Algorithms 1–3) as a compact multi-commodity-flow
MILP, solved through cvxpy with HiGHS or SCIP.

The plan is a closed walk in the configuration graph G_k: from the start through
configurations that measure every L1 pair, and back to the start (``return_to_start``) or
to a zero-cost *dummy* end that returns to the start (an open path).  The formulation:

    min Σ_a c_a x_a                      x_a ∈ {0, 1} on the arcs of the *backbone*
    out(v) = in(v)               ∀ v     (a closed walk: flow conservation)
    y_v ≤ in(v),  y_start = 1            (a configuration counts only where the walk is)
    Σ_{v ∈ K_t} y_v ≥ 1          ∀ t     (every pair t is measured: K_t = its covers)
    f^t on x from the start to K_t ∀ t   (one unit per pair: f^t ≤ x, out − in = [v = s]
                                          − z^t_v, Σ_{K_t} z^t_v = 1, z^t_v ≤ y_v)

The commodities f^t make the LP bound the cut bound x(δ⁻(S)) ≥ 1 for every S ⊇ K_t
without the start — the cover cuts of :mod:`shapeverify.planners.branch_cut` — without separating
anything, so a plain MILP solver sees the whole relaxation at once.  Three reductions
keep the model small, each exact:

* **backbone**: an arc a → b is dropped when some configuration c has
  C[a, c] + C[c, b] = C[a, b] (the walk may go through c for the same cost, and measures
  at least as much); configurations may be visited more than once, so the walk on the
  backbone costs what the plan on G_k costs;
* **x_a ≤ 1**: a closed walk that uses an arc a → b twice, W = P a→b X a→b Q, is no
  cheaper than P Xᴿ Q (X reversed, costs being symmetric), which visits the same
  configurations;
* **dominated commodities**: a pair t whose covers include another pair u's (K_u ⊆ K_t)
  is reached whenever u is; it keeps its cover row and loses its commodity.

On top, :func:`strengthen` adds up to two *pair flows* (:mod:`shapeverify.planners.milp_pairs`): for
the pairs of pairs the root LP violates most, a layered unit of flow whose paths measure
both pairs, which removes the root LP's split into walks that each measure half of them
(on MOUT roadmaps that split is the whole root gap).

Given an incumbent (a heuristic's plan), the model is first reduced to the walks cheaper
than it by reduced-cost fixing, in rounds with set flows (:mod:`shapeverify.planners.milp_fixing`).

Costs are floats: the backbone drops an arc only when the detour is within
:data:`DETOUR_TOL` (relative) of it, and the reported bound is lowered by the most that
many such detours can add (:func:`flow_milp`), so the bound stays a proven lower bound.
"optimal" is reported only when the solver proves optimality with a zero gap.

The rows have one source, :func:`shapeverify.planners.milp_lp.linear_form` (the safe bound and the
HiGHS runs are in :mod:`shapeverify.planners.lp_form`); the pair flows' own rows live in
:mod:`shapeverify.planners.milp_pairs`.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field, replace

import cvxpy as cp
import numpy as np

from . import milp_pairs
from .errors import PlannerError
from .exploration import ExplorationGraph
from .lp_form import run_lp, safe_bound
from .milp_lp import linear_form
from .plan import Plan, covers_all, plan_cost
from .tours import cover_sets, reduce_configs

#: an arc is dropped from the backbone when a detour through another configuration costs
#: at most this much more, relatively (float round-off of equal sums of shortest paths)
DETOUR_TOL = 1e-12
#: refuse models with more commodity-flow variables than this (memory of cvxpy + solver)
MAX_FLOW_VARIABLES = 3_000_000
SOLVERS = {"highs": cp.HIGHS, "scip": cp.SCIP}
#: the LP bound's work budget: PDLP iterations (deterministic; the time limit is a guard).
#: Urban |L1| = 40 converges in about 6,200, |L1| = 30 in about 30,000-39,000
LP_ITERATIONS = 60_000


def backbone(C: np.ndarray, tol: float = DETOUR_TOL) -> np.ndarray:
    """The arcs kept: ``mask[a, b]`` is False when some c ∉ {a, b} has
    C[a, c] + C[c, b] ≤ C[a, b] (1 + tol) (the detour through c costs the same)."""
    n = len(C)
    keep = ~np.eye(n, dtype=bool)
    slack = C * (1 + tol)
    for c in range(n):
        via = C[:, c][:, None] + C[c, :][None, :]
        dec = via <= slack
        dec[c, :] = False
        dec[:, c] = False
        keep &= ~dec
    return keep


@dataclass
class FlowModel:
    """The MILP's data: configurations kept (indices into G_k), arcs and their costs, the
    cover sets of the pairs left, and which of them carry a commodity."""

    keep: list[int]
    tail: np.ndarray  # arc a: tail[a] → head[a] (node indices; the dummy is len(keep))
    head: np.ndarray
    cost: np.ndarray
    covers: list[list[int]]
    commodities: list[int]  # indices into covers
    root: int
    dummy: int | None
    #: pairs of pairs with a layered pair flow (:mod:`shapeverify.planners.milp_pairs`)
    pairs: list[tuple[int, int]] = field(default_factory=list)

    @property
    def nodes(self) -> int:
        return len(self.keep) + (self.dummy is not None)

    def size(self) -> dict[str, int]:
        return {
            "configurations": len(self.keep),
            "arcs": len(self.tail),
            "pairs_left": len(self.covers),
            "commodities": len(self.commodities),
            "pair_flows": len(self.pairs),
            # arcs × commodities: an upper bound on the model's (:func:`linear_form`
            # drops each commodity's arcs it can never use); the size guard reads it
            "flow_variables": len(self.tail) * len(self.commodities),
        }


def build_model(g: ExplorationGraph) -> FlowModel:
    """The flow model of ``g`` (module docstring)."""
    keep = reduce_configs(g)
    C = g.cost_matrix()[np.ix_(keep, keep)]
    n = len(keep)
    root = keep.index(g.start)
    a, b = np.nonzero(backbone(C))
    tail, head, cost = [a], [b], [C[a, b]]
    dummy = None
    if not g.instance.return_to_start:  # v → dummy for every v, and dummy → start
        dummy = n
        tail += [np.arange(n), np.array([dummy])]
        head += [np.full(n, dummy), np.array([root])]
        cost += [np.zeros(n), np.zeros(1)]
    covers = cover_sets(g, keep)
    if any(not K for K in covers):
        raise PlannerError("a pair no configuration measures: the instance is infeasible")
    sets = [frozenset(K) for K in covers]
    commodities = [
        t
        for t, K in enumerate(sets)
        if not any(u < K or (u == K and j < t) for j, u in enumerate(sets) if j != t)
    ]
    return FlowModel(
        keep,
        np.concatenate(tail).astype(np.int64),
        np.concatenate(head).astype(np.int64),
        np.concatenate(cost).astype(float),
        covers,
        commodities,
        root,
        dummy,
    )


def _problem(m: FlowModel, relax: bool = False) -> tuple[cp.Problem, cp.Variable, cp.Variable]:
    """The cvxpy problem of the flow model (its LP relaxation with ``relax``), and its x
    and y variables."""
    L = linear_form(m)
    A, N = L.n_x, L.n_int - L.n_x
    nc = len(L.c) - L.n_int
    if relax:
        x = cp.Variable(A, bounds=[L.lb[:A], L.ub[:A]])
        y = cp.Variable(N, bounds=[L.lb[A : A + N], L.ub[A : A + N]])
    else:
        x = cp.Variable(A, boolean=True)
        y = cp.Variable(N, boolean=True)
    parts = [x, y]
    if nc:
        parts.append(cp.Variable(nc, bounds=[L.lb[L.n_int :], L.ub[L.n_int :]]))
    w = cp.hstack(parts)
    eq = L.lo == L.hi
    lo_only = ~eq & np.isfinite(L.lo)
    hi_only = ~eq & np.isfinite(L.hi)
    cons = [L.M[eq] @ w == L.lo[eq]]
    if lo_only.any():
        cons.append(L.M[lo_only] @ w >= L.lo[lo_only])
    if hi_only.any():
        cons.append(L.M[hi_only] @ w <= L.hi[hi_only])
    if not relax:
        cons += [w[: L.n_int] >= L.lb[: L.n_int]]  # the forced arc and the start
    return cp.Problem(cp.Minimize(L.c[:A] @ x), cons), x, y


def lp_bound(
    g: ExplorationGraph, time_limit: float = 30.0, iterations: int = LP_ITERATIONS
) -> tuple[float, dict[str, object]]:
    """A proven lower bound on every plan of ``g``: the flow model's LP relaxation, solved
    approximately (HiGHS's first-order PDLP, within ``time_limit``), made safe.

    Every variable of the model is boxed, so *any* row multipliers λ give a valid bound
    (weak duality with bounded variables, as in Neumaier & Shcherbina, "Safe bounds in
    linear and mixed-integer programming", Math. Prog. 2004):

        cᵀw ≥ Σ_i λ_i·(lo_i if λ_i > 0 else hi_i) + Σ_j min(lb_j r_j, ub_j r_j),  r = c − Mᵀλ

    for every feasible w; λ is clipped where the needed side is infinite, the sum is
    lowered by a float round-off margin and by the backbone's tolerance.  So a stopped or
    inaccurate LP solve still gives a valid (weaker) bound, never a wrong one.
    Returns (bound, details).
    """
    t0 = time.perf_counter()
    if g.cover[g.start] == g.full:
        return 0.0, {"note": "nothing to move for"}
    m = build_model(g)
    L = linear_form(m)
    h = run_lp(L, time_limit, solver="pdlp", pdlp_iteration_limit=int(iterations))
    lam = np.asarray(h.getSolution().row_dual, dtype=float)
    if lam.shape != L.lo.shape or not np.all(np.isfinite(lam)):
        return 0.0, {
            "note": "the LP solver returned no usable multipliers",
            "seconds": time.perf_counter() - t0,
        }
    bound = safe_bound(L, lam)
    bound = max(0.0, bound - _slack(m, bound))
    info = h.getInfo()
    return bound, {
        "seconds": time.perf_counter() - t0,
        "lp_status": h.modelStatusToString(h.getModelStatus()),
        "lp_objective": float(info.objective_function_value),
        "lp_iterations": int(info.pdlp_iteration_count),
        "safe_bound": bound,
        **m.size(),
    }


def _walk(m: FlowModel, xv: np.ndarray) -> list[int]:
    """The closed walk of the arcs with x = 1 (Hierholzer) as node indices from the start:
    to the dummy, without it (an open path), or back to the start, without the return."""
    adj: dict[int, list[int]] = {}
    for a in np.nonzero(xv > 0.5)[0]:
        adj.setdefault(int(m.tail[a]), []).append(int(m.head[a]))
    # an open path's circuit runs from the dummy (its only arc out goes to the start)
    # back to the dummy; a tour's from the start back to the start
    first = m.dummy if m.dummy is not None else m.root
    stack, circuit = [first], []
    while stack:
        v = stack[-1]
        if adj.get(v):
            stack.append(adj[v].pop())
        else:
            circuit.append(stack.pop())
    circuit.reverse()
    return circuit[1:-1] if m.dummy is not None else circuit[:-1]


def _sequence(g: ExplorationGraph, m: FlowModel, walk: list[int]) -> list[int]:
    """The plan of a walk: its configurations in order, each kept only where it measures
    a pair not measured before (skipping the others costs no more: costs are metric)."""
    seq = [g.start]
    seen = g.cover[g.start]
    for v in walk[1:]:
        c = m.keep[v]
        if g.cover[c] & ~seen:
            seq.append(c)
            seen |= g.cover[c]
    return seq


def _dual_bound(prob: cp.Problem, solver: str) -> float | None:
    """The solver's proven lower bound (MIP dual bound), when cvxpy passes it on."""
    stats = prob.solver_stats.extra_stats if prob.solver_stats is not None else None
    try:
        if solver == "highs" and stats is not None:  # cvxpy passes HiGHS's HighsInfo
            return float(stats.mip_dual_bound)
        if solver == "scip" and stats is not None:  # a dict holding the SCIP model
            return float(stats["model"].getDualbound())
    except (KeyError, AttributeError, TypeError):
        return None
    return None


def strengthen(
    m: FlowModel, limit: int = milp_pairs.MAX_PAIRS, time_limit: float = 30.0
) -> tuple[FlowModel, list[list[float]]]:
    """``m`` with pair flows for the pairs its root LP violates most (at most ``limit``;
    :mod:`shapeverify.planners.milp_pairs`), their single commodities dropped; and the pairs added
    as
    [max flow at the root LP, t, u].

    The root LP is solved by HiGHS's interior-point method without crossover, within
    :data:`milp_pairs.ROOT_IPM_ITERATIONS` iterations (a work budget; ``time_limit`` is a
    guard).  Its solution only chooses which valid rows to add, so an inexact one can
    make the model weaker, never wrong."""
    out, added, _ = _strengthen(m, limit, time_limit)
    return out, added


def _strengthen(
    m: FlowModel, limit: int, time_limit: float
) -> tuple[FlowModel, list[list[float]], object | None]:
    """:func:`strengthen`, and the root LP's HighsSolution when nothing was added (the LP
    of the model returned, which :func:`shapeverify.planners.milp_fixing.fix` then need not
    solve)."""
    if limit <= 0 or not milp_pairs.candidates(m):
        return m, [], None  # nothing to pair, or more candidates than separation may try
    h = run_lp(
        linear_form(m), time_limit, solver="ipm", run_crossover="off",
        ipm_iteration_limit=milp_pairs.ROOT_IPM_ITERATIONS,
    )  # fmt: skip
    sol = h.getSolution()
    x = np.asarray(sol.col_value, dtype=float)[: len(m.tail)]
    if x.shape != m.tail.shape or not np.all(np.isfinite(x)):
        return m, [], None
    found = milp_pairs.separate(m, x, limit)
    if not found:
        return m, [], sol
    pairs = [p for _, p in found]
    paired = {t for p in pairs for t in p}
    kept = [t for t in m.commodities if t not in paired]
    added = [[round(f, 6), t, u] for f, (t, u) in found]
    return replace(m, commodities=kept, pairs=pairs), added, None


def flow_milp(
    g: ExplorationGraph,
    time_limit: float = 60.0,
    solver: str = "highs",
    verbose: bool = False,
    pair_flows: int = milp_pairs.MAX_PAIRS,
    incumbent: Plan | None = None,
) -> Plan:
    """Solve the exploration problem by the multi-commodity-flow MILP (module docstring).

    Parameters
    ----------
    g : ExplorationGraph
        G_k of the instance (Sec. 3.1.2), any return rule.
    time_limit : float
        The solver's time limit in seconds (wall clock: a stop at it depends on the machine).
    solver : {"highs", "scip"}
        The MILP solver cvxpy calls.
    pair_flows : int
        At most this many pair flows, chosen on the root LP (:func:`strengthen`); 0 for
        the plain flow model.
    incumbent : Plan, optional
        A known plan (a heuristic's).  The model is then reduced to the walks cheaper than
        it, by reduced-cost fixing in rounds with set flows
        (:mod:`shapeverify.planners.milp_fixing`),
        and the MILP solves what is left; its cost is recomputed from ``g``.

    Returns
    -------
    Plan
        ``optimal`` only when the solver proved optimality with a zero gap and the walk's
        plan costs the objective — or, with an incumbent, when the LP bound or the reduced
        MILP (proven optimal, or proven to have no solution) shows that nothing is
        cheaper; else ``time_limit`` with the best plan found and the solver's dual bound
        (lowered by the backbone's float tolerance, and at most the incumbent's cost), or
        no bound.
    """
    t0 = time.perf_counter()
    if solver not in SOLVERS:
        raise PlannerError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    if solver == "scip" and "SCIP" not in cp.installed_solvers():
        raise PlannerError("SCIP is not installed for cvxpy: pip install pyscipopt")
    method = f"milp-flow-{solver}"
    if g.cover[g.start] == g.full:
        note = {"note": "nothing to move for"}
        return Plan(method, [g.start], 0.0, "optimal", 0.0, 0.0, note)
    m = build_model(g)
    size = m.size()
    if size["flow_variables"] > MAX_FLOW_VARIABLES:
        raise PlannerError(
            f"the flow MILP would have {size['flow_variables']:,} flow variables (more than "
            f"{MAX_FLOW_VARIABLES:,}); use method 'exact' or 'milp' with --solver bc"
        )
    # the root LP is bounded by its IPM iteration budget; the time limit is only a guard
    m, added, root_lp = _strengthen(m, pair_flows, time_limit)
    details: dict[str, object] = {"pair_flows_added": added}
    inc_seq: list[int] | None = None
    U = float("inf")
    if incumbent is not None and incumbent.sequence and covers_all(g, incumbent.sequence):
        from .milp_fixing import cost_step, fix

        inc_seq = list(incumbent.sequence)
        U = plan_cost(g, inc_seq)
        step = cost_step(g.cost_matrix()[np.ix_(m.keep, m.keep)])
        # each LP's wall-clock guard is all the time left: the IPM's iteration budget is
        # what binds, so the rounds are the same on every machine (a guard stop is
        # recorded in the round's "lp_status")
        left = max(0.5, time_limit - (time.perf_counter() - t0))
        fixed = fix(m, U, step, left, first=root_lp, tol=DETOUR_TOL)
        details["fixing"] = {
            "incumbent": U, "cost_step": step, "target": fixed.target, "lp_bound": fixed.bound,
            "rounds": fixed.rounds, "arcs_before": size["arcs"],
        }  # fmt: skip
        if fixed.model is None:  # the LP bound alone: nothing is cheaper than the incumbent
            details["proof"] = "the LP bound after reduced-cost fixing exceeds every cheaper plan"
            return Plan(
                method, inc_seq, U, "optimal", U, time.perf_counter() - t0,
                {**m.size(), **details},
            )  # fmt: skip
        m = fixed.model
    prob, x, _ = _problem(m)
    limit = max(0.5, time_limit - (time.perf_counter() - t0))
    if solver == "highs":
        # zero gaps: "optimal" means proven; HiGHS's presolve costs more than it saves here
        opts: dict = {"time_limit": limit, "mip_rel_gap": 0.0, "mip_abs_gap": 0.0}
        opts["presolve"] = "off"
    else:
        # misc/catchctrlc off: Ctrl-C is Python's (SCIP would swallow it as an error)
        opts = {"scip_params": {"limits/time": limit, "limits/gap": 0.0, "limits/absgap": 0.0,
                                "misc/catchctrlc": False}}  # fmt: skip
    try:
        with warnings.catch_warnings():  # a time-limit stop is reported by the status below
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=SOLVERS[solver], verbose=verbose, **opts)
    except cp.error.SolverError as exc:
        raise PlannerError(f"the flow MILP failed in {solver}: {exc}") from None
    bound = _dual_bound(prob, solver)
    details = {**m.size(), "solver_status": prob.status, "dual_bound": bound, **details}
    if x.value is None:
        if inc_seq is not None and prob.status == cp.INFEASIBLE:
            details["proof"] = "the reduced MILP has no solution: nothing is cheaper"
            return Plan(method, inc_seq, U, "optimal", U, time.perf_counter() - t0, details)
        lb = None
        if bound is not None and np.isfinite(bound):
            lb = max(0.0, min(U, bound - _slack(m, abs(bound))))
        seq0, cost0 = (inc_seq, U) if inc_seq is not None else ([g.start], float("inf"))
        return Plan(
            method, seq0, cost0, "time_limit", lb, time.perf_counter() - t0,
            {**details, "stop": f"no integer solution within {time_limit:g} s (wall clock)"},
        )  # fmt: skip
    seq = _sequence(g, m, _walk(m, np.asarray(x.value)))
    if not covers_all(g, seq):  # pragma: no cover - defensive
        raise PlannerError("internal error: the flow MILP's walk does not measure every pair")
    cost = plan_cost(g, seq)
    proven = prob.status == "optimal"
    if bound is None or not np.isfinite(bound):
        bound = float(prob.value) if proven else None
    if inc_seq is not None and U <= cost:  # the reduced MILP found nothing cheaper
        seq, cost = inc_seq, U
        details["note"] = "the incumbent: the reduced MILP found nothing cheaper"
    lb = None if bound is None else max(0.0, min(cost, bound - _slack(m, cost)))
    if proven and lb is not None and cost - lb <= 1e-9 * max(1.0, cost):
        return Plan(method, seq, cost, "optimal", lb, time.perf_counter() - t0, details)
    return Plan(
        method, seq, cost, "time_limit", lb, time.perf_counter() - t0,
        {**details, "stop": f"solver status {prob.status} at {time_limit:g} s (wall clock)"},
    )  # fmt: skip


def _slack(m: FlowModel, scale: float) -> float:
    """How much cheaper than the backbone model's optimum a plan on G_k can be: each arc
    the backbone drops is replaced by a detour at most DETOUR_TOL dearer, nested at most
    once per configuration, so by DETOUR_TOL · nodes · the plan's cost at most."""
    return DETOUR_TOL * m.nodes * scale
