"""The docs (#23): Sphinx builds the user guide and the API reference from the docstrings
with warnings as errors, and the reference documents the public entry points."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_sphinx_builds_the_docs_with_warnings_as_errors(tmp_path: Path) -> None:
    pytest.importorskip("sphinx", reason="pip install -e '.[dev]' installs Sphinx")
    out = tmp_path / "html"
    run = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html", "-q",
         str(ROOT / "docs"), str(out)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    api = (out / "api.html").read_text(encoding="utf-8")
    names = (
        "shapeverify.api.simulate",
        "shapeverify.user_law.UserLaw",
        "shapeverify.engine.composed.Composed",
        "shapeverify.claimfile.load_claims",
        # the shape model's section (it named the pre-model/ modules and rendered empty)
        "shapeverify.model.boundaries.star",
        "shapeverify.model.navigation.ShapeModel",
    )
    for name in names:
        assert f'id="{name}"' in api, name
    assert "User guide" in (out / "guide.html").read_text(encoding="utf-8")
