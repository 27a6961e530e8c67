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
from typing import Any

import casadi as ca
import sympy as sp

from .casadi_bridge import to_casadi
from .errors import ExpressionError, ModelError
from .expr_parser import CONSTANTS, FUNCTIONS, parse_expression
from .model.boundaries import Boundary, Workspace, X, Y
from .model.navigation import ShapeModel, curl_z, grad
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
}
PAIR_NAMES: dict[str, str] = {**FIELD_NAMES, **PAIR_ONLY}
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
        if name in FUNCTIONS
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
    exprs: Sequence[str], params: Sequence[str], order: int, *, pair: bool, what: str
) -> list[sp.Expr]:
    """Parse the two components of a field or pair term over placeholder symbols (one per
    documented name and parameter); the error names the component and the bad token."""
    allowed = [
        n for n in (PAIR_NAMES if pair else FIELD_NAMES) if order == 2 or n not in ("vx", "vy")
    ]
    table = _placeholders([*allowed, *params])
    out = []
    for k, text in enumerate(exprs):
        try:
            out.append(parse_expression(text, table))
        except ExpressionError as exc:
            hint = ""
            if order == 1 and re.search(r"\bv[xy]\b", text):
                hint = " (vx, vy are the velocity of a second-order robot: set order = 2)"
            elif not pair and re.search(r"\b(x_j|y_j|r_j|rho|d_ij|phi_j)\b", text):
                hint = " (neighbour names belong in 'pair', summed over the neighbours)"
            raise ModelError(f"{what}[{k}]: {exc}{hint}") from None
    return out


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
    """

    boundary: Boundary
    workspace: Workspace
    field_text: tuple[str, str]
    pair_text: tuple[str, str]
    params: tuple[tuple[str, float], ...]
    order: int = 1
    max_speed: float | None = None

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

    def parsed(self) -> tuple[list[sp.Expr], list[sp.Expr], dict[str, sp.Symbol]]:
        """The field and pair components over placeholder symbols (one per documented name
        and parameter), and the placeholders: code generation maps each name to its own
        (saturated, chain-ruled) CasADi value of the same model quantity."""
        names = [n for n, _ in self.params]
        f = parse_terms(self.field_text, names, self.order, pair=False, what="field")
        pr = parse_terms(self.pair_text, names, self.order, pair=True, what="pair")
        return f, pr, _placeholders([*PAIR_NAMES, *names])

    def _substitute(self, parsed: list[sp.Expr], values: Mapping[str, sp.Expr]) -> sp.Matrix:
        ph = _placeholders([*PAIR_NAMES, *(n for n, _ in self.params)])
        full = {**values, **self.param_symbols}
        sub = {ph[n]: full[n] for n in ph if n in full}
        return sp.Matrix([e.xreplace(sub) for e in parsed])

    def field(self, model: ShapeModel | None = None) -> sp.Matrix:
        """F(q_i[, v_i]) in (X, Y, VX, VY, RI) and the parameter symbols; ``model`` defaults
        to the law's own (code generation passes the trig-free algebraic form)."""
        m = model or self.model
        parsed = parse_terms(
            self.field_text, [n for n, _ in self.params], self.order, pair=False, what="field"
        )
        return self._substitute(parsed, self._names(m, (X, Y), RI))

    def pair(self, model: ShapeModel | None = None) -> sp.Matrix:
        """P(q_i[, v_i], q_j) in (XI, YI, VX, VY, RI, XJ, YJ, RJ) and the parameters."""
        m = model or self.model
        parsed = parse_terms(
            self.pair_text, [n for n, _ in self.params], self.order, pair=True, what="pair"
        )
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
            }
        )
        return self._substitute(parsed, names)

    def saturation_factor(self, u: sp.Matrix, umax: sp.Expr) -> sp.Expr:
        """u_max / max(‖u‖, u_max) ∈ (0, 1]: the factor the saturation multiplies u by (the
        identity while ‖u‖ ≤ u_max, else ‖u‖ becomes u_max)."""
        return umax / sp.Max(sp.sqrt(u[0] ** 2 + u[1] ** 2), umax)

    def team_law(self, n: int) -> tuple[list[sp.Symbol], list[sp.Expr], list[sp.Expr]]:
        """States, rates and saturation factors of n robots that all sense each other (the
        claim's setting): first order (x_1, y_1, …) with q̇ = u; second order (x_1, y_1, …,
        vx_1, vy_1, …) with q̇ = v, v̇ = u; the factor of robot i is 1 without saturation.
        Parameters stay symbols (see :attr:`param_symbols`); the radius is the symbol r."""
        F, Pm = self.field(), self.pair()
        qs = [sp.symbols(f"x_{i} y_{i}", real=True) for i in range(1, n + 1)]
        vs = [sp.symbols(f"vx_{i} vy_{i}", real=True) for i in range(1, n + 1)]
        r = sp.Symbol("r", positive=True)
        us, sats = [], []
        for i in range(n):
            own = {X: qs[i][0], Y: qs[i][1], VX: vs[i][0], VY: vs[i][1], RI: r}
            u = F.xreplace(own)
            for j in range(n):
                if j != i:
                    u = u + Pm.xreplace(
                        {XI: qs[i][0], YI: qs[i][1], VX: vs[i][0], VY: vs[i][1], RI: r,
                         XJ: qs[j][0], YJ: qs[j][1], RJ: r}
                    )  # fmt: skip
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
        ``(q, v, Qx, Qy, mask, rj, ri, p) -> u``; ``.map(N)`` evaluates the team."""
        q, v = ca.SX.sym("q", 2), ca.SX.sym("v", 2)
        Qx, Qy, mask, rj = (ca.SX.sym(s, K) for s in ("Qx", "Qy", "mask", "rj"))
        ri = ca.SX.sym("ri")
        psyms = list(self.param_symbols.values())
        p = ca.SX.sym("p", len(psyms) + 1)  # the parameters, then u_max
        pm = {s: p[k] for k, s in enumerate(psyms)}
        F = to_casadi(self.field(), {X: q[0], Y: q[1], VX: v[0], VY: v[1], RI: ri, **pm})
        xj, yj, rjs = ca.SX.sym("xj"), ca.SX.sym("yj"), ca.SX.sym("rjs")
        Pe = to_casadi(
            self.pair(),
            {XI: q[0], YI: q[1], VX: v[0], VY: v[1], RI: ri, XJ: xj, YJ: yj, RJ: rjs, **pm},
        )
        pf = ca.Function("pair", [q, v, ri, xj, yj, rjs, p], [Pe])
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
        "max_speed": spec.max_speed,
        "params": dict(spec.params),
    }
