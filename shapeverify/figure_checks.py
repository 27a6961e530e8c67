"""The point of a seed figure as checks of its scenario (issue #24), evaluated on a run.

A scenario's ``[[check]]`` tables state what its figure's caption shows:

* ``kind = "no_contact"``: no d_ij ≤ 0 during the run;
* ``kind = "converged_by"``, ``t = T``: every live robot within ``converge_tol`` of ∂S
  by t = T;
* ``kind = "near_boundary_at_end"``, ``tol = d``: at the end every robot is within d of ∂S;
* ``kind = "min_separation"``, ``at_least = s``: min d_ij over the run ≥ s.

Each check gets a verdict on the run: ``held`` or ``violated`` with the value found.  A
simulation is evidence for the figure, not a proof (the ledger holds the proofs); a check
that fails where the seed's figure shows it holding is a finding, listed with the
scenario's ``meta.known``.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, StrictFloat


class CheckSpec(BaseModel):
    """One ``[[check]]`` of a scenario."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    kind: Literal["no_contact", "converged_by", "near_boundary_at_end", "min_separation"]
    t: StrictFloat | None = None
    tol: StrictFloat | None = None
    at_least: StrictFloat | None = None
    caption: str | None = None


def evaluate(checks: list[CheckSpec], res: Any, shortened: bool = False) -> list[dict[str, Any]]:
    """Verdicts of the checks on a :class:`~shapeverify.team.SimResult`; with ``shortened``
    (a run cut short of the scenario's horizon) the checks about the end of the run, and
    convergence checks beyond the run's end, are "not evaluated"."""
    out = []
    horizon = float(res.t[-1]) if len(res.t) else 0.0
    contacts = [e for e in res.events if e["kind"] != "switch"]
    for c in checks:
        if c.kind == "no_contact":
            held = not contacts
            value = contacts[0]["message"] if contacts else "no contact"
        elif c.kind == "converged_by":
            t_conv = res.converged_at
            held = t_conv is not None and c.t is not None and t_conv <= c.t
            value = f"converged at t = {t_conv:.4g}" if t_conv is not None else "not converged"
        elif c.kind == "near_boundary_at_end":
            d = float(res.metrics["max_dist_to_boundary"][-1])
            held = c.tol is not None and d <= c.tol
            value = f"largest distance to ∂S at the end {d:.3g}"
        else:
            g = float(min(res.metrics["min_gap"]))
            held = c.at_least is not None and g >= c.at_least
            value = f"min d_ij = {g:.4g}"
        verdict = "held" if held else "violated"
        if (
            shortened
            and not held
            and (
                c.kind == "near_boundary_at_end"
                or (c.kind == "converged_by" and (c.t or 0) > horizon)
            )
        ):
            verdict = "not evaluated"
            value += f" (the run was shortened to t = {horizon:.4g})"
        out.append(
            {
                "kind": c.kind,
                "bound": c.t if c.kind == "converged_by" else c.tol or c.at_least,
                "caption": c.caption,
                "verdict": verdict,
                "value": value,
            }
        )
    return out
