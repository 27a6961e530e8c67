"""Pair flows: layered commodities that make one walk of the flow MILP measure two pairs.

The flow model of :mod:`planners.milp_flow` sends one unit per pair t from the start to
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
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sps
from scipy.optimize import linprog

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
    """The columns of one pair flow: column j is arc ``arc[j]`` in some layer ℓ; it
    leaves state ``out_row[j]`` = ℓ·N + tail and enters ``in_row[j]`` (a state ℓ'·N + v),
    or ends the flow (``in_row[j] == -1``)."""

    arc: np.ndarray
    out_row: np.ndarray
    in_row: np.ndarray
    nodes: int


def layered(m: FlowModel, t: int, u: int) -> Layered:
    """The layered graph of the pair flow for two pairs (module docstring).

    Parameters
    ----------
    m : FlowModel
        The flow model (:func:`planners.milp_flow.build_model`).
    t, u : int
        The two pairs, as indices into ``m.covers``.

    Returns
    -------
    Layered
        One column per (arc, layer) the flow may use: no dummy arc in any layer; in
        layer 0 no arc out of K_t ∪ K_u and none into the start; in layer 1 (t measured)
        none out of K_u, in layer 2 none out of K_t."""
    N = m.nodes
    in_t = np.zeros(N, dtype=bool)
    in_u = np.zeros(N, dtype=bool)
    in_t[m.covers[t]] = True
    in_u[m.covers[u]] = True
    tail, head = m.tail, m.head
    base = np.ones(len(tail), dtype=bool)
    if m.dummy is not None:
        base &= (tail != m.dummy) & (head != m.dummy)
    allowed = (
        base & ~in_t[tail] & ~in_u[tail] & (head != m.root),  # layer 0
        base & ~in_u[tail],  # layer 1: t measured, looking for u
        base & ~in_t[tail],  # layer 2: u measured, looking for t
    )
    nt, nu = in_t[head], in_u[head]
    nxt = (
        np.where(nt & nu, _DONE, np.where(nt, 1, np.where(nu, 2, 0))),
        np.where(nu, _DONE, 1),
        np.where(nt, _DONE, 2),
    )
    arcs, outs, ins = [], [], []
    for ell in range(3):
        idx = np.nonzero(allowed[ell])[0]
        to = nxt[ell][idx]
        arcs.append(idx)
        outs.append(ell * N + tail[idx])
        ins.append(np.where(to == _DONE, _DONE, to * N + head[idx]))
    return Layered(np.concatenate(arcs), np.concatenate(outs), np.concatenate(ins), N)


def _conservation(lay: Layered) -> sps.csr_matrix:
    """out − in per state (3N rows) over the pair flow's columns."""
    n = len(lay.arc)
    cols = np.arange(n)
    inner = lay.in_row != _DONE
    rows = np.r_[lay.out_row, lay.in_row[inner]]
    vals = np.r_[np.ones(n), -np.ones(int(inner.sum()))]
    return sps.csr_matrix((vals, (rows, np.r_[cols, cols[inner]])), shape=(3 * lay.nodes, n))


def _bundles(lay: Layered) -> tuple[np.ndarray, sps.csr_matrix]:
    """The arcs the pair flow uses, and the matrix summing its columns per arc (the left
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
    for t, u in m.pairs:
        lay = layered(m, t, u)
        cons = _conservation(lay)
        src = np.zeros(3 * lay.nodes)
        src[m.root] = 1.0  # (start, layer 0)
        used, cap_g = _bundles(lay)
        cap_x = sps.csr_matrix(
            (-np.ones(len(used)), (np.arange(len(used)), used)), shape=(len(used), n_arcs)
        )
        xs.append(sps.vstack([sps.csr_matrix((3 * lay.nodes, n_arcs)), cap_x]))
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


def max_flow(m: FlowModel, x: np.ndarray, t: int, u: int) -> float:
    """The most flow a pair flow for (t, u) can carry under the arc capacities ``x``.

    Parameters
    ----------
    m : FlowModel
        The flow model.
    x : numpy.ndarray
        A value of the arc variables (the root LP's), one per arc of ``m``.
    t, u : int
        The two pairs, as indices into ``m.covers``.

    Returns
    -------
    float
        In [0, 1]: 1 when x satisfies the pair flow's rows, less when it violates them
        (0.5 for two half-walks that each measure one of the pairs); 1 when the LP is not
        solved, so that nothing is added on it."""
    lay = layered(m, t, u)
    keep = x[lay.arc] > 1e-9
    lay = Layered(lay.arc[keep], lay.out_row[keep], lay.in_row[keep], lay.nodes)
    n = len(lay.arc)
    if n == 0:
        return 0.0
    feed = sps.csr_matrix(([-1.0], ([m.root], [0])), shape=(3 * lay.nodes, 1))
    A_eq = sps.hstack([_conservation(lay), feed], format="csr")  # out − in − F·[start, 0] = 0
    used, cap = _bundles(lay)
    A_ub = sps.hstack([cap, sps.csr_matrix((len(used), 1))], format="csr")  # F: no capacity
    c = np.zeros(n + 1)
    c[-1] = -1.0
    res = linprog(
        c, A_ub=A_ub, b_ub=np.clip(x[used], 0.0, None), A_eq=A_eq,
        b_eq=np.zeros(3 * lay.nodes), bounds=[(0, None)] * n + [(0, 1)], method="highs",
    )  # fmt: skip
    return float(-res.fun) if res.status == 0 else 1.0  # unsolved: add nothing


def candidates(m: FlowModel) -> list[tuple[int, int]]:
    """The pairs of commodities separation tries, or none when they are more than
    :data:`MAX_CANDIDATES` (a work bound, not a time one)."""
    q = m.commodities
    cand = [(q[i], q[j]) for i in range(len(q)) for j in range(i + 1, len(q))]
    return cand if len(cand) <= MAX_CANDIDATES else []


def separate(
    m: FlowModel, x: np.ndarray, limit: int = MAX_PAIRS, violation: float = VIOLATION
) -> list[tuple[float, tuple[int, int]]]:
    """The pairs of commodities whose pair flows ``x`` violates most.

    Parameters
    ----------
    m : FlowModel
        The flow model; its commodities are the candidates, two at a time.
    x : numpy.ndarray
        The root LP's arc values.
    limit : int
        At most this many pairs are returned.
    violation : float
        A pair is returned only when its :func:`max_flow` is at most this.

    Returns
    -------
    list of (float, (int, int))
        (max flow, (t, u)), most violated first, over :func:`candidates` (none when the
        commodities make more than :data:`MAX_CANDIDATES` pairs)."""
    if limit <= 0:
        return []
    found = [(max_flow(m, x, t, u), (t, u)) for t, u in candidates(m)]
    found = [f for f in found if f[0] <= violation]
    found.sort()
    return found[:limit]
