"""The point of a seed figure as checks of its scenario (issue #24), evaluated on a run.

A scenario's ``[[check]]`` tables state what its figure's caption shows:

* ``kind = "no_contact"``: no d_ij ≤ 0 during the run;
* ``kind = "converged_by"``, ``t = T``: every live robot within ``converge_tol`` of ∂S
  by t = T;
* ``kind = "near_boundary_at_end"``, ``tol = d``: at the end every robot is within d of ∂S;
* ``kind = "min_separation"``, ``at_least = s``: min d_ij over the run ≥ s;
* ``kind = "final_positions_differ"``, ``other = "fig5_3_i"``, ``at_least = d``: the
  robots' final positions differ from those of the other (shipped) variant, run over the
  same horizon from the same start, by at least d on average (Fig. 5.3's "note the
  difference in the final positions resulting from the different g_ij choices").

Each check gets a verdict on the run: ``held`` or ``violated`` with the value found.  A
simulation is evidence for the figure, not a proof (the ledger holds the proofs); a check
that fails where the seed's figure shows it holding is a finding, listed with the
scenario's ``meta.known``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, StrictFloat, model_validator

from ..safety import UnsafeInputError, check_name


class CheckSpec(BaseModel):
    """One ``[[check]]`` of a scenario."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)
    kind: Literal[
        "no_contact", "converged_by", "near_boundary_at_end", "min_separation",
        "final_positions_differ",
    ]  # fmt: skip
    t: StrictFloat | None = None
    tol: StrictFloat | None = None
    at_least: StrictFloat | None = None
    #: final_positions_differ: the shipped scenario to compare with (a name, not a path)
    other: str | None = None
    caption: str | None = None

    @model_validator(mode="after")
    def _other(self) -> CheckSpec:
        if (self.kind == "final_positions_differ") != (self.other is not None):
            raise ValueError("'other' (a shipped scenario name) goes with final_positions_differ")
        if self.other is not None:
            try:
                check_name(self.other, "check.other")
            except UnsafeInputError as exc:
                raise ValueError(str(exc)) from None
        return self


def evaluate(
    checks: list[CheckSpec],
    res: Any,
    shortened: bool = False,
    run_other: Callable[[str, float], Any] | None = None,
) -> list[dict[str, Any]]:
    """Verdicts of the checks on a :class:`~shapeverify.sim.team.SimResult`; with ``shortened``
    (a run cut short of the scenario's horizon) the checks about the end of the run, and
    convergence checks beyond the run's end, are "not evaluated".  ``run_other(name, T)``
    simulates another scenario to horizon T (for ``final_positions_differ``)."""
    out = []
    horizon = float(res.t[-1]) if len(res.t) else 0.0
    contacts = [e for e in res.events if e["kind"] != "switch"]
    for c in checks:
        if c.kind == "no_contact":
            held = not contacts
            value = contacts[0]["message"] if contacts else "no contact"
        elif c.kind == "converged_by":
            oc = res.outcome()
            t_conv = oc.converged_at
            held = t_conv is not None and c.t is not None and t_conv <= c.t
            value = oc.describe()
        elif c.kind == "final_positions_differ":
            held, value = _differ(c, res, run_other, shortened, horizon)
        elif c.kind == "near_boundary_at_end":
            d = float(res.metrics["max_dist_to_boundary"][-1])
            held = c.tol is not None and d <= c.tol
            value = f"largest distance to ∂S at the end {d:.3g}"
        else:
            g = res.outcome().min_separation
            held = c.at_least is not None and g >= c.at_least
            value = f"min d_ij over the run = {g:.4g}"
        verdict = "held" if held else "violated"
        if held is None:
            verdict = "not evaluated"
        elif (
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


def _differ(
    c: CheckSpec, res: Any, run_other: Callable[[str, float], Any] | None, shortened: bool,
    horizon: float,
) -> tuple[bool | None, str]:  # fmt: skip
    """Mean distance between this run's and the other variant's final positions."""
    if shortened or run_other is None:
        why = "the run was shortened" if shortened else "no runner for the other scenario"
        return None, f"needs a full run of {c.other} ({why})"
    assert c.other is not None
    other = run_other(c.other, horizon)
    A, B = np.asarray(res.traj[-1]), np.asarray(other.traj[-1])
    if A.shape != B.shape:
        return False, f"{c.other} has {B.shape[0]} robots, this run {A.shape[0]}"
    d = np.linalg.norm(A - B, axis=1)
    mean = float(np.mean(d))
    held = c.at_least is not None and mean >= c.at_least
    return held, (
        f"final positions differ from {c.other} by {mean:.3g} on average "
        f"(largest {float(np.max(d)):.3g})"
    )
