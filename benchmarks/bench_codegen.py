"""Benchmark: the generated C controller on the host and its Cortex-M4F footprint.

Host, in one run, nanoseconds per evaluation of one robot's Eq. (4.3) controller (scenario
fig4_9, K = 8 neighbours, all valid), medians over repeats:

* the generated C (gcc -O2, double and float), timed inside C over a batch of states;
* CasADi's own evaluation of the same composed kernels from Python, one call per robot
  (``Function.__call__``) and batched (``Function.map``, per robot);
* a vectorised NumPy evaluation of the same law (φ, ∇φ, ∇×ψ lambdified from the sympy
  model, sums with masks), per robot over the batch.

Cortex-M4F (arm-none-eabi-gcc -Os, newlib-nano, --gc-sections), float32: flash, RAM and
worst stack of the controller alone (difference to an empty program) for fig4_9 at
K = 8, 32, 64, the double-precision helpers found in the disassembly, and the other laws
at K = 8.  Targets of the issue: ≤ 2,300 B flash, ≤ 100 B stack, no ``__aeabi_d*`` for
Eq. (4.3) at K = 8; flash sublinear in K.  Anchors measured by the issue's author: CasADi's
raw C 5,788 B, SymForce 2,304 B, SymPy 2,392 B.

Writes ``benchmarks/results/codegen.json``.  Run: ``python benchmarks/bench_codegen.py``.
"""

from __future__ import annotations

import argparse
import json
import platform
import re
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
import sympy as sp

from shapeverify import __version__
from shapeverify.codegen.backends.c import toolchain as tc
from shapeverify.codegen.emit import generate
from shapeverify.model.boundaries import X, Y
from shapeverify.model.navigation import ShapeModel
from shapeverify.scenario import load_scenario, resolve_scenario

SEED = 20261212
BENCH_C = r"""
#define _POSIX_C_SOURCE 199309L
#include "{name}.h"
#include <stdio.h>
#include <time.h>
#define M {M}
static {name}_state S[M];
static {name}_neighbor NB[M][{P}_MAX_NEIGHBORS];
int main(void)
{{
    {name}_params p = {P}_PARAMS_DEFAULT;
    volatile {name}_real sink = 0;
    int i, k, rep;
    unsigned int seed = 12345u;
    for (i = 0; i < M; ++i) {{
        seed = seed * 1103515245u + 12345u;
        S[i].x = ({name}_real)((double)(seed % 4000u) / 100.0 - 20.0);
        seed = seed * 1103515245u + 12345u;
        S[i].y = ({name}_real)((double)(seed % 4000u) / 100.0 - 20.0) + ({name}_real)25;
        S[i].vx = S[i].vy = 0;
        for (k = 0; k < {P}_MAX_NEIGHBORS; ++k) {{
            seed = seed * 1103515245u + 12345u;
            {name}_real rk = ({name}_real)(2.05 + (double)k * 0.25);
            NB[i][k].x = S[i].x + rk * (({name}_real)(seed % 3u) - 1);
            seed = seed * 1103515245u + 12345u;
            NB[i][k].y = S[i].y + rk * (({name}_real)(seed % 3u) - 1);
            NB[i][k].radius = 1;
            NB[i][k].flags = {P}_NB_VALID;
        }}
    }}
    for (rep = 0; rep < {R}; ++rep) {{
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (i = 0; i < M; ++i) {{
            {name}_real u[2];
            {name}_control(&p, &S[i], NB[i], {P}_MAX_NEIGHBORS, u);
            sink = sink + u[0];
        }}
        clock_gettime(CLOCK_MONOTONIC, &t1);
        printf("%.3f\n", ((double)(t1.tv_sec - t0.tv_sec) * 1e9
                          + (double)(t1.tv_nsec - t0.tv_nsec)) / M);
    }}
    return 0;
}}
"""


def c_ns(g, M: int, repeats: int) -> float:
    src = g.out_dir / "bench_main.c"
    src.write_text(BENCH_C.format(name=g.name, P=g.prefix, M=M, R=repeats))
    exe = g.out_dir / "bench_host"
    subprocess.run(
        ["gcc", "-std=c99", "-O2", "-I.", f"{g.name}.c", "bench_main.c", "-lm", "-o", exe.name],
        cwd=g.out_dir,
        check=True,
    )
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    return statistics.median(float(v) for v in out)


#: the anchors' states, generated in C exactly as the shapeverify harness (BENCH_C) does:
#: the same LCG, positions and neighbour rings (S's velocity columns stay static zeros)
STATES_C = r"""    for (i = 0; i < M; ++i) { /* the same states as the shapeverify harness */
        seed = seed * 1103515245u + 12345u;
        S[i][0] = (double)(seed % 4000u) / 100.0 - 20.0;
        seed = seed * 1103515245u + 12345u;
        S[i][1] = (double)(seed % 4000u) / 100.0 - 20.0 + 25;
        for (k = 0; k < K; ++k) {
            double rk = 2.05 + (double)k * 0.25;
            seed = seed * 1103515245u + 12345u;
            QX[i][k] = S[i][0] + rk * ((double)(seed % 3u) - 1);
            seed = seed * 1103515245u + 12345u;
            QY[i][k] = S[i][1] + rk * ((double)(seed % 3u) - 1);
        }
    }"""

CASADI_C = r"""
#define _POSIX_C_SOURCE 199309L
#include "cas_law.h"
#include <stdio.h>
#include <time.h>
#define M {M}
#define K {K}
static casadi_real S[M][4], QX[M][K], QY[M][K];
int main(void)
{{
    static const casadi_real P[] = {{ {params} }};
    casadi_real R[K], F[K], u[2];
    const casadi_real *arg[{sz_arg}];
    casadi_real *res[{sz_res}];
    casadi_int iw[{sz_iw} + 1];
    casadi_real w[{sz_w} + 1];
    volatile casadi_real sink = 0;
    int i, k, rep;
    unsigned int seed = 12345u;
    for (k = 0; k < K; ++k) {{ R[k] = 1; F[k] = 1; }}
{states}
    for (rep = 0; rep < {R}; ++rep) {{
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (i = 0; i < M; ++i) {{
            arg[0] = S[i]; arg[1] = QX[i]; arg[2] = QY[i]; arg[3] = R; arg[4] = F; arg[5] = P;
            res[0] = u;
            {fname}(arg, res, iw, w, 0);
            sink = sink + u[0];
        }}
        clock_gettime(CLOCK_MONOTONIC, &t1);
        printf("%.3f\n", ((double)(t1.tv_sec - t0.tv_sec) * 1e9
                          + (double)(t1.tv_nsec - t0.tv_nsec)) / M);
    }}
    return 0;
}}
"""


def casadi_codegen_ns(ks, K: int, M: int, repeats: int, work: Path) -> dict:  # type: ignore[no-untyped-def]
    """The honest CasADi anchor: the same law (the kernels composed by
    ``KernelSet.reference``, saturations included) through CasADi's own CodeGenerator,
    compiled with the same compiler and flags as ours, timed on the same states."""
    import casadi as ca

    f = ks.reference(K)
    work.mkdir(parents=True, exist_ok=True)
    cg = ca.CodeGenerator("cas_law.c", {"with_header": True})
    cg.add(f)
    cg.generate(str(work) + "/")
    params = ", ".join(repr(float(p.default)) for p in ks.params)
    (work / "cas_main.c").write_text(
        CASADI_C.format(M=M, K=K, R=repeats, params=params, fname=f.name(), states=STATES_C,
                        sz_arg=f.sz_arg(), sz_res=f.sz_res(), sz_iw=f.sz_iw(), sz_w=f.sz_w())
    )  # fmt: skip
    subprocess.run(
        ["gcc", "-std=c99", "-O2", "-I.", "cas_law.c", "cas_main.c", "-lm", "-o", "cas_bench"],
        cwd=work,
        check=True,
        capture_output=True,
    )
    out = subprocess.run([str(work / "cas_bench")], capture_output=True, text=True, check=True)
    ns = statistics.median(float(v) for v in out.stdout.split())
    return {"casadi_codegen_ns": round(ns, 1), "casadi_codegen_instructions": f.n_instructions()}


SYMPY_C = r"""
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif
#include <stdio.h>
#include <time.h>
#define M {M}
#define K {K}
static double S[M][2], QX[M][K], QY[M][K];
static void sym_law(const double *q, const double *qx, const double *qy, double *u)
{{
{body}
}}
int main(void)
{{
    volatile double sink = 0;
    int i, k, rep;
    unsigned int seed = 12345u;
{states}
    for (rep = 0; rep < {R}; ++rep) {{
        struct timespec t0, t1;
        double u[2];
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (i = 0; i < M; ++i) {{
            sym_law(S[i], QX[i], QY[i], u);
            sink = sink + u[0];
        }}
        clock_gettime(CLOCK_MONOTONIC, &t1);
        printf("%.3f\n", ((double)(t1.tv_sec - t0.tv_sec) * 1e9
                          + (double)(t1.tv_nsec - t0.tv_nsec)) / M);
    }}
    return 0;
}}
"""


def sympy_cse_ns(sc, ks, K: int, M: int, repeats: int, work: Path) -> dict:  # type: ignore[no-untyped-def]
    """The other anchor of issue #21: the same Eq. (4.3) law written from the sympy model
    as a competent SymPy user would print it — one expression per output over K
    neighbours, ``sympy.cse`` and integer powers expanded to products, θ by atan2, the
    priority sums as Piecewise — but without our saturations (projection into W, the
    centre disk, d_ij ≥ 10⁻³), compiled and timed like ours on the same states."""
    from sympy.codegen.rewriting import create_expand_pow_optimization, optimize

    from shapeverify.model.navigation import sigma_minus
    from shapeverify.model.pair_terms import RI, RJ, XI, XJ, YI, YJ, pair_term

    c = sc.controller
    prm = {p.name: float(p.default) for p in ks.params}
    b, ws = sc.build_boundary(), sc.build_workspace()
    m = ShapeModel(b, ws)
    X, Y = sp.symbols("x y", real=True)
    cx, cy = (float(v) for v in b.center)
    qi = sp.symbols("q0 q1", real=True)
    Q = [sp.symbols(f"qx{k} qy{k}", real=True) for k in range(K)]

    def at(e, x, y):  # type: ignore[no-untyped-def]
        return e.subs({X: x, Y: y}, simultaneous=True)

    phi_i = at(m.phi, *qi)
    th_i = sp.atan2(qi[1] - cy, qi[0] - cx)
    N, T = sp.Integer(0), sp.Integer(0)
    r = sp.Float(prm.get("radius", 1.0))
    for qx, qy in Q:
        term = pair_term(c.p1).subs({XI: qi[0], YI: qi[1], XJ: qx, YJ: qy, RI: r, RJ: 1})
        N += sp.Piecewise((term, at(m.phi, qx, qy) < phi_i), (0, True))
        # j ahead of i: (θ_j − θ_i) mod 2π ∈ (0, π), i.e. sin(θ_j − θ_i) > 0
        T += sp.Piecewise((term, sp.sin(sp.atan2(qy - cy, qx - cx) - th_i) > 0), (0, True))
    corr = c.sigma == "corrected"
    fN = sigma_minus(N, prm["t1"], prm["t2"], corrected=corr)
    gT = sigma_minus(T, prm["t1"], prm["t2"], corrected=corr)
    g = [at(e, *qi) for e in m.grad_phi()]
    cp_ = [at(e, *qi) for e in m.curl_psi()]
    u = [-prm["k"] * (g[k] * fN + cp_[k] * gT) for k in range(2)]
    expand = create_expand_pow_optimization(6)
    repl, red = sp.cse(u)

    def expanded(e):  # type: ignore[no-untyped-def]
        try:  # x**k → x*x*…*x (up to k = 6); comparisons are left as they are
            return optimize(e, [expand])
        except TypeError:
            return e

    repl = [(s, expanded(e)) for s, e in repl]
    red = [expanded(e) for e in red]
    names = {qi[0]: "q[0]", qi[1]: "q[1]"}
    for k, (qx, qy) in enumerate(Q):
        names[qx], names[qy] = f"qx[{k}]", f"qy[{k}]"
    lines = [f"    const double {sym} = {sp.ccode(e)};" for sym, e in repl]
    lines += [f"    u[{k}] = {sp.ccode(e)};" for k, e in enumerate(red)]
    body = "\n".join(lines)
    for nm, rep in names.items():
        body = re.sub(rf"\b{nm}\b", rep, body)
    divs, sqrts = body.count("/"), body.count("sqrt(")
    work.mkdir(parents=True, exist_ok=True)
    text = SYMPY_C.format(M=M, K=K, R=repeats, body=body, states=STATES_C)
    (work / "sym_main.c").write_text(text)
    subprocess.run(
        ["gcc", "-std=c99", "-O2", "sym_main.c", "-lm", "-o", "sym_bench"],
        cwd=work,
        check=True,
        capture_output=True,
    )
    out = subprocess.run([str(work / "sym_bench")], capture_output=True, text=True, check=True)
    ns = statistics.median(float(v) for v in out.stdout.split())
    return {"sympy_cse_ns": round(ns, 1), "sympy_cse_divisions": divs, "sympy_cse_sqrts": sqrts}


def batch(M: int, K: int, seed: int) -> tuple[np.ndarray, ...]:
    """M robots with K neighbours each at distance 2.05–4 (no overlap: radius 1)."""
    rng = np.random.default_rng(seed)
    q = np.c_[rng.uniform(-20, 20, M), rng.uniform(5, 45, M)]
    ang, dist = rng.uniform(0, 2 * np.pi, (M, K)), rng.uniform(2.05, 4.0, (M, K))
    return q, q[:, :1] + dist * np.cos(ang), q[:, 1:] + dist * np.sin(ang)


def numpy_law(sc):
    """Eq. (4.3) vectorised over robots (rows) and neighbour slots (columns)."""
    m = ShapeModel(sc.build_boundary(), sc.build_workspace())
    phi = sp.lambdify((X, Y), m.phi, "numpy")
    gphi = sp.lambdify((X, Y), list(m.grad_phi()), "numpy")
    cpsi = sp.lambdify((X, Y), list(m.curl_psi()), "numpy")
    c = sc.controller
    t1, t2 = float(c.t1), float(c.t2)
    gain = float(sc.simulation.get("gain", 1.0))
    r = float(sc.robots.radius)
    shift = t2 if c.sigma == "corrected" else -t2

    def law(q: np.ndarray, Qx: np.ndarray, Qy: np.ndarray) -> np.ndarray:
        x, y = q[:, 0], q[:, 1]
        pi, pj = phi(x, y), phi(Qx, Qy)
        d = np.hypot(Qx - x[:, None], Qy - y[:, None]) - 2 * r
        term = -1.0 / d**c.p1
        ahead = (x[:, None] * Qy - y[:, None] * Qx) > 0  # circular order, centre (0, 0)
        N = np.where(pj < pi[:, None], term, 0).sum(axis=1)
        T = np.where(ahead, term, 0).sum(axis=1)
        fN = 1 / (1 + np.exp(-t1 * (N + shift)))
        gT = 1 / (1 + np.exp(-t1 * (T + shift)))
        gx, gy = gphi(x, y)
        cx, cy = cpsi(x, y)
        return gain * np.c_[-gx * fN - cx * gT, -gy * fN - cy * gT]

    return law


#: interleaved rounds of ours and the two C anchors behind the reported ratios
ROUNDS = 7


def host(sc, M: int, repeats: int) -> dict:
    K = 8
    work = Path(tempfile.mkdtemp(prefix="svbench_"))
    res: dict = {"K": K, "batch": M}
    for prec in ("double", "float"):
        g = generate(sc, work / prec, precision=prec, K=K, seed=SEED)
        res[f"c_{prec}_ns"] = round(c_ns(g, M, repeats), 1)
    ks = g.kernelset
    ref = ks.reference(K)
    q, Qx, Qy = batch(M, K, SEED)
    p = np.array([prm.default for prm in ks.params])
    ones, flags = np.ones(K), np.ones(K)
    n_single = min(M, 400)
    t_single = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(n_single):
            ref(np.r_[q[i], 0, 0], Qx[i], Qy[i], ones, flags, p)
        t_single.append((time.perf_counter() - t0) / n_single * 1e9)
    F = ref.map(M)
    S = np.c_[q, np.zeros((M, 2))].T
    args = (S, Qx.T, Qy.T, np.ones((K, M)), np.ones((K, M)), np.repeat(p[:, None], M, axis=1))
    t_map = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        U = np.asarray(F(*args)).T
        t_map.append((time.perf_counter() - t0) / M * 1e9)
    law = numpy_law(sc)
    t_np = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        Un = law(q, Qx, Qy)
        t_np.append((time.perf_counter() - t0) / M * 1e9)
    ok = np.isfinite(U).all(axis=1) & np.isfinite(Un).all(axis=1)
    scale = np.maximum(np.abs(Un[ok]).max(axis=1)[:, None], 1e-12)
    agree = float(np.max(np.abs(U[ok] - Un[ok]) / scale))
    res.update(
        {
            "casadi_call_ns": round(statistics.median(t_single), 1),
            "casadi_map_ns": round(statistics.median(t_map), 1),
            "numpy_vectorised_ns": round(statistics.median(t_np), 1),
            "numpy_vs_casadi_max_rel_diff": agree,
        }
    )
    res.update(casadi_codegen_ns(ks, K, M, repeats, work / "casadi_codegen"))
    res.update(sympy_cse_ns(sc, ks, K, M, repeats, work / "sympy_cse"))
    # the ratios from interleaved rounds of the three built programs (ours, CasADi's
    # CodeGenerator, SymPy-cse), so that a change of the machine's load between the
    # measurements above moves all three: the median ratio of ROUNDS rounds is reported
    exes = {
        "c_double": work / "double" / "bench_host",
        "casadi_codegen": work / "casadi_codegen" / "cas_bench",
        "sympy_cse": work / "sympy_cse" / "sym_bench",
    }
    rounds: dict[str, list[float]] = {k: [] for k in exes}
    for _ in range(ROUNDS):
        for k, exe in exes.items():
            out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout
            rounds[k].append(statistics.median(float(v) for v in out.split()))
    res["interleaved_rounds_ns"] = {k: [round(v, 1) for v in r] for k, r in rounds.items()}
    for other in ("sympy_cse", "casadi_codegen"):
        ratios = [a / b for a, b in zip(rounds["c_double"], rounds[other], strict=True)]
        res[f"ratio_c_double_over_{other}"] = round(statistics.median(ratios), 2)
        res[f"ratio_c_double_over_{other}_range"] = [round(min(ratios), 2), round(max(ratios), 2)]
    res["ratio_casadi_call_over_c_double"] = round(res["casadi_call_ns"] / res["c_double_ns"], 1)
    res["ratio_numpy_over_c_double"] = round(res["numpy_vectorised_ns"] / res["c_double_ns"], 1)
    return res


def m4f(names: list[str]) -> dict:
    """Footprints of the shipped scenarios' controllers (each cut from its law's data form,
    :func:`shapeverify.laws_as_data.data_form`, as every generated controller is)."""
    work = Path(tempfile.mkdtemp(prefix="svbench_m4f_"))
    rows = []
    todo = [(n, load_scenario(resolve_scenario(n))) for n in names]
    for name, sc in todo:
        for K in (8, 32, 64) if name == "fig4_9" else (8,):
            g = generate(sc, work / f"{name}_{K}", precision="float", K=K, seed=SEED)
            fp = tc.footprint(g)
            rows.append(
                {
                    "scenario": name,
                    "law": g.kernelset.law,
                    "K": K,
                    "flash": fp["flash"],
                    "ram": fp["ram"],
                    "stack": fp["stack"],
                    "stack_chain": fp["stack_chain"],
                    "double_calls": fp["double_calls"],
                    "math": g.math,
                }
            )
            print(rows[-1], flush=True)
    return {"rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "results" / "codegen.json")
    a = ap.parse_args()
    sc = load_scenario(resolve_scenario("fig4_9"))
    h = host(sc, a.batch, a.repeats)
    # issue #21's host targets, on the median ratios of the interleaved rounds
    h["targets"] = {"over_sympy_cse_max": 1.0, "over_casadi_codegen_max": 0.5}
    h["meets_targets"] = {
        "over_sympy_cse": h["ratio_c_double_over_sympy_cse"] <= 1.0,
        "over_casadi_codegen": h["ratio_c_double_over_casadi_codegen"] <= 0.5,
    }
    print(h, flush=True)
    out: dict = {
        "benchmark": "codegen",
        "shapeverify": __version__,
        "machine": platform.platform(),
        "seed": SEED,
        "host": h,
    }
    if tc.have(tc.ARM_GCC):
        fp = m4f(["fig4_9", "fig4_8", "fig4_10", "fig4_14", "fig5_3_iv", "fig5_4a"])
        r8 = next(r for r in fp["rows"] if r["scenario"] == "fig4_9" and r["K"] == 8)
        flash_k = {r["K"]: r["flash"] for r in fp["rows"] if r["scenario"] == "fig4_9"}
        fp["targets"] = {"flash_max": 2300, "stack_max": 100, "double_calls": 0}
        fp["meets_targets"] = {
            "flash": r8["flash"] <= 2300,
            "stack": r8["stack"] <= 100,
            "no_double_calls": not r8["double_calls"],
            "flash_sublinear_in_K": flash_k[64] <= flash_k[8] * 1.1,
        }
        # not measured by this script: the flash of other generators as an earlier session
        # measured them by hand, kept for reference under a name that says so
        fp["anchors_flash_not_remeasured"] = {"casadi_raw": 5788, "symforce": 2304, "sympy": 2392}
        out["cortex_m4f"] = fp
    else:
        out["cortex_m4f"] = {"skipped": f"arm-none-eabi-gcc missing: {tc.INSTALL_HINT}"}
    a.out.parent.mkdir(parents=True, exist_ok=True)
    a.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
