"""Scenario files: the shipped ones validate; every mistake names file and key."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from shapeverify.errors import ScenarioError
from shapeverify.scenario import load_scenario, resolve_scenario, shipped_scenarios

GOOD = """
format = 1
[meta]
name = "t"
[boundary]
type = "star"
d0 = "pi/2"
[workspace]
R0 = 50
[robots]
count = 5
radius = 1
[robots.layout]
kind = "random_annulus"
seed = 3
r_min = 25
r_max = 40
[controller]
law = "4.3"
"""


def test_all_shipped_scenarios_validate() -> None:
    names = shipped_scenarios()
    for fig in [
        "fig4_8",
        "fig4_9",
        "fig4_10",
        "fig4_11",
        "fig4_14",
        "fig5_3_i",
        "fig5_3_iv",
        "fig5_4a",
        "fig5_4b",
    ]:
        assert fig in names
    for n in names:
        sc = load_scenario(resolve_scenario(n))
        pos = sc.initial_positions()
        assert pos.shape == (sc.robots.count, 2)
        assert np.all(np.hypot(pos[:, 0], pos[:, 1]) <= float(sc.build_workspace().R0))


def test_layout_is_seeded(tmp_path: Path) -> None:
    f = tmp_path / "s.toml"
    f.write_text(GOOD)
    a = load_scenario(f).initial_positions()
    b = load_scenario(f).initial_positions()
    assert np.array_equal(a, b)
    f.write_text(GOOD.replace("seed = 3", "seed = 4"))
    assert not np.array_equal(a, load_scenario(f).initial_positions())


@pytest.mark.parametrize(
    "edit,needle",
    [
        (("radius = 1", "radus = 1"), "robots.radus: unknown key"),
        (('type = "star"', 'type = "blob"'), "boundary"),
        (("R0 = 50", 'R0 = "__import__(1)"'), "workspace.R0"),
        (('d0 = "pi/2"', 'd0 = "pi/zz"'), "zz"),
        (('law = "4.3"', 'law = "9.9"'), "controller.law"),
        (("count = 5", "count = 0"), "robots.count"),
        (("r_max = 40", "r_max = 40\n[[failed]]\nindex = 7"), "failed[0].index = 7"),
        (("[controller]", "[controller]\np1 = 3"), "p1 must be a positive even number"),
    ],
)
def test_mistakes_name_the_key(tmp_path: Path, edit: tuple[str, str], needle: str) -> None:
    f = tmp_path / "bad.toml"
    f.write_text(GOOD.replace(*edit))
    with pytest.raises(ScenarioError) as info:
        load_scenario(f).initial_positions()
    assert str(f) in str(info.value)
    assert needle in str(info.value), str(info.value)


def test_not_toml_and_missing(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text("[meta\nname=1")
    with pytest.raises(ScenarioError, match="not valid TOML"):
        load_scenario(f)
    with pytest.raises(ScenarioError, match="no such scenario"):
        load_scenario(tmp_path / "nope.toml")
    with pytest.raises(ScenarioError, match="shipped"):
        resolve_scenario("nope")
