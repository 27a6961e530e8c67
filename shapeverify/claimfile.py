"""User claim files for ``shapeverify check CLAIMS.toml``.

A claim file states claims about the user's own boundary and controller.  All
expressions go through the safe parser (:mod:`shapeverify.expr_parser`).

Format
------
.. code-block:: toml

    format = 1
    # optional: a boundary and workspace, with the same keys as in scenario files;
    # they make the names gamma, phi, psi, f (= gamma**2) and beta0 available.
    [boundary]
    type = "star"
    [workspace]
    R0 = 50

    [[claim]]                      # an identity in x, y
    id = "pythagoras"
    kind = "identity"
    lhs = "sin(x)**2 + cos(x)**2"
    rhs = "1"                      # or: expr = "..." (meaning expr == 0)

    [[claim]]                      # a sign condition on a box or a disk
    id = "phi-nonneg"
    kind = "sign"
    expr = "phi"
    relation = ">=0"               # >=0 | >0 | <=0 | <0
    region = { disk = [0, 0, 45] } # or { box = [xmin, xmax, ymin, ymax] }

    [[claim]]                      # V-dot along a seed controller for N robots
    id = "vdot"
    kind = "derivative"
    controller = "4.3"             # 4.3 (needs [boundary]) | 5.3
    robots = 2
    V = "phi"                      # per robot, summed over the team (Eq. (4.9))
    relation = "=="                # == (with claimed) | <=0
    claimed = "-(phi_x**2 + phi_y**2)*fN"

    [[claim]]                      # Hessian positive semidefinite at given points
    id = "convex"
    kind = "hessian_psd"
    expr = "x**4 + y**2"
    points = [[1, 0], [0.5, 2]]

Names
-----
Everywhere: ``x, y`` and ``r, theta`` (polar about the boundary's centre).  With a
``[boundary]``: ``gamma, phi, psi, f, beta0``.  In ``claimed`` of a 4.3 derivative:
``phi_x, phi_y`` (∇φ at the robot), ``fN`` = f(N_i), ``gT`` = g(T_i) (arbitrary
functions with values in (0, 1)).  For 5.3 the per-robot V may also use ``vx, vy``
and ``f``; ``pair`` (an expression in ``rho``, the distance) adds Σ_edges pair(‖q_ij‖)
to V; ``interaction`` = none | 5.4 | 5.5 with ``k``, ``Delta`` and damping ``c``.
"""

from __future__ import annotations

import tomllib
from itertools import combinations
from pathlib import Path
from typing import Any, Literal

import sympy as sp
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    StrictFloat,
    StrictInt,
    ValidationError,
    model_validator,
)

from . import boundaries as bd
from .engine import PSD, Claim, Domain, FunctionSpec, Identity, Sign, along_flow
from .errors import ClaimError, ExpressionError, ScenarioError, ShapeverifyError
from .expr_parser import parse_expression, parse_number
from .navigation import ShapeModel, curl_z, grad
from .scenario import BoundarySpec, WorkspaceSpec


class _Strict(BaseModel):
    # unknown keys are errors, NaN/inf are not numbers, no bool-as-int
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class Region(_Strict):
    box: tuple[StrictFloat, StrictFloat, StrictFloat, StrictFloat] | None = None
    disk: tuple[StrictFloat, StrictFloat, StrictFloat] | None = None

    @model_validator(mode="after")
    def _one(self) -> Region:
        if self.box is not None and self.disk is not None:
            raise ValueError("give one of region.box and region.disk, not both")
        if self.box is not None:
            x0, x1, y0, y1 = self.box
            if not (x0 < x1 and y0 < y1):
                raise ValueError(f"region.box = {list(self.box)} is empty; need x0 < x1, y0 < y1")
        if self.disk is not None and not self.disk[2] > 0:
            raise ValueError(f"region.disk radius must be > 0, got {self.disk[2]}")
        return self


class ClaimSpec(_Strict):
    id: str = Field(min_length=1)
    kind: Literal["identity", "sign", "derivative", "hessian_psd"]
    title: str = ""
    expr: str | None = None
    lhs: str | None = None
    rhs: str | None = None
    relation: str | None = None
    region: Region | None = None
    controller: Literal["4.3", "5.3"] | None = None
    robots: StrictInt = Field(default=2, ge=1, le=6)
    V: str | None = None
    claimed: str | None = None
    pair: str | None = None
    interaction: Literal["none", "5.4", "5.5"] = "none"
    k: StrictInt = 4
    Delta: StrictFloat = 10.0
    c: StrictFloat | str = 1.0
    points: list[tuple[StrictFloat | str, StrictFloat | str]] | None = Field(None, max_length=1000)


class ClaimFile(_Strict):
    format: Literal[1] = 1
    boundary: BoundarySpec | None = None
    workspace: WorkspaceSpec | None = None
    claim: list[ClaimSpec] = Field(min_length=1)


def _names(model: ShapeModel | None) -> dict[str, sp.Expr]:
    center = model.boundary.center if model else (sp.Integer(0), sp.Integer(0))
    r, th = bd.polar(center)
    names: dict[str, sp.Expr] = {"x": bd.X, "y": bd.Y, "r": r, "theta": th}
    if model is not None:
        names.update(
            {
                "gamma": model.gamma,
                "phi": model.phi,
                "psi": model.psi,
                "f": model.shape_function,
                "beta0": model.beta0,
            }
        )
    return names


def _region_domain(region: Region | None, ws_radius: float | None) -> Domain:
    if region is None:
        rad = ws_radius or 10.0
        return Domain(
            {bd.X: (-rad, rad), bd.Y: (-rad, rad)},
            constraints=((rad**2 - bd.X**2 - bd.Y**2),) if ws_radius else (),
            description=f"|x|, |y| ≤ {rad}",
        )
    if region.box is not None:
        x0, x1, y0, y1 = region.box
        if not (x0 < x1 and y0 < y1):
            raise ClaimError(
                "region.box must be [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax"
            )
        return Domain({bd.X: (x0, x1), bd.Y: (y0, y1)}, description=f"box {region.box}")
    if region.disk is not None:
        cx, cy, rad = region.disk
        if rad <= 0:
            raise ClaimError("region.disk radius must be positive")
        return Domain(
            {bd.X: (cx - rad, cx + rad), bd.Y: (cy - rad, cy + rad)},
            constraints=(rad**2 - (bd.X - cx) ** 2 - (bd.Y - cy) ** 2,),
            description=f"disk centre ({cx}, {cy}) radius {rad}",
        )
    raise ClaimError("region needs 'box' or 'disk'")


def _parse(text: str | None, names: dict[str, sp.Expr], field: str) -> sp.Expr:
    if text is None:
        raise ClaimError(f"field '{field}' is required for this kind of claim")
    try:
        return parse_expression(text, names)
    except ExpressionError as exc:
        raise ClaimError(f"field '{field}': {exc}") from None


def _build(
    spec: ClaimSpec, model: ShapeModel | None, ws_radius: float | None, source: str
) -> list[Claim]:
    names = _names(model)
    title = spec.title or spec.id
    prov = f"user claim file {source}"
    dom = _region_domain(spec.region, ws_radius)
    if spec.kind == "identity":
        if spec.expr is not None:
            e = _parse(spec.expr, names, "expr")
            return [Identity(id=spec.id, title=title, provenance=prov, expr=e, domain=dom)]
        lhs, rhs = _parse(spec.lhs, names, "lhs"), _parse(spec.rhs, names, "rhs")
        return [Identity.equal(spec.id, lhs, rhs, title=title, provenance=prov, domain=dom)]
    if spec.kind == "sign":
        rel = spec.relation or ">=0"
        if rel not in (">=0", ">0", "<=0", "<0"):
            raise ClaimError(f"field 'relation': must be >=0, >0, <=0 or <0, got {rel!r}")
        e = _parse(spec.expr, names, "expr")
        return [Sign(id=spec.id, title=title, provenance=prov, expr=e, rel=rel, domain=dom)]
    if spec.kind == "hessian_psd":
        e = _parse(spec.expr, names, "expr")
        if not spec.points:
            raise ClaimError("field 'points': give at least one [x, y] point")
        H = sp.hessian(e, (bd.X, bd.Y))
        out: list[Claim] = []
        for k, (px, py) in enumerate(spec.points):
            try:
                pt = {bd.X: _exact(px), bd.Y: _exact(py)}
            except ExpressionError as exc:
                raise ClaimError(f"field 'points[{k}]': {exc}") from None
            out.append(
                PSD(
                    id=f"{spec.id}[{k}]",
                    title=f"{title} at ({px}, {py})",
                    provenance=prov,
                    matrix=H.subs(pt),
                    domain=Domain(description=f"the point ({px}, {py})"),
                )
            )
        return out
    return [_derivative(spec, model, title, prov)]


def _exact(v: float | str) -> sp.Expr:
    if isinstance(v, str):
        parse_number(v)
        return parse_expression(v, {})
    return sp.Rational(repr(float(v))) if isinstance(v, float) else sp.Integer(v)


def _derivative(spec: ClaimSpec, model: ShapeModel | None, title: str, prov: str) -> Claim:
    n = spec.robots
    rel = spec.relation or "<=0"
    if rel not in ("==", "<=0"):
        raise ClaimError(f"field 'relation': derivative claims take == or <=0, got {rel!r}")
    if spec.controller is None:
        raise ClaimError("field 'controller': give 4.3 or 5.3")
    V = sp.Integer(0)
    states: list[sp.Symbol] = []
    rates: list[sp.Expr] = []
    claimed = sp.Integer(0)
    functions: list[FunctionSpec] = []
    iv: dict[sp.Symbol, tuple[float, float]] = {}
    cons: list[sp.Expr] = []
    rad = float(model.workspace.R0) * 0.95 if model else 10.0
    if spec.controller == "4.3":
        if model is None:
            raise ClaimError("controller 4.3 needs a [boundary] and [workspace] table")
        f, g = sp.Function("f"), sp.Function("g")
        functions += [FunctionSpec(f, 1, "unit"), FunctionSpec(g, 1, "unit")]
        for i in range(1, n + 1):
            xi, yi = sp.symbols(f"x_{i} y_{i}", real=True)
            Ni, Ti = sp.symbols(f"N_{i} T_{i}", real=True)
            sub = {bd.X: xi, bd.Y: yi}
            phi = model.phi.subs(sub, simultaneous=True)
            psi = model.psi.subs(sub, simultaneous=True)
            gphi, cpsi = grad(phi, (xi, yi)), curl_z(psi, (xi, yi))
            u = -gphi * f(Ni) - cpsi * g(Ti)
            names = {k: v.subs(sub, simultaneous=True) for k, v in _names(model).items()}
            names.update({"phi_x": gphi[0], "phi_y": gphi[1], "fN": f(Ni), "gT": g(Ti)})
            V += _parse(spec.V, names, "V")
            if rel == "==":
                claimed += _parse(spec.claimed, names, "claimed")
            states += [xi, yi]
            rates += list(u)
            iv[xi], iv[yi] = (-rad, rad), (-rad, rad)
            cons.append(sp.Float(rad) ** 2 - xi**2 - yi**2)
    else:
        c = _exact(spec.c)
        qs = {i: sp.symbols(f"x_{i} y_{i}", real=True) for i in range(1, n + 1)}
        vs = {i: sp.symbols(f"vx_{i} vy_{i}", real=True) for i in range(1, n + 1)}
        rho = sp.Symbol("rho", positive=True)
        gexpr = {
            "none": sp.Integer(0),
            "5.4": 1 / rho**spec.k,
            "5.5": 1 / (_exact(spec.Delta) - rho) ** spec.k,
        }[spec.interaction]
        pair = _parse(spec.pair, {"rho": rho}, "pair") if spec.pair else sp.Integer(0)
        fshape = model.shape_function if model is not None else sp.Integer(0)
        edges = list(combinations(range(1, n + 1), 2))
        dist = {
            e: sp.sqrt((qs[e[0]][0] - qs[e[1]][0]) ** 2 + (qs[e[0]][1] - qs[e[1]][1]) ** 2)
            for e in edges
        }
        u_all = {}
        for i in qs:
            sub = {bd.X: qs[i][0], bd.Y: qs[i][1]}
            fi = fshape.subs(sub, simultaneous=True)
            u = []
            for k in (0, 1):
                gsum = sum(
                    (sp.diff(gexpr.subs(rho, dist[e]), qs[i][k]) for e in edges if i in e),
                    sp.Integer(0),
                )
                u.append(-sp.diff(fi, qs[i][k]) - c * vs[i][k] - gsum)
            u_all[i] = u
            names = {k: v.subs(sub, simultaneous=True) for k, v in _names(model).items()}
            names.update({"vx": vs[i][0], "vy": vs[i][1]})
            V += _parse(spec.V, names, "V")
            if rel == "==":
                claimed += _parse(spec.claimed, names, "claimed")
            states += [qs[i][0], qs[i][1]]
            rates += [vs[i][0], vs[i][1]]
            for s in (*qs[i], *vs[i]):
                iv[s] = (-rad, rad)
        for e in edges:
            V += pair.subs(rho, dist[e])
        for i in qs:
            states += list(vs[i])
            rates += u_all[i]
    dom = Domain(iv, constraints=tuple(cons), description=f"{n} robots")
    return along_flow(
        spec.id,
        V,
        states,
        rates,
        claimed if rel == "==" else sp.Integer(0),
        "==" if rel == "==" else "<=",
        title=title,
        provenance=prov,
        functions=tuple(functions),
        domain=dom,
    )


def load_claims(path: str | Path) -> list[Claim]:
    """Read a claim file; every mistake is a :class:`ClaimError` naming file, claim, field."""
    p = Path(path)
    if not p.exists():
        raise ClaimError(f"{p}: no such claim file")
    try:
        data: dict[str, Any] = tomllib.loads(p.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, IsADirectoryError) as exc:
        raise ClaimError(f"{p}: not a UTF-8 text file ({exc.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ClaimError(f"{p}: not valid TOML: {exc}") from None
    try:
        cf = ClaimFile.model_validate(data)
    except ValidationError as exc:
        lines = [f"{p}: {exc.error_count()} problem(s):"]
        claims_raw = data.get("claim", []) if isinstance(data.get("claim"), list) else []
        for err in exc.errors():
            loc = list(err["loc"])
            where = ".".join(str(x) for x in loc)
            if loc[:1] == ["claim"] and len(loc) > 1 and isinstance(loc[1], int):
                cid = claims_raw[loc[1]].get("id", "?") if loc[1] < len(claims_raw) else "?"
                where = f"claim {loc[1]} (id {cid!r}), field {'.'.join(map(str, loc[2:]))}"
            msg = "unknown field" if err["type"] == "extra_forbidden" else err["msg"]
            lines.append(f"  - {where}: {msg}")
        raise ClaimError("\n".join(lines)) from None
    model = None
    ws_radius = None
    try:
        if cf.boundary is not None:
            ws = cf.workspace.build() if cf.workspace else bd.Workspace.of(100)
            model = ShapeModel(cf.boundary.build(), ws)
            ws_radius = float(ws.R0)
    except (ShapeverifyError, ScenarioError) as exc:
        raise ClaimError(f"{p}: [boundary]/[workspace]: {exc}") from None
    out: list[Claim] = []
    seen: set[str] = set()
    for k, spec in enumerate(cf.claim):
        if spec.id in seen:
            raise ClaimError(f"{p}: claim {k} (id {spec.id!r}): the id is used twice")
        seen.add(spec.id)
        try:
            out.extend(_build(spec, model, ws_radius, str(p)))
        except ClaimError as exc:
            raise ClaimError(f"{p}: claim {k} (id {spec.id!r}): {exc}") from None
    return out
