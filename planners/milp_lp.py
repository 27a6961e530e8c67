"""The flow MILP's linear form: the rows of the multi-commodity-flow model of
:mod:`shapeverify.planners.milp_flow` (with the set flows of
:mod:`shapeverify.planners.milp_pairs`) as a
:class:`shapeverify.planners.lp_form.LinearForm`.  One source for the cvxpy MILP, the LP bound and
the reduced-cost fixing (:mod:`shapeverify.planners.milp_fixing`), which would otherwise import each
other.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sps

from . import milp_pairs
from .lp_form import LinearForm

if TYPE_CHECKING:  # pragma: no cover
    from .milp_flow import FlowModel


def linear_form(m: FlowModel) -> LinearForm:
    """The rows and bounds of the flow model (module docstring), one source for the cvxpy
    MILP (:func:`shapeverify.planners.milp_flow._problem`), the LP bound
    (:func:`shapeverify.planners.milp_flow.lp_bound`) and the fixing
    (:mod:`shapeverify.planners.milp_fixing`)."""
    N, A = m.nodes, len(m.tail)
    arcs = np.arange(A)
    out = sps.csr_matrix((np.ones(A), (m.tail, arcs)), shape=(N, A))
    inn = sps.csr_matrix((np.ones(A), (m.head, arcs)), shape=(N, A))
    cov_r = [t for t, K in enumerate(m.covers) for _ in K]
    cov_c = [v for K in m.covers for v in K]
    Acov = sps.csr_matrix((np.ones(len(cov_r)), (cov_r, cov_c)), shape=(len(m.covers), N))
    # commodity q's arcs: it never uses the dummy's, never returns to the start, and stops
    # at the first cover of its pair it reaches (any configuration the walk passes can be
    # counted: y_v ≤ in(v) costs nothing), so no arc of it leaves K_t
    qs, qa = [], []
    for q, t in enumerate(m.commodities):
        ok = ~np.isin(m.tail, m.covers[t]) & (m.head != m.root)
        if m.dummy is not None:
            ok &= (m.tail != m.dummy) & (m.head != m.dummy)
        idx = np.nonzero(ok)[0]
        qs.append(np.full(len(idx), q))
        qa.append(idx)
    Q = len(m.commodities)
    fq = np.concatenate(qs) if qs else np.zeros(0, dtype=np.int64)
    fa = np.concatenate(qa) if qa else np.zeros(0, dtype=np.int64)
    nf = len(fa)
    sq = np.array([q for q, t in enumerate(m.commodities) for _ in m.covers[t]], dtype=np.int64)
    sv = np.array([v for t in m.commodities for v in m.covers[t]], dtype=np.int64)
    ns = len(sv)

    def blk(rows: int, parts: list[tuple[int, sps.spmatrix]]) -> sps.csr_matrix:
        """A row block over (x, y, f, z): ``parts`` as (which variable group, matrix)."""
        given = dict(parts)
        widths = (A, N, nf, ns)
        return sps.hstack(
            [given.get(k, sps.csr_matrix((rows, w))) for k, w in enumerate(widths)], format="csr"
        )

    eye_f = sps.identity(nf, format="csr")
    on_x = sps.csr_matrix((np.ones(nf), (np.arange(nf), fa)), shape=(nf, A))
    rows = np.concatenate([fq * N + m.tail[fa], fq * N + m.head[fa]])
    net = sps.csr_matrix(
        (np.r_[np.ones(nf), -np.ones(nf)], (rows, np.r_[np.arange(nf), np.arange(nf)])),
        shape=(Q * N, nf),
    )
    put = sps.csr_matrix((np.ones(ns), (sq * N + sv, np.arange(ns))), shape=(Q * N, ns))
    one = sps.csr_matrix((np.ones(ns), (sq, np.arange(ns))), shape=(Q, ns))
    at_y = sps.csr_matrix((np.ones(ns), (np.arange(ns), sv)), shape=(ns, N))
    src = np.zeros(Q * N)
    src[np.arange(Q) * N + m.root] = 1.0
    inf = np.inf
    blocks = [  # (matrix, lo, hi)
        (blk(N, [(0, out - inn)]), np.zeros(N), np.zeros(N)),  # a closed walk
        (blk(N, [(0, inn), (1, -sps.identity(N))]), np.zeros(N), np.full(N, inf)),  # y ≤ in
        (blk(len(m.covers), [(1, Acov)]), np.ones(len(m.covers)), np.full(len(m.covers), inf)),
        (blk(nf, [(0, -on_x), (2, eye_f)]), np.full(nf, -inf), np.zeros(nf)),  # f ≤ x
        (blk(Q * N, [(2, net), (3, put)]), src, src),  # commodity conservation
        (blk(Q, [(3, one)]), np.ones(Q), np.ones(Q)),  # one unit each
        (blk(ns, [(1, -at_y), (3, sps.identity(ns))]), np.full(ns, -inf), np.zeros(ns)),
    ]
    M = sps.vstack([b[0] for b in blocks], format="csr")
    lo = np.concatenate([b[1] for b in blocks])
    hi = np.concatenate([b[2] for b in blocks])
    # the pair flows (planners.milp_pairs): columns after z, rows after the rest
    px, pg, plo, phi = milp_pairs.pair_rows(m, A)
    ng = pg.shape[1]
    if m.pairs:
        width = M.shape[1]
        M = sps.vstack([
            sps.hstack([M, sps.csr_matrix((M.shape[0], ng))]),
            sps.hstack([px, sps.csr_matrix((px.shape[0], width - A)), pg]),
        ], format="csr")  # fmt: skip
        lo, hi = np.r_[lo, plo], np.r_[hi, phi]
    lb = np.zeros(A + N + nf + ns + ng)
    ub = np.ones(A + N + nf + ns + ng)
    if m.dummy is not None:
        lb[A - 1] = 1.0  # dummy → start: the walk ends there
    lb[A + m.root] = 1.0  # the walk starts at the start
    c = np.r_[m.cost, np.zeros(N + nf + ns + ng)]
    return LinearForm(c, M, lo, hi, lb, ub, A, A + N)
