"""Certified region checks: interval branch-and-bound with Arb balls (python-flint).

A :class:`RegionSign` claim says ``expr > 0`` (or ``≥``, ``<``, ``≤``) at every point
of a region R = {x ∈ B : g_k(x) ≥ 0 for all k} (B a box in ℝⁿ; the g_k describe disks,
annuli, "W minus a tube around ∂S", …).  :func:`branch_and_bound` bisects B; on each
box it encloses every g_k and ``expr`` rigorously with Arb ball arithmetic (every
operation rounds outward, so the ball contains every value the expression takes on
the box).  A box is settled when some g_k < 0 on all of it (outside R) or when the
enclosure of ``expr`` has the claimed sign.  The result is a **certificate**: the
subdivision tree with, on each leaf, why it is settled and the enclosure that shows
it.  :func:`~shapeverify.engine.certificate_check.check_certificate` (its own module,
sharing no code with this search) is a small independent checker: it verifies that the
tree tiles B (each split is an exact halving, with rational coordinates), re-encloses
each leaf from scratch and compares it with the recorded
enclosure.  Undecided boxes give UNKNOWN with their total area; a point of an
undecided box where ``expr`` has the wrong sign rigorously (and which lies in R
rigorously) refutes the claim.

Floating-point sampling is never used to decide anything here.
"""

from __future__ import annotations

import json
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction
from pathlib import Path
from typing import Any

import sympy as sp

from .arb_compile import compile_arb
from .certificate_check import check_certificate  # noqa: F401  (re-exported)
from .region import (
    Box,
    RegionSign,
    arb_interval,
    arb_q,
    bad_sign,
    ball_text,
    branches,
    enclose_box,
    ok_sign,
)


@dataclass
class Certificate:
    claim_id: str
    rel: str
    variables: list[str]
    tree: dict[str, Any]
    leaves: int
    depth: int
    seconds: float
    undecided: list[Box] = field(default_factory=list)
    undecided_volume: Fraction = Fraction(0)

    def to_json(self) -> dict[str, Any]:
        return {
            "claim": self.claim_id,
            "relation": self.rel,
            "variables": self.variables,
            "leaves": self.leaves,
            "depth": self.depth,
            "seconds": round(self.seconds, 3),
            "undecided": [[[str(a), str(b)] for a, b in bx] for bx in self.undecided],
            "undecided_volume": str(self.undecided_volume),
            "tree": self.tree,
        }

    def save(self, path: Path) -> Path:
        from ..safety import atomic_write_text, safe_mkdir

        safe_mkdir(path.parent)
        return atomic_write_text(path, json.dumps(self.to_json()) + "\n")


def branch_and_bound(claim: RegionSign, time_limit: float | None = None) -> Certificate:
    """Subdivide until every box is settled, or the work budget runs out.

    The budget counts work, not time: at most ``claim.max_boxes`` boxes, none narrower
    than ``claim.min_width``, so the certificate (and the verdict) is the same on every
    machine and under any load.  ``time_limit`` is accepted for compatibility and
    ignored; the runner's wall-clock guard is the only time limit."""
    del time_limit
    t0 = time.perf_counter()
    syms = list(claim.variables)
    f = compile_arb(claim.expr, syms)
    gs = [compile_arb(g, syms) for g in claim.constraints]
    parts = branches(claim, syms)
    count = [0]
    maxdepth = [0]
    undecided: list[Box] = []

    violated: list[Box] = []  # a box whose centre certainly violates: stop searching

    def settle(box: Box, depth: int) -> dict[str, Any]:
        count[0] += 1
        maxdepth[0] = max(maxdepth[0], depth)
        if violated:  # the claim is false; the rest of the tree is left undecided
            undecided.append(box)
            return {"box": _box_text(box), "leaf": "undecided", "enclosure": "not evaluated"}
        for k, g in enumerate(gs):
            b = enclose_box(g, box)
            if b.is_finite() and b < 0:
                return {
                    "box": _box_text(box),
                    "leaf": "outside",
                    "constraint": k,
                    "enclosure": ball_text(b),
                }
        for k, fb in enumerate(parts):
            bb = enclose_box(fb, box)
            if ok_sign(bb, claim.rel):
                return {
                    "box": _box_text(box),
                    "leaf": "sign",
                    "branch": k,
                    "enclosure": ball_text(bb),
                }
        b = enclose_box(f, box)
        if ok_sign(b, claim.rel):
            return {"box": _box_text(box), "leaf": "sign", "enclosure": ball_text(b)}
        if depth % 4 == 3:  # now and then: does the centre certainly violate the claim?
            c = [arb_q((lo + hi) / 2) for lo, hi in box]
            if all(g(c) > 0 for g in gs) and bad_sign(f(c), claim.rel):
                violated.append(box)
                undecided.append(box)
                return {"box": _box_text(box), "leaf": "undecided", "enclosure": ball_text(b)}
        widest = max(range(len(box)), key=lambda i: box[i][1] - box[i][0])
        w = box[widest][1] - box[widest][0]
        if w < claim.min_width or count[0] > claim.max_boxes:
            # a leaf for good: one last look at its centre (the budget can run out in one
            # corner of a depth-first tree while a violation sits in a box never split)
            c = [arb_q((lo + hi) / 2) for lo, hi in box]
            if all(g(c) > 0 for g in gs) and bad_sign(f(c), claim.rel):
                violated.append(box)
            undecided.append(box)
            return {"box": _box_text(box), "leaf": "undecided", "enclosure": ball_text(b)}
        mid = (box[widest][0] + box[widest][1]) / 2
        left = tuple((lo, mid) if i == widest else (lo, hi) for i, (lo, hi) in enumerate(box))
        right = tuple((mid, hi) if i == widest else (lo, hi) for i, (lo, hi) in enumerate(box))
        return {
            "box": _box_text(box),
            "split": widest,
            "at": str(mid),
            "children": [settle(left, depth + 1), settle(right, depth + 1)],
        }

    import sys

    old = sys.getrecursionlimit()
    sys.setrecursionlimit(max(old, 10_000))
    try:
        tree = settle(claim.root_box(), 0)
    finally:
        sys.setrecursionlimit(old)
    vol = sum((_volume(b) for b in undecided), Fraction(0))
    return Certificate(
        claim.id,
        claim.rel,
        [s.name for s in syms],
        tree,
        count[0],
        maxdepth[0],
        time.perf_counter() - t0,
        undecided,
        vol,
    )


def _box_text(box: Box) -> list[list[str]]:
    return [[str(lo), str(hi)] for lo, hi in box]


def _volume(box: Box) -> Fraction:
    v = Fraction(1)
    for lo, hi in box:
        v *= hi - lo
    return v


def refute_from_undecided(claim: RegionSign, undecided: Sequence[Box]) -> dict[str, str] | None:
    """A rigorous counterexample at the centre of an undecided box, if there is one."""
    syms = list(claim.variables)
    f = compile_arb(claim.expr, syms)
    gs = [compile_arb(g, syms) for g in claim.constraints]
    order = sorted(undecided, key=_volume)
    # the smallest boxes (where the subdivision stalled) and the largest (never split)
    for box in order[:200] + order[200:][-200:]:
        pt = [(lo + hi) / 2 for lo, hi in box]
        v = [arb_q(q) for q in pt]
        if not all((g(v) > 0) for g in gs):
            continue
        b = f(v)
        if bad_sign(b, claim.rel):
            return {s.name: str(q) for s, q in zip(syms, pt, strict=True)} | {
                "_value": ball_text(b)
            }
    return None


def bracket_min(
    expr: sp.Expr,
    var: sp.Symbol,
    lo: object,
    hi: object,
    tol: float = 1e-4,
    max_rounds: int = 60,
) -> tuple[float, float]:
    """A rigorous bracket [L, U] of min expr over [lo, hi] (1-D branch-and-bound).

    L is the least lower end of the enclosures of the boxes kept; U the least value
    at a box centre (rigorously enclosed).  U − L ≤ tol (relative) unless the work
    budget (``max_rounds`` bisection rounds, at most 20,000 boxes) runs out.
    """
    f = compile_arb(expr, [var])
    boxes = [(Fraction(str(lo)), Fraction(str(hi)))]
    upper = float("inf")
    lower = float("-inf")
    for _ in range(max_rounds):
        if not boxes:
            break
        encl = []
        for a, b in boxes:
            e = f([arb_interval(a, b)])
            c = f([arb_q((a + b) / 2)])
            if c.is_finite():
                upper = min(upper, float(c.upper()))
            encl.append(((a, b), float(e.lower()) if e.is_finite() else float("-inf")))
        lower = min(v for _, v in encl)
        if upper - lower <= tol * max(1.0, abs(upper)):
            break
        keep = [bx for bx, v in encl if v <= upper]
        boxes = []
        for a, b in keep:
            m = (a + b) / 2
            boxes += [(a, m), (m, b)]
        if len(boxes) > 20000:
            break
    return lower, upper


def draw_certificate(cert: dict[str, Any], path: Path, title: str = "") -> Path:
    """Save :func:`certificate_figure` to ``path``."""
    from ..reports.style import save

    return save(certificate_figure(cert, title), path, dpi=90)


def certificate_figure(cert: dict[str, Any], title: str = "", ax: Any = None) -> Any:
    """Picture of a 2-D subdivision: boxes settled by sign, outside the region, undecided
    (colour key in the legend, the claim's variables on the axes); drawn on ``ax`` if
    given, returns the matplotlib Figure."""
    from ..reports.style import styled

    return styled(_certificate_figure)(cert, title, ax)


def _certificate_figure(cert: dict[str, Any], title: str, ax: Any) -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import PolyCollection
    from matplotlib.patches import Patch

    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6))
    else:
        fig = ax.figure
    colours = {"sign": "#8fd19e", "outside": "#dddddd", "undecided": "#e06666"}
    polys: list[list[tuple[float, float]]] = []
    faces: list[str] = []
    stack = [cert["tree"]]
    while stack:  # one PolyCollection instead of a patch per box (23k boxes: ~20× faster)
        node = stack.pop()
        if "children" in node:
            stack.extend(node["children"])
            continue
        (x0, x1), (y0, y1) = ((float(Fraction(a)), float(Fraction(b))) for a, b in node["box"])
        polys.append([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        faces.append(colours[node["leaf"]])
    ax.add_collection(PolyCollection(polys, facecolors=faces, edgecolors="k", linewidths=0.15))
    ax.legend(
        handles=[Patch(facecolor=c, edgecolor="k", label=k) for k, c in colours.items()],
        loc="upper right",
        fontsize=7,
        title="box settled by",
        title_fontsize=7,
    )
    names = cert.get("variables", ["x", "y"])
    ax.set_xlabel(str(names[0]))
    ax.set_ylabel(str(names[1]) if len(names) > 1 else "")
    (x0, x1), (y0, y1) = ((float(Fraction(a)), float(Fraction(b))) for a, b in cert["tree"]["box"])
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_title(
        title or f"{cert['claim']}: {cert['leaves']} boxes, depth {cert['depth']}", fontsize=9
    )
    return fig
