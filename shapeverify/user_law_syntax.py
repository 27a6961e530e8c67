"""The syntax of a user's law (:mod:`shapeverify.user_law`): the names its terms may use,
the seed's functions it may call, and the parsing and validation of its terms, parameter
and sum names — everything the scenario file's validation needs, without the model.

Every expression goes through the safe parser (:mod:`shapeverify.expr_parser`): nothing
is eval'd or sympified; each documented name, parameter and sum becomes a placeholder
symbol that :class:`shapeverify.user_law.UserLaw` replaces by the model's expression.
"""

from __future__ import annotations

import keyword
import re
from collections.abc import Mapping, Sequence
from typing import Any

import sympy as sp

from .errors import ExpressionError, ModelError
from .expr_parser import CONSTANTS, FUNCTIONS, parse_expression
from .model.navigation import sigma_minus, sigma_plus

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
    "theta": "θ_i ∈ [0, 2π), the robot's polar angle about the boundary's centre (Eq. (4.5))",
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
    "above_j": "1 if φ_j > φ_i, else 0: the neighbour is farther from ∂S (N̄_i of Eq. (4.8))",
    "theta_j": "θ_j ∈ [0, 2π), the neighbour's polar angle about the boundary's centre",
    "immobile_j": "1 if the neighbour has failed (‖v_j‖ = 0, Eq. (4.8)), else 0",
    "curl_beta_x": "(∇_i × β_j)_x, β_j = d_ij/√(d_ij² + β0) of Eq. (4.8) with β0 at the immobile "
    "robot q_j (the corrected form)",
    "curl_beta_y": "(∇_i × β_j)_y, β0 at q_j",
    "curl_beta_printed_x": "(∇_i × β_j)_x with β0 at q_i, as printed in Eq. (4.8)",
    "curl_beta_printed_y": "(∇_i × β_j)_y with β0 at q_i, as printed",
}
#: In a pair term, each neighbour sum S also stands for ``S_without_j``: the same sum over
#: the neighbours other than j (N̄_i of Eq. (4.8) sums over Γ_i ∖ j).
WITHOUT_J = "_without_j"
PAIR_NAMES: dict[str, str] = {**FIELD_NAMES, **PAIR_ONLY}
#: Names the law after the switch of Fig. 4.13 may use besides :data:`FIELD_NAMES`: the
#: modified navigation function about the latched failed robot (Eqs. (4.11)–(4.12)).
HAT_NAMES: dict[str, str] = {
    "gamma_hat": "γ̂(q_i) of Eq. (4.11) about the latched failed robot",
    "phi_hat": "φ̂(q_i) of Eq. (4.12)",
    "phi_hat_x": "∂φ̂/∂x at q_i",
    "phi_hat_y": "∂φ̂/∂y at q_i",
    "curl_hat_x": "(∇×ψ̂)_x at q_i, ψ̂ of Sec. 4.5 ([controller] psi_hat_orientation)",
    "curl_hat_y": "(∇×ψ̂)_y at q_i",
    "x_f": "the latched failed robot's position",
    "y_f": "the latched failed robot's position",
    "r_f": "the latched failed robot's radius",
}
#: ... and, in its sums, besides :data:`PAIR_NAMES`:
HAT_PAIR_ONLY: dict[str, str] = {
    "phi_hat_j": "φ̂(q_j), Eq. (4.12)",
    "below_hat_j": "1 if φ̂_j < φ̂_i, else 0 (N_i of Eq. (4.4) under φ̂)",
}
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
_RESERVED_PARAMS = {"radius", "max_speed", "gain", "reach"}
#: The generated kernels' own argument names (the neighbour's xj, yj, rj, imj and the
#: outputs px, py, fx, fy, gx, gy, sx, sy, ux, uy): a parameter of the same name would be a
#: second argument of that name.
_KERNEL_ARGS = set("xj yj rj imj px py fx fy fr fx2 fy2 gx gy sx sy ux uy".split())
#: <math.h>'s functions (any precision suffix), its macros, and the other library names the
#: generated C sees (errno, assert): as a kernel argument a parameter ``pow`` would hide
#: pow(), and ``p->NAN`` would expand the macro.
_MATH_BASE = (
    "acos asin atan atan2 cos sin tan acosh asinh atanh cosh sinh tanh exp exp2 expm1 frexp "
    "ilogb ldexp log log10 log1p log2 logb modf scalbn scalbln cbrt fabs hypot pow sqrt erf "
    "erfc lgamma tgamma ceil floor nearbyint rint lrint llrint round lround llround trunc fmod "
    "remainder remquo copysign nan nextafter nexttoward fdim fmax fmin fma"
).split()
_C_LIBRARY = {f"{b}{s}" for b in _MATH_BASE for s in ("", "f", "l")} | set(
    "NAN INFINITY HUGE_VAL HUGE_VALF HUGE_VALL FP_INFINITE FP_NAN FP_NORMAL FP_SUBNORMAL "
    "FP_ZERO FP_FAST_FMA FP_FAST_FMAF FP_FAST_FMAL FP_ILOGB0 FP_ILOGBNAN MATH_ERRNO "
    "MATH_ERREXCEPT math_errhandling fpclassify isfinite isinf isnan isnormal signbit "
    "isgreater isgreaterequal isless islessequal islessgreater isunordered float_t double_t "
    "M_E M_LOG2E M_LOG10E M_LN2 M_LN10 M_PI M_PI_2 M_PI_4 M_1_PI M_2_PI M_2_SQRTPI M_SQRT2 "
    "M_SQRT1_2 errno EDOM ERANGE EILSEQ assert printf fprintf stdout stderr size_t".split()
)
#: the printer's local names (v_12, r_0, r_0_5: :mod:`shapeverify.codegen.backends.c.printer`)
_PRINTER_LOCAL = re.compile(r"[vr]_[0-9]+(_[0-9]+)?")
_C_KEYWORDS = set(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary NULL".split()
)
PARAM_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_]{0,31}")
MAX_PARAMS = 32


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
        if name in PAIR_NAMES or name in HAT_NAMES or name in HAT_PAIR_ONLY
        else "a function"
        if name in FUNCTIONS or name in USER_FUNCTIONS
        else "a constant"
        if name in CONSTANTS
        else "a C or Python keyword"
        if name in _C_KEYWORDS or keyword.iskeyword(name)
        else "a name of the C library the generated code uses"
        if name in _C_LIBRARY
        else "used by the generated code"
        if name in _RESERVED_PARAMS
        or name in _KERNEL_ARGS
        or _PRINTER_LOCAL.fullmatch(name)
        or name.lower().startswith("sv_")
        else None
    )
    if clash:
        raise ModelError(f"parameter name {name!r} is {clash}; choose another name")
    return name


def placeholders(names: Sequence[str]) -> dict[str, sp.Symbol]:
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
    in_sum: bool = False,
    extra: Sequence[str] = (),
) -> list[sp.Expr]:
    """Parse the components of a field, pair or sum term over placeholder symbols (one per
    documented name, parameter and — in a field or pair term — neighbour sum, and in a pair
    term each sum without neighbour j); the error names the component and the bad token."""
    allowed = [
        n for n in (PAIR_NAMES if pair else FIELD_NAMES) if order == 2 or n not in ("vx", "vy")
    ]
    table = placeholders([*allowed, *extra, *params, *_sum_names(sums, pair=pair, in_sum=in_sum)])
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
            elif in_sum and sums and any(re.search(rf"\b{re.escape(n)}", text) for n in sums):
                hint = (
                    " (a neighbour sum is used by the field or pair term, not inside a sum or "
                    "the graph pair term)"
                )
            label = labels[k] if labels is not None else f"[{k}]"
            raise ModelError(f"{what}{label}: {exc}{hint}") from None
    return out


def parse_law(
    field: Sequence[str],
    pair: Sequence[str],
    sums: Mapping[str, str],
    params: Sequence[str],
    order: int,
    graph_pair: Sequence[str] = ("0", "0"),
) -> tuple[list[sp.Expr], list[sp.Expr], list[sp.Expr], list[sp.Expr]]:
    """The field, pair, neighbour-sum and graph-pair terms of a law over placeholder
    symbols (see :func:`parse_terms`; the graph pair term of a desired-graph neighbour,
    Eq. (5.3)'s Σ over A^d_ij = 1, uses the pair names, not the sums); raises
    :class:`ModelError` naming the bad term."""
    sn = list(sums)
    return (
        parse_terms(field, params, order, pair=False, what="field", sums=sn),
        parse_terms(pair, params, order, pair=True, what="pair", sums=sn),
        parse_terms(
            list(sums.values()), params, order, pair=True, what="sums", sums=sn,
            labels=[f".{n}" for n in sn], in_sum=True,
        ),
        parse_terms(
            graph_pair, params, order, pair=True, what="graph_pair", sums=sn, in_sum=True
        ),
    )  # fmt: skip


def parse_switched(
    field: Sequence[str], sums: Mapping[str, str], params: Sequence[str]
) -> tuple[list[sp.Expr], list[sp.Expr]]:
    """The field and neighbour-sum terms of the law after the switch of Fig. 4.13 (first
    order): the field over :data:`FIELD_NAMES`, :data:`HAT_NAMES` and its own sums, the
    sums over :data:`PAIR_NAMES`, :data:`HAT_NAMES` and :data:`HAT_PAIR_ONLY`."""
    sn = list(sums)
    hat = list(HAT_NAMES)
    return (
        parse_terms(field, params, 1, pair=False, what="switched.field", sums=sn, extra=hat),
        parse_terms(
            list(sums.values()), params, 1, pair=True, what="switched.sums", sums=sn,
            labels=[f".{n}" for n in sn], in_sum=True, extra=[*hat, *HAT_PAIR_ONLY],
        ),
    )  # fmt: skip


def _sum_names(sums: Sequence[str], *, pair: bool, in_sum: bool) -> list[str]:
    """The sum names a term may use: none in a sum, S in a field term, S and S_without_j in
    a pair term."""
    if in_sum:
        return []
    return [*sums, *(f"{n}{WITHOUT_J}" for n in sums)] if pair else list(sums)


def check_sum_names(sums: Sequence[str], params: Sequence[str]) -> None:
    """Names of neighbour sums: like parameter names, and distinct from the parameters."""
    if len(sums) > MAX_SUMS:
        raise ModelError(f"at most {MAX_SUMS} neighbour sums, got {len(sums)}")
    for n in sums:
        check_param_name(n)
        if n in params:
            raise ModelError(f"sum name {n!r} is also a parameter; choose another name")
        clash = sorted({f"S_{n}", f"s_{n}", f"W_{n}", f"{n}{WITHOUT_J}"} & set(params))
        if clash:  # the generated C names a sum's total S_<name> and one share s_<name>
            raise ModelError(
                f"sum name {n!r}: parameter {clash[0]!r} has a name the law or the generated "
                "C gives this sum; rename one of them"
            )
