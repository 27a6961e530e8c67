"""The one sympy → Arb compiler of the engine (python-flint balls).

:func:`compile_arb` turns a sympy expression into a function of Arb balls, one per
symbol: every operation rounds outward, so the ball it returns contains every value the
expression takes on the input balls.  Point enclosures (:func:`shapeverify.engine.arb_eval.
enclose`), the certified branch-and-bound (:mod:`.certified`), its independent checker and
the packing certificates (over complex balls, :func:`compile_acb`, for the curve length's
``acb.integral``) all evaluate through it; the helpers here (:func:`ipow`,
:func:`abs_ball`, :func:`minmax`) are the operations python-flint gets wrong or lacks for
balls straddling 0.

Supported nodes: numbers (Floats at their exact binary value), π, e, symbols, + and ×,
integer, rational and symbolic powers, exp, log, sin, cos, tan, atan, sinh, cosh, tanh,
Abs, Max, Min, sign, atan2; sin/cos of k·atan2(Y, X) + c on the branch continuous across
the negative x-axis.  Anything else is a :class:`~shapeverify.errors.ClaimError`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import flint
import sympy as sp

from ..errors import ClaimError

#: default working precision (decimal digits)
DPS = 30


class NotEnclosable(ValueError):
    """The expression has a node the evaluator does not know, or its enclosure is not a
    finite ball (NaN, ±∞: a division by a ball containing 0, log of a ball reaching 0, …).
    Callers fail closed: no enclosure, no verdict."""


def _abs(a: flint.arb) -> flint.arb:
    """|a| as a ball, also for balls containing 0 (python-flint's ``abs`` keeps the
    midpoint's sign information loosely; this is the hull [0, max(|lo|, |hi|)] then)."""
    if a >= 0:
        return a
    if a <= 0:
        return -a
    hi = a.upper() if a.upper() > -a.lower() else -a.lower()
    # the hull [0, hi]; nonnegative_part() keeps its lower end exactly at 0 (the union's
    # radius rounding would put it a hair below, and "≥ 0" could never be shown)
    return flint.arb(0).union(hi).nonnegative_part()


def abs_ball(a: flint.arb) -> flint.arb:
    """|a| as a ball (see :func:`_abs`)."""
    return _abs(a)


def minmax(bs: list[flint.arb], big: bool) -> flint.arb:
    """A ball containing max(bs) (``big``) or min(bs); NaN if any ball is not finite.

    max(A, B) ∈ [max(lo), max(hi)]: any lower end is a valid lower bound of max(lo); for
    max(hi) keep every upper end not certainly below another one and take their union —
    mirrored for min.  When every ball is ≥ 0 (≤ 0) the result is clamped to it exactly
    (the unions' radius rounding would otherwise reach a hair past 0)."""
    if not all(b.is_finite() for b in bs):
        return flint.arb("nan")
    los, his = [b.lower() for b in bs], [b.upper() for b in bs]
    if big:
        lo = max(los, key=float)
        keep = [h for h in his if not any(h2 > h for h2 in his)]
        hi = keep[0]
        for h in keep[1:]:
            hi = hi.union(h)
        res = lo.union(hi)
    else:
        hi = min(his, key=float)
        keep = [x for x in los if not any(x2 < x for x2 in los)]
        lo = keep[0]
        for x in keep[1:]:
            lo = lo.union(x)
        res = lo.union(hi)
    if all(b >= 0 for b in bs):
        res = res.nonnegative_part()
    elif all(b <= 0 for b in bs):
        res = -((-res).nonnegative_part())
    return res


def ipow(b: flint.arb, n: int) -> flint.arb:
    """b**n for an integer n ≥ 0, correct for balls that straddle 0 (python-flint's
    ``arb ** int`` returns NaN there): even powers through |b| (tight), odd powers as
    b·|b|^(n−1) (monotone, so the hull of the endpoints' powers contains it)."""
    if n == 0:
        return flint.arb(1)
    if b > 0 or b < 0:
        return b**n
    m = _abs(b)
    acc = flint.arb(1)
    base, k = m, n - 1 if n % 2 else n
    while k:  # |b|**k by squaring (all factors ≥ 0)
        if k & 1:
            acc = acc * base
        base = base * base
        k >>= 1
    return acc if n % 2 == 0 else b * acc


def _arb_of_number(e: sp.Expr) -> flint.arb:
    if isinstance(e, sp.Integer):
        return flint.arb(int(e))
    if isinstance(e, sp.Rational):
        return flint.arb(int(e.p)) / flint.arb(int(e.q))
    if isinstance(e, sp.Float):
        m, ex = e._mpf_[1], e._mpf_[2]
        sign = -1 if e._mpf_[0] else 1
        return flint.arb(sign * int(m)) * flint.arb(2) ** int(ex)
    raise NotEnclosable(f"number {e!r}")


def _periodic_atan2(arg: sp.Expr) -> tuple[int, sp.Expr, sp.Expr, sp.Expr] | None:
    """(k, Y, X, c) when ``arg`` = k·atan2(Y, X) + c with an integer k ≠ 0 and c free of
    atan2, else ``None``."""
    atans = list(arg.atoms(sp.atan2))
    if len(atans) != 1:
        return None
    a = atans[0]
    k = arg.coeff(a)
    c = sp.expand(arg - k * a)
    if not (k.is_Integer and k != 0) or c.has(sp.atan2):
        return None
    return int(k), a.args[0], a.args[1], c


def compile_arb(
    expr: sp.Expr, syms: Sequence[sp.Symbol], digits: int = DPS, *, complex_balls: bool = False
) -> Callable[[list[flint.arb]], flint.arb]:
    """Compile ``expr`` to a function of Arb balls (one per symbol), evaluated at ``digits``
    decimal digits; a NaN ball where an operation is undefined on its inputs.

    ``complex_balls``: the function of acb (complex) balls instead, for the integrands of
    ``acb.integral`` (see :func:`compile_acb`); only the nodes that are analytic functions
    of their arguments (numbers, +, ×, integer powers, exp, log, sin, cos, tan, atan,
    sinh, cosh, tanh) are accepted then."""
    pos = {s: i for i, s in enumerate(syms)}
    lift: Callable[[flint.arb], flint.arb] = flint.acb if complex_balls else (lambda a: a)

    def real_only(e: sp.Basic) -> None:
        if complex_balls:
            raise ClaimError(
                f"cannot integrate {type(e).__name__} rigorously (not analytic): {str(e)[:60]}"
            )

    # common subexpressions: each distinct node is compiled once and, within one
    # evaluation, enclosed once (the same ball serves every occurrence, as it would if
    # it were recomputed: the enclosure stays rigorous)
    compiled: dict[sp.Basic, Callable[[list[flint.arb]], flint.arb]] = {}
    seen: dict[int, flint.arb] = {}

    def build(e: sp.Basic) -> Callable[[list[flint.arb]], flint.arb]:
        got = compiled.get(e)
        if got is not None:
            return got
        raw = build_node(e)
        if isinstance(e, sp.Symbol) or e.is_Number:
            compiled[e] = raw
            return raw
        key = len(compiled)

        def once(v: list[flint.arb]) -> flint.arb:
            r = seen.get(key)
            if r is None:
                r = seen[key] = raw(v)
            return r

        compiled[e] = once
        return once

    def build_node(e: sp.Basic) -> Callable[[list[flint.arb]], flint.arb]:
        if isinstance(e, sp.Symbol):
            if e not in pos:
                raise ClaimError(f"symbol {e} has no interval in the region")
            k = pos[e]
            return lambda v: v[k]
        if e.is_Integer:
            c = lift(flint.arb(int(e)))
            return lambda v: c
        if e.is_Rational:  # rounded at the precision of the evaluation, not of compiling
            fq = flint.fmpq(int(e.p), int(e.q))
            return lambda v: lift(flint.arb(fq))
        if isinstance(e, sp.Float):
            # the Float's exact binary value (its str() keeps only 15 digits)
            c = lift(_arb_of_number(e))
            return lambda v: c
        if e is sp.pi:
            return lambda v: lift(flint.arb.pi())
        if e is sp.E:
            return lambda v: lift(flint.arb(1).exp())
        if isinstance(e, sp.Add):
            fs = [build(a) for a in e.args]

            def add(v: list[flint.arb]) -> flint.arb:
                acc = fs[0](v)
                for f in fs[1:]:
                    acc = acc + f(v)
                return acc

            return add
        if isinstance(e, sp.Mul):
            fs = [build(a) for a in e.args]

            def mul(v: list[flint.arb]) -> flint.arb:
                acc = fs[0](v)
                for f in fs[1:]:
                    acc = acc * f(v)
                return acc

            return mul
        if isinstance(e, sp.Pow):
            fb = build(e.base)
            x = e.exp
            if x.is_Integer and complex_balls:  # acb ** int is a product: analytic
                n = int(x)
                return lambda v: fb(v) ** n if n >= 0 else 1 / fb(v) ** (-n)
            if x.is_Integer:
                # python-flint's arb ** int is NaN for a ball straddling 0: ipow encloses
                # even powers through |b| and odd ones monotonically (arb_eval.ipow)
                n = int(x)
                if n >= 0:
                    return lambda v: ipow(fb(v), n)
                return lambda v: flint.arb(1) / ipow(fb(v), -n)
            real_only(e)
            if x == sp.Rational(1, 2):
                return lambda v: fb(v).sqrt()
            if x == sp.Rational(-1, 2):
                return lambda v: flint.arb(1) / fb(v).sqrt()
            if x.is_Rational and x > 0:
                ex = flint.arb(flint.fmpq(int(x.p), int(x.q)))
                nonneg = bool(e.base.is_nonnegative)

                def mono(v: list[flint.arb]) -> flint.arb:
                    b = fb(v)
                    if b > 0:
                        return b**ex
                    if nonneg and b.upper() >= 0:
                        # the base is ≥ 0 by construction (sympy's assumptions), so its
                        # values lie in [0, upper]; t ↦ t^e is increasing on [0, ∞)
                        return flint.arb(0).union(b.upper() ** ex)
                    return flint.arb("nan")

                return mono
            fx = build(x)
            return lambda v: (fx(v) * fb(v).log()).exp()
        unary = {
            sp.exp: "exp",
            sp.log: "log",
            sp.sin: "sin",
            sp.cos: "cos",
            sp.tan: "tan",
            sp.atan: "atan",
            sp.sinh: "sinh",
            sp.cosh: "cosh",
            sp.tanh: "tanh",
        }
        if (
            isinstance(e, sp.sin | sp.cos)
            and not complex_balls
            and (per := _periodic_atan2(e.args[0])) is not None
        ):
            # sin/cos(k·atan2(Y, X) + c), k an integer: 2π-periodic in the angle, so where
            # the box lies left of the origin the angle may be taken on the branch
            # atan2(−Y, −X) + π ∈ (0, 2π), continuous across the negative x-axis (atan2's
            # cut would otherwise make the enclosure [−π, π] at every depth)
            k, fyy, fxx, fc = per[0], build(per[1]), build(per[2]), build(per[3])
            pi = flint.arb.pi()
            name = "sin" if isinstance(e, sp.sin) else "cos"

            def periodic(v: list[flint.arb]) -> flint.arb:
                yb, xb = fyy(v), fxx(v)
                th = flint.arb.atan2(-yb, -xb) + pi if xb < 0 else flint.arb.atan2(yb, xb)
                return getattr(k * th + fc(v), name)()

            return periodic
        for cls, name in unary.items():
            if isinstance(e, cls):
                fa = build(e.args[0])

                def unary_fn(
                    v: list[flint.arb],
                    name: str = name,
                    fa: Callable[[list[flint.arb]], flint.arb] = fa,
                ) -> flint.arb:
                    return getattr(fa(v), name)()

                return unary_fn
        if isinstance(e, sp.Abs | sp.Max | sp.Min | sp.sign | sp.atan2):
            real_only(e)
        if isinstance(e, sp.Abs):
            fa = build(e.args[0])

            def absval(v: list[flint.arb]) -> flint.arb:
                return abs_ball(fa(v))  # |a| ∈ [0, max(−lo, hi)], lower end exactly 0

            return absval
        if isinstance(e, (sp.Max, sp.Min)):
            fs = [build(a) for a in e.args]
            big = isinstance(e, sp.Max)

            def extremum(v: list[flint.arb]) -> flint.arb:
                return minmax([f(v) for f in fs], big)

            return extremum
        if isinstance(e, sp.sign):
            fa = build(e.args[0])

            def sgn(v: list[flint.arb]) -> flint.arb:
                a = fa(v)
                if a > 0:
                    return flint.arb(1)
                if a < 0:
                    return flint.arb(-1)
                return flint.arb(0, 1)

            return sgn
        if isinstance(e, sp.atan2):
            fy, fx2 = build(e.args[0]), build(e.args[1])
            return lambda v: flint.arb.atan2(fy(v), fx2(v))
        raise ClaimError(f"cannot enclose {type(e).__name__} rigorously: {str(e)[:60]}")

    f = build(expr)

    def run(v: list[flint.arb]) -> flint.arb:
        old = flint.ctx.dps
        flint.ctx.dps = digits
        seen.clear()
        try:
            return f(v)
        except (ZeroDivisionError, ValueError):
            return lift(flint.arb("nan"))
        finally:
            seen.clear()
            flint.ctx.dps = old

    return run


def compile_acb(
    expr: sp.Expr, var: sp.Symbol, digits: int = DPS
) -> Callable[[flint.acb], flint.acb]:
    """``expr`` as an analytic function of one acb ball (the integrand form of
    ``flint.acb.integral``): :func:`compile_arb` over complex balls."""
    f = compile_arb(expr, [var], digits, complex_balls=True)
    return lambda z: f([z])
