"""Unicycles (offset-point feedback linearisation) and fixed-speed vehicles (Sec. 2.1.2)."""

from __future__ import annotations

import json
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.engine import Verdict, verify
from shapeverify.errors import ScenarioError
from shapeverify.links.mission import load_mission, resolve_mission, run_mission
from shapeverify.model.vehicles import offset_inverse, offset_matrix
from shapeverify.proofs import ch2_vehicles
from shapeverify.scenario import load_scenario, resolve_scenario, scenario_from_dict
from shapeverify.sim.simulate import simulate
from shapeverify.sim.vehicles import Carrier, FixedSpeed, Unicycle

RNG = np.random.default_rng(9)


def _M(th: float, l: float) -> np.ndarray:
    return np.array([[math.cos(th), -l * math.sin(th)], [math.sin(th), l * math.cos(th)]])


def test_transform_and_inverse_round_trip() -> None:
    uni = Unicycle(offset=0.3, body_radius=0.2, v_max=10.0, omega_max=10.0)
    th = RNG.uniform(-math.pi, math.pi, 50)
    vw = RNG.uniform(-1, 1, (50, 2))
    U = np.array([_M(t, 0.3) @ c for t, c in zip(th, vw, strict=True)])  # forward map
    v, w, alpha = uni.commands(th, U)  # inverse, through the sympy → CasADi function
    np.testing.assert_allclose(np.column_stack([v, w]), vw, rtol=0, atol=1e-13)
    np.testing.assert_array_equal(alpha, 1.0)
    pdot, thdot, *_ = uni.rates(th, U)
    np.testing.assert_allclose(pdot, U, atol=1e-13)  # ṗ = u exactly when unsaturated
    np.testing.assert_allclose(thdot, vw[:, 1], atol=1e-13)
    # the symbolic inverse is the matrix inverse
    import sympy as sp

    from shapeverify.model.vehicles import ELL, TH

    prod = (offset_matrix() * offset_inverse()).subs(
        {TH: sp.Rational(7, 5), ELL: sp.Rational(1, 3)}
    )
    assert sp.simplify(prod - sp.eye(2)) == sp.zeros(2, 2)


def test_saturation_keeps_direction_and_respects_limits() -> None:
    uni = Unicycle(offset=0.25, body_radius=0.2, v_max=0.3, omega_max=1.0)
    th = RNG.uniform(-math.pi, math.pi, 200)
    U = RNG.uniform(-3, 3, (200, 2))
    v, w, alpha = uni.commands(th, U)
    assert np.all(np.abs(v) <= 0.3 * (1 + 1e-12)) and np.all(np.abs(w) <= 1.0 * (1 + 1e-12))
    assert np.count_nonzero(alpha > 1) > 150  # these commands are far beyond the limits
    pdot, *_ = uni.rates(th, U)
    # same direction: ṗ = u/α
    np.testing.assert_allclose(pdot, U / alpha[:, None], atol=1e-12)
    cross = pdot[:, 0] * U[:, 1] - pdot[:, 1] * U[:, 0]
    assert np.max(np.abs(cross)) < 1e-10 and np.all(np.sum(pdot * U, axis=1) > 0)


def test_ledger_offset_point_claims_are_proved() -> None:
    for c in ch2_vehicles.claims():
        assert verify(c).verdict is Verdict.PROVED, c.id


def _uni_dict(**veh: object) -> dict:
    data = tomllib.loads(resolve_scenario("fig4_11_unicycle").read_text())
    data["vehicle"].update(veh)
    return data


def test_bad_vehicle_settings_are_refused_with_the_fix() -> None:
    with pytest.raises(ScenarioError, match=r"set robots\.radius = 0\.5"):
        scenario_from_dict(_uni_dict(offset=0.35))
    with pytest.raises(ScenarioError, match="determinant l"):
        d = _uni_dict(offset=0.0)
        d["robots"]["radius"] = 0.15
        scenario_from_dict(d)
    with pytest.raises(ScenarioError, match="needs 'offset'"):
        d = _uni_dict()
        del d["vehicle"]["offset"]
        scenario_from_dict(d)
    with pytest.raises(ScenarioError, match="v_max must be positive"):
        scenario_from_dict(_uni_dict(v_max=0))
    with pytest.raises(ScenarioError, match=r"robots\.count = 4"):
        d = _uni_dict(heading=[0.0, 1.0])
        del d["vehicle"]["heading_seed"]
        scenario_from_dict(d)
    d = tomllib.loads(resolve_scenario("fig5_3_iv").read_text())
    d["vehicle"] = {"model": "fixed_speed"}
    with pytest.raises(ScenarioError, match="double integrator"):
        scenario_from_dict(d)
    sc = load_scenario(resolve_scenario("fig4_11_unicycle"))
    with pytest.raises(ScenarioError, match="backend casadi"):
        simulate(sc, t_final=1.0, backend="c")


def test_fig4_11_on_unicycles_converges_within_limits(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["simulate", "fig4_11_unicycle", "-o", str(tmp_path)])
    assert res.exit_code == 0, res.output
    data = json.loads((tmp_path / "fig4_11_unicycle.json").read_text())
    veh = data["settings"]["vehicle"]
    assert veh["model"] == "unicycle" and veh["disk_radius"] == pytest.approx(0.425)
    assert data["events"] == [] and data["converged_at"] is not None
    assert min(data["metrics"]["min_gap"]) > 0  # of the enlarged disks l + r
    assert veh["max_abs_v"] <= veh["v_max"] * (1 + 1e-12)
    assert veh["max_abs_omega"] <= veh["omega_max"] * (1 + 1e-12)
    assert 0 < veh["saturated"] < veh["commands"]  # limits bind, and are counted
    assert veh["alpha_max"] > 1
    assert len(data["final_headings"]) == 4
    assert (tmp_path / "fig4_11_unicycle.png").stat().st_size > 10_000


def test_carrier_counts_each_saturated_command_once() -> None:
    sc = load_scenario(resolve_scenario("fig4_11_unicycle"))
    car = Carrier(sc, 4)
    Z = car.initial()
    U = np.array([[5.0, 0.0], [0.01, 0.0], [0.0, 0.0], [9.0, 9.0]])
    live = np.array([True, True, True, False])  # robot 3 failed: it does not move
    Pd, Zd = car.apply(np.zeros((4, 2)), Z, U, live, count=True)
    assert car.commands == 3 and car.saturated == 1
    np.testing.assert_array_equal(Pd[3], 0.0)
    np.testing.assert_array_equal(Zd[3], 0.0)
    car.apply(np.zeros((4, 2)), Z, U, live, count=False)  # later RK4 stages: not counted
    assert car.commands == 3


def test_fixed_speed_loop_turns_towards_the_waypoint_and_saturates() -> None:
    fs = FixedSpeed(speed=1.0, lookahead=2.0, kp=2.0, ki=0.1, kd=0.0, tau_d=0.2, omega_max=0.5)
    P = np.zeros((3, 2))
    Z = np.array([[0.0, 0, 0], [0.0, 0, 0], [0.0, 0, 0]])
    U = np.array([[0.0, 1.0], [0.0, -0.01], [1.0, 0.0]])  # left, right, straight ahead
    qd, zd, w, sat = fs.rates(P, Z, U)
    np.testing.assert_allclose(np.hypot(qd[:, 0], qd[:, 1]), 1.0)  # constant speed
    assert w[0] == pytest.approx(0.5) and w[1] == pytest.approx(-0.5) and w[2] == 0
    assert sat.tolist() == [True, True, False]
    assert zd[0, 1] == 0 and zd[1, 1] == 0  # no wind-up while saturated towards the error
    # closed loop: the heading settles on the waypoint's direction
    z = np.zeros((1, 3))
    q = np.zeros((1, 2))
    for _ in range(400):
        qd, zd, _, _ = fs.rates(q, z, np.array([[0.0, 1.0]]))
        q, z = q + 0.05 * qd, z + 0.05 * zd
    assert z[0, 0] == pytest.approx(math.pi / 2, abs=1e-2)


def test_fig4_8_fixed_speed_ends_in_a_reported_contact() -> None:
    """Fixed speed removes Eq. (4.3)'s only collision avoidance (slowing down)."""
    sc = load_scenario(resolve_scenario("fig4_8_fixed_speed"))
    res = simulate(sc, backend="auto")
    assert res.settings["backend"] == "casadi"
    assert res.events and res.events[0]["kind"] == "contact"
    speeds = np.linalg.norm(np.diff(res.traj, axis=0), axis=2) / np.diff(res.t)[:, None]
    assert np.median(speeds) == pytest.approx(0.25, rel=0.02)
    assert res.settings["vehicle"]["max_abs_omega"] <= 0.5


def test_trucks_follow_routes_at_fixed_speed() -> None:
    m = load_mission(resolve_mission("mout_recon_trucks"))
    assert m.vehicle.model == "fixed_speed"
    res = run_mission(m)
    data = res.to_json()
    assert data["vehicle"]["model"] == "fixed_speed"
    for n in ("r3", "r4"):  # the two robots Algorithm 4 lets reach their goals
        assert data["robots"][n]["final_distance_to_goal"] < m.mission.goal_tolerance
    tr = res.traces["r3"]
    x, y = np.asarray(tr.x), np.asarray(tr.y)
    step = np.hypot(np.diff(x), np.diff(y)) / m.mission.dt
    assert step.max() <= m.mission.speed * (1 + 1e-9)
    assert len(tr.heading) > 100
    turn = np.abs(np.diff(np.unwrap(tr.heading))) / m.mission.dt
    assert turn.max() <= m.vehicle.omega_max * (1 + 1e-9)


def test_codegen_emits_the_unicycle_wrapper(tmp_path: Path) -> None:
    from shapeverify.codegen.backends.c.toolchain import unicycle_roundtrip
    from shapeverify.codegen.emit import generate

    sc = load_scenario(resolve_scenario("fig4_11_unicycle"))
    g = generate(sc, tmp_path, precision="double")
    header = (tmp_path / f"{g.name}.h").read_text()
    assert f"int {g.name}_unicycle(const {g.name}_vehicle *vp" in header
    import re

    dflt = re.search(r"_VEHICLE_DEFAULT \{ ([^}]*) \}", header)
    assert dflt and [float(x) for x in dflt.group(1).split(",")] == [0.275, 0.3, 2.0]
    r = unicycle_roundtrip(g, sanitize=True)
    assert r["ok"] and r["cases"] == 48, r["failures"][:3]
    assert any(c["out"][2] > 1 for c in g.unicycle) and any(c["out"][2] == 1 for c in g.unicycle)
    # a tampered reference is caught
    g.unicycle[5]["out"][0] += 1e-6
    assert not unicycle_roundtrip(g)["ok"]


def test_compare_vehicles_report(tmp_path: Path) -> None:
    from shapeverify.reports.vehicles import compare, markdown, write

    rep = compare(["fig4_11", "fig4_11_unicycle"], tmp_path, t_final=40.0)
    rows = {r["vehicle"]: r for r in rep["runs"]}
    assert set(rows) == {"point", "unicycle"}
    assert rows["unicycle"]["saturated"] > 0 and rows["point"]["saturated"] is None
    assert rows["unicycle"]["path_length_mean"] > 0
    md = markdown(rep)
    assert "| fig4_11_unicycle | unicycle |" in md
    paths = write(rep, tmp_path)
    assert json.loads(paths[0].read_text())["runs"][1]["scenario"] == "fig4_11_unicycle"
    assert (tmp_path / rows["unicycle"]["figure"]).exists()


def test_falsification_campaigns_carry_the_vehicle_model() -> None:
    from shapeverify.campaigns.falsify import Ranges, SerialRunner, campaign, instance, run

    base = tomllib.loads(resolve_scenario("fig4_11_unicycle").read_text())
    d = instance(base, 3, Ranges(t_final=6))
    assert d["vehicle"]["model"] == "unicycle"
    res, _ = run(d)
    assert res.settings["vehicle"]["model"] == "unicycle" and res.headings is not None
    rep = campaign(base, 2, 0, Ranges(t_final=6), SerialRunner(), do_shrink=False)
    assert rep["ran"] == 2 and all(r["steps"] > 0 for r in rep["rows"])
