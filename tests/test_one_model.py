"""One model (#19): the proofs and the library use the model's formulas, never retyped copies.

* No proof module and no library module outside ``shapeverify/model/`` writes the seed's
  star curve, β0 = R0² − ‖q‖², β_j of Eq. (4.8), g_ij of Eqs. (5.4)–(5.5) or
  ρ = ‖q_i − q_j‖ itself (a source scan for the retyped forms found before).
* The region claims' curves and polar forms are structurally the model's expressions.
* The model's polar star is the zero set of the model's γ.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from shapeverify.model import boundaries as bd
from shapeverify.model.pair_terms import beta_of, potential
from shapeverify.proofs import ledger

PROOFS = Path(__file__).resolve().parents[1] / "proofs"

#: retyped forms of model formulas (each was in proofs/ before the model owned it)
RETYPED = {
    "star curve r = 20 + cos(c0 θ)": r"20\s*\+\s*(sp|np)\.cos\(",
    "star derivatives by hand": r"-\s*c0\s*\*\s*np\.sin\(",
    "β0 = R0² − x² − y²": r"R0\s*\*\*\s*2\s*-\s*x",
    "β0 of R0 = 50": r"2500\s*-\s*(x\s*\*\*|r2)",
    "β_j = d/√(d² + β0)": r"dij\s*/\s*sp\.sqrt\(",
    "g_ij of (5.4)/(5.5)": r"1\s*/\s*\(?(Delta\s*-\s*r|r)\)?\s*\*\*\s*k",
    "ρ = ‖q_i − q_j‖ / d_ij": r"sp\.sqrt\(\(X[IJ]\s*-\s*X[IJ]\)\s*\*\*\s*2",
}

#: the library outside the model (the model's own modules write the formulas once)
LIBRARY = Path(__file__).resolve().parents[1] / "shapeverify"


@pytest.mark.parametrize("what", sorted(RETYPED))
def test_proof_modules_do_not_retype_model_formulas(what: str) -> None:
    pat = re.compile(RETYPED[what])
    hits = []
    lib = [f for f in LIBRARY.rglob("*.py") if "model" not in f.relative_to(LIBRARY).parts]
    for f in sorted([*PROOFS.glob("*.py"), *lib]):
        for n, line in enumerate(f.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if pat.search(code) and not code.lstrip().startswith(('"', "'")):
                hits.append(f"{f.name}:{n}: {line.strip()}")
    assert not hits, f"{what} retyped (use shapeverify.model): {hits}"


def _claims() -> dict:
    return {c.id: c for c in ledger.all_claims()}


def test_region_claims_use_the_models_star() -> None:
    by = _claims()
    t = sp.Symbol("t", real=True)
    for lobes, scen in ((5, "fig4_8"), (6, "fig4_9"), (4, "fig4_10")):
        c = by[f"4.2.1/assumption-1/{scen}"]
        r = bd.star_radius(c.var, c0=lobes)
        assert c.curve == (r * sp.cos(c.var), r * sp.sin(c.var))
    rr = sp.Symbol("r", positive=True)
    for lobes in (4, 5, 6):
        polar = by[f"4.2.2/critical-points/star{lobes}"].expr
        assert polar == 2 * rr * (bd.beta0_of(50, 0, 0) - rr * bd.star_radius(t, c0=lobes))


def test_obstacle_and_potential_claims_use_the_controllers_model() -> None:
    from shapeverify.proofs.ch5_potentials import g54, g55

    r = sp.Symbol("r", positive=True)
    assert g54(r) == potential("5.4", 4, r) and g55(r) == potential("5.5", 4, r)
    d, b = sp.symbols("d b", positive=True)
    assert beta_of(d, b) == d / sp.sqrt(d**2 + b)


@pytest.mark.parametrize("lobes", [4, 5, 6])
def test_the_polar_star_is_the_zero_set_of_gamma(lobes: int) -> None:
    th = sp.Symbol("theta", real=True)
    r = sp.lambdify(th, bd.star_radius(th, c0=lobes), "numpy")
    g = sp.lambdify((bd.X, bd.Y), bd.star(c0=lobes).gamma, "numpy")
    ts = np.linspace(-np.pi + 1e-3, np.pi - 1e-3, 97)
    vals = g(r(ts) * np.cos(ts), r(ts) * np.sin(ts))
    assert np.max(np.abs(vals)) < 1e-12
