"""Write the C library of one scenario's controller: header, source, harness, vectors, build files.

Entry point: :func:`generate`.  The kernels come from :mod:`.kernels` (translated from the
sympy model), are printed by :mod:`.backends.c.printer`, and composed by the templates in
``shapeverify/codegen/backends/c/templates``; the golden vectors by :mod:`.golden`.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from math import pi as MATH_PI
from pathlib import Path
from typing import Any

from jinja2 import Environment, PackageLoader, StrictUndefined

from .._version import __version__
from ..errors import ScenarioError
from ..laws_as_data import data_form
from ..safety import (
    atomic_copy,
    atomic_write_text,
    c_comment,
    cmake_comment,
    ensure_out_dir,
    markdown_text,
    safe_mkdir,
)
from ..scenario import Scenario
from ..sim.vehicles import unicycle_function
from .backends.c.printer import Precision, print_function, used_math
from .golden import Golden, make_golden
from .kernels import (
    D_MIN,
    R_MIN,
    KernelSet,
    kernels_user,
)

LAW_TITLES = {
    "4.3": "Eq. (4.3): shape navigation with priority-modulated speeds",
    "4.8": "Eq. (4.8): Eq. (4.3) plus vorticity around immobile robots",
    "5.3": "Eq. (5.3): second-order pattern generation with damping",
    "hybrid": "Fig. 4.13: Eq. (4.3) switching once to phi-hat of Eqs. (4.11)-(4.12)",
    "user": "a user law: u = sat(F(q_i) + sum_j P(q_i, q_j)) (shapeverify.user_law)",
}
STEP_TITLES = {"euler": "explicit Euler", "rk4": "classical Runge-Kutta (RK4)"}
_TEMPLATES = Path(__file__).resolve().parent / "backends" / "c" / "templates"


@dataclass
class Generated:
    """What :func:`generate` wrote."""

    out_dir: Path
    name: str
    precision: str
    K: int
    step: str | None
    target: str
    kernelset: KernelSet
    golden: Golden
    files: list[Path] = field(default_factory=list)
    math: list[str] = field(default_factory=list)
    #: the unicycle wrapper's vectors ({"in": 6 inputs, "out": (v, omega, alpha)})
    unicycle: list[dict[str, Any]] = field(default_factory=list)

    @property
    def prefix(self) -> str:
        return self.name.upper()


def c_env() -> Environment:
    """The Jinja environment of the C templates, with the escaping filters for the only
    user text they carry (the scenario's name, in comments): ``c_comment``,
    ``cmake_comment``, ``md_code``, ``shell_word`` (:mod:`shapeverify.safety`)."""
    import shlex

    env = Environment(
        loader=PackageLoader("shapeverify.codegen.backends.c", "templates"),
        undefined=StrictUndefined,
        keep_trailing_newline=True,
        autoescape=False,
    )
    env.filters["c_comment"] = c_comment
    env.filters["cmake_comment"] = cmake_comment
    env.filters["md_code"] = lambda t: markdown_text(c_comment(t)).replace("`", "'")
    env.filters["md"] = markdown_text
    env.filters["shell_word"] = lambda t: shlex.quote(c_comment(t))
    return env


def c_identifier(name: str) -> str:
    """A C identifier for a scenario name (``fig4_9`` → ``fig4_9``, ``my-run`` → ``my_run``)."""
    ident = re.sub(r"[^0-9A-Za-z_]", "_", name).lower()
    if not ident or ident[0].isdigit():
        ident = "sv_" + ident
    return ident


def scenario_params(sc: Scenario) -> dict[str, float]:
    """The runtime parameters of the generated controllers (the fields of ``<name>_params``),
    as the scenario sets them; each law uses the ones it has."""
    c = sc.controller
    out = {
        "t1": float(c.t1),
        "t2": float(c.t2),
        "gain": float(sc.simulation.get("gain", 1.0)),
        "radius": float(sc.robots.radius),
        "p2": float(c.p2),
        "reach": float(sc.robots.influence_range or 4 * float(sc.robots.radius)),
        "c": float(c.c),
        "Delta": float(c.Delta),
    }
    if c.user is not None:  # a user law's own parameters (and saturation) come last
        law = sc.user_law()
        out.update({n: float(v) for n, v in law.params})
        if law.max_speed is not None:
            out["max_speed"] = float(law.max_speed)
    return out


def vehicle_params(sc: Scenario) -> tuple[float, float, float]:
    """(l, v_max, omega_max) of a unicycle scenario: the defaults of ``<name>_vehicle``."""
    v = sc.vehicle
    return (float(v.offset), float(v.v_max), float(v.omega_max))  # type: ignore[arg-type]


def unicycle_cases(sc: Scenario, seed: int, n: int = 48) -> list[dict[str, Any]]:
    """Seeded vectors for the unicycle wrapper with their CasADi (double) outputs: random
    headings and commands up to 3× the limits, plus u = 0 and the axes."""
    import numpy as np

    rng = np.random.default_rng(seed)
    l, vm, wm = vehicle_params(sc)
    f = unicycle_function()
    rows = [(0.0, 0.0, 0.0), (0.0, vm, 0.0), (MATH_PI / 2, 0.0, vm), (-MATH_PI, -vm, 0.0)]
    for _ in range(n - len(rows)):
        scale = 3.0 * max(vm, wm * l)
        ux, uy = (float(x) for x in rng.uniform(-scale, scale, 2))
        rows.append((float(rng.uniform(-MATH_PI, MATH_PI)), ux, uy))
    out = []
    for th, ux, uy in rows:
        v, w, a = (float(x) for x in f(th, ux, uy, l, vm, wm))
        out.append({"in": [th, ux, uy, l, vm, wm], "out": [v, w, a]})
    return out


def _merged_switch(ks: KernelSet) -> bool:
    """Whether a robot's controller runs one neighbour loop for both modes of a switched
    law (Fig. 4.13): its sums after the switch are its sums with φ̂ for φ (``sums_k``
    shared), both field terms are cut alike (factors of the sums, names at the robot) and
    it has no pair, graph or Σ-but-j terms — then the mode only picks φ or φ̂ per robot and
    which field term follows, and the loop, the sums' call and σ₋'s call exist once."""
    o = ks.options
    return bool(
        o.get("user_switch") and o.get("user_sums2_shared") and o.get("user_self2_cut")
        and o.get("user_sums") and o.get("user_factors") and ks.keyed
        and not o.get("user_pair", True) and not o.get("user_wj") and not o.get("user_graph")
    )  # fmt: skip


def kernels_for(sc: Scenario) -> KernelSet:
    """The kernel set of a scenario's controller (parameters defaulting to the scenario's).

    Every law is cut from its data form (:func:`shapeverify.laws_as_data.data_form`): a
    built-in law of the seed is first written as the equivalent user law, so the C of
    Eqs. (4.3), (4.8), (5.3) and Fig. 4.13 is generated from the same composition of model
    terms as the simulators run and the claims are stated over.
    """
    data = data_form(sc)
    b = data.build_boundary()
    return kernels_user(data.user_law(b), radius=scenario_params(data)["radius"])


def generate(
    sc: Scenario,
    out_dir: str | Path,
    *,
    precision: str = "double",
    K: int = 8,
    step: str | None = None,
    target: str = "host",
    seed: int = 20261212,
    name: str | None = None,
    golden: bool = True,
) -> Generated:
    """Write the library of ``sc``'s controller into ``out_dir`` (created if missing);
    ``golden=False`` writes the library alone (no harness, vectors or golden.json)."""
    if precision not in ("float", "double"):
        raise ScenarioError(f"precision must be 'float' or 'double', got {precision!r}")
    if not 1 <= K <= 1024:
        raise ScenarioError(f"--max-neighbors must be between 1 and 1024, got {K}")
    if step not in (None, "euler", "rk4"):
        raise ScenarioError(f"--with-step must be 'euler' or 'rk4', got {step!r}")
    if target not in ("host", "cortex-m4f"):
        raise ScenarioError(f"--target must be 'host' or 'cortex-m4f', got {target!r}")
    ident = c_identifier(name or sc.meta.name)
    seed_law = sc.controller.law
    sc = data_form(sc)  # every law as data: one composition for simulators, C and claims
    ks = kernels_for(sc)
    prec = Precision(precision)
    kernels = [
        print_function(f, f"{ident}_k_{k}", prec, doc=ks.docs.get(k, k))
        for k, f in ks.kernels.items()
    ]
    math = sorted(set().union(*(used_math(k, prec) for k in kernels)))
    # the team integrator's kernels (inside #ifdef …_TEAM_KEYED: never in a robot's build)
    team_kernels = [
        print_function(
            f,
            f"{ident}_k_{k}",
            prec,
            doc=str(ks.options.get(f"team_{k}_doc") or k),
        )
        for k, f in ks.team_kernels.items()
    ]
    gold = make_golden(sc, ks, K, precision, step, seed) if golden else Golden([], precision, seed)
    unicycle = sc.vehicle.model == "unicycle"
    uni_cases = unicycle_cases(sc, seed) if unicycle else []
    if unicycle:
        uk = print_function(
            unicycle_function(), f"{ident}_k_unicycle", prec,
            doc="Sec. 2.1.2: (v, omega) = M(theta)^-1 u / alpha (shapeverify.sim.vehicles)",
        )  # fmt: skip
        math = sorted(set(math) | used_math(uk, prec))
    # absolute: the toolchain runs the built harness from inside the folder
    out = Path(out_dir).resolve()
    if out.exists() and not out.is_dir():
        raise ScenarioError(f"-o {out_dir}: is an existing file; name a folder")
    ensure_out_dir(out)
    safe_mkdir(out / "test")
    env = c_env()
    bits = ("uint32_t", 8) if precision == "float" else ("uint64_t", 16)
    ctx = {
        "name": ident,
        "P": ident.upper(),
        "scenario": sc.meta.name,
        "version": __version__,
        "law": ks.law,
        "law_title": LAW_TITLES[seed_law]
        + ("" if seed_law == "user" else ", as its data form (shapeverify.laws_as_data)"),
        "precision": precision,
        "real": prec.ctype,
        "K": K,
        "order": ks.order,
        "R0": float(sc.build_workspace().R0),
        "center": [float(c) for c in sc.build_boundary().center],
        "d_min": prec.literal(D_MIN),
        "r_min": prec.literal(R_MIN),
        "params": ks.params,
        "param_defaults": ", ".join(prec.literal(p.default) for p in ks.params),
        "step": step,
        "step_title": STEP_TITLES.get(step or "", ""),
        "step_doc": "Eq. (4.1): dq/dt = u; vx, vy receive u at the start of the step"
        if ks.order == 1
        else "Eq. (5.1): dq/dt = v, dv/dt = u",
        "kernels": kernels,
        "team_kernels": team_kernels,
        "kernel_docs": ks.docs,
        "zero": prec.literal(0.0),
        "one": prec.literal(1.0),
        "unicycle": unicycle,
        "unicycle_kernel": uk if unicycle else "",
        "vehicle_defaults": ", ".join(
            prec.literal(x) for x in (vehicle_params(sc) if unicycle else ())
        ),
        "uni_cases": [[prec.literal(x) for x in c["in"]] for c in uni_cases],
        "half": prec.literal(0.5),
        "sqrt": prec.fn("sqrt"),
        "two": prec.literal(2.0),
        "six": prec.literal(6.0),
        "user_params": list(ks.options.get("user_params") or []),  # type: ignore[call-overload]
        "user_own": list(ks.options.get("user_own") or []),  # type: ignore[call-overload]
        "user_factors": int(ks.options.get("user_factors") or 0),  # type: ignore[call-overload]
        "user_own_in_field": bool(ks.options.get("user_own_in_field")),
        "user_sums": list(ks.options.get("user_sums") or []),  # type: ignore[call-overload]
        "user_pair": bool(ks.options.get("user_pair", True)),
        "user_wj": list(ks.options.get("user_wj") or []),  # type: ignore[call-overload]
        "user_graph": bool(ks.options.get("user_graph")),
        "user_switch": bool(ks.options.get("user_switch")),
        "user_sums2": list(ks.options.get("user_sums2") or []),  # type: ignore[call-overload]
        "user_sums2_shared": bool(ks.options.get("user_sums2_shared")),
        "user_self2_cut": bool(ks.options.get("user_self2_cut")),
        "user_own2": list(ks.options.get("user_own2") or []),  # type: ignore[call-overload]
        "merged_switch": _merged_switch(ks),
        "switching": ks.switching,
        "keyed_entry": ks.keyed,
        "saturated": bool(ks.options.get("saturated")),
        "math": math,
        "bits_type": bits[0],
        "hex_digits": bits[1],
        "n_cases": len(gold.cases),
        "cases": gold.c_rows(prec, K),
    }
    files = {
        f"{ident}.h": "controller.h.j2",
        f"{ident}.c": "controller.c.j2",
        f"test/{ident}_harness.c": "harness.c.j2",
        f"test/{ident}_vectors.h": "vectors.h.j2",
        f"test/{ident}_vectors.c": "vectors.c.j2",
        "test/footprint_main.c": "footprint_main.c.j2",
        "CMakeLists.txt": "CMakeLists.txt.j2",
        "README.md": "README.md.j2",
    }
    written: list[Path] = []
    if unicycle:
        files[f"test/{ident}_unicycle_test.c"] = "unicycle_test.c.j2"
    if not golden:
        files = {k: v for k, v in files.items() if not k.startswith("test/")}
    for rel, tpl in files.items():
        text = env.get_template(tpl).render(**ctx)
        path = out / rel
        atomic_write_text(path, text)
        written.append(path)
    safe_mkdir(out / "target")
    for fname in ("startup_mps2.c", "mps2_an386.ld", "toolchain-cortex-m4f.cmake"):
        atomic_copy(_TEMPLATES / fname, out / "target" / fname)
        written.append(out / "target" / fname)
    meta = {
        "generator": f"shapeverify {__version__}",
        "scenario": sc.meta.name,
        "name": ident,
        "law": ks.law,
        "seed_law": seed_law,
        "precision": precision,
        "K": K,
        "step": step,
        "target": target,
        "seed": seed,
        "options": {k: v for k, v in ks.options.items()},
        "math": math,
        "saturation": {"D_MIN": D_MIN, "R_MIN": R_MIN},
    }
    if golden:
        atomic_write_text(
            out / "golden.json",
            json.dumps({"meta": meta, **gold.to_json(), "unicycle": uni_cases}, indent=1),
        )
        written.append(out / "golden.json")
    return Generated(out, ident, precision, K, step, target, ks, gold, written, math, uni_cases)
