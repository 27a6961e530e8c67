"""The Krawczyk test in Arb: a certified, unique zero of F: Rⁿ → Rⁿ in a box.

For a box X with centre m, a real matrix Y (a floating-point inverse of the Jacobian at m)
and an interval enclosure J(X) of the Jacobian on X, the Krawczyk operator

    K(X) = m − Y·F(m) + (I − Y·J(X))·(X − m)

satisfies: if K(X) lies in the interior of X, then F has exactly one zero in X (Krawczyk
1969; Moore 1977).  Everything but Y is enclosed rigorously in Arb balls, so the
conclusion holds for the exact F.  Used for critical points
(:mod:`shapeverify.engine.critical`) and equilibria of closed loops
(:mod:`shapeverify.engine.equilibrium`); the re-check repeats the test from the recorded
box.
"""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction

import flint
import numpy as np
import sympy as sp

from .arb_compile import compile_arb


def arb_q(q: Fraction) -> flint.arb:
    return flint.arb(flint.fmpq(q.numerator, q.denominator))


def ball_box(centre: Sequence[Fraction], radius: Fraction) -> list[flint.arb]:
    """The box centre ± radius as Arb balls."""
    return [arb_q(c) + flint.arb(0, arb_q(radius)) for c in centre]


def krawczyk(
    F: Sequence[sp.Expr],
    syms: Sequence[sp.Symbol],
    centre: Sequence[Fraction],
    radius: Fraction,
) -> tuple[bool, str]:
    """(True, why) if K(X) ⊂ int X for X = centre ± radius (a unique zero of F in X)."""
    n = len(syms)
    if len(F) != n or len(centre) != n:
        return False, "F, the variables and the centre must have the same length"
    J = [[sp.diff(f, s) for s in syms] for f in F]
    fF = [compile_arb(f, list(syms)) for f in F]
    fJ = [[compile_arb(e, list(syms)) for e in row] for row in J]
    m = [arb_q(c) for c in centre]
    X = ball_box(centre, radius)
    Fm = [f(m) for f in fF]
    JX = [[e(X) for e in row] for row in fJ]
    if not all(v.is_finite() for v in Fm) or not all(v.is_finite() for r in JX for v in r):
        return False, "F or its Jacobian is not finite on the box"
    Jm = np.array([[float(e(m).mid()) for e in row] for row in fJ])
    try:
        Yf = np.linalg.inv(Jm)
    except np.linalg.LinAlgError:
        return False, "the Jacobian is singular at the centre"
    if not np.all(np.isfinite(Yf)):
        return False, "the Jacobian is singular at the centre"
    Y = [[flint.arb(float(Yf[i, j])) for j in range(n)] for i in range(n)]
    d = [X[k] - m[k] for k in range(n)]
    for i in range(n):
        k_i = m[i] - sum((Y[i][j] * Fm[j] for j in range(n)), flint.arb(0))
        for j in range(n):
            yj = sum((Y[i][a] * JX[a][j] for a in range(n)), flint.arb(0))
            k_i += (flint.arb(1 if i == j else 0) - yj) * d[j]
        lo, hi = arb_q(centre[i] - radius), arb_q(centre[i] + radius)
        if not (k_i > lo and k_i < hi):
            return False, f"K(X) is not inside X in coordinate {i}"
    return True, f"K(X) ⊂ int X for the box of radius {float(radius):.2g} (a unique zero)"


def newton(
    F: Sequence[sp.Expr], syms: Sequence[sp.Symbol], start: Sequence[float], iters: int = 60
) -> np.ndarray | None:
    """Newton's method in floating point from ``start``: a converged point or None."""
    J = sp.Matrix([[sp.diff(f, s) for s in syms] for f in F])
    fF = sp.lambdify(list(syms), list(F), "numpy")
    fJ = sp.lambdify(list(syms), J, "numpy")
    p = np.array(start, dtype=float)
    with np.errstate(all="ignore"):
        for _ in range(iters):
            try:
                step = np.linalg.solve(np.array(fJ(*p), dtype=float), np.array(fF(*p), dtype=float))
            except (np.linalg.LinAlgError, ValueError, TypeError, ZeroDivisionError):
                return None
            if not np.all(np.isfinite(step)):
                return None
            p = p - step
            if np.linalg.norm(step) < 1e-15 * (1 + np.linalg.norm(p)):
                return p
    return None


def certify_zero(
    F: Sequence[sp.Expr], syms: Sequence[sp.Symbol], p: np.ndarray
) -> tuple[tuple[Fraction, ...], Fraction, str] | None:
    """A Krawczyk box around the float point p: (centre, radius, why), or None."""
    centre = tuple(Fraction(float(v)) for v in p)
    scale = max(1.0, *(abs(float(v)) for v in p))
    for r in (1e-12, 1e-10, 1e-8, 1e-6):
        radius = Fraction(r * scale)
        ok, why = krawczyk(F, syms, centre, radius)
        if ok:
            return centre, radius, why
    return None
