"""Pair flows: layered commodities that make one walk of the flow MILP measure two pairs.

The flow model of :mod:`shapeverify.planners.milp_flow` sends one unit per pair t from the start to
its covers K_t.  Its LP can be a convex combination of walks of which none measures every
pair: on MOUT roadmaps (Sec. 3.1.3) the root LP is typically x = ½ on two walks, one
through K_t and one through K_u, each carrying half of both commodities where they merge
(the LP gap of 3–4 % that HiGHS then closes by branching).

A *pair flow* for (t, u) is one unit of flow over G_k in three layers — nothing of
{t, u} measured yet (0), t measured (1), u measured (2) — that ends where the second of
the two is measured.  Its arcs change layer at the covers: an arc into K_t leaves layer 0
for layer 1 (or ends, in layer 2 or when the head is also in K_u).  With

    Σ_ℓ g_{a,ℓ} ≤ x_a          for every arc a,

the flow's paths each pass K_t *and* K_u, so the fractional walks must measure both on
the same path.  Valid: an optimal walk uses each arc at most once (the flow model's
``x_a ≤ 1`` argument), so its prefix up to the second of the two pairs is a trail from the
start, which carries the unit in one layer per arc.  The prefix may pass the start again
after the first pair (layers 1 and 2 may enter it); in layer 0 it may not (cut the prefix
at its last visit to the start before it measures anything of the two), nor does any
layer use the dummy end of an open path (the prefix ends before the walk does).  A pair
flow implies both pairs' cut inequalities, so their single commodities are dropped.

Which pairs: the most violated ones on the root LP (:func:`separate`), each checked by
a max-flow LP over the layered graph with capacities x*.  On MOUT |L1| = 14 one pair
flow closes the whole root gap (LP 317.24 → 330.43, the optimum).

**Sets of more pairs.**  The same construction holds for any set P of pairs: one layer
per subset of P measured so far (2^|P| − 1 of them, the full set ends the flow), an arc
allowed in layer σ when its tail measures nothing of P outside σ, and entering layer
σ ∪ (the head's pairs of P).  For |P| = 2 these are the three layers above, numbered
alike.  Triples matter where every pair of pairs is satisfied: on the geometric roadmap of
12 nodes (seed 12) the root LP (265.64, optimum 268.96) is a mixture of walks in fifths
whose pair flows all carry ≥ 0.8 but whose worst triples carry 0.6
(:func:`shapeverify.planners.milp_flow.flow_milp` separates them in rounds).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sps

from .lp_form import LinearForm, run_lp

if TYPE_CHECKING:  # pragma: no cover
    from .milp_flow import FlowModel

#: a pair is added when its max flow on the root LP is at most this (1 means satisfied)
VIOLATION = 0.75
#: at most this many pair flows per model (each adds about 3 × arcs columns)
MAX_PAIRS = 2
#: separate only when the commodities make at most this many candidate pairs (work bound)
MAX_CANDIDATES = 300
#: the root LP's work budget for separation: interior-point iterations
ROOT_IPM_ITERATIONS = 400
_DONE = -1


@dataclass
class Layered:
    """The columns of one set flow: column j is arc ``arc[j]`` in some layer ℓ; it
    leaves state ``out_row[j]`` = ℓ·N + tail and enters ``in_row[j]`` (a state ℓ'·N + v),
    or ends the flow (``in_row[j] == -1``); ``layers`` states per node."""

    arc: np.ndarray
    out_row: np.ndarray
    in_row: np.ndarray
    nodes: int
    layers: int = 3


def layered(m: FlowModel, *P: int) -> Layered:
    """The layered graph of the flow for a set of pairs (module docstring).

    Parameters
    ----------
    m : FlowModel
        The flow model (:func:`shapeverify.planners.milp_flow.build_model`).
    *P : int
        Two or more pairs, as indices into ``m.covers``.

    Returns
    -------
    Layered
        One column per (arc, layer) the flow may use: layer σ (a bit mask over ``P``, the
        pairs measured) allows no dummy arc, no arc out of a configuration that measures
        a pair of P outside σ, and in layer 0 none into the start.  For two pairs (t, u):
        in layer 0 no arc out of K_t ∪ K_u, in layer 1 (t measured) none out of K_u, in
        layer 2 none out of K_t."""
    if len(P) < 2 or len(set(P)) != len(P):
        raise ValueError(f"a set flow needs two or more distinct pairs, got {P}")
    N = m.nodes
    memb = np.zeros(N, dtype=np.int64)  # which pairs of P each node measures
    for i, t in enumerate(P):
        memb[m.covers[t]] |= 1 << i
    full = (1 << len(P)) - 1
    tail, head = m.tail, m.head
    base = np.ones(len(tail), dtype=bool)
    if m.dummy is not None:
        base &= (tail != m.dummy) & (head != m.dummy)
    arcs, outs, ins = [], [], []
    for ell in range(full):
        ok = base & ((memb[tail] & ~ell) == 0)
        if ell == 0:
            ok &= head != m.root
        idx = np.nonzero(ok)[0]
        to = ell | memb[head[idx]]
        arcs.append(idx)
        outs.append(ell * N + tail[idx])
        ins.append(np.where(to == full, _DONE, to * N + head[idx]))
    return Layered(np.concatenate(arcs), np.concatenate(outs), np.concatenate(ins), N, full)


def _conservation(lay: Layered) -> sps.csr_matrix:
    """out − in per state (layers · N rows) over the set flow's columns."""
    n = len(lay.arc)
    cols = np.arange(n)
    inner = lay.in_row != _DONE
    rows = np.r_[lay.out_row, lay.in_row[inner]]
    vals = np.r_[np.ones(n), -np.ones(int(inner.sum()))]
    shape = (lay.layers * lay.nodes, n)
    return sps.csr_matrix((vals, (rows, np.r_[cols, cols[inner]])), shape=shape)


def _bundles(lay: Layered) -> tuple[np.ndarray, sps.csr_matrix]:
    """The arcs the set flow uses, and the matrix summing its columns per arc (the left
    side of Σ_ℓ g_{a,ℓ} ≤ x_a, one row per arc used)."""
    used = np.unique(lay.arc)
    n = len(lay.arc)
    rows = np.searchsorted(used, lay.arc)
    return used, sps.csr_matrix((np.ones(n), (rows, np.arange(n))), shape=(len(used), n))


def pair_rows(
    m: FlowModel, n_arcs: int
) -> tuple[sps.csr_matrix, sps.csr_matrix, np.ndarray, np.ndarray]:
    """The rows of ``m.pairs``' flows: (matrix over x, matrix over the pair-flow columns,
    lo, hi).  Per pair: out − in = [state = (start, 0)] for every state (the unit ends
    where its column says so), and Σ_ℓ g_{a,ℓ} − x_a ≤ 0 for every arc it uses."""
    xs, gs, los, his = [], [], [], []
    for P in m.pairs:
        lay = layered(m, *P)
        cons = _conservation(lay)
        src = np.zeros(lay.layers * lay.nodes)
        src[m.root] = 1.0  # (start, layer 0)
        used, cap_g = _bundles(lay)
        cap_x = sps.csr_matrix(
            (-np.ones(len(used)), (np.arange(len(used)), used)), shape=(len(used), n_arcs)
        )
        xs.append(sps.vstack([sps.csr_matrix((lay.layers * lay.nodes, n_arcs)), cap_x]))
        gs.append(sps.vstack([cons, cap_g]))
        los += [src, np.full(len(used), -np.inf)]
        his += [src, np.zeros(len(used))]
    if not xs:
        empty = sps.csr_matrix((0, n_arcs))
        return empty, sps.csr_matrix((0, 0)), np.zeros(0), np.zeros(0)
    return (
        sps.vstack(xs, format="csr"),
        sps.block_diag(gs, format="csr"),
        np.concatenate(los),
        np.concatenate(his),
    )


def max_flow(m: FlowModel, x: np.ndarray, *P: int) -> float:
    """The most flow a set flow for the pairs ``P`` can carry under the arc capacities ``x``.

    Parameters
    ----------
    m : FlowModel
        The flow model.
    x : numpy.ndarray
        A value of the arc variables (the root LP's), one per arc of ``m``.
    *P : int
        Two or more pairs, as indices into ``m.covers``.

    Returns
    -------
    float
        In [0, 1]: 1 when x satisfies the pair flow's rows, less when it violates them
        (0.5 for two half-walks that each measure one of the pairs); 1 when the LP is not
        solved, so that nothing is added on it."""
    lay = layered(m, *P)
    keep = x[lay.arc] > 1e-9
    lay = Layered(lay.arc[keep], lay.out_row[keep], lay.in_row[keep], lay.nodes, lay.layers)
    n = len(lay.arc)
    if n == 0:
        return 0.0
    states = lay.layers * lay.nodes
    feed = sps.csr_matrix(([-1.0], ([m.root], [0])), shape=(states, 1))
    A_eq = sps.hstack([_conservation(lay), feed], format="csr")  # out − in − F·[start, 0] = 0
    used, cap = _bundles(lay)
    A_ub = sps.hstack([cap, sps.csr_matrix((len(used), 1))], format="csr")  # F: no capacity
    c = np.zeros(n + 1)
    c[-1] = -1.0
    return _max_flow_lp(c, A_eq, A_ub, np.clip(x[used], 0.0, None))


def _max_flow_lp(c: np.ndarray, A_eq: sps.spmatrix, A_ub: sps.spmatrix, b_ub: np.ndarray) -> float:
    """−min cᵀg over {A_eq g = 0, A_ub g ≤ b_ub, 0 ≤ g, g_F ≤ 1} (F the last column) by
    HiGHS's simplex through highspy (:func:`shapeverify.planners.lp_form.run_lp`; scipy's
    ``linprog`` wrapper cost three times the solve here: separation solves hundreds of
    these small LPs); 1 when it is not solved."""
    import highspy

    n, n_eq = A_eq.shape[1], A_eq.shape[0]
    upper = np.full(n, np.inf)
    upper[-1] = 1.0
    L = LinearForm(
        c, sps.vstack([A_eq, A_ub], format="csr"),
        np.r_[np.zeros(n_eq), np.full(len(b_ub), -np.inf)], np.r_[np.zeros(n_eq), b_ub],
        np.zeros(n), upper, 0, 0,
    )  # fmt: skip
    h = run_lp(L, 30.0)  # a guard: these solve in milliseconds
    if h.getModelStatus() != highspy.HighsModelStatus.kOptimal:
        return 1.0  # unsolved: add nothing
    return float(-h.getInfo().objective_function_value)


def candidates(m: FlowModel, size: int = 2) -> list[tuple[int, ...]]:
    """The sets of ``size`` pairs separation tries — over the pairs with a commodity or a
    set flow — or none when they are more than :data:`MAX_CANDIDATES` (a work bound, not
    a time one); sets already in ``m.pairs`` or inside one of them are left out."""
    have = [frozenset(P) for P in m.pairs]
    pool = sorted(set(m.commodities).union(*have))  # a set flow's pairs lost their commodity
    cand = [
        P for P in itertools.combinations(pool, size) if not any(frozenset(P) <= Q for Q in have)
    ]
    return cand if len(cand) <= MAX_CANDIDATES else []


def separate(
    m: FlowModel,
    x: np.ndarray,
    limit: int = MAX_PAIRS,
    violation: float = VIOLATION,
    sizes: tuple[int, ...] = (2,),
) -> list[tuple[float, tuple[int, ...]]]:
    """The sets of commodities whose set flows ``x`` violates most.

    Parameters
    ----------
    m : FlowModel
        The flow model; its commodities are the candidates, ``sizes`` at a time.
    x : numpy.ndarray
        The LP's arc values.
    limit : int
        At most this many sets are returned.
    violation : float
        A set is returned only when its :func:`max_flow` is at most this.
    sizes : tuple of int
        The set sizes tried (2: pairs of pairs, 3: triples).

    Returns
    -------
    list of (float, tuple of int)
        (max flow, pairs), most violated first, over :func:`candidates` (none of a size
        whose candidates are more than :data:`MAX_CANDIDATES`); ties in the order of the
        candidates, so the choice is deterministic."""
    if limit <= 0:
        return []
    found = []
    for size in sizes:
        for P in candidates(m, size):
            f = max_flow(m, x, *P)
            if f <= violation:
                found.append((f, P))
    found.sort(key=lambda fp: fp[0])  # stable: ties keep the candidates' order
    return found[:limit]
