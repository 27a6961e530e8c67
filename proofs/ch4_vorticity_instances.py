"""Prop. 4.3.1: the vorticity terms of the Eq. (4.8) laws that run keep d_ij constant.

:mod:`shapeverify.proofs.ch4_obstacle` proves the step of Prop. 4.3.1's proof about the model's
β_j of
Eq. (4.8): (q_i − q_j) ⟂ ∇_i × β_j once β0 is evaluated at the immobile robot.  The law
the simulators and the C run is each scenario's data form (:mod:`shapeverify.laws_as_data`),
which writes its pair term — the vorticity term of Eq. (4.8), −k ∇_i × β_j / d_ij^p2 times
the priority factor h — as an expression of its own.  The claims here state, scenario by
scenario, that this running term is perpendicular to q_i − q_j, i.e. that it moves robot
i along the circle about the immobile robot j and leaves d_ij unchanged (the statement the
proof of Prop. 4.3.1 needs), with h, the sums and the indicators left arbitrary (they are
free symbols of the term, so the identity holds for every value they take).  The same
construction on the law with β0 as printed (β0 at q_i) is REFUTED, as the model's step is.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity
from shapeverify.laws_as_data import data_form
from shapeverify.model.pair_terms import RI, RJ, XI, XJ, YI, YJ
from shapeverify.scenario import Scenario, load_scenario, resolve_scenario, scenario_from_dict
from shapeverify.user_law import IMMOBILE_J, THETA_I, THETA_J

#: the shipped scenarios of Eq. (4.8)
VORTICITY_SCENARIOS = ("fig4_10", "fig4_10_corrected", "fig4_11", "fig4_11_unicycle")

SEC = "Prop. 4.3.1 (collision avoidance), its proof; Eq. (4.8)"


def with_printed_beta(sc: Scenario) -> Scenario:
    """``sc`` with Eq. (4.8)'s β0 as printed (β0 = R0² − ‖q_i‖², at the moving robot)."""
    d = sc.model_dump(mode="json", exclude_none=True)
    d["controller"]["beta"] = "literal"
    d["meta"]["name"] = f"{sc.meta.name}_beta_printed"
    return scenario_from_dict(d)


def perpendicular_claim(name: str, sc: Scenario, erratum_of: str | None = None) -> Identity:
    """(q_i − q_j)ᵀ P = 0 for the pair term P of ``sc``'s data form (see the module text);
    a law with β0 as printed gets the id suffix ``/beta-printed`` and is the literal claim."""
    law = data_form(sc).user_law()
    r = sp.nsimplify(sc.robots.radius)
    R0 = sp.nsimplify(law.workspace.R0)
    syms = law.param_symbols
    # the law that runs: the scenario's parameters and radii, an immobile neighbour j (the
    # term is 0 for a mobile one); its priority factor, sums and θ's stay free
    at = {syms[n]: sp.nsimplify(v) for n, v in law.params}
    at.update({RI: r, RJ: r, IMMOBILE_J: sp.Integer(1)})
    P = law.pair().xreplace(at)
    dom = Domain(
        {
            **{v: (-float(R0), float(R0)) for v in (XI, YI, XJ, YJ)},
            **{t: (0.0, 6.28) for t in (THETA_I, THETA_J)},
        },
        constraints=(
            R0**2 - XI**2 - YI**2,
            R0**2 - XJ**2 - YJ**2,
            (XI - XJ) ** 2 + (YI - YJ) ** 2 - 4 * r**2,
        ),
        description="robots i, j inside W, not overlapping (d_ij > 0); j immobile",
    )
    printed = sc.controller.beta == "literal"
    where = "at the moving robot q_i (as printed)" if printed else "at the immobile robot q_j"
    cid = f"4.3.1/{name}/vorticity-term-keeps-d_ij"
    return Identity.perpendicular(
        f"{cid}/beta-printed" if printed else cid,
        sp.Matrix([XI - XJ, YI - YJ]),
        P,
        title=f"{name}'s running law: its vorticity term is ⟂ q_i − q_j (β0 {where})",
        provenance=SEC + f"; {name}'s data form",
        literal=printed,
        erratum_of=erratum_of,
        assumptions=(
            f"the pair term as {name}'s data form writes it (the law the simulators and "
            "the C run), with its parameters and radii; its sums and θ's arbitrary",
        ),
        domain=dom,
        note="Instantiates the step 4.3.1/vorticity-perpendicular for the law that runs.",
    )


def claims() -> list[Claim]:
    """For every shipped Eq. (4.8) scenario, its running vorticity term keeps d_ij; and
    fig4_10's law with β0 as printed, which does not."""
    printed = perpendicular_claim(
        "fig4_10", with_printed_beta(load_scenario(resolve_scenario("fig4_10")))
    )
    out: list[Claim] = [printed]
    for name in VORTICITY_SCENARIOS:
        sc = load_scenario(resolve_scenario(name))
        if sc.controller.beta == "literal":
            raise ValueError(f"{name}: a shipped Eq. (4.8) scenario with β0 as printed")
        out.append(perpendicular_claim(name, sc, printed.id if name == "fig4_10" else None))
    return out
