"""Same input, same answer (#17): verdicts, certificates and counterexamples of a part of
the ledger are identical with the machine idle and with two CPU-burning processes
running, and identical for one and for two parallel jobs.  Budgets count work; the only
wall-clock limit is the outer guard, which these claims never come near."""

from __future__ import annotations

import multiprocessing as mp
import time
from pathlib import Path
from typing import Any

import pytest

from shapeverify.engine import verify_all
from shapeverify.proofs import ledger

ROOT = Path(__file__).resolve().parents[1]

SEED = 20261212
#: rewriting, split rewriting, sign, limit, PSD certificate, packing, branch-and-bound
#: (incl. 5,031 boxes), refutations by search and by branch-and-bound
IDS = [
    "4.3.4/Vdot/N=2",
    "4.2.2/grad-phi-perp-curl-psi/star",
    "4.3.4/Vdot-nonpositive",
    "2.2/path-loss-far",
    "2.2/path-loss-far/corrected",
    "5.2.2/convex/5.5",
    "4.2.1/assumption-1/fig4_10",
    "5.2.1/assumption-1/fig5_3",
    "4.5/phi-hat-minima/robot-polar",
    "4.2.1/assumption-3/star4",
    "5.3.3/hessian-P-near-boundary/5.5",
    "5.3.2/Edot/N=2",
]


def _burn(stop: Any) -> None:
    x = 0.0
    while not stop.is_set():
        for _ in range(100_000):
            x = x * 1.0000001 + 1.0


def _fingerprint(results: list) -> list[tuple]:
    """What must not change: verdict, the derivation's steps and certificate tree (minus
    timings), the counterexample's point, functions and value."""
    out = []
    for r in results:
        d = r.derivation
        cert = None
        if d is not None and "certificate" in d.replay:
            cert = {k: v for k, v in d.replay["certificate"].items() if k != "seconds"}
        cex = r.counterexample
        out.append(
            (
                r.claim.id,
                r.verdict.value,
                None if d is None else [(s.op, s.fingerprint) for s in d.steps],
                repr(cert),
                None if cex is None else (cex.point, cex.functions, cex.value),
            )
        )
    return out


@pytest.fixture(scope="module")
def claims() -> list:
    by = {c.id: c for c in ledger.all_claims()}
    return [by[i] for i in IDS]


def test_verdicts_and_certificates_do_not_depend_on_load(claims: list) -> None:
    quiet = _fingerprint(verify_all(claims, seed=SEED))
    ctx = mp.get_context("fork")
    stop = ctx.Event()
    burners = [ctx.Process(target=_burn, args=(stop,), daemon=True) for _ in range(2)]
    for p in burners:
        p.start()
    try:
        time.sleep(0.2)
        loaded = _fingerprint(verify_all(claims, seed=SEED))
    finally:
        stop.set()
        for p in burners:
            p.join(5)
    assert loaded == quiet
    assert {v for _, v, *_ in quiet} == {"PROVED", "REFUTED"}


def test_parallel_jobs_give_the_same_results(claims: list) -> None:
    one = _fingerprint(verify_all(claims[:6], seed=SEED, jobs=1))
    two = _fingerprint(verify_all(claims[:6], seed=SEED, jobs=2))
    assert one == two


def test_derivation_fingerprints_do_not_depend_on_the_hash_seed() -> None:
    """sympy's Dummy symbols (bound variables of Subs/Derivative) are numbered from a random
    start per process; the fingerprints of a derivation must not be."""
    import os
    import subprocess
    import sys

    code = (
        "from shapeverify.proofs import ledger\n"
        "from shapeverify.engine import verify_all\n"
        "ids = ('5.2.2/grad-antisymmetric/generic/x', '5.3.3/pair-hessian/00-22')\n"
        "cl = [c for c in ledger.all_claims() if c.id in ids]\n"
        "for r in verify_all(cl, seed=20261212):\n"
        "    print(r.claim.id, [s.fingerprint for s in r.derivation.steps])\n"
    )
    outs = []
    for h in ("1", "2"):
        env = dict(os.environ, PYTHONHASHSEED=h)
        run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                             text=True, timeout=600, cwd=ROOT)  # fmt: skip
        assert run.returncode == 0, run.stderr[-1500:]
        outs.append(run.stdout)
    assert outs[0] == outs[1] and outs[0].count("[") == 2
