"""Prop. 4.3.4 of the seed: V = Σ φ(q_i) (Eq. (4.9)) and V̇ (Eq. (4.10)) along Eq. (4.3).

V̇ = Σ_i ∇_i φ_iᵀ u_i with u_i = −∇_i φ_i f(N_i) − ∇_i × ψ_i g(T_i).  The claim
(4.10), V̇ = −Σ_i ‖∇_i φ_i‖² f(N_i), is checked for N = 2 and 3 robots with
arbitrary f and g (unspecified functions with values in (0, 1)) and an arbitrary
boundary function S(x, y); and for the seed's star with N = 3.  u_i is not retyped: it is
the field term of the law that runs (fig4_8's data form, :func:`law_rates`) with the
recorded substitution k σ₋(N) ↦ f(N), k σ₋(T) ↦ g(T).
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, FunctionSpec, Sign, along_flow
from shapeverify.laws_as_data import abstract_priorities
from shapeverify.scenario import load_scenario, resolve_scenario

from .common import (
    SPEC_S,
    at_robot,
    curl_i,
    generic_phi_psi,
    grad_i,
    robot,
    seed_model,
    workspace_domain,
)

SEC = "Prop. 4.3.4, Eqs. (4.9)–(4.10)"

f = sp.Function("f")
g = sp.Function("g")
SPEC_F = FunctionSpec(f, 1, "unit")
SPEC_G = FunctionSpec(g, 1, "unit")


#: the field term of the law the simulators and the generated C run for Eq. (4.3) (the data
#: form of fig4_8, :mod:`shapeverify.laws_as_data`), with the recorded substitution
#: k σ₋(N, t1, t2) ↦ f(N), k σ₋(T, t1, t2) ↦ g(T): the claims below hold for any f and g,
#: so for the gain and priority functions that run
FIELD, NAMES = abstract_priorities(load_scenario(resolve_scenario("fig4_8")), {"N": f, "T": g})
RATES_FROM = (
    "rates: the field term of fig4_8's data form (the law the simulators and the C run) "
    "with k σ₋(N_i) ↦ f(N_i), k σ₋(T_i) ↦ g(T_i)"
)


def law_rates(gphi: sp.Matrix, cpsi: sp.Matrix, Ni: sp.Symbol, Ti: sp.Symbol) -> sp.Matrix:
    """u_i of Eq. (4.3) as the data form's field term (:data:`FIELD`) at ∇φ_i, ∇×ψ_i and the
    robot's sums N_i, T_i."""
    at = {NAMES["phi_x"]: gphi[0], NAMES["phi_y"]: gphi[1], NAMES["curl_x"]: cpsi[0],
          NAMES["curl_y"]: cpsi[1], NAMES["N"]: Ni, NAMES["T"]: Ti}  # fmt: skip
    u = sp.Matrix([e.xreplace(at) for e in FIELD])
    left = {s for s in u.free_symbols if s in set(NAMES.values())}
    if left:
        raise ValueError(f"Eq. (4.3)'s data form reads names the claim does not give: {left}")
    return u


def _team(n: int, concrete: bool) -> tuple[sp.Expr, list[sp.Symbol], list[sp.Expr], sp.Expr]:
    V = sp.Integer(0)
    states: list[sp.Symbol] = []
    rates: list[sp.Expr] = []
    claimed = sp.Integer(0)
    m = seed_model() if concrete else None
    for i in range(1, n + 1):
        Ni, Ti = sp.symbols(f"N_{i} T_{i}", real=True)
        if m is not None:
            phi, psi = at_robot(m.phi, i), at_robot(m.psi, i)
        else:
            phi, psi = generic_phi_psi(i)
        gphi, cpsi = grad_i(phi, i), curl_i(psi, i)
        u = law_rates(gphi, cpsi, Ni, Ti)
        V += phi
        states += list(robot(i))
        rates += list(u)
        claimed += -(gphi.T * gphi)[0, 0] * f(Ni)
    return V, states, rates, claimed


def claims() -> list[Claim]:
    out: list[Claim] = []
    for n in (2, 3):
        V, states, rates, claimed = _team(n, concrete=False)
        out.append(
            along_flow(
                f"4.3.4/Vdot/N={n}",
                V,
                states,
                rates,
                claimed,
                "==",
                title=f"V̇ = −Σ‖∇_i φ_i‖² f(N_i) along Eq. (4.3), N = {n}, any boundary",
                provenance=SEC,
                functions=(SPEC_S, SPEC_F, SPEC_G),
                domain=workspace_domain(n, 40),
                assumptions=(
                    "f, g arbitrary with values in (0, 1)",
                    "boundary s(x, y) arbitrary (smooth)",
                    RATES_FROM,
                ),
            )
        )
    V, states, rates, claimed = _team(3, concrete=True)
    dom = workspace_domain(3, 45)
    dom = Domain(
        {k: v for k, v in dom.intervals.items() if k.name != "R_0"},
        constraints=tuple(2500 - robot(i)[0] ** 2 - robot(i)[1] ** 2 for i in (1, 2, 3)),
        description="3 robots in the interior of W (R0 = 50)",
    )
    out.append(
        along_flow(
            "4.3.4/Vdot/star/N=3",
            V,
            states,
            rates,
            claimed,
            "==",
            title="V̇ = −Σ‖∇_i φ_i‖² f(N_i) along Eq. (4.3) for the seed's star, N = 3",
            provenance=SEC,
            functions=(SPEC_F, SPEC_G),
            domain=dom,
            assumptions=(RATES_FROM,),
        )
    )
    # V̇ ≤ 0 from (4.10): the gradient components are real numbers a_i, b_i
    terms = sp.Integer(0)
    for i in (1, 2, 3):
        a, b = sp.symbols(f"a_{i} b_{i}", real=True)
        Ni = sp.Symbol(f"N_{i}", real=True)
        terms += -(a**2 + b**2) * f(Ni)
    out.append(
        Sign(
            id="4.3.4/Vdot-nonpositive",
            title="Eq. (4.10) gives V̇ ≤ 0 since f(·) ∈ [0, 1]",
            provenance=SEC,
            expr=terms,
            rel="<=0",
            functions=(SPEC_F,),
            domain=Domain(description="a_i, b_i = components of ∇_i φ_i (real), f ∈ (0, 1)"),
            assumptions=("uses the identity (4.10) proved above",),
        )
    )
    return out
