"""A user's own control law, written as data in a scenario's ``[controller]`` table.

A law is one declarative composition of model terms (the form the seed's laws share,
Eqs. (4.3) and (5.3)):

    u_i = sat( F(q_i[, v_i]) + Σ_{j ∈ N_i} P(q_i[, v_i], q_j) )

with ``F`` the *field term* (what the robot computes from its own state and the shape
functions of :mod:`shapeverify.model.navigation`), ``P`` the *pair term* of one sensed
neighbour, and ``sat`` the optional speed saturation u ← u · u_max / max(‖u‖, u_max).
First order (``order = 1``, Eq. (4.1)): q̇_i = u_i.  Second order (``order = 2``,
Eq. (5.1)): q̇_i = v_i, v̇_i = u_i.  N_i are the robots within the scenario's influence
range (first order) or sensing range (second order) of q_i, centre to centre (at most K
of them, nearest first).

.. code-block:: toml

    [controller]
    law = "user"
    [controller.user]
    order = 1
    field = ["-k*phi_x - w*curl_x", "-k*phi_y - w*curl_y"]
    pair = ["c*(x - x_j)/(rho*d_ij**2)", "c*(y - y_j)/(rho*d_ij**2)"]
    max_speed = 4
    [controller.user.params]
    k = 1.5
    w = 0.5
    c = 0.4

The expressions go through the safe parser (:mod:`shapeverify.expr_parser`) over the
names of :mod:`shapeverify.user_law_syntax` and the law's own parameters; every name
stands for the *model's* expression (φ of Eq. (4.2), ∇×ψ of Sec. 4.2.2, d_ij of
Sec. 4.2.3 …), substituted symbolically, so the CasADi function the simulator integrates,
the generated C kernels and the ledger's derivative claims all derive from one sympy
expression per component (:meth:`UserLaw.field`, :meth:`UserLaw.pair`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import sympy as sp

from .casadi_bridge import to_casadi
from .codegen.casadi_model import ahead_by_key, theta_key
from .codegen.casadi_model import theta as casadi_theta
from .model.boundaries import Boundary, Workspace, X, Y, polar
from .model.navigation import ShapeModel, curl_z, grad
from .model.pair_terms import RI, RJ, XI, XJ, YI, YJ, beta_obstacle, center_distance
from .user_law_syntax import (
    HAT_NAMES,
    HAT_PAIR_ONLY,
    PAIR_NAMES,
    WITHOUT_J,
    parse_law,
    parse_switched,
    placeholders,
)

#: own velocity and radius symbols (X, Y of :mod:`shapeverify.model.boundaries` are the position)
VX, VY = sp.symbols("v_x v_y", real=True)
#: the pair indicators below_j and ahead_j in :meth:`UserLaw.pair` / :meth:`UserLaw.sum_terms`
#: (their values: :meth:`UserLaw.indicators`)
BELOW_J, AHEAD_J, AHEAD_CCW_J = sp.symbols("below_j ahead_j ahead_ccw_j", real=True)
#: above_j, immobile_j and θ_i, θ_j, also kept as symbols until their values are known
ABOVE_J, IMMOBILE_J = sp.symbols("above_j immobile_j", real=True)
THETA_I, THETA_J = sp.symbols("theta_i theta_j", real=True)
#: below_hat_j (φ̂_j < φ̂_i) and the latched failed robot of the switch (Fig. 4.13)
BELOW_HAT_J = sp.Symbol("below_hat_j", real=True)
XF, YF, RF = sp.symbols("x_f y_f r_f", real=True)


@dataclass(frozen=True)
class UserLaw:
    """A user law for one boundary and workspace: the symbolic terms and their CasADi form.

    Parameters
    ----------
    boundary, workspace:
        The shape S and the workspace W (:mod:`shapeverify.model.boundaries`).
    field, pair:
        The two components of the field term F and the pair term P, as written.
    params:
        Parameter names and values, in the order of the generated parameter struct.
    order:
        1 (q̇ = u, Eq. (4.1)) or 2 (v̇ = u, Eq. (5.1)).
    max_speed:
        The saturation bound u_max, or None for none.
    sums:
        Named neighbour sums S = Σ_{j ∈ N_i} s(q_i, q_j), as (name, expression over the
        pair names): the field and pair terms may use S inside any function — N_i and T_i of
        Eqs. (4.4)–(4.5) under σ₋ in Eq. (4.3) — and the pair term ``S_without_j``.
    graph_text:
        The term G(q_i[, v_i], q_j) of each neighbour j in the desired graph G^d (the
        scenario's ``[controller] graph``), summed over A^d_ij = 1 as in Eq. (5.3): the
        proximity maintenance of Eq. (5.5).
    """

    boundary: Boundary
    workspace: Workspace
    field_text: tuple[str, str]
    pair_text: tuple[str, str]
    params: tuple[tuple[str, float], ...]
    order: int = 1
    max_speed: float | None = None
    sums: tuple[tuple[str, str], ...] = ()
    graph_text: tuple[str, str] = ("0", "0")
    switched_text: tuple[str, str] | None = None
    switched_sums: tuple[tuple[str, str], ...] = ()
    #: the φ̂, ψ̂ model of the switch (:class:`shapeverify.model.hat.HatModel`, in X, Y
    #: and the latched robot's x_f, y_f, r_f) and the switch's reach
    hat: Any = None
    reach: float = 0.0

    @property
    def has_switch(self) -> bool:
        """Whether the law switches once to a second field term (Fig. 4.13)."""
        return self.switched_text is not None

    @property
    def has_graph_pair(self) -> bool:
        """Whether the graph pair term (Σ over the desired graph G^d) is not identically 0."""
        return any(e != 0 for e in self._terms[3])

    @property
    def sum_names(self) -> list[str]:
        return [n for n, _ in self.sums]

    @property
    def sum_symbols(self) -> dict[str, sp.Symbol]:
        """The symbol each neighbour sum stands for in :meth:`field`."""
        return {n: sp.Symbol(f"S_{n}", real=True) for n in self.sum_names}

    @property
    def without_symbols(self) -> dict[str, sp.Symbol]:
        """The symbol each ``S_without_j`` stands for in :meth:`pair`."""
        return {f"{n}{WITHOUT_J}": sp.Symbol(f"W_{n}", real=True) for n in self.sum_names}

    @property
    def model(self) -> ShapeModel:
        return ShapeModel(self.boundary, self.workspace)

    @property
    def param_symbols(self) -> dict[str, sp.Symbol]:
        return {n: sp.Symbol(f"p_{n}", real=True) for n, _ in self.params}

    def _names(
        self, model: ShapeModel, q: tuple[sp.Expr, sp.Expr], r: sp.Expr
    ) -> dict[str, sp.Expr]:
        sub = {X: q[0], Y: q[1]}
        gphi, cpsi, ggam = grad(model.phi), curl_z(model.psi), grad(model.gamma)

        def at(e: sp.Expr) -> sp.Expr:
            return e.subs(sub, simultaneous=True)

        return {
            "x": q[0],
            "y": q[1],
            "r_i": r,
            "gamma": at(model.gamma),
            "gamma_x": at(ggam[0]),
            "gamma_y": at(ggam[1]),
            "beta0": at(model.beta0),
            "phi": at(model.phi),
            "phi_x": at(gphi[0]),
            "phi_y": at(gphi[1]),
            "curl_x": at(cpsi[0]),
            "curl_y": at(cpsi[1]),
            "theta": THETA_I,
            "vx": VX,
            "vy": VY,
        }

    @cached_property
    def _terms(self) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr], list[sp.Expr]]:
        return parse_law(
            self.field_text, self.pair_text, dict(self.sums), [n for n, _ in self.params],
            self.order, self.graph_text,
        )  # fmt: skip

    def parsed(
        self,
    ) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr], list[sp.Expr], dict[str, sp.Symbol]]:
        """The field, pair, neighbour-sum and graph-pair terms over placeholder symbols (one per
        documented name, parameter and sum), and the placeholders: code generation maps
        each name to its own (saturated, chain-ruled) CasADi value of the same model
        quantity, and each sum name to the sum it accumulates."""
        return (*self._terms, self._all_placeholders())

    def _all_placeholders(self) -> dict[str, sp.Symbol]:
        names = [n for n, _ in self.params]
        sums = {*self.sum_names, *(n for n, _ in self.switched_sums)}
        return placeholders(
            [*PAIR_NAMES, *HAT_NAMES, *HAT_PAIR_ONLY, *names, *sums, *self.without_symbols]
        )

    def _substitute(self, parsed: list[sp.Expr], values: Mapping[str, sp.Expr]) -> sp.Matrix:
        ph = self._all_placeholders()
        switched = {n: sp.Symbol(f"S_{n}", real=True) for n, _ in self.switched_sums}
        full = {
            **values, **self.param_symbols, **switched, **self.sum_symbols,
            **self.without_symbols,
        }  # fmt: skip
        sub = {ph[n]: full[n] for n in ph if n in full}
        return sp.Matrix([e.xreplace(sub) for e in parsed])

    def field(self, model: ShapeModel | None = None) -> sp.Matrix:
        """F(q_i[, v_i], S) in (X, Y, VX, VY, RI), the parameter symbols and the sums'
        symbols (:attr:`sum_symbols`); ``model`` defaults to the law's own (code generation
        passes the trig-free algebraic form)."""
        m = model or self.model
        return self._substitute(self._terms[0], self._names(m, (X, Y), RI))

    def _pair_names(self, m: ShapeModel) -> dict[str, sp.Expr]:
        names = self._names(m, (XI, YI), RI)
        rho = center_distance()
        names.update(
            {
                "x_j": XJ,
                "y_j": YJ,
                "r_j": RJ,
                "rho": rho,
                "d_ij": rho - (RI + RJ),
                "phi_j": m.phi.subs({X: XJ, Y: YJ}, simultaneous=True),
                "below_j": BELOW_J,
                "ahead_j": AHEAD_J,
                "ahead_ccw_j": AHEAD_CCW_J,
                "above_j": ABOVE_J,
                "theta_j": THETA_J,
                "immobile_j": IMMOBILE_J,
            }
        )
        names.update(self.curl_beta())
        return names

    def curl_beta(self) -> dict[str, sp.Expr]:
        """∇_i × (0, 0, β_j) of Eq. (4.8) in (XI, YI, XJ, YJ, RI, RJ), with β0 at q_j (the
        corrected form) and at q_i (as printed): the names curl_beta[_printed]_x/_y."""
        R0 = sp.nsimplify(self.workspace.R0)
        out = {}
        for tag, literal in (("", False), ("_printed", True)):
            b = beta_obstacle(literal).subs(sp.Symbol("R_0", positive=True), R0)
            out[f"curl_beta{tag}_x"] = sp.diff(b, YI)
            out[f"curl_beta{tag}_y"] = -sp.diff(b, XI)
        return out

    def pair(self, model: ShapeModel | None = None) -> sp.Matrix:
        """P(q_i[, v_i], q_j) in (XI, YI, VX, VY, RI, XJ, YJ, RJ), the parameters, the sums'
        symbols (:attr:`sum_symbols`, :attr:`without_symbols`) and those of
        :meth:`indicators` (below_j, ahead_j, θ …) and :data:`IMMOBILE_J`."""
        m = model or self.model
        return self._substitute(self._terms[1], self._pair_names(m))

    @cached_property
    def _switched_terms(self) -> tuple[list[sp.Expr], list[sp.Expr]]:
        if self.switched_text is None:
            return [], []
        return parse_switched(
            self.switched_text, dict(self.switched_sums), [n for n, _ in self.params]
        )

    def switched_parsed(self) -> tuple[list[sp.Expr], list[sp.Expr]]:
        """The switched field and sum terms over the placeholders of :meth:`parsed`."""
        return self._switched_terms

    def _hat_names(self, q: tuple[sp.Expr, sp.Expr]) -> dict[str, sp.Expr]:
        h = self.hat
        sub = {X: q[0], Y: q[1]}

        def at(e: sp.Expr) -> sp.Expr:
            return e.subs(sub, simultaneous=True)

        gp, cp = h.grad_phi(), h.curl_psi()
        return {
            "gamma_hat": at(h.gamma), "phi_hat": at(h.phi),
            "phi_hat_x": at(gp[0]), "phi_hat_y": at(gp[1]),
            "curl_hat_x": at(cp[0]), "curl_hat_y": at(cp[1]),
            "x_f": XF, "y_f": YF, "r_f": RF,
        }  # fmt: skip

    def switched_field(self) -> sp.Matrix:
        """The field term after the switch (Fig. 4.13) in (X, Y, RI), x_f, y_f, r_f, the
        parameters and its sums' symbols ``S_<name>``."""
        names = {**self._names(self.model, (X, Y), RI), **self._hat_names((X, Y))}
        return self._substitute(self._switched_terms[0], names)

    def switched_sum_terms(self) -> sp.Matrix:
        """One neighbour's share of each sum of the law after the switch, like
        :meth:`sum_terms`, with φ̂_j and below_hat_j (:data:`BELOW_HAT_J`)."""
        names = {**self._pair_names(self.model), **self._hat_names((XI, YI))}
        names["phi_hat_j"] = self.hat.phi.subs({X: XJ, Y: YJ}, simultaneous=True)
        names["below_hat_j"] = BELOW_HAT_J
        return self._substitute(self._switched_terms[1], names)

    def graph_pair(self, model: ShapeModel | None = None) -> sp.Matrix:
        """G(q_i[, v_i], q_j) of a desired-graph neighbour, like :meth:`pair`."""
        m = model or self.model
        return self._substitute(self._terms[3], self._pair_names(m))

    def sum_terms(self, model: ShapeModel | None = None) -> sp.Matrix:
        """One neighbour's share s(q_i, q_j) of each neighbour sum, like :meth:`pair`."""
        m = model or self.model
        return self._substitute(self._terms[2], self._pair_names(m))

    def theta(self, x: sp.Expr, y: sp.Expr) -> sp.Expr:
        """θ ∈ [0, 2π) of (x, y) about the boundary's centre (Eq. (4.5)), as a Piecewise."""
        cx, cy = (sp.nsimplify(c) for c in self.boundary.center)
        t = polar((cx, cy))[1].subs({X: x, Y: y}, simultaneous=True)  # atan2, in (−π, π]
        return t + 2 * sp.pi * sp.Piecewise((1, t < 0), (0, True))

    def indicators(self, model: ShapeModel | None = None) -> dict[sp.Symbol, sp.Expr]:
        """The symbolic value of below_j (φ_j < φ_i, Eq. (4.4)), above_j (φ_j > φ_i) and
        ahead_j (θ_j > θ_i, θ ∈ [0, 2π) about the boundary's centre, Eq. (4.5)) as
        Piecewise indicators, and of θ_i, θ_j."""
        m = model or self.model
        phi = m.phi
        cx, cy = (sp.nsimplify(c) for c in m.boundary.center)
        theta = self.theta
        pi_, pj = (phi.subs({X: a, Y: b}, simultaneous=True) for a, b in ((XI, YI), (XJ, YJ)))
        cross = (XI - cx) * (YJ - cy) - (YI - cy) * (XJ - cx)
        return {
            BELOW_J: sp.Piecewise((1, pj < pi_), (0, True)),
            ABOVE_J: sp.Piecewise((1, pj > pi_), (0, True)),
            AHEAD_J: sp.Piecewise((1, theta(XJ, YJ) > theta(XI, YI)), (0, True)),
            AHEAD_CCW_J: sp.Piecewise((1, cross > 0), (0, True)),
            THETA_I: theta(XI, YI),
            THETA_J: theta(XJ, YJ),
        }

    def function(self, K: int, KA: int = 2) -> ca.Function:
        """One robot's law over K neighbour slots and KA desired-graph slots (CasADi SX,
        unsaturated distances): ``(q, v, Qx, Qy, mask, imm, rj, Ax, Ay, amask, ar, ri, z,
        p) -> u`` (``imm``: the slot's robot has failed; ``A*``: the graph neighbours,
        summed by the graph pair term; ``z`` = (mode, x_f, y_f, r_f): the switch of
        Fig. 4.13, after which the switched field term and its sums replace the law);
        ``.map(N)`` evaluates the team.  The neighbour sums
        accumulate over the slots in use before the field and pair terms read them
        (``S_without_j`` skips slot j); below_j, above_j, ahead_j and θ are CasADi
        comparisons and atan2 of the model's φ and the boundary's centre."""
        q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
        Qx, Qy, mask, imm, rj = (ca.SX.sym(s, K) for s in ("Qx", "Qy", "mask", "imm", "rj"))
        Ax, Ay, amask, ar = (ca.SX.sym(s, KA) for s in ("Ax", "Ay", "amask", "ar"))
        ri, z = ca.SX.sym("ri"), ca.SX.sym("z", 4)
        psyms = list(self.param_symbols.values())
        p = ca.SX.sym("p", len(psyms) + 1)  # the parameters, then u_max
        pm = {s: p[k] for k, s in enumerate(psyms)}
        xj, yj, rjs, imj = ca.SX.sym("xj"), ca.SX.sym("yj"), ca.SX.sym("rjs"), ca.SX.sym("imj")
        m = self.model

        def theta(x: ca.SX, y: ca.SX) -> ca.SX:  # θ ∈ [0, 2π) about the centre, Eq. (4.5)
            return casadi_theta(m, x, y)

        at_ij = {
            XI: q[0], YI: q[1], VX: v[0], VY: v[1], RI: ri, XJ: xj, YJ: yj, RJ: rjs, **pm,
            THETA_I: theta(q[0], q[1]), THETA_J: theta(xj, yj),
            IMMOBILE_J: ca.if_else(imj > 0, 1, 0),  # a select: immobile_j * P is 0 if mobile
        }  # fmt: skip
        phi_i = to_casadi(m.phi, {X: q[0], Y: q[1]})
        phi_j = to_casadi(m.phi, {X: xj, Y: yj})
        key_i, key_j = theta_key(m, q[0], q[1]), theta_key(m, xj, yj)
        ind = {
            BELOW_J: ca.if_else(phi_j < phi_i, 1, 0),
            ABOVE_J: ca.if_else(phi_j > phi_i, 1, 0),
            AHEAD_J: ca.if_else(key_i < key_j, 1, 0),
            # from the θ keys, as the C kernels read it (the same predicate, the same ties)
            AHEAD_CCW_J: ca.if_else(ahead_by_key(key_i, key_j), 1, 0),
        }
        ns = len(self.sums)
        Sin, Win = ca.SX.sym("S", ns), ca.SX.sym("W", ns)
        sw = {
            **{s: Sin[k] for k, s in enumerate(self.sum_symbols.values())},
            **{s: Win[k] for k, s in enumerate(self.without_symbols.values())},
        }
        Pe = to_casadi(self.pair(), {**at_ij, **ind, **sw})
        pf = ca.Function("pair", [q, v, ri, xj, yj, rjs, imj, p, Sin, Win], [Pe])
        S = ca.SX.zeros(ns)
        shares: list[ca.SX] = []
        if self.sums:
            Se = to_casadi(self.sum_terms(), {**at_ij, **ind})
            sf = ca.Function("sums", [q, v, ri, xj, yj, rjs, imj, p], [Se])
            for k in range(K):
                sh = ca.if_else(mask[k] > 0, sf(q, v, ri, Qx[k], Qy[k], rj[k], imm[k], p), 0)
                shares.append(sh)
                S = S + sh
        F = to_casadi(
            self.field(),
            {X: q[0], Y: q[1], VX: v[0], VY: v[1], RI: ri, **pm, THETA_I: theta(q[0], q[1]),
             **{s: S[k] for k, s in enumerate(self.sum_symbols.values())}},
        )  # fmt: skip
        u = F
        for k in range(K):
            W = ca.SX.zeros(ns)
            for m_ in range(K if self.sums else 0):  # the sums over the other slots
                if m_ != k:
                    W = W + shares[m_]
            Pk = pf(q, v, ri, Qx[k], Qy[k], rj[k], imm[k], p, S, W)
            u = u + ca.if_else(mask[k] > 0, Pk, 0)
        if self.has_graph_pair:
            Ge = to_casadi(self.graph_pair(), {**at_ij, **ind})
            gf = ca.Function("graph_pair", [q, v, ri, xj, yj, rjs, imj, p], [Ge])
            for a in range(KA):
                Ga = gf(q, v, ri, Ax[a], Ay[a], ar[a], 0, p)
                u = u + ca.if_else(amask[a] > 0, Ga, 0)
        if self.has_switch:  # Fig. 4.13: after the switch, the second law replaces the first
            hm = {XF: z[1], YF: z[2], RF: z[3]}
            hphi_i = to_casadi(self.hat.phi, {X: q[0], Y: q[1], **hm})
            hphi_j = to_casadi(self.hat.phi, {X: xj, Y: yj, **hm})
            ind2 = {**ind, BELOW_HAT_J: ca.if_else(hphi_j < hphi_i, 1, 0)}
            n2 = len(self.switched_sums)
            S2 = ca.SX.zeros(n2)
            if n2:
                Se2 = to_casadi(self.switched_sum_terms(), {**at_ij, **ind2, **hm})
                sf2 = ca.Function("sums2", [q, v, ri, xj, yj, rjs, imj, z, p], [Se2])
                for k in range(K):
                    sh = sf2(q, v, ri, Qx[k], Qy[k], rj[k], imm[k], z, p)
                    S2 = S2 + ca.if_else(mask[k] > 0, sh, 0)
            s2 = {
                sp.Symbol(f"S_{n}", real=True): S2[k] for k, (n, _) in enumerate(self.switched_sums)
            }
            F2 = to_casadi(
                self.switched_field(),
                {X: q[0], Y: q[1], RI: ri, **pm, THETA_I: theta(q[0], q[1]), **hm, **s2},
            )
            u = ca.if_else(z[0] > 0.5, F2, u)
        if self.max_speed is not None:
            um = p[len(psyms)]
            u = u * (um / ca.fmax(ca.sqrt(u[0] ** 2 + u[1] ** 2), um))
        return ca.Function(
            "law_user", [q, v, Qx, Qy, mask, imm, rj, Ax, Ay, amask, ar, ri, z, p], [u],
            ["q", "v", "Qx", "Qy", "mask", "imm", "rj", "Ax", "Ay", "amask", "ar", "ri", "z",
             "p"],
            ["u"],
        )  # fmt: skip

    def parameter_vector(self) -> list[float]:
        """Values for the ``p`` input of :meth:`function`."""
        return [v for _, v in self.params] + [float(self.max_speed or 0.0)]


def describe(spec: Any) -> dict[str, Any]:
    """A JSON-ready summary of a user law spec (for results and generated READMEs)."""
    return {
        "order": spec.order,
        "field": list(spec.field),
        "pair": list(spec.pair),
        "sums": dict(spec.sums),
        "max_speed": spec.max_speed,
        "params": dict(spec.params),
    }
