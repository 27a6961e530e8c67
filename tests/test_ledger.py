"""The seed's ledger: verdicts are stable, errata are found, refutations replay."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from shapeverify.engine import Verdict, verify_all
from shapeverify.engine.recheck import recheck_counterexample
from shapeverify.engine.runner import default_jobs
from shapeverify.engine.verdict import Counterexample
from shapeverify.proofs import ledger

ROOT = Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "reports" / "verification.json"
SEED = 20261212  # the default seed of `shapeverify prove`


@pytest.fixture(scope="module")
def results() -> list:
    return verify_all(ledger.all_claims(), seed=SEED, jobs=default_jobs())


def test_regenerated_verdicts_match_committed_report(results: list, tmp_path: Path) -> None:
    from shapeverify.reports.ledger import write_reports

    committed = json.loads(COMMITTED.read_text())
    assert committed["seed"] == SEED
    old = {c["id"]: c["verdict"] for c in committed["claims"]}
    new = {r.claim.id: r.verdict.value for r in results}
    assert set(old) == set(new), f"claims added/removed: {set(old) ^ set(new)}"
    changed = {k: (old[k], new[k]) for k in old if old[k] != new[k]}
    assert not changed, (
        f"verdicts changed (regenerate reports/ with `shapeverify prove`): {changed}"
    )
    paths = write_reports(results, tmp_path, title="t", seed=SEED, figures=False)
    data = json.loads(paths[0].read_text())
    assert data["summary"]["total"] == len(results)
    assert "<math" in paths[2].read_text()


def test_the_committed_report_is_what_prove_writes(results: list, tmp_path: Path) -> None:
    """#38: `prove` on a clean clone leaves `git status` clean when no verdict changed: the
    report holds no wall times (they go to verification.timings.json, not tracked), so the
    regenerated report equals the committed one (but for the tool versions of this
    machine), and so does every certificate file."""
    from shapeverify.reports.ledger import write_reports

    write_reports(results, tmp_path, title="shapeverify — the seed's claims ledger",
                  seed=SEED, figures=False)  # fmt: skip
    new = json.loads((tmp_path / "verification.json").read_text())
    old = json.loads(COMMITTED.read_text())
    for d in (new, old):
        d.pop("versions", None)
    assert new == old, "regenerate reports/ with `shapeverify prove`"
    for f in sorted((tmp_path / "certificates").glob("*.json")):
        committed = ROOT / "reports" / "certificates" / f.name
        assert committed.read_bytes() == f.read_bytes(), f.name
    assert "elapsed_seconds" not in old and "machine" not in old
    assert (tmp_path / "verification.timings.json").is_file()


def test_errata_of_the_seed(results: list) -> None:
    v = {r.claim.id: r.verdict for r in results}
    refuted = [
        "4.2.2/phi-analytic",
        "4.2.3/no-neighbour-full-speed",
        "4.2.4/Nbar-grows-near-k",
        "4.3.1/vorticity-perpendicular",
        "4.5/phi-hat-one-on-dW",
        "4.5/grad-phi-hat-perp-curl-psi-hat/kappa=2",
        "5.2.2/grad-form",
        "5.2.2/convex/5.4",
        "5.3.2/Edot/N=2",
        "5.3.2/Edot/N=3",
        "5.3.1/sum-u/N=2",
        "5.3.2/speed-bound",
        "5.3.3/hessian-f/00",
        "5.3.3/hessian-P-on-boundary/5.4",
        "5.3.3/hessian-P-near-boundary/5.5",
        "5.2.1/assumption-1/fig5_3",
        "4.5/hat-boundary/assumption-2",
    ]
    for cid in refuted:
        assert v[cid] is Verdict.REFUTED, cid
    for r in results:
        if r.claim.erratum_of:
            assert v[r.claim.erratum_of] is Verdict.REFUTED, r.claim.id
            assert r.verdict is Verdict.PROVED, r.claim.id
    proved = [
        "4.2.2/grad-phi-perp-curl-psi",
        "4.2.2/grad-phi-perp-curl-psi/star",
        "4.3.4/Vdot/N=2",
        "4.3.4/Vdot/N=3",
        "4.3.4/Vdot-nonpositive",
        "5.2.2/convex/5.5",
        "5.3.3/hessian-P-on-boundary/5.5",
        "5.3.2/Edot/general-N/edge",
        "2.1.2/reference-point-velocity",
        "4.2.1/assumption-1/fig4_10",
        "4.2.1/assumption-3/star4",
        "5.2.1/assumption-3/star5/delta",
        "5.3.3/normal-curvature-tube/star5",
    ]
    for cid in proved:
        assert v[cid] is Verdict.PROVED, cid
    # UNKNOWN only for statements whose composing argument has a recorded gap (every step
    # of those is PROVED), and for asymptotic statements with a campaign's figures
    from shapeverify.engine.composed import Composed
    from shapeverify.engine.statistical import Statistical
    from shapeverify.links.claims import MissionProperty

    unknown = [r for r in results if r.verdict is Verdict.UNKNOWN]
    composed = [r for r in unknown if isinstance(r.claim, Composed)]
    statistical = [r for r in unknown if isinstance(r.claim, Statistical)]
    missions = [r for r in unknown if isinstance(r.claim, MissionProperty)]
    assert len(composed) + len(statistical) + len(missions) == len(unknown), [
        r.claim.id for r in unknown
    ]
    # Algorithm 4's properties: UNKNOWN only when every seeded run held
    assert all("held in all" in r.summary for r in missions)
    assert len(missions) == 9
    assert all(r.claim.gaps for r in composed)
    assert {r.claim.id for r in composed} == {
        "4.3.4/statement/star5",
        "4.3.5/statement/fig4_10",
        "5.3.2/statement/N=3",
        "5.3.4/statement/superellipse/N=3",
        "5.3.5/statement/fig5_3",
        "5.3.6/statement/tree",
    }
    # a refuted step is named; otherwise every step is PROVED and the gaps are named
    assert all("steps PROVED" in r.summary or "REFUTED" in r.summary for r in composed)
    assert {r.claim.id for r in statistical} == {
        "4.3.5/statistical/converges/fig4_10-M=1",
        "4.3.5/statistical/no-deadlock/fig4_10-M=1",
    }
    assert all("Wilson 95 %" in r.summary and "statistical" in r.evidence for r in statistical)


def test_committed_counterexamples_replay_from_json() -> None:
    committed = json.loads(COMMITTED.read_text())
    claims = {c.id: c for c in ledger.all_claims()}
    n = 0
    for c in committed["claims"]:
        if c["verdict"] != "REFUTED":
            continue
        cx = c["counterexample"]
        extra = {
            k: v
            for k, v in cx.items()
            if k not in ("point", "functions", "value", "precision_digits", "explanation", "seed")
        }
        cex = Counterexample(
            point=cx["point"],
            functions=cx["functions"],
            value=cx["value"],
            precision_digits=cx["precision_digits"],
            explanation=cx["explanation"],
            seed=cx["seed"],
            extra=extra,
        )
        ok, msg = recheck_counterexample(claims[c["id"]], cex)
        assert ok, f"{c['id']}: {msg}"
        n += 1
    assert n >= 10


def test_the_shipped_id_list_is_the_ledgers(results: list) -> None:
    """`prove --list` and a `--only` that matches nothing read the ids from
    proofs/data/ledger_ids.json: it must be the ledger's, in order (regenerate it with
    `python -m shapeverify.proofs.ledger`)."""
    assert ledger.claim_ids() == [r.claim.id for r in results]


def test_only_that_matches_nothing_is_refused_at_once() -> None:
    import time

    from typer.testing import CliRunner

    from shapeverify.cli import app

    t0 = time.perf_counter()
    r = CliRunner().invoke(app, ["prove", "--only", "5.3.2/statemnt"])
    assert r.exit_code == 2 and "matches no claim id" in r.output
    assert time.perf_counter() - t0 < 10
    r = CliRunner().invoke(app, ["prove", "--list", "--only", "5.3.2"])
    assert r.exit_code == 0 and all("5.3.2" in ln for ln in r.output.split())
