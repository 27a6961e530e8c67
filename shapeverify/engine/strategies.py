"""Exact strategies: each tries to PROVE a claim and returns a derivation or None.

Like cvxpy's reductions, each strategy is small, decides whether it applies,
and either returns its result or passes the claim on.  The runner
(:mod:`shapeverify.engine.runner`) calls them with a time budget.

* :func:`prove_identity` — rewriting pipelines down to 0.
* :func:`prove_sign` — rewrite to one fraction, over-approximate transcendental
  atoms by fresh signed symbols (sound for universal sign claims: the fresh
  symbols range over a superset of the atoms' values), factor, and decide every
  factor's sign from sympy's assumptions (even powers, sums of positive terms,
  products of signed terms).
* :func:`prove_psd_certificate` — verify M = Σ c_k w_k w_kᵀ exactly and
  every c_k ≥ 0 with :func:`prove_sign`.
* :func:`prove_limit` — sympy's Gruntz limit, compared with the claimed value.
* :func:`prove_zeroset` — expr = factor^m · w / d with w and d of strict sign.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import sympy as sp
from sympy.core.function import AppliedUndef

from .arb_eval import ball_str, certain_sign
from .claims import PSD, Identity, Limit, Sign, ZeroSet
from .domain import FunctionSpec
from .rewrite import IDENTITY_PIPELINES, apply
from .verdict import Derivation, Step, digest, short


def _steps(ops: list[str], results: list[sp.Expr]) -> list[Step]:
    return [Step(op, short(r), digest(r)) for op, r in zip(ops, results, strict=True)]


#: the largest expression (``sympy.count_ops``) an expensive rewriting step is applied to;
#: the ledger's largest are 730 (trigsimp) and 45 (simplify)
MAX_OPS: dict[str, int] = {"simplify": 400, "trigsimp": 2000, "radsimp": 4000}


def apply_bounded(ops: list[str], e: sp.Expr) -> list[sp.Expr] | None:
    """:func:`~shapeverify.engine.rewrite.apply`, or ``None`` when an expensive step
    would see an expression above its :data:`MAX_OPS` limit."""
    out: list[sp.Expr] = []
    cur = e
    for name in ops:
        limit = MAX_OPS.get(name)
        if limit is not None and sp.count_ops(cur) > limit:
            return None
        cur = apply([name], cur)[0]
        out.append(cur)
    return out


def identity_derivation(
    expr: sp.Expr, pipelines: list[list[str]] | None = None
) -> Derivation | None:
    """Try the pipelines on ``expr``; a derivation if one reaches exactly 0.

    The work budget is deterministic: a pipeline is abandoned before an expensive step
    (:data:`MAX_OPS`) when the expression reaching it has more operations than that
    step's limit, so the outcome never depends on the machine's speed or load."""
    for ops in pipelines or IDENTITY_PIPELINES:
        results = apply_bounded(ops, expr)
        if results is not None and results[-1] == 0:
            return Derivation(
                "rewrite", _steps(ops, results), "expression rewrites to 0", replay={"ops": ops}
            )
    return None


def prove_identity(claim: Identity) -> Derivation | None:
    return identity_derivation(claim.expr)


def split_atoms(e: sp.Expr) -> list[sp.Expr]:
    """Applied unspecified functions of plain symbols, e.g. f(N_1), that appear in no
    derivative: they may be replaced by free symbols (the claim must hold for every value)."""
    cand = [a for a in e.atoms(AppliedUndef) if all(isinstance(x, sp.Symbol) for x in a.args)]
    hidden = [d for d in e.atoms(sp.Derivative, sp.Subs)]
    ok = [a for a in cand if not any(d.has(a) for d in hidden)]
    return sorted(ok, key=str)


def split_parts(e: sp.Expr) -> tuple[list[sp.Symbol], list[tuple[str, sp.Expr]]]:
    """e with atoms A_k replaced by symbols: the parts ∂e/∂A_k and e|_{A=0}."""
    atoms = split_atoms(e)
    syms = [sp.Symbol(f"A_{k}", real=True) for k in range(len(atoms))]
    ea = e.subs(dict(zip(atoms, syms, strict=True)), simultaneous=True)
    parts = [(f"d/d({a})", sp.diff(ea, A)) for a, A in zip(atoms, syms, strict=True)]
    parts.append(("at all atoms = 0", ea.subs({A: 0 for A in syms}, simultaneous=True)))
    return atoms, parts


def prove_identity_split(claim: Identity) -> Derivation | None:
    """Split on the values of unspecified functions: e ≡ 0 if ∂e/∂A_k ≡ 0 for every
    replaced value A_k and e ≡ 0 at A = 0 (sound with no linearity assumption)."""
    atoms, parts = split_parts(claim.expr)
    if not atoms:
        return None
    steps: list[Step] = []
    ops_per_part: list[list[str]] = []
    for label, part in parts:
        d = identity_derivation(part)
        if d is None:
            return None
        ops_per_part.append(d.replay["ops"])
        steps.append(
            Step(
                f"part {label}",
                "0",
                d.steps[-1].fingerprint,
                "via " + " > ".join(s.op for s in d.steps),
            )
        )
    return Derivation(
        "rewrite-split",
        steps,
        f"every part vanishes after replacing {len(atoms)} function value(s) "
        f"({', '.join(map(str, atoms))}) by free symbols: expression ≡ 0",
        [f"replaced {a} by a free symbol" for a in atoms],
        replay={"ops_per_part": ops_per_part},
    )


# -- signs -------------------------------------------------------------------------------


def abstract_atoms(e: sp.Expr, functions: Sequence[FunctionSpec] = ()) -> tuple[sp.Expr, list[str]]:
    """Replace exp(a) and positive radicals by fresh signed symbols (a sound over-approximation).

    * exp(a), a real: a fresh positive symbol; if a > 0 by assumptions, 1 + p with
      p > 0; if a < 0, 1/(1 + p).
    * b**(k/2) with b > 0 by assumptions and k odd: a fresh positive symbol.
    * an unspecified function declared ``positive`` or ``unit`` (values in (0, 1)):
      a fresh positive symbol; ``nonnegative``: a fresh nonnegative symbol.
    Returns the new expression and the list of replacements, in words.
    """
    notes: list[str] = []
    counter = [0]

    def fresh() -> sp.Symbol:
        counter[0] += 1
        return sp.Symbol(f"p_{counter[0]}", positive=True)

    def rep_exp(x: sp.Expr) -> sp.Expr:
        arg = x.args[0]
        if arg.is_positive:
            p = fresh()
            notes.append(f"exp({short(arg, 60)}) > 1 -> 1 + {p}")
            return 1 + p
        if arg.is_negative:
            p = fresh()
            notes.append(f"0 < exp({short(arg, 60)}) < 1 -> 1/(1 + {p})")
            return 1 / (1 + p)
        if arg.is_real:
            p = fresh()
            notes.append(f"exp({short(arg, 60)}) > 0 -> {p}")
            return p
        return x

    kinds = {f.func: f.kind for f in functions}

    def is_signed_fn(x: sp.Basic) -> bool:
        return isinstance(x, AppliedUndef) and kinds.get(x.func) in (
            "positive",
            "unit",
            "nonnegative",
        )

    def rep_fn(x: sp.Expr) -> sp.Expr:
        counter[0] += 1
        kind = kinds[x.func]
        p = (
            sp.Symbol(f"p_{counter[0]}", positive=True)
            if kind != "nonnegative"
            else sp.Symbol(f"p_{counter[0]}", nonnegative=True)
        )
        notes.append(f"{x} is {kind} -> {p}")
        return p

    e1 = e.replace(is_signed_fn, rep_fn)
    e2 = e1.replace(lambda x: isinstance(x, sp.exp), rep_exp)

    def is_rad(x: sp.Basic) -> bool:
        return (
            isinstance(x, sp.Pow)
            and x.exp.is_Rational
            and not x.exp.is_Integer
            and bool(x.base.is_positive)
        )

    def rep_rad(x: sp.Expr) -> sp.Expr:
        p = fresh()
        notes.append(f"({short(x.base, 60)})^{x.exp} > 0 -> {p}")
        return p if x.exp > 0 else 1 / p

    e3 = e2.replace(is_rad, rep_rad)
    return e3, notes


def factor_sign(f: sp.Expr) -> int | None:
    """+1 (positive), 0 (nonnegative), −1 (negative), −2 (nonpositive) or None (unknown)."""
    if f.is_positive:
        return 1
    if f.is_negative:
        return -1
    if f.is_nonnegative:
        return 0
    if f.is_nonpositive:
        return -2
    return None


def _combine(signs: list[int]) -> tuple[int, bool]:
    """Sign of a product: (+1/−1, strict)."""
    neg = sum(1 for s in signs if s in (-1, -2)) % 2 == 1
    strict = all(s in (1, -1) for s in signs)
    return (-1 if neg else 1), strict


def sign_derivation(
    expr: sp.Expr, rel: str, functions: Sequence[FunctionSpec] = ()
) -> Derivation | None:
    """Prove ``expr rel 0`` for all values allowed by the symbols' assumptions."""
    steps: list[Step] = []
    facts: list[str] = []
    e = expr.doit()
    steps.append(Step("doit", short(e), digest(e)))
    e = sp.together(e)
    steps.append(Step("together", short(e), digest(e)))
    e_abs, notes = abstract_atoms(e, functions)
    if notes:
        steps.append(Step("abstract", short(e_abs), digest(e_abs), "; ".join(notes)))
        facts.extend(f"over-approximation: {n}" for n in notes)
    e_c = sp.cancel(sp.together(e_abs))
    steps.append(Step("cancel", short(e_c), digest(e_c)))
    num, den = sp.fraction(e_c)
    parts: list[tuple[str, sp.Expr]] = [("numerator", num), ("denominator", den)]
    signs: dict[str, tuple[int, bool]] = {}
    for label, part in parts:
        coeff, factors = sp.factor_list(part)
        fs: list[int] = []
        if coeff == 0:
            signs[label] = (0, False)
            facts.append(f"{label} is 0")
            continue
        fs.append(1 if coeff > 0 else -1)
        for f, k in factors:
            if k % 2 == 0:
                nz = f.is_nonzero
                s = 1 if nz else 0
                facts.append(
                    f"{label} factor ({short(f, 120)})^{k}: "
                    f"{'positive' if nz else 'nonnegative'} (even power)"
                )
            else:
                s0 = factor_sign(f)
                if s0 is None:
                    return None
                s = s0
                facts.append(
                    f"{label} factor ({short(f, 120)})^{k}: "
                    f"{ {1: 'positive', 0: 'nonnegative', -1: 'negative', -2: 'nonpositive'}[s0] }"
                    " (sympy assumptions)"
                )
            fs.append(s)
        signs[label] = _combine(fs)
    nsgn, nstrict = signs["numerator"]
    dsgn, dstrict = signs["denominator"]
    if not dstrict:
        return None  # the denominator might vanish: not defined everywhere
    total = nsgn * dsgn
    ok = {
        ">=0": total > 0 or num == 0,
        ">0": total > 0 and nstrict,
        "<=0": total < 0 or num == 0,
        "<0": total < 0 and nstrict,
    }[rel]
    if num == 0:
        ok = rel in (">=0", "<=0")
    if not ok:
        return None
    concl = {">=0": "≥ 0", ">0": "> 0", "<=0": "≤ 0", "<0": "< 0"}[rel]
    return Derivation(
        "sign", steps, f"expression {concl} on the domain", facts, replay={"rel": rel}
    )


def prove_sign(claim: Sign) -> Derivation | None:
    return sign_derivation(claim.expr, claim.rel, claim.functions)


# -- PSD -------------------------------------------------------------------------------------


def prove_psd_certificate(claim: PSD) -> Derivation | None:
    """Verify the claim's certificate M = Σ c_k w_k w_kᵀ with c_k ≥ 0."""
    if not claim.certificate:
        return None
    n = claim.matrix.rows
    total = sp.zeros(n, n)
    for c, w in claim.certificate:
        total += c * (w * w.T)
    steps: list[Step] = []
    facts: list[str] = []
    diff = claim.matrix - total
    for i in range(n):
        for j in range(i, n):
            d = identity_derivation(diff[i, j])
            if d is None:
                return None
            steps.append(
                Step(
                    f"entry({i},{j})",
                    "0",
                    d.steps[-1].fingerprint,
                    "via " + " > ".join(s.op for s in d.steps),
                )
            )
    for k, (c, _) in enumerate(claim.certificate):
        d = sign_derivation(c, ">=0")
        if d is None:
            return None
        facts.append(f"c_{k} = {short(c, 120)} ≥ 0: " + "; ".join(d.facts[-3:]))
    facts.append(f"M − Σ c_k w_k w_kᵀ = 0 entrywise ({n}×{n}); hence vᵀMv = Σ c_k (w_kᵀv)² ≥ 0")
    return Derivation(
        "psd-certificate",
        steps,
        "M is a nonnegative combination of rank-one squares, hence positive semidefinite",
        facts,
        replay={"terms": len(claim.certificate)},
    )


def prove_psd_minors(claim: PSD) -> Derivation | None:
    """A constant matrix: every principal minor is exactly 0 or rigorously > 0."""
    M = claim.matrix
    if any(e.free_symbols for e in M):
        return None
    n = M.rows
    if any(sp.cancel(M[i, j] - M[j, i]) != 0 for i in range(n) for j in range(n)):
        return None
    from itertools import combinations

    facts: list[str] = []
    for k in range(1, n + 1):
        for idx in combinations(range(n), k):
            m = M.extract(list(idx), list(idx)).det(method="berkowitz")
            m = sp.nsimplify(m) if m.is_Rational else m
            if sp.cancel(sp.together(m)) == 0:
                facts.append(f"minor {idx}: exactly 0")
                continue
            if certain_sign(m) != 1:
                return None
            facts.append(f"minor {idx}: {ball_str(m, 20)} > 0 (Arb)")
    return Derivation(
        "psd-minors",
        [Step("principal-minors", f"{2**n - 1} minors", digest(M))],
        "every principal minor is ≥ 0 (exactly 0 or rigorously positive), "
        "hence positive semidefinite",
        facts,
        replay={},
    )


# -- limits ----------------------------------------------------------------------------------


def limits_equal(L: sp.Expr, value: sp.Expr) -> bool:
    """Exact equality of a computed limit and a claimed value (infinities included)."""
    if L == value:
        return True
    if L.has(sp.oo, -sp.oo, sp.zoo, sp.nan) or value.has(sp.oo, -sp.oo, sp.zoo, sp.nan):
        return False
    return sp.cancel(sp.together(L - value)) == 0


def limits_differ(L: sp.Expr, value: sp.Expr) -> bool:
    """Certainly different: a finite limit against an infinite claim (or vice versa), or
    two constants whose difference has a rigorous nonzero Arb enclosure."""
    inf = (sp.oo, -sp.oo, sp.zoo)
    if value in inf and L not in inf and not L.has(*inf, sp.nan) and L.is_finite:
        return True
    if L in inf and value not in inf and value.is_finite:
        return True
    if L.free_symbols or value.free_symbols or L.has(*inf) or value.has(*inf):
        return False
    return certain_sign(L - value) != 0


def compute_limit(claim: Limit) -> sp.Expr:
    return sp.limit(claim.expr, claim.var, claim.point, claim.direction)


def prove_limit(claim: Limit) -> tuple[Derivation | None, Any]:
    """Return (derivation if the limit equals the claimed value, the computed limit)."""
    L = compute_limit(claim)
    if limits_equal(L, claim.value):
        return (
            Derivation(
                "limit", [Step("gruntz-limit", short(L), digest(L))], f"the limit is {L}", replay={}
            ),
            L,
        )
    return None, L


# -- zero sets -------------------------------------------------------------------------------


def prove_zeroset(claim: ZeroSet) -> Derivation | None:
    """expr == factor^m · w / d with m ≥ 1 and w, d of strict sign on the domain."""
    e = sp.cancel(sp.together(claim.expr.doit()))
    num, den = sp.fraction(e)
    h = claim.factor
    poly = sp.Poly(num, h)
    m = min(mon[0] for mon in poly.monoms())
    if m < 1:
        return None
    w = sp.cancel(num / h**m)
    dw = sign_derivation(w, ">0") or sign_derivation(w, "<0")
    dd = sign_derivation(den, ">0") or sign_derivation(den, "<0")
    if dw is None or dd is None:
        return None
    steps = [
        Step("cancel", short(e), digest(e)),
        Step(
            "split",
            f"({h})^{m} * ({short(w, 120)}) / ({short(den, 120)})",
            digest(sp.Tuple(w, den)),
        ),
    ]
    facts = [
        f"w = {short(w, 100)} has a strict sign: " + "; ".join(dw.facts[-2:]),
        f"d = {short(den, 100)} has a strict sign: " + "; ".join(dd.facts[-2:]),
    ]
    return Derivation(
        "zeroset", steps, f"zero exactly where {h} = 0 (multiplicity {m})", facts, replay={"m": m}
    )
