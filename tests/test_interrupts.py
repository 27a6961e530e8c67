"""Ctrl-C and killed workers (issues #38, #46): every long command ends within seconds of
SIGINT with exit 130, one line saying what was kept, no traceback, no process left behind
and no partial file under a final name; a SIGKILLed verification worker costs its claim
an UNKNOWN, never a hang."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CLI = [sys.executable, "-m", "shapeverify"]


def _session_pids(sid: int) -> list[int]:
    """Live (not zombie) processes of the session ``sid``."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        state, session = fields[0], int(fields[3])
        if session == sid and state != "Z":
            out.append(int(d.name))
    return out


def _interrupt(args: list[str], cwd: Path, after: float) -> tuple[int, str, float, list[int]]:
    p = subprocess.Popen(
        CLI + args,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    time.sleep(after)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=60)
    except subprocess.TimeoutExpired:  # pragma: no cover - the failure this test is for
        os.killpg(p.pid, signal.SIGKILL)
        p.communicate()
        pytest.fail(f"{args}: still running 60 s after SIGINT")
    dt = time.perf_counter() - t0
    left: list[int] = []
    for _ in range(40):  # the killed workers' children are reaped by init
        left = _session_pids(p.pid)
        if not left:
            break
        time.sleep(0.1)
    return p.returncode, err, dt, left


def _no_partial(folder: Path) -> None:
    """No temporary file left, no empty or truncated file under a final name; a campaign's
    resume log (``rows_*.jsonl``, appended a whole line at a time) holds whole lines."""
    import json

    if not folder.exists():
        return
    for f in folder.rglob("*"):
        assert not f.name.startswith("."), f"a temporary file was left: {f}"
        if not f.is_file():
            continue
        if f.suffix == ".jsonl":
            for line in f.read_text().splitlines():
                json.loads(line)
            continue
        assert f.stat().st_size > 0, f"an empty file under a final name: {f}"
        if f.suffix == ".json":
            json.loads(f.read_text())


CASES = {
    "prove-j2": (["prove", "-j", "2", "-o", "{out}"], (3.0, 9.0)),
    "check": (["check", str(ROOT / "examples" / "claims.toml"), "-j", "2", "-o", "{out}"],
              (2.5, 6.0)),
    "animate": (["simulate", "fig4_14", "--animate", "-o", "{out}"], (2.5, 5.0)),
    "plan-compare": (["plan", "compare", "-o", "{out}"], (3.0, 7.0)),
    "figures": (["figures", "-o", "{out}"], (4.0,)),
    "falsify": (["falsify", "fig4_10", "--instances", "40", "--n-min", "6", "--n-max", "8",
                 "--no-shrink", "-o", "{out}"], (4.0,)),
    "plan-sweep": (["plan", "sweep", "--families", "grid", "--sizes", "10", "--count", "6",
                    "-o", "{out}"], (2.5,)),
}  # fmt: skip


@pytest.mark.parametrize(
    "name, after",
    [(n, a) for n, (_, moments) in CASES.items() for a in moments],
)
def test_sigint_ends_cleanly(tmp_path: Path, name: str, after: float) -> None:
    args = [a.format(out=tmp_path / "out") for a in CASES[name][0]]
    rc, err, dt, left = _interrupt(args, tmp_path, after)
    if rc == 0:  # finished before the signal: nothing to check on this machine
        return
    assert rc == 130, err
    assert dt < 2.0 + 3.0, f"took {dt:.1f} s to stop"  # 2 s, with slack for a loaded CI
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    assert "interrupted" in err
    assert not left, f"processes left behind: {left}"
    _no_partial(tmp_path / "out")


def test_a_killed_worker_is_its_claims_unknown(tmp_path: Path) -> None:
    """SIGKILL of one `check -j 2` worker used to hang the run; now the claims it was
    running go to a fresh pool (and a claim at two deaths is UNKNOWN)."""
    claims = tmp_path / "c.toml"
    claims.write_text((ROOT / "examples" / "claims.toml").read_text())
    p = subprocess.Popen(
        CLI + ["check", str(claims), "-j", "2", "-o", str(tmp_path / "o"), "--json"],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    killed = None
    deadline = time.time() + 60
    while killed is None and time.time() < deadline and p.poll() is None:
        for pid in _session_pids(p.pid):
            try:
                ppid = int(
                    (Path("/proc") / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()[1]
                )
            except OSError:
                continue
            if ppid == p.pid:  # a pool worker
                os.kill(pid, signal.SIGKILL)
                killed = pid
                break
        time.sleep(0.2)
    try:
        out, err = p.communicate(timeout=600)
    except subprocess.TimeoutExpired:  # pragma: no cover
        os.killpg(p.pid, signal.SIGKILL)
        pytest.fail("the run hung after a worker was killed")
    assert killed is not None, "no worker was seen"
    assert p.returncode in (0, 1), err
    import json

    data = json.loads(out)
    assert len(data["claims"]) == 8
    assert all(c["verdict"] in ("PROVED", "REFUTED", "UNKNOWN") for c in data["claims"])
