"""Per-robot controllers as CasADi functions, produced from the sympy model.

Every expression here comes from :mod:`shapeverify.model.navigation` (φ, ψ, σ₋ of Eq. (4.2) and
Sec. 4.2.3) or is written once in sympy in this module (the pair terms of Eqs. (4.4)–(4.5)
and the potentials of Eqs. (5.4)–(5.5)) and then *translated* by
:func:`shapeverify.casadi_bridge.to_casadi`.  The neighbour sums and the priority
conditions (φ_j < φ_i in Eq. (4.4), θ_j > θ_i in Eq. (4.5)) are assembled in CasADi over
a fixed buffer of K neighbours with a validity mask.

Functions (one robot each; ``.map(N)`` evaluates the team):

``law_43(q, Qx, Qy, mask, rj, ri, p) -> (u, N_i, T_i)``
    Eq. (4.3) with f = σ₋(N_i), g = σ₋(T_i) (Eqs. (4.4)–(4.7)); ``p = [t1, t2, gain]``.
``law_53(q, v, Rx, Ry, rmask, Ax, Ay, amask, p) -> u``
    Eq. (5.3): −∇f − c v − Σ ∇_i g_ij, with repulsive neighbours (Eq. (5.4)) in the R
    buffer and attractive graph neighbours (Eq. (5.5)) in the A buffer; ``p = [c, Delta]``.

Size: the CasADi laws of Eqs. (4.3), (4.8), (5.3) and Fig. 4.13 share the priority part
(φ_i, θ_i, N_i, T_i) and the cache of built functions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np
import sympy as sp

from .casadi_bridge import to_casadi
from .model.boundaries import Boundary, Workspace, X, Y
from .model.navigation import ShapeModel, sigma_minus
from .model.pair_terms import (
    DELTA,
    RI,
    RJ,
    T1,
    T2,
    XI,
    XJ,
    YI,
    YJ,
    W,
    beta_obstacle,
    distance,
    pair_term,
    potential,
)

_CACHE: dict[tuple, ca.Function] = {}


@dataclass(frozen=True)
class Law43:
    """Eq. (4.3) for one boundary; ``sigma`` selects the literal or corrected σ₋."""

    boundary: Boundary
    workspace: Workspace
    K: int = 8
    p1: int = 2
    sigma: str = "corrected"
    clockwise: bool = False
    theta_order: str = "literal"

    @property
    def model(self) -> ShapeModel:
        return ShapeModel(self.boundary, self.workspace)

    def _cached(self, shared: bool) -> ca.Function:
        key = (
            "43",
            shared,
            sp.srepr(self.boundary.gamma),
            self.boundary.center,
            str(self.workspace.R0),
            self.K,
            self.p1,
            self.sigma,
            self.clockwise,
            self.theta_order,
        )
        if key not in _CACHE:
            _CACHE[key] = _law43(
                self.boundary,
                self.workspace,
                self.K,
                self.p1,
                self.sigma,
                self.clockwise,
                shared=shared,
                circular=self.theta_order == "circular",
            )
        return _CACHE[key]

    def function(self) -> ca.Function:
        """The self-contained per-robot law (neighbour positions only): for code generation."""
        return self._cached(shared=False)

    def team_function(self) -> ca.Function:
        """The same law with the neighbours' φ_j and θ_j given as inputs (computed once
        per robot and shared), for team simulation: ``(q, Qx, Qy, phij, thj, mask, rj, ri,
        p) -> u``.  Same sympy pieces as :meth:`function`."""
        return self._cached(shared=True)

    def phi_theta_function(self) -> ca.Function:
        """(q) -> (φ(q), θ(q)) with θ ∈ [0, 2π) about the boundary's centre."""
        key = ("phith", sp.srepr(self.boundary.gamma), self.boundary.center, str(self.workspace.R0))
        if key not in _CACHE:
            q = ca.SX.sym("q", 2)
            phi = to_casadi(self.model.phi, {X: q[0], Y: q[1]})
            cx, cy = (float(c) for c in self.boundary.center)
            t = ca.atan2(q[1] - cy, q[0] - cx)
            _CACHE[key] = ca.Function("phi_theta", [q], [phi, ca.if_else(t < 0, t + 2 * ca.pi, t)])
        return _CACHE[key]


@dataclass
class _Syms:
    """The CasADi inputs of one robot's first-order law (K neighbour slots)."""

    K: int

    def __post_init__(self) -> None:
        K = self.K
        self.q = ca.SX.sym("q", 2)
        self.Qx, self.Qy = ca.SX.sym("Qx", K), ca.SX.sym("Qy", K)
        self.phij, self.thj = ca.SX.sym("phij", K), ca.SX.sym("thj", K)
        self.mask, self.rj = ca.SX.sym("mask", K), ca.SX.sym("rj", K)
        self.imm = ca.SX.sym("imm", K)
        self.ri = ca.SX.sym("ri")


def _priority_part(
    m: Any, S: _Syms, p1: int, circular: bool, shared: bool, extra: dict | None = None
) -> dict[str, Any]:
    """What Eqs. (4.3) and (4.8) share: ∇φ_i, ∇×ψ_i, φ_i, θ_i, the pair terms −1/d_ij^{p1}
    and the sums N_i (φ_j < φ_i, Eq. (4.4)) and T_i (j ahead in θ, Eq. (4.5)).

    ``shared``: the neighbours' φ_j, θ_j are inputs (team simulation) instead of being
    recomputed from their positions (the self-contained form for code generation).
    ``circular``: j is ahead when (θ_j − θ_i) mod 2π ∈ (0, π); otherwise θ ∈ [0, 2π) is
    compared as numbers, as printed (wrong across θ = 0).
    """
    q = S.q
    extra = extra or {}
    own = {X: q[0], Y: q[1], **extra}
    cx, cy = (float(c) for c in m.boundary.center)

    def theta(x: ca.SX, y: ca.SX) -> ca.SX:
        t = ca.atan2(y - cy, x - cx)
        return ca.if_else(t < 0, t + 2 * ca.pi, t)

    phi_i = to_casadi(m.phi, own)
    th_i = theta(q[0], q[1])
    term = pair_term(p1)
    Ni: ca.SX = ca.SX(0)
    Ti: ca.SX = ca.SX(0)
    terms = []
    for k in range(S.K):
        if shared:
            phi_j, th_j = S.phij[k], S.thj[k]
        else:
            phi_j = to_casadi(m.phi, {X: S.Qx[k], Y: S.Qy[k], **extra})
            th_j = theta(S.Qx[k], S.Qy[k])
        tk = to_casadi(term, {XI: q[0], YI: q[1], XJ: S.Qx[k], YJ: S.Qy[k], RI: S.ri, RJ: S.rj[k]})
        terms.append(tk)
        Ni = Ni + S.mask[k] * ca.if_else(phi_j < phi_i, tk, 0)
        if circular:
            dth = ca.fmod(th_j - th_i + 4 * ca.pi, 2 * ca.pi)
            ahead = ca.logic_and(dth > 0, dth < ca.pi)
        else:
            ahead = th_j > th_i
        Ti = Ti + S.mask[k] * ca.if_else(ahead, tk, 0)
    return {
        "gphi": to_casadi(m.grad_phi(), own),
        "cpsi": to_casadi(m.curl_psi(), own),
        "phi_i": phi_i,
        "th_i": th_i,
        "terms": terms,
        "N": Ni,
        "T": Ti,
    }


def _law43(
    boundary: Boundary,
    ws: Workspace,
    K: int,
    p1: int,
    sigma: str,
    clockwise: bool,
    shared: bool = False,
    circular: bool = False,
) -> ca.Function:
    m = ShapeModel(boundary, ws)
    S = _Syms(K)
    p = ca.SX.sym("p", 3)  # t1, t2, gain
    part = _priority_part(m, S, p1, circular, shared)
    sig = sigma_minus(W, T1, T2, corrected=(sigma == "corrected"))
    fN = to_casadi(sig, {W: part["N"], T1: p[0], T2: p[1]})
    gT = to_casadi(sig, {W: part["T"], T1: p[0], T2: p[1]})
    sign = 1.0 if clockwise else -1.0
    u = p[2] * (-part["gphi"] * fN + sign * part["cpsi"] * gT)
    if shared:
        return ca.Function(
            "law_43_team",
            [S.q, S.Qx, S.Qy, S.phij, S.thj, S.mask, S.rj, S.ri, p],
            [u],
            ["q", "Qx", "Qy", "phij", "thj", "mask", "rj", "ri", "p"],
            ["u"],
        )
    return ca.Function(
        "law_43",
        [S.q, S.Qx, S.Qy, S.mask, S.rj, S.ri, p],
        [u, part["N"], part["T"]],
        ["q", "Qx", "Qy", "mask", "rj", "ri", "p"],
        ["u", "N", "T"],
    )


@dataclass(frozen=True)
class Law53:
    """Eq. (5.3) for one boundary: repulsive (5.4) and/or attractive (5.5) neighbours."""

    boundary: Boundary
    KR: int = 8
    KA: int = 2
    k1: int = 4
    k2: int = 4
    repulsive: bool = True
    attractive: bool = False

    def function(self) -> ca.Function:
        key = (
            "53",
            sp.srepr(self.boundary.gamma),
            self.KR,
            self.KA,
            self.k1,
            self.k2,
            self.repulsive,
            self.attractive,
        )
        if key not in _CACHE:
            _CACHE[key] = _law53(
                self.boundary, self.KR, self.KA, self.k1, self.k2, self.repulsive, self.attractive
            )
        return _CACHE[key]


def _law53(
    boundary: Boundary, KR: int, KA: int, k1: int, k2: int, repulsive: bool, attractive: bool
) -> ca.Function:
    f = boundary.gamma**2  # the shape function of Sec. 5.2.2
    q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
    Rx, Ry, rmask = ca.SX.sym("Rx", KR), ca.SX.sym("Ry", KR), ca.SX.sym("rmask", KR)
    Ax, Ay, amask = ca.SX.sym("Ax", KA), ca.SX.sym("Ay", KA), ca.SX.sym("amask", KA)
    p = ca.SX.sym("p", 2)  # c, Delta
    own = {X: q[0], Y: q[1]}
    gf = to_casadi(sp.Matrix([sp.diff(f, X), sp.diff(f, Y)]), own)
    u = -gf - p[0] * v
    if repulsive:
        g = potential("5.4", k1)
        gi = [sp.diff(g, XI), sp.diff(g, YI)]
        for k in range(KR):
            mp = {XI: q[0], YI: q[1], XJ: Rx[k], YJ: Ry[k]}
            u = u - rmask[k] * ca.vertcat(to_casadi(gi[0], mp), to_casadi(gi[1], mp))
    if attractive:
        g = potential("5.5", k2)
        gi = [sp.diff(g, XI), sp.diff(g, YI)]
        for k in range(KA):
            mp = {XI: q[0], YI: q[1], XJ: Ax[k], YJ: Ay[k], DELTA: p[1]}
            u = u - amask[k] * ca.vertcat(to_casadi(gi[0], mp), to_casadi(gi[1], mp))
    return ca.Function(
        "law_53",
        [q, v, Rx, Ry, rmask, Ax, Ay, amask, p],
        [u],
        ["q", "v", "Rx", "Ry", "rmask", "Ax", "Ay", "amask", "p"],
        ["u"],
    )


@dataclass(frozen=True)
class Law48:
    """Eq. (4.8): Eq. (4.3) plus the vorticity term around immobile neighbours.

    ``beta`` selects β0 at q_i (``"literal"``) or at the immobile robot (``"corrected"``);
    ``nbar`` selects N̄_i with d_ij as printed (``"literal"``) or d_ik (``"corrected"``).
    ``vorticity``: ``"printed"`` h of Eq. (4.8), or ``"active"``: h scaled as a whole by
    f(N_i) over the mobile neighbours, as the text after Eq. (4.8) says (Fig. 4.10's
    contact under the printed h is the ledger's counterexample to Prop. 4.3.1).
    Team form: ``(q, Qx, Qy, phij, thj, mask, imm, rj, ri, p) -> u`` with
    ``p = [t1, t2, gain, p2]``; ``imm`` flags immobile neighbours (zero velocity).
    """

    boundary: Boundary
    workspace: Workspace
    K: int = 8
    p1: int = 2
    sigma: str = "corrected"
    theta_order: str = "literal"
    beta: str = "corrected"
    nbar: str = "corrected"
    vorticity: str = "printed"

    def team_function(self) -> ca.Function:
        key = (
            "48",
            sp.srepr(self.boundary.gamma),
            self.boundary.center,
            str(self.workspace.R0),
            self.K,
            self.p1,
            self.sigma,
            self.theta_order,
            self.beta,
            self.nbar,
            self.vorticity,
        )
        if key not in _CACHE:
            _CACHE[key] = _law48(self)
        return _CACHE[key]


def _law48(L: Law48) -> ca.Function:
    from .model.navigation import sigma_plus

    m = ShapeModel(L.boundary, L.workspace)
    S = _Syms(L.K)
    p = ca.SX.sym("p", 4)  # t1, t2, gain, p2
    part = _priority_part(m, S, L.p1, L.theta_order == "circular", shared=True)
    q, terms = S.q, part["terms"]
    phi_i, th_i = part["phi_i"], part["th_i"]
    d_sym = distance()
    beta = beta_obstacle(L.beta == "literal")
    curl_beta = [sp.diff(beta, YI), -sp.diff(beta, XI)]
    sig = sigma_minus(W, T1, T2, corrected=(L.sigma == "corrected"))
    sigp = sigma_plus(W, T1, T2)
    R0s = sp.Symbol("R_0", positive=True)

    def s_minus(w: ca.SX) -> ca.SX:
        return to_casadi(sig, {W: w, T1: p[0], T2: p[1]})

    def s_plus(w: ca.SX) -> ca.SX:
        return to_casadi(sigp, {W: w, T1: p[0], T2: p[1]})

    fN, gT = s_minus(part["N"]), s_minus(part["T"])
    u = p[2] * (-part["gphi"] * fN - part["cpsi"] * gT)
    active = L.vorticity == "active"
    if active:  # f of N_i over the mobile neighbours only (the text after Eq. (4.8))
        n_act: ca.SX = ca.SX(0)
        for k in range(L.K):
            n_act = n_act + S.mask[k] * (1 - S.imm[k]) * ca.if_else(S.phij[k] < phi_i, terms[k], 0)
        f_act = s_minus(n_act)
    for j in range(L.K):  # vorticity around each immobile neighbour j
        Nbar: ca.SX = ca.SX(0)
        for k in range(L.K):
            if k == j:
                continue
            tk = terms[k] if L.nbar == "corrected" else terms[j]  # printed: d_ij for every k
            Nbar = Nbar + S.mask[k] * ca.if_else(S.phij[k] > phi_i, tk, 0)
        phi_ij = phi_i - S.phij[j]
        th_ij = th_i - S.thj[j]
        if active:
            h = f_act * (s_minus(Nbar) * s_minus(phi_ij) - s_plus(th_ij) * s_plus(phi_ij))
        else:
            h = s_minus(Nbar) * s_minus(phi_ij) - fN * s_plus(th_ij) * s_plus(phi_ij)
        mp = {
            XI: q[0],
            YI: q[1],
            XJ: S.Qx[j],
            YJ: S.Qy[j],
            RI: S.ri,
            RJ: S.rj[j],
            R0s: ca.SX(float(L.workspace.R0)),
        }
        cb = ca.vertcat(to_casadi(curl_beta[0], mp), to_casadi(curl_beta[1], mp))
        dj = to_casadi(d_sym, mp)
        # if_else, not a product with the mask: an empty slot may be NaN and 0·NaN = NaN
        u = u - ca.if_else(S.mask[j] * S.imm[j] > 0, p[2] * cb / ca.power(dj, p[3]) * h, 0)
    return ca.Function(
        "law_48_team",
        [S.q, S.Qx, S.Qy, S.phij, S.thj, S.mask, S.imm, S.rj, S.ri, p],
        [u],
        ["q", "Qx", "Qy", "phij", "thj", "mask", "imm", "rj", "ri", "p"],
        ["u"],
    )


XF, YF, RF = sp.symbols("x_f y_f r_f", real=True)


@dataclass(frozen=True)
class HatModel:
    """φ̂, ψ̂ of Eqs. (4.11)–(4.12) about a failed robot at (x_f, y_f) of radius r_f, with
    the interface of :class:`~shapeverify.model.navigation.ShapeModel` used by the laws.

    ``orientation``: ``"literal"`` uses ψ̂ = γ̂/√(γ̂² + β0) as printed; γ̂ is *positive*
    inside Ŝ (a/(s − b s0) grows as s → b s0), the opposite sign of γ, so −∇×ψ̂ turns
    clockwise and a robot that switches reverses its direction of circulation.
    ``"corrected"`` uses −γ̂ in ψ̂, which keeps the counter-clockwise sense of Sec. 4.2.2.
    """

    boundary: Boundary
    workspace: Workspace
    a: float
    b: float
    c: float
    d: float
    kappa: float = 1.0
    form: str = "corrected"
    orientation: str = "corrected"

    @staticmethod
    def of_scenario(sc: Any, b: Boundary, ws: Workspace) -> HatModel:
        """The φ̂, ψ̂ model of a hybrid scenario's ``[controller]`` (a, b, c_hat, d, κ)."""
        c = sc.controller
        return HatModel(
            b, ws, float(c.a), float(c.b), float(c.c_hat), float(c.d), float(c.kappa),
            form=c.phi_hat_form, orientation=c.psi_hat_orientation,
        )  # fmt: skip

    @property
    def gamma(self) -> sp.Expr:
        from .model.navigation import gamma_hat

        q = lambda v: sp.nsimplify(v)  # noqa: E731
        return gamma_hat(self.boundary, (XF, YF), RF, q(self.a), q(self.b), q(self.c), q(self.d))

    @property
    def phi(self) -> sp.Expr:
        from .model.navigation import phi_hat

        return phi_hat(
            self.gamma,
            self.workspace.beta0,
            sp.nsimplify(self.kappa),
            corrected=self.form == "corrected",
        )

    @property
    def psi(self) -> sp.Expr:
        from .model.navigation import psi_hat

        g = self.gamma if self.orientation == "literal" else -self.gamma
        return psi_hat(g, self.workspace.beta0)

    def grad_phi(self) -> sp.Matrix:
        from .model.navigation import grad

        return grad(self.phi)

    def curl_psi(self) -> sp.Matrix:
        from .model.navigation import curl_z

        return curl_z(self.psi)


@dataclass(frozen=True)
class LawHat:
    """Controller II of Fig. 4.13: Eq. (4.3) with φ̂, ψ̂ in place of φ, ψ.

    ``(q, Qx, Qy, mask, rj, ri, f, p) -> (u, N, T)`` with f = (x_f, y_f, r_f) the failed
    robot latched at the switch, ``p = [t1, t2, gain]``; neighbours' φ̂_j are computed
    from their positions (the self-contained form).
    """

    model: HatModel
    K: int = 8
    p1: int = 2
    sigma: str = "corrected"
    theta_order: str = "circular"

    def function(self) -> ca.Function:
        m = self.model
        key = (
            "hat", sp.srepr(m.boundary.gamma), m.boundary.center, str(m.workspace.R0), m.a, m.b,
            m.c, m.d, m.kappa, m.form, m.orientation, self.K, self.p1, self.sigma, self.theta_order,
        )  # fmt: skip
        if key not in _CACHE:
            S = _Syms(self.K)
            f = ca.SX.sym("f", 3)
            p = ca.SX.sym("p", 3)
            part = _priority_part(
                m, S, self.p1, self.theta_order == "circular", False, {XF: f[0], YF: f[1], RF: f[2]}
            )
            sig = sigma_minus(W, T1, T2, corrected=(self.sigma == "corrected"))
            fN = to_casadi(sig, {W: part["N"], T1: p[0], T2: p[1]})
            gT = to_casadi(sig, {W: part["T"], T1: p[0], T2: p[1]})
            u = p[2] * (-part["gphi"] * fN - part["cpsi"] * gT)
            _CACHE[key] = ca.Function(
                "law_hat",
                [S.q, S.Qx, S.Qy, S.mask, S.rj, S.ri, f, p],
                [u, part["N"], part["T"]],
                ["q", "Qx", "Qy", "mask", "rj", "ri", "f", "p"],
                ["u", "N", "T"],
            )
        return _CACHE[key]


def near_boundary(boundary: Boundary, q: tuple[float, float], reach: float) -> tuple[bool, float]:
    """Whether a failed robot at q is "in close proximity of ∂S" (Sec. 4.5): the
    first-order distance |γ|/‖∇γ‖ to ∂S is at most ``reach``.  Returns (near, distance)."""
    g = boundary.gamma
    vals = {X: q[0], Y: q[1]}
    gv = float(g.subs(vals))
    gx, gy = (float(sp.diff(g, v).subs(vals)) for v in (X, Y))
    dist = abs(gv) / max(np.hypot(gx, gy), 1e-12)
    return dist <= reach, dist
