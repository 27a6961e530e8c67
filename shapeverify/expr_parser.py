"""Safe parsing of user expression strings into sympy.

User strings (boundary expressions, numeric parameters in scenario and claim
files) are parsed with :func:`ast.parse` and then *walked with an allow-list*:
only numbers, the named variables, ``+ - * / **``, unary minus/plus,
parentheses and a fixed set of functions and constants are accepted.  The
sympy expression is built node by node from that walk -- ``eval``, ``exec``,
``sympify`` and ``parse_expr`` are never called on the user's text.

Everything else (attribute access, subscripts, lambdas, comprehensions,
dunder names, unknown names or functions, keyword arguments, strings, over-long
or over-deep input, huge numeric powers such as ``9**9**9**9``) is refused with
an :class:`~shapeverify.errors.ExpressionError` naming the token and its column.

Examples
--------
>>> import sympy as sp
>>> x, y = sp.symbols("x y", real=True)
>>> parse_expression("sqrt(x**2 + y**2) - 20", {"x": x, "y": y})
sqrt(x**2 + y**2) - 20
"""

from __future__ import annotations

import ast
import re
from collections.abc import Callable, Mapping
from typing import Any

import sympy as sp

from .errors import ExpressionError

#: Longest accepted input, in characters.
MAX_LENGTH = 2000
#: Deepest accepted nesting of the syntax tree.
MAX_DEPTH = 40
#: Largest number of syntax nodes.
MAX_NODES = 2000
#: Largest magnitude of a numeric exponent (``x**200`` is refused).
MAX_EXPONENT = 64
#: Largest magnitude of a numeric literal.
MAX_LITERAL = 10**15
#: Largest polynomial degree the expression can reach (``((x**64)**64)**64`` is refused):
#: a bound tracked while building, products add degrees, powers multiply them.
MAX_DEGREE = 512
#: Deepest nesting of exponential growth (``exp``, ``sinh``, ``cosh`` and powers with a
#: non-constant exponent): ``exp(exp(exp(exp(4))))`` is refused.
MAX_TOWER = 3
#: Working precision (decimal digits, and the most evalf may use) of constant evaluation.
EVAL_DIGITS = 30
EVAL_MAXN = 200
#: Largest magnitude of an evaluated constant (a parameter, a point coordinate).
MAX_MAGNITUDE = 1e300

_GROWTH = {"exp", "sinh", "cosh"}

#: Largest decimal exponent a literal may carry (``1e-3000000`` is refused before any
#: exact rational is built from it).
MAX_DECIMAL_EXPONENT = 400
#: Longest numeric literal, in characters.
MAX_LITERAL_CHARS = 60
#: Anything but the characters an expression is made of (comments ``#``, quotes, control
#: characters, non-ASCII) is refused before parsing: Python's parser would drop a
#: comment, whose text could then reach generated code.
_FORBIDDEN = re.compile(r"[^A-Za-z0-9_ \t+\-*/().,]")
_NUMBER = re.compile(r"(?<![A-Za-z_0-9.])(\d[\d_]*\.?[\d_]*|\.\d[\d_]*)([eE][+-]?\d+)?")


class _LongNumber:
    """A finder of literals that are too long or carry too large an exponent."""

    def search(self, text: str) -> re.Match[str] | None:
        for m in _NUMBER.finditer(text):
            exp = m.group(2)
            if len(m.group(0)) > MAX_LITERAL_CHARS or (
                exp is not None and abs(int(exp[1:].lstrip("+-") or 0)) > MAX_DECIMAL_EXPONENT
            ):
                return m
        return None


_LONG_NUMBER = _LongNumber()


def _atan2(yv: sp.Expr, xv: sp.Expr) -> sp.Expr:
    return sp.atan2(yv, xv)


#: Allowed functions: name -> (sympy constructor, number of arguments).
FUNCTIONS: dict[str, tuple[Callable[..., sp.Expr], int]] = {
    "sin": (sp.sin, 1),
    "cos": (sp.cos, 1),
    "tan": (sp.tan, 1),
    "asin": (sp.asin, 1),
    "acos": (sp.acos, 1),
    "atan": (sp.atan, 1),
    "atan2": (_atan2, 2),
    "sinh": (sp.sinh, 1),
    "cosh": (sp.cosh, 1),
    "tanh": (sp.tanh, 1),
    "exp": (sp.exp, 1),
    "log": (sp.log, 1),
    "sqrt": (sp.sqrt, 1),
    "abs": (sp.Abs, 1),
    "min": (sp.Min, 2),
    "max": (sp.Max, 2),
}

#: Allowed constants.
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "E": sp.E}

_BINOPS: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
}

_OP_TOKENS: dict[type, str] = {
    ast.FloorDiv: "//",
    ast.Mod: "%",
    ast.MatMult: "@",
    ast.BitAnd: "&",
    ast.BitOr: "|",
    ast.BitXor: "^",
    ast.LShift: "<<",
    ast.RShift: ">>",
    ast.Invert: "~",
    ast.Not: "not",
}


def _col(node: ast.AST) -> int | None:
    off = getattr(node, "col_offset", None)
    return None if off is None else off + 1


def _token(node: ast.AST, source: str) -> str:
    seg = ast.get_source_segment(source, node)
    if seg is None:
        return type(node).__name__
    return seg if len(seg) <= 40 else seg[:37] + "..."


class _Builder:
    def __init__(
        self,
        source: str,
        variables: Mapping[str, sp.Expr],
        functions: Mapping[str, tuple[Callable[..., sp.Expr], int]] | None = None,
    ) -> None:
        self.source = source
        self.variables = dict(variables)
        self.functions = {**FUNCTIONS, **(functions or {})}
        self.nodes = 0
        #: per syntax node: (degree bound, exponential tower depth)
        self.size: dict[int, tuple[int, int]] = {}

    def _bound(self, node: ast.AST, deg: int, tower: int) -> None:
        if deg > MAX_DEGREE:
            raise self.fail(
                f"expression reaches degree {deg} (more than {MAX_DEGREE}); expand it less", node
            )
        if tower > MAX_TOWER:
            raise self.fail(
                f"exponentials nested {tower} deep (more than {MAX_TOWER}); such values "
                "overflow every float format",
                node,
            )
        self.size[id(node)] = (deg, tower)

    def _sz(self, node: ast.AST) -> tuple[int, int]:
        return self.size.get(id(node), (0, 0))

    def fail(self, msg: str, node: ast.AST, token: str | None = None) -> ExpressionError:
        return ExpressionError(
            msg,
            token=token if token is not None else _token(node, self.source),
            column=_col(node),
            source=self.source,
        )

    def build(self, node: ast.AST, depth: int = 0) -> sp.Expr:
        expr = self._build(node, depth)
        if id(node) not in self.size:
            self._bound(node, *self._combine(node))
        return expr

    def _combine(self, node: ast.AST) -> tuple[int, int]:
        """Degree bound and tower depth of ``node`` from its children's."""
        if isinstance(node, ast.Constant):
            return (0, 0)
        if isinstance(node, ast.Name):
            return (1 if node.id in self.variables else 0, 0)
        if isinstance(node, ast.UnaryOp):
            return self._sz(node.operand)
        if isinstance(node, ast.BinOp):
            (da, ta), (db, tb) = self._sz(node.left), self._sz(node.right)
            if isinstance(node.op, ast.Add | ast.Sub):
                return (max(da, db), max(ta, tb))
            return (da + db, max(ta, tb))  # products; quotients as numerator + denominator
        if isinstance(node, ast.Call):
            subs = [self._sz(a) for a in node.args]
            d = max((x for x, _ in subs), default=0)
            t = max((y for _, y in subs), default=0)
            name = node.func.id if isinstance(node.func, ast.Name) else ""
            return (d, t + 1 if name in _GROWTH else t)
        return (0, 0)

    def _build(self, node: ast.AST, depth: int = 0) -> sp.Expr:
        self.nodes += 1
        if self.nodes > MAX_NODES:
            raise self.fail(f"expression has more than {MAX_NODES} parts; simplify it", node)
        if depth > MAX_DEPTH:
            raise self.fail(f"expression is nested deeper than {MAX_DEPTH} levels", node)
        if isinstance(node, ast.Constant):
            return self._constant(node)
        if isinstance(node, ast.Name):
            return self._name(node)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -self.build(node.operand, depth + 1)
            if isinstance(node.op, ast.UAdd):
                return self.build(node.operand, depth + 1)
            raise self.fail(
                "operator not allowed; use + - * / ** only",
                node,
                _OP_TOKENS.get(type(node.op), type(node.op).__name__),
            )
        if isinstance(node, ast.BinOp):
            left = self.build(node.left, depth + 1)
            right = self.build(node.right, depth + 1)
            if isinstance(node.op, ast.Pow):
                return self._power(left, right, node)
            op = _BINOPS.get(type(node.op))
            if op is None:
                raise self.fail(
                    "operator not allowed; use + - * / ** only",
                    node,
                    _OP_TOKENS.get(type(node.op), type(node.op).__name__),
                )
            if isinstance(node.op, ast.Div) and right == 0:
                raise self.fail("division by zero", node)
            return op(left, right)
        if isinstance(node, ast.Call):
            return self._call(node, depth)
        kind = {
            ast.Attribute: "attribute access",
            ast.Subscript: "subscripts",
            ast.Lambda: "lambda expressions",
            ast.ListComp: "comprehensions",
            ast.GeneratorExp: "comprehensions",
            ast.SetComp: "comprehensions",
            ast.DictComp: "comprehensions",
            ast.Compare: "comparisons",
            ast.BoolOp: "boolean operators",
            ast.IfExp: "conditional expressions",
            ast.Tuple: "tuples",
            ast.List: "lists",
            ast.Dict: "dicts",
            ast.Set: "sets",
            ast.JoinedStr: "strings",
            ast.NamedExpr: "assignment expressions",
            ast.Starred: "starred arguments",
        }.get(type(node), type(node).__name__)
        raise self.fail(f"not allowed in expressions: {kind}", node)

    def _constant(self, node: ast.Constant) -> sp.Expr:
        v = node.value
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise self.fail("only numeric literals are allowed", node)
        if abs(v) > MAX_LITERAL:
            raise self.fail(f"numeric literal larger than {MAX_LITERAL:.0e}", node)
        if isinstance(v, int):
            return sp.Integer(v)
        if v != v or v in (float("inf"), float("-inf")):  # pragma: no cover - not parseable
            raise self.fail("non-finite literal", node)
        # Keep decimal literals exact: 0.1 means 1/10, not the nearest double.
        text = _token(node, self.source)
        try:
            return sp.Rational(text)
        except (TypeError, ValueError):
            return sp.Float(v)

    def _name(self, node: ast.Name) -> sp.Expr:
        name = node.id
        if name.startswith("__") or name.startswith("_"):
            raise self.fail("names starting with '_' are not allowed", node, name)
        if name in self.variables:
            return self.variables[name]
        if name in CONSTANTS:
            return CONSTANTS[name]
        if name in self.functions:
            raise self.fail(f"function '{name}' must be called, e.g. {name}(x)", node, name)
        allowed = ", ".join(sorted(self.variables)) or "none"
        raise self.fail(f"unknown name; allowed variables: {allowed}; constants: pi, E", node, name)

    def _power(self, base: sp.Expr, exponent: sp.Expr, node: ast.BinOp) -> sp.Expr:
        if exponent.is_Number and abs(exponent) > MAX_EXPONENT:
            raise self.fail(
                f"exponent larger than {MAX_EXPONENT} in magnitude",
                node,
                _token(node.right, self.source),
            )
        if base.is_Number and exponent.is_Number and base != 0:
            import math

            magnitude = float(abs(exponent)) * abs(math.log10(abs(float(sp.N(base, 20)))))
            if magnitude > 300:
                raise self.fail("numeric power too large (more than 300 digits)", node)
        if base == 0 and exponent.is_Number and exponent.is_negative:
            raise self.fail("zero raised to a negative power", node)
        (db, tb), (de, te) = self._sz(node.left), self._sz(node.right)
        if exponent.is_Number:
            k = abs(exponent.p) if exponent.is_Rational else int(abs(float(exponent))) + 1
            self._bound(node, db * int(min(k, MAX_DEGREE + 1)), tb)
        elif de == 0 and te == 0 and exponent.free_symbols == set():
            self._bound(node, db * MAX_EXPONENT, tb)  # a constant exponent such as pi
        else:
            self._bound(node, max(db, de), max(tb, te) + 1)
        return sp.Pow(base, exponent)

    def _call(self, node: ast.Call, depth: int) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            raise self.fail(
                "only calls of the allowed functions by name are allowed",
                node,
                _token(node.func, self.source),
            )
        name = node.func.id
        if name not in self.functions:
            allowed = ", ".join(sorted(self.functions))
            raise self.fail(f"unknown function; allowed: {allowed}", node.func, name)
        if node.keywords:
            kw = node.keywords[0]
            raise self.fail(
                "keyword arguments are not allowed", kw, kw.arg if kw.arg is not None else "**"
            )
        fn, nargs = self.functions[name]
        if len(node.args) != nargs:
            raise self.fail(
                f"function '{name}' takes {nargs} argument(s), got {len(node.args)}", node, name
            )
        args = [self.build(a, depth + 1) for a in node.args]
        return fn(*args)


def parse_expression(
    text: str,
    variables: Mapping[str, sp.Expr] | None = None,
    functions: Mapping[str, tuple[Callable[..., sp.Expr], int]] | None = None,
) -> sp.Expr:
    """Parse ``text`` into a sympy expression over ``variables`` (allow-list only).

    Parameters
    ----------
    text:
        The user's expression, e.g. ``"r - (20 + sin(5*theta + pi/2))"``.
    variables:
        Map from allowed variable names to the sympy objects they stand for.
    functions:
        Functions allowed besides :data:`FUNCTIONS` (name → (builder, arity)), e.g. the
        user laws' σ₋.

    Raises
    ------
    ExpressionError
        If the text is not an allowed expression; the message names the offending
        token and its 1-based column.
    """
    if not isinstance(text, str):
        raise ExpressionError(f"expression must be a string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ExpressionError(
            f"expression is {len(text)} characters long; the limit is {MAX_LENGTH}",
            token=text[:20] + "...",
            column=MAX_LENGTH + 1,
        )
    if not text.strip():
        raise ExpressionError("expression is empty")
    if "\n" in text or "\r" in text:
        raise ExpressionError(
            "expression must be on one line",
            token="\\n",
            column=min(i for i in (text.find("\n"), text.find("\r")) if i >= 0) + 1,
        )
    big = _LONG_NUMBER.search(text)
    if big is not None:
        raise ExpressionError(
            f"numeric literal too long or its exponent beyond ±{MAX_DECIMAL_EXPONENT}; "
            "write it with fewer digits",
            token=big.group(0)[:20],
            column=big.start() + 1,
        )
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        col = max(1, exc.offset) if exc.offset is not None else None
        tok = text.strip()[col - 1] if col and 0 < col <= len(text.strip()) else None
        raise ExpressionError(
            f"syntax error: {exc.msg}", token=tok, column=col, source=text
        ) from None
    except (ValueError, RecursionError, MemoryError) as exc:
        raise ExpressionError(f"cannot parse expression: {type(exc).__name__}") from None
    builder = _Builder(text.strip(), variables or {}, functions)
    try:
        expr = builder.build(tree.body)
    except RecursionError:
        raise ExpressionError(f"expression is nested deeper than {MAX_DEPTH} levels") from None
    # Python's parser drops a comment and accepts some odd whitespace: what it accepted
    # must also be made of an expression's characters only (a comment's text could
    # otherwise travel with the law into generated code)
    bad = _FORBIDDEN.search(text)
    if bad is not None:
        ch = bad.group(0)
        raise ExpressionError(
            "character not allowed in an expression (only letters, digits, spaces and "
            "+ - * / ( ) , . are): comments, strings and control characters are refused",
            token=ch if ch.isprintable() else f"\\x{ord(ch):02x}",
            column=bad.start() + 1,
        )
    return expr


def parse_number(value: str | int | float, *, what: str = "value") -> float:
    """Parse a numeric parameter that may be written as an expression (``"pi/2"``).

    Numbers pass through; strings go through :func:`parse_expression` with no
    variables and must evaluate to a finite real number.
    """
    if isinstance(value, bool):
        raise ExpressionError(f"{what}: expected a number, got a boolean")
    if isinstance(value, int | float):
        v = float(value)
    else:
        v = evaluate_constant(parse_expression(value, {}), what=what, text=value)
    if v != v or v in (float("inf"), float("-inf")):
        raise ExpressionError(f"{what}: '{value}' is not finite")
    return v


def evaluate_constant(e: sp.Expr, *, what: str = "value", text: str | None = None) -> float:
    """The value of a constant expression as a float, evaluated with bounded work: sympy's
    ``evalf`` at :data:`EVAL_DIGITS` digits with ``strict=True`` and at most
    :data:`EVAL_MAXN` digits of extra precision, so a quantity that cannot be told from 0
    (``1/(sin(1)**2 + cos(1)**2 - 1)``) is refused instead of returning noise, and
    magnitudes beyond :data:`MAX_MAGNITUDE` are refused."""
    shown = text if text is not None else str(e)
    if e.free_symbols:
        raise ExpressionError(f"{what}: '{shown}' is not a number (it has free symbols)")
    if e.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ExpressionError(f"{what}: '{shown}' is not finite")
    try:
        val = e.evalf(EVAL_DIGITS, strict=True, maxn=EVAL_MAXN)
    except sp.core.evalf.PrecisionExhausted:
        raise ExpressionError(
            f"{what}: '{shown}' cannot be evaluated reliably (a part of it is "
            "indistinguishable from zero at the working precision; is it exactly 0?)"
        ) from None
    except (TypeError, ValueError, ZeroDivisionError, OverflowError):
        raise ExpressionError(f"{what}: '{shown}' is not a number") from None
    re_, im_ = val.as_real_imag()
    try:
        c = complex(float(re_), float(im_))
    except (TypeError, ValueError, OverflowError):
        raise ExpressionError(f"{what}: '{shown}' is not a finite real number") from None
    if c.imag != 0 and abs(c.imag) > 1e-12 * max(1.0, abs(c.real)):
        raise ExpressionError(f"{what}: '{shown}' is not a real number")
    if not abs(c.real) <= MAX_MAGNITUDE:
        raise ExpressionError(f"{what}: '{shown}' is not finite (or beyond {MAX_MAGNITUDE:g})")
    return c.real


def parse_exact(value: str | int | float, *, what: str = "value") -> sp.Expr:
    """Like :func:`parse_number` but returns an exact sympy number (``pi/2`` stays ``pi/2``)."""
    if isinstance(value, bool):
        raise ExpressionError(f"{what}: expected a number, got a boolean")
    if isinstance(value, int):
        return sp.Integer(value)
    if isinstance(value, float):
        if value != value or value in (float("inf"), float("-inf")):
            raise ExpressionError(f"{what}: {value!r} is not finite")
        return sp.Rational(repr(value))
    e = parse_expression(value, {})
    parse_number(value, what=what)
    return e
