"""Link-maintenance missions (Sec. 3.2.3): TOML files, and their simulation.

Each robot follows a route (a polyline from its start to its goal, straight by default) at
the fixed speed of the seed's trucks (1 m/s): "go to goal" moves forward along the route,
"recover" moves back along it (towards the monitored neighbour, which lies behind it in
every mission of the seed), "stop and wait" holds.  The actual speed follows the commanded
one with a first-order lag (time constant ``speed_tau``), like the "estimated speed" of
Fig. 3.15.  Every ``measure_period`` each moving robot samples its link quality to its
designated neighbour (the Base or another robot): the signal strength of
:class:`~shapeverify.links.radio.RadioModel`, or its estimated transaction capacity
(Poisson counts over ``rate_window`` seconds, Sec. 3.2.2; signal strengths are averaged
over ``signal_window`` seconds), and runs Algorithm 4
(:class:`~shapeverify.links.algorithm4.LinkController`); rate-driven robots throttle first.
Everything random comes from the run's seed: the shadowing field and the measurement noise.

Size: the mission format and Algorithm 4's simulation share the robot, route and radio-link
state; the plots and checks are in their own modules.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictBool,
    StrictFloat,
    StrictInt,
    ValidationError,
    field_validator,
    model_validator,
)

from ..errors import ScenarioError, did_you_mean
from ..safety import UnsafeInputError, check_name
from .algorithm4 import Action, LinkController, Throttle
from .radio import PathLoss, RadioModel


class _Strict(BaseModel):
    # unknown keys are errors; no NaN/inf where a number is expected; no string booleans
    # or bool-as-int (the fields use pydantic's Strict* types)
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def _safe_name(v: str, what: str) -> str:
    try:
        return check_name(v, what)
    except UnsafeInputError as exc:
        raise ValueError(str(exc)) from None


#: a mission longer than this many steps is refused unless ``max_steps`` is raised
MAX_STEPS = 2_000_000


def _inf(v: Any) -> float:
    if isinstance(v, str):
        if v.strip().lower() in ("inf", "infinity", "∞"):
            return math.inf
        raise ValueError(f"expected a number or 'inf', got {v!r}")
    return float(v)


class RobotSpec(_Strict):
    name: str
    start: tuple[StrictFloat, StrictFloat]
    goal: tuple[StrictFloat, StrictFloat]
    route: list[tuple[StrictFloat, StrictFloat]] | None = None
    monitor: str = "base"
    quality: Literal["signal", "rate"] = "signal"
    minimum: StrictFloat
    acceptable: StrictFloat
    max_wait: StrictFloat | str = "inf"
    transmit: StrictBool = False
    desired_rate: StrictFloat = 10.0
    start_time: StrictFloat = 0.0
    stationary: StrictBool = False

    @field_validator("name")
    @classmethod
    def _nm(cls, v: str) -> str:
        return _safe_name(v, "robots.name")

    @field_validator("max_wait")
    @classmethod
    def _mw(cls, v: Any) -> float:
        x = _inf(v)
        if not x >= 0:
            raise ValueError(f"max_wait must be ≥ 0 s or 'inf', got {v!r}")
        return x

    @model_validator(mode="after")
    def _check(self) -> RobotSpec:
        if self.minimum > self.acceptable:
            raise ValueError(
                f"robot {self.name}: thresholds out of order (minimum {self.minimum} > "
                f"acceptable {self.acceptable}); Algorithm 4 needs minimum ≤ acceptable"
            )
        if self.quality == "rate" and (self.minimum < 0 or self.desired_rate < 0):
            raise ValueError(
                f"robot {self.name}: transaction rates must be ≥ 0 (minimum {self.minimum}, "
                f"desired_rate {self.desired_rate})"
            )
        if self.quality == "rate" and self.minimum > self.desired_rate:
            raise ValueError(
                f"robot {self.name}: minimum rate {self.minimum} exceeds desired_rate "
                f"{self.desired_rate}"
            )
        if self.start_time < 0:
            raise ValueError(f"robot {self.name}: start_time must be ≥ 0")
        return self


class MissionSpec(_Strict):
    name: str
    figure: str | None = None
    description: str | None = None
    assumed: list[str] = Field(default_factory=list)
    duration: StrictFloat = Field(gt=0)
    dt: StrictFloat = Field(0.1, gt=0)
    measure_period: StrictFloat = Field(1.0, gt=0)
    rate_window: StrictFloat = Field(10.0, gt=0)
    signal_window: StrictFloat = Field(3.0, gt=0)
    speed: StrictFloat = Field(1.0, gt=0)
    speed_tau: StrictFloat = Field(1.0, gt=0)
    goal_tolerance: StrictFloat = Field(1.0, gt=0)
    below_min_bound: StrictFloat = Field(10.0, gt=0)
    area: tuple[tuple[StrictFloat, StrictFloat], tuple[StrictFloat, StrictFloat]]
    seed: StrictInt = 0
    focus: list[str] = Field(default_factory=list)
    #: a bound on duration / dt, so a typo cannot run for days; raise it explicitly
    max_steps: StrictInt = Field(MAX_STEPS, gt=0)

    @field_validator("name")
    @classmethod
    def _nm(cls, v: str) -> str:
        return _safe_name(v, "mission.name")

    @model_validator(mode="after")
    def _bounded(self) -> MissionSpec:
        steps = self.duration / self.dt
        if steps > self.max_steps:
            raise ValueError(
                f"duration / dt = {steps:.3g} steps exceeds max_steps = {self.max_steps}; "
                "shorten the mission, enlarge dt, or raise mission.max_steps explicitly"
            )
        return self


class RadioSpec(_Strict):
    a: StrictFloat = 2.0
    b: StrictFloat = 2.0
    g: StrictFloat = Field(50.0, gt=0)
    kappa: StrictFloat = Field(0.55, gt=0)
    shadow_sigma: StrictFloat = Field(4.0, ge=0)
    corr_length: StrictFloat = Field(10.0, gt=0)
    noise_sigma: StrictFloat = Field(2.0, ge=0)
    image_kb: StrictFloat = Field(10.0, gt=0)
    phy_mbps: StrictFloat = Field(2.0, gt=0)
    ack_s: StrictFloat = Field(0.004, ge=0)
    s50: StrictFloat = 58.0
    width: StrictFloat = Field(4.0, gt=0)
    zeta: StrictFloat = Field(0.15, ge=0)

    def build(self, seed: int) -> RadioModel:
        d = self.model_dump()
        pl = PathLoss(d.pop("a"), d.pop("b"), d.pop("g"))
        return RadioModel(pl=pl, seed=seed, **d)


class BaseSpec(_Strict):
    position: tuple[StrictFloat, StrictFloat]


class VehicleSpec(_Strict):
    """How the robots move: ``route`` (along the route at the commanded speed, the default)
    or ``fixed_speed`` trucks (Secs. 2.1.2, 3.2.1): a 2-D vehicle at the mission's speed
    whose PI(D) heading loop steers towards a look-ahead waypoint ``lookahead`` metres
    ahead on the route ("go to goal") or behind it ("recover")."""

    model: Literal["route", "fixed_speed"] = "route"
    lookahead: StrictFloat = Field(3.0, gt=0)
    kp: StrictFloat = Field(1.5, gt=0)
    ki: StrictFloat = Field(0.05, ge=0)
    kd: StrictFloat = Field(0.0, ge=0)
    tau_d: StrictFloat = Field(0.2, gt=0)
    omega_max: StrictFloat = Field(1.0, gt=0)


class Mission(_Strict):
    format: Literal[1] = 1
    mission: MissionSpec
    radio: RadioSpec = Field(default_factory=lambda: RadioSpec.model_validate({}))
    base: BaseSpec
    robots: list[RobotSpec]
    vehicle: VehicleSpec = Field(default_factory=lambda: VehicleSpec.model_validate({}))

    @model_validator(mode="after")
    def _consistent(self) -> Mission:
        names = [r.name for r in self.robots]
        if len(set(names)) != len(names) or "base" in names:
            raise ValueError(f"robot names must be unique and not 'base': {names}")
        (x0, y0), (x1, y1) = self.mission.area
        for r in self.robots:
            if r.monitor != "base" and r.monitor not in names:
                raise ValueError(
                    f"robot {r.name} monitors {r.monitor!r}, which is neither 'base' nor a "
                    f"robot of this mission ({', '.join(names)})"
                )
            if r.monitor == r.name:
                raise ValueError(f"robot {r.name} cannot monitor its own link")
            for label, p in (("start", r.start), ("goal", r.goal)):
                if not (x0 <= p[0] <= x1 and y0 <= p[1] <= y1):
                    raise ValueError(
                        f"robot {r.name}: {label} {p} is outside the mission area "
                        f"{self.mission.area}; it cannot be reached"
                    )
            if r.route is not None:
                if len(r.route) < 2:
                    raise ValueError(f"robot {r.name}: a route needs at least two points")
                if np.hypot(*np.subtract(r.route[-1], r.goal)) > self.mission.goal_tolerance:
                    raise ValueError(
                        f"robot {r.name}: its route ends at {r.route[-1]}, not at its goal "
                        f"{r.goal}; the goal is unreachable along it"
                    )
        for f in self.mission.focus:
            if f not in names:
                raise ValueError(f"focus robot {f!r} is not in the mission")
        return self


def _format(exc: ValidationError, source: str) -> str:
    lines = [f"{source}: invalid mission file"]
    for e in exc.errors():
        loc = ".".join(str(x) for x in e["loc"])
        lines.append(f"  {loc or '(top level)'}: {e['msg']}")
    return "\n".join(lines)


def mission_from_dict(data: dict[str, Any], source: str = "<mission>") -> Mission:
    try:
        return Mission.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format(exc, source)) from None


def load_mission(path: str | Path) -> Mission:
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"mission file not found: {p}") from None
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise ScenarioError(f"{p}: not a UTF-8 text file ({exc.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{p}: not valid TOML: {exc}") from None
    return mission_from_dict(data, str(p))


def shipped_missions() -> list[str]:
    root = resources.files("shapeverify") / "missions"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def is_mission(name_or_path: str) -> bool:
    """True for a shipped mission name or a TOML file with a ``[mission]`` table."""
    p = Path(name_or_path)
    if p.is_file():
        try:
            return "mission" in tomllib.loads(p.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError):
            return False
    return name_or_path.removesuffix(".toml") in shipped_missions()


def resolve_mission(name_or_path: str) -> Path:
    p = Path(name_or_path)
    if p.exists():
        return p
    cand = (
        resources.files("shapeverify") / "missions" / f"{name_or_path.removesuffix('.toml')}.toml"
    )
    if cand.is_file():
        return Path(str(cand))
    hint = did_you_mean(name_or_path.removesuffix(".toml"), shipped_missions())
    raise ScenarioError(
        f"'{name_or_path}' is neither a file nor a shipped mission{hint}; "
        "`shapeverify scenario list` lists them"
    )


# --------------------------------------------------------------------------- simulation


class _Route:
    def __init__(self, pts: list[tuple[float, float]]) -> None:
        self.p = np.asarray(pts, dtype=float)
        seg = np.hypot(*np.diff(self.p, axis=0).T)
        self.cum = np.r_[0.0, np.cumsum(seg)]
        self.length = float(self.cum[-1])

    def project(self, q: np.ndarray, s0: float, window: float) -> float:
        """Arc length of the route point nearest to ``q`` within ``window`` of ``s0`` (a
        local search, so a route that doubles back does not make the truck jump)."""
        best, best_d = s0, math.inf
        for k in range(len(self.p) - 1):
            a, b = self.cum[k], self.cum[k + 1]
            if b < s0 - window or a > s0 + window or b == a:
                continue
            d = self.p[k + 1] - self.p[k]
            w = float(np.clip(np.dot(q - self.p[k], d) / np.dot(d, d), 0.0, 1.0))
            sk = min(max(a + w * (b - a), s0 - window), s0 + window)
            dist = float(np.hypot(*(self.at(sk) - q)))
            if dist < best_d:
                best, best_d = sk, dist
        return min(max(best, 0.0), self.length)

    def heading(self, s: float) -> float:
        """Direction of the route at arc length ``s`` (radians)."""
        a, b = self.at(max(s - 1e-6, 0.0)), self.at(min(s + 1e-3, self.length))
        return math.atan2(b[1] - a[1], b[0] - a[0])

    def at(self, s: float) -> np.ndarray:
        s = min(max(s, 0.0), self.length)
        k = int(np.searchsorted(self.cum, s, side="right") - 1)
        k = min(k, len(self.p) - 2)
        seg = self.cum[k + 1] - self.cum[k]
        w = 0.0 if seg == 0 else (s - self.cum[k]) / seg
        return self.p[k] + w * (self.p[k + 1] - self.p[k])


@dataclass
class Trace:
    """One robot's time series (control period) and its measurement samples."""

    name: str
    t: list[float] = field(default_factory=list)
    x: list[float] = field(default_factory=list)
    y: list[float] = field(default_factory=list)
    v_cmd: list[float] = field(default_factory=list)
    v_act: list[float] = field(default_factory=list)
    dist_goal: list[float] = field(default_factory=list)
    dist_base: list[float] = field(default_factory=list)
    quality: list[float] = field(default_factory=list)  # latest sample, per control step
    action: list[str] = field(default_factory=list)
    sample_t: list[float] = field(default_factory=list)
    sample_q: list[float] = field(default_factory=list)
    sample_tx: list[int] = field(default_factory=list)  # transactions received by the Base
    offered: list[float] = field(default_factory=list)
    heading: list[float] = field(default_factory=list)  # fixed-speed trucks only
    saturated: int = 0  # heading commands beyond omega_max (trucks), clipped
    retries: int = 0
    transitions: list[dict[str, Any]] = field(default_factory=list)


@dataclass
class MissionResult:
    mission: Mission
    seed: int
    traces: dict[str, Trace]

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "mission": self.mission.mission.name,
            "seed": self.seed,
            "vehicle": self.mission.vehicle.model_dump(),
            "robots": {},
        }
        for n, tr in self.traces.items():
            r = next(r for r in self.mission.robots if r.name == n)
            out["robots"][n] = {
                "final_position": [tr.x[-1], tr.y[-1]],
                "final_quality": tr.sample_q[-1] if tr.sample_q else None,
                "final_distance_to_goal": tr.dist_goal[-1],
                "minimum": r.minimum,
                "acceptable": r.acceptable,
                "retries": tr.retries,
                "saturated_heading_commands": tr.saturated,
                "transitions": tr.transitions,
                "samples": {"t": tr.sample_t, "quality": tr.sample_q, "transactions": tr.sample_tx},
            }
        return out


def run_mission(m: Mission, seed: int | None = None) -> MissionResult:
    """Simulate the mission with one seed (the mission's own by default)."""
    ms = m.mission
    seed = ms.seed if seed is None else int(seed)
    radio = m.radio.build(seed)
    fieldf = radio.field
    rng = np.random.default_rng(seed)
    base = np.asarray(m.base.position, dtype=float)
    names = [r.name for r in m.robots]
    routes = {r.name: _Route(r.route or [r.start, r.goal]) for r in m.robots}
    ctl = {
        r.name: LinkController(r.minimum, r.acceptable, float(r.max_wait))  # type: ignore[arg-type]
        for r in m.robots
    }
    thr = {
        r.name: Throttle(r.desired_rate, r.minimum if r.quality == "rate" else 0.0)
        for r in m.robots
        if r.transmit
    }
    s = dict.fromkeys(names, 0.0)
    v = dict.fromkeys(names, 0.0)
    q_last = dict.fromkeys(names, math.nan)
    windows: dict[str, list[float]] = {n: [] for n in names}
    traces = {n: Trace(n) for n in names}
    steps = int(round(ms.duration / ms.dt))
    every = max(1, int(round(ms.measure_period / ms.dt)))
    nwin = max(1, int(round(ms.rate_window / ms.measure_period)))
    nsig = max(1, int(round(ms.signal_window / ms.measure_period)))

    trucks = m.vehicle.model == "fixed_speed"
    if trucks:
        from ..sim.vehicles import FixedSpeed

        vs = m.vehicle
        loop = FixedSpeed(ms.speed, vs.lookahead, vs.kp, vs.ki, vs.kd, vs.tau_d, vs.omega_max)
        qpos = {n: routes[n].at(0.0).copy() for n in names}
        Z = {n: np.array([routes[n].heading(0.0), 0.0, 0.0]) for n in names}
        sat = dict.fromkeys(names, 0)

    def pos(n: str) -> np.ndarray:
        return qpos[n] if trucks else routes[n].at(s[n])

    for k in range(steps + 1):
        t = k * ms.dt
        if k % every == 0:
            active_tx = [r for r in m.robots if r.transmit and t >= r.start_time]
            ss_base = [radio.ss(pos(r.name), base, None, fieldf) for r in active_tx]
            caps = radio.capacities(ss_base, [thr[r.name].offered for r in active_tx])
            cap_of = {r.name: c for r, c in zip(active_tx, caps, strict=True)}
            for r in m.robots:
                tr = traces[r.name]
                if t < r.start_time:
                    continue
                nb = base if r.monitor == "base" else pos(r.monitor)
                if r.quality == "signal":  # moving average over signal_window
                    windows[r.name].append(radio.ss(pos(r.name), nb, rng, fieldf))
                    del windows[r.name][:-nsig]
                    q = float(np.mean(windows[r.name]))
                else:
                    cap = cap_of.get(r.name, 0.0)
                    windows[r.name].append(rng.poisson(cap * ms.measure_period) / ms.measure_period)
                    del windows[r.name][:-nwin]
                    q = float(np.mean(windows[r.name]))
                tx = 0
                if r.transmit:
                    th = thr[r.name]
                    if r.quality == "rate":
                        th.update(q)
                    got = min(th.offered, cap_of.get(r.name, 0.0))
                    tx = int(rng.poisson(got * ms.measure_period))
                    tr.offered.append(th.offered)
                q_last[r.name] = q
                tr.sample_t.append(t)
                tr.sample_q.append(q)
                tr.sample_tx.append(tx)
                if not r.stationary:
                    ctl[r.name].update(q, t)
        for r in m.robots:
            n = r.name
            rt, c = routes[n], ctl[n]
            moving = not r.stationary and t >= r.start_time
            cmd = 0.0
            if moving and c.action is Action.GO and rt.length - s[n] > ms.goal_tolerance:
                cmd = ms.speed
            elif moving and c.action is Action.RECOVER and s[n] > 0:
                cmd = -ms.speed
            tr = traces[n]
            p = pos(n)
            tr.t.append(t)
            tr.x.append(float(p[0]))
            tr.y.append(float(p[1]))
            tr.v_cmd.append(cmd)
            tr.v_act.append(v[n])
            tr.dist_goal.append(float(np.hypot(*(p - np.asarray(r.goal)))))
            tr.dist_base.append(float(np.hypot(*(p - base))))
            tr.quality.append(q_last[n])
            tr.action.append(c.action.name)
            if not trucks:
                v[n] += (cmd - v[n]) * min(1.0, ms.dt / ms.speed_tau)
                s[n] = min(max(s[n] + v[n] * ms.dt, 0.0), rt.length)
                continue
            # a truck: |v| follows the commanded speed; it always drives forward, steering to
            # a waypoint ahead on the route (go) or behind it (recover); Euler, as above
            tr.heading.append(float(Z[n][0]))
            sign = 1.0 if cmd > 0 else -1.0 if cmd < 0 else (1.0 if v[n] >= 0 else -1.0)
            speed = abs(v[n]) + (abs(cmd) - abs(v[n])) * min(1.0, ms.dt / ms.speed_tau)
            v[n] = sign * speed
            wp = rt.at(s[n] + sign * vs.lookahead)
            if speed < 1e-9:
                continue
            qd, zd, _, sat_k = loop.rates(
                qpos[n][None, :], Z[n][None, :], (wp - qpos[n])[None, :], np.array([speed])
            )
            sat[n] += int(sat_k[0])
            qpos[n] = qpos[n] + ms.dt * qd[0]
            Z[n] = Z[n] + ms.dt * zd[0]
            s[n] = rt.project(qpos[n], s[n], speed * ms.dt + vs.lookahead)
    for n in names:
        traces[n].retries = ctl[n].retries
        if trucks:
            traces[n].saturated = sat[n]
        traces[n].transitions = [
            {
                "t": tr.t,
                "quality": tr.quality,
                "from": tr.before.name,
                "to": tr.after.name,
                "rule": tr.rule,
            }
            for tr in ctl[n].log
        ]
    return MissionResult(m, seed, traces)
