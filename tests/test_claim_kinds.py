"""Every claim kind of a claim file (#18): examples/kinds.toml on a rotated ellipse with an
exact angle, critical-point and limit claims, each REFUTED counterexample replayed."""

from __future__ import annotations

from pathlib import Path

import pytest
import sympy as sp

from shapeverify.claimfile import load_claim_file
from shapeverify.engine import Verdict, verify_all
from shapeverify.engine.critical import CriticalSet, krawczyk
from shapeverify.engine.recheck import recheck_counterexample
from shapeverify.errors import ClaimError

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "kinds.toml"


@pytest.fixture(scope="module")
def results() -> dict:
    claims, _ = load_claim_file(EXAMPLE)
    return {r.claim.id: r for r in verify_all(claims, seed=1)}


def test_every_kind_decided_as_expected(results: dict) -> None:
    false = {k for k in results if k.endswith("-false")}
    assert false == {"gamma-negative-inside-disk-false", "f-critical-on-boundary-false"}
    got = {k: r.verdict for k, r in results.items()}
    assert got == {k: Verdict.REFUTED if k in false else Verdict.PROVED for k in results}
    kinds = {r.claim.kind for r in results.values()}
    assert {"identity", "region-sign", "critical-set", "limit", "psd"} <= kinds


def test_every_refutation_replays(results: dict) -> None:
    for r in results.values():
        if r.verdict is Verdict.REFUTED:
            ok, msg = recheck_counterexample(r.claim, r.counterexample)
            assert ok, (r.claim.id, msg)


def test_exact_angle_keeps_the_identity_exact(results: dict) -> None:
    r = results["gamma-rotated-form"]
    assert r.verdict is Verdict.PROVED and r.derivation.strategy.startswith("rewrite")


def test_tight_lipschitz_bound_needs_the_decision_procedure(results: dict) -> None:
    # ‖∇γ‖ reaches 6 on ∂W: interval boxes cannot close there, z3 proves it
    r = results["gamma-lipschitz-in-W"]
    assert r.verdict is Verdict.PROVED
    assert r.derivation.strategy == "decision-procedure"
    assert "not independently re-checked" in r.evidence


def test_critical_points_proof_and_certified_counterexample(results: dict) -> None:
    ok = results["f-critical-on-boundary"]
    assert ok.derivation.strategy == "critical-factor"
    assert "certified" in ok.evidence or "decision" in ok.evidence
    bad = results["f-critical-on-boundary-false"]
    cx = bad.counterexample
    assert "Krawczyk" in bad.evidence
    # the recorded box holds the centre, the maximum of f = γ² inside S
    assert all(abs(float(sp.Rational(v))) < 1e-6 for v in cx.point.values())
    # a box around a point that is no critical point fails the test
    claim = bad.claim
    assert isinstance(claim, CriticalSet)
    from fractions import Fraction

    assert not krawczyk(claim, (Fraction(1, 2), Fraction(1, 3)), Fraction(1, 10**9))[0]


def _file(tmp_path: Path, body: str) -> Path:
    p = tmp_path / "c.toml"
    p.write_text("format = 1\n" + body)
    return p


def test_limit_with_parameters_proved_and_refuted(tmp_path: Path) -> None:
    p = _file(
        tmp_path,
        """
[[claim]]
id = "ok"
kind = "limit"
parameters = ["a", "b"]
expr = "a*x**2/(b + x**2)"
var = "x"
at = "oo"
value = "a"

[[claim]]
id = "bad"
kind = "limit"
parameters = ["a"]
expr = "a*x/(1 + x)"
var = "x"
at = "oo"
value = "1"

[[claim]]
id = "one-sided"
kind = "limit"
expr = "x*log(x)"
var = "x"
at = "0"
side = "+"
value = "0"
""",
    )
    claims, _ = load_claim_file(p)
    res = {r.claim.id: r for r in verify_all(claims, seed=0)}
    assert res["ok"].verdict is Verdict.PROVED
    assert res["one-sided"].verdict is Verdict.PROVED
    bad = res["bad"]
    assert bad.verdict is Verdict.REFUTED
    assert recheck_counterexample(bad.claim, bad.counterexample)[0]


@pytest.mark.parametrize(
    ("body", "says"),
    [
        ('kind = "limit"\nexpr = "x"\nvar = "z"\nat = "0"\nvalue = "0"', "field 'var'"),
        ('kind = "limit"\nparameters = ["x"]\nexpr = "x"\nvar = "x"\nat = "0"\nvalue = "0"',
         "field 'parameters'"),
        ('kind = "limit"\nparameters = ["__import__"]\nexpr = "1"\nvar = "x"\nat = "0"\n'
         'value = "1"', "field 'parameters'"),
        ('kind = "critical_points"\nexpr = "x**2"\non = "x"', "needs a region"),
    ],
)  # fmt: skip
def test_bad_kind_fields_are_clear_errors(tmp_path: Path, body: str, says: str) -> None:
    with pytest.raises(ClaimError, match=says):
        load_claim_file(_file(tmp_path, f'[[claim]]\nid = "c"\n{body}\n'))


def test_claims_benchmark_files_parse_and_hold_forty_true_claims() -> None:
    # the claims benchmark (benchmarks/bench_claims.py) reads these; each must load, and
    # the issue asks for at least 40 claims over the four boundary types
    folder = EXAMPLE.parents[1] / "benchmarks" / "claims"
    n = 0
    for f in sorted(folder.glob("*.toml")):
        claims, model = load_claim_file(f)
        assert model is not None
        n += len(claims)
    assert {f.stem for f in folder.glob("*.toml")} == {"circle", "ellipse", "star", "superellipse"}
    assert n >= 40


def test_superellipse_phi_has_saddles_near_the_centre(tmp_path: Path) -> None:
    # why the benchmark's superellipse φ claim excludes the disk of radius 2: with it, the
    # claim is REFUTED by a certified critical point at |x| ≈ 1.22 on an axis
    folder = EXAMPLE.parents[1] / "benchmarks" / "claims"
    text = (folder / "superellipse.toml").read_text()
    text = text.replace("minus_disk = [[0, 0, 2]]", "minus_disk = [[0, 0, 0.5]]")
    (tmp_path / "s.toml").write_text(text)
    claims, _ = load_claim_file(tmp_path / "s.toml")
    (c,) = [c for c in claims if c.id == "superellipse/phi-critical-on-boundary"]
    r = verify_all([c], seed=0)[0]
    assert r.verdict is Verdict.REFUTED
    x, y = (abs(float(sp.Rational(r.counterexample.point[k]))) for k in ("x", "y"))
    # on an axis |x| ≈ 1.2268, on a diagonal x = y ≈ 1.228 (3x⁴ − 1600x² + 2401 = 0 and
    # 6t⁴ − 1600t² + 2401 = 0)
    assert 1.22 < max(x, y) < 1.235


def test_derivative_along_eq_4_8_with_an_immobile_robot(tmp_path: Path) -> None:
    # V̇ along Eq. (4.8) (the vorticity around an immobile robot from the model's β_k):
    # the exact form is PROVED, "V̇ ≤ 0" is REFUTED with both robots inside W
    p = _file(
        tmp_path,
        """
[boundary]
type = "circle"
radius = 5
[workspace]
R0 = 20

[[claim]]
id = "exact"
kind = "derivative"
controller = "4.8"
robots = 1
immobile = 1
V = "phi"
relation = "=="
claimed = "-(phi_x**2 + phi_y**2)*fN + phi_x*vort_x + phi_y*vort_y"

[[claim]]
id = "nonincreasing"
kind = "derivative"
controller = "4.8"
robots = 1
immobile = 1
V = "phi"
relation = "<=0"
""",
    )
    claims, _ = load_claim_file(p)
    res = {r.claim.id: r for r in verify_all(claims, seed=0)}
    assert res["exact"].verdict is Verdict.PROVED
    bad = res["nonincreasing"]
    assert bad.verdict is Verdict.REFUTED
    pt = {k: float(sp.Rational(v)) for k, v in bad.counterexample.point.items()}
    assert pt["a_1"] ** 2 + pt["b_1"] ** 2 < 19**2 and pt["x_1"] ** 2 + pt["y_1"] ** 2 < 19**2
    assert recheck_counterexample(bad.claim, bad.counterexample)[0]


def test_derivative_along_the_hybrid_controller_ii(tmp_path: Path) -> None:
    # Fig. 4.13's controller II (Eq. (4.3) with φ̂, ψ̂ about a failed robot at a free
    # position): the original φ is not a Lyapunov function for it — REFUTED, replayed
    p = _file(
        tmp_path,
        """
[boundary]
type = "circle"
radius = 5
[workspace]
R0 = 20

[[claim]]
id = "phi-along-II"
kind = "derivative"
controller = "hybrid"
robots = 1
V = "phi"
relation = "<=0"
""",
    )
    claims, _ = load_claim_file(p)
    (r,) = verify_all(claims, seed=0)
    assert r.verdict is Verdict.REFUTED
    assert {"x_f", "y_f", "x_1", "y_1"} <= set(r.counterexample.point)
    assert recheck_counterexample(r.claim, r.counterexample)[0]
