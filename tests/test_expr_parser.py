"""The safe parser: accepted grammar, hostile inputs, and property tests."""

from __future__ import annotations

import math

import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from shapeverify.errors import ExpressionError
from shapeverify.expr_parser import parse_expression, parse_number

x, y = sp.symbols("x y", real=True)
V = {"x": x, "y": y}

HOSTILE = [
    ("__import__('os').system('id')", "__import__('os').system"),
    ("().__class__", "().__class__"),
    ("(lambda: 1)()", "lambda: 1"),
    ("x" * 10**6, None),
    ("9**9**9**9", "9**9"),
    ("x.real", "x.real"),
    ("x[0]", "x[0]"),
    ("sin(x=1)", "x"),
    ("foo(x)", "foo"),
    ("z", "z"),
    ("__builtins__", "__builtins__"),
    ("[i for i in (1, 2)]", None),
    ("open('/etc/passwd')", "open"),
    ("'abc'", "'abc'"),
    ("x if y else 1", None),
    ("x // 2", "//"),
    ("x % 2", "%"),
    ("x and y", None),
    ("x < y", None),
    ("(x := 3)", None),
    ("sin(*[x])", None),
    ("sin", "sin"),
    ("sin(x, y)", "sin"),
    ("x +", None),
    ("", None),
    ("1e400", None),
    ("x**1000", "1000"),
    ("(((9**64)**64)**64)", None),
    ("exp(x)\nimport os", None),
    ("True", "True"),
    ("1j", "1j"),
    ("getattr(x, 'y')", "getattr"),
    ("sin(" * 60 + "x" + ")" * 60, None),
    ("(" * 300 + "x" + ")" * 300, None),
]


@pytest.mark.parametrize("text,token", HOSTILE)
def test_hostile_inputs_are_refused(text: str, token: str | None) -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, V)
    msg = str(info.value)
    assert msg  # a message is given
    if token is not None:
        assert info.value.token == token, msg
        assert info.value.column is not None and info.value.column >= 1


def test_column_of_unknown_name() -> None:
    with pytest.raises(ExpressionError) as info:
        parse_expression("x + 2*zeta", V)
    assert info.value.token == "zeta"
    assert info.value.column == 7
    assert "allowed variables: x, y" in str(info.value)


def test_accepted_grammar() -> None:
    e = parse_expression("sqrt(x**2 + y**2) - (20 + sin(5*atan2(y, x) + pi/2))", V)
    ref = sp.sqrt(x**2 + y**2) - (20 + sp.sin(5 * sp.atan2(y, x) + sp.pi / 2))
    assert sp.simplify(e - ref) == 0
    assert parse_expression("-x + +y", V) == -x + y
    assert parse_expression("abs(x/7)**2.5", V) == sp.Abs(x / 7) ** sp.Rational(5, 2)
    assert parse_expression("0.1", V) == sp.Rational(1, 10)  # decimals are exact
    assert parse_expression("E**x", V) == sp.exp(x)


def test_parse_number() -> None:
    assert parse_number("pi/2") == pytest.approx(math.pi / 2)
    assert parse_number(3) == 3.0
    with pytest.raises(ExpressionError):
        parse_number("sqrt(-1)")
    with pytest.raises(ExpressionError):
        parse_number("x")


# -- property tests ------------------------------------------------------------------------
# Each generated case is a pair (text, expected sympy expression built directly), so no
# string is ever evaluated by Python.

_LEAVES = {
    "x": x,
    "y": y,
    "pi": sp.pi,
    "E": sp.E,
    "2": sp.Integer(2),
    "3": sp.Integer(3),
    "0.5": sp.Rational(1, 2),
    "7": sp.Integer(7),
}
_leaf = st.sampled_from(sorted(_LEAVES)).map(lambda k: (k, _LEAVES[k]))
_FUN = {"sin": sp.sin, "cos": sp.cos, "exp": sp.exp, "atan": sp.atan}
_OPS = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b}


def _combine(
    children: st.SearchStrategy[tuple[str, sp.Expr]],
) -> st.SearchStrategy[tuple[str, sp.Expr]]:
    return st.one_of(
        st.tuples(children, st.sampled_from(sorted(_OPS)), children).map(
            lambda t: (f"({t[0][0]} {t[1]} {t[2][0]})", _OPS[t[1]](t[0][1], t[2][1]))
        ),
        st.tuples(children, st.sampled_from([2, 3])).map(
            lambda t: (f"({t[0][0]})**{t[1]}", t[0][1] ** t[1])
        ),
        st.tuples(st.sampled_from(sorted(_FUN)), children).map(
            lambda t: (f"{t[0]}({t[1][0]})", _FUN[t[0]](t[1][1]))
        ),
        children.map(lambda c: (f"-({c[0]})", -c[1])),
    )


exprs = st.recursive(_leaf, _combine, max_leaves=12)


@given(exprs)
@settings(max_examples=150, deadline=None)
def test_grammar_round_trip(case: tuple[str, sp.Expr]) -> None:
    """Every generated allowed expression parses to the expression it spells."""
    text, expected = case
    e = parse_expression(text, V)
    pt = {x: sp.Rational(3, 10), y: sp.Rational(-17, 10)}
    got, want = complex(sp.N(e.subs(pt), 30)), complex(sp.N(expected.subs(pt), 30))
    assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


@given(st.text(max_size=60))
@settings(max_examples=300, deadline=None)
def test_arbitrary_text_never_escapes(text: str) -> None:
    """Arbitrary text either parses to a sympy expression or raises ExpressionError."""
    try:
        e = parse_expression(text, V)
    except ExpressionError:
        return
    assert isinstance(e, sp.Basic)
    assert e.free_symbols <= {x, y}
