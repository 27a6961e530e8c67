"""The claims' setting of a user law (:mod:`shapeverify.user_law`): n robots that all sense
each other, written out symbolically — the neighbour sums over the other robots, the
indicators and θ as Piecewise, failed robots with zero rates and the desired graph's
terms — for the derivative claims of :mod:`shapeverify.claimfile` (V̇ along the law).
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

from .model.boundaries import X, Y
from .model.pair_terms import RI, RJ, XI, XJ, YI, YJ
from .user_law import IMMOBILE_J, THETA_I, VX, VY, UserLaw


def saturation_factor(u: sp.Matrix, umax: sp.Expr) -> sp.Expr:
    """u_max / max(‖u‖, u_max) ∈ (0, 1]: the factor the saturation multiplies u by (the
    identity while ‖u‖ ≤ u_max, else ‖u‖ becomes u_max)."""
    return umax / sp.Max(sp.sqrt(u[0] ** 2 + u[1] ** 2), umax)


def _team_symbols(n: int) -> tuple[list[tuple[sp.Symbol, ...]], list[tuple[sp.Symbol, ...]]]:
    """(x_i, y_i) and (vx_i, vy_i) of the claim's n robots, 1-based names."""
    qs = [sp.symbols(f"x_{i} y_{i}", real=True) for i in range(1, n + 1)]
    vs = [sp.symbols(f"vx_{i} vy_{i}", real=True) for i in range(1, n + 1)]
    return qs, vs


def _at_pair(e: sp.Matrix, n: int, i: int, j: int, fixed: set[int]) -> sp.Matrix:
    """A pair or sum term of robot i and its neighbour j in the claim's team (radius r)."""
    qs, vs = _team_symbols(n)
    r = sp.Symbol("r", positive=True)
    return e.xreplace(
        {XI: qs[i][0], YI: qs[i][1], VX: vs[i][0], VY: vs[i][1], RI: r,
         XJ: qs[j][0], YJ: qs[j][1], RJ: r, IMMOBILE_J: int(j in fixed)}
    )  # fmt: skip


def _shares(law: UserLaw, n: int, fixed: set[int]) -> list[dict[int, sp.Matrix]]:
    """Per robot i, each other robot j's share s(q_i, q_j) of the law's neighbour sums
    (indicators as Piecewise)."""
    Sm = law.sum_terms().xreplace(law.indicators())
    return [{j: _at_pair(Sm, n, i, j, fixed) for j in range(n) if j != i} for i in range(n)]


def _summed(share: dict[int, sp.Matrix], over: Sequence[int], k: int) -> sp.Expr:
    """Σ over the robots ``over`` of their shares of sum k."""
    return sum((share[j][k] for j in over), sp.Integer(0))


def team_sums(law: UserLaw, n: int, immobile: Sequence[int] = ()) -> list[dict[str, sp.Expr]]:
    """Each robot's neighbour sums written out over the other robots of the claim's team
    (n robots that all sense each other; indicators as Piecewise; immobile_j 1 for the
    robots of ``immobile``): ``[{sum name: Σ_{j ≠ i} s(q_i, q_j)}, …]`` — the sums inside
    :func:`team_law`'s rates."""
    shares = _shares(law, n, {int(k) for k in immobile})
    return [
        {name: _summed(sh, list(sh), k) for k, name in enumerate(law.sum_names)} for sh in shares
    ]


def team_law(
    law: UserLaw,
    n: int,
    immobile: Sequence[int] = (),
    graph: Sequence[tuple[int, int]] | None = None,
) -> tuple[list[sp.Symbol], list[sp.Expr], list[sp.Expr]]:
    """States, rates and saturation factors of n robots that all sense each other (the
    claim's setting): first order (x_1, y_1, …) with q̇ = u; second order (x_1, y_1, …,
    vx_1, vy_1, …) with q̇ = v, v̇ = u; the factor of robot i is 1 without saturation.
    Parameters stay symbols (:attr:`UserLaw.param_symbols`); the radius is the symbol r;
    neighbour sums are written out over the other robots (``S_without_j`` over the
    others but j), indicators and θ as Piecewise.  The robots of ``immobile`` (0-based)
    have failed: their rates are 0 and immobile_j is 1 for them.  The graph pair term
    sums over the edges of ``graph`` (0-based; default the path 0–1–…–(n−1)).  A law with
    a switch (Fig. 4.13) is written as before any switch."""
    F, Pm, Gm = law.field(), law.pair(), law.graph_pair()
    ind = law.indicators()
    Pm, Gm = Pm.xreplace(ind), Gm.xreplace(ind)
    edges = [(k, k + 1) for k in range(n - 1)] if graph is None else list(graph)
    linked = {i: sorted({b for a, b in edges if a == i} | {a for a, b in edges if b == i})
              for i in range(n)}  # fmt: skip
    F = F.xreplace({THETA_I: law.theta(X, Y)})
    qs, vs = _team_symbols(n)
    r = sp.Symbol("r", positive=True)
    syms = list(law.sum_symbols.values())
    wsyms = list(law.without_symbols.values())
    fixed = {int(k) for k in immobile}
    shares = _shares(law, n, fixed)
    us, sats = [], []
    for i in range(n):
        own = {X: qs[i][0], Y: qs[i][1], VX: vs[i][0], VY: vs[i][1], RI: r}

        def at(e: sp.Matrix, j: int, i: int = i) -> sp.Matrix:
            return _at_pair(e, n, i, j, fixed)

        if i in fixed:
            us.append(sp.zeros(2, 1))
            sats.append(sp.Integer(1))
            continue
        others = [j for j in range(n) if j != i]
        share = shares[i]
        sums = {s: _summed(share, others, k) for k, s in enumerate(syms)}
        u = F.xreplace({**own, **sums})
        for j in others:
            but_j = [m for m in others if m != j]
            W = {s: _summed(share, but_j, k) for k, s in enumerate(wsyms)}
            u = u + at(Pm, j).xreplace({**sums, **W})
        if law.has_graph_pair:
            for j in linked[i]:
                u = u + at(Gm, j)
        k: sp.Expr = sp.Integer(1)
        if law.max_speed is not None:
            k = saturation_factor(u, sp.Rational(repr(float(law.max_speed))))
        us.append(u * k)
        sats.append(k)
    if law.order == 1:
        return [s for q in qs for s in q], [c for u in us for c in u], sats
    states = [s for q in qs for s in q] + [s for v in vs for s in v]
    zero = (sp.Integer(0), sp.Integer(0))
    vel = [c for i, v in enumerate(vs) for c in (zero if i in fixed else v)]
    return states, vel + [c for u in us for c in u], sats
