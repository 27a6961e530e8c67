"""Sec. 2.2 of the seed: the path-loss model PL = −20 log(d^a (1 + d/g)^b) + c.

The seed gives two simplified forms: −20 log d^a + c below the breakpoint and
−20 log d^(a+b) + c beyond it.  The first is the d → 0 limit of the full model; the
second is not its d → ∞ asymptote: PL − (−20 log d^(a+b) + c) → 20 b log g, not 0.
The corrected far form adds 20 b log g (the breakpoint distance enters the constant).
"""

from __future__ import annotations

import sympy as sp

from shapeverify.engine import Claim, Domain, Limit
from shapeverify.links.radio import D, path_loss

SEC = "Sec. 2.2"


def claims() -> list[Claim]:
    full = path_loss("full")
    dom = Domain(description="a, b, g, c > 0 (attenuation rates, breakpoint distance, scale)")
    out: list[Claim] = [
        Limit(
            id="2.2/path-loss-short-range",
            title="below the breakpoint PL → −20 log d^a + c (d → 0)",
            provenance=f"{SEC}, simplified short-range model",
            expr=sp.expand_log(full - path_loss("short"), force=True),
            var=D,
            point=sp.Integer(0),
            direction="+",
            value=sp.Integer(0),
            domain=dom,
        ),
        Limit(
            id="2.2/path-loss-far",
            title="beyond the breakpoint PL − (−20 log d^(a+b) + c) → 0 (d → ∞), as printed",
            provenance=f"{SEC}, simplified beyond-breakpoint model",
            expr=sp.expand_log(full - path_loss("far"), force=True),
            var=D,
            point=sp.oo,
            direction="-",
            value=sp.Integer(0),
            domain=dom,
        ),
        Limit(
            id="2.2/path-loss-far/corrected",
            title="beyond the breakpoint PL − (−20 log d^(a+b) + 20 b log g + c) → 0 (d → ∞)",
            provenance=f"{SEC}, corrected beyond-breakpoint model",
            expr=sp.expand_log(full - path_loss("far-corrected"), force=True),
            var=D,
            point=sp.oo,
            direction="-",
            value=sp.Integer(0),
            domain=dom,
        ),
    ]
    return out
