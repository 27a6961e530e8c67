"""The docs are executable (#38): every shell command in the README's and the docs'
fenced ``bash`` blocks runs here, from a scratch folder outside the clone, with the exit
code the text states (``# exit N`` at the end of the line; 0 otherwise).  A new command
is tested the day it is written.

Skipped, and why: the install lines (``pip install``, ``.ci/…``) — they are what CI runs
to get here; and a line marked ``# not run here: …`` says why itself (a campaign whose
full size the text states, run here at a smaller size on the next line)."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
_FENCE = re.compile(r"^```(?:bash|sh|console)\s*\n(.*?)^```", re.M | re.S)


def commands(path: Path) -> list[tuple[str, int]]:
    """The shell commands of ``path``'s bash blocks with their stated exit codes."""
    out = []
    for block in _FENCE.findall(path.read_text(encoding="utf-8")):
        for raw in block.splitlines():
            line = raw.strip()
            if not line or line.startswith("#"):
                continue
            m = re.search(r"\s#(\s|$)", line)
            cmd, comment = (line[: m.start()], line[m.end() :]) if m else (line, "")
            if "not run here" in comment:
                continue
            if re.search(r"\bpip install\b|\.ci/|^bash \.ci", cmd):
                continue
            code = re.match(r"\s*exit (\d+)", comment)
            out.append((cmd.strip(), int(code.group(1)) if code else 0))
    return out


def _cases() -> list[tuple[str, str, int]]:
    """Every documented command once: a line the README and the tour share runs the first
    time it appears (the commands are idempotent and share one scratch folder)."""
    out, seen = [], set()
    for p in DOCS:
        for c, rc in commands(p):
            if (c, rc) not in seen:
                seen.add((c, rc))
                out.append((p.relative_to(ROOT).as_posix(), c, rc))
    return out


CASES = _cases()


def test_the_readme_has_commands() -> None:
    assert len([c for c in CASES if c[0] == "README.md"]) >= 5


@pytest.fixture(scope="module")
def scratch(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """One scratch folder for all the commands, in order (a later line reads what an
    earlier one wrote, as a user's shell would)."""
    return tmp_path_factory.mktemp("tour")


@pytest.mark.parametrize("doc, cmd, rc", CASES, ids=[f"{d}:{c[:60]}" for d, c, _ in CASES])
def test_command_runs_as_documented(scratch: Path, doc: str, cmd: str, rc: int) -> None:
    argv = shlex.split(cmd)
    assert argv[0] in ("shapeverify", "python3", "python"), f"{doc}: {cmd}"
    if argv[0] == "shapeverify":
        argv = [sys.executable, "-m", "shapeverify", *argv[1:]]
    else:
        argv = [sys.executable, *argv[1:]]
    env = {**os.environ, "COLUMNS": "100"}
    res = subprocess.run(
        argv, cwd=scratch, capture_output=True, text=True, timeout=900, env=env, check=False
    )
    assert res.returncode == rc, f"{doc}: `{cmd}` exited {res.returncode}, the text says {rc}\n" + (
        res.stdout[-2000:] + res.stderr[-3000:]
    )
    assert "Traceback" not in res.stderr, res.stderr[-3000:]


_PY = re.compile(r"^```python\s*\n(.*?)^```", re.M | re.S)
PY_CASES = [
    (p.relative_to(ROOT).as_posix(), k, code)
    for p in DOCS
    for k, code in enumerate(_PY.findall(p.read_text(encoding="utf-8")))
]


@pytest.mark.parametrize("doc, k, code", PY_CASES, ids=[f"{d}:python{k}" for d, k, _ in PY_CASES])
def test_python_example_runs_as_documented(tmp_path: Path, doc: str, k: int, code: str) -> None:
    """Every ``python`` block of the README and the docs runs, in a fresh interpreter from
    a scratch folder, without an error."""
    res = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True,
        timeout=900, check=False,
    )  # fmt: skip
    assert res.returncode == 0, f"{doc} python block {k}:\n{res.stderr[-3000:]}"


def test_the_readme_has_a_python_example() -> None:
    assert any(d == "README.md" for d, _, _ in PY_CASES)
