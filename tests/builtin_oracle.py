"""An independent oracle for the seed's laws in C: Eqs. (4.3), (4.8), Fig. 4.13 and (5.3)
composed by hand from the model's kernels (test code only).

The toolkit cuts every law from its data form (:func:`shapeverify.laws_as_data.data_form`,
:func:`shapeverify.codegen.kernels.kernels_user`); these are the per-law compositions it
shipped before, kept here as a second, separately written composition of the same model
terms, so that a wrong translation of a seed law into data (a sign, a sum over the wrong
neighbours, a missing σ) is caught by ``tests/test_laws_as_data.py``.  The saturations are
the generated C's (projection into W, d_ij ≥ D_MIN, ρ ≥ R_MIN); Eq. (5.3) here also clips u
to ±U_MAX and clamps ρ below Δ for Eq. (5.5), which the data form does not (it returns
EDOMAIN where u is not finite), so comparisons stay where neither applies.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import casadi as ca
import sympy as sp

from shapeverify.casadi_bridge import to_casadi
from shapeverify.codegen.casadi_model import R_MIN, ahead_on_circle, project, theta, theta_key
from shapeverify.codegen.emit import scenario_params
from shapeverify.codegen.kernels import (
    D_MIN,
    KernelSet,
    Param,
    _fn,
    _hat_fields,
    _near_kernel,
    _rel,
    _shape_fields,
    _syms,
    algebraic,
)
from shapeverify.model.boundaries import Boundary, Workspace, X, Y
from shapeverify.model.navigation import ShapeModel, grad, sigma_minus, sigma_plus
from shapeverify.model.pair_terms import (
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
    distance,
    pair_term,
    potential,
)
from shapeverify.scenario import Scenario

#: Eq. (5.3): each component of u is clipped to [−U_MAX, U_MAX] (the saturated potentials
#: reach ~1e15 otherwise, and one integration step would overflow single precision)
U_MAX = 1e6


def _safe_min(base: float, power: float) -> float:
    """A lower bound for a distance raised to ``power`` in a denominator: at least ``base``,
    and large enough that distance^(power + 2) stays a normal single-precision number."""
    return max(base, 10.0 ** (-30.0 / (float(power) + 2.0)))


_D, _B0, _R = sp.symbols("D B0 R", real=True)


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
    opts.update({"hat": hat, "user_switch": True})  # KernelSet.switching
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


_COMPOSE = {"4.3": _compose_43, "4.8": _compose_48, "hybrid": _compose_hybrid, "5.3": _compose_53}


def oracle_kernels(sc: Scenario) -> KernelSet:
    """The hand-composed kernel set of a scenario's built-in law (parameters at the
    scenario's values), whose :meth:`KernelSet.reference` is the oracle's u."""
    c = sc.controller
    b, ws = sc.build_boundary(), sc.build_workspace()
    v = scenario_params(sc)
    first: dict[str, Any] = {
        "p1": c.p1,
        "sigma": c.sigma,
        "theta_order": c.theta_order,
        "t1": float(c.t1),
        "t2": float(c.t2),
        "gain": float(sc.simulation.get("gain", 1.0)),
        "radius": float(sc.robots.radius),
    }
    if c.law == "4.3":
        ks = kernels_43(b, ws, clockwise=c.clockwise, **first)
    elif c.law == "4.8":
        ks = kernels_48(b, ws, beta=c.beta, nbar=c.nbar, vorticity=c.vorticity, p2=v["p2"], **first)
    elif c.law == "hybrid":
        hat = {
            "a": float(c.a), "b": float(c.b), "c": float(c.c_hat), "d": float(c.d),
            "kappa": float(c.kappa), "form": c.phi_hat_form, "orientation": c.psi_hat_orientation,
        }  # fmt: skip
        R = sc.robots.influence_range or 4 * float(sc.robots.radius)
        ks = kernels_hybrid(b, ws, hat=hat, clockwise=c.clockwise, reach=float(R), **first)
    elif c.law == "5.3":
        ks = kernels_53(
            b, ws, k1=c.k1, k2=c.k2, repulsive=c.interaction in ("5.4", "sum"),
            attractive=c.interaction in ("5.5", "sum"), c=float(c.c), Delta=float(c.Delta),
        )  # fmt: skip
    else:
        raise ValueError(f"no oracle for law {c.law!r}")
    return replace(ks, compose=_COMPOSE[ks.law])
