"""An independent second check of PROVED identities, sharing no code with sympy's
simplifier (issue #17).

sympy is used only to *read* the claim's expression tree; everything after is our own
code on python-flint's exact multivariate polynomials over ℚ (``fmpq_mpoly``):

1. Transcendental and algebraic atoms become independent generators, with the algebraic
   relations between them recorded as explicit rewriting rules:

   * ``sin(u)``, ``cos(u)`` of a base argument u: generators s_u, c_u with
     c_u² = 1 − s_u²; arguments that are sums or integer multiples are expanded by the
     addition formulas first (our own recursion), multiples of π/2 evaluated exactly;
     ``tan = sin/cos``; ``sinh``, ``cosh``, ``tanh`` through ``exp``;
   * ``exp(u)``: a generator e_u (sums and integer multiples of u become products and
     powers; no relation is needed);
   * ``sqrt(b)`` (``b**(k/2)``) of a polynomial b: a generator r_b with r_b² = b;
   * every other atom (``Abs``, ``log``, ``atan2``, unspecified functions, π, …): an
     opaque generator with no relation — sound, since an identity that holds for every
     value of an unrelated generator holds for the actual one.

2. The expression becomes a quotient N/D of polynomials in the generators, built by our
   own arithmetic on (numerator, denominator) pairs (no cancellation).

3. N is reduced modulo the relations.  A remainder 0 proves that N lies in the ideal
   they generate — the identity holds wherever the expression is defined (every
   generator satisfies its rule there).  When the leading monomials (r_b², c_u², a_u² in
   a lex order with those generators first) are pairwise coprime the rules form a
   Gröbner basis and the remainder is a normal form (so a nonzero remainder means "not a
   consequence of the recorded rules"); radicands with denominators (r² d = n) can break
   that, which costs completeness, never soundness.  D must not reduce to 0 (an
   expression that is 0/0 everywhere is never confirmed).

The answer is ``True`` (confirmed), ``False`` (the normal form of N is not 0: with the
relations recorded the identity is not a consequence of them — a disagreement with a
PROVED derivation if the generators are all related ones) or ``None`` (not applicable:
an atom the check cannot encode, a non-polynomial radicand, too large).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import flint
import sympy as sp

#: refuse to build polynomials with more terms than this (work bound, deterministic)
MAX_TERMS = 50_000


class NotApplicable(Exception):
    """The expression has a part this check does not encode."""


class ZeroDenominator(Exception):
    """A denominator is the zero polynomial: the expression is undefined everywhere."""


@dataclass
class _Gens:
    names: list[str] = field(default_factory=list)
    #: relation head generator -> ("pyth", s_name) | ("sqrt", radicand expr)
    relations: dict[str, tuple[str, object]] = field(default_factory=dict)
    by_key: dict[object, str] = field(default_factory=dict)

    def get(self, key: object, prefix: str) -> str:
        if key not in self.by_key:
            name = f"{prefix}{len(self.names)}"
            self.by_key[key] = name
            self.names.append(name)
        return self.by_key[key]


def _split_arg(u: sp.Expr) -> list[tuple[int, sp.Expr]]:
    """u as a sum of integer multiples of base terms: [(k, base), ...] plus numbers."""
    out: list[tuple[int, sp.Expr]] = []
    for term in sp.Add.make_args(u):
        coeff, rest = term.as_coeff_Mul()
        if rest == 1:
            out.append((0, coeff))  # a number: kept as a constant angle
        elif coeff.is_Integer:
            out.append((int(coeff), rest))
        else:
            out.append((1, term))
    return out


class _Builder:
    """Two passes: collect generators (``pass_ = 0``), then build polynomials."""

    def __init__(self) -> None:
        self.g = _Gens()
        self.ctx: object = None
        self.gen: dict[str, object] = {}
        self.rules: list[object] | None = None
        self.positive: set[str] = set()

    def exact_root(self, b: sp.Expr):  # type: ignore[no-untyped-def]
        """sqrt(b) as P/Q when b reduces (modulo the trigonometric rules) to c·m² / m'²
        with m, m' monomials in generators of positive symbols and c a rational square:
        then the principal root is √c·m/m' (positive), otherwise ``None``."""
        n, d = self.walk(b, True)
        pyth = [r for r, name in zip(self.rules or [], self.rule_heads, strict=True)
                if self.g.relations[name][0] == "pyth"]  # fmt: skip
        n, d = normal_form(n, pyth), normal_form(d, pyth)

        def monomial_root(p):  # type: ignore[no-untyped-def]
            terms = list(p.terms())
            if len(terms) != 1:
                return None
            exps, c = terms[0]
            if c <= 0 or any(e % 2 for e in exps):
                return None
            if any(e and self.order[i] not in self.positive for i, e in enumerate(exps)):
                return None
            num, den = int(c.p), int(c.q)
            rn, rd = flint.fmpz(num).isqrt(), flint.fmpz(den).isqrt()
            if rn * rn != num or rd * rd != den:
                return None
            return self.ctx.from_dict({tuple(e // 2 for e in exps): flint.fmpq(rn, rd)})

        pn, pd = monomial_root(n), monomial_root(d)
        if pn is None or pd is None:
            return None
        return (pn, pd)

    # -- polynomials as (N, D) pairs ----------------------------------------------------
    def const(self, q: sp.Rational) -> tuple[object, object]:
        c = flint.fmpq(int(q.p), int(q.q))
        return (self.ctx.from_dict({(0,) * len(self.g.names): c}), self.ctx.from_dict(
            {(0,) * len(self.g.names): 1}))  # fmt: skip

    def one(self) -> tuple[object, object]:
        return self.const(sp.Integer(1))

    def var(self, name: str) -> tuple[object, object]:
        return (self.gen[name], self.one()[1])

    @staticmethod
    def _check(p: object) -> object:
        if len(p) > MAX_TERMS:
            raise NotApplicable(f"more than {MAX_TERMS} terms")
        return p

    def add(self, a, b):  # type: ignore[no-untyped-def]
        if a[1] == b[1]:
            return (self._check(a[0] + b[0]), a[1])
        g = a[1].gcd(b[1])  # the least common denominator keeps the sizes down
        fa, fb = b[1] / g, a[1] / g
        if len(a[0]) * len(fa) > 4 * MAX_TERMS or len(b[0]) * len(fb) > 4 * MAX_TERMS:
            raise NotApplicable(f"a sum of more than {4 * MAX_TERMS} terms")
        return (self._check(a[0] * fa + b[0] * fb), self._check(a[1] * fa))

    def mul(self, a, b):  # type: ignore[no-untyped-def]
        if len(a[0]) * len(b[0]) > 4 * MAX_TERMS or len(a[1]) * len(b[1]) > 4 * MAX_TERMS:
            raise NotApplicable(f"a product of more than {4 * MAX_TERMS} terms")
        return (self._check(a[0] * b[0]), self._check(a[1] * b[1]))

    def inv(self, a):  # type: ignore[no-untyped-def]
        if a[0].is_zero():
            raise ZeroDenominator("a denominator is identically 0")
        return (a[1], a[0])

    def pw(self, a, n: int):  # type: ignore[no-untyped-def]
        if n < 0:
            return self.pw(self.inv(a), -n)
        return (self._check(a[0] ** n), self._check(a[1] ** n))

    # -- trigonometry ------------------------------------------------------------------
    def sincos(self, u: sp.Expr, build: bool):  # type: ignore[no-untyped-def]
        """(sin u, cos u) as (N, D) pairs by the addition formulas."""
        parts = _split_arg(u)
        s, c = (None, None)
        for k, base in parts:
            if k == 0:
                sv, cv = sp.sin(base), sp.cos(base)  # exact values of constant angles
                if not (sv.is_Rational and cv.is_Rational):
                    # e.g. sin(1), sin(pi/4): a base angle of its own
                    ps, pc = self.base_sincos(base, build)
                else:
                    ps, pc = (self.const(sv), self.const(cv)) if build else (None, None)
            else:
                bs, bc = self.base_sincos(base, build)
                ps, pc = self.multiple(bs, bc, abs(k), build)
                if k < 0 and build:
                    ps = self.mul(self.const(sp.Integer(-1)), ps)
            if not build:
                continue
            if s is None:
                s, c = ps, pc
            else:  # sin(a+b) = sa cb + ca sb; cos(a+b) = ca cb − sa sb
                s, c = (
                    self.add(self.mul(s, pc), self.mul(c, ps)),
                    self.add(self.mul(c, pc), self.mul(self.const(sp.Integer(-1)),
                                                        self.mul(s, ps))),
                )  # fmt: skip
        return s, c

    def base_sincos(self, base: sp.Expr, build: bool):  # type: ignore[no-untyped-def]
        if isinstance(base, sp.atan2 | sp.atan):
            # sin/cos of atan2(Y, X): Y/ρ, X/ρ with ρ = sqrt(X² + Y²) (where (X, Y) ≠ 0);
            # of atan(z): z/ρ, 1/ρ with ρ = sqrt(1 + z²)
            Y, X = base.args if isinstance(base, sp.atan2) else (base.args[0], sp.Integer(1))
            rho = self.walk(sp.Pow(X**2 + Y**2, sp.Rational(1, 2), evaluate=False), build)
            if not build:
                self.walk(X, False)
                self.walk(Y, False)
                return None, None
            ir = self.inv(rho)
            return self.mul(self.walk(Y, True), ir), self.mul(self.walk(X, True), ir)
        sname = self.g.get(("sin", base), "s")
        cname = self.g.get(("cos", base), "c")
        self.g.relations[cname] = ("pyth", sname)
        if not build:
            return None, None
        return self.var(sname), self.var(cname)

    def multiple(self, s, c, k: int, build: bool):  # type: ignore[no-untyped-def]
        if not build:
            return None, None
        rs, rc = s, c
        for _ in range(k - 1):
            rs, rc = (
                self.add(self.mul(rs, c), self.mul(rc, s)),
                self.add(self.mul(rc, c), self.mul(self.const(sp.Integer(-1)), self.mul(rs, s))),
            )
        return rs, rc

    # -- the walk ----------------------------------------------------------------------
    def walk(self, e: sp.Expr, build: bool):  # type: ignore[no-untyped-def]
        if e.is_Rational:
            return self.const(e) if build else None
        if isinstance(e, sp.Symbol):
            name = self.g.get(("sym", e), "v")
            if e.is_positive:
                self.positive.add(name)
            return self.var(name) if build else None
        if isinstance(e, sp.Add | sp.Mul):
            op = self.add if isinstance(e, sp.Add) else self.mul
            acc = None
            for a in e.args:
                t = self.walk(a, build)
                if build:
                    acc = t if acc is None else op(acc, t)
            return acc
        if isinstance(e, sp.Pow):
            b, x = e.args
            if x.is_Integer:
                t = self.walk(b, build)
                return self.pw(t, int(x)) if build else None
            if x.is_Rational and x.q == 2:
                if build and self.rules is not None:
                    root = self.exact_root(b)
                    if root is not None:  # sqrt(P²/Q²) = P/Q, P/Q > 0 by assumptions
                        return self.pw(root, int(x.p))
                self.walk(b, False) if not build else None
                name = self.g.get(("sqrt", b), "r")
                self.g.relations[name] = ("sqrt", b)
                if not build:
                    return None
                return self.pw(self.var(name), int(x.p))
            k, rest = x.as_coeff_Add()
            if k.is_Integer and k != 0 and rest != 0:
                # b**(k + rest) = b**k · b**rest (principal branch: one log b for both)
                t = self.walk(b, build)
                o = self.walk(sp.Pow(b, rest, evaluate=False), build)
                return self.mul(self.pw(t, int(k)), o) if build else None
            if x.could_extract_minus_sign():
                o = self.opaque(sp.Pow(b, -x, evaluate=False), build)
                return self.inv(o) if build else None
            return self.opaque(e, build)
        if isinstance(e, sp.sin | sp.cos | sp.tan):
            s, c = self.sincos(e.args[0], build)
            if not build:
                return None
            if isinstance(e, sp.sin):
                return s
            if isinstance(e, sp.cos):
                return c
            return self.mul(s, self.inv(c))
        if isinstance(e, sp.sinh | sp.cosh | sp.tanh):
            return self.walk(e.rewrite(sp.exp), build)
        if isinstance(e, sp.exp):
            acc = self.one() if build else None
            for k, base in _split_arg(e.args[0]):
                if k == 0:
                    t = self.opaque(sp.exp(base), build)  # e**q: an opaque constant
                else:
                    name = self.g.get(("exp", base), "e")
                    t = self.pw(self.var(name), k) if build else None
                if build:
                    acc = self.mul(acc, t)
            return acc
        if e.is_Number or e.is_NumberSymbol:
            return self.opaque(e, build)
        if isinstance(e, sp.Abs) and e.args[0].is_real:
            # |u| of a real u: a generator a with a² = u²
            if not build:
                self.walk(e.args[0], False)
            name = self.g.get(("abs", e.args[0]), "a")
            self.g.relations[name] = ("abs", e.args[0])
            return self.var(name) if build else None
        if isinstance(e, sp.sign) and e.args[0].is_real:
            # sign(u)·|u| = u for every real u
            self.walk(sp.Abs(e.args[0]), build)
            name = self.g.get(("sign", e.args[0]), "g")
            self.g.relations[name] = ("sign", e.args[0])
            return self.var(name) if build else None
        if isinstance(e, sp.Abs | sp.log | sp.atan | sp.atan2 | sp.asin | sp.acos | sp.sign):
            return self.opaque(e, build)
        if isinstance(e, sp.core.function.AppliedUndef | sp.Derivative | sp.Subs):
            # an unspecified function, its derivatives and their substitutions: values
            # the identity must hold for whatever they are (no relation is assumed)
            return self.opaque(e, build)
        raise NotApplicable(f"{type(e).__name__} is not encoded")

    def opaque(self, e: sp.Expr, build: bool):  # type: ignore[no-untyped-def]
        name = self.g.get(("opaque", e), "o")
        return self.var(name) if build else None

    def finish_gens(self) -> None:
        """The context: relation heads first in a lex order (so their squares lead)."""
        heads = [n for n in self.g.names if n in self.g.relations]
        rank = {"sign": 0, "sqrt": 1, "abs": 2, "pyth": 3}

        def depth(n: str, seen: tuple[str, ...] = ()) -> int:
            """How many radicals a radicand nests: outer radicals come first in the order
            (so their rule leads with their own square)."""
            kind, data = self.g.relations[n]
            if kind in ("pyth", "sign") or n in seen:
                return 0
            inner = [h for key, h in self.g.by_key.items()
                     if h in self.g.relations and h != n and isinstance(key, tuple)
                     and len(key) == 2 and isinstance(key[1], sp.Basic)
                     and key[1] != data and data.has(key[1])]  # fmt: skip
            return 1 + max((depth(h, (*seen, n)) for h in inner), default=0)

        heads.sort(key=lambda n: (rank[self.g.relations[n][0]], -depth(n), n))
        order = heads + [n for n in self.g.names if n not in self.g.relations]
        self.ctx = flint.fmpq_mpoly_ctx.get(tuple(order), "lex")
        gens = self.ctx.gens()
        self.gen = dict(zip(order, gens, strict=True))
        self.order = order

    def relation_polys(self) -> list[object]:
        """The rules as polynomials (head² − value), sqrt rules first."""
        out = []
        self.rule_heads = [n for n in self.order if n in self.g.relations]
        # the trigonometric rules first (radicands may be reduced by them)
        self.rules = [
            self.gen[n] ** 2 + self.gen[self.g.relations[n][1]] ** 2 - 1
            if self.g.relations[n][0] == "pyth"
            else self.gen[n] * 0
            for n in self.rule_heads
        ]
        for name in self.order:
            if name not in self.g.relations:
                continue
            kind, data = self.g.relations[name]
            h = self.gen[name]
            if kind == "pyth":
                out.append(h**2 + self.gen[data] ** 2 - 1)  # c² + s² − 1
            elif kind == "abs":
                n, d = self.walk(data, True)
                out.append(h**2 * d**2 - n**2)  # a² = u²
            elif kind == "sign":
                n, d = self.walk(data, True)
                a = self.gen[self.g.by_key[("abs", data)]]
                out.append(h * a * d - n)  # sign(u)·|u| = u
            else:
                n, d = self.walk(data, True)
                # r² = n/d: r² d − n lies in the ideal; with a non-constant d the rules
                # need not be a Gröbner basis any more, but a remainder 0 still proves
                # membership (soundness needs no uniqueness)
                out.append(h**2 * d - n)
        return out


def normal_form(p: object, rules: list[object]) -> object:
    """p reduced modulo the rules until nothing changes (a Gröbner basis: unique)."""
    for _ in range(64):
        before = p
        for r in rules:
            p = p % r
        if p == before:
            return p
    raise NotApplicable("reduction did not settle")


def independent_zero(expr: sp.Expr) -> tuple[bool | None, str]:
    """Confirm ``expr ≡ 0`` (where defined) without sympy's simplifier; see the module."""
    try:
        e = sp.S(expr).doit()
        b = _Builder()
        b.walk(e, False)
        for kind, data in list(b.g.relations.values()):
            if kind in ("sqrt", "abs", "sign"):
                b.walk(data, False)  # generators of radicands
        b.finish_gens()
        rules = b.relation_polys()
        b.rules = rules
        n, d = b.walk(e, True)
        nn = normal_form(n, rules)
        nd = normal_form(d, rules)
    except ZeroDenominator:
        return False, "a denominator is identically 0: the expression is 0/0 everywhere"
    except (NotApplicable, RecursionError, ZeroDivisionError) as exc:
        return None, f"independent check not applicable: {exc}"
    if nd.is_zero():
        return False, "the denominator reduces to 0: the expression is 0/0 everywhere"
    if nn.is_zero():
        return True, (
            f"numerator ≡ 0 modulo {len(rules)} recorded relation(s) over "
            f"{len(b.order)} generator(s) (python-flint fmpq_mpoly, no sympy simplification)"
        )
    opaque = sum(1 for n in b.order if n.startswith("o"))
    return False, (
        f"numerator's normal form is not 0 ({len(nn)} terms) modulo {len(rules)} relation(s)"
        + (f"; {opaque} opaque atom(s) whose relations are not recorded" if opaque else "")
    )
