"""Branch-and-cut for the covering tour problem with PySCIPOpt (lazy connectivity cuts).

cvxpy has no lazy-constraint callbacks, so :func:`shapeverify.planners.exact.covering_tour_milp`
re-solves whole MILPs in rounds.  Here the same undirected formulation (see
:mod:`shapeverify.planners.exact`) is handed to SCIP once, and a constraint handler separates the
connectivity inequalities at every node of the branch-and-bound tree:

* the **source set** R is the start configuration (``root``), or, without a root, the
  smallest cover set (at least one of its nodes is on every tour; with ``partition``
  exactly one);
* **node cuts**  x(δ(S)) ≥ 2 y_i  for S ∩ R = ∅ and i ∈ S (a visited node outside R is
  joined to the visited part of R by two edge-disjoint paths);
* **cover cuts**  x(δ(S)) ≥ 2  for S ⊇ K_t, S ∩ R = ∅ (element t must be covered inside
  S, and the tour also visits R).  These make the relaxation much stronger than the
  node cuts alone: a fractional y spread over a cover set no longer escapes;
* for integer solutions without a root whose components all meet R, the pair cut
  x(δ(S)) ≥ 2 (y_i + y_j − 1), i ∈ S, j ∉ S.
* on a TSP (every node its own cover set, so every y_i = 1) also **blossom
  (2-matching) inequalities** x(δ(H)) − 2 x(T) ≥ 1 − |T|, by the heuristic of Padberg
  and Hong (handles: components of the fractional edges; teeth: their crossing edges
  with x_e > 1/2, odd and disjoint) — with them pr76 is proven in about 35 s, where the
  subtour cuts alone left a 1.1 % gap at 60 s.

Fractional separation is exact for the first two families: one maximum flow from R to
each candidate node i (to each cover set K_t) in the support graph with capacities x_e
(``scipy.sparse.csgraph.maximum_flow`` on integer capacities, the violation re-checked in
floating point).  Each cut enters the LP in the sparser of two equivalent forms: over
δ(S), or, by the degree equations, x(E(S)) − y(S) + ½ Σ a_i y_i ≤ −c/2 over the edges
inside S.  A primal heuristic rounds the LP's y, repairs the cover and orders the
chosen nodes by nearest neighbour + 2-opt.  SCIP's status decides the verdict: only
``optimal`` is reported as optimal; at the time limit the best tour and SCIP's dual
bound are returned.

Size: the SCIP constraint handler and primal heuristic are closures over one model's
variables, and the separator (subtour, cover and blossom cuts) is their only client.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sps
from scipy.sparse.csgraph import breadth_first_order, connected_components, maximum_flow

from .errors import PlannerError

_SCALE = 1_000_000  # integer capacities for maximum_flow: x_e rounded to 1e-6
_EPS = 1e-6


def _import_scip():  # type: ignore[no-untyped-def]
    try:
        import pyscipopt
    except ImportError as exc:  # pragma: no cover - pyscipopt is a core dependency
        raise PlannerError(
            "branch-and-cut needs PySCIPOpt: python3 -m pip install pyscipopt"
        ) from exc
    return pyscipopt


class _Best:
    """The best tour the primal heuristic (or the warm start) has found."""

    def __init__(self) -> None:
        self.order: list[int] | None = None
        self.cost: float = float("inf")


class _Separator:
    """Exact separation of node and cover cuts on the support graph of an LP point."""

    def __init__(
        self,
        n: int,
        iu: np.ndarray,
        ju: np.ndarray,
        covers: list[list[int]],
        source: list[int],
        rooted: bool,
    ) -> None:
        self.n, self.iu, self.ju = n, iu, ju
        # every node on the tour (a TSP: each node its own cover set): then the degree
        # equations are x(δ(v)) = 2 for all v and the blossom inequalities are valid
        self.tsp = sorted(int(K[0]) for K in covers if len(K) == 1) == list(range(n)) and all(
            len(K) == 1 for K in covers
        )
        self.covers = [np.asarray(K, dtype=np.int64) for K in covers]
        self.source = np.asarray(source, dtype=np.int64)
        self.in_source = np.zeros(n, dtype=bool)
        self.in_source[self.source] = True
        self.rooted = rooted
        # cover sets that meet R give no cover cut (S ∩ R = ∅ would exclude them)
        self.cover_targets = [t for t, K in enumerate(self.covers) if not self.in_source[K].any()]
        # a node that is a cover set on its own is separated with its (stronger) cover cut
        self.singleton = np.zeros(n, dtype=bool)
        for t in self.cover_targets:
            if len(self.covers[t]) == 1:
                self.singleton[self.covers[t][0]] = True

    def delta(self, S: np.ndarray) -> np.ndarray:
        """Indices of the edges with exactly one end in the boolean node mask S."""
        return np.nonzero(S[self.iu] != S[self.ju])[0]

    def _network(self, xv: np.ndarray, support: np.ndarray) -> tuple[sps.csr_matrix, np.ndarray]:
        """The flow network of an LP point, built once per separation round.

        Nodes 0..n−1, a super source s = n joined to R, a super sink t = n+1 joined to
        every node by an arc of capacity 0 (``_flow_cut`` opens the target's arcs in
        place).  Capacities are x_e scaled to integers (``maximum_flow`` needs int32).
        """
        n = self.n
        s, t = n, n + 1
        scale = min(_SCALE, 2**29 // (4 * n + 4))
        cap = np.floor(xv[support] * scale).astype(np.int64)
        a, b = self.iu[support], self.ju[support]
        nodes = np.arange(n)
        rows = np.concatenate([a, b, np.full(len(self.source), s), nodes])
        cols = np.concatenate([b, a, self.source, np.full(n, t)])
        vals = np.concatenate([cap, cap, np.full(len(self.source), 2**30), np.zeros(n, np.int64)])
        G = sps.csr_matrix((vals.astype(np.int32), (rows, cols)), shape=(n + 2, n + 2))
        G.sum_duplicates()
        row_of = np.repeat(np.arange(n + 2), np.diff(G.indptr))
        at_sink = np.nonzero(G.indices == t)[0]
        sinkpos = np.empty(n, dtype=np.int64)
        sinkpos[row_of[at_sink]] = at_sink
        self._scale = scale
        return G, sinkpos

    def _flow_cut(
        self, net: tuple[sps.csr_matrix, np.ndarray], target: np.ndarray, need: float
    ) -> tuple[float, np.ndarray | None]:
        """Minimum cut between R and ``target`` (both contracted): its value, and the
        sink side mask when the value is below ``need`` (else None: no cut to add)."""
        G, sinkpos = net
        n = self.n
        G.data[sinkpos] = 0
        G.data[sinkpos[target]] = 2**30
        res = maximum_flow(G, n, n + 1)
        value = res.flow_value / self._scale
        if value >= need - 1e-4:
            return value, None
        resid = G - res.flow  # residual capacities (reverse arcs included)
        resid.data[resid.data < 0] = 0
        resid.eliminate_zeros()
        reach = breadth_first_order(resid, n, directed=True, return_predecessors=False)
        sink = np.ones(n + 2, dtype=bool)
        sink[reach] = False
        return value, sink[:n]

    def separate(
        self, xv: np.ndarray, yv: np.ndarray, max_cuts: int = 60
    ) -> list[tuple[np.ndarray, dict[int, float], float]]:
        """Violated cuts as (node mask S, y coefficients a, constant c) standing for
        x(δ(S)) − Σ a_i y_i ≥ c: components of the support graph first, then one maximum
        flow per cover set and per visited node (most violated node of each cut)."""
        cuts: list[tuple[np.ndarray, dict[int, float], float]] = []
        seen: set[bytes] = set()
        support = np.nonzero(xv > _EPS)[0]

        def add(S: np.ndarray, ycoef: dict[int, float], const: float) -> None:
            key = S.tobytes() + repr(sorted(ycoef)).encode()
            if key in seen:
                return
            d = self.delta(S)
            lhs = float(xv[d].sum()) - sum(a * yv[i] for i, a in ycoef.items())
            if lhs < const - 1e-4:
                seen.add(key)
                cuts.append((S, ycoef, const))

        # cheap first: connected components of the support graph
        gr = sps.csr_matrix(
            (np.ones(len(support)), (self.iu[support], self.ju[support])), shape=(self.n, self.n)
        )
        ncomp, lab = connected_components(gr, directed=False)
        if ncomp > 1:
            src_labels = set(lab[self.source].tolist())
            for c in range(ncomp):
                if c in src_labels:
                    continue
                S = lab == c
                if yv[S].max(initial=0.0) <= _EPS:
                    continue
                i = int(np.argmax(np.where(S, yv, -1.0)))
                add(S, {i: 2.0}, 0.0)
                for t in self.cover_targets:
                    if S[self.covers[t]].all():
                        add(S, {}, 2.0)
                        break
            if cuts:
                return cuts[:max_cuts]
        # exact: a maximum flow per cover set and per visited node outside R
        net = self._network(xv, support)
        for t in self.cover_targets:
            _, S = self._flow_cut(net, self.covers[t], 2.0)
            if S is not None:
                add(S, {}, 2.0)
            if len(cuts) >= max_cuts:
                return cuts
        order = np.argsort(-yv)
        done = np.zeros(self.n, dtype=bool)
        for i in order:
            if yv[i] <= 1e-3 or len(cuts) >= max_cuts:
                break
            if self.in_source[i] or done[i] or self.singleton[i]:
                continue
            _, S = self._flow_cut(net, np.array([i]), 2.0 * yv[i])
            if S is not None:
                j = int(np.argmax(np.where(S, yv, -1.0)))
                add(S, {j: 2.0}, 0.0)
                done |= S & (yv <= yv[i] + 1e-9)  # nodes behind the same cut
        if self.tsp and len(cuts) < max_cuts:
            cuts.extend(self.blossoms(xv, max_cuts - len(cuts)))
        return cuts

    def blossoms(self, xv: np.ndarray, max_cuts: int = 60) -> list[tuple]:
        """Violated blossom (2-matching) inequalities of a TSP point, by the heuristic of
        Padberg and Hong: each handle H is a connected component of the fractional edges
        (0 < x_e < 1) and its teeth T are the edges of δ(H) with x_e > 1/2 (then also with
        x_e = 1 only); with |T| odd and ≥ 3 and the teeth pairwise disjoint,

            x(E(H)) + x(T) ≤ |H| + (|T| − 1)/2  ⟺  x(δ(H)) − 2 x(T) ≥ 1 − |T|

        by the degree equations.  Returned as (H, {}, 1 − |T|, T): the rows are added over
        δ(H) with coefficient −1 on the teeth."""
        eps = 1e-6
        frac = np.nonzero((xv > eps) & (xv < 1 - eps))[0]
        if not len(frac):
            return []
        gr = sps.csr_matrix(
            (np.ones(len(frac)), (self.iu[frac], self.ju[frac])), shape=(self.n, self.n)
        )
        ncomp, lab = connected_components(gr, directed=False)
        sizes = np.bincount(lab, minlength=ncomp)
        out: list[tuple] = []
        for c in range(ncomp):
            if sizes[c] < 2 or len(out) >= max_cuts:
                continue
            H = lab == c
            d = self.delta(H)
            for thresh in (0.5, 1 - eps):
                teeth = d[xv[d] > thresh]
                ends = np.concatenate([self.iu[teeth], self.ju[teeth]])
                if len(teeth) < 3 or len(teeth) % 2 == 0 or len(np.unique(ends)) != len(ends):
                    continue
                lhs = float(xv[d].sum() - 2 * xv[teeth].sum())
                if lhs < 1 - len(teeth) - 1e-4:
                    out.append((H, {}, 1.0 - len(teeth), teeth))
                    break
        return out

    def integer_cuts(
        self, xv: np.ndarray, yv: np.ndarray
    ) -> list[tuple[np.ndarray, dict[int, float], float]]:
        """Cuts for an integral point whose visited nodes are not one cycle (else [])."""
        chosen = yv > 0.5
        sel = np.nonzero(xv > 0.5)[0]
        gr = sps.csr_matrix(
            (np.ones(len(sel)), (self.iu[sel], self.ju[sel])), shape=(self.n, self.n)
        )
        _, lab = connected_components(gr, directed=False)
        labels = sorted(set(lab[chosen].tolist()))
        if len(labels) <= 1:
            return []
        cuts: list[tuple[np.ndarray, dict[int, float], float]] = []
        for c in labels:
            S = lab == c
            if self.rooted and S[self.source].any():
                continue
            i = int(np.nonzero(S & chosen)[0][0])
            if not S[self.source].any():
                cuts.append((S, {i: 2.0}, 0.0))
            else:
                j = int(np.nonzero(~S & chosen)[0][0])
                cuts.append((S, {i: 2.0, j: 2.0}, -2.0))
        return cuts


def covering_tour_bc(
    C: np.ndarray,
    covers: list[list[int]],
    *,
    root: int | None = None,
    time_limit: float = 60.0,
    warm_order: list[int] | None = None,
    force_edges: list[tuple[int, int]] | None = None,
    partition: bool = False,
    verbose: bool = False,
    seed: int = 0,
    scip_params: dict[str, float | int | bool | str] | None = None,
):  # type: ignore[no-untyped-def]
    """Solve the covering tour problem by branch-and-cut in SCIP (module docstring).

    Returns a :class:`shapeverify.planners.exact.TourResult`; ``status`` is ``optimal`` only when
    SCIP proved it, else ``time_limit`` (best tour kept, SCIP's dual bound reported).
    ``scip_params`` are passed to SCIP's ``setParam`` (e.g. ``{"limits/gap": 0.01}``).
    """
    from .tours import TourResult, patch_tour, tour_cost
    from .tours import tour_from_edges as _tour_from_edges

    scip = _import_scip()
    t0 = time.perf_counter()
    C = np.asarray(C, dtype=float)
    n = C.shape[0]
    for t, K in enumerate(covers):
        if not K:
            raise PlannerError(f"element {t} can be covered by no node: the instance is infeasible")

    def feasible_order(order: list[int]) -> bool:
        s = set(order)
        if root is not None and root not in s:
            return False
        if partition:
            return all(len(s.intersection(K)) == 1 for K in covers)
        return all(s.intersection(K) for K in covers)

    # tours of one or two nodes (a → b → a uses its edge twice) are enumerated; the
    # model below, with binary edges, holds the tours of three or more nodes
    forced_nodes = {v for e in force_edges or [] for v in e}
    small: tuple[list[int], float] | None = None
    if root is not None:
        cand_sets = [[root]] + [[root, j] for j in range(n) if j != root]
    else:
        cand_sets = [[i] for i in range(n)] + [[i, j] for i in range(n) for j in range(i + 1, n)]
    for S in cand_sets:
        if not forced_nodes <= set(S) or not feasible_order(S):
            continue
        c0 = tour_cost(C, S)
        if small is None or c0 < small[1] - 1e-12:
            small = (sorted(S, key=lambda v: v != root), c0)
    if n < 3:
        if small is None:
            raise PlannerError("no tour covers every element")
        return TourResult(
            small[0], small[1], "optimal", small[1], 0, 0, time.perf_counter() - t0, ["enumerated"]
        )
    iu, ju = np.triu_indices(n, 1)
    m = len(iu)
    eidx = {(int(a), int(b)): e for e, (a, b) in enumerate(zip(iu, ju, strict=True))}
    source = [root] if root is not None else list(min(covers, key=lambda K: len(list(K))))
    sep = _Separator(n, iu, ju, covers, source, rooted=root is not None)
    forced = {eidx[(min(a, b), max(a, b))] for a, b in force_edges or []}

    model = scip.Model("covering_tour")
    if not verbose:
        model.hideOutput()
    model.setParam("limits/time", max(time_limit, 0.1))
    model.setParam("randomization/randomseedshift", seed)
    model.setParam("display/freq", 1000)
    for key, val in (scip_params or {}).items():
        try:
            model.setParam(key, val)
        except (KeyError, LookupError, ValueError) as exc:
            raise PlannerError(f"SCIP parameter {key!r} = {val!r} was refused: {exc}") from exc
    x = [
        model.addVar(vtype="B", lb=1 if e in forced else 0, ub=1, obj=float(C[iu[e], ju[e]]))
        for e in range(m)
    ]
    y = [model.addVar(vtype="B", lb=1 if i == root else 0, ub=1) for i in range(n)]
    inc: list[list[int]] = [[] for _ in range(n)]
    for e in range(m):
        inc[iu[e]].append(e)
        inc[ju[e]].append(e)
    for i in range(n):
        model.addCons(scip.quicksum(x[e] for e in inc[i]) == 2 * y[i])
    for K in covers:
        if partition:
            model.addCons(scip.quicksum(y[i] for i in K) == 1)
        else:
            model.addCons(scip.quicksum(y[i] for i in K) >= 1)
    stats = {"cuts": 0, "sepa_rounds": 0, "heur_tours": 0}
    best = _Best()

    path_end = None  # the dummy of an open path, next to the root
    if force_edges and root is not None:
        a, b = force_edges[0]
        path_end = b if a == root else a

    def patch(chosen: list[int]) -> list[int]:
        return patch_tour(C, chosen, root if root is not None else min(chosen), path_end)

    def order_to_values(order: list[int]) -> tuple[np.ndarray, np.ndarray]:
        xv, yv = np.zeros(m), np.zeros(n)
        yv[order] = 1.0
        for a, b in zip(order, order[1:] + order[:1], strict=True):
            xv[eidx[(min(a, b), max(a, b))]] = 1.0
        return xv, yv

    class Connectivity(scip.Conshdlr):  # type: ignore[misc, name-defined]
        def _vals(self, sol) -> tuple[np.ndarray, np.ndarray]:  # type: ignore[no-untyped-def]
            g = self.model.getSolVal
            return (
                np.array([g(sol, v) for v in x]),
                np.array([g(sol, v) for v in y]),
            )

        def _add_rows(self, cuts) -> bool:  # type: ignore[no-untyped-def]
            infeasible = False
            for cut in cuts:
                S, ycoef, const = cut[:3]
                teeth = set(cut[3].tolist()) if len(cut) > 3 else set()
                inner = np.nonzero(S[iu] & S[ju])[0]
                cross = sep.delta(S)
                self_cut = not teeth and len(inner) + int(S.sum()) < len(cross)
                if self_cut:  # x(E(S)) − y(S) + Σ a_i/2 y_i ≤ −c/2, by the degree equations
                    row = self.model.createEmptyRowUnspec(
                        "conn", lhs=None, rhs=-const / 2, local=False, removable=True
                    )
                    self.model.cacheRowExtensions(row)
                    for e in inner:
                        self.model.addVarToRow(row, x[e], 1.0)
                    coef = dict.fromkeys(np.nonzero(S)[0].tolist(), -1.0)
                    for i, a in ycoef.items():
                        coef[i] = coef.get(i, 0.0) + a / 2
                    for i, a in coef.items():
                        if a != 0.0:
                            self.model.addVarToRow(row, y[i], a)
                else:  # x(δ(S)) − Σ a_i y_i ≥ c
                    row = self.model.createEmptyRowUnspec(
                        "conn", lhs=const, rhs=None, local=False, removable=True
                    )
                    self.model.cacheRowExtensions(row)
                    for e in cross:  # a blossom's teeth: −1 (x(δ(H)) − 2 x(T) ≥ 1 − |T|)
                        self.model.addVarToRow(row, x[e], -1.0 if int(e) in teeth else 1.0)
                    for i, a in ycoef.items():
                        self.model.addVarToRow(row, y[i], -a)
                self.model.flushRowExtensions(row)
                infeasible |= bool(self.model.addCut(row, forcecut=True))
                stats["cuts"] += 1
            return infeasible

        def conscheck(
            self, constraints, solution, checkintegrality, checklprows, printreason, completely
        ):  # type: ignore[no-untyped-def]
            xv, yv = self._vals(solution)
            if sep.integer_cuts(np.round(xv), np.round(yv)):
                return {"result": scip.SCIP_RESULT.INFEASIBLE}
            return {"result": scip.SCIP_RESULT.FEASIBLE}

        def _cut_result(self, cuts, none_found):  # type: ignore[no-untyped-def]
            """Add the cuts; SCIP's result: ``none_found`` if there are none."""
            if not cuts:
                return {"result": none_found}
            if self._add_rows(cuts):
                return {"result": scip.SCIP_RESULT.CUTOFF}
            return {"result": scip.SCIP_RESULT.SEPARATED}

        def consenfolp(self, constraints, nusefulconss, solinfeasible):  # type: ignore[no-untyped-def]
            xv, yv = self._vals(None)
            cuts = sep.integer_cuts(np.round(xv), np.round(yv))
            return self._cut_result(cuts, scip.SCIP_RESULT.FEASIBLE)

        def consenfops(self, constraints, nusefulconss, solinfeasible, objinfeasible):  # type: ignore[no-untyped-def]
            xv, yv = self._vals(None)
            if sep.integer_cuts(np.round(xv), np.round(yv)):
                return {"result": scip.SCIP_RESULT.SOLVELP}
            return {"result": scip.SCIP_RESULT.FEASIBLE}

        def conssepalp(self, constraints, nusefulconss):  # type: ignore[no-untyped-def]
            xv, yv = self._vals(None)
            stats["sepa_rounds"] += 1
            return self._cut_result(sep.separate(xv, yv), scip.SCIP_RESULT.DIDNOTFIND)

        def conslock(self, constraint, locktype, nlockspos, nlocksneg):  # type: ignore[no-untyped-def]
            both = nlockspos + nlocksneg
            for v in x:
                self.model.addVarLocksType(v, locktype, both, both)
            for v in y:
                self.model.addVarLocksType(v, locktype, both, both)

    class RoundTour(scip.Heur):  # type: ignore[misc, name-defined]
        def heurexec(self, heurtiming, nodeinfeasible):  # type: ignore[no-untyped-def]
            if self.model.getLPSolstat() != scip.SCIP_LPSOLSTAT.OPTIMAL:
                return {"result": scip.SCIP_RESULT.DIDNOTRUN}
            yv = np.array([self.model.getSolVal(None, v) for v in y])
            chosen = set(np.nonzero(yv > 0.5)[0].tolist())
            if root is not None:
                chosen.add(root)
            if force_edges:
                for a, b in force_edges:
                    chosen |= {a, b}
            for K in covers:
                if partition:
                    inK = [i for i in K if i in chosen]
                    if len(inK) != 1:
                        keep = max(K, key=lambda i: yv[i])
                        chosen -= set(K)
                        chosen.add(keep)
                elif not chosen.intersection(K):
                    chosen.add(max(K, key=lambda i: yv[i]))
            order = patch(sorted(chosen))
            if len(order) < 3 or not feasible_order(order):
                return {"result": scip.SCIP_RESULT.DIDNOTFIND}
            cost = tour_cost(C, order)
            stats["heur_tours"] += 1
            if cost >= best.cost - 1e-9:
                return {"result": scip.SCIP_RESULT.DIDNOTFIND}
            best.order, best.cost = order, cost
            sol = self.model.createSol(self)
            xv, yv2 = order_to_values(order)
            for e in np.nonzero(xv)[0]:
                self.model.setSolVal(sol, x[e], float(xv[e]))
            for i in np.nonzero(yv2)[0]:
                self.model.setSolVal(sol, y[i], 1.0)
            ok = self.model.trySol(sol, printreason=False)
            return {"result": scip.SCIP_RESULT.FOUNDSOL if ok else scip.SCIP_RESULT.DIDNOTFIND}

    hdlr = Connectivity()
    model.includeConshdlr(
        hdlr,
        "connectivity",
        "covering-tour connectivity cuts",
        sepapriority=1_000_000,
        enfopriority=-1_000_000,
        chckpriority=-1_000_000,
        sepafreq=1,
        eagerfreq=-1,
        needscons=True,
    )
    cons = model.createCons(hdlr, "connectivity", modifiable=False)
    model.addPyCons(cons)
    heur = RoundTour()
    model.includeHeur(
        heur,
        "roundtour",
        "round LP y, NN + 2-opt",
        "Y",
        priority=10_000,
        freq=1,
        maxdepth=-1,
        timingmask=scip.SCIP_HEURTIMING.AFTERLPNODE,
    )

    if not warm_order:  # a first tour: a greedy cover, ordered by nearest neighbour + 2-opt
        chosen: list[int] = [root] if root is not None else []
        chosen += [v for v in forced_nodes if v not in chosen]
        for K in sorted(covers, key=len):
            if set(K).intersection(chosen):
                continue
            ref = chosen or list(K)
            chosen.append(min(K, key=lambda i: (min(C[i, j] for j in ref), i)))
        if len(chosen) >= 3:
            warm_order = patch(sorted(chosen))
    if small is not None:  # the model only needs to find tours cheaper than this one
        model.setObjlimit(small[1])
    if warm_order and len(warm_order) >= 3:
        if feasible_order(list(warm_order)) and tour_cost(C, list(warm_order)) < (
            small[1] if small is not None else np.inf
        ):
            sol = model.createSol()
            xv, yv = order_to_values(list(warm_order))
            for e_ in np.nonzero(xv)[0].tolist():
                model.setSolVal(sol, x[e_], float(xv[e_]))
            for i in range(n):
                model.setSolVal(sol, y[i], float(yv[i]))
            model.addSol(sol)
            best.order, best.cost = list(warm_order), tour_cost(C, list(warm_order))

    model.setPresolve(scip.SCIP_PARAMSETTING.OFF)  # keep variables untouched for the callbacks
    # the time limit covers building the model too (SCIP's clock starts at its solve)
    model.setParam("limits/time", max(time_limit - (time.perf_counter() - t0), 0.1))
    model.optimize()
    status = model.getStatus()
    if status == "userinterrupt":  # SCIP caught Ctrl-C and stopped: the interrupt goes on
        raise KeyboardInterrupt
    lb = float(model.getDualbound())
    if model.isInfinity(abs(lb)):  # SCIP's ±1e20: no bound, not a number to report
        lb = float("-inf")
    sols = model.getSols()
    order: list[int] | None = None
    cost = float("inf")
    if sols:
        bs = model.getBestSol()
        xv = np.round(np.array([model.getSolVal(bs, v) for v in x]))
        yv = np.round(np.array([model.getSolVal(bs, v) for v in y]))
        if not sep.integer_cuts(xv, yv):
            order = _tour_from_edges(xv, iu, ju, np.nonzero(yv > 0.5)[0].tolist(), root)
            cost = tour_cost(C, order)
    if best.order is not None and best.cost < cost - 1e-9:
        order, cost = best.order, best.cost
    if small is not None and small[1] <= cost + 1e-12:
        order, cost = small[0], small[1]
        if status == "infeasible":  # no tour of three or more nodes beats it
            status = "optimal"
            lb = cost
        else:
            lb = min(lb, cost)
    secs = time.perf_counter() - t0
    log = [
        f"SCIP {model.version()} status {status}, {model.getNNodes()} nodes, "
        f"{stats['cuts']} cuts in {stats['sepa_rounds']} separation rounds"
    ]
    if order is None:
        return TourResult(
            [],
            np.inf,
            "time_limit" if status == "timelimit" else "failed",
            lb if np.isfinite(lb) else None,
            0,
            stats["cuts"],
            secs,
            log,
        )
    verdict = "optimal" if status == "optimal" else "time_limit"
    if verdict == "optimal" and cost > lb + 1e-6 * max(1.0, abs(lb)):
        verdict = "time_limit"  # never claim optimal without the matching bound
    if verdict == "optimal":
        lb = cost
    if root is not None and order[0] != root:
        k = order.index(root)
        order = order[k:] + order[:k]
    return TourResult(
        order,
        cost,
        verdict,
        lb if np.isfinite(lb) else None,
        int(model.getNNodes()),
        stats["cuts"],
        secs,
        log,
    )
