"""The per-robot controllers split into scalar kernels, for C code with a loop over neighbours.

Every law reaches C through its data form: a user law as written, a law of the seed as
:func:`shapeverify.laws_as_data.data_form` writes it (Eqs. (4.3), (4.8), (5.3) and
Fig. 4.13 as compositions of the documented names), so the C, the simulators and the
claims share one composition of the sympy model (:mod:`shapeverify.model`).  The sums of
Eqs. (4.4), (4.5), (4.8) and (5.3) run over neighbours; unrolling them K times (what the
CasADi function of a law does for simulation, :meth:`shapeverify.user_law.UserLaw.function`)
makes code size grow with K.  Here a law u = sat(F + Σ_j P + Σ_{j ∈ G} G) is cut into a
few scalar CasADi functions, each *translated* from the model (:func:`kernels_user`):

* ``phikey``: φ and the θ key of one robot (once for the robot, once per neighbour slot),
* ``sums_k``: one neighbour's share of each neighbour sum (N_i, T_i of Eqs. (4.4)–(4.5)),
* ``sumf``/``own``/``self``: the field term F from the sums' factors (σ₋(N_i) of
  Eq. (4.3)), the names at the robot (∇φ_i, ∇×ψ_i, γ, ...), then F itself,
* ``pair_k``/``gpair``: one sensed neighbour's term P (Eq. (4.8)'s vorticity, −∇_i g_ij of
  Eq. (5.4)) and one desired-graph neighbour's term G (Eq. (5.5)),
* ``phihat``/``own2``/``self2``/``near``: the law after Fig. 4.13's switch (φ̂ once per
  robot and slot; its sums through ``sums_k`` with φ̂ for φ when they are the sums before
  the switch, else ``sums2``; its field term from ``sumf``'s factors when they are F's)
  and the switch's test,
* ``sat``: the law's speed saturation, if it has one.

The generated C and :meth:`KernelSet.reference` compose the *same* kernels: C with a
loop, the reference (CasADi, unrolled over K slots) for the golden vectors.

Rewrites on the way to C, all exact or documented saturations:

* trigonometric functions of θ = atan2(y − c_y, x − c_x) with integer multiples
  (the star's sin(c0 θ + d0)) are expanded into polynomials of cos θ = Δx/r,
  sin θ = Δy/r (``sympy.expand_trig``), so no sinf/cosf/atan2f is needed;
* the printed θ comparison of Eq. (4.5) (θ ∈ [0, 2π) compared as numbers) uses the
  pseudo-angle key 5 − Δx/(|Δx| + |Δy|) (Δy ≥ 0) or 7 + Δx/(|Δx| + |Δy|) (Δy < 0),
  a strictly increasing function of θ on [0, 2π): the same order, no atan2;
* the circular order (``ahead_ccw_j``) is "j ahead of i" ⇔ (q_i − c) × (q_j − c) > 0,
  i.e. sin(θ_j − θ_i) > 0, read from the two keys where the kernels have them
  (:func:`~shapeverify.codegen.casadi_model.ahead_by_key`: the keys' difference in
  (0, 2) ∪ (−4, −2), exact ties kept), so no projection of q_j is computed for it;
* saturation (so that outputs stay finite): positions are projected into the closed
  disk ‖q‖ ≤ R0 and out of the disk ‖q − c‖ < R_MIN about the star's centre (at the
  centre itself, onto c + (R_MIN, 0)) before φ, ψ and f are evaluated; d_ij is
  replaced by max(d_ij, D_MIN) (contact and overlapped disks give the large but finite
  −1/D_MIN^{p1}) and ρ = ‖q_i − q_j‖ by max(ρ, R_MIN); a u that is still not finite
  (Eq. (5.5) at ρ = Δ) is the controller's EDOMAIN, never a number.

Size: the kernels of a law (the sums, the field term's cut, the pair and graph terms, the
switch) share the saturations, the chain-rule helpers and the composition checked against
the simulation laws; one module keeps them from drifting apart.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np
import sympy as sp

from ..casadi_bridge import to_casadi
from ..errors import ModelError
from ..model.boundaries import Boundary, X, Y
from ..model.navigation import ShapeModel
from ..model.pair_terms import (
    RI,
    RJ,
    XI,
    XJ,
    YI,
    YJ,
    center_distance,
    distance,
)
from ..user_law import UserLaw
from ..user_law_syntax import WITHOUT_J
from .casadi_model import R_MIN, ahead_by_key, project, theta, theta_key

#: contact saturation: d_ij is evaluated as max(d_ij, D_MIN) (workspace units)
D_MIN = 1e-3


@dataclass(frozen=True)
class Param:
    """One field of the generated parameter struct."""

    name: str
    default: float
    doc: str


@dataclass
class KernelSet:
    """The kernels of one law for one scenario, and how they compose."""

    law: str  # "user": every law is cut from its data form (shapeverify.laws_as_data)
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
    #: how the kernels compose into u (default: a data form's, :func:`_compose_user`; the
    #: tests' independent oracle of the seed's laws brings its own)
    compose: Callable[..., ca.SX] | None = None
    #: functions the golden vectors evaluate to judge a case's conditioning (never printed):
    #: ``phi`` (x, y) -> φ and ``phi_hat`` (x, y, x_f, y_f, r_f) -> φ̂ (Fig. 4.13)
    probes: dict[str, ca.Function] = field(default_factory=dict)

    @property
    def keyed(self) -> bool:
        """Whether the team integrator runs the law's keyed entry (per-robot records of φ and
        the θ key, gathered for the neighbours: :attr:`team_kernels`)."""
        return "robot" in self.team_kernels

    @property
    def switching(self) -> bool:
        """Whether the law switches once (Fig. 4.13: a law with a switch): its state carries
        the mode and the latched robot."""
        return bool(self.options.get("user_switch"))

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
        u = (self.compose or _compose_user)(self, s, Nx, Ny, Nr, flags, P, K)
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


# --------------------------------------------------------------------------- Fig. 4.13 pieces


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


#: the names a kernel gets as its inputs (the robot's state and radius), not from ``own``
_INPUT_NAMES = ("x", "y", "vx", "vy", "r_i")


def kernels_user(law: UserLaw, *, radius: float = 1.0) -> KernelSet:
    """A user law (:mod:`shapeverify.user_law`): ``self`` = the field term F, ``pair`` = one
    neighbour's term P, ``sat`` = the speed saturation.  F is cut like the built-in laws
    (Eq. (4.3): σ₋ of the sums, the fields at the robot, then u): ``sumf`` evaluates the
    largest subterms over the neighbour sums and parameters alone (σ₋(N_i, t1, t2)),
    ``own`` the names at the robot's position that F reads (∇φ_i, ∇×ψ_i, ..., one
    projection), and ``self`` combines them — the same expression, fewer values live across
    math calls (fig4_9 as data on the Cortex-M4F: 2,212 B / 104 B, was 2,288 / 128; with
    φ and the key once per robot, below: 2,264 / 96, the built-in law's 2,212 / 96 plus
    the 52 B of the EDOMAIN check of a user law's u; 2,088 / 88 with ahead_ccw_j read
    from the keys).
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
    own_names = [k for k in here if k not in _INPUT_NAMES and ph.get(k) in used_f]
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
    key_pi, key_pj = theta_key(m, pxi, pyi), theta_key(m, pxj, pyj)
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
        "ahead_j": ca.if_else(key_pi < key_pj, 1, 0),
        # the circular order from the keys, as everywhere (casadi_model.ahead_by_key)
        "ahead_ccw_j": ca.if_else(ahead_by_key(key_pi, key_pj), 1, 0),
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
        # them from phikey (once for itself, once per neighbour slot: 2,088 B / 88 B for
        # fig4_9 as data on the Cortex-M4F, ahead_ccw_j read from the keys; 2,212 / 104
        # with the projections inside every sums call); the team integrator's keyed entry
        # from the records its per-robot pass (robot) fills once per RK4 stage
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
            "ahead_ccw_j": ca.if_else(ahead_by_key(keyi_in, keyj_in), 1, 0),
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
    probes = {"phi": _fn("phi", [x, y], [here["phi"]], "x y", "phi")} if law.order == 1 else {}
    sn2 = [n for n, _ in law.switched_sums]
    self2_cut, own2 = False, []  # the switched field term cut like F (below)
    if law.has_switch:  # Fig. 4.13: the law after the switch, about the latched robot
        fpar2, spar2 = law.switched_parsed()
        fx_, fy_, fr_ = _syms("fx fy fr")
        h = law.hat
        hm = {"a": h.a, "b": h.b, "c": h.c, "d": h.d, "kappa": h.kappa, "form": h.form,
              "orientation": h.orientation}  # fmt: skip
        hi = _hat_fields(m, hm, pxi, pyi, fx_, fy_, fr_)
        # φ̂ of a robot about the latch: the kernel of the switched sums' φ̂ inputs and the
        # golden vectors' conditioning probe
        phihat = _fn("phihat", [x, y, fx_, fy_, fr_], [hi[0]], "x y fx fy fr", "phh")
        hat_here = {
            "phi_hat": hi[0], "phi_hat_x": hi[1], "phi_hat_y": hi[2], "curl_hat_x": hi[3],
            "curl_hat_y": hi[4], "gamma_hat": hi[5], "x_f": fx_, "y_f": fy_, "r_f": fr_,
        }  # fmt: skip
        S2 = {n: ca.SX.sym(f"S_{n}") for n in sn2}
        latch = [fx_, fy_, fr_]
        # the switched field term cut like F when its factors of the sums are F's (σ₋(N),
        # σ₋(T) of Eq. (4.3) with φ̂ for φ): sumf gives them, own2 the hat names at the
        # robot about the latch, self2 combines (fewer values live across the exp calls)
        s2n = " ".join(f"S_{n}" for n in sn2)
        fpar2c, factors2 = _sum_factors(fpar2, {ph[n] for n in sn2}, {ph[n] for n in names})
        self2_cut = "sumf" in ks and sn2 == sn and factors2 == factors
        if self2_cut:
            used2 = set().union(*(e.free_symbols for e in fpar2c))
            at2 = {**here, **hat_here}
            own2 = [k for k in at2 if k not in _INPUT_NAMES and ph.get(k) in used2]
            o2sym = {k: ca.SX.sym(f"o2_{k}") for k in own2}
            ks["own2"] = _fn(
                "own2", [x, y, *latch], [at2[k] for k in own2], "x y fx fy fr",
                " ".join(f"o2_{k}" for k in own2),
            )  # fmt: skip
            docs["own2"] = "the names the switched field term reads at the robot, about the latch"
            vals2 = {**at2, **o2sym, **S2, **P}
            ks["self2"] = _fn(
                "self2", [*own, *o2sym.values(), *gsym, *P.values(), *S2.values()],
                [to_casadi(e, {**gmap, **{ph[k]: v for k, v in vals2.items() if k in ph}})
                 for e in fpar2c],
                f"x y vx vy radius {' '.join(f'o2_{k}' for k in own2)} "
                f"{' '.join(f'g{i}' for i in range(len(factors)))} {pnames} {s2n}", "fx2 fy2",
            )  # fmt: skip
        else:
            ks["self2"] = _fn(
                "self2", [*own, *latch, *P.values(), *S2.values()],
                translate(fpar2, {**here, **hat_here, **S2}),
                f"x y vx vy radius fx fy fr {pnames} {s2n}", "fx2 fy2",
            )  # fmt: skip
        docs["self2"] = "the field term after the switch (Fig. 4.13): " + ", ".join(
            law.switched_text or ()
        )
        if sn2:
            # φ̂ of the robot and of each neighbour once (phihat), as φ and the key before
            # the switch: the sums' kernel takes them (the same expression at q_i and q_j)
            phh_i, phh_j = _syms("phhi phhj")
            v2 = {**values, **hat_here, "phi_hat": phh_i, "phi_hat_j": phh_j,
                  "below_hat_j": ca.if_else(phh_j < phh_i, 1, 0)}  # fmt: skip
            ks["phihat"] = phihat
            docs["phihat"] = "phi-hat (Eqs. (4.11)-(4.12)) of a robot about the latched one"
            # the switched sums are often the sums before the switch with φ̂ for φ (Fig. 4.13:
            # N with below_hat_j for below_j): then sums_k itself, given φ̂ of the robot and
            # the neighbour for its φ inputs and their θ keys (ahead_ccw_j reads them), is
            # their kernel (no second copy of d_ij, the order and the shares)
            as_before = [e.xreplace({ph["below_hat_j"]: ph["below_j"]}) for e in spar2]
            phi_read = {ph[n] for n in ("phi", "phi_j", "above_j", "ahead_j")}
            shared = (
                "sums_k" in ks and sn2 == sn and as_before == list(spar)
                and not any(e.free_symbols & phi_read for e in spar)
            )  # fmt: skip
            if not shared:
                ks["sums2"] = _fn(
                    "sums2", [*own, xj, yj, rj, imj, *latch, phh_i, phh_j, *P.values()],
                    translate(spar2, v2),
                    f"x y vx vy radius xj yj rj imj fx fy fr phhi phhj {pnames}",
                    " ".join(f"s_{n}" for n in sn2),
                )  # fmt: skip
                docs["sums2"] = "one neighbour's share of each sum after the switch: " + ", ".join(
                    f"{n} += {t}" for n, t in law.switched_sums
                )
            else:
                docs["sums_k"] += "; after the switch, with phi-hat for phi (its sums are these)"
        ks["near"] = _near_kernel(m)
        docs["near"] = "1 if a point is within reach of dS (distance |gamma|/|grad gamma|)"
        probes["phi_hat"] = phihat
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
            "user_sums2_shared": bool(sn2) and "sums2" not in ks,
            "user_self2_cut": self2_cut,
            "user_own2": own2,
        },
        extra_state=4 if law.has_switch else 0,
        team_kernels=team,
        probes=probes,
    )


def _outs(k: ca.Function, *args: object) -> list[ca.SX]:
    """The outputs of a kernel call as a list (CasADi returns a bare value for one output)."""
    r = k(*args)
    return [r] if isinstance(r, ca.SX) else list(r)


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
            sj = _outs(k[sums_k], *own, P["radius"], Nx[j], Ny[j], Nr[j], imm[j], *rec[j], *up)
            share.append([ca.if_else(flags[j][0], b, 0) for b in sj])
            S = [a + b for a, b in zip(S, share[-1], strict=True)]
    gv = _outs(k["sumf"], *up, *S) if "sumf" in k else []
    ov = _outs(k["own"], s[0], s[1]) if "own" in k else []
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
        phh_i = k["phihat"](s[0], s[1], *latch) if sn2 else None
        for j in range(K if sn2 else 0):
            phh_j = k["phihat"](Nx[j], Ny[j], *latch)
            nbj = [Nx[j], Ny[j], Nr[j], imm[j]]
            if ks.options.get("user_sums2_shared"):  # sums_k with φ̂ for φ, the θ keys
                ki, kj = rec[j][1], rec[j][3]
                sj = _outs(k["sums_k"], *own, P["radius"], *nbj, phh_i, ki, phh_j, kj, *up)
            else:
                sj = _outs(k["sums2"], *own, P["radius"], *nbj, *latch, phh_i, phh_j, *up)
            S2 = [a + ca.if_else(flags[j][0], b, 0) for a, b in zip(S2, sj, strict=True)]
        if ks.options.get("user_self2_cut"):  # F's factors of the sums, the hat names, F2
            g2 = _outs(k["sumf"], *up, *S2)
            o2 = _outs(k["own2"], s[0], s[1], *latch) if "own2" in k else []
            f2x, f2y = k["self2"](*own, P["radius"], *o2, *g2, *up, *S2)
        else:
            f2x, f2y = k["self2"](*own, P["radius"], *latch, *up, *S2)
        on = s[4] > 0.5
        u = ca.vertcat(ca.if_else(on, f2x, u[0]), ca.if_else(on, f2y, u[1]))
    if "sat" in k:
        sx, sy = k["sat"](u[0], u[1], P["max_speed"])
        u = ca.vertcat(sx, sy)
    return u
