"""The figure gallery (#24): each figure scenario states its caption's point as checks,
`simulate --check` evaluates them, and `shapeverify figures` writes the gallery."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.reports.gallery import figure_scenarios


def test_every_figure_scenario_states_checks() -> None:
    names = figure_scenarios()
    assert {"fig4_8", "fig4_10", "fig5_3_i", "fig5_4a"} <= set(names)


def test_simulate_check_evaluates_the_figures_point(tmp_path: Path) -> None:
    r = CliRunner().invoke(app, ["simulate", "fig4_10", "-o", str(tmp_path), "--check", "--strict"])
    assert r.exit_code == 1
    assert "check no_contact: VIOLATED" in r.output and "known:" in r.output


def test_gallery_on_a_reduced_horizon(tmp_path: Path) -> None:
    r = CliRunner().invoke(
        app, ["figures", "-o", str(tmp_path), "--only", "fig4_8", "--only", "fig5_3_i",
              "--t-scale", "0.1"],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    d = json.loads((tmp_path / "figures.json").read_text())
    assert [f["scenario"] for f in d["figures"]] == ["fig4_8", "fig5_3_i"]
    conv = next(c for c in d["figures"][0]["checks"] if c["kind"] == "converged_by")
    assert conv["verdict"] == "not evaluated"  # the horizon was shortened, not a failure
    page = (tmp_path / "figures.html").read_text()
    assert 'name="viewport"' in page and 'href="#fig4_8"' in page and "data:image/png" in page
    assert "The seed's caption:" in page and "converging towards a star shaped boundary" in page


def test_fig5_3_variants_start_alike_and_their_final_positions_are_compared():
    """Fig. 5.3: a seeded jittered ring, the same start in all four variants, numbered by
    angle so that the path graph links neighbours closer than Δ; the caption's "difference
    in the final positions" is a check against another variant: collision avoidance (ii)
    moves the team (HELD), proximity maintenance (iii) hardly does (VIOLATED, a finding)."""
    import numpy as np

    from shapeverify.reports.figure_checks import evaluate
    from shapeverify.reports.gallery import run_shipped
    from shapeverify.scenario import load_scenario, resolve_scenario
    from shapeverify.sim.simulate import simulate

    scs = {v: load_scenario(resolve_scenario(f"fig5_3_{v}")) for v in ("i", "ii", "iii")}
    P = scs["i"].initial_positions()
    assert np.array_equal(P, scs["iii"].initial_positions())
    assert np.linalg.norm(np.diff(P, axis=0), axis=1).max() < float(scs["iii"].controller.Delta)
    got = {}
    for v in ("ii", "iii"):
        res = simulate(scs[v], record_every=10)
        checks = [c for c in scs[v].check if c.kind == "final_positions_differ"]
        got[v] = evaluate(checks, res, run_other=run_shipped)[0]
    assert got["ii"]["verdict"] == "held" and "fig5_3_i" in got["ii"]["value"]
    assert got["iii"]["verdict"] == "violated"
    short = evaluate(
        [c for c in scs["ii"].check if c.kind == "final_positions_differ"],
        simulate(scs["ii"], t_final=1.0),
        shortened=True,
        run_other=run_shipped,
    )
    assert short[0]["verdict"] == "not evaluated"  # fmt: skip


def test_linked_robots_must_start_within_delta():
    import tomllib

    from shapeverify.errors import ScenarioError
    from shapeverify.scenario import resolve_scenario, scenario_from_dict
    from shapeverify.sim.simulate import simulate

    d = tomllib.loads(resolve_scenario("fig5_3_iii").read_text())
    d["robots"]["layout"] = {"kind": "random_annulus", "seed": 3, "r_min": 27, "r_max": 36}
    with pytest.raises(ScenarioError, match="linked in G\\^d"):
        simulate(scenario_from_dict(d), t_final=0.1)


@pytest.mark.parametrize("name", ["fig5_4a", "fig5_4b"])
def test_fig5_4_teams_reach_the_disjoint_boundaries(name: str, tmp_path: Path) -> None:
    """Fig. 5.4: with the harmonic union shape function the team converges to the three
    boundaries from the seeded start, with no contact (every check of the scenario holds);
    the saturated product did not within t = 400."""
    r = CliRunner().invoke(app, ["simulate", name, "-o", str(tmp_path), "--check", "--strict"])
    assert r.exit_code == 0, r.output
    for kind in ("no_contact", "near_boundary_at_end", "converged_by"):
        assert f"check {kind}" in r.output
    assert "VIOLATED" not in r.output


def test_fig4_10_corrected_shows_the_caption_where_the_printed_law_collides(tmp_path: Path):
    """Fig. 4.10: on the corrected variant's instance the printed vorticity term still
    meets a contact between two mobile robots; modulated by f over the active neighbours
    (the text after Eq. (4.8)) the team converges with no contact (both backends agree)."""
    from shapeverify.scenario import load_scenario, resolve_scenario
    from shapeverify.sim.simulate import simulate

    sc = load_scenario(resolve_scenario("fig4_10_corrected"))
    assert sc.controller.vorticity == "active"
    ok = simulate(sc, backend="c")
    assert not [e for e in ok.events if e["kind"] == "contact"]
    assert ok.converged_at is not None and ok.converged_at <= 1500
    printed = sc.model_copy(
        update={"controller": sc.controller.model_copy(update={"vorticity": "printed"})}
    )
    bad = simulate(printed, backend="c")
    contacts = [e for e in bad.events if e["kind"] == "contact"]
    assert contacts and all(i not in (0, 1, 2) for i in contacts[0]["robots"])
    cas = simulate(sc, backend="casadi", t_final=300, record_every=ok.settings["record_every"])
    n = len(cas.t)
    assert np.allclose(cas.traj[-1], ok.traj[n - 1], atol=1e-6)
