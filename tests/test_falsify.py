"""Falsification campaigns: seeded instances, property checks, shrinking, exact replay."""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapeverify.campaigns.falsify import (
    ProcessPoolRunner,
    Ranges,
    SerialRunner,
    _run_seed,
    explicit,
    instance,
    replay,
    run,
    shrink,
    trajectory_hash,
    write_counterexamples,
)
from shapeverify.cli import app
from shapeverify.scenario import resolve_scenario


def base(name: str) -> dict:
    return tomllib.loads(Path(resolve_scenario(name)).read_text())


def test_instances_are_seeded_and_randomised():
    b = base("fig4_10")
    rg = Ranges(n=(8, 20), failed=(1, 3), t_final=50)
    a, a2, c = instance(b, 3, rg), instance(b, 3, rg), instance(b, 4, rg)
    assert a == a2 and a != c
    for d in (a, c):
        assert 8 <= d["robots"]["count"] <= 20 and 1 <= len(d["failed"]) <= 3
        assert d["simulation"]["t_final"] == 50
        pos = [f["position"] for f in d["failed"]]
        assert all(math.dist(p, q) > 4 for i, p in enumerate(pos) for q in pos[i + 1 :])


@pytest.fixture(scope="module")
def contact_case():
    """fig4_10 as shipped meets a contact at t ≈ 143 (see the README)."""
    d = copy.deepcopy(base("fig4_10"))
    d["simulation"]["t_final"] = 150
    return d


def test_contact_is_found_shrunk_and_replayed_bit_for_bit(contact_case, tmp_path):
    _, viol = run(contact_case)
    props = {v["property"] for v in viol}
    assert "no_contact" in props
    v = next(v for v in viol if v["property"] == "no_contact")
    assert 140 < v["t"] < 146
    small, v2, runs = shrink(contact_case, "no_contact", budget=6)
    assert len(small["robots"]["positions"]) < 30 and runs <= 6
    assert small["simulation"]["t_final"] < 150
    res2, viol2 = run(small)
    assert any(x["property"] == "no_contact" for x in viol2)
    report = {
        "scenario": "fig4_10",
        "ranges": {},
        "counterexamples": [
            {
                "property": "no_contact",
                "kind": "counterexample",
                "seed": 0,
                "instance": explicit(contact_case),
                "shrunk": small,
                "violation": v2,
                "trajectory_sha256": trajectory_hash(res2),
            }
        ],
    }
    (path,) = write_counterexamples(report, tmp_path)
    r = replay(path)
    assert r["reproduced"] and r["bit_for_bit"]
    # a tampered file is caught
    body = json.loads(path.read_text())
    body["trajectory_sha256"] = "0" * 64
    path.write_text(json.dumps(body))
    assert replay(path)["bit_for_bit"] is False
    out = CliRunner().invoke(app, ["replay", str(path)])
    assert out.exit_code == 1 and "DIFFERS" in out.output


def test_serial_and_process_pool_agree():
    b = base("fig4_8")
    rg = Ranges(n=(4, 8), t_final=20)
    jobs = [(b, s, rg) for s in (1, 2)]
    ser = [
        {k: r[k] for k in ("seed", "n", "violations", "steps")}
        for r in SerialRunner().map(_run_seed, jobs)
    ]
    par = [
        {k: r[k] for k in ("seed", "n", "violations", "steps")}
        for r in ProcessPoolRunner(2).map(_run_seed, jobs)
    ]
    assert ser == par


def test_cli_falsify_reports_and_refuses_bad_ranges(tmp_path):
    r = CliRunner().invoke(
        app,
        ["falsify", "fig4_8", "--instances", "2", "--n-min", "4", "--n-max", "6",
         "--t-final", "10", "--workers", "1", "--no-shrink", "-o", str(tmp_path)],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    rep = json.loads((tmp_path / "falsify_fig4_8.json").read_text())
    assert rep["ran"] == 2 and set(rep["violations"]) >= {"no_contact", "converges"}
    # 10 s is too short to converge: reported as an observation, never as a counterexample
    assert all(
        c["kind"] == "observation" for c in rep["counterexamples"] if c["property"] == "converges"
    )
    bad = CliRunner().invoke(app, ["falsify", "fig4_8", "--n-min", "5", "--n-max", "3"])
    assert bad.exit_code == 2 and "n-min" in bad.output


def _die_once(args: tuple[str, int]) -> int:
    """Kills its worker process the first time it runs for an item (a marker file tells)."""
    import os

    folder, x = args
    marker = Path(folder) / f"seen{x}"
    if x == 1 and not marker.exists():
        marker.write_text("1")
        os._exit(1)
    return x * x


def test_dask_local_cluster_equals_in_process_and_survives_a_dead_worker(tmp_path):
    from shapeverify.campaigns.falsify import DaskRunner, campaign

    b = base("fig4_8")
    rg = Ranges(n=(4, 6), t_final=8)
    a = campaign(b, 3, 0, rg, SerialRunner(), do_shrink=False)
    d = campaign(b, 3, 0, rg, DaskRunner(None, 2), do_shrink=False)

    def strip(rep: dict) -> list[dict]:
        return [{k: r[k] for k in ("seed", "n", "violations", "steps")} for r in rep["rows"]]

    assert strip(a) == strip(d) and a["violations"] == d["violations"]
    # a worker that dies mid-task loses only that task, which is retried
    out = list(DaskRunner(None, 2).map(_die_once, [(str(tmp_path), x) for x in range(4)]))
    assert out == [0, 1, 4, 9] and (tmp_path / "seen1").exists()


def test_resume_skips_finished_instances(tmp_path):
    from shapeverify.campaigns.falsify import campaign

    b = base("fig4_8")
    rg = Ranges(n=(4, 6), t_final=8)
    rows = tmp_path / "rows.jsonl"
    first = campaign(b, 3, 0, rg, SerialRunner(), do_shrink=False, rows_file=rows)
    assert len(rows.read_text().splitlines()) == 3 and first["resumed"] == 0
    more = campaign(b, 5, 0, rg, SerialRunner(), do_shrink=False, rows_file=rows, resume=True)
    fresh = campaign(b, 5, 0, rg, SerialRunner(), do_shrink=False)
    assert more["resumed"] == 3 and len(rows.read_text().splitlines()) == 5
    keys = ("seed", "n", "violations", "steps")
    assert [{k: r[k] for k in keys} for r in more["rows"]] == [
        {k: r[k] for k in keys} for r in fresh["rows"]
    ]


def test_shrinking_on_a_pool_matches_the_serial_search_and_reports_progress(contact_case):
    """#21: the shrinking runs on the campaign's scheduler (a round's candidates together),
    takes the first failing candidate in order — the same instance and run count as the
    serial search — stays within its work budget and reports progress."""
    seen: list[tuple[int, int]] = []
    a = shrink(contact_case, "no_contact", budget=5, progress=lambda r, b: seen.append((r, b)))
    b = shrink(contact_case, "no_contact", budget=5, runner=ProcessPoolRunner(2))
    assert a[0] == b[0] and a[1] == b[1] and a[2] == b[2] <= 5
    assert seen and seen[-1][1] == 5 and all(r <= 5 for r, _ in seen)
    assert [r for r, _ in seen] == sorted(r for r, _ in seen)
