"""Controllers from the one model (sympy = CasADi), simulation, contact detection, bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from lawdata import DataLaw, scenario
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.errors import ScenarioError
from shapeverify.model import boundaries as bd
from shapeverify.model.navigation import ShapeModel, sigma_minus
from shapeverify.model.pair_terms import XI, XJ, YI, YJ, pair_term, potential
from shapeverify.scenario import load_scenario, resolve_scenario, scenario_from_dict
from shapeverify.sim.simulate import min_gap, simulate


def _sympy_43(q, nbrs, r, t1=2, t2=2, corrected=True):
    """Eq. (4.3) evaluated directly from the sympy model (high precision)."""
    m = ShapeModel(bd.star(), bd.Workspace.of(50))
    X, Y = bd.X, bd.Y
    at = {X: sp.Rational(q[0]), Y: sp.Rational(q[1])}
    phi_i = m.phi.subs(at)
    th = lambda x, y: sp.atan2(y, x) % (2 * sp.pi)  # noqa: E731
    th_i = th(*at.values())
    term = pair_term(2)
    N = T = sp.Integer(0)
    for xj, yj in nbrs:
        xj, yj = sp.Rational(xj), sp.Rational(yj)
        tk = term.subs(
            {
                XI: at[X],
                YI: at[Y],
                XJ: xj,
                YJ: yj,
                sp.Symbol("r_i", positive=True): r,
                sp.Symbol("r_j", positive=True): r,
            }
        )
        if sp.N(m.phi.subs({X: xj, Y: yj}) - phi_i, 50) < 0:
            N += tk
        if sp.N(th(xj, yj) - th_i, 50) > 0:
            T += tk
    w = sp.Symbol("w", real=True)
    s = sigma_minus(w, sp.Integer(t1), sp.Integer(t2), corrected=corrected)
    u = -m.grad_phi().subs(at) * s.subs(w, N) - m.curl_psi().subs(at) * s.subs(w, T)
    return np.array([float(sp.N(c, 30)) for c in u])


@pytest.mark.parametrize("corrected", [True, False])
def test_simulated_law_43_equals_sympy_model(corrected: bool) -> None:
    """Eq. (4.3) as the simulator runs it (its data form) equals the sympy model evaluated
    directly, for the corrected and the printed σ₋."""
    f = DataLaw(scenario("4.3", sigma="corrected" if corrected else "literal"), K=4)
    rng = np.random.default_rng(0)
    for _ in range(4):
        q = rng.uniform(-40, 40, 2).round(3)
        nb = [(q + rng.uniform(-6, 6, 2)).round(3) for _ in range(3)]
        Qx = np.array([p[0] for p in nb] + [0.0])
        Qy = np.array([p[1] for p in nb] + [0.0])
        u = f(q, Qx, Qy, [1, 1, 1, 0.0])
        ref = _sympy_43(
            [str(v) for v in q],
            [(str(a), str(b)) for a, b in nb],
            sp.Rational(1, 2),
            corrected=corrected,
        )
        assert np.allclose(u, ref, rtol=1e-9, atol=1e-14)


def test_simulated_law_53_equals_sympy_model() -> None:
    b = bd.star()
    sc = scenario("5.3", interaction="sum", graph="path", c=2.0, Delta=10.0, k1=4, k2=4)
    f = DataLaw(sc, K=2, KA=1)
    q, v = np.array([25.0, 3.0]), np.array([0.3, -0.2])
    R = np.array([[26.5, 4.0], [1e6, 1e6]])
    A = np.array([[22.0, 1.0]])
    u = f(q, R[:, 0], R[:, 1], [1, 0], v=v, A=(A[:, 0], A[:, 1]), amask=[1])
    X, Y = bd.X, bd.Y
    fsh = b.gamma**2
    at = {X: 25, Y: 3}
    ref = -np.array([float(sp.N(sp.diff(fsh, s).subs(at), 30)) for s in (X, Y)]) - 2.0 * v
    for kind, (xj, yj) in (("5.4", R[0]), ("5.5", A[0])):
        g = potential(kind, 4).subs(sp.Symbol("Delta", positive=True), 10)
        mp = {XI: 25, YI: 3, XJ: sp.Rational(str(xj)), YJ: sp.Rational(str(yj))}
        ref -= np.array([float(sp.N(sp.diff(g, s).subs(mp), 30)) for s in (XI, YI)])
    assert np.allclose(u, ref, rtol=1e-10)


def test_fig4_8_converges_towards_the_star() -> None:
    sc = load_scenario(resolve_scenario("fig4_8"))
    res = simulate(sc, t_final=200, dt=0.5, record_every=20)
    d = res.metrics["max_dist_to_boundary"]
    assert d[-1] < 0.5 * d[0]
    V = res.metrics["V"]
    assert V[-1] < V[0]
    assert all(np.isfinite(V))


def test_fig5_3_converges_and_energy_decreases() -> None:
    sc = load_scenario(resolve_scenario("fig5_3_i"))
    res = simulate(sc, record_every=10)
    assert res.converged_at is not None and not res.events
    E = np.array(res.metrics["E"])
    assert np.all(np.diff(E) <= 1e-9 * max(1.0, E[0]))  # Ė = −c vᵀv ≤ 0 with g_ij = 0


def test_contact_is_detected_not_integrated_through() -> None:
    # two robots of radius 1 pulled onto a circle of radius 0.5 from opposite sides: the
    # second-order law without interaction drives them into each other
    data = {
        "format": 1,
        "meta": {"name": "crash"},
        "boundary": {"type": "circle", "radius": 0.5},
        "workspace": {"R0": 30},
        "robots": {
            "count": 2,
            "radius": 1,
            "model": "double_integrator",
            "positions": [[-5, 0], [5, 0]],
            "sensing_range": 3,
        },
        "controller": {"law": "5.3", "c": 0.01, "interaction": "none"},
        "simulation": {"t_final": 20, "dt": 0.05},
    }
    sc = scenario_from_dict(data)
    res = simulate(sc, t_final=20, dt=0.05)
    assert res.events and res.events[0]["kind"] == "contact"
    assert res.events[0]["robots"] is not None
    assert min(res.metrics["min_gap"]) > 0  # every recorded state is contact-free


def test_bad_scenarios_are_refused(tmp_path: Path) -> None:
    base = {
        "format": 1,
        "meta": {"name": "bad"},
        "boundary": {"type": "star"},
        "workspace": {"R0": 50},
        "robots": {"count": 2, "radius": 2, "positions": [[30, 0], [31, 0]]},
        "controller": {"law": "4.3"},
    }
    with pytest.raises(ScenarioError, match="start overlapped"):
        simulate(scenario_from_dict(base))
    outside = dict(base, robots={"count": 2, "radius": 1, "positions": [[30, 0], [60, 0]]})
    with pytest.raises(ScenarioError, match="outside the workspace"):
        simulate(scenario_from_dict(outside))


def test_min_gap() -> None:
    P = np.array([[0.0, 0.0], [3.0, 0.0], [10.0, 0.0]])
    g, pair = min_gap(P, np.ones(3))
    assert g == pytest.approx(1.0) and set(pair) == {0, 1}


def test_cli_simulate(tmp_path: Path) -> None:
    res = CliRunner().invoke(app, ["simulate", "fig5_3_iv", "-o", str(tmp_path), "--t-final", "4"])
    assert res.exit_code == 0, res.output
    assert (tmp_path / "fig5_3_iv.json").exists() and (tmp_path / "fig5_3_iv.png").exists()


def test_printed_theta_priority_collides_across_the_seam() -> None:
    """Prop. 4.3.1 under Eq. (4.5) as printed: θ ∈ [0, 2π) compared as numbers lets two
    robots meet across θ = 0 (a replayable counterexample); the circular order does not."""
    seam = simulate(load_scenario(resolve_scenario("fig4_8_seam")), record_every=20)
    assert seam.events and seam.events[0]["kind"] == "contact"
    i, j = seam.events[0]["robots"]
    P = seam.traj[-1]
    th = np.mod(np.degrees(np.arctan2(P[[i, j], 1], P[[i, j], 0])), 360)
    assert min(th) < 20 and max(th) > 340  # one just below 360°, one just above 0°
    again = simulate(load_scenario(resolve_scenario("fig4_8_seam")), record_every=20)
    assert again.events[0]["t"] == seam.events[0]["t"]  # replays exactly
    fixed = simulate(load_scenario(resolve_scenario("fig4_8")), t_final=320, record_every=20)
    assert not fixed.events and min(fixed.metrics["min_gap"]) > 0


def test_law_48_without_immobile_neighbours_is_law_43() -> None:
    f43 = DataLaw(scenario("4.3", radius=1.0), K=3)
    f48 = DataLaw(scenario("4.8", radius=1.0), K=3)
    q, Qx, Qy, mask = [28.0, -6.0], [30.0, 25.0, 27.0], [-4.0, -9.0, -2.0], [1, 1, 1]
    a = f43(q, Qx, Qy, mask)
    b0 = f48(q, Qx, Qy, mask, imm=[0, 0, 0])
    assert np.allclose(a, b0, rtol=1e-13)
    b1 = f48(q, Qx, Qy, mask, imm=[1, 0, 0])
    assert np.all(np.isfinite(b1)) and not np.allclose(a, b1)


def test_fig4_11_failed_robot_and_schedule() -> None:
    sc = load_scenario(resolve_scenario("fig4_11"))
    res = simulate(sc, record_every=10)
    assert not res.events
    assert np.allclose(res.traj[:, 3], res.traj[0, 3])  # the failed robot never moves
    final = res.traj[-1, :3]
    # after the switch at t = 60 the live robots end on the circle of radius 1 at (-2.5, 0)
    assert np.allclose(np.hypot(final[:, 0] + 2.5, final[:, 1]), 1.0, atol=0.15)


def test_hybrid_switches_once_near_the_failed_robot():
    """Fig. 4.13: robots switch to φ̂ the first time they sense the failed robot near ∂S,
    once each, and latch that robot."""
    sc = load_scenario(resolve_scenario("fig4_14"))
    res = simulate(sc, t_final=120)
    sw = [e for e in res.events if e["kind"] == "switch"]
    assert sw, "nobody sensed the failed robot"
    who = [e["robots"][0] for e in sw]
    assert len(who) == len(set(who))
    assert all(e["robots"][1] == 0 for e in sw)


def test_hybrid_team_converges_to_the_boundary_it_steers_to():
    """Fig. 4.14: a switched robot is measured against ∂Ŝ = {γ̂ = 0} (Eq. (4.11)); the
    sampled ∂Ŝ lies on γ̂'s zero set, and both backends report the same convergence time
    (measured against ∂S alone the team never converged)."""
    from shapeverify.boundary_distance import BoundaryDistance
    from shapeverify.model.hat import RF, XF, YF, HatModel

    sc = load_scenario(resolve_scenario("fig4_14"))
    b, ws = sc.build_boundary(), sc.workspace.build()
    hm = HatModel.of_scenario(sc, b, ws)
    bdist = BoundaryDistance(b, ws, hm.gamma, (XF, YF, RF))
    curve = bdist.hat_curve((0.0, 23.5, 2.0))
    g = sp.lambdify((bd.X, bd.Y, XF, YF, RF), hm.gamma, "numpy")
    assert np.max(np.abs(g(curve[:, 0], curve[:, 1], 0.0, 23.5, 2.0))) < 1e-6
    # ∂Ŝ bends outward round the failed robot and stays near ∂S elsewhere
    r = np.hypot(curve[:, 0], curve[:, 1])
    assert r.max() > 25.5 + 0.5 and r.min() < 20
    c = simulate(sc, backend="c")
    assert c.converged_at is not None and c.converged_at <= 600
    assert any(e["kind"] == "switch" for e in c.events)
    cas = simulate(sc, backend="casadi", record_every=c.settings.get("record_every", 1))
    assert cas.converged_at == pytest.approx(c.converged_at)


def test_printed_psi_hat_reverses_the_circulation():
    """As printed, γ̂ of Eq. (4.11) is positive inside Ŝ (γ is negative there), so −∇×ψ̂
    turns the other way: at (30, 0) controller II with the printed ψ̂ moves clockwise,
    with −γ̂ counter-clockwise like controller I."""
    import tomllib

    d = tomllib.loads(Path(resolve_scenario("fig4_14")).read_text())
    z = np.zeros(8)
    turns = {}
    for orient in ("literal", "corrected"):
        d["controller"]["psi_hat_orientation"] = orient
        f = DataLaw(scenario_from_dict(d), K=8)
        u1 = f([30.0, 0.0], z, z, z, ri=2.0)  # controller I (mode 0)
        u = f([30.0, 0.0], z, z, z, ri=2.0, z=[1.0, 0.0, 23.5, 2.0])  # controller II
        assert 30.0 * u1[1] > 0  # controller I: counter-clockwise
        turns[orient] = 30.0 * u[1] - 0.0 * u[0]  # z of q × u
    assert turns["corrected"] > 0 > turns["literal"]


def test_assumption_warnings_say_which_and_by_how_much():
    import tomllib

    from shapeverify.sim.simulate import assumption_warnings

    d = tomllib.loads(Path(resolve_scenario("fig4_9")).read_text())
    assert assumption_warnings(scenario_from_dict(d)) == []
    d["robots"]["influence_range"] = 10
    d["robots"]["count"] = 70
    w = assumption_warnings(scenario_from_dict(d))
    assert any("Assumption 1" in x and "N_max = 64" in x for x in w)
    assert any("Assumption 2" in x and "7.74" in x for x in w)


def test_cli_animation(tmp_path: Path) -> None:
    r = CliRunner().invoke(
        app, ["simulate", "fig5_3_i", "-o", str(tmp_path), "--t-final", "2", "--animate"]
    )
    assert r.exit_code == 0, r.output
    gif = tmp_path / "fig5_3_i.gif"
    assert gif.read_bytes()[:6] in (b"GIF89a", b"GIF87a")


def test_c_backend_matches_casadi_and_reports_contacts() -> None:
    """The generated-C team integrator follows the CasADi simulation of Eq. (4.3)."""
    sc = load_scenario(resolve_scenario("fig4_9"))
    a = simulate(sc, t_final=60, backend="c")
    b = simulate(sc, t_final=60)
    assert a.traj.shape == b.traj.shape and a.settings["backend"] == "c"
    assert np.max(np.abs(a.traj - b.traj)) < 1e-9
    seam = simulate(load_scenario(resolve_scenario("fig4_8_seam")), backend="c", record_every=20)
    ref = simulate(load_scenario(resolve_scenario("fig4_8_seam")), record_every=20)
    assert [e["kind"] for e in seam.events] == [e["kind"] for e in ref.events] == ["contact"]
    assert seam.events[0]["t"] == pytest.approx(ref.events[0]["t"], abs=1.0)
    with pytest.raises(ScenarioError, match="backend must be"):
        simulate(load_scenario(resolve_scenario("fig5_3_i")), backend="fortran")
    # Eq. (4.8) with immobile robots, a boundary schedule (one library per boundary), the
    # second-order Eq. (5.3) with a path graph, and the hybrid controller's switches
    for name in ("fig4_10", "fig4_11", "fig5_3_iv", "fig5_4a", "fig4_14"):
        s = load_scenario(resolve_scenario(name))
        tf = 3.0 if s.controller.law == "5.3" else 60.0
        x = simulate(s, backend="c", record_every=1, t_final=tf)
        y = simulate(s, backend="casadi", record_every=1, t_final=tf)
        assert x.traj.shape == y.traj.shape and np.max(np.abs(x.traj - y.traj)) < 1e-9, name
        assert [(e["kind"], e["robots"]) for e in x.events] == [
            (e["kind"], e["robots"]) for e in y.events
        ], name


def test_cvodes_agrees_with_rk4_on_the_smooth_second_order_field() -> None:
    import copy
    import tomllib

    d = tomllib.loads(Path(resolve_scenario("fig5_3_iv")).read_text())
    a = simulate(scenario_from_dict(d), t_final=1.0, record_every=5)
    d2 = copy.deepcopy(d)
    d2["simulation"]["integrator"] = "cvodes"
    b = simulate(scenario_from_dict(d2), t_final=1.0, record_every=5)
    assert a.traj.shape == b.traj.shape and not b.events
    assert 0 < np.max(np.abs(a.traj[-1] - b.traj[-1])) < 1e-5
    d3 = tomllib.loads(Path(resolve_scenario("fig4_9")).read_text())
    d3["simulation"]["integrator"] = "cvodes"
    with pytest.raises(ScenarioError, match="CVODES"):
        simulate(scenario_from_dict(d3))


def test_c_backend_reports_progress_and_threads_do_not_change_results(monkeypatch) -> None:
    """#21: the c backend's progress moves (chunked stepping), and the thread count is a
    speed setting only: one and two threads give the same trajectory bit for bit."""
    from shapeverify.scenario import load_scenario, resolve_scenario
    from shapeverify.sim.simulate import simulate

    sc = load_scenario(resolve_scenario("fig4_8"))
    seen: list[float] = []
    a = simulate(sc, t_final=20, backend="c", progress=seen.append, threads=1)
    assert len(seen) >= 4 and seen == sorted(seen) and seen[-1] == 1.0
    from shapeverify.sim import fastsim

    monkeypatch.setattr(fastsim, "PAR_MIN", 1)  # two threads even for 20 robots
    b = simulate(sc, t_final=20, backend="c", threads=2)
    assert (a.traj == b.traj).all()


@pytest.mark.parametrize("backend", ["casadi", "c"])
def test_energy_is_eq_5_8_with_the_pair_potentials_and_decreases(backend) -> None:
    """E of Eq. (5.8), each edge once, includes Σ g_ij of Eq. (5.5) over the path graph
    (so it exceeds Σ f + ½vᵀv) and is non-increasing (Ė = −c vᵀv), on both backends."""
    from shapeverify.sim.team import energy_function

    sc = load_scenario(resolve_scenario("fig5_3_iii"))
    res = simulate(sc, record_every=10, t_final=6.0, backend=backend)
    E = np.array(res.metrics["E"])
    assert np.all(np.diff(E) <= 1e-9 * max(1.0, E[0]))
    P0 = res.traj[0]
    g = np.asarray(sc.build_boundary().gamma_numeric()(P0[:, 0], P0[:, 1]))
    bare = float(np.sum(g**2))
    assert E[0] > bare + 1e-6  # the 39 edge potentials 1/(Δ − ρ)^4 at ρ = 5.0
    efn = energy_function(sc, len(P0))
    assert efn is not None and efn(P0, np.zeros_like(P0), g) == pytest.approx(E[0], rel=1e-9)


def test_run_figure_marks_failed_robots_contacts_and_has_a_legend() -> None:
    """#23: the trajectory panel has a legend for every marker and line, failed robots drawn
    as grey disks and a contact marked where and when it happened (Fig. 4.10 as printed)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shapeverify.reports.sim_plots import run_figure
    from shapeverify.scenario import load_scenario, resolve_scenario

    sc = load_scenario(resolve_scenario("fig4_10"))
    res = simulate(sc, t_final=150, backend="c")
    assert any(e["kind"] == "contact" for e in res.events)
    fig = run_figure(res, sc)
    ax = fig.axes[0]
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"∂S", "trajectory", "start", "failed robot", "contact"} <= set(labels)
    assert any(t.get_text().startswith("contact t = ") for t in ax.texts)
    assert fig.axes[-1].get_xlabel().startswith("t")
    plt.close(fig)


def test_team_integrator_shares_each_robots_phi_and_key(tmp_path: Path) -> None:
    """#21: for Eqs. (4.3)/(4.8) and Fig. 4.13 (as data) the C team integrator evaluates φ
    and the θ key once per robot and RK4 stage (the controller's keyed entry, built only
    with TEAM_DEFINES: the embedded controller is unchanged) and gathers them for the
    neighbours (after the hybrid law's switch, φ̂ of a neighbour depends on the evaluating
    robot's latch and is evaluated per slot); Eq. (5.3) has no φ and no keyed entry.  The
    c backend still agrees with CasADi (test above)."""
    from shapeverify.sim import fastsim

    assert fastsim.TEAM_DEFINES == (f"-D{fastsim.TEAM_NAME.upper()}_TEAM_KEYED",)
    cases = (("fig4_9", True), ("fig4_10", True), ("fig4_14", True), ("fig5_3_iv", False))
    for name, keyed in cases:
        out = tmp_path / name
        out.mkdir()
        fastsim.write_team_sources(load_scenario(resolve_scenario(name)), 8, out)
        team = (out / "team.c").read_text()
        assert ("team_law_control_keyed(" in team) is keyed
        assert ("#ifdef TEAM_LAW_TEAM_KEYED" in (out / "team_law.c").read_text()) is keyed


def test_one_outcome_a_contact_is_never_converged() -> None:
    """#38: the run's status is decided once (SimResult.outcome): fig4_10 stops on a
    contact, and every surface says so — never 'converged', and the least d_ij is the
    contact's."""
    from shapeverify.reports.vehicles import summarise
    from shapeverify.sim.simulate import simulate as run

    sc = load_scenario(resolve_scenario("fig4_10"))
    res = run(sc, record_every=10)
    oc = res.outcome()
    assert oc.status == "contact" and oc.converged_at is None
    assert oc.describe().startswith("contact at t = ")
    assert oc.min_separation <= 0 < min(res.metrics["min_gap"])
    assert res.to_json()["outcome"]["summary"] == oc.describe()
    row = summarise(res, float(sc.robots.radius))
    assert row["status"] == "contact" and row["converged_at"] is None
    assert row["min_separation"] == oc.min_separation
