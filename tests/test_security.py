"""Hostile and careless input (issue #16): one test per way in, and a property test over
every loader.  Each of these failed on the code before the input-safety work."""

from __future__ import annotations

import copy
import json
import math
import os
import re
import shutil
import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.codegen.emit import generate
from shapeverify.errors import ExpressionError, ScenarioError, ShapeverifyError
from shapeverify.expr_parser import parse_expression, parse_number
from shapeverify.links.mission import mission_from_dict, resolve_mission
from shapeverify.safety import (
    ReportSet,
    UnsafeInputError,
    atomic_write_text,
    c_comment,
    cmake_comment,
    out_path,
    private_dir,
)
from shapeverify.scenario import load_scenario, resolve_scenario, scenario_from_dict
from shapeverify.sim import fastsim

INJECT = 'x */\n__attribute__((constructor)) static void pwn(void) { system("id"); }\n/* '
GCC = shutil.which("gcc") is not None


def _raw(name: str) -> dict:
    return tomllib.loads(resolve_scenario(name).read_text())


def _hostile_scenario(name: str = "fig4_8"):
    """A scenario whose name slipped past validation (built by hand, as a library user
    could): the emitters must still escape it."""
    sc = load_scenario(resolve_scenario(name))
    meta = sc.meta.model_copy(update={"name": INJECT})
    return sc.model_copy(update={"meta": meta})


# ----------------------------------------------------------------- names reaching code


def test_a_name_that_injects_code_is_refused_at_load() -> None:
    d = _raw("fig4_8")
    for bad in (INJECT, "/tmp/x/victim", "../../etc", "a b", "", "é", "x" * 65):
        d["meta"]["name"] = bad
        with pytest.raises(ScenarioError, match=r"meta\.name"):
            scenario_from_dict(d)
    m = tomllib.loads(resolve_mission("mout_recon").read_text())
    m["mission"]["name"] = "../x"
    with pytest.raises(ScenarioError, match=r"mission\.name"):
        mission_from_dict(m)


def test_emitted_c_and_cmake_never_carry_raw_user_text(tmp_path: Path) -> None:
    g = generate(_hostile_scenario(), tmp_path, golden=False, name="ctl")
    safe = c_comment(INJECT)
    assert "\n" not in safe and "*/" not in safe
    seen = 0
    for f in g.files:
        if f.suffix not in (".c", ".h", ".txt"):
            continue
        for ln in f.read_text().splitlines():
            assert not ln.lstrip().startswith(("__attribute__((constructor", "execute_process")), (
                f,
                ln,
            )
            if "constructor" in ln:
                seen += 1
                # the name stays inside a comment line (as text, or as its C identifier)
                assert ln.lstrip().startswith(("*", "#", "/*")), (f, ln)
    assert seen >= 3  # .c, .h and CMakeLists.txt all name the scenario
    assert "[[" not in cmake_comment("[[x]]") and "\n" not in cmake_comment("a\nexecute_process(")


@pytest.mark.skipif(not GCC, reason="needs gcc")
def test_a_hostile_name_compiles_to_nothing_that_runs(tmp_path: Path, monkeypatch) -> None:
    """The generated library with the injected name compiles, and the constructor the name
    tried to add is not in it (the text stayed inside a comment)."""
    monkeypatch.setenv("SHAPEVERIFY_CACHE", str(tmp_path / "cache"))
    out = tmp_path / "src"
    out.mkdir()
    fastsim.write_team_sources(_hostile_scenario(), 8, out)
    res = subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-fPIC",
            "-shared",
            *fastsim.TEAM_DEFINES,
            "-I.",
            "team_law.c",
            "team.c",
            "-lm",
            "-o",
            "l.so",
        ],
        cwd=out,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    syms = subprocess.run(["nm", str(out / "l.so")], capture_output=True, text=True).stdout
    assert "pwn" not in syms


# ----------------------------------------------------------------- the compile cache


@pytest.mark.skipif(not GCC, reason="needs gcc")
def test_cache_is_keyed_by_sources_verified_and_private(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("SHAPEVERIFY_CACHE", str(tmp_path / "c"))
    monkeypatch.setattr(fastsim, "_LIBS", {})
    sc = load_scenario(resolve_scenario("fig4_9"))
    fastsim.build(sc, 8)
    root = fastsim.cache_dir()
    assert (root.stat().st_mode & 0o777) == 0o700
    entries = [p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")]
    assert len(entries) == 1
    lib = next(entries[0].glob("libteam-*.so"))
    # the same scenario under another name is another cache entry (the name is in the source)
    other = sc.model_copy(update={"meta": sc.meta.model_copy(update={"name": "renamed"})})
    monkeypatch.setattr(fastsim, "_LIBS", {})
    fastsim.build(other, 8)
    assert len([p for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")]) == 2
    # a truncated library is not loaded (no SIGBUS): it is detected and rebuilt
    data = lib.read_bytes()[:1000]
    lib.unlink()  # (the loaded library stays mapped; a new, truncated file takes its name)
    lib.write_bytes(data)
    monkeypatch.setattr(fastsim, "_LIBS", {})
    fastsim.build(sc, 8)
    assert fastsim._verified_library(entries[0]) is not None
    # a planted library with a forged digest record is refused as well
    planted = entries[0] / "libteam-0000000000000000.so"
    planted.write_bytes(b"\x7fELF not really")
    (entries[0] / "libteam.sha256").write_text("0" * 64 + "\n")
    assert fastsim._verified_library(entries[0]) is None
    # others may not write the cache
    os.chmod(root, 0o777)
    with pytest.raises(UnsafeInputError, match="writable by others"):
        private_dir(root)
    os.chmod(root, 0o700)


# ----------------------------------------------------------------- the C team integrator


@pytest.mark.skipif(not GCC, reason="needs gcc")
@pytest.mark.parametrize("what", ["nan_position", "nan_first", "huge", "nan_gain"])
def test_team_integrator_rejects_non_finite_state(what: str, tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("SHAPEVERIFY_CACHE", str(tmp_path / "c"))
    sc = load_scenario(resolve_scenario("fig4_8"))
    team = fastsim.Team(sc, 4, 8)
    P = np.ascontiguousarray([[30.0, 0.0], [0.0, 30.0], [-30.0, 0.0], [0.0, -30.0]])
    if what == "nan_position":
        P[2, 0] = math.nan
    elif what == "nan_first":
        P[0] = [math.nan, math.nan]
    elif what == "huge":
        P[1] = [1e300, -1e300]  # finite: must not overflow the grid (no crash, no hang)
    else:
        team.params.k = math.nan  # the gain k of Eq. (4.3) as data
    if what == "huge":
        r = team.run(P, np.zeros(4, bool), 0.01, 2)
        assert r["steps"] >= 0
        return
    with pytest.raises(ShapeverifyError, match="non-finite"):
        team.run(P, np.zeros(4, bool), 0.01, 5)


@pytest.mark.skipif(not GCC, reason="needs gcc")
def test_team_integrator_and_controller_under_sanitizers(tmp_path: Path) -> None:
    """ASan + UBSan: NaN and extreme positions through sv_team_run, and the controller's
    distinct return code for non-finite input."""
    sc = load_scenario(resolve_scenario("fig4_9"))
    fastsim.write_team_sources(sc, 8, tmp_path)
    main = r"""
#include <math.h>
#include <stdio.h>
#include "team_law.h"
int sv_team_run(int n, double *P, double *V, const double *rad, const unsigned char *failed,
                const team_law_params *prm, double h, int steps, double range, int cap, int kn,
                const int *graph, int ka, int *head, int *next, int *idx, double *work,
                unsigned char *mode, double *latch, double *switch_t, int *switch_j, double t0,
                int *contact, int *ci, int *cj, double *cgap, double *tdone, int *nbuild);
int main(void) {
    double P[8] = {30, 0, 0, 30, -30, 0, 0, -30}, V[8] = {0}, rad[4] = {1, 1, 1, 1};
    unsigned char failed[4] = {0}, mode[4] = {0};
    int graph[4] = {-1, -1, -1, -1}, head[64], next[4], idx[32], sj[4], c, ci, cj, rc, nbd;
    double work[80], latch[12], st[4], gap, td;
    team_law_params p = TEAM_LAW_PARAMS_DEFAULT;
    team_law_state s = {1.0, 2.0, 0.0, 0.0};
    team_law_neighbor nb[1] = {{3.0, 4.0, 1.0, TEAM_LAW_NB_VALID}};
    double u[2];
    rc = sv_team_run(4, P, V, rad, failed, &p, 0.01, 3, 8.0, 64, 8, graph, 0, head, next, idx,
                     work, mode, latch, st, sj, 0.0, &c, &ci, &cj, &gap, &td, &nbd);
    if (rc != 3) return 10;
    {   /* no neighbour slots at all (kn = 0), robots in range of each other */
        double Q[8] = {30, 0, 33, 0, 30, 3, 33, 3};
        rc = sv_team_run(4, Q, V, rad, failed, &p, 0.01, 3, 8.0, 64, 0, graph, 0, head, next,
                         idx, work, mode, latch, st, sj, 0.0, &c, &ci, &cj, &gap, &td, &nbd);
        if (rc != 3 || idx[0] != -1) return 18;
    }
    P[4] = NAN;
    if (sv_team_run(4, P, V, rad, failed, &p, 0.01, 3, 8.0, 64, 8, graph, 0, head, next, idx,
                    work, mode, latch, st, sj, 0.0, &c, &ci, &cj, &gap, &td, &nbd) != -3) return 11;
    P[4] = -30; P[0] = NAN; P[1] = NAN;
    if (sv_team_run(4, P, V, rad, failed, &p, 0.01, 3, 8.0, 64, 8, graph, 0, head, next, idx,
                    work, mode, latch, st, sj, 0.0, &c, &ci, &cj, &gap, &td, &nbd) != -3) return 12;
    P[0] = 1e300; P[1] = -1e300;
    rc = sv_team_run(4, P, V, rad, failed, &p, 0.01, 3, 8.0, 64, 8, graph, 0, head, next, idx,
                     work, mode, latch, st, sj, 0.0, &c, &ci, &cj, &gap, &td, &nbd);
    if (rc < 0 && rc != -3) return 13;
    if (team_law_control(&p, &s, nb, 1, u) < 0) return 14;
    s.x = NAN;
    if (team_law_control(&p, &s, nb, 1, u) != TEAM_LAW_ENONFINITE || u[0] != 0.0) return 15;
    s.x = 1.0; nb[0].y = INFINITY;
    if (team_law_control(&p, &s, nb, 1, u) != TEAM_LAW_ENONFINITE) return 16;
    nb[0].y = 4.0; p.k = NAN;  /* the gain k of Eq. (4.3) as data */
    if (team_law_control(&p, &s, nb, 1, u) != TEAM_LAW_ENONFINITE) return 17;
    puts("ok");
    return 0;
}
"""
    (tmp_path / "main.c").write_text(main)
    flags = ["-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover"]
    res = subprocess.run(
        [
            "gcc",
            *flags,
            *fastsim.TEAM_DEFINES,
            "-I.",
            "team_law.c",
            "team.c",
            "main.c",
            "-lm",
            "-o",
            "t",
        ],
        cwd=tmp_path,
        capture_output=True,
        text=True,
    )
    assert res.returncode == 0, res.stderr
    run = subprocess.run(
        [str(tmp_path / "t")], capture_output=True, text=True, timeout=120, env={"PATH": "/usr/bin"}
    )
    assert run.returncode == 0 and run.stdout.strip() == "ok", (run.returncode, run.stderr[-2000:])


# ----------------------------------------------------------------- writes stay inside -o


def test_output_paths_stay_inside_the_named_folder(tmp_path: Path) -> None:
    for bad in ("../x.json", "/tmp/x.json", "a/b.json", "..", ""):
        with pytest.raises(UnsafeInputError):
            out_path(tmp_path, bad)
    outside = tmp_path.parent / f"outside-{tmp_path.name}.json"
    (tmp_path / "link.json").symlink_to(outside)
    with pytest.raises(UnsafeInputError, match="symbolic link"):
        out_path(tmp_path, "link.json")
    assert out_path(tmp_path, "fig4_8.json") == tmp_path / "fig4_8.json"


def test_cli_refuses_an_existing_file_as_output_folder(tmp_path: Path) -> None:
    f = tmp_path / "afile"
    f.write_text("keep me")
    res = CliRunner().invoke(app, ["simulate", "fig4_8", "-o", str(f), "--t-final", "1"])
    assert res.exit_code == 2 and "existing file" in res.output
    assert f.read_text() == "keep me"


# ----------------------------------------------------------------- HTML and atomic writes


def test_html_report_escapes_claim_text(tmp_path: Path) -> None:
    import sympy as sp

    from shapeverify.engine.claims import Identity
    from shapeverify.engine.runner import verify_all
    from shapeverify.reports.ledger import write_reports

    x = sp.Symbol("x", real=True)
    c = Identity.equal(
        "<script>alert(1)</script>", x, x, title="<img src=x onerror=alert(2)>", provenance="t"
    )
    res = verify_all([c], seed=1)
    write_reports(res, tmp_path, title="<b>t</b>", seed=1, stem="claims", figures=False)
    page = (tmp_path / "claims.html").read_text()
    assert "<script>alert(1)" not in page and "&lt;script&gt;" in page
    assert "<img src=x" not in page


def test_report_sets_are_replaced_whole_or_not_at_all(tmp_path: Path, monkeypatch) -> None:
    for n in ("r.json", "r.md"):
        (tmp_path / n).write_text("old")
    with pytest.raises(RuntimeError), ReportSet(tmp_path) as rs:
        rs.add("r.json", "new")
        raise RuntimeError("killed half way")
    assert (tmp_path / "r.json").read_text() == "old"
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    with ReportSet(tmp_path) as rs:
        rs.add("r.json", "new")
        rs.add("r.md", "new")
    assert {(tmp_path / n).read_text() for n in ("r.json", "r.md")} == {"new"}

    p = tmp_path / "a.json"
    p.write_text("old")

    def dies(fd: int) -> None:  # the process is killed between writing and renaming
        raise KeyboardInterrupt

    monkeypatch.setattr(os, "fsync", dies)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_text(p, "new, half written")
    assert p.read_text() == "old" and not list(tmp_path.glob(".a.json.*"))


# ----------------------------------------------------------------- resume


def test_falsify_resume_refuses_another_campaign(tmp_path: Path) -> None:
    from shapeverify.campaigns.falsify import Ranges, campaign
    from shapeverify.campaigns.runner import CampaignError, SerialRunner

    base = _raw("fig4_8")
    base["robots"]["count"] = 3
    base["robots"].pop("positions", None)
    base["robots"]["layout"] = {"kind": "random_annulus", "r_min": 26, "r_max": 40, "seed": 1}
    rows = tmp_path / "rows.jsonl"
    campaign(base, 2, 0, Ranges(t_final=1.0), SerialRunner(), False, rows_file=rows)
    with pytest.raises(CampaignError, match="different settings"):
        campaign(base, 2, 0, Ranges(t_final=2.0), SerialRunner(), False, rows_file=rows,
                 resume=True)  # fmt: skip
    row = json.loads(rows.read_text().splitlines()[0])
    del row["violations"]
    rows.write_text(json.dumps(row) + "\n")
    with pytest.raises(CampaignError, match=r"rows.jsonl:1: malformed row"):
        campaign(base, 2, 0, Ranges(t_final=1.0), SerialRunner(), False, rows_file=rows,
                 resume=True)  # fmt: skip


# ----------------------------------------------------------------- bombs and constants


@pytest.mark.parametrize(
    "text",
    [
        "((((x**64)**64)**64)**64)**64",
        "exp(exp(exp(exp(4))))",
        "(x**60)**60",
        "cosh(sinh(exp(exp(x))))",
    ],
)
def test_expression_bombs_are_refused_quickly(text: str) -> None:
    import sympy as sp

    x = sp.Symbol("x", real=True)
    with pytest.raises(ExpressionError):
        parse_expression(text, {"x": x})


@pytest.mark.parametrize(
    "text", ["1/(sin(1)**2+cos(1)**2-1)", "exp(exp(exp(4)))", "exp(800)", "log(-1)", "sqrt(-2)"]
)
def test_constants_are_evaluated_with_bounded_work_or_refused(text: str) -> None:
    with pytest.raises(ExpressionError):
        parse_number(text)
    assert parse_number("pi/6") == pytest.approx(math.pi / 6, rel=1e-15)


# ----------------------------------------------------------------- strict input tables


@pytest.mark.parametrize(
    ("patch", "msg"),
    [
        ({"simulation": {"t_fianl": 10}}, "t_fianl"),
        ({"simulation": {"dt": 0}}, "dt"),
        ({"simulation": {"dt": "abc"}}, "dt"),
        ({"simulation": {"t_final": math.nan}}, "t_final"),
        ({"simulation": {"t_final": 1e12}}, "max_steps"),
        ({"robots": {"count": True}}, "count"),
        ({"controller": {"clockwise": "false"}}, "clockwise"),
    ],
)
def test_scenario_tables_are_strict(patch: dict, msg: str) -> None:
    d = _raw("fig4_8")
    for table, vals in patch.items():
        d.setdefault(table, {}).update(vals)
    with pytest.raises(ScenarioError, match=msg):
        scenario_from_dict(d)


def test_a_self_intersecting_boundary_is_refused() -> None:
    d = _raw("fig4_8")
    d["boundary"] = {"type": "expression", "expression": "(r - 20)*(r - 30)*(r - 40) + 1"}
    with pytest.raises(ScenarioError, match="star-shaped"):
        scenario_from_dict(d)


def _inst() -> dict:
    from shapeverify.planners.instances import seed_small

    return seed_small(3).to_json()


@pytest.mark.parametrize(
    ("mutate", "msg"),
    [
        (lambda d: d.update(return_to_start="false"), "return_to_start"),
        (lambda d: d["nodes"][0].pop("x"), "nodes.0.x"),
        (lambda d: d["nodes"].append(dict(d["nodes"][0])), "repeats the node id"),
        (
            lambda d: d["radiomap"].__setitem__(0, [*d["radiomap"][0], d["nodes"][2]["id"]]),
            "radiomap",
        ),
        (lambda d: d.update(robots=True), "robots"),
        (lambda d: d.update(name="../../x"), "instance name"),
    ],
)
def test_planner_instances_are_read_strictly(mutate, msg: str) -> None:
    from shapeverify.planners.errors import PlannerError
    from shapeverify.planners.instance import from_dict

    d = copy.deepcopy(_inst())
    mutate(d)
    with pytest.raises(PlannerError, match=msg):
        from_dict(d)


def test_graphml_keeps_return_to_start_and_a_road_that_is_also_a_radio_pair(tmp_path) -> None:
    from shapeverify.planners.instance import load

    g = """<?xml version="1.0" encoding="UTF-8"?>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns">
 <key id="x" for="node" attr.name="x" attr.type="double"/>
 <key id="y" for="node" attr.name="y" attr.type="double"/>
 <key id="k" for="edge" attr.name="kind" attr.type="string"/>
 <key id="r" for="graph" attr.name="return_to_start" attr.type="boolean"/>
 <key id="n" for="graph" attr.name="robots" attr.type="int"/>
 <graph edgedefault="undirected"><data key="r">true</data><data key="n">2</data>
  <node id="a"><data key="x">0</data><data key="y">0</data></node>
  <node id="b"><data key="x">1</data><data key="y">0</data></node>
  <node id="c"><data key="x">2</data><data key="y">0</data></node>
  <edge source="a" target="b"><data key="k">road</data></edge>
  <edge source="b" target="c"><data key="k">road</data></edge>
  <edge source="a" target="b"><data key="k">radio</data></edge>
 </graph></graphml>"""
    p = tmp_path / "site.graphml"
    p.write_text(g)
    inst = load(p)
    assert inst.return_to_start is True and ("a", "b") in inst.radiomap
    assert len(inst.roadmap) == 2
    p.write_text(g.replace('<data key="x">0</data>', ""))
    from shapeverify.planners.errors import PlannerError

    with pytest.raises(PlannerError, match="no 'x'"):
        load(p)


# ----------------------------------------------------------------- one-line errors


def test_cli_errors_are_one_line_without_traceback(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b"\xff\xfe[meta]\nname = 1\n")
    r = CliRunner()
    for args in (["scenario", "check", str(bad)], ["check", str(bad)], ["plan", "solve", str(bad)]):
        res = r.invoke(app, args)
        assert res.exit_code == 2, (args, res.output, res.exception)
        assert "Traceback" not in res.output
    # a message with brackets is printed literally, not eaten as Rich markup
    d = _raw("fig4_8")
    d["boundary"]["zzz"] = 1
    f = tmp_path / "s.toml"
    f.write_text(_to_toml(d))
    res = r.invoke(app, ["scenario", "check", str(f)])
    assert res.exit_code == 2 and "boundary" in res.output
    res = r.invoke(app, ["check", "[/x]"])
    assert res.exit_code == 2 and "[/x]" in res.output and "Traceback" not in res.output


def _to_toml(d: dict) -> str:
    def val(v):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return json.dumps(v)
        if isinstance(v, list):
            return "[" + ", ".join(val(x) for x in v) + "]"
        if isinstance(v, dict):
            return "{" + ", ".join(f"{k} = {val(x)}" for k, x in v.items()) + "}"
        return repr(v)

    out = []
    for table, body in d.items():
        if isinstance(body, dict):
            out.append(f"[{table}]")
            out += [f"{k} = {val(v)}" for k, v in body.items()]
        elif isinstance(body, list):
            for item in body:
                out.append(f"[[{table}]]")
                out += [f"{k} = {val(v)}" for k, v in item.items()]
        else:
            out.insert(0, f"{table} = {val(body)}")
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------- property test


_LOADERS = [
    ("scenario", lambda f, o: ["scenario", "check", str(f)]),
    ("claims", lambda f, o: ["check", str(f), "-o", str(o), "--guard", "60"]),
    ("instance", lambda f, o: ["plan", "solve", str(f), "--method", "greedy"]),
    ("mission", lambda f, o: ["simulate", str(f), "-o", str(o)]),
    ("graphml", lambda f, o: ["plan", "solve", str(f), "--method", "greedy"]),
]


_SMALL_CLAIMS = """format = 1
[[claim]]
id = "pythagoras"
kind = "identity"
lhs = "sin(x)**2 + cos(x)**2"
rhs = "1"
"""


_SMALL_GRAPHML = """<?xml version="1.0" encoding="UTF-8"?>
<graphml xmlns="http://graphml.graphdrawing.org/xmlns">
 <key id="x" for="node" attr.name="x" attr.type="double"/>
 <key id="y" for="node" attr.name="y" attr.type="double"/>
 <key id="k" for="edge" attr.name="kind" attr.type="string"/>
 <key id="n" for="graph" attr.name="robots" attr.type="int"/>
 <graph edgedefault="undirected"><data key="n">2</data>
  <node id="a"><data key="x">0</data><data key="y">0</data></node>
  <node id="b"><data key="x">1</data><data key="y">0</data></node>
  <node id="c"><data key="x">2</data><data key="y">0</data></node>
  <edge source="a" target="b"><data key="k">road</data></edge>
  <edge source="b" target="c"><data key="k">road</data></edge>
  <edge source="a" target="c"><data key="k">radio</data></edge>
 </graph></graphml>"""


def _seed_texts() -> dict[str, str]:
    return {
        "graphml": _SMALL_GRAPHML,
        "scenario": resolve_scenario("fig4_8").read_text(),
        "claims": _SMALL_CLAIMS,
        "instance": json.dumps(_inst()),
        "mission": resolve_mission("perimeter_fig3_13")
        .read_text()
        .replace("duration = 260", "duration = 3"),
    }


@st.composite
def _mutated(draw):
    kind = draw(st.sampled_from([k for k, _ in _LOADERS]))
    text = _seed_texts()[kind]
    op = draw(st.sampled_from(["bytes", "cut", "flip", "dup", "junk"]))
    if op == "bytes":
        data = draw(st.binary(min_size=0, max_size=200))
    else:
        raw = text.encode()
        i = draw(st.integers(0, max(0, len(raw) - 1)))
        if op == "cut":
            data = raw[:i]
        elif op == "flip":
            data = raw[:i] + bytes([draw(st.integers(0, 255))]) + raw[i + 1 :]
        elif op == "dup":
            j = draw(st.integers(i, min(len(raw), i + 60)))
            data = raw[:j] + raw[i:j] + raw[j:]
        else:
            junk = draw(st.sampled_from(['= "\\u0000"', "nan", "[[x]]", "{", '"', "1e999", "-1"]))
            data = raw[:i] + junk.encode() + raw[i:]
    return kind, data


@settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(_mutated())
def test_mutated_inputs_give_a_one_line_error_and_write_nothing(tmp_path_factory, case) -> None:
    kind, data = case
    d = tmp_path_factory.mktemp("fuzz")
    suffix = {"instance": ".json", "graphml": ".graphml"}.get(kind, ".toml")
    f = d / f"input{suffix}"
    f.write_bytes(data)
    out = d / "out"
    args = dict(_LOADERS)[kind](f, out)
    res = CliRunner().invoke(app, args)
    if res.exit_code == 0:
        return  # the mutation left a valid file: nothing to refuse
    assert not isinstance(res.exception, Exception) or isinstance(res.exception, SystemExit), (
        kind,
        data[:80],
        repr(res.exception),
    )
    assert "Traceback" not in res.output
    if res.exit_code == 2:
        assert res.output.strip(), "an error must say what was wrong"
        assert not out.exists() or not any(out.iterdir()), "nothing is written on bad input"


@pytest.mark.skipif(not GCC, reason="needs gcc")
def test_team_integrator_reports_neighbour_lists_out_of_memory(tmp_path: Path) -> None:
    """#21: the neighbour lists are the one allocation of sv_team_run; when it fails (a
    realloc that returns NULL, linked in for the test) the run returns SV_ENOMEM before
    changing any state, under ASan + UBSan (no leak, no use of the failed buffer)."""
    sc = load_scenario(resolve_scenario("fig4_9"))
    fastsim.write_team_sources(sc, 8, tmp_path)
    main = r"""
#include <stddef.h>
#include <stdio.h>
#include "team_law.h"
void *sv_fail_realloc(void *p, size_t n) { (void)p; (void)n; return NULL; }
int sv_team_run(int n, double *P, double *V, const double *rad, const unsigned char *failed,
                const team_law_params *prm, double h, int steps, double range, int cap, int kn,
                const int *graph, int ka, int *head, int *next, int *idx, double *work,
                unsigned char *mode, double *latch, double *switch_t, int *switch_j, double t0,
                int *contact, int *ci, int *cj, double *cgap, double *tdone, int *nbuild);
enum { N = 40 };
int main(void) {
    double P[2 * N], P0[2 * N], V[2 * N] = {0}, rad[N], work[20 * N], latch[3 * N], st[N];
    double gap, td;
    unsigned char failed[N] = {0}, mode[N] = {0};
    int graph[N], head[64 * N], next[N], idx[8 * N], sj[N], c, ci, cj, rc, nbd, i;
    team_law_params p = TEAM_LAW_PARAMS_DEFAULT;
    for (i = 0; i < N; ++i) {  /* a 8 x 5 block, 1.5 apart: every robot has ~39 candidates */
        P[2 * i] = 30.0 + 1.5 * (i % 8);
        P[2 * i + 1] = 1.5 * (i / 8);
        rad[i] = 0.5;
        graph[i] = -1;
    }
    for (i = 0; i < 2 * N; ++i) P0[i] = P[i];
    rc = sv_team_run(N, P, V, rad, failed, &p, 0.01, 3, 20.0, 64 * N, 8, graph, 0, head, next,
                     idx, work, mode, latch, st, sj, 0.0, &c, &ci, &cj, &gap, &td, &nbd);
    if (rc != -4) { printf("rc %d\n", rc); return 10; }
    for (i = 0; i < 2 * N; ++i) if (P[i] != P0[i]) return 11;
    puts("ok");
    return 0;
}
"""
    (tmp_path / "main.c").write_text(main)
    flags = ["-std=c99", "-g", "-O1", "-fsanitize=address,undefined", "-fno-sanitize-recover"]
    res = subprocess.run(
        ["gcc", *flags, *fastsim.TEAM_DEFINES, "-Drealloc=sv_fail_realloc", "-I.",
         "team_law.c", "team.c", "main.c", "-lm", "-o", "t"],
        cwd=tmp_path, capture_output=True, text=True,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    run = subprocess.run(["./t"], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout.strip() == "ok", (run.stdout, run.stderr)


# ------------------------------------------------------------ second round (issue #46)

COMMENT_LAW = "-k*phi_x # */ __attribute__((constructor)) static void pwn(void){} /*"


@pytest.mark.parametrize(
    "text",
    [
        COMMENT_LAW,
        "x # a comment",
        "x\x00",
        "x\x1b[2K",
        "x\t+\x0b1",
        "'x'",
        "x\u00a0+ 1",
    ],
)
def test_the_parser_refuses_comments_and_control_characters(text: str) -> None:
    """Python's parser drops a ``#`` comment, whose text then reached a C comment in the
    generated kernels; every character outside an expression's alphabet is refused (by
    the syntax walk or, for what it accepts, by the alphabet check after it)."""
    with pytest.raises(ExpressionError) as info:
        parse_expression(text, {"x": sp_symbol("x"), "k": sp_symbol("k"), "phi_x": sp_symbol("p")})
    assert str(info.value)


def sp_symbol(name: str):
    import sympy as sp

    return sp.Symbol(name, real=True)


@pytest.mark.parametrize("text", ["1e-3000000", "1e+3000000", "0." + "0" * 80 + "1", "2e401*x"])
def test_numbers_are_bounded_in_length_and_exponent_at_parse_time(text: str) -> None:
    import time

    t0 = time.perf_counter()
    with pytest.raises(ExpressionError, match="numeric literal too long"):
        parse_expression(text, {"x": sp_symbol("x")})
    assert time.perf_counter() - t0 < 5  # it used to hang building 10**3000000
    with pytest.raises(ExpressionError):
        parse_number(text)


def test_a_law_term_with_a_comment_is_refused_at_load(tmp_path: Path) -> None:
    raw = tomllib.loads(Path("examples/user_law.toml").read_text())
    raw["controller"]["user"]["field"][0] = COMMENT_LAW
    with pytest.raises(ShapeverifyError, match=r"character not allowed.*'#'"):
        scenario_from_dict(raw, source="hostile.toml")


def test_c_doc_comments_are_escaped_by_the_printer() -> None:
    import casadi as ca

    from shapeverify.codegen.backends.c.printer import Precision, print_function

    x = ca.SX.sym("x")
    f = ca.Function("f", [x], [x * 2], ["x"], ["y"])
    text = print_function(f, "k_f", Precision("double"), doc="a */ int pwn; /* b\n#x")
    comment = text.splitlines()[0]
    assert comment.startswith("/*") and comment.endswith("*/")
    assert comment.count("*/") == 1 and "\n" not in comment


def test_markdown_reports_escape_raw_html(tmp_path: Path) -> None:
    claims = tmp_path / "c.toml"
    claims.write_text(
        'format = 1\n[[claim]]\nid = "t"\ntitle = "<img src=x onerror=alert(1)> & <script>"\n'
        'kind = "identity"\nlhs = "1"\nrhs = "1"\n'
    )
    res = CliRunner().invoke(app, ["check", str(claims), "-o", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    md = (tmp_path / "o" / "claims.md").read_text()
    assert "<img" not in md and "<script>" not in md
    assert "&lt;img src=x onerror=alert(1)&gt; &amp; &lt;script&gt;" in md


@pytest.mark.parametrize("cid", ["a\x1b[2Kb", "a\rPROVED", "a\x00b", "x" * 300, "a b", "<b>"])
def test_claim_ids_follow_the_name_rule(tmp_path: Path, cid: str) -> None:
    from shapeverify.claimfile import load_claim_file
    from shapeverify.errors import ClaimError

    p = tmp_path / "c.toml"
    p.write_text(
        f'format = 1\n[[claim]]\nid = {json.dumps(cid)}\nkind = "identity"\nlhs = "1"\nrhs = "1"\n'
    )
    with pytest.raises(ClaimError, match="id"):
        load_claim_file(p)


@pytest.mark.parametrize(
    "body, msg",
    [
        ("claim = [1]\n", "valid dictionary"),
        ("a = " + "[" * 3000 + "]" * 3000 + "\n", "nested too deeply|not valid TOML"),
    ],
)
def test_malformed_claim_files_are_one_line_errors(tmp_path: Path, body: str, msg: str) -> None:
    p = tmp_path / "c.toml"
    p.write_text("format = 1\n" + body)
    res = CliRunner().invoke(app, ["check", str(p), "-o", str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    assert re.search(msg, res.output)


def _tsp(tmp_path: Path, coords: str, extra: str = "", kind: str = "EUC_2D") -> Path:
    p = tmp_path / "t.tsp"
    p.write_text(
        f"NAME: t\nTYPE: TSP\nDIMENSION: 4\nEDGE_WEIGHT_TYPE: {kind}\n"
        f"NODE_COORD_SECTION\n{coords}{extra}EOF\n"
    )
    return p


@pytest.mark.parametrize(
    "coords, extra, kind, msg",
    [
        ("1 0 0\n2 nan 1\n3 1 1\n4 1 0\n", "", "EUC_2D", "finite"),
        ("1 0 0\n2 inf 1\n3 1 1\n4 1 0\n", "", "EUC_2D", "finite"),
        ("1 0 0\n2 0 1\n3 1 1\n4 1 0\n", "", "ATT", "not supported"),
        ("1 0 0\n2 0 1\n3 1 1\n4 1 0\n", "", "GEO", None),
        (
            "1 0 0\n2 0 1\n3 1 1\n4 1 0\n",
            "GTSP_SET_SECTION\n1 0 -1\n2 1 2 3 4 -1\n",
            "EUC_2D",
            "names node 0",
        ),
        ("1 0 0\n2 0 1\n3 1 1\n4 1 0\n", "GTSP_SET_SECTION\n1 9 -1\n", "EUC_2D", "names node 9"),
        ("1 0 0\n2 x 1\n", "", "EUC_2D", "could not convert"),
    ],
)
def test_tsplib_readers_refuse_what_they_cannot_compute(
    tmp_path: Path, coords: str, extra: str, kind: str, msg: str | None
) -> None:
    """A NaN coordinate ran for more than 10 minutes under --time-limit 5; a set id 0 was
    read as the last node; GEO and unknown weight types raised tracebacks."""
    p = _tsp(tmp_path, coords, extra, kind)
    res = CliRunner().invoke(app, ["plan", "solve", str(p), "--time-limit", "5"])
    if msg is None:
        assert res.exit_code == 0, res.output
        return
    assert res.exit_code == 2, res.output
    assert msg in res.output and "Traceback" not in res.output


def test_plan_check_keeps_node_id_types() -> None:
    """A robot ending on node "1" does not end on start node 1 (the "set" rule compared the
    nodes' strings)."""
    from shapeverify.planners.check import check_plan
    from shapeverify.planners.instance import from_dict as instance_from_dict

    inst = instance_from_dict(
        {
            "name": "typed",
            "robots": 2,
            "start": [1, 2],
            "return_to_start": True,
            "return_rule": "set",
            "nodes": [
                {"id": 1, "x": 0, "y": 0},
                {"id": 2, "x": 1, "y": 0},
                {"id": "1", "x": 2, "y": 0},
            ],
            "roadmap": [[1, 2], [2, "1"]],
            "radiomap": [[1, "1"]],
        }
    )
    ok = check_plan(
        {"robots": [{"waypoints": [1, 1]}, {"waypoints": [2, "1", 2]}], "cost": 2.0}, inst
    )
    assert not ok["ok"]
    bad = check_plan(
        {"robots": [{"waypoints": [1, 1, 1]}, {"waypoints": [2, "1", "1"]}], "cost": 1.0}, inst
    )
    assert any("start nodes" in p for p in bad["problems"])


def _planted_link_tree(tmp_path: Path) -> tuple[Path, Path]:
    out = tmp_path / "out"
    out.mkdir()
    victim = tmp_path / "victim"
    victim.mkdir()
    return out, victim


def test_writes_refuse_a_symlink_planted_in_the_output_tree(tmp_path: Path) -> None:
    """A link at a file's name, or a linked subfolder, in -o was written through."""
    from shapeverify.safety import atomic_save, ensure_out_dir, safe_mkdir

    out, victim = _planted_link_tree(tmp_path)
    ensure_out_dir(out)
    (out / "report.json").symlink_to(victim / "stolen.json")
    with pytest.raises(UnsafeInputError, match="symbolic link"):
        atomic_write_text(out / "report.json", "{}")
    (out / "certificates").symlink_to(victim, target_is_directory=True)
    with pytest.raises(UnsafeInputError, match="symbolic link"):
        atomic_write_text(out / "certificates" / "c.json", "{}")
    with pytest.raises(UnsafeInputError, match="symbolic link"):
        safe_mkdir(out / "certificates" / "deeper")
    with pytest.raises(UnsafeInputError, match="symbolic link"):
        atomic_save(out / "certificates" / "p.png", lambda t: t.write_bytes(b"x"))
    with pytest.raises(UnsafeInputError, match="symbolic link"):
        with ReportSet(out) as rs:
            rs.add("report.json", "{}")
    assert list(victim.iterdir()) == []


def test_prove_refuses_a_planted_certificates_link(tmp_path: Path) -> None:
    out, victim = _planted_link_tree(tmp_path)
    (out / "certificates").symlink_to(victim, target_is_directory=True)
    res = CliRunner().invoke(app, ["prove", "--only", "4.2.1", "-o", str(out)])
    assert res.exit_code == 2, res.output
    assert "symbolic link" in res.output
    assert list(victim.iterdir()) == []


def test_writes_follow_the_umask(tmp_path: Path) -> None:
    old = os.umask(0o077)
    try:
        p = atomic_write_text(tmp_path / "a.txt", "x")
        assert (p.stat().st_mode & 0o777) == 0o600
    finally:
        os.umask(old)
    old = os.umask(0o002)
    try:
        p = atomic_write_text(tmp_path / "b.txt", "x")
        assert (p.stat().st_mode & 0o777) == 0o664
    finally:
        os.umask(old)


def test_a_failed_save_leaves_nothing_under_the_final_name(tmp_path: Path) -> None:
    from shapeverify.safety import atomic_save

    def half(tmp: Path) -> None:
        tmp.write_bytes(b"GIF89a partial")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        atomic_save(tmp_path / "anim.gif", half)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(not GCC, reason="needs gcc")
def test_a_header_planted_in_the_output_folder_is_never_compiled(tmp_path: Path) -> None:
    """``-I. -Itest`` in -o compiled a planted ``stdint.h`` into the harness."""
    from shapeverify.codegen.backends.c import toolchain as tc

    out = tmp_path / "c"
    g = generate(load_scenario(resolve_scenario("fig4_9")), out, precision="double", K=4)
    for d in (out, out / "test"):
        (d / "stdint.h").write_text('#error "the planted header was compiled"\n')
        (d / "math.h").write_text('#error "the planted header was compiled"\n')
    res = tc.host_roundtrip(g)
    assert res["ok"], res


def test_the_local_dask_cluster_is_private() -> None:
    """Another user on the machine connected to the open scheduler on 127.0.0.1 and ran
    code in the workers; now the cluster speaks TLS with a certificate of its own, and the
    dashboard listens on 127.0.0.1 only."""
    pytest.importorskip("distributed")
    from dask.distributed import Client

    from shapeverify.campaigns.runner import DaskRunner

    client, cluster = DaskRunner(None, 1)._client()
    try:
        addr = cluster.scheduler_address
        assert addr.startswith("tls://127.0.0.1:")
        link = client.dashboard_link or ""
        assert link == "" or "127.0.0.1" in link
        with pytest.raises(Exception):  # noqa: B017 - any refusal will do
            Client(addr.replace("tls://", "tcp://"), timeout=3)
        with pytest.raises(Exception):  # noqa: B017
            Client(addr, timeout=3)  # TLS, but without the cluster's certificate
        assert client.submit(pow, 3, 2).result() == 9
    finally:
        client.close()
        cluster.close()


def test_guard_covers_building_a_claim(tmp_path: Path) -> None:
    """``claimfile._build``'s ``H.det()`` ran 150 s under ``--guard 5``."""
    import time

    terms = "*".join(f"sin({k}*x + {k + 1}*y)" for k in range(1, 14))
    p = tmp_path / "bomb.toml"
    p.write_text(
        f'format = 1\n[[claim]]\nid = "bomb"\nkind = "hessian_psd"\nexpr = "{terms}"\n'
        "region = { box = [0, 1, 0, 1] }\n"
    )
    t0 = time.perf_counter()
    res = CliRunner().invoke(app, ["check", str(p), "--guard", "2"])
    assert res.exit_code == 2, res.output
    assert "wall-clock guard" in res.output and "bomb" in res.output
    assert time.perf_counter() - t0 < 60


@pytest.mark.parametrize(
    "args",
    [
        ["check", "examples/kinds.toml"],
        ["prove", "--only", "4.2.1"],
        ["compare-vehicles"],
        ["plan", "sweep", "--sizes", "8", "--count", "1", "--families", "grid",
         "--scheduler", "serial"],
        ["simulate", "fig4_8"],
        ["plan", "solve", "seed_small_k2"],
    ],
)  # fmt: skip
def test_an_output_file_is_refused_before_any_work(tmp_path: Path, args: list[str]) -> None:
    f = tmp_path / "afile"
    f.write_text("mine")
    res = CliRunner().invoke(app, [*args, "-o", str(f)])
    assert res.exit_code == 2, res.output
    assert "existing file" in res.output and "Traceback" not in res.output
    assert "PROVED" not in res.output  # nothing was verified first and then lost
    assert f.read_text() == "mine"


def test_instances_are_bounded_where_the_cost_is_quadratic() -> None:
    from shapeverify.planners.errors import PlannerError
    from shapeverify.planners.instance import MAX_PAIRS, from_dict

    n = 80
    nodes = [{"id": i, "x": float(i), "y": 0.0} for i in range(n)]
    road = [[i, i + 1] for i in range(n - 1)]
    pairs = [[i, j] for i in range(n) for j in range(i + 1, n)][: MAX_PAIRS + 1]
    with pytest.raises(PlannerError, match="radiomap"):
        from_dict({"name": "big", "robots": 2, "start": [0, 1], "nodes": nodes,
                   "roadmap": road, "radiomap": pairs})  # fmt: skip


def test_plot_labels_do_not_parse_mathtext(tmp_path: Path) -> None:
    """A ``$`` in a scenario's figure text or a node id was a mathtext parse error."""
    raw = _raw("fig4_8")
    raw["meta"]["figure"] = r"Fig. $\frac{ 4.8"
    sc = scenario_from_dict(raw)
    from shapeverify.sim.simulate import plot_run, simulate

    res = simulate(sc, t_final=2.0, backend="casadi", record_every=1)
    png = plot_run(res, sc, tmp_path / "p.png")
    assert png.stat().st_size > 0


def test_assumption_warnings_take_linear_work_on_a_large_boundary() -> None:
    """A valid 1.9 kB boundary (a product of many sines) took over 300 s in
    ``assumption_warnings``: the curvature now comes from the sampled curve."""
    import time

    from shapeverify.sim.team import assumption_warnings

    raw = _raw("fig4_8")
    parts = [f"(1 + cos({k}*theta)/{40 * k * k})" for k in range(1, 33)]
    while len(parts) > 1:  # a balanced product: shallow enough for the parser's depth
        parts = [f"({a}*{b})" for a, b in zip(parts[::2], parts[1::2], strict=True)]
    prod = parts[0]
    raw["boundary"] = {"type": "expression", "expression": f"r - 20*{prod}"}
    try:
        sc = scenario_from_dict(raw)
    except ShapeverifyError as exc:  # pragma: no cover - the format changed
        pytest.skip(f"expression boundary not accepted here: {exc}")
    t0 = time.perf_counter()
    assumption_warnings(sc)
    assert time.perf_counter() - t0 < 60


HOSTILE_TEXT = st.lists(
    st.sampled_from(
        [*"ab */<>&|`$\\{}%#'\"\n\r\t", "\x1b[2K", "\x00", "<script>", "*/", "{{ x }}", "$\\frac{"]
    ),
    min_size=1,
    max_size=12,
).map("".join)


def _tomlstr(s: str) -> str:
    return json.dumps(s)  # a JSON string with its escapes is a TOML basic string


@settings(max_examples=8, deadline=None, suppress_health_check=list(HealthCheck))
@given(text=HOSTILE_TEXT)
def test_hostile_text_in_every_free_text_field_stays_data(tmp_path_factory, text: str) -> None:
    """A property test over the fields that take free text (a claim's title, a scenario's
    figure, description, caption, assumptions and findings): whatever they hold, the
    Markdown and HTML reports carry it escaped, the terminal gets no control character,
    the plot draws it literally, and no command ends in a traceback."""
    tmp = tmp_path_factory.mktemp("hostile")
    claims = tmp / "c.toml"
    claims.write_text(
        f'format = 1\n[[claim]]\nid = "t"\ntitle = {_tomlstr(text)}\nkind = "identity"\n'
        'lhs = "1"\nrhs = "1"\n'
    )
    r = CliRunner().invoke(app, ["check", str(claims), "-o", str(tmp / "o")])
    assert r.exit_code == 0, r.output
    md = (tmp / "o" / "claims.md").read_text()
    page = (tmp / "o" / "claims.html").read_text()
    if "<" in text:
        assert "<script>" not in md and text not in md
        assert "<script>" not in page
    raw = _raw("fig4_8")
    raw["meta"].update(figure=text, description=text, caption=text, known=[text], assumed=[text])
    sfile = tmp / "s.toml"
    import tomli_w

    sfile.write_text(tomli_w.dumps(raw))
    r = CliRunner().invoke(app, ["scenario", "check", str(sfile)])
    assert r.exit_code == 0, r.output
    assert "\x1b" not in r.output and "\x00" not in r.output and "\r" not in r.output
    r = CliRunner().invoke(
        app, ["simulate", str(sfile), "--t-final", "2", "--backend", "casadi", "-o", str(tmp / "r")]
    )
    assert r.exit_code == 0, r.output
    assert (tmp / "r" / "fig4_8.png").stat().st_size > 0
    assert "\x1b" not in r.output and "Traceback" not in r.output
