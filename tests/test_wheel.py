"""The wheel (#23): built from this tree, installed into a fresh folder (not the editable
install), it runs a small `prove --only` and `plan solve` — so package data, templates,
scenarios, missions and the ledger's vendored data all ship in it."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _run(args: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    return subprocess.run(args, capture_output=True, text=True, cwd=cwd, env=env, timeout=900,
                          check=False)  # fmt: skip


def test_wheel_installs_and_runs(tmp_path: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    dist, site, work = tmp_path / "dist", tmp_path / "site", tmp_path / "work"
    work.mkdir()
    # built as a user builds it (pip's isolated build environment), from a copy of the tree:
    # an in-tree build would write build/ into this checkout
    src = tmp_path / "src"
    skip = shutil.ignore_patterns(
        ".git", "build", "dist", "*.egg-info", "__pycache__", "_build",
        ".pytest_cache", ".ruff_cache", ".hypothesis")  # fmt: skip

    def ignore(folder: str, names: list[str]) -> set[str]:
        top = {"reports", "runs"} if Path(folder) == ROOT else set()  # not shapeverify/reports
        return set(skip(folder, names)) | (top & set(names))

    shutil.copytree(ROOT, src, ignore=ignore)
    r = _run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps", "-q", "-w",
              str(dist)], tmp_path, env)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    (wheel,) = dist.glob("shapeverify-*.whl")
    r = _run([sys.executable, "-m", "pip", "install", "--no-deps", "-q", "--target",
              str(site), str(wheel)], tmp_path, env)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    env["PYTHONPATH"] = str(site)
    # the installed copy is the one imported, not this checkout
    where = "import shapeverify, shapeverify.proofs as q, shapeverify.planners as p; " \
        "print(shapeverify.__file__, q.__file__, p.__file__)"  # fmt: skip
    r = _run([sys.executable, "-c", where], work, env)
    assert r.returncode == 0, r.stderr
    assert all(p.startswith(str(site)) for p in r.stdout.split()), r.stdout
    # one top-level name: no generic `planners` or `proofs` beside other packages
    top = sorted(p.name for p in site.iterdir()
                 if not p.name.endswith(".dist-info") and p.name != "bin")  # fmt: skip
    assert top == ["shapeverify"], top
    for generic in ("planners", "proofs"):
        r = _run([sys.executable, "-c", f"import {generic}"], work, env)
        assert r.returncode != 0, f"{generic} is importable from the wheel"
    assert (site / "shapeverify" / "examples" / "warehouse.json").is_file()
    # the ledger's vendored campaign and templates ship: a statistical claim and a report
    r = _run([sys.executable, "-m", "shapeverify", "-q", "prove", "--only",
              "4.3.5/statistical/converges", "-o", "rep", "-j", "1"], work, env)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    data = json.loads((work / "rep" / "verification-only-4_3_5_statistical_converges.json")
                      .read_text())  # fmt: skip
    assert [c["verdict"] for c in data["claims"]] == ["UNKNOWN"]
    assert "23 of 243" in data["claims"][0]["summary"]
    assert (
        (work / "rep" / "verification-only-4_3_5_statistical_converges.html")
        .read_text()
        .startswith("<!DOCTYPE html>")
    )
    # the shipped example by its name, from a folder that is not the clone
    r = _run([sys.executable, "-m", "shapeverify", "plan", "solve", "warehouse", "-o", "plans"],
             work, env)  # fmt: skip
    assert r.returncode == 0, r.stderr[-3000:]
    plan = json.loads((work / "plans" / "plan_warehouse.json").read_text())["plan"]
    assert plan["cost"] == 62 and plan["status"] == "optimal"
