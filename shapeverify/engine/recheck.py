"""Independent re-checks of verdicts, with no search.

* A rewriting derivation is replayed operation by operation on the claim's own
  expression; every fingerprint must match and the last result must be 0.  As
  an independent sanity check the claim's expression is also enclosed with Arb
  balls at seeded exact points (unspecified functions instantiated), and every
  enclosure must contain 0.
* A sign, PSD-certificate, limit or zero-set derivation is re-derived by its
  deterministic procedure and must reach the same conclusion; sampled exact
  points must not contradict it.
* A counterexample is rebuilt *from its recorded text* -- rationals parsed as
  numbers, function members parsed with the safe expression parser -- and the
  claim's expression is enclosed again at higher precision (100 digits).
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from ..expr_parser import parse_expression
from .arb_eval import ball_str, certain_sign, enclose
from .claims import PSD, Claim, Identity, Limit, Sign, ZeroSet
from .domain import rationalize
from .registry import kind_of
from .rewrite import apply
from .search import at_point, exact_zero, instantiate, sign_violates
from .strategies import (
    compute_limit,
    limits_differ,
    limits_equal,
    prove_psd_certificate,
    prove_psd_minors,
    prove_zeroset,
    sign_derivation,
    split_parts,
)
from .verdict import Counterexample, Derivation, Result, Verdict, digest


def _sample_exact(claim: Claim, k: int, seed: int) -> list[dict[sp.Symbol, sp.Expr]]:
    rng = np.random.default_rng(seed)
    syms = claim.free_symbols()
    pts = claim.domain.sample(syms, rng, 50 * k)
    out = []
    for p in pts[:k]:
        out.append(
            {
                s: (sp.Integer(round(v)) if s.is_integer else rationalize(float(v), 1000))
                for s, v in zip(syms, p, strict=True)
            }
        )
    return out


def _members(claim: Claim, seed: int) -> dict:
    rng = np.random.default_rng(seed)
    return {f.func: f.members(rng, 1)[0] for f in claim.functions}


def _denominators(e: sp.Expr) -> list[sp.Expr]:
    """The bases of the negative powers in ``e`` (its denominators, as written)."""
    out: list[sp.Expr] = []
    for p in e.atoms(sp.Pow):
        if p.exp.is_negative and p.base not in out:
            out.append(p.base)
    return sorted(out, key=sp.default_sort_key)


def _sanity_zero(claim: Claim, seed: int) -> tuple[bool, str]:
    """Independent numerical sanity check of an identity, and its definedness side
    condition: at seeded exact points of the region the expression (unspecified
    functions instantiated) is enclosed in Arb balls *as written* (no automatic
    simplification).  A finite enclosure shows the expression is defined there — every
    denominator is nonzero, every log/sqrt argument in its domain — and must contain 0.
    If no sampled point shows the expression defined, the check fails closed: an
    expression undefined on its whole region (0/0 everywhere) is never PROVED."""
    members = _members(claim, seed)
    expr = instantiate(claim, claim.exprs()[0], members)
    checked, undefined = 0, 0
    first: dict[sp.Symbol, sp.Expr] | None = None
    for pt in _sample_exact(claim, 12, seed):
        try:
            ball = enclose(at_point(expr, pt), 60)
        except (ValueError, ZeroDivisionError):
            undefined += 1  # NotEnclosable: not finite here (undefined or unknown node)
            continue
        if not ball.contains(0):
            return False, f"sanity check failed: value at {pt} is {ball}, not 0"
        checked += 1
        first = first or pt
        if checked == 3:
            break
    dens = _denominators(claim.exprs()[0])
    if checked == 0:
        return False, (
            f"no sampled exact point of the region (of {undefined}) shows the expression "
            "defined (finite Arb enclosure): it may be undefined, e.g. 0/0, on all of it — "
            "not PROVED"
        )
    side = (
        f"side condition: holds where the expression is defined ({len(dens)} denominator(s) "
        f"≠ 0, e.g. {str(dens[0])[:60]}); defined at {first}"
        if dens
        else f"defined at {first}"
    )
    return True, f"Arb enclosures at {checked} exact point(s) contain 0; {side}"


def _second_check(exprs: list[sp.Expr]) -> tuple[bool, str]:
    """The independent polynomial check (:mod:`.polycheck`) of every expression: PROVED
    needs it to confirm; "not applicable" or "not a consequence of the recorded rules"
    leaves the claim UNKNOWN, and says so."""
    from .polycheck import independent_zero

    notes = []
    for k, e in enumerate(exprs):
        ok, note = independent_zero(e)
        if ok is not True:
            where = f" (part {k + 1} of {len(exprs)})" if len(exprs) > 1 else ""
            verdict = "not applicable" if ok is None else "DISAGREES"
            return False, f"independent polynomial check {verdict}{where}: {note}"
        notes.append(note)
    return True, "independent polynomial check confirms: " + notes[0] + (
        f" (and {len(exprs) - 1} more part(s))" if len(exprs) > 1 else ""
    )


def recheck_derivation(claim: Claim, d: Derivation, seed: int = 7) -> tuple[bool, str]:
    """Re-check a PROVED verdict's derivation; (ok, message)."""
    kind = kind_of(claim)
    if kind is not None and kind.recheck_derivation is not None:
        return kind.recheck_derivation(claim, d, recheck_derivation)
    if d.strategy == "rewrite":
        assert isinstance(claim, Identity)
        ops = d.replay["ops"]
        results = apply(ops, claim.expr)
        for step, r in zip(d.steps, results, strict=True):
            if step.fingerprint != digest(r):
                return False, f"replay of '{step.op}' gave a different result"
        if results[-1] != 0:
            return False, "replay does not end at 0"
        ok, msg = _sanity_zero(claim, seed)
        if not ok:
            return ok, msg
        ok2, msg2 = _second_check([claim.expr])
        if not ok2:
            return False, msg2
        return True, (
            f"replayed {len(ops)} operations (fingerprints match, ends at 0); {msg}; {msg2}"
        )
    if d.strategy == "rewrite-split":
        assert isinstance(claim, Identity)
        _, parts = split_parts(claim.expr)
        ops_per_part = d.replay["ops_per_part"]
        if len(parts) != len(ops_per_part):
            return False, "split produced a different number of parts"
        for (label, part), ops, step in zip(parts, ops_per_part, d.steps, strict=True):
            res = apply(ops, part)
            if res[-1] != 0 or digest(res[-1]) != step.fingerprint:
                return False, f"replay of part {label} does not end at 0"
        ok, msg = _sanity_zero(claim, seed)
        if not ok:
            return ok, msg
        ok2, msg2 = _second_check([part for _, part in parts])
        if not ok2:
            return False, msg2
        return True, f"replayed {len(parts)} parts, each ends at 0; {msg}; {msg2}"
    if d.strategy == "sign":
        assert isinstance(claim, Sign)
        d2 = sign_derivation(claim.expr, claim.rel, claim.functions)
        if d2 is None or [s.fingerprint for s in d2.steps] != [s.fingerprint for s in d.steps]:
            return False, "re-derivation of the sign proof differs"
        inst = instantiate(claim, claim.expr, _members(claim, seed))
        defined = 0
        for pt in _sample_exact(claim, 12, seed):
            try:
                enclose(at_point(inst, pt), 60)
            except (ValueError, ZeroDivisionError):
                continue  # not finite (undefined) here
            defined += 1
            s = certain_sign(at_point(inst, pt))
            if sign_violates(s, claim.rel):
                return False, f"sanity check failed at {pt}"
            if defined == 3:
                break
        if defined == 0:
            return False, (
                "no sampled exact point shows the expression defined (finite Arb "
                "enclosure): a sign of an expression undefined on its region is not PROVED"
            )
        return True, (
            "sign proof re-derived identically; the expression is defined at "
            f"{defined} sampled exact point(s), none contradicts it"
        )
    if d.strategy == "psd-certificate":
        assert isinstance(claim, PSD)
        d2 = prove_psd_certificate(claim)
        if d2 is None:
            return False, "certificate does not re-verify"
        return True, f"certificate re-verified: {len(claim.certificate or [])} rank-one terms"
    if d.strategy == "certified-bnb":
        from .certificate_check import check_certificate
        from .region import RegionSign

        assert isinstance(claim, RegionSign)
        return check_certificate(claim, d.replay["certificate"])
    if d.strategy == "psd-minors":
        assert isinstance(claim, PSD)
        return (prove_psd_minors(claim) is not None), "principal minors recomputed and re-signed"
    if d.strategy == "limit":
        assert isinstance(claim, Limit)
        L = compute_limit(claim)
        if not limits_equal(L, claim.value):
            return False, f"recomputed limit {L} differs from {claim.value}"
        return True, f"limit recomputed: {L}"
    if d.strategy == "zeroset":
        assert isinstance(claim, ZeroSet)
        return (prove_zeroset(claim) is not None), "factorisation and strict signs re-derived"
    if d.strategy == "decision-procedure":
        from .decide import decide

        dec = decide(claim)
        if dec.status != "proved":
            return False, f"re-run of the decision procedure: {dec.status} ({dec.detail})"
        return True, (
            "re-run of z3 nlsat from the claim: unsatisfiable again (the same procedure, not "
            "an independent check)"
        )
    return False, f"no re-checker for strategy {d.strategy!r}"


def rebuild_point(claim: Claim, cex: Counterexample) -> dict[sp.Symbol, sp.Expr]:
    """The counterexample's point, from its recorded text (numbers only, no eval)."""
    by_name = {s.name: s for s in claim.free_symbols()}
    pt: dict[sp.Symbol, sp.Expr] = {}
    for name, text in cex.point.items():
        if name not in by_name:
            raise ValueError(f"counterexample names unknown symbol {name!r}")
        pt[by_name[name]] = parse_expression(text, {})
    return pt


def rebuild_functions(claim: Claim, cex: Counterexample) -> dict:
    """The concrete function members, parsed from text with the safe parser."""
    out = {}
    specs = {str(f.func): f for f in claim.functions}
    for name, text in cex.functions.items():
        args_txt, body = text.split("->", 1)
        names = [a.strip() for a in args_txt.strip().strip("()").split(",") if a.strip()]
        syms = [sp.Symbol(n, real=True) for n in names]
        lam = sp.Lambda(
            tuple(syms), parse_expression(body.strip(), dict(zip(names, syms, strict=True)))
        )
        out[specs[name].func] = lam
    return out


def recheck_counterexample(claim: Claim, cex: Counterexample) -> tuple[bool, str]:
    """Replay a REFUTED verdict from its recorded text at 100 digits."""
    if isinstance(claim, Limit):
        if cex.point:  # a limit with parameters: recompute it at the recorded values
            pt = rebuild_point(claim, cex)
            Lp = sp.limit(claim.expr.subs(pt), claim.var, claim.point, claim.direction)
            return limits_differ(Lp, sp.S(claim.value).subs(pt)), (
                f"at {pt} the recomputed limit is {Lp}; differs from {claim.value}"
            )
        L = compute_limit(claim)
        return limits_differ(L, claim.value), (
            f"recomputed limit {L}; differs from the claimed {claim.value}"
        )
    from .arb_compile import compile_arb
    from .region import RegionSign

    kind = kind_of(claim)
    if kind is not None and kind.recheck_counterexample is not None:
        return kind.recheck_counterexample(claim, cex)
    if isinstance(claim, RegionSign):
        syms = list(claim.variables)
        vals = [parse_expression(cex.point[s.name], {}) for s in syms]
        import flint

        args = [flint.arb(flint.fmpq(int(sp.Rational(v).p), int(sp.Rational(v).q))) for v in vals]
        root = claim.root_box()
        q = [sp.Rational(v) for v in vals]
        in_box = all(
            sp.Rational(lo.numerator, lo.denominator)
            <= v
            <= sp.Rational(hi.numerator, hi.denominator)
            for v, (lo, hi) in zip(q, root, strict=True)
        )
        inside = in_box and all(compile_arb(g, syms)(args) > 0 for g in claim.constraints)
        b = compile_arb(claim.expr, syms)(args)
        if not b.is_finite():
            return False, f"the enclosure at the point is not finite ({b}): no refutation"
        bad = {">0": b.upper() <= 0, ">=0": b < 0, "<0": b.lower() >= 0, "<=0": b > 0}[claim.rel]
        return bool(inside and bad), f"re-enclosed at the point: {b}"
    pt = rebuild_point(claim, cex)
    if not claim.domain.contains_exact(pt):
        return False, "counterexample point is not in the claim's domain"
    members = rebuild_functions(claim, cex)
    if isinstance(claim, PSD):
        v = sp.Matrix([parse_expression(t, {}) for t in cex.extra["vector"]])
        q = (v.T * instantiate(claim, claim.matrix, members).subs(pt) * v)[0, 0]
        s = certain_sign(q, 100)
        return s == -1, f"vᵀMv enclosed at 100 digits: {ball_str(q, 40)}"
    assert isinstance(claim, Identity | Sign)
    val = at_point(instantiate(claim, claim.expr, members), pt)
    if isinstance(claim, Sign) and claim.rel in (">0", "<0") and exact_zero(val):
        return True, "value is exactly 0 (rational arithmetic): violates the strict sign"
    s = certain_sign(val, 100)
    if isinstance(claim, Identity):
        return s != 0, f"value enclosed at 100 digits: {ball_str(val, 40)} (≠ 0)"
    bad = sign_violates(s, claim.rel)
    return bad, f"value enclosed at 100 digits: {ball_str(val, 40)}"


def recheck(result: Result) -> tuple[bool, str]:
    """Re-check a result's evidence; UNKNOWN needs none."""
    if result.verdict is Verdict.PROVED and result.derivation is not None:
        return recheck_derivation(result.claim, result.derivation)
    if result.verdict is Verdict.REFUTED and result.counterexample is not None:
        return recheck_counterexample(result.claim, result.counterexample)
    return result.verdict is Verdict.UNKNOWN, "no evidence to re-check"
