"""TOML scenario files, validated with pydantic.

A scenario states a boundary, a workspace, robots (count, radius, influence /
sensing range, initial positions or a seeded random layout), a controller with
its parameters, and failed robots.  Every table forbids unknown keys, so a typo
is an error naming the file and the key.  Numbers may be written as safe
expressions (``d0 = "pi/2"``), parsed by :mod:`shapeverify.expr_parser`.

The format is versioned (``format = 1``) and designed to grow: later issues add
tables (``[simulation]``, ``[codegen]``...) without changing these.

Example
-------
.. code-block:: toml

    format = 1
    [meta]
    name = "fig4_8"
    figure = "Fig. 4.8"
    [boundary]
    type = "star"
    a0 = 20
    b0 = 1
    c0 = 5
    d0 = "pi/2"
    [workspace]
    R0 = 45
    [robots]
    count = 20
    radius = 2
    influence_range = 6
    [robots.layout]
    kind = "random_annulus"
    seed = 7
    r_min = 28
    r_max = 40
    [controller]
    law = "4.3"

Size: the scenario format is one pydantic schema (boundary, workspace, robots and layouts,
controller, failures, schedule, checks) with its error formatting; the tables validate
against each other (e.g. a layout against the robots, a check against the law).
"""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    StrictBool,
    StrictInt,
    ValidationError,
    field_validator,
    model_validator,
)

from .errors import ExpressionError, ModelError, ScenarioError, did_you_mean
from .expr_parser import parse_exact, parse_number
from .model import boundaries as bd
from .reports.figure_checks import CheckSpec
from .safety import UnsafeInputError, check_name


def _num(v: Any, what: str) -> float:
    try:
        return parse_number(v, what=what)
    except ExpressionError as exc:
        raise ValueError(str(exc)) from None


def _check_number(v: float | int | str) -> float | int | str:
    """Validate a number written as a literal or a safe expression; keep it as written."""
    _num(v, "number")
    return v


#: bounds a file can not exceed by accident (raise them in code if you mean it)
MAX_ROBOTS = 100_000
MAX_STEPS = 10_000_000


def _no_bool(v: Any) -> Any:
    if isinstance(v, bool):
        raise ValueError(f"expected a number, got the boolean {v!r}")
    return v


#: A scenario number: a TOML number or a safe expression string such as ``"pi/2"``.
Number = Annotated[float | int | str, BeforeValidator(_no_bool), AfterValidator(_check_number)]


class _Strict(BaseModel):
    # unknown keys are errors; NaN/inf are not numbers here; integer and boolean fields
    # use pydantic's Strict* types (no "false" strings, no true-as-1)
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _point(v: Any) -> tuple[float, float]:
    if not isinstance(v, list | tuple) or len(v) != 2:
        raise ValueError(f"expected a point [x, y], got {v!r}")
    return (_num(v[0], "x"), _num(v[1], "y"))


class _BoundaryBase(_Strict):
    center: tuple[float, float] = (0.0, 0.0)

    @field_validator("center", mode="before")
    @classmethod
    def _c(cls, v: Any) -> tuple[float, float]:
        return _point(v)


class CircleSpec(_BoundaryBase):
    type: Literal["circle"]
    radius: Number

    def build(self) -> bd.Boundary:
        return bd.circle(self.center, parse_exact(self.radius, what="radius"))  # type: ignore[arg-type]


class EllipseSpec(_BoundaryBase):
    type: Literal["ellipse"]
    a: Number
    b: Number
    angle: Number = 0.0

    def build(self) -> bd.Boundary:
        # exact parameters: angle = "pi/6" stays π/6 (sin(π/6) = 1/2 exactly)
        return bd.ellipse(
            self.center,
            parse_exact(self.a, what="a"),
            parse_exact(self.b, what="b"),  # type: ignore[arg-type]
            parse_exact(self.angle, what="angle"),
        )


class SuperellipseSpec(_BoundaryBase):
    type: Literal["superellipse"]
    a: Number = 7.0
    b: Number = 7.0
    r: Number = 2.5

    def build(self) -> bd.Boundary:
        return bd.superellipse(
            self.center,
            parse_exact(self.a, what="a"),
            parse_exact(self.b, what="b"),  # type: ignore[arg-type]
            parse_exact(self.r, what="r"),
        )


class StarSpec(_BoundaryBase):
    type: Literal["star"]
    a0: Number = 20
    b0: Number = 1
    c0: Number = 5
    d0: Number = "pi/2"

    def build(self) -> bd.Boundary:
        return bd.star(
            parse_exact(self.a0, what="a0"),
            parse_exact(self.b0, what="b0"),
            parse_exact(self.c0, what="c0"),
            parse_exact(self.d0, what="d0"),
            self.center,
        )  # type: ignore[arg-type]


class ExpressionSpec(_BoundaryBase):
    type: Literal["expression"]
    expression: str
    level: Number = 0

    def build(self) -> bd.Boundary:
        return bd.from_expression(
            self.expression,
            self.center,  # type: ignore[arg-type]
            self.level if isinstance(self.level, str) else float(self.level),
        )


ConvexPart = Annotated[CircleSpec | EllipseSpec | SuperellipseSpec, Field(discriminator="type")]


class UnionSpec(_Strict):
    type: Literal["union"]
    parts: list[ConvexPart]
    #: "harmonic": f = 1/Σ ℓ_k⁻² over the parts' length forms (default);
    #: "saturated": the saturated product of the parts' γ (see boundaries.union)
    form: Literal["harmonic", "saturated"] = "harmonic"

    def build(self) -> bd.Boundary:
        return bd.union([p.build() for p in self.parts], form=self.form)


BoundarySpec = Annotated[
    CircleSpec | EllipseSpec | SuperellipseSpec | StarSpec | ExpressionSpec | UnionSpec,
    Field(discriminator="type"),
]


class WorkspaceSpec(_Strict):
    R0: Number

    def build(self) -> bd.Workspace:
        return bd.Workspace.of(_num(self.R0, "R0"))


class LayoutSpec(_Strict):
    """A seeded random initial layout (or a ring)."""

    kind: Literal["random_annulus", "random_box", "ring", "jittered_ring"]
    seed: StrictInt = 0
    #: jittered_ring: each robot's angle moves by up to ±jitter × half the even spacing
    #: (seeded), its radius is uniform in [r_min, r_max]
    jitter: Number = 0.5
    #: "angle": robots numbered by their polar angle about ``center`` (so that the path
    #: graph 0–1–…–(N−1) of Eq. (5.5) links angular neighbours); "drawn": as sampled
    order: Literal["drawn", "angle"] = "drawn"
    r_min: Number | None = None
    r_max: Number | None = None
    box: tuple[Number, Number, Number, Number] | None = None  # xmin, xmax, ymin, ymax
    center: tuple[Number, Number] = (0.0, 0.0)


class RobotsSpec(_Strict):
    count: StrictInt = Field(gt=0, le=MAX_ROBOTS)
    radius: Number
    influence_range: Number | None = None
    sensing_range: Number | None = None
    model: Literal["single_integrator", "double_integrator"] = "single_integrator"
    positions: list[tuple[Number, Number]] | None = None
    velocities: list[tuple[Number, Number]] | None = None
    layout: LayoutSpec | None = None

    @model_validator(mode="after")
    def _one_layout(self) -> RobotsSpec:
        if (self.positions is None) == (self.layout is None):
            raise ValueError("give exactly one of 'positions' or [robots.layout]")
        if self.positions is not None and len(self.positions) != self.count:
            raise ValueError(
                f"'positions' has {len(self.positions)} entries but count = {self.count}"
            )
        if _num(self.radius, "radius") <= 0:
            raise ValueError("'radius' must be positive")
        return self


class SwitchedLawSpec(_Strict):
    """The law a robot runs after the switch of Fig. 4.13 (``[controller.user.switched]``):
    the first time it senses a valid, immobile neighbour within ``reach`` (the gap d_ij)
    that lies within ``reach`` of ∂S (first-order distance |γ|/‖∇γ‖), it latches that robot
    (x_f, y_f, r_f) and runs this field term, over the names of φ̂, ψ̂ of Eqs. (4.11)–(4.12)
    about it ([controller] a, b, c_hat, d, kappa, phi_hat_form, psi_hat_orientation), for
    good.  First order only."""

    field: tuple[str, str]
    sums: dict[str, str] = Field(default_factory=dict)
    #: the switch's reach (default: the robots' influence range)
    reach: Number | None = None


class UserLawSpec(_Strict):
    """A user's own law (``[controller.user]``, :mod:`shapeverify.user_law`):
    u_i = sat(field(S) + Σ_j pair), each a pair of safe expressions over documented names;
    ``sums`` names neighbour sums S = Σ_j s(q_i, q_j) that the field term may use."""

    order: StrictInt = 1
    field: tuple[str, str]
    pair: tuple[str, str] = ("0", "0")
    #: the term of each neighbour in the desired graph G^d ([controller] graph), Eq. (5.3)'s
    #: Σ over A^d_ij = 1 — the proximity maintenance of Eq. (5.5)
    graph_pair: tuple[str, str] = ("0", "0")
    sums: dict[str, str] = Field(default_factory=dict)
    #: optional saturation: ‖u‖ is capped at max_speed (u · u_max / max(‖u‖, u_max))
    max_speed: Number | None = None
    params: dict[str, Number] = Field(default_factory=dict)
    #: the law after the hybrid switch of Fig. 4.13, if any
    switched: SwitchedLawSpec | None = None

    @model_validator(mode="after")
    def _parse(self) -> UserLawSpec:
        from .user_law_syntax import (
            MAX_PARAMS,
            check_param_name,
            check_sum_names,
            parse_law,
            parse_switched,
        )

        if self.order not in (1, 2):
            raise ValueError(
                f"order must be 1 (dq/dt = u, Eq. (4.1)) or 2 (dv/dt = u, Eq. (5.1)), "
                f"got {self.order}"
            )
        if len(self.params) > MAX_PARAMS:
            raise ValueError(f"at most {MAX_PARAMS} parameters, got {len(self.params)}")
        try:
            names = [check_param_name(n) for n in self.params]
            check_sum_names(list(self.sums), names)
            parse_law(self.field, self.pair, self.sums, names, self.order, self.graph_pair)
            if self.switched is not None:
                if self.order != 1:
                    raise ModelError(
                        "switched: the hybrid switch of Fig. 4.13 is for first-order laws "
                        "(order = 1)"
                    )
                check_sum_names(list(self.switched.sums), names)
                parse_switched(self.switched.field, self.switched.sums, names)
                if self.switched.reach is not None and _num(self.switched.reach, "reach") <= 0:
                    raise ModelError("switched.reach must be positive")
        except ModelError as exc:
            raise ValueError(str(exc)) from None
        if self.max_speed is not None and _num(self.max_speed, "max_speed") <= 0:
            raise ValueError("max_speed must be positive (or left out for no saturation)")
        return self

    @property
    def has_graph_pair(self) -> bool:
        """Whether the law's graph pair term is not identically 0 (as parsed: the same test
        as :attr:`shapeverify.user_law.UserLaw.has_graph_pair`)."""
        from .user_law_syntax import parse_law

        terms = parse_law(
            self.field, self.pair, self.sums, list(self.params), self.order, self.graph_pair
        )
        return any(e != 0 for e in terms[3])


class ControllerSpec(_Strict):
    """Controller and parameters (Eqs. (4.3), (4.8), Fig. 4.13, Eq. (5.3)), or a user law."""

    law: Literal["4.3", "4.8", "hybrid", "5.3", "user"]
    #: ``law = "user"``: the law's terms and parameters (:mod:`shapeverify.user_law`)
    user: UserLawSpec | None = None
    p1: StrictInt = 2
    p2: Number = 1
    t1: Number = 2
    t2: Number = 2
    sigma: Literal["literal", "corrected"] = "corrected"
    #: tangential priority of Eq. (4.5): "literal" compares θ ∈ [0, 2π) as numbers (as
    #: printed); "circular" says j is ahead when (θ_j − θ_i) mod 2π ∈ (0, π)
    theta_order: Literal["literal", "circular"] = "literal"
    clockwise: StrictBool = False
    # Eq. (4.8): β0 at q_i as printed, or at the immobile robot; N̄_i with d_ij or d_ik
    beta: Literal["literal", "corrected"] = "corrected"
    nbar: Literal["literal", "corrected"] = "corrected"
    #: the vorticity term's modulation: "printed" h(q_i, q_j) = σ₋(N̄_i)σ₋(φ_ij) −
    #: f(N_i)σ₊(θ_ij)σ₊(φ_ij) as in Eq. (4.8); "active" scales all of h by f of N_i over the
    #: *active* (mobile) neighbours only, as the text after Eq. (4.8) describes ("the third
    #: term is modulated by ... f(N_i), ... only takes into account active neighbors")
    vorticity: Literal["printed", "active"] = "printed"
    # Eq. (5.3)
    c: Number = 1.0
    interaction: Literal["none", "5.4", "5.5", "sum"] = "none"
    k1: StrictInt = 4
    k2: StrictInt = 4
    delta: Number = 2.0
    Delta: Number = 10.0
    graph: Literal["proximity", "path", "none"] | list[tuple[StrictInt, StrictInt]] = "none"
    # Eqs. (4.11)-(4.12), hybrid controller
    a: Number = 50
    b: Number = 0.8
    c_hat: Number = 21
    d: Number = 12
    kappa: Number = 1
    phi_hat_form: Literal["literal", "corrected"] = "corrected"
    #: ψ̂ as printed (γ̂ > 0 inside Ŝ: circulation reverses at the switch) or with −γ̂
    psi_hat_orientation: Literal["literal", "corrected"] = "corrected"

    @model_validator(mode="after")
    def _user_table(self) -> ControllerSpec:
        if self.law == "user" and self.user is None:
            raise ValueError(
                "law = 'user' needs a [controller.user] table with field = [ux, uy] "
                "(and optionally pair, params, order, max_speed)"
            )
        if self.law == "user" and self.user is not None and self.user.has_graph_pair:
            if not isinstance(self.graph, list) and self.graph != "path":
                raise ValueError(
                    "[controller.user] graph_pair sums over the desired graph's neighbours: set "
                    "[controller] graph = 'path' or an edge list [[i, j], ...] (at most 2 "
                    f"neighbours per robot), got graph = {self.graph!r}"
                )
        if self.law == "5.3" and self.interaction in ("5.5", "sum"):
            if not isinstance(self.graph, list) and self.graph != "path":
                # (read before as the path for 'none' and as no graph for 'proximity')
                raise ValueError(
                    f"interaction = {self.interaction!r} includes Eq. (5.5), which keeps the "
                    "desired graph G^d's edges: set graph = 'path' or an edge list [[i, j], "
                    f"...] (at most 2 neighbours per robot), got graph = {self.graph!r}"
                )
        if self.law != "user" and self.user is not None:
            raise ValueError(
                f"[controller.user] is only read with law = 'user' (this scenario has law = "
                f"{self.law!r}); remove the table or set law = 'user'"
            )
        return self

    @property
    def order(self) -> int:
        """1: q̇ = u (Eq. (4.1)); 2: v̇ = u (Eq. (5.1))."""
        if self.law == "user":
            assert self.user is not None
            return self.user.order
        return 2 if self.law == "5.3" else 1

    @field_validator("p1")
    @classmethod
    def _p1_even(cls, v: int) -> int:
        if v <= 0 or v % 2:
            raise ValueError(f"p1 must be a positive even number (Eq. (4.4)), got {v}")
        return v


class FailedSpec(_Strict):
    """A failed (immobile) robot: an index into the team, with the time it fails."""

    index: StrictInt = Field(ge=0)
    at_time: Number = 0.0
    position: tuple[Number, Number] | None = None


class ScheduleSpec(_Strict):
    """A later boundary the team switches to at time ``t`` (Fig. 4.11)."""

    t: Number
    boundary: BoundarySpec


class VehicleSpec(_Strict):
    """The vehicle that carries each robot (Sec. 2.1.2); ``point`` is Eq. (2.1) itself.

    ``unicycle``: the offset-point feedback linearisation, offset l = ``offset`` from the
    axle, ``body_radius`` r circumscribing the robot about its axle, so the controller's
    disk (``robots.radius``) must be l + r; limits ``v_max`` and ``omega_max``.
    ``fixed_speed``: constant ``speed``, heading steered by a PI(D) loop (``kp``, ``ki``,
    ``kd``, derivative filter ``tau_d``, limit ``omega_max``) towards a waypoint
    ``lookahead`` ahead along the controller's direction.  Initial headings: ``heading``
    (one angle or one per robot, radians) or ``heading_seed`` (uniform, seeded).
    """

    model: Literal["point", "unicycle", "fixed_speed"] = "point"
    offset: Number | None = None
    body_radius: Number | None = None
    v_max: Number = 1.0
    omega_max: Number = 1.0
    speed: Number = 1.0
    lookahead: Number = 1.0
    kp: Number = 2.0
    ki: Number = 0.1
    kd: Number = 0.0
    tau_d: Number = 0.2
    heading: Number | list[Number] | None = None
    heading_seed: StrictInt | None = None

    @model_validator(mode="after")
    def _check(self) -> VehicleSpec:
        pos = ["v_max", "omega_max", "speed", "lookahead", "tau_d"]
        for k in pos:
            if not _num(getattr(self, k), k) > 0:
                raise ValueError(f"vehicle.{k} must be positive, got {getattr(self, k)!r}")
        for k in ("kp", "ki", "kd"):
            if _num(getattr(self, k), k) < 0:
                raise ValueError(f"vehicle.{k} must be ≥ 0, got {getattr(self, k)!r}")
        if self.model == "unicycle":
            if self.offset is None or self.body_radius is None:
                raise ValueError(
                    "vehicle.model = 'unicycle' needs 'offset' (l, from the axle to the "
                    "reference point) and 'body_radius' (r, circumscribing the robot about "
                    "its axle)"
                )
            if not _num(self.offset, "offset") > 0:
                raise ValueError(
                    f"vehicle.offset must be > 0, got {self.offset!r}: the offset-point map "
                    "has determinant l, so at l = 0 no (v, ω) moves the axle sideways"
                )
            if not _num(self.body_radius, "body_radius") > 0:
                raise ValueError(f"vehicle.body_radius must be > 0, got {self.body_radius!r}")
        elif self.offset is not None or self.body_radius is not None:
            raise ValueError(
                f"'offset' and 'body_radius' belong to vehicle.model = 'unicycle', "
                f"not {self.model!r}"
            )
        if self.model == "fixed_speed" and not _num(self.kp, "kp") > 0:
            raise ValueError("vehicle.kp must be > 0: with k_p = 0 the heading loop never turns")
        if self.heading is not None and self.heading_seed is not None:
            raise ValueError("give at most one of vehicle.heading and vehicle.heading_seed")
        return self

    def headings(self, n: int) -> np.ndarray:
        from .sim.vehicles import initial_headings

        h: float | list[float] | None
        if isinstance(self.heading, list):
            if len(self.heading) != n:
                raise ScenarioError(
                    f"vehicle.heading has {len(self.heading)} angles but the team has {n} robots"
                )
            h = [_num(v, "heading") for v in self.heading]
        else:
            h = None if self.heading is None else _num(self.heading, "heading")
        return initial_headings(n, h, self.heading_seed)


class SimulationSpec(_Strict):
    """``[simulation]``: the run's horizon, step and options (all optional).

    ``t_final / dt`` is bounded by ``max_steps`` (default :data:`MAX_STEPS`), so a typo
    cannot run for days; raise ``max_steps`` explicitly for a longer run.
    """

    t_final: Number | None = None
    dt: Number | None = None
    gain: Number | None = None
    converge_tol: Number | None = None
    integrator: Literal["rk4", "cvodes"] | None = None
    max_steps: StrictInt = Field(MAX_STEPS, gt=0)

    @model_validator(mode="after")
    def _bounds(self) -> SimulationSpec:
        t = None if self.t_final is None else _num(self.t_final, "t_final")
        h = None if self.dt is None else _num(self.dt, "dt")
        if t is not None and not t > 0:
            raise ValueError(f"simulation.t_final must be > 0, got {self.t_final!r}")
        if h is not None and not h > 0:
            raise ValueError(f"simulation.dt must be > 0, got {self.dt!r}")
        if self.converge_tol is not None and not _num(self.converge_tol, "converge_tol") > 0:
            raise ValueError(f"simulation.converge_tol must be > 0, got {self.converge_tol!r}")
        steps = (t if t is not None else 200.0) / (h if h is not None else 0.1)
        if steps > self.max_steps:
            raise ValueError(
                f"t_final / dt = {steps:.3g} steps exceeds max_steps = {self.max_steps}; "
                "shorten the run, enlarge dt, or raise simulation.max_steps explicitly"
            )
        return self

    def get(self, key: str, default: Any = None) -> Any:
        """The value of ``key`` as a number (or the integrator's name), ``default`` if unset."""
        v = getattr(self, key)
        if v is None:
            return default
        return v if key in ("integrator", "max_steps") else _num(v, key)


def horizon(
    sc: Scenario, t_final: float | None, dt: float | None, dt_default: float = 0.1
) -> tuple[float, float]:
    """``(t_final, dt)`` of a run: the overrides or the scenario's, checked finite, positive
    and within ``simulation.max_steps``."""
    import math

    T = float(t_final) if t_final is not None else float(sc.simulation.get("t_final", 200.0))
    h = float(dt) if dt is not None else float(sc.simulation.get("dt", dt_default))
    if not (math.isfinite(T) and T > 0):
        raise ScenarioError(f"{sc.meta.name}: t_final must be a finite number > 0, got {T!r}")
    if not (math.isfinite(h) and h > 0):
        raise ScenarioError(f"{sc.meta.name}: dt must be a finite number > 0, got {h!r}")
    if T / h > sc.simulation.max_steps:
        raise ScenarioError(
            f"{sc.meta.name}: t_final / dt = {T / h:.3g} steps exceeds simulation.max_steps = "
            f"{sc.simulation.max_steps}; raise it in the scenario if you mean it"
        )
    return T, h


class MetaSpec(_Strict):
    name: str
    figure: str | None = None
    #: the seed's caption of that figure, quoted (shown in the figure gallery)
    caption: str | None = None
    #: units of lengths and times, for axis labels ("m", "s"); unset: the seed gives none
    length_unit: str | None = Field(default=None, pattern=r"^[A-Za-zµ]{1,6}$")
    time_unit: str | None = Field(default=None, pattern=r"^[A-Za-zµ]{1,6}$")
    description: str | None = None
    assumed: list[str] = Field(default_factory=list)
    #: known findings about this scenario (ledger claims, replayable counterexamples),
    #: printed by ``simulate`` and ``scenario check``
    known: list[str] = Field(default_factory=list)

    @field_validator("name")
    @classmethod
    def _safe_name(cls, v: str) -> str:
        # the name becomes file names (-o DIR/<name>.json), C identifiers and comments
        try:
            return check_name(v, "meta.name")
        except UnsafeInputError as exc:
            raise ValueError(str(exc)) from None


class Scenario(_Strict):
    """A validated scenario file."""

    format: Literal[1] = 1
    meta: MetaSpec
    boundary: BoundarySpec
    workspace: WorkspaceSpec
    robots: RobotsSpec
    controller: ControllerSpec
    failed: list[FailedSpec] = Field(default_factory=list)
    schedule: list[ScheduleSpec] = Field(default_factory=list)
    #: the figure's point as checks of a run (:mod:`shapeverify.reports.figure_checks`)
    check: list[CheckSpec] = Field(default_factory=list)
    simulation: SimulationSpec = Field(default_factory=SimulationSpec)
    vehicle: VehicleSpec = Field(default_factory=VehicleSpec)

    @model_validator(mode="after")
    def _failed_in_team(self) -> Scenario:
        v = self.vehicle
        if v.model != "point" and self.controller.order == 2:
            raise ValueError(
                f"vehicle.model = {v.model!r} carries the first-order laws (4.3, 4.8, hybrid); "
                "a second-order law (Eq. (5.3), or order = 2) commands accelerations of a double "
                "integrator — use model = 'point'"
            )
        if v.model == "unicycle":
            lr = _num(v.offset, "offset") + _num(v.body_radius, "body_radius")  # type: ignore[arg-type]
            r = _num(self.robots.radius, "radius")
            if abs(lr - r) > 1e-9 * max(1.0, r):
                raise ValueError(
                    f"robots.radius = {r:g} but the unicycle's disk is offset + body_radius = "
                    f"{lr:g}; the controller must treat each robot as that disk (Sec. 2.1.2) — "
                    f"set robots.radius = {lr:g}"
                )
        if isinstance(v.heading, list) and len(v.heading) != self.robots.count:
            raise ValueError(
                f"vehicle.heading has {len(v.heading)} angles but robots.count = "
                f"{self.robots.count}"
            )
        for k, f in enumerate(self.failed):
            if f.index >= self.robots.count:
                raise ValueError(
                    f"failed[{k}].index = {f.index} but the team has "
                    f"{self.robots.count} robots (indices 0..{self.robots.count - 1})"
                )
        return self

    # -- building ---------------------------------------------------------------
    def build_boundary(self) -> bd.Boundary:
        return self.boundary.build()

    def build_workspace(self) -> bd.Workspace:
        return self.workspace.build()

    def _switch_of(self, u: UserLawSpec, boundary: bd.Boundary | None) -> tuple[Any, ...]:
        """(switched field, switched sums, φ̂ model, reach) of a user law's switch."""
        if u.switched is None:
            return (None, (), None, 0.0)
        from .model.hat import HatModel

        b = boundary if boundary is not None else self.build_boundary()
        reach = u.switched.reach
        if reach is None:
            reach = self.robots.influence_range
        if reach is None:
            raise ScenarioError(
                f"{self.meta.name}: [controller.user.switched] needs reach = … (or "
                "[robots] influence_range)"
            )
        hat = HatModel.of_scenario(self, b, self.build_workspace())
        return (u.switched.field, tuple(u.switched.sums.items()), hat, _num(reach, "reach"))

    def user_law(self, boundary: bd.Boundary | None = None) -> Any:
        """The :class:`shapeverify.user_law.UserLaw` of a ``law = "user"`` scenario."""
        from .user_law import UserLaw

        u = self.controller.user
        if u is None:
            raise ScenarioError(f"{self.meta.name}: law {self.controller.law!r} is not a user law")
        return UserLaw(
            boundary if boundary is not None else self.build_boundary(),
            self.build_workspace(),
            u.field,
            u.pair,
            tuple((n, _num(v, n)) for n, v in u.params.items()),
            u.order,
            None if u.max_speed is None else _num(u.max_speed, "max_speed"),
            tuple(u.sums.items()),
            u.graph_pair,
            *self._switch_of(u, boundary),
        )

    def initial_positions(self) -> np.ndarray:
        """Initial positions, ``(N, 2)``; random layouts are seeded and reproducible, and
        numbered by angle about the layout's centre with ``order = "angle"``."""
        P = self._positions()
        lay = self.robots.layout
        if self.robots.positions is None and lay is not None and lay.order == "angle":
            cx, cy = _num(lay.center[0], "center"), _num(lay.center[1], "center")
            P = P[np.argsort(np.arctan2(P[:, 1] - cy, P[:, 0] - cx), kind="stable")]
        return P

    def _positions(self) -> np.ndarray:
        n = self.robots.count
        if self.robots.positions is not None:
            return np.array([[_num(p[0], "x"), _num(p[1], "y")] for p in self.robots.positions])
        lay = self.robots.layout
        assert lay is not None
        rng = np.random.default_rng(lay.seed)
        cx, cy = _num(lay.center[0], "center"), _num(lay.center[1], "center")
        if lay.kind in ("random_annulus", "ring", "jittered_ring"):
            if lay.r_min is None or lay.r_max is None:
                raise ScenarioError(f"[robots.layout] kind = {lay.kind!r} needs r_min and r_max")
            r0, r1 = _num(lay.r_min, "r_min"), _num(lay.r_max, "r_max")
            if lay.kind == "ring":
                th = np.linspace(0, 2 * np.pi, n, endpoint=False)
                return np.column_stack([cx + r1 * np.cos(th), cy + r1 * np.sin(th)])
            if lay.kind == "jittered_ring":
                j = _num(lay.jitter, "jitter")
                if not 0 <= j < 1:
                    raise ScenarioError(f"[robots.layout] jitter must be in [0, 1), got {j}")
                step = 2 * np.pi / n
                th = np.arange(n) * step + rng.uniform(-j, j, n) * step / 2
                rr = rng.uniform(r0, r1, n)
                return np.column_stack([cx + rr * np.cos(th), cy + rr * np.sin(th)])
            return _poisson_annulus(rng, n, cx, cy, r0, r1, 2 * _num(self.robots.radius, "r"))
        if lay.box is None:
            raise ScenarioError(
                "[robots.layout] kind = 'random_box' needs box = [xmin, xmax, ymin, ymax]"
            )
        xmin, xmax, ymin, ymax = (_num(v, "box") for v in lay.box)
        return _poisson_box(rng, n, xmin, xmax, ymin, ymax, 2 * _num(self.robots.radius, "r"))


def _poisson_annulus(
    rng: np.random.Generator, n: int, cx: float, cy: float, r0: float, r1: float, sep: float
) -> np.ndarray:
    pts: list[tuple[float, float]] = []
    for _ in range(200 * n):
        if len(pts) == n:
            break
        r = np.sqrt(rng.uniform(r0**2, r1**2))
        t = rng.uniform(0, 2 * np.pi)
        p = (cx + r * np.cos(t), cy + r * np.sin(t))
        if all((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 > (1.25 * sep) ** 2 for q in pts):
            pts.append(p)
    if len(pts) < n:
        raise ScenarioError(
            f"could not place {n} non-overlapping robots in the annulus "
            f"{r0} ≤ r ≤ {r1}; widen it or use fewer robots"
        )
    return np.array(pts)


def _poisson_box(
    rng: np.random.Generator, n: int, xmin: float, xmax: float, ymin: float, ymax: float, sep: float
) -> np.ndarray:
    pts: list[tuple[float, float]] = []
    for _ in range(200 * n):
        if len(pts) == n:
            break
        p = (rng.uniform(xmin, xmax), rng.uniform(ymin, ymax))
        if all((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 > (1.25 * sep) ** 2 for q in pts):
            pts.append(p)
    if len(pts) < n:
        raise ScenarioError(f"could not place {n} non-overlapping robots in the box; enlarge it")
    return np.array(pts)


def _format_validation(exc: ValidationError, source: str) -> str:
    lines = [f"{source}: {exc.error_count()} problem(s) in the scenario:"]
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"]) or "(top level)"
        msg = err["msg"]
        if err["type"] == "extra_forbidden":
            msg = "unknown key (check the spelling; see the format in the docs)"
        elif err["type"] == "missing":
            msg = "required key is missing"
        elif err["type"] == "union_tag_invalid":
            msg = f"unknown type {err.get('input')!r}; {msg}"
        lines.append(f"  - {loc}: {msg}")
    return "\n".join(lines)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a TOML scenario; raise :class:`ScenarioError` naming file and key."""
    p = Path(path)
    if not p.exists():
        raise ScenarioError(
            f"{p}: no such scenario file; shipped scenarios: {', '.join(shipped_scenarios())}"
        )
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise ScenarioError(f"{p}: not a UTF-8 text file ({exc.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"{p}: not valid TOML: {exc}") from None
    return scenario_from_dict(data, str(p))


def scenario_from_dict(data: dict[str, Any], source: str = "<scenario>") -> Scenario:
    """Validate a scenario given as a dict; also builds the boundary to catch model errors."""
    try:
        sc = Scenario.model_validate(data)
    except ValidationError as exc:
        raise ScenarioError(_format_validation(exc, source)) from None
    try:
        b = sc.build_boundary()
        ws = sc.build_workspace()
        for spec in [sc.boundary, *(e.boundary for e in sc.schedule)]:
            if spec.type == "expression":  # the other types are star-shaped by construction
                bd.check_star_shaped(b if spec is sc.boundary else spec.build(), ws)
    except (ModelError, ExpressionError) as exc:
        raise ScenarioError(f"{source}: boundary/workspace: {exc}") from None
    return sc


def shipped_scenarios() -> list[str]:
    """Names of the example scenarios shipped with the package."""
    root = resources.files("shapeverify") / "scenarios"
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def resolve_scenario(name_or_path: str) -> Path:
    """A path as given, or the shipped scenario of that name (``fig4_8``)."""
    p = Path(name_or_path)
    if p.exists():
        return p
    root = resources.files("shapeverify") / "scenarios"
    cand = root / f"{name_or_path.removesuffix('.toml')}.toml"
    if cand.is_file():
        return Path(str(cand))
    from .links.mission import shipped_missions

    names = shipped_scenarios()
    hint = did_you_mean(name_or_path.removesuffix(".toml"), names + shipped_missions())
    raise ScenarioError(
        f"'{name_or_path}' is neither a file nor a shipped scenario{hint}; "
        "`shapeverify scenario list` lists them"
    )
