"""The Python API (#23): documented entry points, the CLI's defaults, a runnable tour."""

from __future__ import annotations

import doctest
import subprocess
import sys
from pathlib import Path

from shapeverify import api

ROOT = Path(__file__).resolve().parents[1]


def test_api_doctests() -> None:
    failed, tried = doctest.testmod(api, optionflags=doctest.ELLIPSIS)
    assert tried >= 4 and failed == 0


def test_api_uses_the_cli_defaults_and_returns_a_figure() -> None:
    sc = api.scenario(api.star(), R0=50, robots=5, radius=1.0, t_final=10)
    res = api.simulate(sc)
    assert res.settings["backend"] == "c" and res.settings["record_every"] == 10
    fig = api.plot(res, sc)
    assert fig.axes and fig.axes[0].get_xlabel() == "x"


def test_the_example_tour_runs(tmp_path: Path) -> None:
    run = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "api_tour.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert "PROVED" in run.stdout and (tmp_path / "api_tour.png").stat().st_size > 1000
