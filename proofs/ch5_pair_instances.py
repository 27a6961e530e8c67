"""Sec. 5.3: the pair terms of the laws that run are instances of the claims' g_ij.

The claims of :mod:`shapeverify.proofs.ch5_analysis` (Prop. 5.3.2, Lemma 5.3.1, the equilibria) hold
for arbitrary pair potentials g_ij; the laws the simulators and the C run write their pair
terms as expressions of their own (each scenario's data form,
:mod:`shapeverify.laws_as_data`).  The identities here tie the two, scenario by scenario.
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Identity
from shapeverify.laws_as_data import data_form
from shapeverify.scenario import load_scenario, resolve_scenario
from shapeverify.user_law import UserLaw

#: the shipped scenarios of Eq. (5.3) whose laws have pair terms, and the potentials they use
PAIR_SCENARIOS = ("fig5_3_ii", "fig5_3_iii", "fig5_3_iv", "fig5_4a", "fig5_4b")


def pair_term_claims() -> list[Claim]:
    """The pair terms of the laws that run are the −∇_i g_ij the claims above quantify over.

    The claims of Prop. 5.3.2 and Lemma 5.3.1 hold for *arbitrary* potentials g_ij; the law
    the simulators and the C run (each scenario's data form, :mod:`shapeverify.laws_as_data`)
    writes its pair term P(q_i, q_j) (neighbours in range, Eq. (5.4)) and graph-pair term
    G(q_i, q_j) (desired-graph neighbours, Eq. (5.5)) as expressions of its own.  Each claim
    here states P = −∇_i g(‖q_i − q_j‖) (and G likewise) with g the model's potential
    (:func:`shapeverify.model.pair_terms.potential`, the scenario's k1, k2 and a symbolic
    Δ), component by component, so the ledger's Ė and equilibrium claims are about the
    running law by instantiating g_ij.  Valid where ρ > 0 (and Δ − ρ ≠ 0 for (5.5)),
    where both sides are defined; the engine checks the identity exactly.
    """
    out: list[Claim] = []
    for name in PAIR_SCENARIOS:
        sc = load_scenario(resolve_scenario(name))
        ctl = sc.controller
        law = data_form(sc).user_law()
        if ctl.interaction in ("5.4", "sum"):
            out += pair_identities(name, law, "pair", "5.4", int(ctl.k1))
        if ctl.interaction in ("5.5", "sum"):
            out += pair_identities(name, law, "graph_pair", "5.5", int(ctl.k2))
    return out


def pair_identities(name: str, law: UserLaw, term: str, eq: str, k: int) -> list[Claim]:
    """P = −∇_i g(‖q_i − q_j‖), x and y, for ``law``'s ``term`` (``"pair"`` or
    ``"graph_pair"``) and g = Eq. ``eq`` with exponent ``k`` (:func:`pair_term_claims`)."""
    from shapeverify.model.pair_terms import DELTA, XI, YI, center_distance, potential

    P = law.pair() if term == "pair" else law.graph_pair()
    psyms = law.param_symbols
    at = {psyms["Delta"]: DELTA} if "Delta" in psyms else {}
    g = potential(eq, k, center_distance())
    out: list[Claim] = []
    for comp, qk in enumerate((XI, YI)):
        axis = "xy"[comp]
        out.append(
            Identity.equal(
                f"5.3/{name}/{term}-is-minus-grad-g/{axis}",
                P[comp].xreplace(at),
                -sp.diff(g, qk),
                title=f"{name}'s running law: its {term} term's {axis} component is "
                f"−∂g/∂{axis}_i with g = Eq. ({eq}), k = {k}",
                provenance=f"Eq. (5.3) with g_ij of Eq. ({eq}); {name}'s data form",
                literal=False,
                assumptions=(
                    f"the {term} term as {name}'s data form writes it (the law the "
                    "simulators and the C run)",
                ),
                domain=Domain(description="q_i ≠ q_j (ρ > 0)" + (", ρ ≠ Δ" if eq == "5.5" else "")),
                note="Instantiates the arbitrary g_ij of the claims above.",
            )
        )
    return out
