"""Claims: properties of symbolic objects, with provenance and assumptions.

Kinds
-----
:class:`Identity`
    ``expr == 0`` on a domain (also built from ``lhs == rhs``,
    perpendicularity ``a · b == 0`` and parallelism ``a × b == 0``, and
    time derivatives along a closed loop: :func:`along_flow`).
:class:`Sign`
    ``expr ≥ 0`` / ``> 0`` / ``≤ 0`` / ``< 0`` on a domain.
:class:`PSD`
    a symmetric matrix is positive semidefinite on a domain; proved by a
    certificate M = Σ c_k w_k w_kᵀ with every c_k ≥ 0 proved, refuted by a
    point and a vector v with vᵀ M v < 0.
:class:`Limit`
    ``lim_{var → point±} expr == value``.
:class:`ZeroSet`
    on the domain, ``expr == 0`` exactly where ``factor == 0``.

Every claim records its provenance (seed equation / proposition), its
assumptions in words, whether it is the *literal* printed form, and, for a
corrected claim, which literal claim it is an erratum of.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import sympy as sp

from ..errors import ClaimError
from .domain import Domain, FunctionSpec

RELATIONS = (">=0", ">0", "<=0", "<0")


@dataclass
class Claim:
    """Base of every claim (see the module docstring)."""

    id: str
    title: str
    provenance: str
    domain: Domain = field(default_factory=Domain)
    functions: tuple[FunctionSpec, ...] = ()
    assumptions: tuple[str, ...] = ()
    literal: bool = True
    erratum_of: str | None = None
    note: str = ""
    expect: str | None = None  # for tests/reports: the verdict the ledger expects, if known
    #: the thesis's own statement this claim is (not a step of its proof): "Prop. 4.3.1", …
    thesis_statement: str | None = None

    kind: ClassVar[str] = "claim"

    def exprs(self) -> list[sp.Expr]:
        raise NotImplementedError

    def free_symbols(self) -> list[sp.Symbol]:
        syms: set[sp.Symbol] = set()
        for e in self.exprs():
            syms |= {s for s in e.free_symbols if isinstance(s, sp.Symbol)}
        return sorted(syms, key=lambda s: s.name)

    def latex(self) -> str:
        raise NotImplementedError

    def mathml(self) -> str:
        """Presentation MathML of the statement (rendered natively by browsers)."""
        rel = self.relation()
        if rel is None or sp.count_ops(rel) > 120:
            return ""
        try:
            return sp.mathml(rel, printer="presentation")
        except Exception:
            return ""

    def relation(self) -> sp.Basic | None:
        return None

    def check(self) -> None:
        if not self.id or not isinstance(self.id, str):
            raise ClaimError("a claim needs a non-empty string id")
        declared = {f.func for f in self.functions}
        for e in self.exprs():
            for app in e.atoms(sp.core.function.AppliedUndef):
                if app.func not in declared:
                    raise ClaimError(
                        f"claim {self.id}: unspecified function {app.func} is used but not "
                        "declared; add a FunctionSpec stating its properties"
                    )


def _latex(e: sp.Basic, limit: int = 900) -> str:
    ops = sp.count_ops(e)
    if ops > 400:  # cheaper than printing a huge expression only to drop it
        return r"\text{(expression of " + str(ops) + " operations)}"
    s = sp.latex(e)
    return (
        s if len(s) <= limit else r"\text{(expression of " + str(sp.count_ops(e)) + " operations)}"
    )


@dataclass
class Identity(Claim):
    """``expr == 0`` for every point of the domain."""

    expr: sp.Expr = sp.Integer(0)
    lhs: sp.Expr | None = None
    rhs: sp.Expr | None = None
    kind: ClassVar[str] = "identity"

    def __post_init__(self) -> None:
        self.expr = sp.S(self.expr)

    def exprs(self) -> list[sp.Expr]:
        return [self.expr]

    def relation(self) -> sp.Basic | None:
        if self.lhs is not None and self.rhs is not None:
            return sp.Eq(self.lhs, self.rhs, evaluate=False)
        return sp.Eq(self.expr, 0, evaluate=False)

    def latex(self) -> str:
        if self.lhs is not None and self.rhs is not None:
            return f"{_latex(self.lhs)} = {_latex(self.rhs)}"
        return f"{_latex(self.expr)} = 0"

    @staticmethod
    def equal(id: str, lhs: sp.Expr, rhs: sp.Expr, **kw: object) -> Identity:
        return Identity(id=id, expr=lhs - rhs, lhs=lhs, rhs=rhs, **kw)  # type: ignore[arg-type]

    @staticmethod
    def perpendicular(id: str, a: sp.Matrix, b: sp.Matrix, **kw: object) -> Identity:
        dot = (a.T * b)[0, 0]
        c = Identity(id=id, expr=dot, **kw)  # type: ignore[arg-type]
        c.lhs, c.rhs = dot, sp.Integer(0)
        return c

    @staticmethod
    def parallel(id: str, a: sp.Matrix, b: sp.Matrix, **kw: object) -> Identity:
        cross = a[0] * b[1] - a[1] * b[0]
        return Identity(id=id, expr=cross, **kw)  # type: ignore[arg-type]


@dataclass
class Sign(Claim):
    """``expr rel 0`` (``rel`` one of ``>=0``, ``>0``, ``<=0``, ``<0``) on the domain."""

    expr: sp.Expr = sp.Integer(0)
    rel: str = ">=0"
    kind: ClassVar[str] = "sign"

    def __post_init__(self) -> None:
        self.expr = sp.S(self.expr)

    def check(self) -> None:
        super().check()
        if self.rel not in RELATIONS:
            raise ClaimError(
                f"claim {self.id}: relation must be one of {RELATIONS}, got {self.rel!r}"
            )

    def exprs(self) -> list[sp.Expr]:
        return [self.expr]

    def relation(self) -> sp.Basic | None:
        cls = {
            ">=0": sp.GreaterThan,
            ">0": sp.StrictGreaterThan,
            "<=0": sp.LessThan,
            "<0": sp.StrictLessThan,
        }[self.rel]
        return cls(self.expr, 0, evaluate=False)

    def latex(self) -> str:
        op = {">=0": r"\ge", ">0": ">", "<=0": r"\le", "<0": "<"}[self.rel]
        return f"{_latex(self.expr)} {op} 0"


@dataclass
class PSD(Claim):
    """A symmetric matrix is positive semidefinite on the domain."""

    matrix: sp.Matrix = field(default_factory=lambda: sp.zeros(1, 1))
    certificate: list[tuple[sp.Expr, sp.Matrix]] | None = None
    kind: ClassVar[str] = "psd"

    def check(self) -> None:
        super().check()
        if self.matrix.rows != self.matrix.cols:
            raise ClaimError(f"claim {self.id}: matrix must be square")

    def exprs(self) -> list[sp.Expr]:
        out = list(self.matrix)
        for c, w in self.certificate or []:
            out.append(c)
            out.extend(list(w))
        return out

    def latex(self) -> str:
        return _latex(self.matrix) + r" \succeq 0"


@dataclass
class Limit(Claim):
    """``lim_{var → point (dir)} expr == value``."""

    expr: sp.Expr = sp.Integer(0)
    var: sp.Symbol = sp.Symbol("w")
    point: sp.Expr = sp.oo
    direction: str = "+"
    value: sp.Expr = sp.Integer(0)
    kind: ClassVar[str] = "limit"

    def exprs(self) -> list[sp.Expr]:
        return [self.expr, self.value]

    def free_symbols(self) -> list[sp.Symbol]:
        return [s for s in super().free_symbols() if s != self.var]

    def __post_init__(self) -> None:
        self.value = sp.S(self.value)
        self.point = sp.S(self.point)

    def relation(self) -> sp.Basic | None:
        return sp.Eq(
            sp.Limit(self.expr, self.var, self.point, self.direction), self.value, evaluate=False
        )

    def latex(self) -> str:
        d = "" if self.point in (sp.oo, -sp.oo) else ("^{+}" if self.direction == "+" else "^{-}")
        return (
            rf"\lim_{{{sp.latex(self.var)} \to {sp.latex(self.point)}{d}}} "
            f"{_latex(self.expr)} = {sp.latex(self.value)}"
        )


@dataclass
class ZeroSet(Claim):
    """On the domain, ``expr == 0`` if and only if ``factor == 0``."""

    expr: sp.Expr = sp.Integer(0)
    factor: sp.Symbol = sp.Symbol("h")
    kind: ClassVar[str] = "zeroset"

    def exprs(self) -> list[sp.Expr]:
        return [self.expr]

    def latex(self) -> str:
        return rf"{_latex(self.expr)} = 0 \iff {sp.latex(self.factor)} = 0"


def time_derivative(V: sp.Expr, states: Sequence[sp.Symbol], rates: Sequence[sp.Expr]) -> sp.Expr:
    """V̇ = Σ_k ∂V/∂x_k · ẋ_k along the closed loop ẋ = rates."""
    if len(states) != len(rates):
        raise ClaimError(f"{len(states)} states but {len(rates)} rates")
    return sum((sp.diff(V, s) * r for s, r in zip(states, rates, strict=True)), sp.Integer(0))


def along_flow(
    id: str,
    V: sp.Expr,
    states: Sequence[sp.Symbol],
    rates: Sequence[sp.Expr],
    claimed: sp.Expr,
    relation: str = "==",
    **kw: object,
) -> Claim:
    """A claim about V̇ along ẋ = rates: ``V̇ == claimed`` or ``V̇ ≤ claimed`` (relation)."""
    vdot = time_derivative(V, states, rates)
    if relation == "==":
        return Identity.equal(id, vdot, claimed, **kw)
    if relation == "<=":
        return Sign(id=id, expr=claimed - vdot, rel=">=0", **kw)  # type: ignore[arg-type]
    if relation == ">=":
        return Sign(id=id, expr=vdot - claimed, rel=">=0", **kw)  # type: ignore[arg-type]
    raise ClaimError(f"claim {id}: relation must be ==, <= or >=, got {relation!r}")
