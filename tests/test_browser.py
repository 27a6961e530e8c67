"""Reports checked in a real browser (#23): headless Chromium (Debian's
chromium-headless-shell, installed by .ci/setup-embedded) renders the ledger's
verification.html, planners.html and a user's claims.html to screenshots, and the rendered
DOM holds each page's key elements, the viewport tag and a table of contents whose links
all have targets."""

from __future__ import annotations

import re
import shutil
import struct
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from shapeverify.cli import app

ROOT = Path(__file__).resolve().parents[1]
BROWSER = next(
    (
        b
        for b in ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
        if shutil.which(b)
    ),
    None,
)
pytestmark = pytest.mark.skipif(
    BROWSER is None, reason="no headless Chromium (bash .ci/setup-embedded installs it)"
)
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars", "--mute-audio"]


def _run(args: list[str], tmp: Path) -> subprocess.CompletedProcess[str]:
    assert BROWSER is not None
    return subprocess.run(
        [BROWSER, *FLAGS, f"--user-data-dir={tmp / 'profile'}", *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )


def _render(page: Path, tmp: Path) -> tuple[tuple[int, int], str]:
    shot = tmp / (page.stem + ".png")
    r = _run([f"--screenshot={shot}", "--window-size=1280,1600", page.as_uri()], tmp)
    assert shot.exists(), r.stderr[-2000:]
    png = shot.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    size = struct.unpack(">II", png[16:24])  # the IHDR chunk's width and height
    dom = _run(["--dump-dom", page.as_uri()], tmp).stdout
    return size, dom


def _toc_targets_exist(dom: str) -> None:
    nav = re.search(r'<nav[^>]*aria-label="Contents".*?</nav>', dom, re.S)
    assert nav, "no table of contents"
    links = re.findall(r'href="#([^"]+)"', nav.group(0))
    assert links
    ids = set(re.findall(r'id="([^"]+)"', dom))
    assert set(links) <= ids, set(links) - ids


def test_verification_report_renders(tmp_path: Path) -> None:
    size, dom = _render(ROOT / "reports" / "verification.html", tmp_path)
    assert size == (1280, 1600)
    assert '<meta name="viewport"' in dom
    assert 'id="statements"' in dom and "Statements of the thesis" in dom
    assert re.search(r'class="card PROVED"><b>\d+</b>', dom)
    assert "<math" in dom  # the statements are MathML
    _toc_targets_exist(dom)


def test_planners_report_renders(tmp_path: Path) -> None:
    size, dom = _render(ROOT / "reports" / "planners.html", tmp_path)
    assert size == (1280, 1600)
    assert '<meta name="viewport"' in dom and "<table" in dom
    assert "data:image/png;base64" in dom  # the plan figures are embedded
    _toc_targets_exist(dom)


def test_user_claims_report_renders(tmp_path: Path) -> None:
    out = tmp_path / "out"
    r = CliRunner().invoke(app, ["check", str(ROOT / "examples" / "regions.toml"), "-o", str(out)])
    assert r.exit_code == 1, r.output  # the example holds two false claims on purpose
    size, dom = _render(out / "claims.html", tmp_path)
    assert size == (1280, 1600)
    assert 'id="gamma-negative-on-disk-18"' in dom and "REFUTED" in dom
    assert "Errata of the seed" not in dom  # a user's report has no seed errata
    _toc_targets_exist(dom)


def test_figure_gallery_renders(tmp_path: Path) -> None:
    size, dom = _render(ROOT / "reports" / "figures.html", tmp_path)
    assert size == (1280, 1600)
    assert '<meta name="viewport"' in dom and "<section" in dom
    assert re.search(r'class="(held|violated)"', dom)
