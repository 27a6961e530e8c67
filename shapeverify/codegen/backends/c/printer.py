"""Print a scalar CasADi SX function as one C99 function (float or double), our own printer.

CasADi's own ``CodeGenerator`` writes double literals and ``sqrt``/``exp`` whatever
``casadi_real`` is, declares unused arguments and routes every call through work arrays.
We walk the function's SX algorithm instead (``Function.instruction_*``): every
instruction becomes one ``const`` local in SSA form, constants are inlined as literals of
the chosen precision (``1.5f`` or ``1.5``), and every math call takes the precision's name
(``sqrtf``/``sqrt``).  Nothing is promoted to double in single precision, so the output
compiles cleanly with ``-Wdouble-promotion -Wconversion -Werror``.

The function must have scalar (1×1) inputs and outputs; inputs become ``real`` value
parameters and outputs ``real *`` out-parameters, named after the CasADi names.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ....errors import ModelError
from ....safety import c_comment

_UNARY_FN = {
    ca.OP_SQRT: "sqrt",
    ca.OP_EXP: "exp",
    ca.OP_LOG: "log",
    ca.OP_SIN: "sin",
    ca.OP_COS: "cos",
    ca.OP_TAN: "tan",
    ca.OP_ASIN: "asin",
    ca.OP_ACOS: "acos",
    ca.OP_ATAN: "atan",
    ca.OP_SINH: "sinh",
    ca.OP_COSH: "cosh",
    ca.OP_TANH: "tanh",
    ca.OP_FABS: "fabs",
    ca.OP_FLOOR: "floor",
    ca.OP_CEIL: "ceil",
    ca.OP_ERF: "erf",
    ca.OP_LOG1P: "log1p",
    ca.OP_EXPM1: "expm1",
}
_BINARY_FN = {
    ca.OP_POW: "pow",
    ca.OP_ATAN2: "atan2",
    ca.OP_FMOD: "fmod",
    ca.OP_COPYSIGN: "copysign",
    ca.OP_HYPOT: "hypot",
}
_INFIX = {ca.OP_ADD: "+", ca.OP_SUB: "-", ca.OP_MUL: "*", ca.OP_DIV: "/"}
_COMPARE = {ca.OP_LT: "<", ca.OP_LE: "<=", ca.OP_EQ: "==", ca.OP_NE: "!="}


@dataclass(frozen=True)
class Precision:
    """C spelling of one floating-point precision."""

    name: str  # "float" | "double"

    @property
    def ctype(self) -> str:
        return self.name

    @property
    def suffix(self) -> str:
        return "f" if self.name == "float" else ""

    def fn(self, base: str) -> str:
        return base + self.suffix

    def literal(self, value: float) -> str:
        """An exact-enough literal of ``value`` in this precision (round-trip digits)."""
        if not np.isfinite(value):
            raise ModelError(f"constant {value} is not finite; it cannot be written in C")
        if self.name == "float":
            v32 = np.float32(value)
            if not np.isfinite(v32) or (value != 0.0 and v32 == 0.0):
                raise ModelError(f"constant {value!r} over- or underflows single precision")
            text = f"{float(v32):.9g}"
        else:
            text = f"{value:.17g}"
        if not any(ch in text for ch in ".en"):
            text += ".0"
        return text + self.suffix


def used_math(code: str, prec: Precision) -> set[str]:
    """The libm functions a generated body calls (for the README and the checks)."""
    names = set(_UNARY_FN.values()) | set(_BINARY_FN.values())
    return {prec.fn(n) for n in names if prec.fn(n) + "(" in code}


@dataclass
class _Node:
    op: int
    args: tuple[int, ...] = ()
    value: float = 0.0  # OP_CONST
    index: int = 0  # OP_INPUT: input number


def _graph(f: ca.Function) -> tuple[list[_Node], list[tuple[int, int]]]:
    """The SX algorithm as a DAG (work-slot reuse resolved) and its (output, node) pairs."""
    nodes: list[_Node] = []
    slot: dict[int, int] = {}
    outs: list[tuple[int, int]] = []
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        ins = list(f.instruction_input(k))
        o = list(f.instruction_output(k))
        if op == ca.OP_OUTPUT:
            outs.append((o[0], slot[ins[0]]))
            continue
        if op == ca.OP_ASSIGN:
            slot[o[0]] = slot[ins[0]]
            continue
        if op == ca.OP_INPUT:
            node = _Node(op, index=ins[0])
        elif op == ca.OP_CONST:
            node = _Node(op, value=float(f.instruction_constant(k)))
        else:
            arity = (
                1
                if (
                    op in _UNARY_FN
                    or op in (ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_INV, ca.OP_NOT, ca.OP_SIGN)
                )
                else 2
            )
            node = _Node(op, tuple(slot[i] for i in ins[:arity]))
        nodes.append(node)
        slot[o[0]] = len(nodes) - 1
    return nodes, outs


_SELECT = -1  # fused if_else: args (cond, then, else)


def _fuse(nodes: list[_Node]) -> None:
    """Rewrite if_else_zero(c, a) + if_else_zero(!c, b) into one select c ? a : b, and
    if_else_zero(c, if_else_zero(c, a)) into if_else_zero(c, a)."""

    def ifz(i: int) -> tuple[int, int] | None:
        n = nodes[i]
        return (n.args[0], n.args[1]) if n.op == ca.OP_IF_ELSE_ZERO else None

    def negation(a: int, b: int) -> bool:
        na, nb_ = nodes[a], nodes[b]
        return (na.op == ca.OP_NOT and na.args[0] == b) or (
            nb_.op == ca.OP_NOT and nb_.args[0] == a
        )

    for i, n in enumerate(nodes):
        if n.op == ca.OP_IF_ELSE_ZERO:
            inner = ifz(n.args[1])
            if inner and inner[0] == n.args[0]:
                nodes[i] = _Node(ca.OP_IF_ELSE_ZERO, (n.args[0], inner[1]))
        elif n.op == ca.OP_ADD:
            l, r = ifz(n.args[0]), ifz(n.args[1])
            if l and r and negation(l[0], r[0]):
                if nodes[l[0]].op == ca.OP_NOT:
                    l, r = r, l
                nodes[i] = _Node(_SELECT, (l[0], l[1], r[1]))


def _reachable(
    nodes: list[_Node], roots: list[int], plan: dict[int, tuple[int, int]]
) -> tuple[set[int], set[int]]:
    """The live nodes (reachable from ``roots``) and those of them read as values (not only
    as conditions); a division in ``plan`` reads its numerator and the base of its
    denominator instead of the denominator."""
    live: set[int] = set()
    as_value: set[int] = set(roots)
    stack = list(roots)
    while stack:
        i = stack.pop()
        if i in live:
            continue
        live.add(i)
        n = nodes[i]
        args = n.args
        if i in plan:
            args = (args[0], plan[i][0]) if n.op == ca.OP_DIV else (plan[i][0],)
        cond_args = {0} if n.op in (ca.OP_IF_ELSE_ZERO, _SELECT) else set()
        if n.op in (ca.OP_NOT, ca.OP_AND, ca.OP_OR):
            cond_args = set(range(len(args)))
        for k, arg in enumerate(args):
            if k not in cond_args:
                as_value.add(arg)
            stack.append(arg)
    return live, as_value


def _nonnegative(nodes: list[_Node]) -> list[bool]:
    """Per node, whether its value is ≥ +0 or NaN for every input (never -0 or negative):
    squares, absolute values, roots, exponentials, and sums, products and selections of
    such -- the radicands whose square root ``s`` satisfies ``a = s·s`` exactly in real
    arithmetic, with ``a = 0`` giving ``s = 0``."""
    out: list[bool] = []
    for n in nodes:
        op, a = n.op, n.args
        if op == ca.OP_CONST:
            ok = n.value > 0.0 or (n.value == 0.0 and np.copysign(1.0, n.value) > 0)
        elif op in (ca.OP_SQ, ca.OP_FABS, ca.OP_SQRT, ca.OP_EXP):
            ok = True
        elif op == ca.OP_MUL:
            ok = a[0] == a[1] or (out[a[0]] and out[a[1]])
        elif op == ca.OP_ADD:
            ok = out[a[0]] and out[a[1]]
        elif op == ca.OP_IF_ELSE_ZERO:
            ok = out[a[1]]
        elif op == _SELECT:
            ok = out[a[1]] and out[a[2]]
        elif op == ca.OP_FMAX:
            ok = out[a[0]] or out[a[1]]
        elif op == ca.OP_FMIN:
            ok = out[a[0]] and out[a[1]]
        else:
            ok = False
        out.append(ok)
    return out


def _reciprocal_plan(
    nodes: list[_Node], live: set[int], as_value: set[int]
) -> dict[int, tuple[int, int]]:
    """Divisions to print as products with a power of one shared reciprocal.

    Each denominator is written as a power ``b**e`` of one base node where it can be read
    off the graph: products and integer powers of one node, and a non-negative radicand
    ``a`` of a live ``s = sqrt(a)`` read as ``s**2`` (so that 1/ρ, 1/ρ³, 1/ρ⁵ and 1/ρ⁷ of
    the star's gradient become one division).  A base divided by two or more times gets
    ``1/b`` once and its powers by multiplication: ``{division node: (base, e)}``."""
    nonneg = _nonnegative(nodes)
    root_of = {
        n.args[0]: i
        for i, n in enumerate(nodes)
        if i in live and n.op == ca.OP_SQRT and nonneg[n.args[0]]
    }
    mono: dict[int, tuple[int, int] | None] = {}

    def monomial(i: int) -> tuple[int, int] | None:
        if i in mono:
            return mono[i]
        n = nodes[i]
        m: tuple[int, int] | None = (i, 1)
        if i in root_of:
            m = (root_of[i], 2)
        elif n.op in (ca.OP_SQ, ca.OP_MUL, ca.OP_CONSTPOW):
            if n.op == ca.OP_SQ:
                parts = [monomial(n.args[0])] * 2
            elif n.op == ca.OP_MUL:
                parts = [monomial(n.args[0]), monomial(n.args[1])]
            else:
                k = nodes[n.args[1]]
                whole = k.op == ca.OP_CONST and float(k.value).is_integer() and 1 <= k.value <= 8
                parts = [monomial(n.args[0])] * int(k.value) if whole else [(i, 1)]
            bases = {p[0] for p in parts if p is not None}
            if len(bases) == 1 and all(p is not None for p in parts):
                m = (bases.pop(), sum(p[1] for p in parts if p is not None))
        mono[i] = m
        return m

    found: dict[int, tuple[int, int]] = {}
    for i in sorted(live):
        n = nodes[i]
        if i in as_value and n.op in (ca.OP_DIV, ca.OP_INV):
            m = monomial(n.args[1] if n.op == ca.OP_DIV else n.args[0])
            if m is not None:
                found[i] = m
    uses: dict[int, int] = {}
    for b, _ in found.values():
        uses[b] = uses.get(b, 0) + 1
    return {i: m for i, m in found.items() if uses[m[0]] >= 2}


def print_function(
    f: ca.Function,
    c_name: str,
    prec: Precision,
    *,
    storage: str = "static",
    doc: str = "",
    share_reciprocals: bool = True,
) -> str:
    """The C definition of ``f`` (scalar inputs → scalar out-parameters).

    ``share_reciprocals``: denominators that are powers of one base (the same node, its
    products and integer powers, or a non-negative radicand read as the square of its live
    root) and divide two or more live values share one division: ``r_k = 1 / b`` at its
    first use, its powers ``r_k_e`` by multiplication, and the divisions become products —
    a division costs ~3-14× a multiplication (x86-64 divider, Cortex-M4F's VDIV), and
    CasADi's SX graph keeps every a/b as its own division.  The result differs from the
    plain quotient by a few ulps (golden vectors compare to 1e-12 relative)."""
    for i in range(f.n_in()):
        if f.size1_in(i) * f.size2_in(i) != 1:
            raise ModelError(f"{f.name()}: input {f.name_in(i)} is not scalar")
    for i in range(f.n_out()):
        if f.size1_out(i) * f.size2_out(i) != 1:
            raise ModelError(f"{f.name()}: output {f.name_out(i)} is not scalar")
    real = prec.ctype
    zero, one = prec.literal(0.0), prec.literal(1.0)
    nodes, outs = _graph(f)
    _fuse(nodes)
    live, as_value = _reachable(nodes, [n for _, n in outs], {})
    text: dict[int, str] = {}
    lines: list[str] = []
    count = 0
    plan = _reciprocal_plan(nodes, live, as_value) if share_reciprocals else {}
    if plan:  # denominators read only by rewritten divisions are no longer printed
        live, as_value = _reachable(nodes, [n for _, n in outs], plan)
    recip: dict[tuple[int, int], str] = {}  # (base, power) -> C name of base**-power

    def power(b: int, e: int) -> str:
        """The C name of 1 / b**e, printed once at its first use (addition chain over the
        powers already printed, else halving)."""
        if (b, e) in recip:
            return recip[(b, e)]
        if e == 1:
            rhs = f"{one} / {text[b]}"
            name = f"r_{sum(1 for k in recip if k[1] == 1)}"
        else:
            have = sorted((k[1] for k in recip if k[0] == b), reverse=True)
            e1 = next((a for a in have if a < e and (e - a) in have), e // 2)
            x1, x2 = power(b, e1), power(b, e - e1)
            rhs = f"{x1} * {x2}"
            name = f"{power(b, 1)}_{e}"
        recip[(b, e)] = name
        lines.append(f"    const {real} {name} = {rhs};")
        return name

    expr: str
    logical = set(_COMPARE) | {ca.OP_NOT, ca.OP_AND, ca.OP_OR}

    def cond(i: int) -> str:
        """Node i as a C truth value."""
        n = nodes[i]
        if n.op in _COMPARE:
            return f"({text[n.args[0]]} {_COMPARE[n.op]} {text[n.args[1]]})"
        if n.op == ca.OP_NOT:
            return f"!{cond(n.args[0])}"
        if n.op == ca.OP_AND:
            return f"({cond(n.args[0])} && {cond(n.args[1])})"
        if n.op == ca.OP_OR:
            return f"({cond(n.args[0])} || {cond(n.args[1])})"
        return f"({text[i]} != {zero})"

    for i, n in enumerate(nodes):
        if i not in live:
            continue
        op = n.op
        if op == ca.OP_INPUT:
            text[i] = f.name_in(n.index)
            continue
        if op == ca.OP_CONST:
            text[i] = prec.literal(n.value)
            continue
        if op in logical and i not in as_value:
            continue  # printed inline where it is used as a condition
        a = text.get(n.args[0], "") if n.args else ""
        b = text.get(n.args[1], "") if len(n.args) > 1 else ""
        if i in plan:
            rp = power(*plan[i])
            num = nodes[n.args[0]]
            if op == ca.OP_INV or (num.op == ca.OP_CONST and num.value == 1.0):
                text[i] = rp  # 1 / d is the reciprocal itself
                continue
            expr = f"{a} * {rp}"
        elif op in _INFIX:
            expr = f"{a} {_INFIX[op]} {b}"
        elif op == ca.OP_NEG:
            expr = f"-{a}"
        elif op == ca.OP_SQ:
            expr = f"{a} * {a}"
        elif op == ca.OP_TWICE:
            expr = f"{a} + {a}"
        elif op == ca.OP_INV:
            expr = f"{one} / {a}"
        elif op in _UNARY_FN:
            expr = f"{prec.fn(_UNARY_FN[op])}({a})"
        elif op in _BINARY_FN:
            expr = f"{prec.fn(_BINARY_FN[op])}({a}, {b})"
        elif op == ca.OP_CONSTPOW:
            e = nodes[n.args[1]]
            if e.op == ca.OP_CONST and float(e.value).is_integer() and 0 <= e.value <= 8:
                expr = " * ".join([a] * int(e.value)) if e.value else one
            else:
                expr = f"{prec.fn('pow')}({a}, {b})"
        elif op in logical:
            expr = f"{cond(i)} ? {one} : {zero}"
        elif op == ca.OP_IF_ELSE_ZERO:
            expr = f"{cond(n.args[0])} ? {b} : {zero}"
        elif op == _SELECT:
            expr = f"{cond(n.args[0])} ? {b} : {text[n.args[2]]}"
        elif op == ca.OP_FMIN:
            expr = f"({a} < {b}) ? {a} : {b}"
        elif op == ca.OP_FMAX:
            expr = f"({a} > {b}) ? {a} : {b}"
        elif op == ca.OP_SIGN:
            expr = f"({a} > {zero}) ? {one} : (({a} < {zero}) ? -{one} : {zero})"
        else:
            raise ModelError(f"{f.name()}: CasADi operation {op} has no C printer")
        name = f"v_{count}"
        count += 1
        lines.append(f"    const {real} {name} = {expr};")
        text[i] = name
    for o, i in outs:
        lines.append(f"    *{f.name_out(o)} = {text[i]};")
    used_inputs = {nodes[i].index for i in live if nodes[i].op == ca.OP_INPUT}
    params = [f"{real} {f.name_in(i)}" for i in range(f.n_in())]
    params += [f"{real} *{f.name_out(i)}" for i in range(f.n_out())]
    unused = [f.name_in(i) for i in range(f.n_in()) if i not in used_inputs]
    body = [f"    (void){n};" for n in unused] + lines
    head = f"{storage} void {c_name}({', '.join(params)})".strip()
    # the description may carry a user's text (a law's term): escaped for a C comment
    comment = f"/* {c_comment(doc)} */\n" if doc else ""
    return comment + head + "\n{\n" + "\n".join(body) + "\n}\n"
