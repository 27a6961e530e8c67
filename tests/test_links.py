"""Reactive link maintenance: radio models, Algorithm 4's transitions, missions, checks."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.engine.verdict import Verdict
from shapeverify.errors import ScenarioError
from shapeverify.links.algorithm4 import Action, LinkController, Throttle
from shapeverify.links.checks import CHECKS, check_mission
from shapeverify.links.mission import (
    load_mission,
    mission_from_dict,
    resolve_mission,
    run_mission,
    shipped_missions,
)
from shapeverify.links.radio import PathLoss, RadioModel, ShadowField

# ----------------------------------------------------------------------------- radio


def test_path_loss_forms():
    pl = PathLoss(a=2, b=2, g=50)
    d = np.array([0.5, 1.0, 2.0])
    assert np.allclose(pl.full(d), pl.short(d), atol=20 * 2 * math.log10(1 + 2 / 50) + 1e-12)
    far = 1e6
    # the corrected far form is the asymptote; the printed one is off by 20 b log10 g
    assert abs(float(pl.full(far) - pl.far(far, corrected=True))) < 1e-3
    gap = float(pl.far(far, corrected=True) - pl.far(far, corrected=False))
    assert gap == pytest.approx(20 * 2 * math.log10(50))


def test_signal_strength_shape_and_bounds():
    m = RadioModel()
    ss = m.mean_ss(np.array([1, 10, 30, 70, 150, 1e4]))
    assert ss[0] == pytest.approx(100) and ss[-1] == 0
    assert np.all(np.diff(ss) < 0) or ss[-2] == 0
    assert 70 < ss[1] < 80 and 45 < ss[3] < 55
    rng = np.random.default_rng(0)
    vals = [m.ss(np.array([5.0, 0]), np.array([0.0, 0]), rng) for _ in range(200)]
    assert 0 <= min(vals) and max(vals) <= 100 and np.std(vals) > 0.3


def test_shadowing_is_seeded_and_correlated():
    f1, f2 = ShadowField(4.0, 10.0, 7), ShadowField(4.0, 10.0, 7)
    p = np.random.default_rng(1).uniform(0, 200, (500, 2))
    assert np.array_equal(f1(p), f2(p))
    assert not np.array_equal(f1(p), ShadowField(4.0, 10.0, 8)(p))
    assert 2.5 < np.std(f1(np.random.default_rng(2).uniform(0, 5000, (4000, 2)))) < 5.5
    near = np.corrcoef(f1(p), f1(p + 0.5))[0, 1]
    far = np.corrcoef(f1(p), f1(p + 60.0))[0, 1]
    assert near > 0.9 and abs(far) < 0.3


def test_throughput_falls_per_robot_and_in_total():
    """Fig. 1.2(a): as robots join, each one's and the total throughput drop."""
    m = RadioModel()
    per, total = [], []
    for n in range(1, 5):
        caps = m.capacities([80.0] * n, [100.0] * n)
        per.append(caps[0])
        total.append(sum(caps))
    assert all(a > b for a, b in zip(per, per[1:], strict=False))
    assert all(a > b for a, b in zip(total, total[1:], strict=False))
    # a light user leaves airtime to the heavy one
    light = m.capacities([80.0, 80.0], [1.0, 100.0])
    assert light[1] > m.capacities([80.0, 80.0], [100.0, 100.0])[1]


# ----------------------------------------------------------------------------- Algorithm 4


def ctl(**kw) -> LinkController:
    return LinkController(minimum=50, acceptable=55, **kw)


def test_go_above_acceptable_and_deadband_keeps_going():
    c = ctl(max_wait=30)
    assert c.update(80, 0) is Action.GO
    assert c.update(52, 1) is Action.GO  # deadband, no recover flag: keep going
    assert c.log == []


def test_recover_then_stop_then_retry_after_max_wait():
    c = ctl(max_wait=30)
    assert c.update(40, 0) is Action.RECOVER and c.recover_flag
    assert c.update(52, 1) is Action.STOP and c.stopped and c.wait_time == 1
    assert c.update(53, 20) is Action.STOP  # still waiting
    assert c.update(53, 31.5) is Action.GO and not c.stopped
    assert [t.rule for t in c.log] == ["recover", "stop", "retry"]
    assert c.retries == 1


def test_stopped_robot_goes_when_link_recovers_above_acceptable():
    c = ctl(max_wait=math.inf)
    c.update(40, 0)
    c.update(52, 1)
    assert c.update(60, 2) is Action.GO and [t.rule for t in c.log][-1] == "go"
    assert c.retries == 0


def test_infinite_wait_never_retries():
    c = ctl(max_wait=math.inf)
    c.update(40, 0)
    c.update(52, 1)
    for t in range(2, 10_000, 97):
        assert c.update(51, float(t)) is Action.STOP
    assert c.retries == 0


def test_recover_from_stop_and_direct_jump():
    c = ctl(max_wait=10)
    c.update(40, 0)
    c.update(52, 1)
    assert c.update(45, 2) is Action.RECOVER
    assert c.update(70, 3) is Action.GO  # straight past the deadband
    assert not c.recover_flag or c.action is Action.GO


def test_minimum_boundary_literal_versus_closed():
    lit, closed = ctl(boundary="literal"), ctl(boundary="closed")
    for c in (lit, closed):
        c.update(40, 0)  # recovering
    assert lit.update(50, 1) is Action.RECOVER  # printed: q = Minimum matches no branch
    assert closed.update(50, 1) is Action.STOP


def test_bad_thresholds_and_rates():
    with pytest.raises(ScenarioError, match="out of order"):
        LinkController(minimum=60, acceptable=55)
    with pytest.raises(ScenarioError, match="MaxWaitTime"):
        LinkController(minimum=1, acceptable=2, max_wait=-1)
    with pytest.raises(ScenarioError, match="≥ 0"):
        Throttle(desired=-1, floor=0)
    with pytest.raises(ScenarioError, match="exceeds"):
        Throttle(desired=3, floor=7)
    with pytest.raises(ScenarioError, match="NaN"):
        ctl().update(math.nan, 0)


def test_throttle_follows_capacity_between_floor_and_desired():
    th = Throttle(desired=10, floor=7)
    assert th.update(20) == 10 and th.update(8.5) == 8.5 and th.update(3) == 7


# ----------------------------------------------------------------------------- missions


def test_shipped_missions_run_and_are_seeded():
    shipped = {"mout_recon", "perimeter_fig3_13", "perimeter_ss_fig3_15", "perimeter_rate_fig3_16"}
    assert set(shipped_missions()) >= shipped
    m = load_mission(resolve_mission("perimeter_ss_fig3_15"))
    a, b = run_mission(m, 3), run_mission(m, 3)
    assert a.traces["r1"].sample_q == b.traces["r1"].sample_q
    assert a.traces["r1"].sample_q != run_mission(m, 4).traces["r1"].sample_q


def test_mout_chain_stops_near_its_thresholds():
    """Figs. 3.10-3.11 in spirit: the robots whose links bind settle with signal strength
    near their minimums, short of their goals."""
    m = load_mission(resolve_mission("mout_recon"))
    res = run_mission(m)
    r1 = res.traces["r1"]
    assert r1.dist_goal[-1] > 5
    assert 55 - 3 <= r1.sample_q[-1] <= 58 + 3
    assert all(res.traces[n].retries == 0 for n in res.traces)


def test_second_transmitter_pushes_robot_back():
    res = run_mission(load_mission(resolve_mission("perimeter_fig3_13")))
    assert CHECKS["second_transmitter_pushes_back"][1](res) is None
    tr = res.traces["r1"]
    t, db = np.asarray(tr.t), np.asarray(tr.dist_base)
    assert db[t >= 240].mean() < db[(t >= 110) & (t < 130)].mean() - 5


def test_checks_give_verdicts_and_replayable_counterexamples():
    m = load_mission(resolve_mission("perimeter_fig3_13"))
    rep = check_mission(m, runs=6)
    by = {c["name"]: c for c in rep["checks"]}
    assert by["no_goalward_motion_below_min"]["verdict"] == Verdict.UNKNOWN.value
    assert by["no_goalward_motion_below_min"]["held"] == 6
    # a bound nobody can meet: REFUTED with a seed that replays the violation
    tight = m.model_copy(deep=True)
    tight.mission.below_min_bound = 0.5
    rep2 = check_mission(tight, runs=3)
    c = next(c for c in rep2["checks"] if c["name"] == "below_min_bounded")
    assert c["verdict"] == Verdict.REFUTED.value and c["counterexample"]
    cx = c["counterexample"]
    again = CHECKS["below_min_bounded"][1](run_mission(tight, cx["seed"]))
    assert again == {k: v for k, v in cx.items() if k != "seed"}


def _base_mission(**robot) -> dict:
    r = {"name": "r1", "start": [0, 0], "goal": [50, 0], "minimum": 50, "acceptable": 55}
    r.update(robot)
    return {
        "mission": {"name": "t", "duration": 10, "area": [[-10, -10], [100, 10]]},
        "base": {"position": [0, 0]},
        "robots": [r],
    }


@pytest.mark.parametrize(
    ("robot", "message"),
    [
        ({"minimum": 60, "acceptable": 55}, "out of order"),
        ({"quality": "rate", "minimum": -1, "acceptable": 2}, "≥ 0"),
        ({"goal": [500, 0]}, "outside the mission area"),
        ({"monitor": "r7"}, "neither 'base' nor a robot"),
        ({"route": [[0, 0], [20, 0]]}, "unreachable"),
        ({"max_wait": "forever"}, "number or 'inf'"),
    ],
)
def test_bad_mission_input_is_clear(robot, message):
    with pytest.raises(ScenarioError, match=message):
        mission_from_dict(_base_mission(**robot))


def test_cli_simulate_mission_with_checks(tmp_path):
    r = CliRunner().invoke(
        app, ["simulate", "perimeter_ss_fig3_15", "-o", str(tmp_path), "--check", "--runs", "3"]
    )
    assert r.exit_code == 0, r.output
    data = json.loads((tmp_path / "perimeter_ss_fig3_15.json").read_text())
    assert data["checks"]["runs"] == 3 and len(data["checks"]["checks"]) >= 2
    assert (tmp_path / "perimeter_ss_fig3_15.png").stat().st_size > 10_000
    assert (tmp_path / "perimeter_ss_fig3_15_map.png").stat().st_size > 10_000
    r = CliRunner().invoke(
        app, ["simulate", "perimeter_ss_fig3_15", "-o", str(tmp_path), "--seed", "99"]
    )
    assert r.exit_code == 0 and (tmp_path / "perimeter_ss_fig3_15_seed99.json").exists()
