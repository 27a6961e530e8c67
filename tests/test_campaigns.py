"""One runner interface for every campaign: equality across runners, streaming, resume,
interruption from the CLI, mission checks and planner sweeps on Dask."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

from shapeverify.campaigns.runner import (
    CampaignError,
    DaskRunner,
    ProcessPoolRunner,
    SerialRunner,
    read_rows,
    run_tasks,
    runner_for,
    task_digest,
)


def _square(x: int) -> dict:
    return {"key": x, "value": x * x, "pid": os.getpid()}


TASKS = [(k, k) for k in range(7)]


def test_every_runner_gives_the_same_rows(tmp_path: Path) -> None:
    ref, _ = run_tasks(_square, TASKS, SerialRunner())
    notes: list[str] = []
    for runner in (
        ProcessPoolRunner(2),
        DaskRunner(None, 2, on_start=notes.append),
        DaskRunner(None, 2, batch=3),
    ):
        rows, resumed = run_tasks(_square, TASKS, runner, rows_file=tmp_path / "r.jsonl")
        assert resumed == 0
        assert [r["value"] for r in rows.values()] == [r["value"] for r in ref.values()]
        assert list(rows) == list(range(7))  # returned by key, whatever the completion order
        lines = (tmp_path / "r.jsonl").read_text().splitlines()
        assert sorted(json.loads(ln)["key"] for ln in lines) == list(range(7))
        assert len({r["pid"] for r in rows.values()} - {os.getpid()}) >= 1  # really elsewhere
    assert notes and notes[0].startswith("Dask dashboard: http://")


def test_resume_keeps_whole_rows_and_drops_a_half_written_one(tmp_path: Path) -> None:
    f = tmp_path / "rows.jsonl"
    d0, d1 = task_digest(0), task_digest(1)
    f.write_text(
        f'{{"key": 0, "value": 0, "_task": "{d0}"}}\n{{"key": 1, "value": 1, "_task": "{d1}"}}\n'
        '{"key": 2, "val'
    )
    seen: list[int] = []

    def progress(done: int, total: int) -> None:
        seen.append(done)

    rows, resumed = run_tasks(_square, TASKS, SerialRunner(), rows_file=f, resume=True,
                              progress=progress)  # fmt: skip
    assert resumed == 2 and seen[0] == 2 and seen[-1] == 7
    assert rows[2]["value"] == 4 and "pid" not in rows[0]  # 0 and 1 were not run again
    lines = f.read_text().splitlines()
    assert len(lines) == 7 and all(json.loads(ln) for ln in lines)
    f.write_text('{"key": 0}\nnot json\n{"key": 1}\n')
    with pytest.raises(CampaignError, match=r"rows.jsonl:2: not a JSON row"):
        read_rows(f, "key")
    # a fresh (non-resumed) run starts over
    rows, resumed = run_tasks(_square, TASKS[:2], SerialRunner(), rows_file=f)
    assert resumed == 0 and len(f.read_text().splitlines()) == 2


def test_resume_refuses_rows_of_another_campaign(tmp_path: Path) -> None:
    """Rows carry the digest of their task's settings: resuming with other settings (here
    other payloads under the same keys) is refused, naming the fix."""
    f = tmp_path / "rows.jsonl"
    run_tasks(_square, TASKS[:3], SerialRunner(), rows_file=f)
    other = [(k, k + 100) for k in range(3)]
    with pytest.raises(CampaignError, match="different settings"):
        run_tasks(_square, other, SerialRunner(), rows_file=f, resume=True)
    # a row missing a field the campaign needs is an error naming the line
    f.write_text('{"key": 0, "_task": "x"}\n')
    with pytest.raises(CampaignError, match=r"rows.jsonl:1: malformed row \(no value\)"):
        read_rows(f, "key", check=lambda r: None if "value" in r else "no value")


def test_bad_runner_settings_are_refused() -> None:
    with pytest.raises(CampaignError, match="unknown scheduler 'lokal'"):
        runner_for("lokal", 2)
    with pytest.raises(CampaignError, match="--workers must be ≥ 1"):
        runner_for("pool", 0)
    with pytest.raises(CampaignError, match="distinct keys"):
        run_tasks(_square, [(1, 1), (1, 2)])
    with pytest.raises(CampaignError, match="cannot reach the Dask scheduler"):
        list(DaskRunner("tcp://127.0.0.1:9", connect_timeout=1).imap(_square, [1]))


def test_mission_checks_on_dask_equal_in_process(tmp_path: Path) -> None:
    from shapeverify.links.checks import check_mission
    from shapeverify.links.mission import load_mission, resolve_mission

    m = load_mission(resolve_mission("mout_recon"))
    a = check_mission(m, runs=4, seed0=38)
    b = check_mission(m, runs=4, seed0=38, runner=DaskRunner(None, 2),
                      rows_file=tmp_path / "m.jsonl")  # fmt: skip
    assert a["checks"] == b["checks"] and b["runner"].startswith("Dask")
    assert len((tmp_path / "m.jsonl").read_text().splitlines()) == 4
    # seed 40 is the known counterexample of below_min_bounded (README)
    below = next(c for c in a["checks"] if c["name"] == "below_min_bounded")
    assert below["verdict"] == "REFUTED" and below["counterexample"]["seed"] == 40


def test_planner_sweep_on_a_pool_equals_in_process(tmp_path: Path) -> None:
    from shapeverify.planners.sweep import markdown, sweep

    a = sweep(["grid", "urban"], [8], 3, 2, time_limit=10)
    b = sweep(["grid", "urban"], [8], 3, 2, time_limit=10, runner=ProcessPoolRunner(2),
              rows_file=tmp_path / "s.jsonl")  # fmt: skip

    def costs(rep: dict) -> list:
        return [
            (r["key"], r["exact_proven"], r["methods"]["exact"]["cost"],
             r["methods"]["greedy"]["cost"])
            for r in rep["rows"]
        ]  # fmt: skip

    assert costs(a) == costs(b) and all(r["exact_proven"] for r in a["rows"])
    for r in a["rows"]:  # no heuristic beats a proven optimum
        assert all(m.get("gap_to_exact", 0) >= -1e-9 for m in r["methods"].values())
    assert "| grid | 8 | 2/2 |" in markdown(a)


def _default_sigint() -> None:
    """Ctrl-C semantics in the child even if this test runs with SIGINT ignored (a
    background job of a non-interactive shell), which Python would otherwise inherit."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "shapeverify.cli", *args]


def test_cli_campaign_interrupted_then_resumed_equals_in_process(tmp_path: Path) -> None:
    from shapeverify.campaigns.falsify import Ranges, campaign
    from shapeverify.scenario import resolve_scenario

    opts = ["falsify", "fig4_8", "--instances", "16", "--n-min", "4", "--n-max", "7",
            "--t-final", "12", "--no-shrink", "--scheduler", "local",
            "-o", str(tmp_path)]  # fmt: skip
    rows = tmp_path / "rows_fig4_8_seed0.jsonl"
    log = (tmp_path / "cli.log").open("w")  # a file, not a pipe that could fill up
    p = subprocess.Popen(
        _cli(*opts), stdout=log, stderr=subprocess.STDOUT, preexec_fn=_default_sigint
    )
    t0 = time.time()
    while p.poll() is None and time.time() - t0 < 120:
        if rows.exists() and len(rows.read_text().splitlines()) >= 3:
            p.send_signal(signal.SIGINT)
            break
        time.sleep(0.05)
    p.wait(timeout=120)
    log.close()
    text = (tmp_path / "cli.log").read_text()
    assert p.returncode == 130, text
    assert "interrupted" in text and "--resume" in text
    part = len(rows.read_text().splitlines())
    assert 3 <= part < 16
    done = subprocess.run(_cli(*opts, "--resume"), capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"({part} resumed from" in done.stdout
    lines = [json.loads(ln) for ln in rows.read_text().splitlines()]
    assert sorted(r["seed"] for r in lines) == list(range(16))  # none lost, none twice
    base = tomllib.loads(resolve_scenario("fig4_8").read_text())
    ref = campaign(base, 16, 0, Ranges(n=(4, 7), t_final=12), SerialRunner(), do_shrink=False)
    rep = json.loads((tmp_path / "falsify_fig4_8.json").read_text())
    keys = ("seed", "n", "violations", "steps")
    assert [{k: r[k] for k in keys} for r in rep["rows"]] == [
        {k: r[k] for k in keys} for r in ref["rows"]
    ]
    assert rep["violations"] == ref["violations"]
