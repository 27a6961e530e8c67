"""Golden vectors: seeded states (generic and edge cases) and the CasADi outputs for them.

Inputs are rounded to the library's precision first, so that C and CasADi see the same
numbers; the expected outputs are the CasADi (double) evaluation of
:meth:`KernelSet.reference` (and :meth:`KernelSet.step_reference`) at those inputs.

Comparison metric (:func:`compare`): per case, e = ‖y_C − y_ref‖∞ / max(‖y_ref‖∞, floor),
with y the output vector (u, or the stepped state) and ``floor`` = 1e-12 (double) or 1e-4
(float) in the output's units, so that outputs that vanish compare absolutely (a float u
of 1e-16 against 1e-11 is equal enough).

The law itself can amplify rounding (σ₋ of Σ −1/d^{p1} near contact, φ_j < φ_i ties,
points on ∂S where φ's terms cancel, the centre), so each case also records its
*sensitivity* s: the largest relative change of the double reference when every input is
perturbed by up to one ulp of the library's precision (2^-23 or 2^-52 · max(|x|, 1), 16
seeded draws).  Where φ (or, after Fig. 4.13's switch, φ̂) of the robot or of a neighbour
in use is within 10⁻³ of 1 — far from ∂S and from the latched robot, where φ̂ = 1 − 10⁻⁶
is common — the law's values are evaluated, in any order of operations, with a relative
error of about ulp/(1 − φ): its priority comparisons φ̂_j < φ̂_i tie at the library's
precision and its fields lose digits that no input perturbation shows; s is then at least
ulp/(1 − φ) (:func:`_evaluation_amplification`).  A case passes when e ≤ max(tol, 10 s),
tol = 1e-12 (double) or 1e-5 (float): the C result is as close as a one-ulp change of the
inputs (or the evaluation itself) would move the exact law.  Float cases with s > 1e-3 are
ill-conditioned (a priority tie or the degenerate centre): their outputs must be finite
and their return codes right, but they are not compared.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ShapeverifyError
from ..scenario import Scenario
from .backends.c.printer import Precision
from .kernels import KernelSet

VALID, IMMOBILE, LINKED = 1, 2, 4
#: the generated code's return code for a user law undefined at the state
EDOMAIN = -4
TOL = {"double": 1e-12, "float": 1e-5}
FLOOR = {"double": 1e-12, "float": 1e-4}


@dataclass
class Case:
    label: str
    p: list[float]
    s: list[float]
    nb: list[tuple[float, float, float, int]]  # x, y, radius, flags (len ≤ K)
    n: int
    dt: float
    rc: int = 0
    u: list[float] = field(default_factory=list)
    step: list[float] = field(default_factory=list)
    sensitivity: float = 0.0
    switched: int = 0  # hybrid: 1 if update_mode switches on this case
    mode: int = 0  # hybrid: the mode after update_mode
    step_rc: int | None = None  # the step's return code when it differs from rc


@dataclass
class Golden:
    cases: list[Case]
    precision: str
    seed: int

    def to_json(self) -> dict[str, Any]:
        return {
            "precision": self.precision,
            "seed": self.seed,
            "metric": "max-norm error / max(max-norm of reference, floor)",
            "tolerance": TOL[self.precision],
            "floor": FLOOR[self.precision],
            "cases": [c.__dict__ for c in self.cases],
        }

    def c_rows(self, prec: Precision, K: int) -> list[dict[str, str]]:
        rows = []
        for c in self.cases:
            nb = list(c.nb) + [(0.0, 0.0, 0.0, 0)] * (K - len(c.nb))
            rows.append(
                {
                    "label": c.label,
                    "p": ", ".join(prec.literal(v) for v in c.p),
                    "s": ", ".join(
                        f"{int(v)}u" if k == 4 else prec.literal(v) for k, v in enumerate(c.s)
                    ),
                    "nb": ", ".join(
                        f"{{ {prec.literal(x)}, {prec.literal(y)}, {prec.literal(r)}, {f}u }}"
                        for x, y, r, f in nb
                    ),
                    "n": str(c.n),
                    "dt": prec.literal(c.dt),
                }
            )
        return rows


def _round(v: Any, precision: str) -> Any:
    a = np.asarray(v, dtype=float)
    return a.astype(np.float32).astype(float) if precision == "float" else a


def _boundary_point(sc: Scenario, angle: float) -> tuple[float, float]:
    """A point of ∂S on the ray from the centre at ``angle`` (bisection on γ)."""
    b = sc.build_boundary()
    g = b.gamma_numeric()
    cx, cy = (float(c) for c in b.center)
    d = np.array([math.cos(angle), math.sin(angle)])
    lo, hi = 1e-6, float(sc.build_workspace().R0)
    if not (g(cx + lo * d[0], cy + lo * d[1]) < 0 < g(cx + hi * d[0], cy + hi * d[1])):
        return cx + 0.5 * hi * d[0], cy + 0.5 * hi * d[1]
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if g(cx + mid * d[0], cy + mid * d[1]) < 0:
            lo = mid
        else:
            hi = mid
    r = 0.5 * (lo + hi)
    return float(cx + r * d[0]), float(cy + r * d[1])


def make_golden(
    sc: Scenario, ks: KernelSet, K: int, precision: str, step: str | None, seed: int
) -> Golden:
    """Seeded golden cases for the scenario's law, with the reference outputs filled in."""
    rng = np.random.default_rng(seed)
    ws = sc.build_workspace()
    R0 = float(ws.R0)
    cx, cy = (float(c) for c in sc.build_boundary().center)
    r_own = float(sc.robots.radius)
    rng_R = float(
        sc.robots.influence_range
        or sc.robots.sensing_range
        or (4 * r_own if ks.order == 1 else 2 * float(sc.controller.Delta))
    )
    p0 = [prm.default for prm in ks.params]
    dt = float(sc.simulation.get("dt", 0.01)) / 10
    second = ks.order == 2
    attractive = bool(ks.options.get("user_graph"))

    def flags(kind: str) -> int:
        f = VALID
        # immobile neighbours where the law reads them (Eq. (4.8)) or switches on them
        immobile = ks.switching or bool(ks.options.get("user_immobile"))
        if immobile and rng.random() < 0.4:
            f |= IMMOBILE
        if attractive and rng.random() < 0.5:
            f |= LINKED
        if kind == "holes" and rng.random() < 0.3:
            f = 0
        return f

    def around(q: np.ndarray, m: int, kind: str = "") -> list[tuple[float, float, float, int]]:
        """m neighbours in sensing range, all inside the workspace (the model's domain:
        outside it φ is saturated to 1 and φ_j < φ_i becomes an exact tie)."""
        out: list[tuple[float, float, float, int]] = []
        while len(out) < m:
            ang = rng.uniform(0, 2 * math.pi)
            dist = rng.uniform(2 * r_own + 0.05, max(rng_R, 2 * r_own + 0.1))
            x, y = q[0] + dist * math.cos(ang), q[1] + dist * math.sin(ang)
            if math.hypot(x, y) < 0.99 * R0:
                out.append((x, y, r_own, flags(kind)))
        return out

    def vel() -> list[float]:
        return list(rng.normal(0, 1, 2)) if second else [0.0, 0.0]

    def rand_q(rmax: float = 0.95) -> np.ndarray:
        r = R0 * math.sqrt(rng.uniform(0.01, rmax**2))
        a = rng.uniform(0, 2 * math.pi)
        return np.array([r * math.cos(a), r * math.sin(a)])

    cases: list[Case] = []

    def add(
        label: str,
        q: Any,
        nb: list,
        n: int | None = None,
        p: list[float] | None = None,
        extra: list[float] | None = None,
    ) -> None:
        st = [float(q[0]), float(q[1]), *vel()]
        if ks.extra_state:
            st += list(extra or [0.0] * ks.extra_state)
        cases.append(Case(label, list(p or p0), st, nb, len(nb) if n is None else n, dt))

    for i in range(3):
        add(f"no neighbours #{i}", rand_q(), [])
    for i in range(40):
        q = rand_q()
        add(f"generic #{i}", q, around(q, int(rng.integers(1, K + 1))))
    for i in range(10):
        q = rand_q()
        add(f"full buffer with holes #{i}", q, around(q, K, "holes"))
    for i in range(6):
        q = rand_q()
        add(f"other parameters #{i}", q, around(q, int(rng.integers(1, K + 1))),
            p=[v * float(rng.uniform(0.5, 2.0)) for v in p0])  # fmt: skip
    for i in range(4):
        q = rand_q()
        a = rng.uniform(0, 2 * math.pi)
        rr = 2 * r_own
        nb = [(q[0] + rr * math.cos(a), q[1] + rr * math.sin(a), r_own, flags(""))]
        add(f"contact d_ij = 0 #{i}", q, nb + around(q, min(2, K - 1)))
    for i in range(4):
        q = rand_q()
        a = rng.uniform(0, 2 * math.pi)
        rr = 0.5 * r_own if i < 3 else 0.0
        nb = [(q[0] + rr * math.cos(a), q[1] + rr * math.sin(a), r_own, flags(""))]
        add(f"overlapped disks #{i}" if i < 3 else "coincident neighbour", q, nb)
    add("at the centre", (cx, cy), [])
    add("at the centre with neighbours", (cx, cy), around(np.array([cx, cy]), min(3, K)))
    add("near the centre", (cx + 1e-5, cy - 2e-5), [])
    for i in range(3):
        a = rng.uniform(0, 2 * math.pi)
        q = np.array([R0 * math.cos(a), R0 * math.sin(a)])
        add(f"on the workspace boundary #{i}", q, around(q, min(2, K)))
    add("outside the workspace", (1.3 * R0, 0.2 * R0), [])
    for i in range(4):
        q = np.array(_boundary_point(sc, rng.uniform(0, 2 * math.pi)))
        add(f"on the boundary of S #{i}", q, around(q, min(3, K)))
    add("angle seam: neighbour across theta = 0", (cx + 0.3 * R0, cy + 0.01),
        [(cx + 0.3 * R0 + 0.2, cy - 2.5 * r_own, r_own, VALID)])  # fmt: skip
    if ks.switching:
        _hybrid_cases(sc, ks, K, rng, add, around, r_own)
    if attractive:
        q = rand_q()
        far = (q[0] + 0.8 * float(sc.controller.Delta), q[1], r_own, LINKED)
        add(
            "graph neighbour out of sensing range (linked only)",
            q,
            [far, *around(q, min(2, K - 1))],
        )
    add("n out of range (n = K + 1)", rand_q(), [], n=K + 1)
    add("n out of range (n = -1)", rand_q(), [], n=-1)
    _evaluate(cases, ks, K, precision, step, seed)
    return Golden(cases, precision, seed)


def _hybrid_cases(
    sc: Scenario, ks: KernelSet, K: int, rng: np.random.Generator, add: Any, around: Any, r: float
) -> None:
    """Fig. 4.13's cases: a failed robot near ∂S in reach (switch), one far from ∂S (no
    switch), latched controller II at generic states, and a robot touching the failed one."""
    reach = next(p.default for p in ks.params if p.name == "reach")
    cx, cy = (float(c) for c in sc.build_boundary().center)

    def outward(ang: float) -> tuple[np.ndarray, np.ndarray]:
        bx, by = _boundary_point(sc, ang)
        o = np.array([bx - cx, by - cy])
        return np.array([bx, by]), o / max(float(np.hypot(*o)), 1e-9)

    for i in range(6):
        bp, out = outward(rng.uniform(0, 2 * math.pi))
        f = bp + out * (r + 0.3 * reach)  # a failed robot near ∂S
        q = f + out * (2 * r + 0.5 * reach) + rng.normal(0, 0.3, 2)
        nb = [(float(f[0]), float(f[1]), r, 3), *around(q, min(2, K - 1))]
        add(f"failed robot near dS in reach: switch #{i}", q, nb)
        add(f"latched controller II #{i}", q, nb[1:], extra=[1.0, float(f[0]), float(f[1]), r])
    bp, out = outward(rng.uniform(0, 2 * math.pi))
    f = bp + out * (1.5 * reach + r)  # beyond reach of ∂S
    tang = np.array([-out[1], out[0]])
    q = f + out * (2 * r + 0.5) + tang * (r + 1.0)  # not at the failed robot's angle
    add("failed robot far from dS: no switch", q, [(float(f[0]), float(f[1]), r, 3)])
    add("touching the latched failed robot", f + out * 2 * r, [],
        extra=[1.0, float(f[0]), float(f[1]), r])  # fmt: skip
    add("already switched: latch kept", q, [(float(f[0]), float(f[1]), r, 3)],
        extra=[1.0, float(bp[0]), float(bp[1]), r])  # fmt: skip


def _sensitivity(
    ref: Any, stp: Any, args: tuple, c: Case, rng: np.random.Generator, precision: str = "float"
) -> float:
    """Largest relative output change under one-ulp perturbations of the inputs (ulp of
    ``precision``)."""
    floor = FLOOR[precision]
    ulp = 2.0**-23 if precision == "float" else 2.0**-52
    worst = 0.0
    for _ in range(16):
        pert = []
        for k, a in enumerate(args):
            if k == 4:  # flags are not perturbed
                pert.append(a)
                continue
            d = rng.uniform(-1, 1, a.shape) * ulp * np.maximum(np.abs(a), 1.0)
            pert.append(a + d)
        u = np.asarray(ref(*pert)).ravel()
        worst = max(worst, _relerr(list(u), c.u, floor))
        if stp is not None:
            z = np.asarray(stp(*pert, c.dt)).ravel()
            worst = max(worst, _relerr(list(z), c.step, floor))
    return worst


def _evaluation_amplification(ks: KernelSet, c: Case, s_eval: list[float], precision: str) -> float:
    """ulp/(1 − φ) at the worst of the robot and its neighbours in use where some φ (φ̂ in
    mode 1) is within 10⁻³ of 1, else 0 (see the module docstring)."""
    ulp = 2.0**-23 if precision == "float" else 2.0**-52
    pts = [(s_eval[0], s_eval[1])] + [(x, y) for x, y, _, f in c.nb[: max(c.n, 0)] if f & VALID]
    if ks.switching and s_eval[4] > 0.5 and "phi_hat" in ks.probes:
        vals = [float(ks.probes["phi_hat"](x, y, *s_eval[5:8])) for x, y in pts]
    elif "phi" in ks.probes:
        vals = [float(ks.probes["phi"](x, y)) for x, y in pts]
    else:
        return 0.0
    gap = min((1.0 - v for v in vals if math.isfinite(v)), default=1.0)
    if gap >= 1e-3:
        return 0.0
    return ulp / max(gap, ulp)


def _evaluate(
    cases: list[Case], ks: KernelSet, K: int, precision: str, step: str | None, seed: int
) -> None:
    rng = np.random.default_rng(seed + 1)
    ref = ks.reference(K)
    stp = ks.step_reference(K, step) if step else None
    for c in cases:
        c.p = list(_round(c.p, precision))
        c.s = list(_round(c.s, precision))
        c.nb = [
            (float(a), float(b), float(r), int(f))
            for (a, b, r), f in zip(
                (_round([x, y, r], precision) for x, y, r, _ in c.nb),
                (f for *_, f in c.nb),
                strict=True,
            )
        ]
        c.dt = float(_round(c.dt, precision))
        if not 0 <= c.n <= K:
            c.rc, c.u = -1, [0.0, 0.0]
            c.step = list(c.s[:4]) if step else []
            if ks.switching:
                c.switched, c.mode = -1, int(c.s[4])
            continue
        used = c.nb[: c.n]
        s_eval = list(c.s)
        if ks.switching:  # the harness runs update_mode first
            from .kernels import update_mode

            pd = {prm.name: c.p[i] for i, prm in enumerate(ks.params)}
            s_new, c.switched = update_mode(ks, c.s, c.nb, c.n, pd)
            s_eval = [float(v) for v in _round(s_new, precision)]
            c.mode = int(s_eval[4])
        pad = used + [(0.0, 0.0, 0.0, 0)] * (K - len(used))
        args = (
            np.array(s_eval),
            np.array([x for x, *_ in pad]),
            np.array([y for _, y, *_ in pad]),
            np.array([r for *_, r, _ in pad]),
            np.array([f for *_, f in pad], dtype=float),
            np.array(c.p),
        )
        counted = VALID | LINKED if ks.options.get("user_graph") else VALID
        c.rc = sum(1 for *_, f in used if f & counted)
        c.u = [float(v) for v in np.asarray(ref(*args)).ravel()]
        if not all(math.isfinite(v) for v in c.u):
            # a law undefined here: the C returns EDOMAIN with u = 0 and keeps the state
            c.rc, c.u = EDOMAIN, [0.0, 0.0]
            c.step = list(c.s[:4]) if stp is not None else []
            continue
        if stp is not None:
            c.step = [float(v) for v in np.asarray(stp(*args, c.dt)).ravel()]
            if not all(math.isfinite(v) for v in c.step):
                c.step, c.step_rc = list(c.s[:4]), EDOMAIN  # undefined at an inner stage
        c.sensitivity = max(
            _sensitivity(ref, stp if c.step_rc is None else None, args, c, rng, precision),
            _evaluation_amplification(ks, c, s_eval, precision),
        )


def parse_output(text: str, precision: str) -> list[dict[str, Any]]:
    """The harness's lines, decoded from hex bits."""
    dtype = np.dtype("<u4") if precision == "float" else np.dtype("<u8")
    ftype = np.float32 if precision == "float" else np.float64

    def val(h: str) -> float:
        return float(np.array([int(h, 16)], dtype=dtype).view(ftype)[0])

    rows = []
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines or lines[-1].strip() != "end":
        raise ShapeverifyError(f"harness output is incomplete (no 'end' line); last: {lines[-1:]}")
    for ln in lines[:-1]:
        tok = ln.split()
        if tok[0] != "u":
            raise ShapeverifyError(f"unexpected harness line: {ln!r}")
        row: dict[str, Any] = {"rc": int(tok[1]), "u": [val(tok[2]), val(tok[3])]}
        rest = tok[4:]
        if rest[:1] == ["m"]:
            row["switched"], row["mode"] = int(rest[1]), int(rest[2])
            rest = rest[3:]
        if rest[:1] == ["s"]:
            row["step_rc"] = int(rest[1])
            row["step"] = [val(t) for t in rest[2:6]]
        rows.append(row)
    return rows


def _relerr(got: list[float], ref: list[float], floor: float) -> float:
    g, r = np.asarray(got), np.asarray(ref)
    if not np.all(np.isfinite(g)):
        return math.inf
    return float(np.max(np.abs(g - r)) / max(float(np.max(np.abs(r))), floor))


ILL_CONDITIONED = 1e-3


def compare(golden: Golden, rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per-case errors of the C outputs against the reference (metric in the module doc)."""
    if len(rows) != len(golden.cases):
        raise ShapeverifyError(f"harness printed {len(rows)} cases, expected {len(golden.cases)}")
    tol, floor = TOL[golden.precision], FLOOR[golden.precision]
    worst, bad, skipped = 0.0, [], []
    worst_sensitive, sensitive = 0.0, 0
    for c, r in zip(golden.cases, rows, strict=True):
        e = _relerr(r["u"], c.u, floor)
        if c.step:
            if "step" not in r:
                raise ShapeverifyError("the harness printed no step results; regenerate it")
            e = max(e, _relerr(r["step"], c.step, floor))
        want_step = c.rc if c.step_rc is None else c.step_rc
        rc_ok = r["rc"] == c.rc and r.get("step_rc", want_step) == want_step
        if "mode" in r:
            rc_ok = rc_ok and r["mode"] == c.mode and r["switched"] == c.switched
        if golden.precision == "float" and c.sensitivity > ILL_CONDITIONED:
            skipped.append({"case": c.label, "error": e, "sensitivity": c.sensitivity})
            if not math.isfinite(e) or not rc_ok:
                bad.append({"case": c.label, "error": e, "rc": r["rc"], "expected_rc": c.rc})
            continue
        bound = max(tol, 10 * c.sensitivity)
        if bound > tol:  # the law amplifies rounding here: bounded by its own sensitivity
            sensitive += 1
            worst_sensitive = max(worst_sensitive, e)
        else:
            worst = max(worst, e)
        if e > bound or not rc_ok:
            bad.append(
                {"case": c.label, "error": e, "bound": bound, "rc": r["rc"], "expected_rc": c.rc}
            )
    return {
        "ok": not bad,
        "cases": len(rows),
        "compared": len(rows) - len(skipped),
        "worst": worst,
        "tolerance": tol,
        "sensitive": sensitive,
        "worst_sensitive": worst_sensitive,
        "failures": bad,
        "ill_conditioned": skipped,
    }
