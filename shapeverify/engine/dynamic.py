"""Finite-time statements about closed-loop trajectories, decided by *validated
simulation* (issue #20).

A :class:`Trajectory` claim says that along the closed loop of a scenario some finite-time
property holds (today: no contact, d_ij > 0 for every pair, Prop. 4.3.1).  A trajectory
counterexample counts as REFUTED only when

1. the team is re-integrated by a method independent of the simulator that found it —
   scipy's adaptive DOP853 (8th order, error-controlled) instead of the fixed-step RK4
   with step halving, every pair's distance computed directly and the neighbour sets
   recomputed at every evaluation instead of held per step — at two tight tolerances;
2. the violation at the tighter one exceeds the integration-error estimate (the largest
   difference of the gap between the two tolerances over the horizon) by
   :data:`FACTOR`, and exceeds :data:`MIN_VIOLATION` in absolute terms.

The vector field is the model's (the CasADi law translated from the sympy model); what is
independent is the integration.  The scenario (an explicit instance) is the replay file:
:func:`revalidate` re-integrates it from the recorded text.  No finite run can *prove* a
trajectory property, so such a claim is never PROVED; without a validated violation it is
UNKNOWN with the margin found.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
import sympy as sp

from .budget import run_with_budget
from .claims import Claim
from .registry import Chain, Kind, Run, guard_note, register, safe
from .verdict import Attempt, Counterexample, Result, Verdict

#: tolerances of the two independent re-integrations (relative; absolute = rel · 1e-2).
#: After a contact the laws are steep: at rtol 1e-8 the gap of the Fig. 4.10 instance
#: is off by 2e-4, at 1e-10 and 1e-12 the two runs agree to 1e-7, so a rounding-level
#: change of the law (its data form, another libm) cannot move the verdict
TOLERANCES = (1e-10, 1e-12)
#: the violation must exceed the integration-error estimate by this factor
FACTOR = 1000.0
#: and be at least this deep (length units)
MIN_VIOLATION = 1e-6
#: samples of the dense output over the horizon
SAMPLES = 4001


@dataclass
class Trajectory(Claim):
    """``property`` holds on [0, t_final] along the closed loop of ``scenario`` (a
    scenario dict with explicit positions, validated by :mod:`shapeverify.scenario`)."""

    scenario: dict[str, Any] = field(default_factory=dict)
    property: str = "no_contact"
    t_final: float = 0.0
    kind: ClassVar[str] = "trajectory"

    def exprs(self) -> list[sp.Expr]:
        return []

    def latex(self) -> str:
        return r"d_{ij}(t) > 0 \ \forall t \in [0, " + f"{self.t_final:g}" + r"],\ \forall i \ne j"

    def digest(self) -> str:
        """The replay file's fingerprint (scenario, property, horizon)."""
        blob = json.dumps([self.scenario, self.property, self.t_final], sort_keys=True)
        return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _all_pairs_gap(P: np.ndarray, r: np.ndarray) -> tuple[float, tuple[int, int]]:
    d = np.linalg.norm(P[:, None, :] - P[None, :, :], axis=2) - (r[:, None] + r[None, :])
    np.fill_diagonal(d, np.inf)
    i, j = np.unravel_index(int(np.argmin(d)), d.shape)
    return float(d[i, j]), (int(min(i, j)), int(max(i, j)))


def integrate(claim: Trajectory, rtol: float) -> tuple[np.ndarray, np.ndarray, list]:
    """The team's gap min_{i≠j} d_ij(t) on :data:`SAMPLES` times of [0, t_final], by DOP853
    at ``rtol``; returns (times, gaps, pairs)."""
    from scipy.integrate import solve_ivp

    from ..scenario import scenario_from_dict
    from ..sim.teams import team_for

    sc = scenario_from_dict(claim.scenario, f"<claim {claim.id}>")
    if sc.controller.law not in ("4.3", "4.8"):
        raise ValueError("validated simulation covers the first-order laws 4.3 and 4.8")
    # the law as the simulator runs it: its data form (shapeverify.laws_as_data)
    team = team_for(sc, sc.build_boundary(), 8)
    P0 = sc.initial_positions().astype(float)
    n = len(P0)
    failed = np.zeros(n, dtype=bool)
    for f in sc.failed:
        if f.position is not None:
            P0[f.index] = [float(f.position[0]), float(f.position[1])]
        if float(f.at_time) <= 0:
            failed[f.index] = True
    radii = np.full(n, float(sc.robots.radius))

    def rhs(_t: float, z: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(z)):
            # a trial stage of an over-long step left the domain (a rate was NaN there):
            # NaN rates make DOP853 reject the step and retry a shorter one
            return np.full_like(z, np.nan)
        P = z.reshape(n, 2)
        idx, mask = team.neighbours(P)  # recomputed at every evaluation
        u = np.array(team.rates(P, idx, mask, failed), dtype=float)
        u[failed] = 0.0
        return u.ravel()

    sol = solve_ivp(
        rhs,
        (0.0, claim.t_final),
        P0.ravel(),
        method="DOP853",
        rtol=rtol,
        atol=rtol * 1e-2,
        dense_output=True,
    )
    if sol.status != 0:
        raise ValueError(f"the re-integration failed: {sol.message}")
    ts = np.linspace(0.0, claim.t_final, SAMPLES)
    gaps, pairs = [], []
    for t in ts:
        g, pr = _all_pairs_gap(sol.sol(t).reshape(n, 2), radii)
        gaps.append(g)
        pairs.append(pr)
    if not np.all(np.isfinite(gaps)):  # fail closed: no verdict from a non-finite run
        raise ValueError("the re-integration left the finite numbers (NaN or inf gap)")
    return ts, np.array(gaps), pairs


def validate(claim: Trajectory) -> dict[str, Any]:
    """Both re-integrations and the verdict they support (see the module docstring)."""
    runs = [integrate(claim, tol) for tol in TOLERANCES]
    ts, g_tight, pairs = runs[1]
    err = float(np.max(np.abs(runs[0][1] - g_tight)))
    k = int(np.argmin(g_tight))
    worst = float(g_tight[k])
    first = int(np.argmax(g_tight <= 0)) if (g_tight <= 0).any() else None
    refuted = worst < -max(MIN_VIOLATION, FACTOR * err)
    return {
        "refuted": bool(refuted),
        "worst_gap": worst,
        "t_worst": float(ts[k]),
        "pair_worst": list(pairs[k]),
        "t_first_contact": None if first is None else float(ts[first]),
        "error_estimate": err,
        "tolerances": list(TOLERANCES),
        "factor": FACTOR,
        "method": "scipy DOP853 (adaptive, error-controlled), neighbours recomputed at every "
        "evaluation, all-pairs d_ij",
        "replay_digest": claim.digest(),
    }


def revalidate(claim: Trajectory, recorded: dict[str, Any]) -> tuple[bool, str]:
    """Re-check a REFUTED trajectory claim from its recorded evidence: the replay file must
    be the claim's (digest) and a fresh re-integration must show the violation again."""
    if recorded.get("replay_digest") != claim.digest():
        return False, "the replay file does not match the claim (tampered or stale)"
    # one fresh re-integration at the tight tolerance; the recorded error estimate (the
    # two tolerances' difference) bounds how far it may be from the recorded violation
    ts, gaps, _pairs = integrate(claim, TOLERANCES[1])
    k = int(gaps.argmin())
    err = float(recorded.get("error_estimate", float("inf")))
    ev = {
        "worst_gap": float(gaps[k]),
        "t_worst": float(ts[k]),
        "error_estimate": err,
        "refuted": bool(gaps[k] < -max(MIN_VIOLATION, FACTOR * err)),
    }
    if not ev["refuted"]:
        return (
            False,
            f"re-integration shows no validated violation (worst gap {ev['worst_gap']:.3g})",
        )
    if abs(ev["worst_gap"] - float(recorded["worst_gap"])) > 1e-6 + 10 * ev["error_estimate"]:
        return False, "re-integration gives a different violation than the recorded one"
    ratio = abs(ev["worst_gap"]) / max(ev["error_estimate"], 1e-300)
    return True, (
        f"re-integrated (DOP853 at rtol {TOLERANCES[0]:g} and {TOLERANCES[1]:g}): worst gap "
        f"{ev['worst_gap']:.6g} at t = {ev['t_worst']:.4g}, error estimate "
        f"{ev['error_estimate']:.2g} (the violation is {ratio:.3g}× it)"
    )


def verify_trajectory(claim: Trajectory, budget: float, seed: int, chain: Chain) -> Result:
    """Validated simulation (:mod:`.dynamic`): REFUTED only by an independently
    re-integrated violation beyond the integration-error estimate; never PROVED."""
    rec = Run(claim)
    attempts, done = rec.attempts, rec.done
    out = run_with_budget(validate, (claim,), budget)
    if not out.ok:
        attempts.append(Attempt("validated-simulation", "error", out.seconds, guard_note(out)))
        return done(Verdict.UNKNOWN, f"re-integration did not finish ({out.error[:80]})")
    ev = out.value
    detail = (
        f"worst gap {ev['worst_gap']:.6g} at t = {ev['t_worst']:.4g} (robots "
        f"{ev['pair_worst']}), integration-error estimate {ev['error_estimate']:.2g}"
    )
    attempts.append(Attempt("validated-simulation", "computed", out.seconds, detail))
    if ev["refuted"]:
        t_hit = ev["t_first_contact"] if ev["t_first_contact"] is not None else ev["t_worst"]
        cex = Counterexample(
            point={"t": f"{t_hit:.6g}"},
            functions={},
            value=f"{ev['worst_gap']:.6g}",
            precision_digits=0,
            explanation=(
                f"validated simulation: robots {ev['pair_worst']} overlap, d_ij = "
                f"{ev['worst_gap']:.4g} at t = {ev['t_worst']:.4g} (first d_ij ≤ 0 at t ≈ "
                f"{t_hit:.4g}); the violation is "
                f"{abs(ev['worst_gap']) / max(ev['error_estimate'], 1e-300):.3g}× the "
                "integration-error estimate of two independent DOP853 re-integrations"
            ),
            extra={"evidence": "validated simulation", "replay": claim.scenario, **ev},
        )
        ok, msg = safe(chain.recheck_counterexample, claim, cex)
        if ok:
            return done(Verdict.REFUTED, cex.explanation, counterexample=cex, recheck=msg)
        attempts.append(Attempt("validated-simulation", "re-check failed", 0.0, msg))
    return done(
        Verdict.UNKNOWN,
        f"no validated violation on [0, {claim.t_final:g}] ({detail}); a finite run cannot "
        "prove the property",
    )


def _recheck_replay(claim: Trajectory, cex: Counterexample) -> tuple[bool, str]:
    return revalidate(claim, cex.extra)


register(Kind(Trajectory, verify_trajectory, recheck_counterexample=_recheck_replay))
