"""The independent checker of branch-and-bound certificates: no search.

:func:`check_certificate` verifies that a certificate's subdivision tree tiles the claim's
box exactly (each split an exact halving, with rational coordinates), re-encloses every
leaf from scratch and compares the enclosure with the recorded one, and checks that it
shows what the leaf says (a constraint negative on the box, or the claimed sign).  It
imports the claim and the interval helpers (:mod:`shapeverify.engine.region`) and the
compiler, never the branch-and-bound that wrote the certificate.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Any

from .arb_compile import compile_arb
from .region import Box, RegionSign, ball_text, branches, enclose_box, ok_sign


def check_certificate(claim: RegionSign, cert: dict[str, Any]) -> tuple[bool, str]:
    """Independent check of a certificate (no search): tiling + fresh enclosures.

    ``cert`` is the JSON form (as saved).  Returns (ok, message).
    """
    syms = list(claim.variables)
    if cert.get("variables") != [s.name for s in syms] or cert.get("relation") != claim.rel:
        return False, "certificate is for other variables or another relation"
    f = compile_arb(claim.expr, syms)
    gs = [compile_arb(g, syms) for g in claim.constraints]
    parts = branches(claim, syms)
    root = claim.root_box()
    stats = {"leaves": 0, "outside": 0, "sign": 0}

    def parse(bt: list[list[str]]) -> Box:
        return tuple((Fraction(a), Fraction(b)) for a, b in bt)

    def visit(node: dict[str, Any], expect: Box) -> str | None:
        box = parse(node["box"])
        if box != expect:
            return f"box {node['box']} is not the expected part of its parent"
        if "children" in node:
            i = int(node["split"])
            mid = (expect[i][0] + expect[i][1]) / 2
            if Fraction(node["at"]) != mid or len(node["children"]) != 2:
                return f"split of {node['box']} is not an exact halving"
            left = tuple((lo, mid) if k == i else (lo, hi) for k, (lo, hi) in enumerate(expect))
            right = tuple((mid, hi) if k == i else (lo, hi) for k, (lo, hi) in enumerate(expect))
            return visit(node["children"][0], left) or visit(node["children"][1], right)
        stats["leaves"] += 1
        kind = node.get("leaf")
        if kind == "outside":
            k = int(node["constraint"])
            if not 0 <= k < len(gs):
                return f"leaf {node['box']} names constraint {k}, which does not exist"
            b = enclose_box(gs[k], box)
            if not (b.is_finite() and b < 0):
                return f"leaf {node['box']}: constraint {k} is not negative on the box"
        elif kind == "sign":
            if "branch" in node:  # one branch of a top-level Max / Min
                k = int(node["branch"])
                if not 0 <= k < len(parts):
                    return f"leaf {node['box']} names branch {k}, which does not exist"
                b = enclose_box(parts[k], box)
            else:
                b = enclose_box(f, box)
            if not ok_sign(b, claim.rel):
                return f"leaf {node['box']}: the enclosure does not show the sign"
        else:
            return f"leaf {node['box']} is {kind!r}: the certificate is incomplete"
        if node.get("enclosure") != ball_text(b):
            return f"leaf {node['box']}: recorded enclosure differs from the recomputed one"
        stats[kind] += 1
        return None

    err = visit(cert["tree"], root)
    if err:
        return False, err
    return True, (
        f"tree tiles the box exactly; {stats['leaves']} leaves re-enclosed "
        f"({stats['sign']} by sign, {stats['outside']} outside the region)"
    )
