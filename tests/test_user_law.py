"""A user's own law (``[controller] law = "user"``, #19): validation, the seed's laws written
as user laws, simulation, the C round trip (host, Cortex-M4F, domain errors) and V̇ claims
along it."""

from __future__ import annotations

import copy
import json
import math
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from lawdata import DataLaw

from shapeverify.codegen.backends.c import toolchain as tc
from shapeverify.codegen.emit import generate, kernels_for
from shapeverify.engine import verify
from shapeverify.errors import ClaimError, ScenarioError
from shapeverify.model.boundaries import X, Y
from shapeverify.model.navigation import ShapeModel
from shapeverify.scenario import load_scenario, scenario_from_dict
from shapeverify.sim.simulate import simulate
from shapeverify.user_law_claims import team_law, team_sums

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "user_law.toml"
needs_arm = pytest.mark.skipif(not tc.have(tc.ARM_GCC), reason=tc.INSTALL_HINT)
#: the desired-graph inputs (Ax, Ay, amask, ar) of UserLaw.function with no graph neighbour
_NOGRAPH = (np.zeros(2), np.zeros(2), np.zeros(2), np.ones(2))
#: the switch state (mode, x_f, y_f, r_f) of UserLaw.function before any switch
_Z = np.zeros(4)


def _data() -> dict:
    return tomllib.loads(EXAMPLE.read_text())


def _with(**user) -> dict:
    d = _data()
    d["controller"]["user"].update(user)
    return d


# ------------------------------------------------------------------ validation


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"field": ["-k*phi_x - bogus", "0"]}, "field\\[0\\].*bogus"),
        ({"field": ["-k*vx", "0"]}, "set order = 2"),
        ({"field": ["-k*x_j", "0"]}, "belong in 'pair'"),
        ({"pair": ["__import__('os')", "0"]}, "pair\\[0\\]"),
        ({"params": {"int": 1}}, "C or Python keyword"),
        ({"params": {"phi": 1}}, "a name the law can use"),
        ({"params": {"radius": 1}}, "used by the generated code"),
        # the generated kernels' own arguments and the printer's locals
        ({"params": {"xj": 1}}, "used by the generated code"),
        ({"params": {"imj": 1}}, "used by the generated code"),
        ({"params": {"px": 1}}, "used by the generated code"),
        ({"params": {"gy": 1}}, "used by the generated code"),
        ({"params": {"v_0": 1}}, "used by the generated code"),
        ({"params": {"r_2_5": 1}}, "used by the generated code"),
        # names of <math.h> and errno: a kernel argument pow hides pow(), p->NAN expands
        ({"params": {"pow": 1}}, "C library"),
        ({"params": {"sqrtf": 1}}, "C library"),
        ({"params": {"NAN": 1}}, "C library"),
        ({"params": {"errno": 1}}, "C library"),
        ({"params": {"k-1": 1}}, "use a letter"),
        ({"order": 3}, "order must be 1"),
        ({"max_speed": 0}, "max_speed must be positive"),
    ],
)
def test_bad_user_laws_are_clear_errors(change, message):
    with pytest.raises(ScenarioError, match=message):
        scenario_from_dict(_with(**change), "law.toml")


def test_user_table_and_law_must_agree():
    d = _data()
    del d["controller"]["user"]
    with pytest.raises(ScenarioError, match=r"needs a \[controller.user\] table"):
        scenario_from_dict(d)
    d = _data()
    d["controller"]["law"] = "4.3"
    with pytest.raises(ScenarioError, match="only read with law = 'user'"):
        scenario_from_dict(d)
    d = _with(order=2, field=["-vx", "-vy"])
    d["vehicle"] = {"model": "unicycle", "offset": 0.5, "body_radius": 0.5}
    with pytest.raises(ScenarioError, match="second-order law"):
        scenario_from_dict(d)


# ------------------------------------------------------------------ one model


def test_field_names_are_the_models_expressions():
    sc = load_scenario(EXAMPLE)
    law = sc.user_law()
    m = ShapeModel(sc.build_boundary(), sc.build_workspace())
    k, w = law.param_symbols["k"], law.param_symbols["w"]
    expected = -k * m.grad_phi() - w * m.curl_psi()
    assert (law.field() - expected).applyfunc(lambda e: e.expand()) == expected * 0


def test_eq_5_3_written_as_a_user_law_is_the_seeds_law():
    """Eq. (5.3) with the repulsion of Eq. (5.4) (k1 = 4) as data: −∇f − c v with f = γ², and
    −∇_i g_ij = 4 (q_i − q_j)/ρ⁶ per neighbour; equal to the built-in law = "5.3" (as the
    simulator runs it) to 1e-12."""
    d = _with(
        order=2,
        field=["-2*gamma*gamma_x - c*vx", "-2*gamma*gamma_y - c*vy"],
        pair=["4*(x - x_j)/rho**6", "4*(y - y_j)/rho**6"],
        params={"c": 1.5},
    )
    d["robots"]["sensing_range"] = 5
    law = scenario_from_dict(d).user_law()
    K = 3
    f_user = law.function(K)
    seed = copy.deepcopy(d)
    seed["controller"] = {"law": "5.3", "interaction": "5.4", "k1": 4, "c": 1.5}
    f_seed = DataLaw(scenario_from_dict(seed), K=K, KA=1)
    rng = np.random.default_rng(5)
    for _ in range(20):
        q, v = rng.uniform(-30, 30, 2), rng.uniform(-2, 2, 2)
        Qx, Qy = q[0] + rng.uniform(-4, 4, K), q[1] + rng.uniform(-4, 4, K)
        mask = np.array([1.0, 1.0, 0.0])
        u1 = np.asarray(
            f_user(q, v, Qx, Qy, mask, np.zeros(K), np.ones(K), *_NOGRAPH, 1.0, _Z, [1.5, 0.0])
        )
        u1 = u1.ravel()
        u2 = f_seed(q, Qx, Qy, mask, v=v, rj=np.ones(K), ri=1.0)
        assert np.allclose(u1, u2, rtol=1e-12, atol=1e-12)


def test_generated_kernels_equal_the_simulated_law():
    """The C kernels' reference (saturated distances, projected positions) and the
    simulation's function agree at generic states, neighbours included."""
    sc = load_scenario(EXAMPLE)
    law = sc.user_law()
    K = 4
    ref, sim = kernels_for(sc).reference(K), law.function(K)
    rng = np.random.default_rng(11)
    for _ in range(25):
        q = rng.uniform(-40, 40, 2)
        ang = rng.uniform(0, 2 * math.pi, K)
        dist = rng.uniform(2.5, 5, K)
        Qx, Qy = q[0] + dist * np.cos(ang), q[1] + dist * np.sin(ang)
        flags = np.array([1.0, 1.0, 1.0, 0.0])
        p = [1.0, 40.0, 20.0, 0.5]
        u_ref = np.asarray(ref([*q, 0, 0], Qx, Qy, np.ones(K), flags, p)).ravel()
        u_sim = np.asarray(
            sim(
                q,
                [0, 0],
                Qx,
                Qy,
                flags,
                np.zeros(K),
                np.ones(K),
                *_NOGRAPH,
                1.0,
                _Z,
                law.parameter_vector(),
            )
        ).ravel()
        assert np.allclose(u_ref, u_sim, rtol=1e-10, atol=1e-12)


# ------------------------------------------------------------------ simulation


def test_example_user_law_simulates_safely_and_converges():
    res = simulate(load_scenario(EXAMPLE), t_final=60.0)
    assert not [e for e in res.events if e["kind"] == "contact"]
    assert min(res.metrics["min_gap"]) > 0
    V = res.metrics["V"]
    assert V[-1] < 0.1 * V[0]
    assert res.settings["user_law"]["params"]["k"] == 40


def test_second_order_user_law_and_saturation():
    """order = 2 integrates v̇ = u; max_speed caps ‖u‖ in every recorded command."""
    d = _with(
        order=2,
        field=["-2*gamma*gamma_x - c*vx", "-2*gamma*gamma_y - c*vy"],
        pair=["4*(x - x_j)/rho**6", "4*(y - y_j)/rho**6"],
        params={"c": 1.5},
        max_speed=3,
    )
    d["robots"]["sensing_range"] = 5
    sc = scenario_from_dict(d)
    res = simulate(sc, t_final=10.0)
    assert res.steps > 0 and min(res.metrics["min_gap"]) > 0
    speeds = np.linalg.norm(np.diff(res.traj, axis=0), axis=2) / np.diff(res.t)[:, None]
    assert np.isfinite(speeds).all()
    law = sc.user_law()
    f = law.function(8)
    u = np.asarray(
        f([40, 0], [0, 0], np.full(8, 1e6), np.zeros(8), np.zeros(8), np.zeros(8), np.ones(8),
          *_NOGRAPH, 1.0, _Z,
          law.parameter_vector())
    ).ravel()  # fmt: skip
    assert abs(np.hypot(*u) - 3.0) < 1e-12  # far out, the raw −∇f is much larger than 3


# ------------------------------------------------------------------ C


def test_user_law_c_roundtrip_double_rk4(tmp_path):
    g = generate(load_scenario(EXAMPLE), tmp_path, precision="double", step="rk4")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    assert res["compared"] == res["cases"] and res["worst"] <= 1e-12
    text = (tmp_path / f"{g.name}.c").read_text()
    # the pair kernel takes the robot's and the neighbour's φ and key (phikey, once each)
    assert "_k_pair_k(" in text and "_k_phikey(nb[k].x, nb[k].y" in text and "EDOMAIN" in text


def test_user_law_undefined_state_returns_edomain(tmp_path):
    """A law that divides by x − x_j is undefined at a coincident neighbour: the C returns
    EDOMAIN (−4) with u = 0 there, like the golden reference, and is finite elsewhere."""
    sc = scenario_from_dict(_with(pair=["c/(x - x_j)", "c/(y - y_j)"]))
    g = generate(sc, tmp_path, precision="double", step="rk4")
    edom = [c for c in g.golden.cases if c.rc == -4]
    assert [c.label for c in edom] == ["coincident neighbour"]
    res = tc.host_roundtrip(g, sanitize=shutil.which("gcc") is not None)
    assert res["ok"], res["failures"]


@needs_arm
def test_user_law_float_cortex_m4f(tmp_path):
    g = generate(load_scenario(EXAMPLE), tmp_path, precision="float")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    fp = tc.footprint(g)
    assert fp["double_calls"] == []
    assert 0 < fp["flash"] < 8000 and 0 < fp["stack"] <= 200


# ------------------------------------------------------------------ claims


CLAIMS = """
format = 1
[[claim]]
id = "vdot"
kind = "derivative"
controller = "user"
scenario = "{scenario}"
robots = {robots}
V = "{V}"
relation = "{rel}"
claimed = "{claimed}"
"""


def _circle_law(tmp_path: Path, **user) -> Path:
    return _circle_law_from(tmp_path, _with(**user))


def _circle_law_from(tmp_path: Path, data: dict) -> Path:
    d = copy.deepcopy(data)
    d["boundary"] = {"type": "circle", "radius": 10}
    d["workspace"] = {"R0": 30}
    d["robots"]["layout"] = {"kind": "ring", "r_min": 15, "r_max": 20}
    lines = []

    def emit(prefix: str, table: dict) -> None:
        flat = {k: v for k, v in table.items() if not isinstance(v, dict)}
        lines.append(f"[{prefix}]" if prefix else "")
        for k, v in flat.items():
            lines.append(f"{k} = {_toml(v)}")
        for k, v in table.items():
            if isinstance(v, dict):
                emit(f"{prefix}.{k}" if prefix else k, v)

    lines.append("format = 1")
    for key in ("meta", "boundary", "workspace", "robots", "controller"):
        emit(key, d[key])
    path = tmp_path / "law.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _toml(v: object) -> str:
    if isinstance(v, str):
        return '"' + v + '"'
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


def _check(tmp_path: Path, **kw) -> str:
    from shapeverify.claimfile import load_claims

    f = tmp_path / "claims.toml"
    f.write_text(CLAIMS.format(**{"scenario": "law.toml", "robots": 1, **kw}))
    return verify(load_claims(f)[0], seed=0).verdict.name


def test_vdot_claims_along_a_user_law_are_proved_and_refuted(tmp_path):
    """V̇ along the law that runs: one robot, V = φ, −k∇φ − w∇×ψ gives V̇ = −k‖∇φ‖²
    (PROVED); claiming that the circulation decreases φ too is REFUTED with a point."""
    _circle_law(tmp_path)
    assert _check(tmp_path, V="phi", rel="==", claimed="-k*(phi_x**2 + phi_y**2)") == "PROVED"
    wrong = "-k*(phi_x**2 + phi_y**2) - w*(curl_x**2 + curl_y**2)"
    assert _check(tmp_path, V="phi", rel="==", claimed=wrong) == "REFUTED"


def test_energy_claim_along_a_second_order_user_law(tmp_path):
    """Second order: V = γ² + ½‖v‖² under −2γ∇γ − c v decreases as −c‖v‖² (Sec. 5.3)."""
    _circle_law(
        tmp_path,
        order=2,
        field=["-2*gamma*gamma_x - c*vx", "-2*gamma*gamma_y - c*vy"],
        pair=["0", "0"],
        params={"c": 1.5},
    )
    V = "gamma**2 + (vx**2 + vy**2)/2"
    assert _check(tmp_path, V=V, rel="==", claimed="-c*(vx**2 + vy**2)") == "PROVED"


def test_claim_scenario_must_stay_in_the_claim_folder(tmp_path):
    from shapeverify.claimfile import load_claims

    f = tmp_path / "claims.toml"
    f.write_text(CLAIMS.format(scenario="../x.toml", robots=1, V="phi", rel="<=0", claimed="0"))
    with pytest.raises(ClaimError, match="relative path inside"):
        load_claims(f)
    f.write_text(CLAIMS.format(scenario="/etc/passwd", robots=1, V="phi", rel="<=0", claimed="0"))
    with pytest.raises(ClaimError, match="relative path inside"):
        load_claims(f)


# ------------------------------------------------------------------ falsify


def test_falsify_runs_user_laws_and_finds_a_collision():
    """The same instance under the example law keeps its robots apart; without the pair
    term (field only) robots that reach ∂S together collide, and falsify says so."""
    from shapeverify.campaigns.falsify import run

    d = _data()
    d["simulation"]["t_final"] = 60.0
    d["robots"]["layout"] = {"kind": "random_box", "seed": 1, "box": [30, 34, -4, 4]}
    d["robots"]["count"] = 4
    _, viol = run(copy.deepcopy(d), backend="casadi")
    assert "no_contact" not in {v["property"] for v in viol}
    d["controller"]["user"]["pair"] = ["0", "0"]
    res, viol = run(d, backend="casadi")
    assert "no_contact" in {v["property"] for v in viol}
    assert any(e["kind"] == "contact" for e in res.events)


def test_example_claim_file_builds_its_claims_from_the_example_law():
    from shapeverify.claimfile import load_claims

    claims = load_claims(ROOT / "examples" / "user_law_claims.toml")
    assert [c.id for c in claims] == ["user-vdot-one-robot", "user-vdot-circulation-decreases"]
    assert all("user law of scenario user_law_star" in c.provenance for c in claims)


def test_the_seeds_eq_5_3_written_as_data_reproduces_the_built_in_law() -> None:
    """#19: the seed's laws are compositions of model terms too — Eq. (5.3) of Fig. 5.3
    (ii), written in ``examples/seed_law_53.toml`` as a user law (field −∇γ² − c v, pair
    k1 (q_i − q_j)/ρ^(k1+2) = −∇_i g_ij of Eq. (5.4)), gives the built-in law's
    trajectories to 1e-12 from the same start."""
    from shapeverify.scenario import resolve_scenario

    user = load_scenario(ROOT / "examples" / "seed_law_53.toml")
    seed = load_scenario(resolve_scenario("fig5_3_ii"))
    assert user.controller.law == "user" and seed.controller.law == "5.3"
    a = simulate(seed, t_final=4, backend="casadi")
    b = simulate(user, t_final=4, backend="casadi")
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-12


# ------------------------------------------------------------------ Eq. (4.3) as data

LAW43 = ROOT / "examples" / "seed_law_43.toml"


def test_the_seeds_eq_4_3_written_as_data_reproduces_the_built_in_law() -> None:
    """#19: Eq. (4.3) — σ₋ of neighbour sums N_i, T_i (Eqs. (4.4)–(4.5)) inside the field
    term — written in ``examples/seed_law_43.toml`` as a user law with named neighbour
    sums, gives fig4_8's built-in trajectories from the same start (bit for bit here)."""
    from shapeverify.scenario import resolve_scenario

    user = load_scenario(LAW43)
    seed = load_scenario(resolve_scenario("fig4_8"))
    assert user.controller.law == "user" and dict(user.controller.user.sums) == {
        "N": "-below_j/d_ij**2",
        "T": "-ahead_ccw_j/d_ij**2",
    }
    a = simulate(seed, t_final=150, backend="casadi", record_every=1)
    b = simulate(user, t_final=150, backend="casadi", record_every=1)
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-9


def test_eq_4_3_as_data_generates_the_built_in_controllers_c(tmp_path):
    """The generated C of the data law (a sums kernel, then the field term) passes its own
    golden round trip and computes the built-in Eq. (4.3) controller's u on the same
    inputs (the built-in's golden cases replayed through the data law's reference)."""
    from shapeverify.scenario import resolve_scenario

    user = load_scenario(LAW43)
    g = generate(user, tmp_path / "user", precision="double", step="rk4")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    text = (tmp_path / "user" / f"{g.name}.c").read_text()
    assert "_k_sums_k(" in text and "S_N += s_N;" in text and "S_T += s_T;" in text
    # its pair term is 0: no pair kernel and no second loop over the neighbours
    robot_part = text.split("#ifdef SEED_LAW_43_TEAM_KEYED")[0]  # not the team's keyed entry
    assert "_k_pair" not in text and robot_part.count("for (k = 0; k < n; ++k)") == 2
    seed = load_scenario(resolve_scenario("fig4_8"))
    K = 8
    ref_seed = kernels_for(seed).reference(K)
    ref_user = kernels_for(user).reference(K)
    rng = np.random.default_rng(43)
    checked = 0
    for _ in range(40):
        q = rng.uniform(-40, 40, 2)
        ang = rng.uniform(0, 2 * math.pi, K)
        dist = rng.uniform(4.2, 10, K)
        Qx, Qy = q[0] + dist * np.cos(ang), q[1] + dist * np.sin(ang)
        flags = (rng.uniform(size=K) < 0.8).astype(float)
        r = np.full(K, 2.0)
        # both as data: the parameters (radius, k, t1, t2)
        u1 = np.asarray(ref_seed([*q, 0, 0], Qx, Qy, r, flags, [2, 10, 2, 2])).ravel()
        u2 = np.asarray(ref_user([*q, 0, 0], Qx, Qy, r, flags, [2, 10, 2, 2])).ravel()
        assert np.allclose(u1, u2, rtol=1e-12, atol=1e-12), (q, u1, u2)
        checked += 1
    assert checked == 40


def test_neighbour_sums_are_validated() -> None:
    d = _with(field=["-k*phi_x*sigma_minus(N, 2, 2)", "-k*phi_y*sigma_minus(N, 2, 2)"])
    d["controller"]["user"]["sums"] = {"N": "-below_j/d_ij**2"}
    assert scenario_from_dict(d).user_law().sum_names == ["N"]
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["sums"] = {"k": "1"}
    with pytest.raises(ScenarioError, match="sum name 'k' is also a parameter"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["sums"] = {"N": "N + 1/d_ij"}
    with pytest.raises(ScenarioError, match="used by the field or pair term, not inside a sum"):
        scenario_from_dict(bad)
    bad["controller"]["user"]["sums"] = {"N": "N_without_j + 1/d_ij"}
    with pytest.raises(ScenarioError, match="not inside a sum"):
        scenario_from_dict(bad)
    ok = copy.deepcopy(d)  # a pair term reads the sums, and each sum without neighbour j
    ok["controller"]["user"]["pair"] = ["N*N_without_j*immobile_j/d_ij", "above_j*theta_j"]
    assert scenario_from_dict(ok).user_law().pair().free_symbols >= {
        sp.Symbol("S_N", real=True),
        sp.Symbol("W_N", real=True),
    }
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["params"] = {"k": 1, "N_without_j": 2}
    with pytest.raises(ScenarioError, match="a name the law or the generated C gives"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["field"] = ["below_j", "0"]
    with pytest.raises(ScenarioError, match="named neighbour sum"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["params"] = {"k": 1, "S_N": 2}
    with pytest.raises(ScenarioError, match="has a name the law or the generated C gives"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["sums"] = {"sin": "1"}
    with pytest.raises(ScenarioError, match="is a function"):
        scenario_from_dict(bad)


def test_vdot_claim_along_a_law_with_neighbour_sums(tmp_path):
    """One robot (no neighbours, so N = T = 0): V = φ along −k(∇φ σ₋(N) + ∇×ψ σ₋(T)) has
    V̇ = −k σ₋(0) ‖∇φ‖² (∇φ ⊥ ∇×ψ): PROVED; without the σ₋(0) factor it is REFUTED."""
    d = _with(
        field=[
            "-k*(phi_x*sigma_minus(N, 2, 2) + curl_x*sigma_minus(T, 2, 2))",
            "-k*(phi_y*sigma_minus(N, 2, 2) + curl_y*sigma_minus(T, 2, 2))",
        ],
        pair=["0", "0"],
    )
    d["controller"]["user"]["sums"] = {"N": "-below_j/d_ij**2", "T": "-ahead_ccw_j/d_ij**2"}
    d["controller"]["user"]["params"] = {"k": 3}
    _circle_law_from(tmp_path, d)
    s0 = "1/(1 + exp(-4))"
    good = f"-k*{s0}*(phi_x**2 + phi_y**2)"
    assert _check(tmp_path, V="phi", rel="==", claimed=good) == "PROVED"
    assert _check(tmp_path, V="phi", rel="==", claimed="-k*(phi_x**2 + phi_y**2)") == "REFUTED"


def test_a_claim_names_the_laws_neighbour_sums_and_its_functions(tmp_path):
    """V and claimed may use the law's neighbour sums at each robot (written out over the
    others) and σ₋, σ₊: V̇ = −k σ₋(N) ‖∇φ‖² along Eq. (4.3) as data (one robot: N = 0) is
    PROVED, the same with σ₋(N + 1) REFUTED at a point."""
    d = tomllib.loads(LAW43.read_text())
    d.pop("check", None)
    _circle_law_from(tmp_path, d)
    good = "-k*sigma_minus(N, t1, t2)*(phi_x**2 + phi_y**2)"
    assert _check(tmp_path, V="phi", rel="==", claimed=good) == "PROVED"
    bad = "-k*sigma_minus(N + 1, t1, t2)*(phi_x**2 + phi_y**2)"
    assert _check(tmp_path, V="phi", rel="==", claimed=bad) == "REFUTED"


def test_team_sums_are_the_sums_the_team_law_uses() -> None:
    """The sums a claim names are those inside the team's rates: with 3 robots, each one's
    N is the sum over the two others, and robot 1's rate is its field term at that N."""
    law = load_scenario(LAW43).user_law()
    sums = team_sums(law, 3)
    _, rates, _ = team_law(law, 3)
    P = np.array([[30.0, 2.0], [33.0, 4.0], [29.0, 6.5]])
    env = {sp.Symbol(f"{a}_{i + 1}", real=True): float(P[i, k])
           for i in range(3) for k, a in enumerate("xy")}  # fmt: skip
    env.update({s: v for s, (_, v) in zip(law.param_symbols.values(), law.params, strict=True)})
    env[sp.Symbol("r", positive=True)] = 2.0
    f = law.function(2)
    for i in range(3):
        others = [j for j in range(3) if j != i]
        N = float(sums[i]["N"].xreplace(env).evalf(30))
        d = np.hypot(*(P[others] - P[i]).T) - 4.0
        below = [float(law.model.phi.subs({X: P[j, 0], Y: P[j, 1]})) < float(
            law.model.phi.subs({X: P[i, 0], Y: P[i, 1]})) for j in others]  # fmt: skip
        assert N == pytest.approx(sum(-1 / dd**2 for dd, b in zip(d, below, strict=True) if b))
        u = f(P[i], [0, 0], P[others, 0], P[others, 1], [1.0, 1.0], [0.0, 0.0], [2.0, 2.0],
              *_NOGRAPH, 2.0, _Z, law.parameter_vector())  # fmt: skip
        got = [float(rates[2 * i + k].xreplace(env).evalf(30)) for k in range(2)]
        assert np.allclose(np.asarray(u).ravel(), got, rtol=1e-10)


@needs_arm
def test_eq_4_3_as_data_builds_for_cortex_m4f_like_the_built_in(tmp_path):
    """The same float and footprint checks as the built-in law: single precision only,
    and within 10 % of the built-in Eq. (4.3) controller's flash (measured 2,248 B against
    2,160 B; stack 136 B against 88 B: the sums kernel keeps more values live)."""
    from shapeverify.scenario import resolve_scenario

    fps = []
    for i, sc in enumerate((load_scenario(LAW43), load_scenario(resolve_scenario("fig4_8")))):
        g = generate(sc, tmp_path / str(i), precision="float", target="cortex-m4f")
        assert tc.host_roundtrip(g)["ok"]
        fps.append(tc.footprint(g))
    assert fps[0]["double_calls"] == [] == fps[1]["double_calls"]
    assert fps[0]["flash"] <= 1.1 * fps[1]["flash"] and fps[0]["stack"] <= 200


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize(
    ("example", "t_final"),
    [("seed_law_43.toml", 100.0), ("user_law.toml", 30.0), ("seed_law_53.toml", 3.0)],
)
def test_user_laws_run_on_the_c_team_backend_as_on_casadi(example: str, t_final: float):
    """The c backend integrates a user law with its own generated controller (first order
    with neighbour sums, first order, second order): the same trajectory as the CasADi
    translation (measured 1e-14), and the law recorded in the settings."""
    sc = load_scenario(ROOT / "examples" / example)
    a = simulate(sc, t_final=t_final, backend="c", record_every=1)
    b = simulate(sc, t_final=t_final, backend="casadi", record_every=1)
    assert a.settings["backend"] == "c" and b.settings["backend"] == "casadi"
    assert a.traj.shape == b.traj.shape and not a.events and not b.events
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-9
    assert a.settings["user_law"] == b.settings["user_law"]


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
def test_an_undefined_user_law_stops_both_backends_alike():
    """c/(x − x_j) is undefined for two robots at the same x: the C controller returns
    _EDOMAIN, which the team integrator turns into a NaN rate (not u = 0), so the c
    backend stops with a non-finite state at t = 0 exactly like the CasADi backend."""
    d = _with(pair=["c/(x - x_j)", "c/(y - y_j)"])
    d["robots"]["count"] = 2
    d["robots"].pop("layout", None)
    d["robots"]["positions"] = [[30.0, 0.0], [30.0, 3.0]]
    sc = scenario_from_dict(d)
    for backend in ("c", "casadi"):
        r = simulate(sc, t_final=5, backend=backend, record_every=1)
        assert [(e["kind"], e["t"]) for e in r.events] == [("non-finite state", 0.0)], backend
        assert r.traj.shape == (1, 2, 2)


# ------------------------------------------------------------------ Eq. (4.8) as data

LAW48 = ROOT / "examples" / "seed_law_48.toml"


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("backend", ["casadi", "c"])
def test_the_seeds_eq_4_8_written_as_data_reproduces_the_built_in_law(backend: str) -> None:
    """#19: Eq. (4.8) — the vorticity term around immobile neighbours, with N̄_i summed over
    the *other* neighbours (``A_without_j``), β_j's curl (``curl_beta_x/_y``), σ₊ and
    immobile_j — written in ``examples/seed_law_48.toml`` gives fig4_10's built-in
    trajectories on both backends, up to the same contact (the ledger's counterexample to
    Prop. 4.3.1) at the same time between the same robots."""
    from shapeverify.scenario import resolve_scenario

    user = load_scenario(LAW48)
    seed = load_scenario(resolve_scenario("fig4_10"))
    assert user.controller.law == "user" and [f.index for f in user.failed] == [0, 1, 2]
    a = simulate(seed, t_final=150, backend=backend)
    b = simulate(user, t_final=150, backend=backend)
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-9
    ca_, cb_ = ([e for e in r.events if e["kind"] == "contact"] for r in (a, b))
    assert len(ca_) == len(cb_) == 1
    assert ca_[0]["robots"] == cb_[0]["robots"] and ca_[0]["t"] == cb_[0]["t"]
    assert float(np.abs(b.traj[:, :3] - b.traj[0, :3]).max()) == 0.0  # the failed stay put


def test_an_immobile_neighbour_term_is_zero_for_a_mobile_one() -> None:
    """immobile_j is a select: immobile_j · P is 0 for a mobile neighbour even where P is
    undefined (coincident robots), in the simulated function as in the kernels."""
    law = load_scenario(LAW48).user_law()
    f = law.function(1)
    q = [28.07, 24.57]
    p = law.parameter_vector()
    u_mobile = np.asarray(f(q, [0, 0], [q[0]], [q[1]], [1.0], [0.0], [2.0], *_NOGRAPH, 2.0, _Z, p))
    u_mobile = u_mobile.ravel()
    u_alone = np.asarray(f(q, [0, 0], [q[0]], [q[1]], [0.0], [0.0], [2.0], *_NOGRAPH, 2.0, _Z, p))
    u_alone = u_alone.ravel()
    assert np.isfinite(u_mobile).all() and np.allclose(u_mobile, u_alone, rtol=1e-15)
    u_imm = np.asarray(f(q, [0, 0], [q[0]], [q[1]], [1.0], [1.0], [2.0], *_NOGRAPH, 2.0, _Z, p))
    u_imm = u_imm.ravel()
    assert not np.isfinite(u_imm).all()  # ∇_i d_ij is 0/0 there: undefined, not 0


def test_team_law_of_eq_4_8_as_data_equals_the_simulated_function() -> None:
    """The claims' symbolic team (sums written out, A_without_j over the others but j,
    immobile robots with zero rates) equals the CasADi function the simulator integrates,
    at a configuration where all three robots sense each other."""
    law = load_scenario(LAW48).user_law()
    states, rates, _ = team_law(law, 3, immobile=[2])
    P = np.array([[30.0, 2.0], [33.5, 4.0], [31.5, 6.5]])
    pv = {s: v for s, (_, v) in zip(law.param_symbols.values(), law.params, strict=True)}
    env = {**{s: float(x) for s, x in zip(states, P.ravel(), strict=True)}, **pv}
    env[sp.Symbol("r", positive=True)] = 0.5
    got = np.array([float(r.xreplace(env).evalf(30)) for r in rates]).reshape(3, 2)
    assert np.all(got[2] == 0.0)
    f = law.function(2)
    for i in range(2):
        others = [j for j in range(3) if j != i]
        u = f(P[i], [0, 0], P[others, 0], P[others, 1], [1.0, 1.0],
              [float(j == 2) for j in others], [0.5, 0.5], *_NOGRAPH, 0.5, _Z,
              law.parameter_vector())  # fmt: skip
        assert np.allclose(np.asarray(u).ravel(), got[i], rtol=1e-10, atol=1e-12)


def test_eq_4_8_as_data_generates_c_that_passes_its_round_trip(tmp_path):
    """Its generated C (three sums, one of them kept per slot for A_without_j, the pair
    term reading the sums and the immobile flag) passes the double-precision golden round
    trip, RK4 step included."""
    g = generate(load_scenario(LAW48), tmp_path / "user", precision="double", step="rk4")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    text = (tmp_path / "user" / f"{g.name}.c").read_text()
    assert "sh_A[k] = s_A;" in text and "W_A += sh_A[m];" in text and "sh_N" not in text


@needs_arm
def test_eq_4_8_as_data_builds_for_cortex_m4f_like_the_built_in(tmp_path):
    """Single precision only, and within 10 % of fig4_10's flash; fig4_10's own data form
    within 1 % of the hand-composed Eq. (4.8) controller the C was generated from before
    the data forms (5,928 B; measured 5,928 B, with ahead_ccw_j read from the θ keys)."""
    from shapeverify.scenario import resolve_scenario

    fps = []
    for i, sc in enumerate((load_scenario(LAW48), load_scenario(resolve_scenario("fig4_10")))):
        g = generate(sc, tmp_path / str(i), precision="float", target="cortex-m4f")
        assert tc.host_roundtrip(g)["ok"]
        fps.append(tc.footprint(g))
    assert fps[0]["double_calls"] == [] == fps[1]["double_calls"]
    assert fps[0]["flash"] <= 1.1 * fps[1]["flash"]
    assert fps[1]["flash"] <= 1.01 * 5928, fps[1]


# ------------------------------------------------------------------ Eq. (5.5) as data

LAW55 = ROOT / "examples" / "seed_law_55.toml"


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("backend", ["casadi", "c"])
def test_the_seeds_eq_5_5_written_as_data_reproduces_the_built_in_law(backend: str) -> None:
    """#19: Eq. (5.3) with the proximity maintenance of Eq. (5.5) over the desired path
    graph — a graph pair term summed over the linked neighbours, sensed or not — written in
    ``examples/seed_law_55.toml`` gives fig5_3_iii's built-in trajectories on both
    backends."""
    from shapeverify.scenario import resolve_scenario

    user = load_scenario(LAW55)
    seed = load_scenario(resolve_scenario("fig5_3_iii"))
    assert user.controller.graph == "path" and user.user_law().has_graph_pair
    a = simulate(seed, t_final=4, backend=backend)
    b = simulate(user, t_final=4, backend=backend)
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-12
    # and the graph term moves the team: without it, the trajectories differ
    d = tomllib.loads(LAW55.read_text())
    d["controller"]["user"].pop("graph_pair")
    c = simulate(scenario_from_dict(d), t_final=4, backend=backend)
    assert float(np.abs(c.traj - b.traj).max()) > 1e-3


def test_a_graph_pair_term_needs_a_desired_graph() -> None:
    d = tomllib.loads(LAW55.read_text())
    d["controller"]["graph"] = "none"
    with pytest.raises(ScenarioError, match="graph_pair sums over the desired graph"):
        scenario_from_dict(d)
    zero = copy.deepcopy(d)  # a term that parses to 0 is no graph term, for both readers
    zero["controller"]["user"]["graph_pair"] = ["0*x_j", "0"]
    sc0 = scenario_from_dict(zero)
    assert not sc0.controller.user.has_graph_pair and not sc0.user_law().has_graph_pair
    d["controller"]["graph"] = [[0, 1], [1, 2]]  # an edge list is a desired graph too
    assert scenario_from_dict(d).user_law().has_graph_pair
    d["controller"]["user"]["graph_pair"] = ["N + x_j", "0"]
    d["controller"]["user"]["sums"] = {"N": "1/d_ij"}
    with pytest.raises(ScenarioError, match=r"graph_pair.*not inside a sum or the graph pair"):
        scenario_from_dict(d)


def test_team_law_of_eq_5_5_as_data_equals_the_simulated_function() -> None:
    """The claims' team sums the graph pair term over the path 0–1–2 (robot 1 has two
    linked neighbours, the ends one), as the simulator's function does over graph slots."""
    law = load_scenario(LAW55).user_law()
    states, rates, _ = team_law(law, 3)
    P = np.array([[30.0, 2.0], [36.0, 4.0], [41.5, 6.5]])
    V = np.array([[0.1, -0.2], [0.0, 0.3], [-0.4, 0.1]])
    pv = {s: v for s, (_, v) in zip(law.param_symbols.values(), law.params, strict=True)}
    env = {**{s: float(x) for s, x in zip(states, [*P.ravel(), *V.ravel()], strict=True)}, **pv}
    env[sp.Symbol("r", positive=True)] = 0.5
    got = np.array([float(r.xreplace(env).evalf(30)) for r in rates[6:]]).reshape(3, 2)
    f = law.function(1)
    far = ([1e6], [1e6], [0.0], [0.0], [0.5])  # no sensed neighbour (the pair term is 0)
    for i, links in enumerate(([1], [0, 2], [1])):
        A = links + [links[0]] * (2 - len(links))
        amask = [1.0] * len(links) + [0.0] * (2 - len(links))
        u = f(P[i], V[i], *far, P[A, 0], P[A, 1], amask, [0.5, 0.5], 0.5, _Z,
              law.parameter_vector())  # fmt: skip
        assert np.allclose(np.asarray(u).ravel(), got[i], rtol=1e-12, atol=1e-14)


def test_eq_5_5_as_data_generates_c_that_passes_its_round_trip(tmp_path):
    """Its generated C sums the graph pair term over the linked slots (a linked-only
    neighbour out of sensing range included in the golden cases) and passes the
    double-precision round trip, RK4 step included."""
    g = generate(load_scenario(LAW55), tmp_path / "user", precision="double", step="rk4")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    text = (tmp_path / "user" / f"{g.name}.c").read_text()
    assert "_k_gpair(" in text and "_NB_LINKED) == 0u" in text and "_k_pair(" not in text
    gold = json.loads((tmp_path / "user" / "golden.json").read_text())
    assert any("linked only" in c["label"] for c in gold["cases"])


# ------------------------------------------------------------------ Fig. 4.13 as data

LAWHY = ROOT / "examples" / "seed_law_hybrid.toml"


@pytest.mark.skipif(shutil.which("gcc") is None, reason="needs gcc")
@pytest.mark.parametrize("backend", ["casadi", "c"])
def test_the_seeds_hybrid_controller_written_as_data_reproduces_the_built_in_law(
    backend: str,
) -> None:
    """#19: Fig. 4.13's hybrid controller — Eq. (4.3) with φ, then, from the first time a
    robot senses a failed neighbour near ∂S, Eq. (4.3) with φ̂, ψ̂ of Eqs. (4.11)–(4.12)
    about it — written in ``examples/seed_law_hybrid.toml`` gives fig4_14's built-in
    trajectories and the same switches (robot, failed robot, time) on both backends."""
    from shapeverify.scenario import resolve_scenario

    user = load_scenario(LAWHY)
    seed = load_scenario(resolve_scenario("fig4_14"))
    assert user.user_law().has_switch and user.user_law().reach == 6.0
    a = simulate(seed, t_final=160, backend=backend)
    b = simulate(user, t_final=160, backend=backend)
    assert a.traj.shape == b.traj.shape
    assert float(np.abs(a.traj - b.traj).max()) <= 1e-9
    sw = [[(e["t"], e["robots"]) for e in r.events if e["kind"] == "switch"] for r in (a, b)]
    assert sw[0] == sw[1] and len(sw[0]) >= 4
    # without the switch the same law never changes its field: the trajectories part
    d = tomllib.loads(LAWHY.read_text())
    d["controller"]["user"].pop("switched")
    c = simulate(scenario_from_dict(d), t_final=160, backend=backend)
    assert not any(e["kind"] == "switch" for e in c.events)
    assert float(np.abs(c.traj - b.traj).max()) > 1e-3


def test_a_switched_user_law_is_validated() -> None:
    d = tomllib.loads(LAWHY.read_text())
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["field"] = ["-k*phi_hat_x", "0"]  # φ̂ only after the switch
    with pytest.raises(ScenarioError, match=r"field\[0\].*phi_hat_x"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["switched"]["field"] = ["-k*x_j", "0"]
    with pytest.raises(ScenarioError, match=r"switched.field\[0\]"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["switched"]["reach"] = 0
    with pytest.raises(ScenarioError, match="reach must be positive"):
        scenario_from_dict(bad)
    bad = copy.deepcopy(d)
    bad["controller"]["user"]["params"]["reach"] = 1  # the switch's own parameter
    with pytest.raises(ScenarioError, match="used by the generated code"):
        scenario_from_dict(bad)


def test_the_hybrid_as_data_generates_c_that_passes_its_round_trip(tmp_path):
    """Its generated C keeps the mode and the latched robot in the state, switches in
    update_mode (the golden cases include switches, latched controller II and a failed
    robot far from ∂S) and passes the double-precision round trip, RK4 step included."""
    g = generate(load_scenario(LAWHY), tmp_path / "user", precision="double", step="rk4")
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    text = (tmp_path / "user" / f"{g.name}.c").read_text()
    assert "_update_mode(" in text and "_k_self2(" in text and "_k_own2(" in text
    # its switched sums are the sums before the switch with φ̂ for φ: one sums kernel
    assert "_k_sums2(" not in text and text.count("_k_sums_k(") >= 3
    gold = json.loads((tmp_path / "user" / "golden.json").read_text())
    assert sum(c["switched"] == 1 for c in gold["cases"]) >= 4
    assert any(c["mode"] == 1 and c["switched"] == 0 for c in gold["cases"])
    # switched sums of their own (a steeper repulsion after the switch) keep a kernel of
    # their own and round-trip too
    d = tomllib.loads(LAWHY.read_text())
    d["controller"]["user"]["switched"]["sums"]["N"] = "-below_hat_j/d_ij**3"
    g = generate(scenario_from_dict(d), tmp_path / "own", precision="double")
    assert "_k_sums2(" in (tmp_path / "own" / f"{g.name}.c").read_text()
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]


@needs_arm
def test_the_hybrid_as_data_builds_for_cortex_m4f(tmp_path):
    """Single precision only, and within 10 % of the flash of the hand-composed hybrid
    controller the C was generated from before the data forms (3,464 B), as fig4_14's own
    (its data form: no more than it, measured 3,268 B with one neighbour loop for both
    modes)."""
    from shapeverify.scenario import resolve_scenario

    fps = []
    for i, sc in enumerate((load_scenario(LAWHY), load_scenario(resolve_scenario("fig4_14")))):
        g = generate(sc, tmp_path / str(i), precision="float", target="cortex-m4f")
        assert tc.host_roundtrip(g)["ok"]
        fps.append(tc.footprint(g))
    assert fps[0]["double_calls"] == [] == fps[1]["double_calls"]
    assert fps[0]["flash"] <= 1.10 * 3464 and fps[1]["flash"] <= 3464, fps
