"""The independent second check of PROVED identities (python-flint polynomials, #17)."""

from __future__ import annotations

import pytest
import sympy as sp

from shapeverify.engine import Verdict, verify
from shapeverify.engine import polycheck as pc
from shapeverify.engine.claims import Identity

x, y = sp.symbols("x y", real=True)
r = sp.Symbol("r", positive=True)
f = sp.Function("f")


@pytest.mark.parametrize(
    "expr",
    [
        sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1,
        sp.sin(3 * x) - 3 * sp.sin(x) + 4 * sp.sin(x) ** 3,
        sp.cos(x + y) - sp.cos(x) * sp.cos(y) + sp.sin(x) * sp.sin(y),
        sp.cosh(x) ** 2 - sp.sinh(x) ** 2 - 1,
        sp.cos(5 * sp.atan2(y, x)) * sp.sqrt(x**2 + y**2) ** 5
        - (x**5 - 10 * x**3 * y**2 + 5 * x * y**4),
        sp.sqrt(r**2 * sp.sin(x) ** 2 + r**2 * sp.cos(x) ** 2) - r,
        sp.Abs(x) ** 2 - x**2,
        sp.sign(x) * sp.Abs(x) - x,
        f(x) * (x + 1) ** 2 - f(x) * (x**2 + 2 * x + 1),
        (x**2 - 1) / (x - 1) - (x + 1),
    ],
)
def test_confirms_identities(expr: sp.Expr) -> None:
    ok, note = pc.independent_zero(expr)
    assert ok is True, note


@pytest.mark.parametrize(
    "expr",
    [
        sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1 - sp.Rational(1, 10**30),
        sp.sqrt(x**2) - x,  # the principal root of x² is |x|, not x: never confirmed
        sp.exp(x + y) - sp.exp(x) - sp.exp(y),
    ],
)
def test_never_confirms_false_identities(expr: sp.Expr) -> None:
    ok, _ = pc.independent_zero(expr)
    assert ok is not True


def test_zero_over_zero_is_not_confirmed() -> None:
    z = sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1
    w = sp.sin(2 * x) - 2 * sp.sin(x) * sp.cos(x)
    ok, note = pc.independent_zero(z / w)
    assert ok is False and "0/0" in note


def test_proved_needs_the_second_check(monkeypatch) -> None:
    c = Identity.equal("pyth", sp.sin(x) ** 2 + sp.cos(x) ** 2, sp.Integer(1), title="",
                       provenance="t")  # fmt: skip
    assert verify(c, seed=1).verdict is Verdict.PROVED
    monkeypatch.setattr(pc, "independent_zero", lambda e: (False, "forced disagreement"))
    r = verify(c, seed=1)
    assert r.verdict is Verdict.UNKNOWN
    assert any("DISAGREES" in a.detail for a in r.attempts)
