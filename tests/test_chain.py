"""The engine as a chain of strategies (#19): one interface (accepts, run, recheck),
one module per strategy, composed in order; the re-check is the strategy's, and a
verdict never skips it."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import sympy as sp

from shapeverify.engine import Identity, Sign, Verdict, verify
from shapeverify.engine.certified import RegionSign
from shapeverify.engine.chain import CHAIN, Context, Strategy, run_chain, strategies_for
from shapeverify.engine.chain.rewrite import REWRITE
from shapeverify.engine.domain import Domain
from shapeverify.engine.verdict import Derivation, Result, Step

x = sp.Symbol("x", real=True)
CHAIN_DIR = Path(__file__).resolve().parents[1] / "shapeverify" / "engine" / "chain"


def _identity(expr: sp.Expr) -> Identity:
    return Identity(id="t/identity", title="t", provenance="test", expr=expr)


def test_each_family_meets_its_strategies_in_the_documented_order() -> None:
    assert strategies_for(_identity(sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)) == [
        "quick-search",
        "rewrite",
        "search",
    ]
    sign = Sign(id="t/sign", title="t", provenance="test", expr=x**2 + 1, rel=">0")
    assert strategies_for(sign) == ["quick-search", "sign", "search"]
    region = RegionSign(
        id="t/region",
        title="t",
        provenance="test",
        expr=x**2 + 1,
        rel=">0",
        variables=(x,),
        box=((-1, 1),),
        exact_first=True,
    )
    assert strategies_for(region) == ["sign", "decision-procedure", "certified-bnb", "search"]
    plain = RegionSign(
        id="t/region2", title="t", provenance="test", expr=x**2 + 1, rel=">0",
        variables=(x,), box=((-1, 1),),
    )  # fmt: skip
    assert strategies_for(plain) == ["certified-bnb"]


def test_every_strategy_has_the_interface_and_each_module_holds_its_own() -> None:
    for s in CHAIN:
        assert isinstance(s, Strategy) and s.name
        for m in ("accepts", "run", "recheck"):
            assert callable(getattr(s, m))
    # the chain's modules import no other strategy module except the shared base and
    # predicates (decision's point builder is shared with the branch-and-bound)
    allowed = {"base", "predicates", "decision"}
    for f in CHAIN_DIR.glob("*.py"):
        if f.name == "__init__.py":
            continue
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                assert node.module in allowed, f"{f.name} imports .{node.module}"


class _Forger(Strategy):
    """A strategy that claims PROVED with a derivation that is not a proof."""

    name = "forger"

    def accepts(self, claim: object) -> bool:
        return isinstance(claim, Identity)

    def run(self, ctx: Context) -> Result | None:
        d = Derivation("rewrite", [Step("expand", "0", "0" * 16)], "forged", replay={"ops": []})
        ok, msg = self.recheck(ctx.claim, d)
        if ok:
            return ctx.done(Verdict.PROVED, "forged", derivation=d, recheck=msg)
        ctx.note(self.name, "derivation failed re-check", 0.0, msg)
        return None


def test_an_inserted_strategy_is_tried_first_and_cannot_skip_the_recheck() -> None:
    """A new strategy is one object in the chain; its evidence still goes through the
    independent re-check, so a forged derivation of a false identity is not PROVED."""
    false = _identity(sp.sin(x) - x)
    res = run_chain(false, 60.0, 0, verify, chain=(_Forger(), REWRITE))
    assert res.verdict is Verdict.UNKNOWN
    assert [a.strategy for a in res.attempts] == ["forger", "rewrite"]
    assert res.attempts[0].outcome == "derivation failed re-check"
    true = _identity(sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)
    assert run_chain(true, 60.0, 0, verify, chain=(REWRITE,)).verdict is Verdict.PROVED


def test_the_default_chain_decides_as_before() -> None:
    assert verify(_identity(sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)).verdict is Verdict.PROVED
    res = verify(_identity(sp.sin(x) - x))
    assert res.verdict is Verdict.REFUTED and res.attempts[0].strategy == "quick-search"
    on = Sign(id="t/s", title="t", provenance="test", expr=x**2 - 1, rel=">0",
              domain=Domain({x: (-2, 2)}))  # fmt: skip
    assert verify(on).verdict is Verdict.REFUTED


def test_the_certificate_checker_shares_no_code_with_the_search() -> None:
    """#19: the independent checker imports the claim, the interval helpers and the
    compiler, never the branch-and-bound (or any search) that wrote the certificate."""
    f = CHAIN_DIR.parent / "certificate_check.py"
    mods = {
        n.module
        for n in ast.walk(ast.parse(f.read_text()))
        if isinstance(n, ast.ImportFrom) and n.module
    }
    assert mods <= {"__future__", "fractions", "typing", "arb_compile", "region"}, mods


def test_one_compiler_serves_real_and_complex_balls() -> None:
    """#19: the packing's curve-length integrand goes through the engine's one sympy → Arb
    compiler (over acb balls), not a second compiler: on a real point both forms enclose
    the same value; nodes that are not analytic (|·|, max, atan2) are refused over complex
    balls, where ``acb.integral`` needs an analytic integrand."""
    import flint
    import sympy as sp

    from shapeverify.engine import packing
    from shapeverify.engine.arb_compile import compile_acb, compile_arb
    from shapeverify.errors import ClaimError

    t = sp.Symbol("t", real=True)
    e = (3 + sp.cos(5 * t)) ** 2 + sp.sin(t) ** 3 / 7 - sp.Rational(1, 3)
    r = compile_arb(e, [t])([flint.arb(flint.fmpq(1, 3))])
    z = compile_acb(e, t)(flint.acb(flint.arb(flint.fmpq(1, 3))))
    assert z.imag == 0 and r.overlaps(z.real) and r.rad() < 1e-12 and z.real.rad() < 1e-12
    for bad in (sp.Abs(sp.sin(t)), sp.Max(t, 1), sp.atan2(1, t), sp.sqrt(t)):
        with pytest.raises(ClaimError, match="not analytic"):
            compile_acb(bad, t)
    assert not hasattr(packing, "_compile_acb")
