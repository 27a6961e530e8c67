"""C code generation: printer, kernels vs the simulation laws, host/arm/QEMU round trips."""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from lawdata import DataLaw
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.codegen.backends.c import toolchain as tc
from shapeverify.codegen.backends.c.printer import Precision, print_function
from shapeverify.codegen.emit import generate, kernels_for
from shapeverify.codegen.golden import compare, parse_output
from shapeverify.errors import ModelError, ScenarioError
from shapeverify.scenario import load_scenario, resolve_scenario

ARM = tc.have(tc.ARM_GCC)
QEMU = tc.have(tc.QEMU)
needs_arm = pytest.mark.skipif(not ARM, reason=f"arm-none-eabi-gcc missing: {tc.INSTALL_HINT}")
needs_qemu = pytest.mark.skipif(not QEMU, reason=f"qemu-system-arm missing: {tc.INSTALL_HINT}")


def sc(name: str):
    return load_scenario(resolve_scenario(name))


# ----------------------------------------------------------------------------- printer


def test_float_literals_and_math_have_no_double():
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function(
        "k", [x, y], [ca.sqrt(x * x + 0.1) * ca.exp(-y) + ca.if_else(x < y, 2.5, ca.fabs(y))],
        ["x", "y"], ["z"],
    )  # fmt: skip
    code = print_function(f, "k", Precision("float"))
    assert "sqrtf(" in code and "expf(" in code
    assert not re.search(r"\b(sqrt|exp|fabs)\(", code)
    # every floating literal carries the f suffix
    lits = re.findall(r"(?<![\w.])(\d+\.\d*(?:e[-+]?\d+)?)(f?)", code)
    assert lits and all(suffix == "f" for _, suffix in lits)
    # the fused select: one ternary, no float-valued comparison left
    assert "(x < y) ?" in code
    dcode = print_function(f, "k", Precision("double"))
    assert "sqrt(" in dcode and "sqrtf" not in dcode


def _run_printed(code: str, name: str, points: list[tuple[float, ...]], tmp: Path) -> np.ndarray:
    """Compile one printed double function (two inputs, one output) and evaluate it."""
    src = tmp / f"{name}.c"
    calls = "\n".join(
        f'    {{ double z; {name}({a!r}, {b!r}, &z); printf("%.17g\\n", z); }}' for a, b in points
    )
    main = f"int main(void) {{\n{calls}\n    return 0;\n}}\n"
    src.write_text("#include <math.h>\n#include <stdio.h>\n" + code + main)
    exe = tmp / name
    subprocess.run(
        ["gcc", "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", str(src), "-lm", "-o", str(exe)],
        check=True,
        capture_output=True,
    )
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout
    return np.array([float(v) for v in out.split()])


def test_reciprocals_of_one_root_share_one_division(tmp_path):
    """a/ρ + b/ρ³ + c/ρ⁵ + d/(x²+y²) with ρ = √(x²+y²): the radicand is a sum of squares,
    read as ρ², so the four divisions become one (1/ρ) and products of its powers, and the
    values equal CasADi's to a few ulps; no denominator that became dead is printed."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    s2 = x * x + y * y
    rho = ca.sqrt(s2)
    f = ca.Function("k", [x, y], [3 * x / rho + y / (rho * s2) - 2 / (rho * s2 * s2) + x / s2])
    f = ca.Function("k", [x, y], [f(x, y)], ["x", "y"], ["z"])
    code = print_function(f, "k", Precision("double"), storage="")
    assert code.count(" / ") == 1 and "r_0 = 1.0 / " in code
    plain = print_function(f, "k", Precision("double"), storage="", share_reciprocals=False)
    assert plain.count(" / ") == 4
    pts = [(0.3, -1.7), (12.5, 3.25), (-1e-3, 2e-3), (0.0, 0.0)]
    got = _run_printed(code, "k", pts, tmp_path)
    want = np.array([float(f(a, b)) for a, b in pts])
    np.testing.assert_allclose(got[:3], want[:3], rtol=1e-14)
    assert not np.isfinite(got[3]) and not np.isfinite(want[3])  # 0/0 stays non-finite


def test_a_radicand_of_unknown_sign_is_not_read_as_a_square(tmp_path):
    """1/x and 1/√x do not share: for x < 0, 1/x is finite while √x is NaN, so reading x as
    (√x)² would turn a finite value into NaN in the unselected branch's neighbour."""
    x, y = ca.SX.sym("x"), ca.SX.sym("y")
    f = ca.Function(
        "k", [x, y], [ca.if_else(x > 0, 1 / ca.sqrt(x) + 1 / (x * ca.sqrt(x)), 1 / x + y / x)],
        ["x", "y"], ["z"],
    )  # fmt: skip
    code = print_function(f, "k", Precision("double"), storage="")
    pts = [(-4.0, 1.0), (4.0, 1.0)]
    got = _run_printed(code, "k", pts, tmp_path)
    np.testing.assert_allclose(got, [float(f(a, b)) for a, b in pts], rtol=1e-15)
    assert got[0] == -0.5


def test_printer_refuses_what_it_cannot_print():
    x = ca.SX.sym("x", 2)
    with pytest.raises(ModelError, match="not scalar"):
        print_function(ca.Function("v", [x], [x[0]]), "v", Precision("float"))
    with pytest.raises(ModelError, match="single precision"):
        Precision("float").literal(1e-60)


# ----------------------------------------------------------------------------- kernels


def _states(rng, R0, n, r):
    for _ in range(n):
        q = rng.uniform(-0.7 * R0, 0.7 * R0, 2)
        Q = q[:, None] + rng.uniform(-3 * r - 2, 3 * r + 2, (2, 8))
        if np.min(np.hypot(*(Q - q[:, None]))) < 2 * r + 0.05 or np.max(np.hypot(*Q)) > R0:
            continue
        yield q, Q, (rng.random(8) < 0.7).astype(float)


def test_the_circular_order_from_the_keys_is_the_cross_product_order():
    """ahead_by_key (the keyed kernels' ahead_ccw_j) against ahead_on_circle on random
    points about the star's centre, on the axes, on one ray and at opposite points (where
    both are false): p(θ + π) = p(θ) + 2 (mod 4) makes them the same predicate."""
    from shapeverify.codegen.casadi_model import ahead_by_key, ahead_on_circle, theta_key
    from shapeverify.model.navigation import ShapeModel

    s = sc("fig4_9")
    m = ShapeModel(s.build_boundary(), s.build_workspace())
    c = np.asarray(m.boundary.center, dtype=float)
    xi, yi, xj, yj = (ca.SX.sym(n) for n in ("xi", "yi", "xj", "yj"))
    both = ca.Function(
        "both", [xi, yi, xj, yj],
        [ahead_by_key(theta_key(m, xi, yi), theta_key(m, xj, yj)),
         ahead_on_circle(m, xi, yi, xj, yj)],
    )  # fmt: skip
    rng = np.random.default_rng(17)
    pts = list(rng.uniform(-40, 40, size=(400, 2)))
    pts += [np.array(v, dtype=float) * s for v in ((1, 0), (0, 1), (-1, 0), (0, -1))
            for s in (3.0, 12.0)]  # fmt: skip
    agree = 0
    for a in pts:
        for b in (*pts[:60], 2.0 * a, -a):
            qa, qb = c + a, c + b
            key, cross = (bool(float(v)) for v in both(*qa, *qb))
            sin = float(a[0] * b[1] - a[1] * b[0]) / (np.linalg.norm(a) * np.linalg.norm(b))
            if abs(sin) < 1e-9 and not np.allclose(b, 2.0 * a) and not np.allclose(b, -a):
                continue  # a float tie of two different points: either answer is rounding
            assert key == cross == (sin > 0), (a, b)
            agree += 1
    assert agree > 20000


@pytest.mark.parametrize("name", ["fig4_9", "fig4_8_seam"])
def test_kernels_43_equal_the_simulation_law(name):
    """The C path's rewrites (algebraic trig, pseudo-angle, cross-product order, chain
    rule) leave Eq. (4.3) unchanged: compare with the law the simulator runs (its data
    form: atan2, sympy's derivatives of φ and ψ)."""
    s = sc(name)
    ws = s.build_workspace()
    ks = kernels_for(s)
    ref = ks.reference(8)
    law = DataLaw(s, K=8)
    p = [prm.default for prm in ks.params]
    r = float(s.robots.radius)
    n = 0
    for q, Q, m in _states(np.random.default_rng(3), float(ws.R0), 200, r):
        u1 = np.asarray(ref(np.r_[q, 0, 0], Q[0], Q[1], np.full(8, r), m, p)).ravel()
        u2 = law(q, Q[0], Q[1], m)
        assert np.max(np.abs(u1 - u2)) <= 1e-10 * max(1.0, np.max(np.abs(u2)))
        n += 1
    assert n > 30


@pytest.mark.parametrize("name", ["fig4_10", "fig4_10_corrected"])
def test_kernels_48_equal_the_simulation_law(name):
    """The C kernels' composition equals the simulation's CasADi law, for the printed
    vorticity term and for the one modulated by f over the active neighbours."""
    s = sc(name)
    ws = s.build_workspace()
    ks = kernels_for(s)
    ref = ks.reference(8)
    law = DataLaw(s, K=8)
    p = [prm.default for prm in ks.params]
    r = float(s.robots.radius)
    rng = np.random.default_rng(5)
    n = 0
    for q, Q, m in _states(rng, float(ws.R0), 600, r):
        imm = (rng.random(8) < 0.4).astype(float)
        flags = m + 2 * imm
        u1 = np.asarray(ref(np.r_[q, 0, 0], Q[0], Q[1], np.full(8, r), flags, p)).ravel()
        u2 = law(q, Q[0], Q[1], m, imm=imm * m)
        assert np.max(np.abs(u1 - u2)) <= 1e-9 * max(1.0, np.max(np.abs(u2)))
        n += 1
    assert n > 30


def test_kernels_53_equal_the_simulation_law():
    s = sc("fig5_3_iv")
    ks = kernels_for(s)
    ref = ks.reference(4)
    law = DataLaw(s, K=4, KA=4)
    p = [prm.default for prm in ks.params]
    rng = np.random.default_rng(7)
    for _ in range(50):
        q, v = rng.uniform(-15, 15, 2), rng.normal(0, 1, 2)
        Q = q[:, None] + rng.uniform(-4, 4, (2, 4))
        linked = (rng.random(4) < 0.5).astype(float)
        u1 = np.asarray(ref(np.r_[q, v], Q[0], Q[1], np.zeros(4), 1 + 4 * linked, p))
        u2 = law(q, Q[0], Q[1], np.ones(4), v=v, A=(Q[0], Q[1]), amask=linked)
        assert np.allclose(u1.ravel(), u2, rtol=1e-10, atol=1e-12)


# ----------------------------------------------------------------------------- round trips


@pytest.fixture(scope="module")
def fig49_float(tmp_path_factory):
    return generate(sc("fig4_9"), tmp_path_factory.mktemp("f49"), precision="float", step="rk4")


@pytest.mark.parametrize(
    ("name", "step"),
    [
        ("fig4_9", "rk4"),
        ("fig4_10", "euler"),
        ("fig4_10_corrected", "rk4"),
        ("fig4_14", "rk4"),
        ("fig5_3_iv", "rk4"),
        ("fig5_4a", None),
    ],
)
def test_host_roundtrip_double(tmp_path, name, step):
    g = generate(sc(name), tmp_path, precision="double", step=step)
    res = tc.host_roundtrip(g)
    assert res["ok"], res["failures"]
    assert res["compared"] == res["cases"] and res["worst"] <= 1e-12
    names = {p.name for p in g.files}
    assert {f"{g.name}.h", f"{g.name}.c", "CMakeLists.txt", "README.md", "golden.json"} <= names


def test_host_roundtrip_float_with_sanitizers(fig49_float):
    res = tc.host_roundtrip(fig49_float, sanitize=True)
    assert res["ok"], res["failures"]
    assert res["compared"] >= 0.85 * res["cases"]  # ill-conditioned cases are the few edges


def test_roundtrip_detects_a_wrong_controller(tmp_path):
    """The comparison can fail: a one-character change in the generated C is caught."""
    g = generate(sc("fig5_3_iv"), tmp_path, precision="double")
    src = tmp_path / f"{g.name}.c"
    text = src.read_text()
    assert "ux += fx;" in text  # one sensed neighbour's term of Eq. (5.3), as data
    src.write_text(text.replace("ux += fx;", "ux -= fx;", 1))
    res = tc.host_roundtrip(g)
    assert not res["ok"] and res["failures"]


def test_edge_cases_are_finite_and_errors_return_einval(fig49_float):
    out = subprocess.run([str(tc.host_build(fig49_float))], capture_output=True, text=True).stdout
    rows = parse_output(out, "float")
    labels = [c.label for c in fig49_float.golden.cases]
    for row, label in zip(rows, labels, strict=True):
        assert all(np.isfinite(row["u"] + row["step"])), label
        if label.startswith("n out of range"):
            assert row["rc"] == -1 and row["u"] == [0.0, 0.0]
    for edge in ("at the centre", "contact d_ij = 0 #0", "coincident neighbour",
                 "on the workspace boundary #0", "outside the workspace"):  # fmt: skip
        assert edge in labels


def test_golden_json_records_metric_and_seed(fig49_float):
    data = json.loads((fig49_float.out_dir / "golden.json").read_text())
    assert data["meta"]["seed"] == 20261212 and data["precision"] == "float"
    assert data["tolerance"] == 1e-5 and "metric" in data
    assert all("sensitivity" in c for c in data["cases"])


def test_compare_rejects_truncated_output(fig49_float):
    with pytest.raises(Exception, match="incomplete"):
        parse_output("u 0 00000000 00000000\n", "float")
    rows = [{"rc": 0, "u": [0.0, 0.0]}]
    with pytest.raises(Exception, match="expected"):
        compare(fig49_float.golden, rows)


# ----------------------------------------------------------------------------- Cortex-M4F


@needs_arm
def test_cortex_m4f_footprint_single_precision_only(fig49_float):
    fp = tc.footprint(fig49_float)
    assert fp["double_calls"] == []
    assert 0 < fp["flash"] < 8000 and fp["stack"] > 0
    assert fp["stack_chain"][0] == "fig4_9_control"


@needs_arm
def test_flash_does_not_grow_with_k(tmp_path):
    sizes = [
        tc.footprint(generate(sc("fig4_9"), tmp_path / str(K), precision="float", K=K))["flash"]
        for K in (8, 64)
    ]
    assert abs(sizes[1] - sizes[0]) <= 16


@needs_qemu
@needs_arm
def test_qemu_mps2_an386_matches_python(fig49_float):
    res = tc.qemu_roundtrip(fig49_float)
    assert res["ok"], res["failures"]
    assert res["machine"] == "mps2-an386"


@needs_qemu
@needs_arm
def test_qemu_second_order_with_attraction(tmp_path):
    g = generate(sc("fig5_3_iv"), tmp_path, precision="float", step="rk4")
    res = tc.qemu_roundtrip(g)
    assert res["ok"], res["failures"]


# ----------------------------------------------------------------------------- bad input


def test_bad_options_are_clear(tmp_path):
    with pytest.raises(ScenarioError, match="precision"):
        generate(sc("fig4_9"), tmp_path, precision="half")
    with pytest.raises(ScenarioError, match="max-neighbors"):
        generate(sc("fig4_9"), tmp_path, K=0)
    with pytest.raises(ScenarioError, match="with-step"):
        generate(sc("fig4_9"), tmp_path, step="leapfrog")
    with pytest.raises(ScenarioError, match="neither a file nor a shipped"):
        generate(sc("no_such_scenario"), tmp_path)


def test_cli_codegen(tmp_path):
    out = str(tmp_path / "o")
    r = CliRunner().invoke(app, ["codegen", "fig5_1", "-o", out, "--precision", "double"])
    assert r.exit_code == 0, r.output
    assert json.loads((tmp_path / "o" / "check.json").read_text())["host"]["ok"] is True
    r = CliRunner().invoke(
        app, ["codegen", "fig4_9", "-o", str(tmp_path / "h"), "--precision", "half"]
    )
    assert r.exit_code == 2 and "precision must be" in r.output
    assert not (tmp_path / "h").exists() or not any(Path(tmp_path / "h").iterdir())


def test_kernels_hybrid_equal_the_simulation_laws():
    """Controller II's kernels (chain rule through s, β_i, β0) equal the simulated law's
    switched field (sympy's direct derivatives of φ̂, ψ̂); mode 0 equals Eq. (4.3)."""
    s = sc("fig4_14")
    ws = s.build_workspace()
    ks = kernels_for(s)
    ref = ks.reference(8)
    law = DataLaw(s, K=8)
    p = [prm.default for prm in ks.params]
    f = [0.0, 23.5, 2.0]
    rng = np.random.default_rng(11)
    n = 0
    for q, Q, m in _states(rng, float(ws.R0), 3000, 2.0):
        if np.hypot(*q) < 24 or min(np.hypot(Q[0] - f[0], Q[1] - f[1])) < 4.1:
            continue
        if np.hypot(q[0] - f[0], q[1] - f[1]) < 4.1:
            continue
        for mode in (1.0, 0.0):
            u1 = np.asarray(ref(np.r_[q, 0, 0, mode, f], Q[0], Q[1], np.full(8, 2.0), m, p)).ravel()
            u2 = law(q, Q[0], Q[1], m, ri=2.0, z=[mode, *f])
            assert np.max(np.abs(u1 - u2)) <= 1e-10 * max(1.0, np.max(np.abs(u2)))
        n += 1
    assert n > 20


@needs_qemu
@needs_arm
def test_qemu_hybrid_switch_and_latch(tmp_path):
    g = generate(sc("fig4_14"), tmp_path, precision="float", step="rk4")
    assert any(c.switched == 1 for c in g.golden.cases)
    assert any(c.mode == 1 and c.switched == 0 for c in g.golden.cases)
    res = tc.qemu_roundtrip(g)
    assert res["ok"], res["failures"]


def test_generated_cmake_project_builds_and_runs(tmp_path):
    """The generated CMakeLists.txt builds the library and harness (strict warnings)."""
    import shutil

    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    g = generate(sc("fig5_3_iv"), tmp_path / "lib", precision="double", step="euler")
    build = tmp_path / "build"
    subprocess.run(
        ["cmake", "-S", str(g.out_dir), "-B", str(build)], check=True, capture_output=True
    )
    subprocess.run(["cmake", "--build", str(build)], check=True, capture_output=True)
    out = subprocess.run([str(build / f"{g.name}_harness")], capture_output=True, text=True).stdout
    assert compare(g.golden, parse_output(out, "double"))["ok"]
