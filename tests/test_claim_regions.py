"""A user's claims get the whole engine (#18, first part): regions as users think of them,
sign and Hessian claims on regions through exact sign → certified branch-and-bound →
search, certificates re-checked, counterexamples inside the region and replayable."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import flint
import pytest
import sympy as sp

from shapeverify.claimfile import load_claim_file
from shapeverify.engine import Verdict, verify_all
from shapeverify.engine.certified import RegionSign, check_certificate, compile_arb
from shapeverify.engine.recheck import recheck_counterexample
from shapeverify.errors import ClaimError

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "regions.toml"


@pytest.fixture(scope="module")
def results() -> dict:
    claims, _ = load_claim_file(EXAMPLE)
    return {r.claim.id: r for r in verify_all(claims, seed=1)}


def test_every_region_kind_and_claim_kind_is_decided(results: dict) -> None:
    expect = {
        "gamma-negative-on-disk-18": Verdict.PROVED,
        "gamma-negative-on-disk-25": Verdict.REFUTED,
        "phi-below-one-annulus": Verdict.PROVED,
        "beta0-positive-inside-S": Verdict.PROVED,
        "gamma-positive-outside-S": Verdict.PROVED,
        "halfplane-on-triangle": Verdict.PROVED,
        "convex-on-box": Verdict.PROVED,
        "saddle-on-box": Verdict.REFUTED,
    }
    assert {k: results[k].verdict for k in expect} == expect


def test_a_claim_true_only_on_its_region_is_proved_with_a_rechecked_certificate(results) -> None:
    r = results["gamma-negative-on-disk-18"]
    assert r.derivation.strategy == "certified-bnb"
    cert = r.derivation.replay["certificate"]
    ok, msg = check_certificate(r.claim, cert)
    assert ok, msg
    tampered = dict(cert, tree={**cert["tree"], "leaf": "sign", "enclosure": "[-1 +/- 0]"})
    tampered["tree"].pop("children", None)
    assert not check_certificate(r.claim, tampered)[0]


def test_the_same_claim_on_a_larger_region_is_refuted_inside_that_region(results) -> None:
    r = results["gamma-negative-on-disk-25"]
    c: RegionSign = r.claim
    pt = {k: Fraction(str(sp.Rational(v))) for k, v in r.counterexample.point.items()}
    x, y = pt["x"], pt["y"]
    assert x * x + y * y <= 25 * 25 and x * x + y * y >= Fraction(1, 4)  # in the disk, off 0
    assert recheck_counterexample(c, r.counterexample)[0]
    v = compile_arb(c.expr, list(c.variables))(
        [flint.arb(flint.fmpq(q.numerator, q.denominator)) for q in (x, y)]
    )
    assert v > 0  # γ < 0 is violated there


def test_every_refutation_replays(results: dict) -> None:
    for r in results.values():
        if r.verdict is Verdict.REFUTED:
            assert recheck_counterexample(r.claim, r.counterexample)[0], r.claim.id


@pytest.mark.parametrize(
    ("region", "needle"),
    [
        ("{ box = [0, 1, 0, 1], disk = [0, 0, 1] }", "one bounding shape"),
        ("{ box = [1, 0, 0, 1] }", "empty"),
        ("{ polygon = [[0, 0], [1, 1], [1, 0], [0, 1]] }", "convex"),
        ("{ annulus = [0, 0, 2, 1] }", "r_in < r_out"),
        ('{ inside = "S", outside = "S" }', "exclude each other"),
        ('{ inside = "S" }', "need a \\[boundary\\]"),
    ],
)
def test_bad_regions_are_clear_errors(tmp_path: Path, region: str, needle: str) -> None:
    f = tmp_path / "c.toml"
    f.write_text(
        f'format = 1\n[[claim]]\nid = "a"\nkind = "sign"\nexpr = "x"\nrelation = ">0"\n'
        f"region = {region}\n"
    )
    with pytest.raises(ClaimError, match=needle):
        load_claim_file(f)


def test_exact_parameters_stay_exact(tmp_path: Path) -> None:
    """An ellipse rotated by "pi/6" keeps π/6 (sin(π/6) = 1/2 exactly)."""
    f = tmp_path / "e.toml"
    f.write_text(
        'format = 1\n[boundary]\ntype = "ellipse"\na = 3\nb = 2\nangle = "pi/6"\n'
        '[workspace]\nR0 = 10\n[[claim]]\nid = "on-axis"\nkind = "identity"\n'
        'lhs = "gamma"\nrhs = "((sqrt(3)*x/2 + y/2)/3)**2 + ((-x/2 + sqrt(3)*y/2)/2)**2 - 1"\n'
    )
    claims, model = load_claim_file(f)
    assert not model.gamma.atoms(sp.Float)
    assert verify_all(claims, seed=1)[0].verdict is Verdict.PROVED


GRADIENT_CLAIMS = """
format = 1
[boundary]
type = "circle"
radius = 10
[workspace]
R0 = 30

[[claim]]
id = "gamma-increasing-in-r"
kind = "monotone"
expr = "gamma"
along = "r"
region = {{ annulus = [0, 0, 1, 29] }}

[[claim]]
id = "lipschitz-5"
kind = "lipschitz"
expr = "x**2 + y"
L = 5
region = {{ box = [-1, 1, -1, 1] }}

[[claim]]
id = "lipschitz-2"
kind = "lipschitz"
expr = "x**2 + y"
L = 2
region = {{ box = [-1, 1, -1, 1] }}

[[claim]]
id = "no-crit"
kind = "no_critical_points"
expr = "x**3 + x + y"
region = {{ box = [-2, 2, -2, 2] }}

[[claim]]
id = "x2-decreasing"
kind = "monotone"
expr = "x**2"
along = "x"
direction = "decreasing"
region = {{ box = [-1, 1, -1, 1] }}
{extra}
"""


def test_gradient_claim_kinds_prove_and_refute(tmp_path):
    """monotone / lipschitz / no_critical_points reduce exactly to region sign claims: true
    ones are PROVED, false ones REFUTED with a point (x² is not decreasing on [−1, 1]: the
    certified branch-and-bound finds x = 1/2 even though the budget could run out near
    x = 0, where −2x ≥ 0 is tight)."""
    from shapeverify.claimfile import load_claims
    from shapeverify.engine import verify

    f = tmp_path / "g.toml"
    f.write_text(GRADIENT_CLAIMS.format(extra=""))
    got = {c.id: verify(c, seed=0) for c in load_claims(f)}
    assert {k: r.verdict.name for k, r in got.items()} == {
        "gamma-increasing-in-r": "PROVED",
        "lipschitz-5": "PROVED",
        "lipschitz-2": "REFUTED",
        "no-crit": "PROVED",
        "x2-decreasing": "REFUTED",
    }
    pt = got["x2-decreasing"].counterexample.point
    assert set(pt) == {"x", "y"} and Fraction(pt["x"]) > 0


def test_gradient_claims_need_their_fields(tmp_path):
    from shapeverify.claimfile import load_claims
    from shapeverify.errors import ClaimError

    f = tmp_path / "g.toml"
    bad = '[[claim]]\nid = "m"\nkind = "monotone"\nexpr = "x"\nregion = { box = [0, 1, 0, 1] }\n'
    f.write_text(GRADIENT_CLAIMS.format(extra=bad))
    with pytest.raises(ClaimError, match="'along'"):
        load_claims(f)
    bad = '[[claim]]\nid = "l"\nkind = "lipschitz"\nexpr = "x"\nregion = { box = [0, 1, 0, 1] }\n'
    f.write_text(GRADIENT_CLAIMS.format(extra=bad))
    with pytest.raises(ClaimError, match="'L'"):
        load_claims(f)
    bad = '[[claim]]\nid = "n"\nkind = "no_critical_points"\nexpr = "x"\n'
    f.write_text(GRADIENT_CLAIMS.format(extra=bad))
    with pytest.raises(ClaimError, match="needs a region"):
        load_claims(f)


def test_an_empty_region_is_an_error_not_a_vacuous_proof(tmp_path: Path) -> None:
    p = tmp_path / "c.toml"
    p.write_text(
        'format = 1\n[boundary]\ntype = "circle"\nradius = 5\n[workspace]\nR0 = 20\n'
        '[[claim]]\nid = "vacuous"\nkind = "sign"\nexpr = "x"\nrelation = ">0"\n'
        'region = { disk = [0, 0, 1], outside = "S" }\n'
    )
    with pytest.raises(ClaimError, match="has no point"):
        load_claim_file(p)
    # the same bounding disk inside S is a region, and the claim is decided on it
    p.write_text(p.read_text().replace('outside = "S"', 'inside = "S"'))
    claims, _ = load_claim_file(p)
    assert verify_all(claims)[0].verdict is Verdict.REFUTED
