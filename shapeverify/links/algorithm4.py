"""Algorithm 4 (Link Quality Constrained Navigation, Sec. 3.2.1) as an explicit state machine,
and the throttling stage of Sec. 3.2.2.

As printed::

    if LinkQuality < Minimum:                    Recover; recover_flag = true
    if Minimum < LinkQuality <= Acceptable:
        if recover_flag:                         Stop and wait; recover_flag = false;
                                                 stopped = true; waitTime = now
        if now − waitTime > MaxWaitTime:         Retry going to goal; stopped = false
    if LinkQuality > Acceptable:                 Go to goal

Between the branches the robot keeps doing what it did (the deadband).  Two readings the
seed leaves open, both selectable (``boundary``):

* ``"literal"``: LinkQuality = Minimum exactly matches no branch (the previous action
  continues);
* ``"closed"`` (default): the deadband is Minimum ≤ LinkQuality ≤ Acceptable.

``waitTime`` starts at −∞ (a robot that enters the deadband while going to its goal keeps
going); MaxWaitTime may be ``math.inf`` (no retries, as in the MOUT mission).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from ..errors import ScenarioError


class Action(enum.Enum):
    GO = "go to goal"
    RECOVER = "recover"
    STOP = "stop and wait"


@dataclass
class Transition:
    t: float
    quality: float
    before: Action
    after: Action
    rule: str  # "recover" | "stop" | "retry" | "go"


@dataclass
class LinkController:
    """One robot's Algorithm 4; :meth:`update` returns the action for the current sample."""

    minimum: float
    acceptable: float
    max_wait: float = math.inf
    boundary: str = "closed"
    action: Action = Action.GO
    recover_flag: bool = False
    stopped: bool = False
    wait_time: float = -math.inf
    log: list[Transition] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.minimum) and math.isfinite(self.acceptable)):
            raise ScenarioError("Minimum and Acceptable must be finite numbers")
        if self.minimum > self.acceptable:
            raise ScenarioError(
                f"thresholds out of order: Minimum = {self.minimum} > Acceptable = "
                f"{self.acceptable}; Algorithm 4 needs Minimum ≤ Acceptable (the deadband)"
            )
        if not (self.max_wait >= 0):
            raise ScenarioError(f"MaxWaitTime must be ≥ 0 or inf, got {self.max_wait}")
        if self.boundary not in ("literal", "closed"):
            raise ScenarioError(f"boundary must be 'literal' or 'closed', got {self.boundary!r}")

    def _set(self, t: float, q: float, a: Action, rule: str) -> None:
        if a is not self.action:
            self.log.append(Transition(t, q, self.action, a, rule))
        self.action = a

    def update(self, quality: float, t: float) -> Action:
        """Run Algorithm 4 once on a link-quality sample taken at time t."""
        if math.isnan(quality):
            raise ScenarioError("link quality is NaN")
        lo, hi = self.minimum, self.acceptable
        in_band = (lo <= quality <= hi) if self.boundary == "closed" else (lo < quality <= hi)
        if quality < lo:
            self._set(t, quality, Action.RECOVER, "recover")
            self.recover_flag = True
        if in_band:
            if self.recover_flag:
                self._set(t, quality, Action.STOP, "stop")
                self.recover_flag = False
                self.stopped = True
                self.wait_time = t
            if t - self.wait_time > self.max_wait:
                self._set(t, quality, Action.GO, "retry")
                self.stopped = False
        if quality > hi:
            self._set(t, quality, Action.GO, "go")
            self.stopped = False
        return self.action

    @property
    def retries(self) -> int:
        """Times the retry rule turned a stopped robot back to its goal."""
        return sum(1 for tr in self.log if tr.rule == "retry")


@dataclass
class Throttle:
    """Sec. 3.2.2's first stage: the sending rate follows the estimated capacity between the
    desired rate and the mission's lower threshold; only below that threshold does the
    robot reposition (Recover).  ``offered`` is the rate the robot sends at."""

    desired: float
    floor: float
    offered: float = 0.0

    def __post_init__(self) -> None:
        if self.desired < 0 or self.floor < 0:
            raise ScenarioError(
                f"rates must be ≥ 0 transactions/s (desired {self.desired}, minimum {self.floor})"
            )
        if self.floor > self.desired:
            raise ScenarioError(
                f"the minimum rate {self.floor} exceeds the desired rate {self.desired}"
            )
        self.offered = self.desired

    def update(self, capacity_estimate: float) -> float:
        self.offered = min(self.desired, max(self.floor, capacity_estimate))
        return self.offered
