"""Checks of Algorithm 4's missions on seeded Monte-Carlo repetitions (Sec. 3.2.3).

Each property is evaluated on every run; the verdict is REFUTED when some run violates it
(the counterexample names the seed, the robot and the time: ``shapeverify simulate
MISSION --seed S`` replays it exactly), and otherwise UNKNOWN with the fraction of runs
in which it held — a simulation campaign is evidence, not a proof, so nothing here is
ever PROVED.

Properties:

``below_min_bounded``
    No robot's link quality stays below Minimum for longer than the mission's
    ``below_min_bound`` seconds (consecutive measurement samples).
``no_retry_when_infinite``
    Robots with MaxWaitTime = ∞ never take Algorithm 4's retry branch.
``no_goalward_motion_below_min``
    A robot is never commanded towards its goal while its latest link-quality sample is
    below Minimum (checked on the commanded speed at every control step).
``second_transmitter_pushes_back``
    Missions where a stationary robot starts transmitting at t0 > 0 (Fig. 3.13): the first
    focus robot's mean distance to the Base over the last 20 s of the mission is smaller
    than over the 20 s before t0.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..campaigns.runner import Runner, SerialRunner, run_tasks
from ..engine.verdict import Verdict
from .mission import Mission, MissionResult, run_mission


@dataclass
class CheckResult:
    name: str
    statement: str
    verdict: Verdict
    runs: int
    held: int
    counterexample: dict[str, Any] | None = None
    details: list[dict[str, Any]] = field(default_factory=list)

    @property
    def fraction(self) -> float:
        return self.held / self.runs if self.runs else math.nan

    def to_json(self) -> dict[str, Any]:
        return {
            "name": self.name,
            "statement": self.statement,
            "verdict": self.verdict.value,
            "runs": self.runs,
            "held": self.held,
            "fraction": self.fraction,
            "counterexample": self.counterexample,
        }


def _below_min(res: MissionResult) -> dict[str, Any] | None:
    bound = res.mission.mission.below_min_bound
    period = res.mission.mission.measure_period
    for r in res.mission.robots:
        if r.stationary:
            continue
        tr = res.traces[r.name]
        run, start = 0, None
        for t, q in zip(tr.sample_t, tr.sample_q, strict=True):
            if q < r.minimum:
                run += 1
                start = t if run == 1 else start
                if run * period > bound:
                    return {"robot": r.name, "from": start, "to": t, "bound": bound}
            else:
                run = 0
    return None


def _no_retry(res: MissionResult) -> dict[str, Any] | None:
    for r in res.mission.robots:
        if math.isinf(float(r.max_wait)) and res.traces[r.name].retries:  # type: ignore[arg-type]
            first = next(x for x in res.traces[r.name].transitions if x["rule"] == "retry")
            return {"robot": r.name, "t": first["t"]}
    return None


def _no_goalward(res: MissionResult) -> dict[str, Any] | None:
    for r in res.mission.robots:
        tr = res.traces[r.name]
        for t, q, v in zip(tr.t, tr.quality, tr.v_cmd, strict=True):
            if not math.isnan(q) and q < r.minimum and v > 0:
                return {"robot": r.name, "t": t, "quality": q, "commanded_speed": v}
    return None


def _disturber(m: Mission) -> tuple[str, float] | None:
    for r in m.robots:
        if r.stationary and r.transmit and r.start_time > 0:
            return r.name, r.start_time
    return None


def _pushback(res: MissionResult) -> dict[str, Any] | None:
    d = _disturber(res.mission)
    assert d is not None
    t0 = d[1]
    focus = (res.mission.mission.focus or [res.mission.robots[0].name])[0]
    tr = res.traces[focus]
    t = np.asarray(tr.t)
    db = np.asarray(tr.dist_base)
    before = float(db[(t >= t0 - 20) & (t < t0)].mean())
    after = float(db[t >= t[-1] - 20].mean())
    if after < before:
        return None
    return {"robot": focus, "before": before, "after": after, "t0": t0}


CHECKS = {
    "below_min_bounded": (
        "no link stays below Minimum longer than the mission's bound",
        _below_min,
    ),
    "no_retry_when_infinite": ("with MaxWaitTime = inf no robot retries", _no_retry),
    "no_goalward_motion_below_min": (
        "a robot never moves towards its goal while its link is below Minimum",
        _no_goalward,
    ),
    "second_transmitter_pushes_back": (
        "a second transmitting robot makes the first settle closer to the Base",
        _pushback,
    ),
}


def applicable(m: Mission) -> list[str]:
    names = ["below_min_bounded", "no_goalward_motion_below_min"]
    if any(math.isinf(float(r.max_wait)) for r in m.robots if not r.stationary):  # type: ignore[arg-type]
        names.append("no_retry_when_infinite")
    if _disturber(m):
        names.append("second_transmitter_pushes_back")
    return names


def _mission_task(args: tuple[Mission, int, list[str]]) -> dict[str, Any]:
    """One seeded run of a mission and its checks (a campaign task)."""
    m, seed, names = args
    t0 = time.perf_counter()
    res = run_mission(m, seed)
    return {
        "seed": seed,
        "results": {n: CHECKS[n][1](res) for n in names},
        "seconds": time.perf_counter() - t0,
    }


def check_mission(
    m: Mission,
    runs: int = 50,
    seed0: int | None = None,
    runner: Runner | None = None,
    rows_file: Path | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
) -> dict[str, Any]:
    """Run the mission with seeds seed0, seed0+1, … and evaluate every applicable check.

    The runs are a campaign (:mod:`shapeverify.campaigns.runner`): in-process by default, or on a
    process pool or Dask via ``runner``; rows stream to ``rows_file`` and ``resume`` skips
    the seeds already there.  The verdicts do not depend on the runner."""
    seed0 = m.mission.seed if seed0 is None else seed0
    names = applicable(m)
    t0 = time.perf_counter()
    seeds = list(range(seed0, seed0 + runs))
    rows, resumed = run_tasks(
        _mission_task,
        [(s, (m, s, names)) for s in seeds],
        runner,
        key="seed",
        rows_file=rows_file,
        resume=resume,
        progress=progress,
    )
    out = []
    for n in names:
        bad = [(s, rows[s]["results"].get(n)) for s in seeds if rows[s]["results"].get(n)]
        held = runs - len(bad)
        first = {"seed": bad[0][0], **bad[0][1]} if bad else None
        ok = held == runs
        out.append(
            CheckResult(
                n, CHECKS[n][0], Verdict.UNKNOWN if ok else Verdict.REFUTED, runs, held, first
            )
        )
    return {
        "mission": m.mission.name,
        "runs": runs,
        "seeds": [seed0, seed0 + runs - 1],
        "seconds": round(time.perf_counter() - t0, 2),
        "runner": (runner or SerialRunner()).describe(),
        "resumed": resumed,
        "checks": [c.to_json() for c in out],
    }
