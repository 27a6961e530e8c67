"""The proof engine is sound on claims built to be false and complete on easy true ones."""

from __future__ import annotations

import copy
from itertools import combinations

import pytest
import sympy as sp

from shapeverify.engine import (
    PSD,
    Domain,
    FunctionSpec,
    Identity,
    Limit,
    Sign,
    Verdict,
    ZeroSet,
    along_flow,
    verify,
    verify_all,
)
from shapeverify.engine.recheck import recheck_counterexample, recheck_derivation
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import ShapeModel, curl_z, grad, phi_of, psi_of
from shapeverify.proofs.common import SPEC_S, S, generic_phi_psi, grad_i, robot

x, y = sp.symbols("x y", real=True)
xp = sp.Symbol("x", positive=True)
w = sp.Symbol("w", real=True)
g = sp.Symbol("gamma", real=True)
b = sp.Symbol("beta_0", positive=True)
BOX = Domain({x: (-4, 4), y: (-4, 4)})


def _I(id: str, e: sp.Expr, **kw: object) -> Identity:
    return Identity(id=id, title=id, provenance="test", expr=e, domain=kw.pop("domain", BOX), **kw)  # type: ignore[arg-type]


def _S(id: str, e: sp.Expr, rel: str, **kw: object) -> Sign:
    return Sign(
        id=id, title=id, provenance="test", expr=e, rel=rel, domain=kw.pop("domain", BOX), **kw
    )  # type: ignore[arg-type]


def _pair(fn: sp.FunctionClass) -> tuple[sp.Expr, tuple]:
    (x1, y1), (x2, y2) = robot(1), robot(2)
    return fn(sp.sqrt((x1 - x2) ** 2 + (y1 - y2) ** 2)), (x1, y1, x2, y2)


def _vdot_claim(with_f: bool) -> Identity:
    f, gg = sp.Function("f"), sp.Function("g")
    V, states, rates, claimed = sp.Integer(0), [], [], sp.Integer(0)
    for i in (1, 2):
        phi, psi = generic_phi_psi(i)
        gp, cp = grad_i(phi, i), curl_z(psi, robot(i))
        Ni, Ti = sp.symbols(f"N_{i} T_{i}", real=True)
        V += phi
        states += list(robot(i))
        rates += list(-gp * f(Ni) - cp * gg(Ti))
        claimed += -(gp.T * gp)[0, 0] * (f(Ni) if with_f else 1)
    from shapeverify.proofs.common import workspace_domain

    c = along_flow(
        "vdot",
        V,
        states,
        rates,
        claimed,
        "==",
        title="vdot",
        provenance="test",
        functions=(SPEC_S, FunctionSpec(f, 1, "unit"), FunctionSpec(gg, 1, "unit")),
        domain=workspace_domain(2, 40),
    )
    assert isinstance(c, Identity)
    return c


def false_claims() -> list:
    gfun = sp.Function("g")
    gr, (x1, y1, x2, y2) = _pair(gfun)
    specg = (FunctionSpec(gfun, 1, "arbitrary"),)
    pdom = Domain(
        {x1: (-3, 3), y1: (-3, 3), x2: (-3, 3), y2: (-3, 3)},
        constraints=((x1 - x2) ** 2 + (y1 - y2) ** 2 - sp.Rational(1, 10),),
    )
    m = ShapeModel(bd.star(), bd.Workspace.of(50))
    wdom = Domain({x: (-45, 45), y: (-45, 45)}, constraints=(2500 - x**2 - y**2,))
    return [
        _I("missing-term", sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1 - x / 10**6),
        _I("missing-cross-term", (x + y) ** 2 - (x**2 + y**2)),
        _I("missing-factor-2", (x + y) ** 2 - (x**2 + x * y + y**2)),
        _I("off-by-one-exponent", sp.diff(x**3, x) - 3 * x**3),
        _I("phi-is-psi", phi_of(g, b) - psi_of(g, b), domain=Domain({g: (-3, 3)})),
        _I(
            "wrong-sign-antisymmetry",
            sp.diff(gr, x1) - sp.diff(gr, x2),
            functions=specg,
            domain=pdom,
        ),
        _I("swapped-indices", sp.diff(gr, x1) - sp.diff(gr, y1), functions=specg, domain=pdom),
        _I("grad-instead-of-curl", (grad(m.phi).T * grad(m.psi))[0, 0], domain=wdom),
        _vdot_claim(with_f=False),
        _S("sigma-minus-at-0", 1 / (1 + sp.exp(-2 * (0 - 2))) - sp.Rational(1, 2), ">=0"),
        _S("square-strict-single-point", (x - 1) ** 2, ">0"),
        _S("norm-at-least-one", x**2 + y**2 - 1, ">=0"),
        _S("exp-above-line", sp.exp(x) - x - 2, ">=0"),
        _S(
            "tiny-dip",
            (x - 3) ** 2
            + sp.Rational(1, 10**4)
            - sp.Rational(2, 10**4) * sp.exp(-100 * (y - 2) ** 2),
            ">=0",
        ),
        _S(
            "sin-below-line",
            xp * sp.Rational(999, 1000) - sp.sin(xp),
            ">=0",
            domain=Domain({xp: (0.001, 10)}),
        ),
        _S("phi-below-half", sp.Rational(1, 2) - m.phi, ">=0", domain=wdom),
        _S("cubic-nonneg", x**3, ">=0"),
        _S("wrong-direction", sp.log(1 + x**2), "<=0"),
        PSD(
            id="indefinite-constant",
            title="",
            provenance="test",
            matrix=sp.Matrix([[1, 2], [2, 1]]),
        ),
        PSD(
            id="inverse-power-convex",
            title="",
            provenance="test",
            matrix=sp.hessian(1 / (x**2 + y**2) ** 2, (x, y)),
            domain=Domain({x: (-3, 3), y: (-3, 3)}, constraints=(x**2 + y**2 - 0.01,)),
        ),
        Limit(
            id="wrong-limit",
            title="",
            provenance="test",
            expr=w / (w + 1),
            var=w,
            point=sp.oo,
            value=2,
        ),
        Limit(
            id="swapped-limit",
            title="",
            provenance="test",
            expr=1 / (1 + sp.exp(w + 1)),
            var=w,
            point=sp.oo,
            value=1,
        ),
        ZeroSet(
            id="extra-zero", title="", provenance="test", expr=g**2 * (g + 1) / (g**2 + b), factor=g
        ),
    ]


def true_claims() -> list:
    gfun = sp.Function("g")
    gr, (x1, y1, x2, y2) = _pair(gfun)
    pdom = Domain(
        {x1: (-3, 3), y1: (-3, 3), x2: (-3, 3), y2: (-3, 3)},
        constraints=((x1 - x2) ** 2 + (y1 - y2) ** 2 - sp.Rational(1, 10),),
    )
    m = ShapeModel(bd.star(), bd.Workspace.of(50))
    wdom = Domain({x: (-45, 45), y: (-45, 45)}, constraints=(2500 - x**2 - y**2,))
    t = sp.Symbol("t", positive=True)
    return [
        _I("pythagoras", sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1),
        _I("binomial", (x + y) ** 2 - (x**2 + 2 * x * y + y**2)),
        _I("power-rule", sp.diff(x**3, x) - 3 * x**2),
        _I("phi-psi-squared", phi_of(g, b) - psi_of(g, b) ** 2, domain=Domain({g: (-3, 3)})),
        _I(
            "antisymmetry",
            sp.diff(gr, x1) + sp.diff(gr, x2),
            functions=(FunctionSpec(gfun, 1, "arbitrary"),),
            domain=pdom,
        ),
        _I("orthogonal-star", (m.grad_phi().T * m.curl_psi())[0, 0], domain=wdom),
        _I(
            "orthogonal-generic",
            (
                grad(phi_of(S(x, y), 2500 - x**2 - y**2)).T
                * curl_z(psi_of(S(x, y), 2500 - x**2 - y**2))
            )[0, 0],
            functions=(SPEC_S,),
            domain=wdom,
        ),
        _I("double-angle", sp.sin(2 * x) - 2 * sp.sin(x) * sp.cos(x)),
        _I(
            "log-product",
            sp.expand_log(sp.log(t * b), force=True) - sp.log(t) - sp.log(b),
            domain=Domain({t: (0.1, 5), b: (0.1, 5)}),
        ),
        _vdot_claim(with_f=True),
        _S("sum-of-squares", x**2 + y**2, ">=0"),
        _S("exp-positive", sp.exp(x) + sp.exp(-y), ">0"),
        _S("sigmoid-below-one", 1 / (1 + sp.exp(x)) - 1, "<0"),
        _S("phi-nonneg", phi_of(g, b), ">=0", domain=Domain({g: (-3, 3)})),
        _S("shifted-square", (x - 1) ** 2, ">=0"),
        _S("ratio-positive", (x**2 + 1) / (y**2 + 2), ">0"),
        PSD(id="psd-constant", title="", provenance="test", matrix=sp.Matrix([[2, 1], [1, 2]])),
        PSD(id="psd-singular", title="", provenance="test", matrix=sp.Matrix([[1, 1], [1, 1]])),
        PSD(
            id="psd-certificate",
            title="",
            provenance="test",
            matrix=sp.Matrix([[x**2, x * y], [x * y, y**2]]),
            certificate=[(sp.Integer(1), sp.Matrix([x, y]))],
        ),
        Limit(
            id="limit-ratio",
            title="",
            provenance="test",
            expr=w / (w + 1),
            var=w,
            point=sp.oo,
            value=1,
        ),
        Limit(
            id="limit-sigmoid",
            title="",
            provenance="test",
            expr=1 / (1 + sp.exp(-w)),
            var=w,
            point=-sp.oo,
            value=0,
            direction="+",
        ),
        ZeroSet(id="zero-set-phi", title="", provenance="test", expr=phi_of(g, b), factor=g),
    ]


@pytest.fixture(scope="module")
def false_results() -> list:
    return verify_all(false_claims(), seed=11, jobs=2)


@pytest.fixture(scope="module")
def true_results() -> list:
    return verify_all(true_claims(), seed=11, jobs=2)


def test_at_least_twenty_each() -> None:
    assert len(false_claims()) >= 20
    assert len(true_claims()) >= 20


def test_false_claims_are_never_proved(false_results: list) -> None:
    for r in false_results:
        assert r.verdict is not Verdict.PROVED, f"{r.claim.id} was PROVED: {r.summary}"
    refuted = {r.claim.id for r in false_results if r.verdict is Verdict.REFUTED}
    # the search must actually find most of them (not just shrug UNKNOWN)
    must = {
        "missing-term",
        "missing-cross-term",
        "missing-factor-2",
        "off-by-one-exponent",
        "phi-is-psi",
        "wrong-sign-antisymmetry",
        "swapped-indices",
        "vdot",
        "grad-instead-of-curl",
        "sigma-minus-at-0",
        "norm-at-least-one",
        "exp-above-line",
        "sin-below-line",
        "phi-below-half",
        "cubic-nonneg",
        "wrong-direction",
        "indefinite-constant",
        "inverse-power-convex",
        "wrong-limit",
        "swapped-limit",
        "square-strict-single-point",
    }
    assert must <= refuted, f"not refuted: {sorted(must - refuted)}"


def test_true_claims_are_proved(true_results: list) -> None:
    not_proved = [(r.claim.id, r.summary) for r in true_results if r.verdict is not Verdict.PROVED]
    assert not not_proved, not_proved


def test_refutations_replay_from_recorded_text(false_results: list) -> None:
    for r in false_results:
        if r.verdict is Verdict.REFUTED:
            ok, msg = recheck_counterexample(r.claim, r.counterexample)
            assert ok, f"{r.claim.id}: {msg}"


def test_tampered_derivation_is_rejected(true_results: list) -> None:
    r = next(r for r in true_results if r.derivation and r.derivation.strategy == "rewrite")
    bad = copy.deepcopy(r.derivation)
    bad.steps[-1].fingerprint = "0" * 16
    ok, _ = recheck_derivation(r.claim, bad)
    assert not ok
    assert recheck_derivation(r.claim, r.derivation)[0]


def test_tampered_counterexample_is_rejected(false_results: list) -> None:
    r = next(r for r in false_results if r.claim.id == "norm-at-least-one")
    bad = copy.deepcopy(r.counterexample)
    bad.point = {"x": "3", "y": "3"}  # here x² + y² − 1 = 17 ≥ 0: no violation
    ok, _ = recheck_counterexample(r.claim, bad)
    assert not ok


def test_the_wall_clock_guard_gives_unknown_and_the_run_completes() -> None:
    """The only time limit is the outer guard: hitting it is UNKNOWN, named as such (a
    guard of 0.05 s is hit on any machine, so this test does not depend on load)."""
    big = _vdot_claim(with_f=True)
    easy = _I("easy", sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)
    res = verify_all([big, easy], budget=0.05, seed=1)
    assert res[0].verdict is Verdict.UNKNOWN
    assert "timeout" in res[0].summary
    assert any(a.outcome == "timeout" and "wall-clock guard" in a.detail for a in res[0].attempts)
    assert len(res) == 2  # the run went on


def test_numerical_agreement_alone_never_proves() -> None:
    # true on every float sample, but not provable by the strategies: stays UNKNOWN
    c = _S("hard-but-true", x**4 - 2 * x**2 * y + y**2 + sp.Rational(1, 10**9), ">0")
    r = verify(c, seed=2)
    assert r.verdict in (Verdict.UNKNOWN, Verdict.PROVED)
    if r.verdict is Verdict.PROVED:
        assert r.derivation is not None and recheck_derivation(r.claim, r.derivation)[0]


def test_same_seed_same_counterexample() -> None:
    c = _S("norm-at-least-one", x**2 + y**2 - 1, ">=0")
    a, b2 = verify(c, seed=5), verify(c, seed=5)
    assert a.counterexample is not None and b2.counterexample is not None
    assert a.counterexample.point == b2.counterexample.point


def test_undeclared_function_is_a_clear_error() -> None:
    from shapeverify.errors import ClaimError

    h = sp.Function("h")
    with pytest.raises(ClaimError, match="not declared"):
        verify(_I("undeclared", h(x) + x))
    _ = combinations


def test_an_engine_error_is_that_claims_unknown(monkeypatch) -> None:
    """#38: one claim that crashes the engine gets UNKNOWN naming the error; the others
    still get their verdicts (serially and in a pool)."""
    import sympy as sp

    from shapeverify.engine import Identity, runner, verify_all

    x = sp.Symbol("x", real=True)
    ok = Identity.equal("ok", sp.sin(x) ** 2 + sp.cos(x) ** 2, sp.Integer(1), title="t",
                        provenance="test")  # fmt: skip
    bad = Identity.equal("boom", x, x, title="t", provenance="test")
    real = runner.verify

    def crashing(claim, budget=None, seed=0):
        if claim.id == "boom":
            raise NameError("name 'DiracDelta' is not defined")
        return real(claim, budget, seed)

    monkeypatch.setattr(runner, "verify", crashing)
    for jobs in (1, 2):
        out = {r.claim.id: r for r in verify_all([ok, bad], jobs=jobs)}
        assert out["ok"].verdict.value == "PROVED"
        assert out["boom"].verdict.value == "UNKNOWN"
        assert "NameError" in out["boom"].summary and "DiracDelta" in out["boom"].summary
