"""The per-robot controllers split into scalar kernels, for C code with a loop over neighbours.

The sums of Eqs. (4.4), (4.5), (4.8) and (5.3) run over neighbours; unrolling them K
times (what the CasADi function of a law's data form does for simulation,
:meth:`shapeverify.user_law.UserLaw.function`) makes code size grow with K.  Here each law
is cut into a few scalar CasADi functions, each *translated* from the sympy model
(:mod:`shapeverify.model.navigation`, :mod:`shapeverify.model.hat`):

* ``self``: what depends on the robot alone (φ_i, its θ-key, ∇φ_i, ∇×ψ_i, or −∇f − c v),
* ``nbr``: what a neighbour contributes on its own (φ_j and its θ-key),
* ``pair``: one neighbour's terms (−1/d_ij^{p1} if φ_j < φ_i, Eq. (4.4); if j is ahead,
  Eq. (4.5); −∇_i g_ij of Eqs. (5.4)/(5.5)),
* ``out``: u_i from the sums (Eq. (4.3) with σ₋ of Sec. 4.2.3),

and, for Eq. (4.8), ``nbar`` and ``vort`` (the vorticity term around one immobile
neighbour).  The generated C and :meth:`KernelSet.reference` compose the *same* kernels:
C with a loop, the reference (CasADi, unrolled over K slots) for the golden vectors.

Rewrites on the way to C, all exact or documented saturations:

* trigonometric functions of θ = atan2(y − c_y, x − c_x) with integer multiples
  (the star's sin(c0 θ + d0)) are expanded into polynomials of cos θ = Δx/r,
  sin θ = Δy/r (``sympy.expand_trig``), so no sinf/cosf/atan2f is needed;
* the printed θ comparison of Eq. (4.5) (θ ∈ [0, 2π) compared as numbers) uses the
  pseudo-angle key 1 − Δx/(|Δx| + |Δy|) (Δy ≥ 0) or 3 + Δx/(|Δx| + |Δy|) (Δy < 0),
  a strictly increasing function of θ on [0, 2π): the same order, no atan2;
* the circular order (``theta_order = "circular"``) is "j ahead of i" ⇔
  (q_i − c) × (q_j − c) > 0, i.e. sin(θ_j − θ_i) > 0;
* saturation (so that outputs stay finite): positions are projected into the closed
  disk ‖q‖ ≤ R0 and out of the disk ‖q − c‖ < R_MIN about the star's centre (at the
  centre itself, onto c + (R_MIN, 0)) before φ, ψ and f are evaluated; d_ij is
  replaced by max(d_ij, D_MIN) (contact and overlapped disks give the large but finite
  −1/D_MIN^{p1}); in Eq. (5.3) ‖q_i − q_j‖ is clamped into [R_MIN, Δ − D_MIN].

Size: the scalar kernels of every law (Eqs. (4.3), (4.8), Fig. 4.13, (5.3), user laws) share
the saturations, the chain-rule helpers and the composition checked against the simulation
laws; one module keeps them from drifting apart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
import sympy as sp

from ..casadi_bridge import to_casadi
from ..errors import ModelError
from ..model.boundaries import Boundary, Workspace, X, Y
from ..model.navigation import ShapeModel, grad, sigma_minus, sigma_plus
from ..model.pair_terms import (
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
    beta0_obstacle,
    beta_of,
    center_distance,
    distance,
    pair_term,
    potential,
)
from ..user_law import UserLaw
from ..user_law_syntax import WITHOUT_J
from .casadi_model import R_MIN, ahead_on_circle, project, theta, theta_key

#: contact saturation: d_ij is evaluated as max(d_ij, D_MIN) (workspace units)
D_MIN = 1e-3
#: Eq. (5.3): each component of u is clipped to [−U_MAX, U_MAX] (the saturated potentials
#: reach ~1e15 otherwise, and one integration step would overflow single precision)
U_MAX = 1e6


def _safe_min(base: float, power: float) -> float:
    """A lower bound for a distance raised to ``power`` in a denominator: at least ``base``,
    and large enough that distance^(power + 2) stays a normal single-precision number."""
    return max(base, 10.0 ** (-30.0 / (float(power) + 2.0)))


@dataclass(frozen=True)
class Param:
    """One field of the generated parameter struct."""

    name: str
    default: float
    doc: str


@dataclass
class KernelSet:
    """The kernels of one law for one scenario, and how they compose."""

    law: str  # "4.3" | "4.8" | "5.3"
    order: int  # 1 (Eq. (4.1)) or 2 (Eq. (5.1))
    kernels: dict[str, ca.Function]
    docs: dict[str, str]
    params: list[Param]
    options: dict[str, object] = field(default_factory=dict)
    #: extra state entries after (x, y, vx, vy): the hybrid law's (mode, x_f, y_f, r_f)
    extra_state: int = 0
    #: kernels of the team integrator only (shapeverify's c backend, built with
    #: ``-D…_TEAM_KEYED``; never in a robot's controller): ``robot`` = every per-robot
    #: quantity of one RK4 stage in one call, the projection shared by its outputs
    team_kernels: dict[str, ca.Function] = field(default_factory=dict)

    @property
    def keyed(self) -> bool:
        """Whether the team integrator runs the law's keyed entry (per-robot records of φ and
        the θ key, gathered for the neighbours: :attr:`team_kernels`)."""
        return "robot" in self.team_kernels

    @property
    def switching(self) -> bool:
        """Whether the law switches once (Fig. 4.13: the built-in hybrid law, or a user law
        with a switch): its state carries the mode and the latched robot."""
        return self.law == "hybrid" or bool(self.options.get("user_switch"))

    @property
    def ns(self) -> int:
        return 4 + self.extra_state

    def reference(self, K: int) -> ca.Function:
        """The law composed from the kernels over K neighbour slots (CasADi, unrolled).

        ``(s, Nx, Ny, Nr, Nf, p) -> u``: own state s = (x, y, vx, vy), neighbour positions,
        radii and flags (bit 0 valid, bit 1 immobile, bit 2 linked), parameters in the
        order of :attr:`params`.  This is what the generated C computes.
        """
        s = ca.SX.sym("s", self.ns)
        Nx, Ny, Nr = ca.SX.sym("Nx", K), ca.SX.sym("Ny", K), ca.SX.sym("Nr", K)
        Nf = ca.SX.sym("Nf", K)
        p = ca.SX.sym("p", len(self.params))
        P = {prm.name: p[i] for i, prm in enumerate(self.params)}
        flags = [_flag_bits(Nf[k]) for k in range(K)]
        u = _COMPOSE[self.law](self, s, Nx, Ny, Nr, flags, P, K)
        return ca.Function(
            "reference", [s, Nx, Ny, Nr, Nf, p], [u], ["s", "Nx", "Ny", "Nr", "Nf", "p"], ["u"]
        )

    def step_reference(self, K: int, method: str) -> ca.Function:
        """One integration step with neighbours held: ``(s, Nx, Ny, Nr, Nf, p, dt) -> s+``.

        First order (Eq. (4.1)): q̇ = u, and the returned velocity is u(q) at the start.
        Second order (Eq. (5.1)): q̇ = v, v̇ = u.  ``method``: ``"euler"`` or ``"rk4"``.
        """
        ref = self.reference(K)
        s = ca.SX.sym("s", self.ns)
        Nx, Ny, Nr = ca.SX.sym("Nx", K), ca.SX.sym("Ny", K), ca.SX.sym("Nr", K)
        Nf = ca.SX.sym("Nf", K)
        p = ca.SX.sym("p", len(self.params))
        dt = ca.SX.sym("dt")

        def rate(z: ca.SX) -> ca.SX:
            u = ref(z, Nx, Ny, Nr, Nf, p)
            hold = ca.SX.zeros(self.extra_state)
            if self.order == 1:
                return ca.vertcat(u, ca.SX.zeros(2), hold)
            return ca.vertcat(z[2], z[3], u, hold)

        if method == "euler":
            nxt = s + dt * rate(s)
        elif method == "rk4":
            k1 = rate(s)
            k2 = rate(s + dt / 2 * k1)
            k3 = rate(s + dt / 2 * k2)
            k4 = rate(s + dt * k3)
            nxt = s + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        else:
            raise ModelError(f"unknown step method {method!r}; use 'euler' or 'rk4'")
        if self.order == 1:
            u0 = ref(s, Nx, Ny, Nr, Nf, p)
            nxt = ca.vertcat(nxt[0], nxt[1], u0)
        return ca.Function("step", [s, Nx, Ny, Nr, Nf, p, dt], [nxt[:4]])


def _flag_bits(f: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX]:
    """(valid, immobile, linked) of a flag byte held as a real (bits 0, 1, 2)."""
    b0 = ca.fmod(f, 2)
    b1 = ca.fmod(ca.floor(f / 2), 2)
    b2 = ca.fmod(ca.floor(f / 4), 2)
    return b0 > 0.5, b1 > 0.5, b2 > 0.5


# --------------------------------------------------------------------------- helpers


def algebraic(boundary: Boundary) -> Boundary:
    """The boundary with trig functions of θ expanded into Δx/r, Δy/r (exact rewrite)."""
    if not boundary.s.has(sp.atan2):
        return boundary
    s2 = sp.expand_trig(boundary.s)
    return replace(boundary, s=s2) if not s2.has(sp.atan2) else boundary


def _fn(
    name: str, ins: Sequence[ca.SX], outs: Sequence[ca.SX], in_names: str, out_names: str
) -> ca.Function:
    v = ca.cse(ca.vertcat(*outs))
    return ca.Function(
        name, list(ins), [v[i] for i in range(len(outs))], in_names.split(), out_names.split()
    )


def _syms(names: str) -> list[ca.SX]:
    return [ca.SX.sym(n) for n in names.split()]


_D, _B0, _R = sp.symbols("D B0 R", real=True)


def _rel(xi: ca.SX, yi: ca.SX, xj: ca.SX, yj: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
    """ρ = ‖q_i − q_j‖ and ∇_i ρ (from the model's distance, in relative coordinates so that
    nearby robots lose no precision; ∇_i ρ := (1, 0) at ρ = 0), plus the offsets."""
    dx, dy = xi - xj, yi - yj
    rho_e = center_distance()
    rel = {XI: dx, YI: dy, XJ: 0.0, YJ: 0.0}
    rho = to_casadi(rho_e, rel)
    gx = to_casadi(sp.diff(rho_e, XI), rel)
    gy = to_casadi(sp.diff(rho_e, YI), rel)
    return rho, ca.if_else(rho > 0, gx, 1.0), ca.if_else(rho > 0, gy, 0.0), dx, dy


def _sat_d(
    xi: ca.SX, yi: ca.SX, ri: ca.SX, xj: ca.SX, yj: ca.SX, rj: ca.SX, power: float
) -> tuple[ca.SX, ca.SX, ca.SX]:
    """max(d_ij, d_min) with d_ij of the model (:func:`distance`), and ∇_i d_ij."""
    _, gx, gy, dx, dy = _rel(xi, yi, xj, yj)
    d = to_casadi(distance(), {XI: dx, YI: dy, XJ: 0.0, YJ: 0.0, RI: ri, RJ: rj})
    return ca.fmax(d, _safe_min(D_MIN, power)), gx, gy


def _pair_d(xi: ca.SX, yi: ca.SX, ri: ca.SX, xj: ca.SX, yj: ca.SX, rj: ca.SX, p1: int) -> ca.SX:
    """−1/d_ij^{p1} (Eqs. (4.4)–(4.5)) at d_ij saturated below by D_MIN."""
    d, _, _ = _sat_d(xi, yi, ri, xj, yj, rj, p1)
    return to_casadi(pair_term(p1, _D), {_D: d})


def _shape_fields(m: ShapeModel, x: ca.SX, y: ca.SX) -> list[ca.SX]:
    """∇φ and ∇×ψ at (x, y) by the chain rule through γ and β0 (exact, and much shorter
    than differentiating φ(x, y) as one expression): ∇φ = φ_γ ∇γ + φ_β ∇β0 with
    φ = φ(γ, β0) of Eq. (4.2), likewise ψ (Sec. 4.2.2); ∇×ψ = (∂ψ/∂y, −∂ψ/∂x)."""
    G, B = sp.symbols("G B", real=True)
    from ..model.navigation import phi_of, psi_of

    phi, psi = phi_of(G, B), psi_of(G, B)
    g, b = m.gamma, m.beta0
    parts = sp.Matrix([sp.diff(g, X), sp.diff(g, Y), sp.diff(b, X), sp.diff(b, Y), g, b])
    gv = to_casadi(parts, {X: x, Y: y})
    outer = sp.Matrix([sp.diff(phi, G), sp.diff(phi, B), sp.diff(psi, G), sp.diff(psi, B)])
    ov = to_casadi(outer, {G: gv[4], B: gv[5]})
    gx = ov[0] * gv[0] + ov[1] * gv[2]
    gy = ov[0] * gv[1] + ov[1] * gv[3]
    px = ov[2] * gv[0] + ov[3] * gv[2]
    py = ov[2] * gv[1] + ov[3] * gv[3]
    return [gx, gy, py, -px]


# --------------------------------------------------------------------------- Eq. (4.3)


def _first_order_common(m: ShapeModel, p1: int, key: str, circular: bool) -> dict[str, ca.Function]:
    """phikey, field, sigma and pair kernels shared by Eqs. (4.3) and (4.8)."""
    x, y = _syms("x y")
    px, py = project(m, x, y)
    keyf = theta_key if key == "pseudo" else theta
    phikey = [to_casadi(m.phi, {X: px, Y: py}), keyf(m, px, py)]
    fields = _shape_fields(m, px, py)
    ks = {
        "phikey": _fn("phikey", [x, y], phikey, "x y", "phi key"),
        "field": _fn("field", [x, y], fields, "x y", "gx gy cx cy"),
        # the team integrator's per-robot pass: phikey and field as one function (one
        # projection, one γ, β0 and their derivatives per robot and stage)
        "robot": _fn("robot", [x, y], phikey + fields, "x y", "phi key gx gy cx cy"),
    }
    xi, yi, phii, keyi, ri, xj, yj, phij, keyj, rj = _syms("xi yi phii keyi ri xj yj phij keyj rj")
    term = _pair_d(xi, yi, ri, xj, yj, rj, p1)
    if circular:
        pxi, pyi = project(m, xi, yi)
        pxj, pyj = project(m, xj, yj)
        ahead = ahead_on_circle(m, pxi, pyi, pxj, pyj)
    else:
        ahead = keyj > keyi
    ks["pair"] = _fn(
        "pair",
        [xi, yi, phii, keyi, ri, xj, yj, phij, keyj, rj],
        [term, ca.if_else(phij < phii, term, 0), ca.if_else(ahead, term, 0)],
        "xi yi phii keyi ri xj yj phij keyj rj",
        "term dn dt",
    )
    return ks


def _out_kernel(name: str, sign: float = -1.0) -> ca.Function:
    """u_i = gain (−∇φ f(N_i) + sign ∇×ψ g(T_i)) of Eqs. (4.3)/(4.8) from the fields and the
    priority factors (sign −1: counter-clockwise circulation)."""
    gx, gy, cx, cy, fN, gT, gs = _syms("gx gy cx cy fN gT gain")
    return _fn(
        name,
        [gx, gy, cx, cy, fN, gT, gs],
        [gs * (-gx * fN + sign * cx * gT), gs * (-gy * fN + sign * cy * gT)],
        "gx gy cx cy fN gT gain",
        "ux uy",
    )


def _sigma_kernel(sigma: str, plus: bool = False) -> ca.Function:
    w, t1, t2 = _syms("w t1 t2")
    sig = (
        sigma_plus(W, T1, T2) if plus else sigma_minus(W, T1, T2, corrected=(sigma == "corrected"))
    )
    return _fn("sigma", [w, t1, t2], [to_casadi(sig, {W: w, T1: t1, T2: t2})], "w t1 t2", "s")


def kernels_43(
    boundary: Boundary,
    ws: Workspace,
    *,
    p1: int = 2,
    sigma: str = "corrected",
    clockwise: bool = False,
    theta_order: str = "literal",
    t1: float = 2.0,
    t2: float = 2.0,
    gain: float = 1.0,
    radius: float = 1.0,
) -> KernelSet:
    """Eq. (4.3) with f = σ₋(N_i), g = σ₋(T_i) (Eqs. (4.4)–(4.7))."""
    m = ShapeModel(algebraic(boundary), ws)
    circular = theta_order == "circular"
    ks = _first_order_common(m, p1, "pseudo", circular)
    team = {"robot": ks.pop("robot")}
    ks["sigma"] = _sigma_kernel(sigma)
    ks["out"] = _out_kernel("out", 1.0 if clockwise else -1.0)
    return KernelSet(
        "4.3",
        1,
        ks,
        {
            "phikey": "phi (Eq. (4.2)) and the theta key (a pseudo-angle in theta's order)",
            "field": "grad phi and curl psi (Eq. (4.2), Sec. 4.2.2) at the robot",
            "pair": "-1/d_ij^p1 and its share of N_i (phi_j < phi_i, Eq. (4.4)) and T_i "
            "(j ahead, Eq. (4.5))",
            "sigma": f"sigma_-(w) of Sec. 4.2.3 ({sigma})",
            "out": "u_i = gain (-grad phi_i f(N_i) -/+ curl psi_i g(T_i)), Eq. (4.3)",
        },
        [
            Param("t1", t1, "steepness t1 of sigma_- (Sec. 4.2.3)"),
            Param("t2", t2, "offset t2 of sigma_- (Sec. 4.2.3)"),
            Param("gain", gain, "speed gain (scales time only)"),
            Param("radius", radius, "the robot's own disk radius r_i"),
        ],
        {"p1": p1, "sigma": sigma, "clockwise": clockwise, "theta_order": theta_order},
        team_kernels=team,
    )


def _compose_43(ks: KernelSet, s, Nx, Ny, Nr, flags, P, K):
    k = ks.kernels
    phi, key = k["phikey"](s[0], s[1])
    N: ca.SX = ca.SX(0)
    T: ca.SX = ca.SX(0)
    for j in range(K):
        valid = flags[j][0]
        phj, kj = k["phikey"](Nx[j], Ny[j])
        _, dn, dt = k["pair"](s[0], s[1], phi, key, P["radius"], Nx[j], Ny[j], phj, kj, Nr[j])
        N = N + ca.if_else(valid, dn, 0)
        T = T + ca.if_else(valid, dt, 0)
    fN = k["sigma"](N, P["t1"], P["t2"])
    gT = k["sigma"](T, P["t1"], P["t2"])
    gx, gy, cx, cy = k["field"](s[0], s[1])
    ux, uy = k["out"](gx, gy, cx, cy, fN, gT, P["gain"])
    return ca.vertcat(ux, uy)


# --------------------------------------------------------------------------- Eq. (4.8)


def kernels_48(
    boundary: Boundary,
    ws: Workspace,
    *,
    p1: int = 2,
    sigma: str = "corrected",
    theta_order: str = "literal",
    beta: str = "corrected",
    nbar: str = "corrected",
    vorticity: str = "printed",
    t1: float = 2.0,
    t2: float = 2.0,
    gain: float = 1.0,
    p2: float = 1.0,
    radius: float = 1.0,
) -> KernelSet:
    """Eq. (4.8): Eq. (4.3) plus the vorticity term ∇×β_j/d_ij^{p2} h(q_i, q_j) around
    each immobile neighbour j (Sec. 4.3.1); θ_ij = θ_i − θ_j needs true angles here."""
    m = ShapeModel(algebraic(boundary), ws)
    ks = _first_order_common(m, p1, "theta", theta_order == "circular")
    team = {"robot": ks.pop("robot")}
    ks["sigma"] = _sigma_kernel(sigma)
    sig = sigma_minus(W, T1, T2, corrected=(sigma == "corrected"))
    sigp = sigma_plus(W, T1, T2)
    ks["out"] = _out_kernel("out")
    phii, phik, termk = _syms("phii phik termk")
    ks["nbar"] = _fn(
        "nbar", [phii, phik, termk], [ca.if_else(phik > phii, termk, 0)], "phii phik termk", "dnbar"
    )
    xi, yi, phii2, thi, ri, xj, yj, phij, thj, rj, Nbar, fNv, t1v, t2v, gv, p2v = _syms(
        "xi yi phii thi ri xj yj phij thj rj Nbar fN t1 t2 gain p2"
    )
    # ∇_i β_j by the chain rule through d_ij and β0 (β = β(d, β0) of Eq. (4.8)), with
    # d_ij ≥ D_MIN and β0 ≥ 0 (outside the workspace β0 is 0, and so is its gradient)
    lit = beta == "literal"
    R0s = sp.Symbol("R_0", positive=True)
    dj, ddx, ddy = _sat_d(xi, yi, ri, xj, yj, rj, p2)
    b0e = beta0_obstacle(lit)
    amap = {XI: xi, YI: yi, XJ: xj, YJ: yj, R0s: float(ws.R0)}
    b0raw = to_casadi(b0e, amap)
    inside = b0raw > 0
    b0 = ca.if_else(inside, b0raw, 0.0)
    bb = beta_of(_D, _B0)
    bD = to_casadi(sp.diff(bb, _D), {_D: dj, _B0: b0})
    bB = to_casadi(sp.diff(bb, _B0), {_D: dj, _B0: b0})
    gbx = bD * ddx + ca.if_else(inside, bB * to_casadi(sp.diff(b0e, XI), amap), 0.0)
    gby = bD * ddy + ca.if_else(inside, bB * to_casadi(sp.diff(b0e, YI), amap), 0.0)
    cb = ca.vertcat(gby, -gbx)

    def sm(w: ca.SX) -> ca.SX:
        return to_casadi(sig, {W: w, T1: t1v, T2: t2v})

    def sp_(w: ca.SX) -> ca.SX:
        return to_casadi(sigp, {W: w, T1: t1v, T2: t2v})

    phi_ij, th_ij = phii2 - phij, thi - thj
    if vorticity == "active":  # fN is then f of N_i over the mobile neighbours only
        h = fNv * (sm(Nbar) * sm(phi_ij) - sp_(th_ij) * sp_(phi_ij))
    else:
        h = sm(Nbar) * sm(phi_ij) - fNv * sp_(th_ij) * sp_(phi_ij)
    du = -gv * cb / ca.power(dj, p2v) * h
    ks["vort"] = _fn(
        "vort",
        [xi, yi, phii2, thi, ri, xj, yj, phij, thj, rj, Nbar, fNv, t1v, t2v, gv, p2v],
        [du[0], du[1]],
        "xi yi phii thi ri xj yj phij thj rj Nbar fN t1 t2 gain p2",
        "dux duy",
    )
    return KernelSet(
        "4.8",
        1,
        ks,
        {
            "phikey": "phi (Eq. (4.2)) and theta in [0, 2pi) at a position",
            "field": "grad phi and curl psi at the robot",
            "pair": "-1/d_ij^p1 and its share of N_i (Eq. (4.4)) and T_i (Eq. (4.5))",
            "sigma": f"sigma_-(w) of Sec. 4.2.3 ({sigma})",
            "out": "gain (-grad phi_i f(N_i) - curl psi_i g(T_i)), the first part of Eq. (4.8)",
            "nbar": "one neighbour's share of Nbar_i (phi_k > phi_i)",
            "vort": "-gain curl beta_j / d_ij^p2 h(q_i, q_j), one immobile neighbour (Eq. (4.8))",
        },
        [
            Param("t1", t1, "steepness t1 of sigma_-/sigma_+ (Secs. 4.2.3, 4.2.4)"),
            Param("t2", t2, "offset t2 of sigma_-/sigma_+"),
            Param("gain", gain, "speed gain (scales time only)"),
            Param("p2", p2, "exponent p2 of d_ij in the vorticity term (Eq. (4.8))"),
            Param("radius", radius, "the robot's own disk radius r_i"),
        ],
        {
            "p1": p1,
            "sigma": sigma,
            "theta_order": theta_order,
            "beta": beta,
            "nbar": nbar,
            "vorticity": vorticity,
        },
        team_kernels=team,
    )


def _compose_48(ks: KernelSet, s, Nx, Ny, Nr, flags, P, K):
    k = ks.kernels
    phi, th = k["phikey"](s[0], s[1])
    N: ca.SX = ca.SX(0)
    T: ca.SX = ca.SX(0)
    NA: ca.SX = ca.SX(0)  # N_i over the mobile neighbours (vorticity = "active")
    phj, thj, term = [], [], []
    for j in range(K):
        a, b = k["phikey"](Nx[j], Ny[j])
        t, dn, dt = k["pair"](s[0], s[1], phi, th, P["radius"], Nx[j], Ny[j], a, b, Nr[j])
        phj.append(a)
        thj.append(b)
        term.append(t)
        N = N + ca.if_else(flags[j][0], dn, 0)
        T = T + ca.if_else(flags[j][0], dt, 0)
        NA = NA + ca.if_else(ca.logic_and(flags[j][0], ca.logic_not(flags[j][1])), dn, 0)
    fN = k["sigma"](N, P["t1"], P["t2"])
    fV = k["sigma"](NA, P["t1"], P["t2"]) if ks.options.get("vorticity") == "active" else fN
    gT = k["sigma"](T, P["t1"], P["t2"])
    gx, gy, cx, cy = k["field"](s[0], s[1])
    ux, uy = k["out"](gx, gy, cx, cy, fN, gT, P["gain"])
    u = ca.vertcat(ux, uy)
    literal_nbar = ks.options["nbar"] == "literal"
    for j in range(K):
        Nbar: ca.SX = ca.SX(0)
        for i in range(K):
            if i != j:
                d = k["nbar"](phi, phj[i], term[j] if literal_nbar else term[i])
                Nbar = Nbar + ca.if_else(flags[i][0], d, 0)
        dux, duy = k["vort"](
            s[0], s[1], phi, th, P["radius"], Nx[j], Ny[j], phj[j], thj[j], Nr[j],
            Nbar, fV, P["t1"], P["t2"], P["gain"], P["p2"],
        )  # fmt: skip
        on = ca.logic_and(flags[j][0], flags[j][1])
        u = u + ca.vertcat(ca.if_else(on, dux, 0), ca.if_else(on, duy, 0))
    return u


# --------------------------------------------------------------------------- Fig. 4.13


def _near_kernel(m: ShapeModel) -> ca.Function:
    """1 if a point lies within ``reach`` of ∂S (first-order distance |γ|/‖∇γ‖, Sec. 4.5)."""
    xq, yq, rq = _syms("xq yq reach")
    g = m.gamma
    gv = to_casadi(sp.Matrix([g, sp.diff(g, X), sp.diff(g, Y)]), {X: xq, Y: yq})
    dist = ca.fabs(gv[0]) / ca.fmax(ca.sqrt(gv[1] * gv[1] + gv[2] * gv[2]), 1e-12)
    return _fn("near", [xq, yq, rq], [ca.if_else(dist <= rq, 1.0, 0.0)], "xq yq reach", "flag")


def _hat_fields(
    m: ShapeModel, hm: dict, x: ca.SX, y: ca.SX, fx: ca.SX, fy: ca.SX, fr: ca.SX
) -> list[ca.SX]:
    """φ̂, ∇φ̂ and ∇×ψ̂ of Eqs. (4.11)–(4.12) by the chain rule through s, β_i and β0, with
    s − b s0 ≥ D_MIN and β_i = ‖q − q_f‖ − r_f ≥ D_MIN (saturation), then γ̂ itself."""
    from ..model.navigation import gamma_hat_of, phi_hat, psi_hat

    Ss, Bs, Gs, B0s = sp.symbols("S B_i G B_0", real=True)
    a, b, c, d = (sp.nsimplify(hm[k]) for k in ("a", "b", "c", "d"))
    s0 = m.boundary.s0
    gh = gamma_hat_of(Ss, s0, Bs, a, b, c, d)
    bd = m.boundary.s
    base = to_casadi(
        sp.Matrix(
            [bd, sp.diff(bd, X), sp.diff(bd, Y), m.beta0, sp.diff(m.beta0, X), sp.diff(m.beta0, Y)]
        ),
        {X: x, Y: y},
    )
    bsat = float(b * s0)
    s_eff = bsat + ca.fmax(base[0] - bsat, D_MIN)
    rho, grx, gry, _, _ = _rel(x, y, fx, fy)
    bi = ca.fmax(rho - fr, D_MIN)
    ghv = to_casadi(sp.Matrix([gh, sp.diff(gh, Ss), sp.diff(gh, Bs)]), {Ss: s_eff, Bs: bi})
    ggx = ghv[1] * base[1] + ghv[2] * grx
    ggy = ghv[1] * base[2] + ghv[2] * gry
    kap = sp.nsimplify(hm["kappa"])
    ph = phi_hat(Gs, B0s, kap, corrected=hm["form"] == "corrected")
    ps = psi_hat(Gs if hm["orientation"] == "literal" else -Gs, B0s)
    outer = to_casadi(
        sp.Matrix([ph, sp.diff(ph, Gs), sp.diff(ph, B0s), sp.diff(ps, Gs), sp.diff(ps, B0s)]),
        {Gs: ghv[0], B0s: base[3]},
    )
    gx = outer[1] * ggx + outer[2] * base[4]
    gy = outer[1] * ggy + outer[2] * base[5]
    px = outer[3] * ggx + outer[4] * base[4]
    py = outer[3] * ggy + outer[4] * base[5]
    return [outer[0], gx, gy, py, -px, ghv[0]]


def kernels_hybrid(
    boundary: Boundary,
    ws: Workspace,
    *,
    hat: dict,
    p1: int = 2,
    sigma: str = "corrected",
    clockwise: bool = False,
    theta_order: str = "circular",
    t1: float = 2.0,
    t2: float = 2.0,
    gain: float = 1.0,
    radius: float = 1.0,
    reach: float = 4.0,
) -> KernelSet:
    """The hybrid controller of Fig. 4.13: controller I is Eq. (4.3); the first time the
    robot senses an immobile neighbour whose distance to ∂S (|γ|/‖∇γ‖) is at most
    ``reach``, it latches that robot (x_f, y_f, r_f) and switches once to controller II,
    Eq. (4.3) with φ̂, ψ̂ of Eqs. (4.11)–(4.12)."""
    ks43 = kernels_43(
        boundary, ws, p1=p1, sigma=sigma, clockwise=clockwise, theta_order=theta_order,
        t1=t1, t2=t2, gain=gain, radius=radius,
    )  # fmt: skip
    m = ShapeModel(algebraic(boundary), ws)
    ks = dict(ks43.kernels)
    x, y, fx, fy, fr = _syms("x y fx fy fr")
    px, py = project(m, x, y)
    hf = _hat_fields(m, hat, px, py, fx, fy, fr)
    ks["phikey_hat"] = _fn(
        "phikey_hat", [x, y, fx, fy, fr], [hf[0], theta_key(m, px, py)], "x y fx fy fr", "phi key"
    )
    ks["field_hat"] = _fn("field_hat", [x, y, fx, fy, fr], hf[1:5], "x y fx fy fr", "gx gy cx cy")
    ks["out_hat"] = _out_kernel("out_hat")
    ks["near"] = _near_kernel(m)
    docs = dict(ks43.docs)
    docs.update(
        {
            "phikey_hat": "phi-hat (Eqs. (4.11)-(4.12)) about the latched robot; theta key",
            "field_hat": "grad phi-hat and curl psi-hat (Sec. 4.5) about the latched failed robot",
            "out_hat": "u_i of controller II: gain (-grad phi-hat f(N_i) - curl psi-hat g(T_i))",
            "near": "1 if a point is within reach of dS (distance |gamma|/|grad gamma|)",
        }
    )
    params = [
        *ks43.params,
        Param(
            "reach",
            reach,
            "detection reach R: immobile neighbours this close to dS trigger the switch",
        ),
    ]
    opts = dict(ks43.options)
    opts.update({"hat": hat})
    return KernelSet("hybrid", 1, ks, docs, params, opts, extra_state=4)


def _compose_hybrid(ks: KernelSet, s, Nx, Ny, Nr, flags, P, K):
    k = ks.kernels
    mode, fx, fy, fr = s[4], s[5], s[6], s[7]
    u1 = _compose_43(ks, s, Nx, Ny, Nr, flags, P, K)
    phi, key = k["phikey_hat"](s[0], s[1], fx, fy, fr)
    N: ca.SX = ca.SX(0)
    T: ca.SX = ca.SX(0)
    for j in range(K):
        phj, kj = k["phikey_hat"](Nx[j], Ny[j], fx, fy, fr)
        _, dn, dt = k["pair"](s[0], s[1], phi, key, P["radius"], Nx[j], Ny[j], phj, kj, Nr[j])
        N = N + ca.if_else(flags[j][0], dn, 0)
        T = T + ca.if_else(flags[j][0], dt, 0)
    fN = k["sigma"](N, P["t1"], P["t2"])
    gT = k["sigma"](T, P["t1"], P["t2"])
    gx, gy, cx, cy = k["field_hat"](s[0], s[1], fx, fy, fr)
    ux, uy = k["out_hat"](gx, gy, cx, cy, fN, gT, P["gain"])
    on = mode > 0.5
    return ca.vertcat(ca.if_else(on, ux, u1[0]), ca.if_else(on, uy, u1[1]))


def update_mode(
    ks: KernelSet, s: list[float], nb: list[tuple[float, float, float, int]], n: int, p: dict
) -> tuple[list[float], int]:
    """Fig. 4.13's switch, as the generated C does it: a robot in mode 0 latches the first
    valid, immobile neighbour within ``reach`` of it (d_ij ≤ reach) that lies within
    ``reach`` of ∂S, and enters mode 1 for good.  Returns the new state and 1 if it switched."""
    s = list(s)
    if s[4] > 0.5 or not 0 <= n:
        return s, 0
    for x, y, r, f in nb[:n]:
        if not (f & 1 and f & 2):
            continue
        dij = float(np.hypot(x - s[0], y - s[1])) - (p["radius"] + r)
        if dij <= p["reach"] and float(ks.kernels["near"](x, y, p["reach"])) > 0.5:
            return [*s[:4], 1.0, x, y, r], 1
    return s, 0


# --------------------------------------------------------------------------- Eq. (5.3)


def kernels_53(
    boundary: Boundary,
    ws: Workspace,
    *,
    k1: int = 4,
    k2: int = 4,
    repulsive: bool = True,
    attractive: bool = False,
    c: float = 1.0,
    Delta: float = 10.0,
) -> KernelSet:
    """Eq. (5.3): u_i = −∇f(q_i) − c v_i − Σ_j ∇_i g_ij, f = γ² (Sec. 5.2.2), g_ij of
    Eq. (5.4) over sensed neighbours and of Eq. (5.5) over linked (G^d) neighbours."""
    m = ShapeModel(algebraic(boundary), ws)
    f = m.shape_function
    x, y, vx, vy, cs = _syms("x y vx vy c")
    px, py = project(m, x, y)
    gf = to_casadi(grad(f), {X: px, Y: py})
    ks = {
        "self": _fn(
            "self", [x, y, vx, vy, cs], [-gf[0] - cs * vx, -gf[1] - cs * vy], "x y vx vy c", "ax ay"
        )
    }
    xi, yi, xj, yj, Dl = _syms("xi yi xj yj Delta")
    rho, grx, gry, _, _ = _rel(xi, yi, xj, yj)
    if repulsive:  # ∇_i g = g'(ρ) ∇_i ρ, ρ clamped below
        g = potential("5.4", k1, _R)
        gd = to_casadi(sp.diff(g, _R), {_R: ca.fmax(rho, _safe_min(R_MIN, k1))})
        ks["rep"] = _fn("rep", [xi, yi, xj, yj], [-gd * grx, -gd * gry], "xi yi xj yj", "ax ay")
    if attractive:  # ρ clamped into [R_MIN, Δ − D_MIN]
        g = potential("5.5", k2, _R)
        rs = ca.fmin(ca.fmax(rho, R_MIN), Dl - _safe_min(D_MIN, k2))
        gd = to_casadi(sp.diff(g, _R), {_R: rs, DELTA: Dl})
        ks["att"] = _fn(
            "att", [xi, yi, xj, yj, Dl], [-gd * grx, -gd * gry], "xi yi xj yj Delta", "ax ay"
        )
    ux, uy = _syms("ux uy")
    ks["clip"] = _fn(
        "clip",
        [ux, uy],
        [ca.fmax(-U_MAX, ca.fmin(U_MAX, ux)), ca.fmax(-U_MAX, ca.fmin(U_MAX, uy))],
        "ux uy",
        "cx cy",
    )
    docs = {"self": "-grad f(q_i) - c v_i with f = gamma^2 (Sec. 5.2.2, Eq. (5.3))"}
    if repulsive:
        docs["rep"] = (
            f"-grad_i g_ij, g_ij = 1/||q_i - q_j||^{k1} (Eq. (5.4)), for a sensed neighbour"
        )
    if attractive:
        docs["att"] = (
            f"-grad_i g_ij, g_ij = 1/(Delta - ||q_i - q_j||)^{k2} (Eq. (5.5)), for a G^d neighbour"
        )
    docs["clip"] = f"each component of u clipped to [-{U_MAX:g}, {U_MAX:g}] (saturation)"
    return KernelSet(
        "5.3",
        2,
        ks,
        docs,
        [
            Param("c", c, "damping c (Eq. (5.3))"),
            Param("Delta", Delta, "proximity range Delta of Eq. (5.5)"),
        ],
        {"k1": k1, "k2": k2, "repulsive": repulsive, "attractive": attractive},
    )


def _compose_53(ks: KernelSet, s, Nx, Ny, Nr, flags, P, K):
    k = ks.kernels
    ax, ay = k["self"](s[0], s[1], s[2], s[3], P["c"])
    u = ca.vertcat(ax, ay)
    for j in range(K):
        valid, _, linked = flags[j]
        if "rep" in k:
            a, b = k["rep"](s[0], s[1], Nx[j], Ny[j])
            u = u + ca.vertcat(ca.if_else(valid, a, 0), ca.if_else(valid, b, 0))
        if "att" in k:
            a, b = k["att"](s[0], s[1], Nx[j], Ny[j], P["Delta"])
            u = u + ca.vertcat(ca.if_else(linked, a, 0), ca.if_else(linked, b, 0))
    cx, cy = k["clip"](u[0], u[1])
    return ca.vertcat(cx, cy)


# --------------------------------------------------------------------------- user laws


def _sum_factors(
    exprs: list[sp.Expr], sums: set[sp.Symbol], params: set[sp.Symbol]
) -> tuple[list[sp.Expr], list[tuple[sp.Symbol, sp.Expr]]]:
    """The largest subexpressions of ``exprs`` over the neighbour sums and parameters alone
    that read a sum (σ₋(N_i, t1, t2) of Eq. (4.3)), each replaced by a fresh symbol:
    (the rewritten expressions, [(symbol, subexpression)] in a fixed order)."""
    found: dict[sp.Expr, None] = {}

    def walk(e: sp.Expr) -> None:
        fs = e.free_symbols
        if not e.is_Symbol and fs & sums and fs <= sums | params:
            found.setdefault(e)
            return
        for a in e.args:
            walk(a)

    for e in exprs:
        walk(e)
    pairs = [(sp.Symbol(f"_sumf{i}"), e) for i, e in enumerate(sorted(found, key=sp.srepr))]
    sub = {e: g for g, e in pairs}
    return [e.xreplace(sub) for e in exprs], pairs


def kernels_user(law: UserLaw, *, radius: float = 1.0) -> KernelSet:
    """A user law (:mod:`shapeverify.user_law`): ``self`` = the field term F, ``pair`` = one
    neighbour's term P, ``sat`` = the speed saturation.  F is cut like the built-in laws
    (Eq. (4.3): σ₋ of the sums, the fields at the robot, then u): ``sumf`` evaluates the
    largest subterms over the neighbour sums and parameters alone (σ₋(N_i, t1, t2)),
    ``own`` the names at the robot's position that F reads (∇φ_i, ∇×ψ_i, ..., one
    projection), and ``self`` combines them — the same expression, fewer values live across
    math calls (fig4_9 as data on the Cortex-M4F: 2,212 B / 104 B, was 2,288 / 128; with
    φ and the key once per robot, below: 2,264 / 96, the built-in law's 2,212 / 96 plus
    the 52 B of the EDOMAIN check of a user law's u).
    Each documented name is mapped to the model's quantity: φ, ∇φ, ∇×ψ through the chain
    rule of :func:`_shape_fields` at the projected position (like Eq. (4.3)), γ, ∇γ, β0 at
    it too; the own x, y as given; d_ij as max(d_ij, D_MIN) and ρ as max(ρ, R_MIN)
    (saturations, documented above)."""
    m = ShapeModel(algebraic(law.boundary), law.workspace)
    fpar, ppar, spar, gpar, ph = law.parsed()
    names = [n for n, _ in law.params]
    P = {n: ca.SX.sym(n) for n in names}
    sn = law.sum_names
    S = {n: ca.SX.sym(f"S_{n}") for n in sn}
    W = {f"{n}{WITHOUT_J}": ca.SX.sym(f"W_{n}") for n in sn}  # the sums without slot j
    x, y, vx, vy, rad = _syms("x y vx vy radius")

    # the own names, at the robot's projected position (one projection for all of them)
    pxi, pyi = project(m, x, y)
    gx, gy, cx, cy = _shape_fields(m, pxi, pyi)
    g = m.gamma
    gv = to_casadi(sp.Matrix([g, sp.diff(g, X), sp.diff(g, Y), m.beta0, m.phi]), {X: pxi, Y: pyi})
    here = {
        "x": x, "y": y, "vx": vx, "vy": vy, "r_i": rad,
        "gamma": gv[0], "gamma_x": gv[1], "gamma_y": gv[2], "beta0": gv[3], "phi": gv[4],
        "phi_x": gx, "phi_y": gy, "curl_x": cx, "curl_y": cy, "theta": theta(m, pxi, pyi),
    }  # fmt: skip

    def translate(exprs: list[sp.Expr], values: dict[str, ca.SX]) -> list[ca.SX]:
        mp = {ph[k]: v for k, v in {**values, **P}.items() if k in ph}
        return [to_casadi(e, mp) for e in exprs]

    own = [x, y, vx, vy, rad]
    pnames = " ".join(names)
    snames = " ".join(f"S_{n}" for n in sn)
    # the own names the field term reads, in one kernel of the position (``own``: one
    # projection), and the field term over their values (``self``): the split the built-in
    # laws have (field, then out), so the C compiler keeps as few values live
    # and the factors of the sums alone (σ₋(N_i) of Eq. (4.3)) first (``sumf``): the values
    # that live across its math calls are then the sums', not the own names'
    fpar, factors = _sum_factors(fpar, {ph[n] for n in sn}, {ph[n] for n in names})
    used_f = set().union(*(e.free_symbols for e in fpar))
    own_names = [k for k in here if k not in ("x", "y", "vx", "vy", "r_i") and ph.get(k) in used_f]
    osym = {k: ca.SX.sym(f"o_{k}") for k in own_names}
    gsym = [ca.SX.sym(f"g{i}") for i in range(len(factors))]
    ks = {}
    if factors:
        ks["sumf"] = _fn(
            "sumf", [*P.values(), *S.values()], translate([e for _, e in factors], S),
            f"{pnames} {snames}", " ".join(f"g{i}" for i in range(len(factors))),
        )  # fmt: skip
    if own_names:
        ks["own"] = _fn(
            "own", [x, y], [here[k] for k in own_names], "x y",
            " ".join(f"o_{k}" for k in own_names),
        )  # fmt: skip
    gmap = {g: v for (g, _), v in zip(factors, gsym, strict=True)}
    ks["self"] = _fn(
        "self", [*own, *osym.values(), *gsym, *P.values(), *S.values()],
        [to_casadi(e, {**gmap, **{ph[k]: v for k, v in {**here, **osym, **S, **P}.items()
                                  if k in ph}}) for e in fpar],
        f"x y vx vy radius {' '.join(f'o_{k}' for k in own_names)} "
        f"{' '.join(f'g{i}' for i in range(len(factors)))} {pnames} {snames}", "fx fy",
    )  # fmt: skip
    xj, yj, rj, imj = _syms("xj yj rj imj")
    rho, _, _, dx, dy = _rel(x, y, xj, yj)
    d = to_casadi(distance(), {XI: dx, YI: dy, XJ: 0.0, YJ: 0.0, RI: rad, RJ: rj})
    pxj, pyj = project(m, xj, yj)
    phi_j = to_casadi(m.phi, {X: pxj, Y: pyj})
    values = {
        **here,
        "x_j": xj,
        "y_j": yj,
        "r_j": rj,
        "rho": ca.fmax(rho, R_MIN),
        "d_ij": ca.fmax(d, D_MIN),
        "phi_j": phi_j,
        # the indicators of Eqs. (4.4)-(4.5) at the projected positions, as in Eq. (4.3)
        "below_j": ca.if_else(phi_j < here["phi"], 1, 0),
        "ahead_j": ca.if_else(theta_key(m, pxi, pyi) < theta_key(m, pxj, pyj), 1, 0),
        "ahead_ccw_j": ca.if_else(ahead_on_circle(m, pxi, pyi, pxj, pyj), 1, 0),
        "above_j": ca.if_else(phi_j > here["phi"], 1, 0),
        "theta_j": theta(m, pxj, pyj),
        # a 0/1 select, not the input itself: immobile_j * P is then P where the neighbour
        # is immobile and 0 elsewhere, even where P is undefined (coincident robots)
        "immobile_j": ca.if_else(imj > 0, 1, 0),
    }
    at = {XI: x, YI: y, XJ: xj, YJ: yj, RI: rad, RJ: rj}
    values.update({k: to_casadi(e, at) for k, e in law.curl_beta().items()})
    # which sums the pair term reads, and whether it reads any S_without_j
    used = set().union(*(e.free_symbols for e in ppar)) if ppar else set()
    wj = [n for n in sn if ph[f"{n}{WITHOUT_J}"] in used]
    # whether the law reads immobile_j (the golden vectors then flag immobile neighbours)
    reads_imm = any(ph["immobile_j"] in e.free_symbols for e in [*ppar, *spar])
    sp_in = [*S.values(), *(W[f"{n}{WITHOUT_J}"] for n in wj)]
    sp_names = " ".join([*(f"S_{n}" for n in sn), *(f"W_{n}" for n in wj)])
    # a law whose pair term is identically 0 (the seed's Eq. (4.3): all of it in sums) gets
    # no pair kernel and no second neighbour loop
    has_pair = any(e != 0 for e in ppar)

    def pair_and_sums(
        tag: str, vals: dict[str, ca.SX], extra: list[ca.SX], extra_names: str
    ) -> dict[str, ca.Function]:
        """The pair and sums kernels over the name values ``vals`` (``extra``: inputs
        after the neighbour's flag), named pair<tag>, sums<tag>."""
        out = {}
        head = [*own, xj, yj, rj, imj, *extra]
        names_in = f"x y vx vy radius xj yj rj imj {extra_names} {pnames}"
        if has_pair:
            out[f"pair{tag}"] = _fn(
                f"pair{tag}", [*head, *P.values(), *sp_in],
                translate(ppar, {**vals, **S, **W}), f"{names_in} {sp_names}", "px py",
            )  # fmt: skip
        if sn:
            out[f"sums{tag}"] = _fn(
                f"sums{tag}", [*head, *P.values()], translate(spar, vals), names_in,
                " ".join(f"s_{n}" for n in sn),
            )  # fmt: skip
        return out

    ks.update(pair_and_sums("", values, [], ""))
    has_graph = law.has_graph_pair
    if has_graph:  # the term of each desired-graph neighbour (linked slots, Eq. (5.3))
        ks["gpair"] = _fn(
            "gpair", [*own, xj, yj, rj, *P.values()], translate(gpar, values),
            f"x y vx vy radius xj yj rj {pnames}", "gx gy",
        )  # fmt: skip
    params = [Param("radius", radius, "the robot's own disk radius r_i")]
    params += [Param(n, v, f"user parameter {n}") for n, v in law.params]
    docs = {"self": "the field term F(q_i) of the user law: " + ", ".join(law.field_text)}
    if has_pair:
        docs["pair"] = "one sensed neighbour's term P(q_i, q_j): " + ", ".join(law.pair_text)
    if has_graph:
        docs["gpair"] = "one desired-graph neighbour's term G(q_i, q_j): " + ", ".join(
            law.graph_text
        )
    if sn:
        docs["sums"] = "one sensed neighbour's share of each neighbour sum: " + ", ".join(
            f"{n} += {t}" for n, t in law.sums
        )
    team: dict[str, ca.Function] = {}
    if law.order == 1 and not has_graph:
        # φ and the θ key computed once per robot, as the built-in laws do: the sum and
        # pair kernels take the robot's and the neighbour's (sums_k, pair_k; the same
        # expressions, so the same values as sums and pair).  A robot's controller gets
        # them from phikey (once for itself, once per neighbour slot: 2,264 B / 96 B for
        # fig4_9 as data on the Cortex-M4F, against 2,212 / 104 with the projections
        # inside every sums call); the team integrator's keyed entry from the records its
        # per-robot pass (robot) fills once per RK4 stage
        phii_in, keyi_in, phij_in, keyj_in = _syms("phii keyi phij keyj")
        zero = ca.SX(0)
        # the robot's record also carries the own names F reads (up to the record's four
        # field slots: ∇φ and ∇×ψ for the seed's laws), so the keyed entry does not
        # evaluate them again (``field`` of the keyed entry, options["user_own_in_field"])
        carried = own_names if len(own_names) <= 4 else []
        slots = [here[k] for k in carried] + [zero] * (4 - len(carried))
        team["robot"] = _fn(
            "robot", [x, y], [here["phi"], theta_key(m, pxi, pyi), *slots],
            "x y", "phi key gx gy cx cy",
        )  # fmt: skip
        kv = {  # the robot's own φ and key come from its record too
            **values,
            "phi": phii_in,
            "phi_j": phij_in,
            "below_j": ca.if_else(phij_in < phii_in, 1, 0),
            "above_j": ca.if_else(phij_in > phii_in, 1, 0),
            "ahead_j": ca.if_else(keyi_in < keyj_in, 1, 0),
        }
        rec_in = [phii_in, keyi_in, phij_in, keyj_in]
        keyed = pair_and_sums("_k", kv, rec_in, "phii keyi phij keyj")
        for k in ("sums", "pair"):
            if k in ks:
                del ks[k]
                ks[f"{k}_k"] = keyed[f"{k}_k"]
                docs[f"{k}_k"] = docs.pop(k) + " (phi and the theta key given)"
        ks["phikey"] = _fn(
            "phikey", [x, y], [here["phi"], theta_key(m, pxi, pyi)], "x y", "phi key"
        )
        docs["phikey"] = "phi (Eq. (4.2)) and the theta key (a pseudo-angle) of a robot"
    sn2 = [n for n, _ in law.switched_sums]
    if law.has_switch:  # Fig. 4.13: the law after the switch, about the latched robot
        fpar2, spar2 = law.switched_parsed()
        fx_, fy_, fr_ = _syms("fx fy fr")
        h = law.hat
        hm = {"a": h.a, "b": h.b, "c": h.c, "d": h.d, "kappa": h.kappa, "form": h.form,
              "orientation": h.orientation}  # fmt: skip
        hi = _hat_fields(m, hm, pxi, pyi, fx_, fy_, fr_)
        hj = _hat_fields(m, hm, pxj, pyj, fx_, fy_, fr_)
        hat_here = {
            "phi_hat": hi[0], "phi_hat_x": hi[1], "phi_hat_y": hi[2], "curl_hat_x": hi[3],
            "curl_hat_y": hi[4], "gamma_hat": hi[5], "x_f": fx_, "y_f": fy_, "r_f": fr_,
        }  # fmt: skip
        S2 = {n: ca.SX.sym(f"S_{n}") for n in sn2}
        latch = [fx_, fy_, fr_]
        ks["self2"] = _fn(
            "self2", [*own, *latch, *P.values(), *S2.values()],
            translate(fpar2, {**here, **hat_here, **S2}),
            f"x y vx vy radius fx fy fr {pnames} {' '.join(f'S_{n}' for n in sn2)}", "fx2 fy2",
        )  # fmt: skip
        docs["self2"] = "the field term after the switch (Fig. 4.13): " + ", ".join(
            law.switched_text or ()
        )
        if sn2:
            v2 = {**values, **hat_here, "phi_hat_j": hj[0],
                  "below_hat_j": ca.if_else(hj[0] < hi[0], 1, 0)}  # fmt: skip
            ks["sums2"] = _fn(
                "sums2", [*own, xj, yj, rj, imj, *latch, *P.values()], translate(spar2, v2),
                f"x y vx vy radius xj yj rj imj fx fy fr {pnames}",
                " ".join(f"s_{n}" for n in sn2),
            )  # fmt: skip
            docs["sums2"] = "one neighbour's share of each sum after the switch: " + ", ".join(
                f"{n} += {t}" for n, t in law.switched_sums
            )
        ks["near"] = _near_kernel(m)
        docs["near"] = "1 if a point is within reach of dS (distance |gamma|/|grad gamma|)"
        params.append(
            Param("reach", law.reach, "the switch's reach: a failed neighbour this close to "
                  "the robot and to dS is latched (Fig. 4.13)")
        )  # fmt: skip
    if law.max_speed is not None:
        ux, uy, um = _syms("ux uy max_speed")
        k = um / ca.fmax(ca.sqrt(ux * ux + uy * uy), um)
        ks["sat"] = _fn("sat", [ux, uy, um], [ux * k, uy * k], "ux uy max_speed", "sx sy")
        params.append(Param("max_speed", law.max_speed, "speed bound: |u| <= max_speed"))
        docs["sat"] = "u * max_speed / max(|u|, max_speed) (the law's saturation)"
    return KernelSet(
        "user",
        law.order,
        ks,
        docs,
        params,
        {
            "user_params": names,
            "user_own": own_names,
            "user_factors": len(factors),
            "user_own_in_field": bool(team) and len(own_names) <= 4,
            "team_robot_doc": "phi, the theta key and the own names the field term reads ("
            + ", ".join(own_names if len(own_names) <= 4 else ["none carried"])
            + ") of one robot: the team integrator's per-robot, per-stage pass",
            "saturated": law.max_speed is not None,
            "user_sums": sn,
            "user_pair": has_pair,
            "user_wj": wj,
            "user_immobile": reads_imm,
            "user_graph": has_graph,
            "user_switch": law.has_switch,
            "user_sums2": sn2,
        },
        extra_state=4 if law.has_switch else 0,
        team_kernels=team,
    )


def _compose_user(ks: KernelSet, s, Nx, Ny, Nr, flags, P, K):
    k = ks.kernels
    names = list(ks.options["user_params"])  # type: ignore[call-overload]
    up = [P[n] for n in names]
    own = [s[0], s[1], s[2] if ks.order == 2 else 0.0, s[3] if ks.order == 2 else 0.0]
    sn = list(ks.options.get("user_sums", []))  # type: ignore[call-overload]
    wj = list(ks.options.get("user_wj", []))  # type: ignore[call-overload]
    S = [ca.SX(0) for _ in sn]
    share: list[list[ca.SX]] = []
    imm = [ca.if_else(flags[j][1], 1, 0) for j in range(K)]
    keyed = "phikey" in k
    rec: list[list[ca.SX]] = [[] for _ in range(K)]
    if keyed:
        phi, key = k["phikey"](s[0], s[1])
        for j in range(K):
            rec[j] = [phi, key, *k["phikey"](Nx[j], Ny[j])]
    sums_k, pair_k = ("sums_k", "pair_k") if keyed else ("sums", "pair")
    if sn:  # the neighbour sums first: the field and pair terms read them
        for j in range(K):
            sj = k[sums_k](*own, P["radius"], Nx[j], Ny[j], Nr[j], imm[j], *rec[j], *up)
            sj = [sj] if len(sn) == 1 else list(sj)
            share.append([ca.if_else(flags[j][0], b, 0) for b in sj])
            S = [a + b for a, b in zip(S, share[-1], strict=True)]
    gv = k["sumf"](*up, *S) if "sumf" in k else []
    gv = [gv] if isinstance(gv, ca.SX) else list(gv)
    ov = k["own"](s[0], s[1]) if "own" in k else []
    ov = [ov] if isinstance(ov, ca.SX) else list(ov)
    fx, fy = k["self"](*own, P["radius"], *ov, *gv, *up, *S)
    u = ca.vertcat(fx, fy)
    for j in range(K if pair_k in k else 0):
        Wj = []
        for n in wj:  # the sum over the other slots, in slot order
            w: ca.SX = ca.SX(0)
            for m in range(K):
                if m != j:
                    w = w + share[m][sn.index(n)]
            Wj.append(w)
        a, b = k[pair_k](*own, P["radius"], Nx[j], Ny[j], Nr[j], imm[j], *rec[j], *up, *S, *Wj)
        u = u + ca.vertcat(ca.if_else(flags[j][0], a, 0), ca.if_else(flags[j][0], b, 0))
    for j in range(K if "gpair" in k else 0):  # the desired-graph neighbours (linked)
        a, b = k["gpair"](*own, P["radius"], Nx[j], Ny[j], Nr[j], *up)
        u = u + ca.vertcat(ca.if_else(flags[j][2], a, 0), ca.if_else(flags[j][2], b, 0))
    if "self2" in k:  # Fig. 4.13: in mode 1 the switched law about the latch s[5:8]
        latch = [s[5], s[6], s[7]]
        sn2 = list(ks.options.get("user_sums2", []))  # type: ignore[call-overload]
        S2 = [ca.SX(0) for _ in sn2]
        for j in range(K if sn2 else 0):
            sj = k["sums2"](*own, P["radius"], Nx[j], Ny[j], Nr[j], imm[j], *latch, *up)
            sj = [sj] if len(sn2) == 1 else list(sj)
            S2 = [a + ca.if_else(flags[j][0], b, 0) for a, b in zip(S2, sj, strict=True)]
        f2x, f2y = k["self2"](*own, P["radius"], *latch, *up, *S2)
        on = s[4] > 0.5
        u = ca.vertcat(ca.if_else(on, f2x, u[0]), ca.if_else(on, f2y, u[1]))
    if "sat" in k:
        sx, sy = k["sat"](u[0], u[1], P["max_speed"])
        u = ca.vertcat(sx, sy)
    return u


_COMPOSE: dict[str, Callable[..., ca.SX]] = {
    "4.3": _compose_43,
    "4.8": _compose_48,
    "5.3": _compose_53,
    "hybrid": _compose_hybrid,
    "user": _compose_user,
}
