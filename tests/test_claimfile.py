"""User claim files: the example verifies; every mistake names file, claim and field."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapeverify.claimfile import load_claims
from shapeverify.cli import app
from shapeverify.engine import Verdict, verify_all
from shapeverify.errors import ClaimError

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "claims.toml"


def test_example_claims() -> None:
    claims = load_claims(EXAMPLE)
    res = {r.claim.id: r.verdict for r in verify_all(claims, seed=1)}
    assert res["pythagoras"] is Verdict.PROVED
    assert res["phi-is-psi-squared"] is Verdict.PROVED
    assert res["vdot-4.3"] is Verdict.PROVED
    assert res["energy-5.3-no-interaction"] is Verdict.PROVED
    assert res["gamma-negative-near-centre"] is Verdict.REFUTED
    assert res["hessian-of-f-psd-off-boundary[1]"] is Verdict.REFUTED
    assert res["phi-below-one-inside-W"] is Verdict.PROVED  # certified branch-and-bound


BASE = 'format = 1\n[[claim]]\nid = "a"\nkind = "identity"\nexpr = "x - x"\n'


@pytest.mark.parametrize(
    "text,needle",
    [
        (BASE.replace('kind = "identity"', 'kind = "identty"'), "claim 0 (id 'a'), field kind"),
        (BASE + 'colour = "red"\n', "claim 0 (id 'a'), field colour: unknown field"),
        (BASE.replace('"x - x"', '"__import__(1)"'), "claim 0 (id 'a'): field 'expr'"),
        (BASE.replace('"x - x"', '"x + zz"'), "'zz'"),
        (
            'format = 1\n[[claim]]\nid = "s"\nkind = "sign"\nexpr = "x"\nrelation = ">>"\n',
            "field 'relation'",
        ),
        (BASE + '[[claim]]\nid = "a"\nkind = "identity"\nexpr = "0"\n', "the id is used twice"),
        (
            'format = 1\n[[claim]]\nid = "d"\nkind = "derivative"\ncontroller = "4.3"\nV = "phi"\n',
            "controller 4.3 needs a [boundary]",
        ),
        (
            'format = 1\n[[claim]]\nid = "h"\nkind = "hessian_psd"\nexpr = "x**2"\n',
            "field 'points'",
        ),
        ("format = 1\n", "claim"),
        ("[[claim]\n", "not valid TOML"),
    ],
)
def test_malformed_files_name_file_claim_field(tmp_path: Path, text: str, needle: str) -> None:
    f = tmp_path / "c.toml"
    f.write_text(text)
    with pytest.raises(ClaimError) as info:
        load_claims(f)
    assert str(f) in str(info.value)
    assert needle in str(info.value), str(info.value)


def test_cli_check_exit_codes(tmp_path: Path) -> None:
    runner = CliRunner()
    f = tmp_path / "ok.toml"
    f.write_text(BASE)
    res = runner.invoke(app, ["check", str(f), "-o", str(tmp_path / "rep")])
    assert res.exit_code == 0, res.output
    assert "PROVED" in res.output and (tmp_path / "rep" / "claims.html").exists()
    f.write_text(BASE.replace('"x - x"', '"x - 1"'))
    res = runner.invoke(app, ["check", str(f)])
    assert res.exit_code == 1 and "REFUTED" in res.output
    bad = tmp_path / "bad.toml"
    bad.write_text("format = 2\n")
    res = runner.invoke(app, ["check", str(bad)])
    assert res.exit_code == 2 and "error" in res.output


def test_cli_prove_subset(tmp_path: Path) -> None:
    runner = CliRunner()
    res = runner.invoke(app, ["prove", "--only", "4.2.3/", "-o", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert "REFUTED" in (tmp_path / "verification-only-4_2_3.md").read_text()
    assert "0 UNKNOWN" in res.output


def test_cli_check_json_is_the_only_stdout(tmp_path: Path) -> None:
    """``check --json``: stdout is one JSON document (no progress bar, no report lines —
    those go to stderr), with each claim's verdict and evidence; the exit code still says
    REFUTED."""
    import json
    import subprocess
    import sys

    f = tmp_path / "c.toml"
    f.write_text(BASE.replace('"x - x"', '"x - 1"'))
    run = subprocess.run(
        [sys.executable, "-m", "shapeverify", "check", str(f), "--json", "-o", str(tmp_path)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 1, run.stderr
    data = json.loads(run.stdout)
    assert [c["verdict"] for c in data["claims"]] == ["REFUTED"]
    assert data["claims"][0]["counterexample"]["point"]
    assert "wrote" in run.stderr
