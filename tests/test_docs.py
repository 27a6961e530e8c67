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


def test_the_benchmark_page_is_generated_from_the_results() -> None:
    """docs/benchmarks.md is what benchmarks/tables.py renders from the committed JSON: a
    benchmark re-run that does not regenerate the page fails here."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("tables", ROOT / "benchmarks" / "tables.py")
    assert spec is not None and spec.loader is not None
    tables = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tables)
    page = (ROOT / "docs" / "benchmarks.md").read_text(encoding="utf-8")
    assert page == tables.render(), "run `python3 benchmarks/tables.py`"


def test_the_readme_is_short_and_names_the_thesis() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    assert "Motion Control Strategies for Networked Robot Teams" in text
    assert (ROOT / "CITATION.cff").is_file() and (ROOT / "CHANGELOG.md").is_file()
    for link in ("docs/tour.md", "docs/manual.md", "docs/benchmarks.md"):
        assert link in text and (ROOT / link).is_file(), link
