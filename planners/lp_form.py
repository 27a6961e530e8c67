"""Linear programs in the form min cᵀw s.t. lo ≤ M w ≤ hi, lb ≤ w ≤ ub, and their HiGHS
runs: the safe lower bound any row multipliers prove (weak duality over boxed
variables), the HighsLp of a form, and a quiet solve with a work budget.  A leaf module:
the flow MILP (:mod:`shapeverify.planners.milp_lp`, :mod:`shapeverify.planners.milp_flow`), its
set flows'
separation (:mod:`shapeverify.planners.milp_pairs`) and the reduced-cost fixing
(:mod:`shapeverify.planners.milp_fixing`) all use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sps


@dataclass
class LinearForm:
    """An LP  min cᵀw  s.t.  lo ≤ M w ≤ hi,  lb ≤ w ≤ ub; for the flow model the stacked
    variables are w = (x, y, f, z), the first ``n_int`` (x and y) binary in the MILP."""

    c: np.ndarray
    M: sps.csr_matrix
    lo: np.ndarray
    hi: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    n_x: int
    n_int: int


def safe_bound(L: LinearForm, lam: np.ndarray) -> float:
    """The lower bound on cᵀw over {lo ≤ M w ≤ hi, lb ≤ w ≤ ub} that row multipliers
    ``lam`` prove, whatever they are (:func:`lp_bound`); 0 when it is negative (costs are
    non-negative)."""
    lam = np.where((lam > 0) & ~np.isfinite(L.lo), 0.0, lam)
    lam = np.where((lam < 0) & ~np.isfinite(L.hi), 0.0, lam)
    rows = np.where(
        lam > 0,
        lam * np.where(np.isfinite(L.lo), L.lo, 0.0),
        lam * np.where(np.isfinite(L.hi), L.hi, 0.0),
    )
    r = L.c - L.M.T @ lam
    cols = np.minimum(L.lb * r, L.ub * r)
    raw = float(rows.sum() + cols.sum())
    # float round-off: each term is computed to a few ulps; bound their sum generously
    scale = np.abs(rows).sum() + np.abs(cols).sum() + np.abs(L.c).sum()
    scale += (abs(L.M).T @ np.abs(lam)).sum()
    return max(0.0, raw - 1e-12 * float(scale))


def run_lp(L: LinearForm, time_limit: float, **options: object):  # type: ignore[no-untyped-def]
    """HiGHS run on the LP of ``L`` with ``options`` (the algorithm and its work budget;
    ``time_limit`` a guard of at least 0.5 s), quietly; returns the solver."""
    import highspy

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("time_limit", max(0.5, float(time_limit)))
    for key, value in options.items():
        h.setOptionValue(key, value)
    h.passModel(highs_lp(L))
    h.run()
    return h


def highs_lp(L: LinearForm):  # type: ignore[no-untyped-def]
    """The LP of ``L`` as a HighsLp (columns w, rows M w in [lo, hi])."""
    import highspy

    inf = highspy.kHighsInf
    csc = L.M.tocsc()
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = csc.shape[1], csc.shape[0]
    lp.col_cost_ = L.c
    lp.col_lower_, lp.col_upper_ = L.lb, L.ub
    lp.row_lower_ = np.where(np.isfinite(L.lo), L.lo, -inf)
    lp.row_upper_ = np.where(np.isfinite(L.hi), L.hi, inf)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = csc.indptr
    lp.a_matrix_.index_ = csc.indices
    lp.a_matrix_.value_ = csc.data
    return lp
