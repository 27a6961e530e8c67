"""#19: every built-in law of the seed, with every option a shipped scenario runs it with,
is a composition of the documented user-law terms — :func:`shapeverify.laws_as_data.as_data`
writes it as data, and the data form reproduces the built-in law."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.codegen.backends.c import toolchain as tc
from shapeverify.codegen.emit import generate
from shapeverify.laws_as_data import as_data, as_data_toml, data_form
from shapeverify.scenario import (
    load_scenario,
    resolve_scenario,
    scenario_from_dict,
    shipped_scenarios,
)
from shapeverify.sim.simulate import simulate

BUILT_IN = [
    n for n in shipped_scenarios() if load_scenario(resolve_scenario(n)).controller.law != "user"
]


def test_every_built_in_law_is_covered() -> None:
    laws = {load_scenario(resolve_scenario(n)).controller.law for n in BUILT_IN}
    assert laws == {"4.3", "4.8", "hybrid", "5.3"} and len(BUILT_IN) >= 19


@pytest.mark.parametrize("name", BUILT_IN)
def test_the_data_form_reproduces_the_built_in_law(name: str) -> None:
    """Same trajectories (to 1e-12; most are bit for bit) and the same events, on the
    CasADi backend, over the first 30 s (first order) or 2 s (Eq. (5.3))."""
    sc = load_scenario(resolve_scenario(name))
    data = as_data(sc)
    assert data.controller.law == "user" and data.controller.user is not None
    T = 2.0 if sc.controller.law == "5.3" else 30.0
    a = simulate(sc, t_final=T, backend="casadi")
    b = simulate(data, t_final=T, backend="casadi")
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-12
    assert [(e["kind"], e["t"]) for e in a.events] == [(e["kind"], e["t"]) for e in b.events]


@pytest.mark.parametrize("name", BUILT_IN)
def test_the_data_form_is_a_scenario_file_that_reads_back(name: str, tmp_path: Path) -> None:
    sc = load_scenario(resolve_scenario(name))
    f = tmp_path / "law.toml"
    f.write_text(as_data_toml(sc))
    assert load_scenario(f).model_dump() == as_data(sc).model_dump()


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize(
    "name", ["fig4_9", "fig4_10_corrected", "fig4_14_psi_literal", "fig5_3_iv"]
)
def test_the_data_forms_generate_c_that_passes_its_round_trip(name: str, tmp_path: Path) -> None:
    """Eq. (4.3), Eq. (4.8) with the active vorticity, the hybrid law with the printed ψ̂
    orientation and Eq. (5.3) with both potentials: each data form's C passes its golden
    round trip (double precision, RK4 step)."""
    data = as_data(load_scenario(resolve_scenario(name)))
    g = generate(data, tmp_path / "c", precision="double", step="rk4")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]


def test_scenario_as_data_writes_the_file(tmp_path: Path) -> None:
    runner = CliRunner()
    r = runner.invoke(app, ["scenario", "as-data", "fig4_8", "-o", str(tmp_path)])
    assert r.exit_code == 0, r.output
    out = tmp_path / "fig4_8_as_data.toml"
    text = out.read_text()
    assert text.startswith("# fig4_8's built-in law") and 'law = "user"' in text
    assert load_scenario(out).controller.user.sums == {
        "N": "-below_j/d_ij**2",
        "T": "-ahead_ccw_j/d_ij**2",
    }
    r = runner.invoke(app, ["scenario", "check", str(out)])
    assert r.exit_code == 0 and "sum N = Σ_j -below_j/d_ij**2" in r.output
    r = runner.invoke(app, ["scenario", "as-data", str(out), "-o", str(tmp_path)])
    assert r.exit_code != 0 and "already has a user law" in r.output


@pytest.mark.parametrize(
    "name",
    [
        "fig4_8", "fig4_8_seam", "fig4_9", "fig4_10", "fig4_10_corrected", "fig4_14",
        "fig4_14_psi_literal",
    ],
)  # fmt: skip
def test_the_data_forms_c_kernels_compute_the_built_in_laws_u(name: str) -> None:
    """What the generated C computes (the kernels' composed reference, saturations
    included) for a seed law — cut from its data form — is the u of the law composed by
    hand from the same model terms (tests/builtin_oracle.py, the per-law kernels the C
    was generated from before) at generic states: half of them straddling θ = 0, where
    the printed and the circular order differ, with immobile neighbours, and (hybrid) in
    either mode."""
    import math

    from builtin_oracle import oracle_kernels

    from shapeverify.codegen.emit import kernels_for

    sc = load_scenario(resolve_scenario(name))
    K = 8
    ks1, ks2 = oracle_kernels(sc), kernels_for(sc)
    assert ks2.law == "user" and ks1.law == sc.controller.law
    ref1, ref2 = ks1.reference(K), ks2.reference(K)
    p1 = [prm.default for prm in ks1.params]
    p2 = [prm.default for prm in ks2.params]
    r = float(sc.robots.radius)
    cx, cy = (float(c) for c in sc.build_boundary().center)
    rng = np.random.default_rng(7)
    checked = 0
    for k in range(60):
        if k % 2:  # near the seam θ = 0, neighbours on both sides of it
            q = np.array([cx + rng.uniform(22, 30), cy + rng.uniform(-1, 1)])
        else:
            q = rng.uniform(-30, 30, 2)
        ang = rng.uniform(0, 2 * math.pi, K)
        dist = rng.uniform(2 * r + 0.3, 2 * r + 5, K)
        Qx, Qy = q[0] + dist * np.cos(ang), q[1] + dist * np.sin(ang)
        flags = np.where(rng.uniform(size=K) < 0.8, 1.0, 0.0)
        flags = flags + np.where((flags > 0) & (rng.uniform(size=K) < 0.3), 2.0, 0.0)
        s = [*q, 0.0, 0.0]
        if ks1.switching:  # mode 1 about a failed robot at a boundary point, or mode 0
            s += [float(k % 3 == 0), cx, cy + 21.5, r]
        u1 = np.asarray(ref1(s, Qx, Qy, np.full(K, r), flags, p1)).ravel()
        u2 = np.asarray(ref2(s, Qx, Qy, np.full(K, r), flags, p2)).ravel()
        if not (np.isfinite(u1).all() and np.isfinite(u2).all()):
            continue
        assert np.allclose(u1, u2, rtol=1e-9, atol=1e-12), (k, q, u1, u2)
        checked += 1
    assert checked >= 50


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("name", ["fig4_8", "fig4_8_seam", "fig4_10", "fig4_14"])
def test_first_order_data_forms_run_the_keyed_team_entry(name: str) -> None:
    """A first-order user law gets the team integrator's keyed entry, as the built-in
    laws do: each robot's φ and θ key once per RK4 stage in a record that its neighbours'
    sum and pair kernels read (sums_k, pair_k), instead of recomputing them per neighbour
    slot.  The C backend's trajectories of the data form equal the built-in law's (to
    1e-12; bit for bit for fig4_8 and fig4_14 here).  Second-order laws and graph terms
    keep the neighbour structs."""
    from shapeverify.codegen.emit import kernels_for

    sc = load_scenario(resolve_scenario(name))
    data = as_data(sc)
    assert kernels_for(data).keyed
    a = simulate(sc, t_final=100, backend="c")
    b = simulate(data, t_final=100, backend="c")
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-12
    assert not kernels_for(as_data(load_scenario(resolve_scenario("fig5_3_iv")))).keyed


@pytest.mark.parametrize("name", BUILT_IN)
def test_the_simulator_runs_the_data_form(name: str) -> None:
    """One evaluator for every law: a built-in law is simulated (and re-integrated by the
    dynamic claims) as its data form — the same terms :func:`as_data` writes."""
    from shapeverify.sim.teams import TeamUser, team_for

    sc = load_scenario(resolve_scenario(name))
    b = sc.build_boundary()
    team = team_for(sc, b, 8)
    assert isinstance(team, TeamUser)
    u = as_data(sc).controller.user
    assert (team.law.field_text, team.law.pair_text) == (tuple(u.field), tuple(u.pair))
    assert team.law.sums == tuple(u.sums.items())


@pytest.mark.parametrize("graph", ["none", "proximity"])
def test_eq_5_5_without_a_desired_graph_is_refused(graph: str) -> None:
    """Eq. (5.5) keeps G^d's edges: 'none' was read as the path and 'proximity' as no graph
    at all; both are now a clear error (and the data form could not be written)."""
    import tomllib

    from shapeverify.errors import ScenarioError
    from shapeverify.scenario import scenario_from_dict

    d = tomllib.loads(Path(resolve_scenario("fig5_3_iv")).read_text())
    d["controller"]["graph"] = graph
    with pytest.raises(ScenarioError, match="desired graph G\\^d's edges: set graph = 'path'"):
        scenario_from_dict(d)


def test_a_user_field_term_is_cut_like_the_built_in_laws(tmp_path) -> None:
    """F of Eq. (4.3) as data is evaluated as the built-in law is: σ₋ of the sums first
    (``sumf``), the fields at the robot (``own``), then u (``self``) — the same expression
    (the golden vectors compare the composition with the law), and the team integrator's
    keyed entry reads the fields from the robot's record instead of evaluating them again."""
    import sympy as sp

    from shapeverify.codegen.emit import generate, kernels_for
    from shapeverify.codegen.kernels import _sum_factors

    N, T, t1, t2, k, gx, cx = sp.symbols("N T t1 t2 k gx cx")
    F = k * (-gx / (1 + sp.exp(t1 * (N + t2))) - cx * sp.exp(-T))
    rewritten, factors = _sum_factors([F], {N, T}, {t1, t2, k})
    assert len(factors) == 2 and not rewritten[0].free_symbols & {N, T}
    assert sp.simplify(rewritten[0].xreplace(dict(factors)) - F) == 0

    data = as_data(load_scenario(resolve_scenario("fig4_9")))
    ks = kernels_for(data)
    # φ and the key once for the robot and once per neighbour slot (phikey), the sums
    # kernel taking them (sums_k), as the built-in law's phikey and pair
    assert {"sumf", "own", "self", "sums_k", "phikey"} <= set(ks.kernels)
    assert "sums" not in ks.kernels
    assert ks.options["user_own"] == ["phi_x", "phi_y", "curl_x", "curl_y"]
    assert ks.options["user_own_in_field"] and ks.options["user_factors"] == 2
    g = generate(data, tmp_path / "c", precision="double", K=8, golden=False)
    code = (g.out_dir / f"{g.name}.c").read_text()
    body = code[code.index(f"int {g.name}_control(") : code.index(f"int {g.name}_control_keyed(")]
    keyed = code[code.index(f"int {g.name}_control_keyed(") :]
    assert body.index("_k_phikey(s->x, s->y") < body.index("_k_phikey(nb[k].x, nb[k].y")
    assert body.index("_k_sums_k(") < body.index("_k_sumf(") < body.index("_k_own(")
    assert body.index("_k_own(") < body.index("_k_self(")
    assert "_k_own(" not in keyed and "o_phi_x = field[0];" in keyed


@pytest.mark.parametrize("name", ["fig5_3_iv", "fig5_4a"])
def test_eq_5_3_cut_from_its_data_form_is_the_hand_composed_law(name: str) -> None:
    """Eq. (5.3) (damping, Eq. (5.4) over sensed and Eq. (5.5) over desired-graph
    neighbours) as the C computes it from its data form equals the hand-composed oracle
    at states where neither the oracle's clip (|u| ≤ 1e6) nor its clamp (ρ ≤ Δ − D_MIN)
    acts, the only places the two differ (there the data form returns EDOMAIN or the
    large u itself)."""
    from builtin_oracle import oracle_kernels

    from shapeverify.codegen.emit import kernels_for

    sc = load_scenario(resolve_scenario(name))
    K = 6
    ks1, ks2 = oracle_kernels(sc), kernels_for(sc)
    ref1, ref2 = ks1.reference(K), ks2.reference(K)
    p1 = [prm.default for prm in ks1.params]
    p2 = [prm.default for prm in ks2.params]
    Delta = float(sc.controller.Delta)
    rng = np.random.default_rng(53)
    checked = 0
    for _ in range(80):
        q, v = rng.uniform(-15, 15, 2), rng.normal(0, 1, 2)
        ang = rng.uniform(0, 2 * np.pi, K)
        dist = rng.uniform(0.6, 0.95 * Delta, K)
        Qx, Qy = q[0] + dist * np.cos(ang), q[1] + dist * np.sin(ang)
        flags = np.where(rng.uniform(size=K) < 0.7, 1.0, 0.0) + 4.0 * (rng.uniform(size=K) < 0.4)
        s = [*q, *v]
        u1 = np.asarray(ref1(s, Qx, Qy, np.zeros(K), flags, p1)).ravel()
        u2 = np.asarray(ref2(s, Qx, Qy, np.zeros(K), flags, p2)).ravel()
        assert np.isfinite(u2).all() and np.abs(u1).max() < 1e6
        assert np.allclose(u1, u2, rtol=1e-9, atol=1e-12), (q, u1, u2)
        checked += 1
    assert checked == 80


def test_the_ledger_states_prop_4_3_4_about_the_data_form() -> None:
    """Prop. 4.3.4's claims take u_i from fig4_8's data form (the law the simulators and the
    C run) by the recorded substitution k σ₋(S) ↦ F_S(S): u = −∇φ f(N) − ∇×ψ g(T), the
    form the seed prints; a law without that structure is refused, not rewritten."""
    import sympy as sp

    from shapeverify.laws_as_data import abstract_priorities
    from shapeverify.proofs import ch4_stability

    f, g = sp.Function("f"), sp.Function("g")
    F, ph = abstract_priorities(load_scenario(resolve_scenario("fig4_8")), {"N": f, "T": g})
    for k, a in enumerate("xy"):
        want = -ph[f"phi_{a}"] * f(ph["N"]) - ph[f"curl_{a}"] * g(ph["T"])
        assert sp.expand(F[k] - want) == 0
    gphi, cpsi = sp.Matrix(sp.symbols("a b")), sp.Matrix(sp.symbols("c d"))
    Ni, Ti = sp.symbols("N_1 T_1")
    u = ch4_stability.law_rates(gphi, cpsi, Ni, Ti)
    assert sp.expand(u - (-gphi * ch4_stability.f(Ni) - cpsi * ch4_stability.g(Ti))) == sp.zeros(
        2, 1
    )
    claims = {c.id: c for c in ch4_stability.claims()}
    assert ch4_stability.RATES_FROM in claims["4.3.4/Vdot/star/N=3"].assumptions
    with pytest.raises(ValueError, match="not k times a combination of σ"):
        abstract_priorities(load_scenario(resolve_scenario("fig5_3_iv")), {"N": f})
    with pytest.raises(ValueError, match="no σ\\(A, t1, t2\\)"):  # A is a sum, not in F
        abstract_priorities(load_scenario(resolve_scenario("fig4_10")), {"N": f, "A": g})


def test_the_ledger_states_prop_5_3_2_about_the_data_form() -> None:
    """Sec. 5.3's claims take −∇f − c v from fig5_3_iv's data form (at γ ↦ S(q_i), f = γ²)
    and add the pair terms over arbitrary g_ij: the field equals −∇(S²) − c v exactly."""
    import sympy as sp

    from shapeverify.proofs import ch5_analysis

    q, v = ch5_analysis.robot(1), ch5_analysis.velocity(1)
    u = ch5_analysis.field_rates(q, v)
    f = ch5_analysis.S(*q) ** 2
    for k in (0, 1):
        assert sp.expand(u[k] - (-sp.diff(f, q[k]) - ch5_analysis.c * v[k])) == 0
    claims = {c.id: c for c in ch5_analysis.claims()}
    assert ch5_analysis.RATES_FROM in claims["5.3.2/Edot/N=2"].assumptions


def test_the_running_laws_pair_terms_are_minus_grad_g_and_a_wrong_one_is_refuted() -> None:
    """#19: the claims over arbitrary g_ij reach the law that runs through identities
    P = −∇_i g(‖q_i − q_j‖) for every shipped Eq. (5.3) scenario with pair terms (proved
    exactly); the same construction refutes a pair term with the wrong exponent."""
    from shapeverify.engine import Verdict, verify
    from shapeverify.proofs import ch5_analysis, ch5_pair_instances

    cl = ch5_pair_instances.pair_term_claims()
    # fig5_3_iv has both terms, the other four one each; x and y components
    assert len(cl) == 2 * (len(ch5_pair_instances.PAIR_SCENARIOS) + 1)
    assert {c.id for c in cl} <= {c.id for c in ch5_analysis.claims()}
    assert all(verify(c).verdict is Verdict.PROVED for c in cl)

    d = data_form(load_scenario(resolve_scenario("fig5_3_ii"))).model_dump(
        mode="json", exclude_none=True
    )
    d["controller"]["user"]["pair"] = [f"4*({a} - {a}_j)/rho**5" for a in ("x", "y")]
    wrong = scenario_from_dict(d).user_law()
    res = verify(ch5_pair_instances.pair_identities("wrong", wrong, "pair", "5.4", 4)[0])
    assert res.verdict is Verdict.REFUTED


def test_the_running_vorticity_terms_keep_d_ij_and_a_radial_one_is_refuted() -> None:
    """#19: Prop. 4.3.1's step (q_i − q_j) ⟂ ∇_i × β_j reaches the Eq. (4.8) laws that run:
    each shipped scenario's data-form pair term is proved perpendicular to q_i − q_j; with
    β0 as printed, and with a user pair term that has a radial part, the same claim is
    REFUTED with a replayable point."""
    from shapeverify.engine import Verdict, verify
    from shapeverify.proofs import ch4_vorticity_instances as vi
    from shapeverify.proofs import ledger

    cl = vi.claims()
    assert len(cl) == len(vi.VORTICITY_SCENARIOS) + 1
    assert {c.id for c in cl} <= {c.id for c in ledger.all_claims()}
    res = {c.id: verify(c) for c in cl}
    printed = "4.3.1/fig4_10/vorticity-term-keeps-d_ij/beta-printed"
    assert res[printed].verdict is Verdict.REFUTED
    assert res[printed].counterexample is not None
    assert all(r.verdict is Verdict.PROVED for i, r in res.items() if i != printed)

    d = load_scenario(resolve_scenario("fig4_10")).model_dump(mode="json", exclude_none=True)
    d = data_form(scenario_from_dict(d)).model_dump(mode="json", exclude_none=True)
    d["controller"]["user"]["pair"] = [
        f"{e} + immobile_j*({a} - {a}_j)/d_ij"
        for e, a in zip(d["controller"]["user"]["pair"], ("x", "y"), strict=True)
    ]
    radial = vi.perpendicular_claim("radial", scenario_from_dict(d))
    r = verify(radial)
    assert r.verdict is Verdict.REFUTED and r.counterexample is not None
