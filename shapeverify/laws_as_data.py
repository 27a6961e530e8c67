"""The seed's built-in laws written as data: a scenario's Eq. (4.3), (4.8), (5.3) or
Fig. 4.13 law, with every option it is run with, as the equivalent user law
(``law = "user"``, :mod:`shapeverify.user_law`) — the form a user starts from to change a
seed law, and the check that the built-in laws are compositions of the same documented
terms (``tests/test_laws_as_data.py`` runs every shipped scenario both ways).

The translation, option by option:

- Eq. (4.3): u_i = k(−∇φ σ(N_i) ∓ ∇×ψ σ(T_i)), N_i = Σ −below_j/d_ij^p1 (Eq. (4.4)),
  T_i = Σ −ahead/d_ij^p1 (Eq. (4.5)); ``sigma`` picks ``sigma_minus`` (corrected) or
  ``sigma_minus_printed``, ``theta_order`` ``ahead_ccw_j`` (circular) or ``ahead_j`` (as
  printed), ``clockwise`` the sign of the curl term; k is ``[simulation] gain``.
- Eq. (4.8): plus, per immobile neighbour, −k ∇×β_j/d_ij^p2 · h with h of Eq. (4.8):
  ``beta`` picks ``curl_beta`` (β0 at q_j) or ``curl_beta_printed``; ``nbar`` sums N̄_i
  over the other neighbours with d_ik (``A_without_j``) or, as printed, d_ij for every k
  (the count of the others above, times −1/d_ij^p1); ``vorticity = "active"`` scales all
  of h by σ of N_i over the mobile neighbours.
- Fig. 4.13: controller I is Eq. (4.3); ``[controller.user.switched]`` is Eq. (4.3) with
  φ̂, ψ̂ about the latched robot (below_hat_j), reach = the influence range.
- Eq. (5.3): −∇f − c v with f = γ², plus k1 (q_i − q_j)/ρ^(k1+2) per sensed neighbour
  (−∇_i of Eq. (5.4)) and −k2 (q_i − q_j)/(ρ (Δ − ρ)^(k2+1)) per desired-graph
  neighbour (−∇_i of Eq. (5.5)), as ``interaction`` says.

The built-in first-order laws sense within R + 2r centre to centre (R the influence
range, 4r if not given), a user law within its influence range: the data form's is
R + 2r.  Exponents
that are integers in the seed (p1, k1, k2) are written as numbers, so the C has products
rather than pow().
"""

from __future__ import annotations

from typing import Any

import tomli_w

from .scenario import Scenario, scenario_from_dict


def _num(v: Any) -> str:
    """A number as an expression literal (ints stay ints)."""
    f = float(v)
    return str(int(f)) if f.is_integer() else repr(f)


def _first_order(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """The [controller.user] table of Eq. (4.3)/(4.8)/Fig. 4.13 and the [robots] changes."""
    c = sc.controller
    sig = "sigma_minus" if c.sigma == "corrected" else "sigma_minus_printed"
    ahead = "ahead_ccw_j" if c.theta_order == "circular" else "ahead_j"
    p1 = _num(c.p1)
    curl = "+" if c.clockwise else "-"
    field = [f"k*(-phi_{a}*{sig}(N, t1, t2) {curl} curl_{a}*{sig}(T, t1, t2))" for a in ("x", "y")]
    sums = {"N": f"-below_j/d_ij**{p1}", "T": f"-{ahead}/d_ij**{p1}"}
    params: dict[str, Any] = {
        "k": float(sc.simulation.get("gain", 1.0)),
        "t1": float(c.t1),
        "t2": float(c.t2),
    }
    user: dict[str, Any] = {"order": 1, "field": field, "sums": sums, "params": params}
    if c.law == "4.8":
        cb = "curl_beta" if c.beta == "corrected" else "curl_beta_printed"
        if c.nbar == "corrected":
            sums["A"] = f"-above_j/d_ij**{p1}"  # N̄_i = Σ_{k ≠ j} −[φ_k > φ_i]/d_ik^p1
            nbar = "A_without_j"
        else:  # as printed: d_ij for every k
            sums["C"] = "above_j"
            nbar = f"-C_without_j/d_ij**{p1}"
        s_phi = f"{sig}(phi - phi_j, t1, t2)"
        s_plus = "sigma_plus(theta - theta_j, t1, t2)*sigma_plus(phi - phi_j, t1, t2)"
        if c.vorticity == "active":  # h scaled as a whole by f of N_i over the mobile ones
            sums["M"] = f"-(1 - immobile_j)*below_j/d_ij**{p1}"
            h = f"{sig}(M, t1, t2)*({sig}({nbar}, t1, t2)*{s_phi} - {s_plus})"
        else:
            h = f"{sig}({nbar}, t1, t2)*{s_phi} - {sig}(N, t1, t2)*{s_plus}"
        user["pair"] = [f"-k*immobile_j*{cb}_{a}/d_ij**p2*({h})" for a in ("x", "y")]
        params["p2"] = float(c.p2)
    r = float(sc.robots.radius)
    R = sc.robots.influence_range if sc.robots.influence_range is not None else 4 * r
    if c.law == "hybrid":
        user["switched"] = {
            "reach": float(R),
            "field": [
                f"-k*(phi_hat_{a}*{sig}(N, t1, t2) + curl_hat_{a}*{sig}(T, t1, t2))"
                for a in ("x", "y")
            ],
            "sums": {"N": f"-below_hat_j/d_ij**{p1}", "T": f"-{ahead}/d_ij**{p1}"},
        }
    return user, {"influence_range": float(R) + 2 * r}


def _second_order(sc: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """The [controller.user] table of Eq. (5.3) and the [robots] changes."""
    c = sc.controller
    user: dict[str, Any] = {
        "order": 2,
        "field": ["-2*gamma*gamma_x - c*vx", "-2*gamma*gamma_y - c*vy"],
        "params": {"c": float(c.c)},
    }
    if c.interaction in ("5.4", "sum"):
        k1 = int(c.k1)
        user["pair"] = [f"{k1}*({a} - {a}_j)/rho**{k1 + 2}" for a in ("x", "y")]
    if c.interaction in ("5.5", "sum"):
        k2 = int(c.k2)
        user["graph_pair"] = [
            f"-{k2}*({a} - {a}_j)/(rho*(Delta - rho)**{k2 + 1})" for a in ("x", "y")
        ]
        user["params"]["Delta"] = float(c.Delta)
    R = sc.robots.sensing_range if sc.robots.sensing_range is not None else 2 * float(c.delta)
    return user, {"sensing_range": float(R)}


def as_data(sc: Scenario) -> Scenario:
    """The scenario with its built-in law as the equivalent user law (see the module
    docstring); everything else — boundary, robots, start, failures, schedule, checks —
    is kept."""
    law = sc.controller.law
    if law == "user":
        return sc
    user, robots = _first_order(sc) if law in ("4.3", "4.8", "hybrid") else _second_order(sc)
    d = sc.model_dump(mode="json", exclude_none=True)
    keep = {"graph", "a", "b", "c_hat", "d", "kappa", "phi_hat_form", "psi_hat_orientation"}
    d["controller"] = {
        "law": "user",
        **{k: v for k, v in d["controller"].items() if k in keep},
        "user": user,
    }
    d["robots"].update(robots)
    d["meta"]["name"] = f"{sc.meta.name}_as_data"
    d["meta"]["description"] = f"{sc.meta.description} — its law written as data"
    if "gain" in d.get("simulation", {}):
        d["simulation"] = {k: v for k, v in d["simulation"].items() if k != "gain"}
    return scenario_from_dict(d)


def data_form(sc: Scenario) -> Scenario:
    """The law the simulators, the C code and the claims run: a user law as given, a
    built-in law as :func:`as_data` writes it, under the scenario's own ``[meta]`` (its
    name names the generated C symbols, files and reports, as the scenario's file does).

    Parameters
    ----------
    sc : Scenario
        A validated scenario.

    Returns
    -------
    Scenario
        ``sc`` itself for ``law = "user"``, else its data form with ``sc.meta``.
    """
    if sc.controller.law == "user":
        return sc
    # translated under a fixed name (the "_as_data" suffix could push a long, valid name
    # past the name rule), then given the scenario's own meta back
    plain = sc.model_copy(update={"meta": sc.meta.model_copy(update={"name": "scenario"})})
    return as_data(plain).model_copy(update={"meta": sc.meta})


def as_data_toml(sc: Scenario) -> str:
    """:func:`as_data` as a scenario file (TOML; the controller's fields at their defaults
    left out), headed by a comment that says where it came from."""
    data = as_data(sc)
    d = data.model_dump(mode="json", exclude_none=True)
    # the controller table without the built-in laws' options a user law does not read
    d["controller"] = data.controller.model_dump(
        mode="json", exclude_none=True, exclude_defaults=True
    )
    body = tomli_w.dumps(d)
    head = (
        f"# {sc.meta.name}'s built-in law (law = {sc.controller.law!r}) written as data by\n"
        "# `shapeverify scenario as-data`: the same robots, start and checks, and a user law\n"
        "# that reproduces the built-in one (shapeverify.laws_as_data says how each option\n"
        "# translates).  Edit [controller.user] to change the law.\n"
    )
    r0, r1 = sc.robots.influence_range, data.robots.influence_range
    if r0 is not None and r1 is not None and float(r0) != float(r1):
        head += (
            f"# [robots] influence_range is {float(r1):g} here against {float(r0):g} in "
            f"{sc.meta.name}: the built-in law\n# senses a neighbour within R = {float(r0):g} "
            "of its surface (d_ij ≤ R), a user law by the\n# distance of centres, so the "
            f"range grows by two radii ({float(r1) - float(r0):g}); the same neighbours "
            "are sensed.\n"
        )
    return head + body


def abstract_priorities(
    sc: Scenario, functions: dict[str, Any]
) -> tuple[list[Any], dict[str, Any]]:
    """The field term of ``sc``'s data form with the gain times each priority function of a
    neighbour sum replaced by an arbitrary function of that sum: k σ(S, t1, t2) ↦ F_S(S)
    for S in ``functions`` (σ = ``sigma_minus`` or ``sigma_minus_printed``, as the law
    reads it) — the recorded substitution by which the ledger states Prop. 4.3.4 for any
    priority functions f, g of Eq. (4.3) about the law the simulators and the C run.

    Parameters
    ----------
    sc : Scenario
        A scenario whose data form's field term is k times a combination of σ(S, t1, t2)
        (Eq. (4.3), Fig. 4.13 before the switch).
    functions : dict of str to sympy function class
        Sum name → the arbitrary function it gets, e.g. ``{"N": f, "T": g}``.

    Returns
    -------
    (list of sympy.Expr, dict of str to sympy.Symbol)
        The two components of the field term over the law's placeholder names (φ_x,
        curl_x, …, the sums) and those placeholders (:meth:`UserLaw.parsed`).

    Raises
    ------
    ValueError
        If the field term is not of that form (a σ of a listed sum is missing, or the
        gain k does not cancel).
    """
    import sympy as sp

    from .model.navigation import sigma_minus

    law = data_form(sc).user_law()
    field, _, _, _, ph = law.parsed()
    missing = [n for n in ("k", "t1", "t2", *functions) if n not in ph]
    if missing:
        raise ValueError(
            f"{sc.meta.name}: its data form has no {', '.join(missing)}: the field term is "
            "not k times a combination of σ(S, t1, t2) of neighbour sums S (Eq. (4.3))"
        )
    k, t1, t2 = ph["k"], ph["t1"], ph["t2"]
    sub: dict[Any, Any] = {}
    for name, fn in functions.items():
        for corrected in (True, False):
            sig = sigma_minus(ph[name], t1, t2, corrected=corrected)
            if any(e.has(sig) for e in field):
                sub[sig] = fn(ph[name]) / k
        if not any(fn(ph[name]) / k == v for v in sub.values()):
            raise ValueError(f"{sc.meta.name}: its field term has no σ({name}, t1, t2)")
    out = [sp.expand(e.xreplace(sub)) for e in field]
    if any(e.has(k) for e in out):
        raise ValueError(f"{sc.meta.name}: the gain k does not factor out of its field term")
    return out, ph
