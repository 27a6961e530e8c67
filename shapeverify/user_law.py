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
names of :data:`FIELD_NAMES` / :data:`PAIR_NAMES` and the law's own parameters; every
name stands for the *model's* expression (φ of Eq. (4.2), ∇×ψ of Sec. 4.2.2, d_ij of
Sec. 4.2.3 …), substituted symbolically, so the CasADi function the simulator integrates,
the generated C kernels and the ledger's derivative claims all derive from one sympy
expression per component (:meth:`UserLaw.field`, :meth:`UserLaw.pair`).
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import casadi as ca
import sympy as sp

from .casadi_bridge import to_casadi
from .codegen.casadi_model import ahead_on_circle, theta_key
from .errors import ExpressionError, ModelError
from .expr_parser import CONSTANTS, FUNCTIONS, parse_expression
from .model.boundaries import Boundary, Workspace, X, Y, polar
from .model.navigation import ShapeModel, curl_z, grad, sigma_minus, sigma_plus
from .model.pair_terms import RI, RJ, XI, XJ, YI, YJ, center_distance

#: Names a field term may use (the robot's own state and the shape functions at q_i).
FIELD_NAMES: dict[str, str] = {
    "x": "x_i, the robot's own position",
    "y": "y_i, the robot's own position",
    "r_i": "the robot's own disk radius",
    "gamma": "γ(q_i) of the boundary (γ < 0 inside S, 0 on ∂S)",
    "gamma_x": "∂γ/∂x at q_i",
    "gamma_y": "∂γ/∂y at q_i",
    "beta0": "β0(q_i) = R0² − ‖q_i‖² of the workspace (Eq. (4.2))",
    "phi": "φ(q_i) = γ²/(γ² + β0), Eq. (4.2)",
    "phi_x": "∂φ/∂x at q_i",
    "phi_y": "∂φ/∂y at q_i",
    "curl_x": "(∇×ψ)_x at q_i, Sec. 4.2.2 (−∇×ψ circulates counter-clockwise)",
    "curl_y": "(∇×ψ)_y at q_i",
    "vx": "the robot's own velocity (order = 2 only)",
    "vy": "the robot's own velocity (order = 2 only)",
}
#: Names a pair term may use, besides those of :data:`FIELD_NAMES`.
PAIR_ONLY: dict[str, str] = {
    "x_j": "the neighbour's position",
    "y_j": "the neighbour's position",
    "r_j": "the neighbour's disk radius",
    "rho": "‖q_i − q_j‖, centre to centre",
    "d_ij": "‖q_i − q_j‖ − (r_i + r_j), the gap of Sec. 4.2.3",
    "phi_j": "φ(q_j), Eq. (4.2)",
    "below_j": "1 if φ_j < φ_i, else 0: the neighbour is nearer ∂S (N_i of Eq. (4.4))",
    "ahead_j": "1 if θ_j > θ_i, else 0, θ ∈ [0, 2π) about the boundary's centre (T_i of "
    "Eq. (4.5), the seed's literal order; compared as a pseudo-angle of the same order)",
    "ahead_ccw_j": "1 if q_j is ahead of q_i counter-clockwise, (q_i − c) × (q_j − c) > 0 about "
    "the boundary's centre c, else 0 (the circular order beside the literal one: no seam at θ = 0)",
}
PAIR_NAMES: dict[str, str] = {**FIELD_NAMES, **PAIR_ONLY}
#: Functions a user law may call besides :data:`shapeverify.expr_parser.FUNCTIONS`: the
#: seed's priority functions of Secs. 4.2.3–4.2.4, from :mod:`shapeverify.model.navigation`.
USER_FUNCTIONS: dict[str, tuple[Any, int]] = {
    # σ₋(w, t1, t2) = 1/(1 + exp(−t1 (w + t2))), Sec. 4.2.3 corrected (σ₋(0) ≈ 1)
    "sigma_minus": (lambda w, a, b: sigma_minus(w, a, b, corrected=True), 3),
    # σ₋ as printed in Sec. 4.2.3: 1/(1 + exp(−t1 (w − t2)))
    "sigma_minus_printed": (lambda w, a, b: sigma_minus(w, a, b, corrected=False), 3),
    # σ₊(w, t1, t2) = 1/(1 + exp(t1 (w + t2))), Sec. 4.2.4
    "sigma_plus": (sigma_plus, 3),
}
#: names that only a pair or sum term may use (for the error hint of a field term)
_NEIGHBOUR_NAMES = r"\b(" + "|".join(PAIR_ONLY) + r")\b"
#: At most this many neighbour sums per law.
MAX_SUMS = 8
#: Parameter names the generated C uses itself.
_RESERVED_PARAMS = {"radius", "max_speed", "gain"}
_C_KEYWORDS = set(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary NULL".split()
)
PARAM_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
MAX_PARAMS = 32

#: own velocity and radius symbols (X, Y of :mod:`shapeverify.model.boundaries` are the position)
VX, VY = sp.symbols("v_x v_y", real=True)
#: the pair indicators below_j and ahead_j in :meth:`UserLaw.pair` / :meth:`UserLaw.sum_terms`
#: (their values: :meth:`UserLaw.indicators`)
BELOW_J, AHEAD_J, AHEAD_CCW_J = sp.symbols("below_j ahead_j ahead_ccw_j", real=True)


def check_param_name(name: str) -> str:
    """A parameter name of a user law: an identifier usable in C, not a documented name,
    function, constant or C/Python keyword."""
    if not PARAM_PATTERN.fullmatch(name):
        raise ModelError(
            f"parameter name {name!r}: use a letter then letters, digits or '_' "
            "(at most 32 characters)"
        )
    clash = (
        "a name the law can use"
        if name in PAIR_NAMES
        else "a function"
        if name in FUNCTIONS or name in USER_FUNCTIONS
        else "a constant"
        if name in CONSTANTS
        else "a C or Python keyword"
        if name in _C_KEYWORDS or keyword.iskeyword(name)
        else "used by the generated code"
        if name in _RESERVED_PARAMS or name.lower().startswith("sv_")
        else None
    )
    if clash:
        raise ModelError(f"parameter name {name!r} is {clash}; choose another name")
    return name


def _placeholders(names: Sequence[str]) -> dict[str, sp.Symbol]:
    return {n: sp.Symbol(f"_u_{n}", real=True) for n in names}


def parse_terms(
    exprs: Sequence[str],
    params: Sequence[str],
    order: int,
    *,
    pair: bool,
    what: str,
    sums: Sequence[str] = (),
    labels: Sequence[str] | None = None,
) -> list[sp.Expr]:
    """Parse the components of a field, pair or sum term over placeholder symbols (one per
    documented name, parameter and — in a field term — neighbour sum); the error names the
    component and the bad token."""
    allowed = [
        n for n in (PAIR_NAMES if pair else FIELD_NAMES) if order == 2 or n not in ("vx", "vy")
    ]
    table = _placeholders([*allowed, *params, *([] if pair else sums)])
    out = []
    for k, text in enumerate(exprs):
        try:
            out.append(parse_expression(text, table, USER_FUNCTIONS))
        except ExpressionError as exc:
            hint = ""
            if order == 1 and re.search(r"\bv[xy]\b", text):
                hint = " (vx, vy are the velocity of a second-order robot: set order = 2)"
            elif not pair and re.search(_NEIGHBOUR_NAMES, text):
                hint = (
                    " (neighbour names belong in 'pair', summed over the neighbours, or in a "
                    "named neighbour sum of 'sums' that the field term uses)"
                )
            elif pair and sums and any(re.search(rf"\b{re.escape(n)}\b", text) for n in sums):
                hint = " (a neighbour sum is used by the field term, not inside a pair or sum)"
            label = labels[k] if labels is not None else f"[{k}]"
            raise ModelError(f"{what}{label}: {exc}{hint}") from None
    return out


def parse_law(
    field: Sequence[str],
    pair: Sequence[str],
    sums: Mapping[str, str],
    params: Sequence[str],
    order: int,
) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr]]:
    """The field, pair and neighbour-sum terms of a law over placeholder symbols (see
    :func:`parse_terms`); raises :class:`ModelError` naming the bad term."""
    sn = list(sums)
    return (
        parse_terms(field, params, order, pair=False, what="field", sums=sn),
        parse_terms(pair, params, order, pair=True, what="pair", sums=sn),
        parse_terms(
            list(sums.values()), params, order, pair=True, what="sums", sums=sn,
            labels=[f".{n}" for n in sn],
        ),
    )  # fmt: skip


def check_sum_names(sums: Sequence[str], params: Sequence[str]) -> None:
    """Names of neighbour sums: like parameter names, and distinct from the parameters."""
    if len(sums) > MAX_SUMS:
        raise ModelError(f"at most {MAX_SUMS} neighbour sums, got {len(sums)}")
    for n in sums:
        check_param_name(n)
        if n in params:
            raise ModelError(f"sum name {n!r} is also a parameter; choose another name")
        clash = sorted({f"S_{n}", f"s_{n}"} & set(params))
        if clash:  # the generated C names a sum's total S_<name> and one share s_<name>
            raise ModelError(
                f"sum name {n!r}: parameter {clash[0]!r} has the name the generated C gives "
                "this sum; rename one of them"
            )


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
        pair names): the field term may use S inside any function — N_i and T_i of
        Eqs. (4.4)–(4.5) under σ₋ in Eq. (4.3).
    """

    boundary: Boundary
    workspace: Workspace
    field_text: tuple[str, str]
    pair_text: tuple[str, str]
    params: tuple[tuple[str, float], ...]
    order: int = 1
    max_speed: float | None = None
    sums: tuple[tuple[str, str], ...] = ()

    @property
    def sum_names(self) -> list[str]:
        return [n for n, _ in self.sums]

    @property
    def sum_symbols(self) -> dict[str, sp.Symbol]:
        """The symbol each neighbour sum stands for in :meth:`field`."""
        return {n: sp.Symbol(f"S_{n}", real=True) for n in self.sum_names}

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
            "vx": VX,
            "vy": VY,
        }

    @cached_property
    def _terms(self) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr]]:
        return parse_law(
            self.field_text, self.pair_text, dict(self.sums), [n for n, _ in self.params],
            self.order,
        )  # fmt: skip

    def parsed(
        self,
    ) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr], dict[str, sp.Symbol]]:
        """The field, pair and neighbour-sum terms over placeholder symbols (one per
        documented name, parameter and sum), and the placeholders: code generation maps
        each name to its own (saturated, chain-ruled) CasADi value of the same model
        quantity, and each sum name to the sum it accumulates."""
        names = [n for n, _ in self.params]
        return (*self._terms, _placeholders([*PAIR_NAMES, *names, *self.sum_names]))

    def _substitute(self, parsed: list[sp.Expr], values: Mapping[str, sp.Expr]) -> sp.Matrix:
        ph = _placeholders([*PAIR_NAMES, *(n for n, _ in self.params), *self.sum_names])
        full = {**values, **self.param_symbols, **self.sum_symbols}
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
            }
        )
        return names

    def pair(self, model: ShapeModel | None = None) -> sp.Matrix:
        """P(q_i[, v_i], q_j) in (XI, YI, VX, VY, RI, XJ, YJ, RJ) and the parameters; the
        indicators below_j, ahead_j stay the symbols of :meth:`indicators`."""
        m = model or self.model
        return self._substitute(self._terms[1], self._pair_names(m))

    def sum_terms(self, model: ShapeModel | None = None) -> sp.Matrix:
        """One neighbour's share s(q_i, q_j) of each neighbour sum, like :meth:`pair`."""
        m = model or self.model
        return self._substitute(self._terms[2], self._pair_names(m))

    def indicators(self, model: ShapeModel | None = None) -> dict[sp.Symbol, sp.Expr]:
        """The symbolic value of below_j (φ_j < φ_i, Eq. (4.4)) and ahead_j (θ_j > θ_i,
        θ ∈ [0, 2π) about the boundary's centre, Eq. (4.5)) as Piecewise indicators."""
        m = model or self.model
        phi = m.phi
        cx, cy = (sp.nsimplify(c) for c in m.boundary.center)
        th = polar((cx, cy))[1]  # atan2 about the centre, in (−π, π]

        def theta(x: sp.Expr, y: sp.Expr) -> sp.Expr:  # into [0, 2π), Eq. (4.5)
            t = th.subs({X: x, Y: y}, simultaneous=True)
            return t + 2 * sp.pi * sp.Piecewise((1, t < 0), (0, True))

        pi_, pj = (phi.subs({X: a, Y: b}, simultaneous=True) for a, b in ((XI, YI), (XJ, YJ)))
        cross = (XI - cx) * (YJ - cy) - (YI - cy) * (XJ - cx)
        return {
            BELOW_J: sp.Piecewise((1, pj < pi_), (0, True)),
            AHEAD_J: sp.Piecewise((1, theta(XJ, YJ) > theta(XI, YI)), (0, True)),
            AHEAD_CCW_J: sp.Piecewise((1, cross > 0), (0, True)),
        }

    def saturation_factor(self, u: sp.Matrix, umax: sp.Expr) -> sp.Expr:
        """u_max / max(‖u‖, u_max) ∈ (0, 1]: the factor the saturation multiplies u by (the
        identity while ‖u‖ ≤ u_max, else ‖u‖ becomes u_max)."""
        return umax / sp.Max(sp.sqrt(u[0] ** 2 + u[1] ** 2), umax)

    def team_law(self, n: int) -> tuple[list[sp.Symbol], list[sp.Expr], list[sp.Expr]]:
        """States, rates and saturation factors of n robots that all sense each other (the
        claim's setting): first order (x_1, y_1, …) with q̇ = u; second order (x_1, y_1, …,
        vx_1, vy_1, …) with q̇ = v, v̇ = u; the factor of robot i is 1 without saturation.
        Parameters stay symbols (see :attr:`param_symbols`); the radius is the symbol r;
        neighbour sums are written out over the other robots, indicators as Piecewise."""
        F, Pm, Sm = self.field(), self.pair(), self.sum_terms()
        ind = self.indicators()
        Pm, Sm = Pm.xreplace(ind), Sm.xreplace(ind)
        qs = [sp.symbols(f"x_{i} y_{i}", real=True) for i in range(1, n + 1)]
        vs = [sp.symbols(f"vx_{i} vy_{i}", real=True) for i in range(1, n + 1)]
        r = sp.Symbol("r", positive=True)
        syms = list(self.sum_symbols.values())
        us, sats = [], []
        for i in range(n):
            own = {X: qs[i][0], Y: qs[i][1], VX: vs[i][0], VY: vs[i][1], RI: r}

            def at(e: sp.Matrix, j: int, i: int = i) -> sp.Matrix:
                return e.xreplace(
                    {XI: qs[i][0], YI: qs[i][1], VX: vs[i][0], VY: vs[i][1], RI: r,
                     XJ: qs[j][0], YJ: qs[j][1], RJ: r}
                )  # fmt: skip

            others = [j for j in range(n) if j != i]
            S = [sum((at(Sm, j)[k] for j in others), sp.Integer(0)) for k in range(len(syms))]
            u = F.xreplace({**own, **dict(zip(syms, S, strict=True))})
            for j in others:
                u = u + at(Pm, j)
            k: sp.Expr = sp.Integer(1)
            if self.max_speed is not None:
                k = self.saturation_factor(u, sp.Rational(repr(float(self.max_speed))))
            us.append(u * k)
            sats.append(k)
        if self.order == 1:
            return [s for q in qs for s in q], [c for u in us for c in u], sats
        states = [s for q in qs for s in q] + [s for v in vs for s in v]
        return states, [c for v in vs for c in v] + [c for u in us for c in u], sats

    def function(self, K: int) -> ca.Function:
        """One robot's law over K neighbour slots (CasADi SX, unsaturated distances):
        ``(q, v, Qx, Qy, mask, rj, ri, p) -> u``; ``.map(N)`` evaluates the team.  The
        neighbour sums accumulate over the slots in use before the field term reads them;
        below_j and ahead_j are CasADi comparisons of the model's φ and θ."""
        q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
        Qx, Qy, mask, rj = (ca.SX.sym(s, K) for s in ("Qx", "Qy", "mask", "rj"))
        ri = ca.SX.sym("ri")
        psyms = list(self.param_symbols.values())
        p = ca.SX.sym("p", len(psyms) + 1)  # the parameters, then u_max
        pm = {s: p[k] for k, s in enumerate(psyms)}
        xj, yj, rjs = ca.SX.sym("xj"), ca.SX.sym("yj"), ca.SX.sym("rjs")
        at_ij = {XI: q[0], YI: q[1], VX: v[0], VY: v[1], RI: ri, XJ: xj, YJ: yj, RJ: rjs, **pm}
        m = self.model
        phi_i = to_casadi(m.phi, {X: q[0], Y: q[1]})
        phi_j = to_casadi(m.phi, {X: xj, Y: yj})
        ind = {
            BELOW_J: ca.if_else(phi_j < phi_i, 1, 0),
            AHEAD_J: ca.if_else(theta_key(m, q[0], q[1]) < theta_key(m, xj, yj), 1, 0),
            AHEAD_CCW_J: ca.if_else(ahead_on_circle(m, q[0], q[1], xj, yj), 1, 0),
        }
        Pe = to_casadi(self.pair(), {**at_ij, **ind})
        pf = ca.Function("pair", [q, v, ri, xj, yj, rjs, p], [Pe])
        S: list[ca.SX] = []
        if self.sums:
            Se = to_casadi(self.sum_terms(), {**at_ij, **ind})
            sf = ca.Function("sums", [q, v, ri, xj, yj, rjs, p], [Se])
            acc = ca.SX.zeros(len(self.sums))
            for k in range(K):
                acc = acc + ca.if_else(mask[k] > 0, sf(q, v, ri, Qx[k], Qy[k], rj[k], p), 0)
            S = [acc[k] for k in range(len(self.sums))]
        F = to_casadi(
            self.field(),
            {X: q[0], Y: q[1], VX: v[0], VY: v[1], RI: ri, **pm,
             **dict(zip(self.sum_symbols.values(), S, strict=True))},
        )  # fmt: skip
        u = F
        for k in range(K):
            u = u + ca.if_else(mask[k] > 0, pf(q, v, ri, Qx[k], Qy[k], rj[k], p), 0)
        if self.max_speed is not None:
            um = p[len(psyms)]
            u = u * (um / ca.fmax(ca.sqrt(u[0] ** 2 + u[1] ** 2), um))
        return ca.Function(
            "law_user", [q, v, Qx, Qy, mask, rj, ri, p], [u],
            ["q", "v", "Qx", "Qy", "mask", "rj", "ri", "p"], ["u"],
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
