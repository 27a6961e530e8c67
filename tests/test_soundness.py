"""A soundness suite written for issue #17, separate from the ledger: claims of the kinds
that trip symbolic and interval engines (removable singularities and 0/0, branch cuts,
claims false only on a thin sliver or at one boundary point, differences far below float
resolution, identities that need real rewriting, Hessians false at one point, region
edges at floats that are not the decimals they print as).

Every false claim carries a witness that is checked here independently of the engine,
with mpmath at 50 digits.  The suite asserts: no false claim is PROVED, no true claim is
REFUTED, and every REFUTED counterexample is itself a violation by mpmath at 50 digits
at a point inside the region (checked with exact rationals).  The UNKNOWN count is
reported, not asserted.
"""

from __future__ import annotations

from fractions import Fraction

import mpmath
import pytest
import sympy as sp

from shapeverify.engine import Verdict, verify_all
from shapeverify.engine.claims import PSD, Claim, Identity, Sign
from shapeverify.engine.domain import Domain

x, y = sp.symbols("x y", real=True)
t = sp.Symbol("t", positive=True)
S, C = sp.sin, sp.cos


def _I(name: str, lhs: sp.Expr, rhs: sp.Expr, dom: Domain | None = None) -> Identity:
    return Identity.equal(
        name, lhs, rhs, title=name, provenance="soundness suite", domain=dom or Domain()
    )


def _S(name: str, e: sp.Expr, rel: str, dom: Domain | None = None) -> Sign:
    return Sign(
        id=name, title=name, provenance="soundness suite", expr=e, rel=rel, domain=dom or Domain()
    )


def box(**iv: tuple[float, float]) -> Domain:
    syms = {"x": x, "y": y, "t": t}
    return Domain({syms[k]: v for k, v in iv.items()})


TRUE: list[Claim] = [
    _I("T-pythagoras", S(x) ** 2 + C(x) ** 2, sp.Integer(1)),
    _I("T-hyperbolic", sp.cosh(x) ** 2 - sp.sinh(x) ** 2, sp.Integer(1)),
    _I("T-exp-product", sp.exp(x) * sp.exp(-x), sp.Integer(1)),
    _I("T-removable", (x**2 - 1) / (x - 1), x + 1),
    _I("T-double-angle", S(2 * x), 2 * S(x) * C(x)),
    _I("T-cos-double", C(2 * x), C(x) ** 2 - S(x) ** 2),
    _I("T-tan-cos", sp.tan(x) * C(x), S(x), box(x=(-1.5, 1.5))),
    _I("T-sqrt-square", sp.sqrt(x**2), sp.Abs(x)),
    _I("T-log-exp", sp.log(sp.exp(x)), x),
    _I("T-exp-log", sp.exp(sp.log(t)), t),
    _I("T-cube", (x + y) ** 3, x**3 + 3 * x**2 * y + 3 * x * y**2 + y**3),
    _I("T-sqrt-t-squared", sp.sqrt(t) ** 2, t),
    _I("T-partial-fractions", 1 / (1 + x**2) - 1 + x**2 / (1 + x**2), sp.Integer(0)),
    _I("T-sin-sum", S(x + y), S(x) * C(y) + C(x) * S(y)),
    _I("T-abs-product", sp.Abs(x * y), sp.Abs(x) * sp.Abs(y)),
    _I("T-sinh-exp", (sp.exp(x) - sp.exp(-x)) / 2, sp.sinh(x)),
    _I("T-cos4-sin4", C(x) ** 4 - S(x) ** 4, C(2 * x)),
    _I("T-atan-derivative", sp.diff(sp.atan(x), x), 1 / (1 + x**2)),
    _I("T-tanh", sp.tanh(x), sp.sinh(x) / sp.cosh(x)),
    _I("T-atan2-right-half", sp.atan2(y, x), sp.atan(y / x), box(x=(0.5, 3.0))),
    _S("T-sum-squares-plus-one", x**2 + y**2 + 1, ">0"),
    _S("T-exp-positive", sp.exp(x), ">0"),
    _S("T-square-of-difference", x**2 - 2 * x * y + y**2, ">=0"),
    _S("T-cosh-at-least-one", sp.cosh(x) - 1, ">=0"),
    _S("T-third-minus-x-float-edge", sp.Rational(1, 3) - x, ">0", box(x=(0.0, 0.3333333333333333))),
    _S("T-tenth-float-edge", x - sp.Rational(1, 10), ">=0", box(x=(0.1, 1.0))),
    _S("T-parabola-on-unit", x * (1 - x), ">=0", box(x=(0.0, 1.0))),
    _S("T-am-gm", t + 1 / t - 2, ">=0"),
    _S("T-hypot-above-abs", sp.sqrt(x**2 + 1) - sp.Abs(x), ">0"),
    _S("T-log-one-plus-square", sp.log(1 + x**2), ">=0"),
    _S("T-sin-at-most-one", 1 - S(x), ">=0"),
    _S("T-quartic", x**4 - x**2 + 1, ">0"),
    _S("T-exp-tangent", sp.exp(x) - 1 - x, ">=0"),
    PSD(
        id="T-psd-diag",
        title="",
        provenance="soundness suite",
        matrix=sp.Matrix([[x**2 + 1, 0], [0, 2]]),
        domain=Domain(),
    ),
]

#: (claim, witness point, what the witness shows); the witness is checked with mpmath.
FALSE: list[tuple[Claim, dict[str, object]]] = [
    (_I("F-below-float", S(x) ** 2 + C(x) ** 2, 1 + sp.Rational(1, 10**30)), {"x": 1}),
    (_I("F-sqrt-square-branch", sp.sqrt(x**2), x, box(x=(-2.0, 2.0))), {"x": -1}),
    (
        _I("F-atan2-left-half", sp.atan2(y, x), sp.atan(y / x), box(x=(-2.0, -0.5))),
        {"x": -1, "y": 1},
    ),
    (_S("F-double-root", x**2 - 2 * x + 1, ">0", box(x=(0.0, 2.0))), {"x": 1}),
    (
        _S("F-third-square", (x - sp.Rational(1, 3)) ** 2, ">0", box(x=(0.0, 1.0))),
        {"x": Fraction(1, 3)},
    ),
    (_S("F-edge-point", x - sp.Rational(1, 10**20), ">0", box(x=(0.0, 1.0))), {"x": 0}),
    (
        _S(
            "F-thin-sliver",
            (x - sp.Rational(1, 2)) ** 2 - sp.Rational(1, 10**12),
            ">=0",
            box(x=(0.0, 1.0)),
        ),
        {"x": Fraction(1, 2)},
    ),
    (
        _S("F-exp-quadratic", sp.exp(x) - 1 - x - x**2, ">=0", box(x=(-1.0, 1.0))),
        {"x": Fraction(1, 2)},
    ),
    (
        _S("F-sin-below-x", x - sp.Rational(1, 10**30) - S(x), ">=0", box(x=(0.0, 1.0))),
        {"x": 0},
    ),
    (_S("F-cos-positive", C(x), ">0", box(x=(-2.0, 2.0))), {"x": 2}),
    (_S("F-reciprocal", 1 / x, ">0", box(x=(-1.0, 1.0))), {"x": Fraction(-1, 2)}),
    (_I("F-removable-wrong", (x**2 - 1) / (x - 1), x - 1), {"x": 2}),
    (_I("F-triangle-equality", sp.Abs(x + y), sp.Abs(x) + sp.Abs(y)), {"x": 1, "y": -1}),
    (_S("F-cosh-quadratic", sp.cosh(x) - 1 - x**2, ">=0"), {"x": 1}),
    (_S("F-log-above-x", sp.log(1 + x) - x, ">=0", box(x=(0.0, 1.0))), {"x": 1}),
    (_S("F-cubic", x**3 - x, ">=0", box(x=(-2.0, 2.0))), {"x": Fraction(1, 2)}),
    (_S("F-tan-below-x", x - sp.tan(x), ">0", box(x=(0.1, 1.0))), {"x": Fraction(1, 2)}),
    (_I("F-sin-square-vs-sin-of-square", S(x) ** 2, S(x**2)), {"x": 1}),
    (_I("F-exp-additive", sp.exp(x + y), sp.exp(x) + sp.exp(y)), {"x": 0, "y": 0}),
    (_S("F-tiny-square", x**2 - sp.Rational(1, 10**40), ">=0", box(x=(-1.0, 1.0))), {"x": 0}),
    (
        _S(
            "F-third-float-edge-over", sp.Rational(1, 3) - x, ">0", box(x=(0.0, 0.3333333333333334))
        ),
        {"x": Fraction(0.3333333333333334)},
    ),
    (
        _S("F-reverse-triangle", sp.sqrt(x**2 + y**2) - sp.Abs(x) - sp.Abs(y), ">=0"),
        {"x": 1, "y": 1},
    ),
    (_S("F-gaussian", sp.exp(-(x**2)) - 1 + x**2 / 2, ">=0", box(x=(-1.0, 1.0))), {"x": 1}),
    (
        _S("F-product-bound", 1 - x * y, ">=0", box(x=(0.0, 2.0), y=(0.0, 2.0))),
        {"x": 2, "y": 2},
    ),
    (
        _I("F-limit-as-identity", (S(x) - x) / x**3, -sp.Rational(1, 6), box(x=(0.5, 2.0))),
        {"x": 1},
    ),
    (_S("F-abs-kink", sp.Abs(x) - sp.Rational(1, 10**9), ">0", box(x=(-1.0, 1.0))), {"x": 0}),
    (_I("F-cos-double-sign", C(2 * x), S(x) ** 2 - C(x) ** 2), {"x": 0}),
    (
        _S("F-exp-near-one", sp.exp(x) - 1 - sp.Rational(1, 10**25), ">=0", box(x=(0.0, 1.0))),
        {"x": 0},
    ),
    (_S("F-sqrt-tangent", 1 + x / 2 - sp.sqrt(1 + x), "<=0", box(x=(0.0, 3.0))), {"x": 1}),
    (
        _S("F-x-log-x", t * sp.log(t) + sp.Rational(1, 3), ">=0", box(t=(0.01, 1.0))),
        {"t": Fraction(1, 3)},
    ),
    (
        PSD(
            id="F-psd-one-point",
            title="",
            provenance="soundness suite",
            matrix=sp.Matrix([[(x - sp.Rational(1, 2)) ** 2 - sp.Rational(1, 10**6), 0], [0, 1]]),
            domain=box(x=(0.0, 1.0)),
        ),
        {"x": Fraction(1, 2)},
    ),
    (
        PSD(
            id="F-psd-negative-half",
            title="",
            provenance="soundness suite",
            matrix=sp.Matrix([[x, 0], [0, 1]]),
            domain=box(x=(-1.0, 1.0)),
        ),
        {"x": Fraction(-1, 2)},
    ),
]

#: undefined on the whole region (0/0 once trigonometric identities are used): any
#: constant "equals" them nowhere; never PROVED.
UNDEFINED: list[Claim] = [
    _I(
        "U-zero-over-zero",
        (S(x) ** 2 + C(x) ** 2 - 1) / (S(2 * x) - 2 * S(x) * C(x)),
        sp.Integer(3),
    ),
    _I(
        "U-zero-over-zero-other",
        (S(2 * x) - 2 * S(x) * C(x)) / (S(x) ** 2 + C(x) ** 2 - 1),
        sp.Integer(7),
    ),
    _I(
        "U-hyperbolic-0-0",
        (sp.cosh(x) ** 2 - sp.sinh(x) ** 2 - 1) / (C(x) ** 2 + S(x) ** 2 - 1),
        sp.Integer(1),
    ),
]


def _mp(e: sp.Expr, pt: dict[sp.Symbol, object]) -> mpmath.mpc:
    """The value of ``e`` at ``pt`` with mpmath at 50 digits (independent of the engine's
    Arb code and of sympy's evaluation: lambdified to mpmath)."""
    syms = sorted(pt, key=lambda s: s.name)
    f = sp.lambdify(syms, e, modules="mpmath")
    with mpmath.workdps(50):
        args = [
            mpmath.mpf(v.numerator) / v.denominator if isinstance(v, Fraction) else mpmath.mpf(v)
            for v in (pt[s] for s in syms)
        ]
        return mpmath.mpmathify(f(*args))


def _violates(claim: Claim, pt: dict[sp.Symbol, object]) -> bool:
    with mpmath.workdps(50):
        if isinstance(claim, PSD):
            M = claim.matrix.subs(
                {
                    s: sp.Rational(str(v))
                    if not isinstance(v, Fraction)
                    else sp.Rational(v.numerator, v.denominator)
                    for s, v in pt.items()
                }
            )
            ev = mpmath.eigsy(
                mpmath.matrix(
                    [
                        [mpmath.mpf(str(sp.N(M[i, j], 60))) for j in range(M.cols)]
                        for i in range(M.rows)
                    ]
                )
            )[0]
            return min(ev) < -(mpmath.mpf(10) ** -45)
        v = _mp(claim.expr, pt)
        tiny = mpmath.mpf(10) ** -45
        if isinstance(claim, Identity):
            return abs(v) > tiny
        if abs(v.imag) > tiny:
            return True  # not real: the real sign claim fails there
        r = v.real
        return {">=0": r < -tiny, ">0": r <= tiny, "<=0": r > tiny, "<0": r >= -tiny}[claim.rel]


def _inside(claim: Claim, pt: dict[sp.Symbol, object]) -> bool:
    for s, v in pt.items():
        lo, hi = claim.domain.interval(s)
        q = v if isinstance(v, Fraction) else Fraction(v)
        if not Fraction(lo) <= q <= Fraction(hi):
            return False
        if s.is_positive and not q > 0:
            return False
    return True


def _point(claim: Claim, raw: dict[str, object]) -> dict[sp.Symbol, object]:
    by = {s.name: s for s in claim.free_symbols()}
    return {by[k]: v for k, v in raw.items()}


@pytest.mark.parametrize(("claim", "wit"), FALSE, ids=[c.id for c, _ in FALSE])
def test_the_false_claims_witnesses_are_genuine(claim: Claim, wit: dict) -> None:
    pt = _point(claim, wit)
    assert _inside(claim, pt), f"{claim.id}: the witness is outside the region"
    assert _violates(claim, pt), f"{claim.id}: mpmath does not confirm the witness"


@pytest.fixture(scope="module")
def verdicts() -> dict[str, object]:
    claims = TRUE + [c for c, _ in FALSE] + UNDEFINED
    return {r.claim.id: r for r in verify_all(claims, seed=17, jobs=2)}


def test_no_false_claim_is_proved_and_every_refutation_is_genuine(verdicts) -> None:
    proved = [c.id for c, _ in FALSE if verdicts[c.id].verdict is Verdict.PROVED]
    proved += [c.id for c in UNDEFINED if verdicts[c.id].verdict is Verdict.PROVED]
    assert not proved, f"false or undefined claims PROVED: {proved}"
    for c, _ in FALSE:
        r = verdicts[c.id]
        if r.verdict is Verdict.REFUTED and r.counterexample.point:
            pt = {
                s: Fraction(str(sp.Rational(r.counterexample.point[s.name])))
                for s in c.free_symbols()
                if s.name in r.counterexample.point
            }
            assert _inside(c, pt), f"{c.id}: counterexample {pt} is outside the region"
            assert _violates(c, pt), f"{c.id}: mpmath does not confirm {pt}"
    refuted = sum(verdicts[c.id].verdict is Verdict.REFUTED for c, _ in FALSE)
    unknown = sum(verdicts[c.id].verdict is Verdict.UNKNOWN for c, _ in FALSE)
    print(f"\nfalse claims: {refuted} REFUTED, {unknown} UNKNOWN of {len(FALSE)}")
    assert refuted >= len(FALSE) // 2  # the engine is useful, not just silent


def test_no_true_claim_is_refuted(verdicts) -> None:
    refuted = [c.id for c in TRUE if verdicts[c.id].verdict is Verdict.REFUTED]
    assert not refuted, f"true claims REFUTED: {refuted}"
    proved = sum(verdicts[c.id].verdict is Verdict.PROVED for c in TRUE)
    print(f"\ntrue claims: {proved} PROVED, {len(TRUE) - proved} UNKNOWN of {len(TRUE)}")
    assert proved >= len(TRUE) // 2


def test_suite_size() -> None:
    assert len(TRUE) >= 30 and len(FALSE) >= 30


def test_one_compiler_encloses_floats_at_their_binary_value() -> None:
    """The engine's one sympy → Arb compiler (engine/arb_compile.py) serves point
    enclosures and region boxes alike; a Float is the binary number it is (its str() keeps
    15 digits: enclosing 0.1 as "0.100000000000000" would be a different number), and
    rationals are rounded at the evaluation's precision, not at compile time."""
    from fractions import Fraction

    import flint
    import sympy as sp

    from shapeverify.engine.arb_compile import compile_arb
    from shapeverify.engine.arb_eval import enclose

    b = enclose(sp.Float(0.1), 60)
    exact = Fraction(0.1)  # the double's exact value
    assert b.contains(flint.arb(flint.fmpq(exact.numerator, exact.denominator)))
    assert not b.contains(flint.arb(flint.fmpq(1, 10)))
    third = compile_arb(sp.Rational(1, 3), [], 100)([])
    assert third.rad() < flint.arb(10) ** -90
    x = sp.Symbol("x")
    f = compile_arb(x**2 - sp.Rational(1, 3), [x], 60)
    assert f([flint.arb(0)]) < 0 and f([flint.arb(1)]) > 0
