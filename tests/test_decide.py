"""The decision procedure (z3 nlsat) in the region-sign chain (issue #18)."""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Verdict, verify
from shapeverify.engine.certified import RegionSign
from shapeverify.engine.decide import decide
from shapeverify.engine.recheck import recheck_counterexample

X, Y = sp.symbols("x y", real=True)
BOX = ((-2, 2), (-2, 2))
#: Motzkin's polynomial: nonnegative, not a sum of squares, zero at |x| = |y| = 1 (where an
#: interval branch-and-bound cannot close the boxes)
MOTZKIN = X**4 * Y**2 + X**2 * Y**4 - 3 * X**2 * Y**2 + 1


def _claim(e: sp.Expr, rel: str = ">=0", cons: tuple[sp.Expr, ...] = ()) -> RegionSign:
    return RegionSign(
        id="t",
        title="t",
        provenance="test",
        expr=e,
        rel=rel,
        variables=(X, Y),
        box=BOX,
        constraints=cons,
        exact_first=True,
        max_boxes=5_000,
    )


def test_motzkin_proved_by_the_decision_procedure_with_its_evidence_named() -> None:
    r = verify(_claim(MOTZKIN))
    assert r.verdict is Verdict.PROVED
    assert r.derivation is not None and r.derivation.strategy == "decision-procedure"
    assert "not independently re-checked" in r.evidence
    # the interval certificate was tried first and could not close the boxes at the zeros
    assert [a.strategy for a in r.attempts][-1] == "certified-bnb"


def test_false_variant_refuted_by_an_exact_point_that_replays() -> None:
    c = _claim(MOTZKIN - sp.Rational(1, 100))
    r = verify(c)
    assert r.verdict is Verdict.REFUTED
    assert r.counterexample is not None
    pt = {k: sp.Rational(v) for k, v in r.counterexample.point.items()}
    assert (MOTZKIN - sp.Rational(1, 100)).subs({X: pt["x"], Y: pt["y"]}) < 0
    ok, _ = recheck_counterexample(c, r.counterexample)
    assert ok


def test_undefined_somewhere_is_never_proved() -> None:
    # 1/(x²+y²) > 0 wherever it is defined, but it is undefined at the origin
    d = decide(_claim(1 / (X**2 + Y**2), ">0"))
    assert d.status == "unknown" and "side condition" in d.detail
    assert verify(_claim(1 / (X**2 + Y**2), ">0")).verdict is not Verdict.PROVED
    # off the origin (minus a disk) the side condition holds and the claim is proved
    off = _claim(1 / (X**2 + Y**2), ">0", (X**2 + Y**2 - sp.Rational(1, 4),))
    assert decide(off).status == "proved"


def test_roots_and_absolute_values_with_side_conditions() -> None:
    d = decide(_claim(sp.sqrt(X**2 + Y**2) - sp.Abs(X)))
    assert d.status == "proved" and "1 side condition" in d.detail
    # sqrt(3)·x − y > 0 fails at the origin of the unit disk
    d = decide(_claim(sp.sqrt(3) * X - Y, ">0", (1 - X**2 - Y**2,)))
    assert d.status == "counterexample"


def test_transcendental_claims_are_not_for_it() -> None:
    assert decide(_claim(sp.sin(X) + 2)).status == "not-applicable"


def test_budget_counts_work_not_time() -> None:
    a, b = decide(_claim(MOTZKIN)), decide(_claim(MOTZKIN))
    assert a.rlimit_used == b.rlimit_used > 0
    # too small a resource budget: UNKNOWN, never a verdict
    assert decide(_claim(MOTZKIN), rlimit=50).status == "unknown"


def test_claim_file_rlimit_is_the_knob_the_cli_names(tmp_path) -> None:
    from typer.testing import CliRunner

    from shapeverify.cli import app

    body = (
        'format = 1\n[[claim]]\nid = "motzkin"\nkind = "sign"\n'
        'expr = "x**4*y**2 + x**2*y**4 - 3*x**2*y**2 + 1"\nrelation = ">=0"\n'
        "region = { box = [-2, 2, -2, 2] }\nmax_boxes = 2000\n"
    )
    p = tmp_path / "c.toml"
    p.write_text(body + "rlimit = 1000\n")
    r = CliRunner().invoke(app, ["check", str(p)])
    assert "UNKNOWN" in r.output and "rlimit" in r.output, r.output
    p.write_text(body)
    r = CliRunner().invoke(app, ["check", str(p)])
    assert "PROVED" in r.output and "decision-procedure" in r.output, r.output
