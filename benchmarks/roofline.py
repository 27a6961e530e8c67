"""A roofline for the c backend's Eq. (4.3) team step (issue #21): how many divisions,
square roots, libm calls and other flops one robot-step needs, against this CPU's measured
throughput of each.

* **Counts** come from the CasADi kernels the generated C is printed from
  (:func:`shapeverify.codegen.emit.kernels_for`): per robot and RK4 stage the team
  integrator evaluates φ and the θ key once (shared with the neighbours), the pair kernel
  once per neighbour slot in use, σ₋ twice, the fields and the output once; four stages
  per step.  The neighbour grid search (integer and memory work) is not counted.
* **Throughput** is measured by a small C program compiled with the team library's flags:
  independent streams of divisions, square roots, atan2 calls and multiply-adds, so the
  time per operation is the unit's throughput, not its latency.

The bound is an estimate, not a proof: ``divider`` (divisions and square roots share the
divider), ``libm`` (calls run on the ordinary units, so they add) and ``flops`` (two per
cycle-ish, measured) give lower bound ≈ max(divider, flops) + libm.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from collections import Counter
from pathlib import Path
from typing import Any

import casadi as ca

DIV = {ca.OP_DIV, ca.OP_INV}
SQRT = {ca.OP_SQRT}
LIBM = {ca.OP_ATAN2, ca.OP_ATAN, ca.OP_EXP, ca.OP_LOG, ca.OP_POW, ca.OP_SIN, ca.OP_COS,
        ca.OP_TAN, ca.OP_FMOD, ca.OP_CONSTPOW}  # fmt: skip
FLOP = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_NEG, ca.OP_SQ, ca.OP_TWICE, ca.OP_FMIN,
        ca.OP_FMAX, ca.OP_FABS, ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE, ca.OP_IF_ELSE_ZERO,
        ca.OP_AND, ca.OP_OR, ca.OP_NOT, ca.OP_COPYSIGN}  # fmt: skip


def op_counts(f: ca.Function) -> Counter:
    """Instructions of a CasADi SX function by class (div, sqrt, libm, flop)."""
    c: Counter = Counter()
    for k in range(f.n_instructions()):
        op = f.instruction_id(k)
        if op in DIV:
            c["div"] += 1
        elif op in SQRT:
            c["sqrt"] += 1
        elif op in LIBM:
            c["libm"] += 1
        elif op in FLOP:
            c["flop"] += 1
    return c


def per_robot_step(sc: Any, neighbours: float) -> dict[str, float]:
    """Operation counts of one robot-step of Eq. (4.3) with ``neighbours`` slots in use
    (the keyed team integrator of its data form: φ, key, ∇φ and ∇×ψ in one ``robot``
    kernel once per robot and stage, one ``sums_k`` per neighbour, then σ₋ of the sums
    (``sumf``) and u (``self``))."""
    from shapeverify.codegen.emit import kernels_for

    kset = kernels_for(sc)
    ks = {**kset.kernels, **kset.team_kernels}
    stage: Counter = Counter()
    for name, times in (("robot", 1), ("sums_k", neighbours), ("sumf", 1), ("self", 1)):
        for k, v in op_counts(ks[name]).items():
            stage[k] += v * times
    return {k: 4 * v for k, v in stage.items()}


_PROG = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
static double now(void) { struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
                          return t.tv_sec + 1e-9 * t.tv_nsec; }
int main(int argc, char **argv) {
    const long n = argc > 1 ? atol(argv[1]) : 20000000;
    volatile double seed = 1.000001;
    double a[8], b = seed, t0, t;
    int k; long i;
    for (k = 0; k < 8; ++k) a[k] = 1.0 + k * 1e-3;
    t0 = now();
    for (i = 0; i < n; ++i) for (k = 0; k < 8; ++k) a[k] = b / a[k];
    t = now() - t0; printf("div %.4f\n", 1e9 * t / (8.0 * n));
    for (k = 0; k < 8; ++k) a[k] = 2.0 + k;
    t0 = now();
    for (i = 0; i < n; ++i) for (k = 0; k < 8; ++k) a[k] = sqrt(a[k]) + b;
    t = now() - t0; printf("sqrt %.4f\n", 1e9 * t / (8.0 * n));
    t0 = now();
    for (i = 0; i < n / 10; ++i) for (k = 0; k < 8; ++k) a[k] = atan2(a[k], b) + b;
    t = now() - t0; printf("libm %.4f\n", 1e9 * t / (8.0 * (n / 10)));
    t0 = now();
    for (i = 0; i < n; ++i) for (k = 0; k < 8; ++k) a[k] = a[k] * b + 1e-9;
    t = now() - t0; printf("flop %.4f\n", 1e9 * t / (16.0 * n));
    printf("sink %g\n", a[0] + a[7]);
    return 0;
}
"""


def throughput(flags: list[str]) -> dict[str, float]:
    """ns per operation of each class on this CPU (one thread), compiled with ``flags``."""
    if shutil.which("gcc") is None:
        return {}
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "tp.c"
        src.write_text(_PROG)
        exe = Path(d) / "tp"
        flags = [f for f in flags if f not in ("-shared", "-fPIC", "-fopenmp")]
        subprocess.run(["gcc", *flags, str(src), "-lm", "-o", str(exe)], check=True)
        out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
    res = {}
    for line in out.splitlines():
        key, val = line.split()
        if key != "sink":
            res[key] = float(val)
    return res


def bound(counts: dict[str, float], ns: dict[str, float]) -> dict[str, float]:
    """The roofline estimate (ns per robot-step) from counts and per-op times."""
    divider = counts.get("div", 0) * ns["div"] + counts.get("sqrt", 0) * ns["sqrt"]
    flops = counts.get("flop", 0) * ns["flop"]
    libm = counts.get("libm", 0) * ns["libm"]
    return {
        "divider_ns": round(divider, 1),
        "flops_ns": round(flops, 1),
        "libm_ns": round(libm, 1),
        "lower_bound_ns": round(max(divider, flops) + libm, 1),
    }
