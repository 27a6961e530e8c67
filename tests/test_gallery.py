"""The figure gallery (#24): each figure scenario states its caption's point as checks,
`simulate --check` evaluates them, and `shapeverify figures` writes the gallery."""

from __future__ import annotations

import json
from pathlib import Path

from typer.testing import CliRunner

from shapeverify.cli import app
from shapeverify.gallery import figure_scenarios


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
