"""The "c" simulation backend: the generated C controller (:mod:`shapeverify.codegen`)
driven by a generated team integrator (``codegen/backends/c/templates/team.c.j2``),
compiled once per scenario with gcc (OpenMP over robots) and called through ctypes.

Same integration scheme as :func:`shapeverify.sim.simulate.simulate` (RK4, neighbours — the K
nearest within the influence range plus twice the radius — from the start of each step,
a step ending in contact retried with h/2 up to 12 times, then reported), on the same
model: the C kernels are translated from the sympy model like the CasADi functions, with
the saturations of :mod:`shapeverify.codegen.kernels` (inactive in normal operation).
Eqs. (4.3) and (4.8) (immobile robots flagged to their neighbours), the second-order
Eq. (5.3) (graph neighbours out of sensing range get attraction-only slots), the hybrid
controller of Fig. 4.13 and user laws (their own generated controller; neighbours within
the influence or sensing range centre to centre, as :class:`shapeverify.sim.teams.TeamUser`),
with boundary schedules (one compiled library per boundary).

Size: the c backend's cache (keyed, verified, private), its build and its ctypes team
wrapper are one lifecycle.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import math
import os
import shutil
import subprocess
import tempfile
import time
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
import sympy as sp

from .._version import __version__
from ..errors import ScenarioError, ShapeverifyError
from ..laws_as_data import data_form
from ..safety import atomic_write_text, private_dir
from ..scenario import Scenario
from ..scenario import horizon as run_horizon
from ..user_law import describe
from .team import (
    SimResult,
    assumption_warnings,
    check_start,
    energy_function,
    graph_slots,
    min_gap,
)

# libgomp reads these when it starts: passive waiting (no spinning cores between parallel
# regions — with other work on the machine active spin-waiting made runs 10-20× slower),
# after a short spin of 1000 iterations (a few µs; libgomp's own count when threads
# outnumber cores): a step has ~17 barriers, and waking a sleeping thread through the
# kernel at each cost 1/3 of the throughput at N = 10⁴ (2.0 against 3.1·10⁶ robot-steps/s
# on 2 idle cores; benchmarks/bench_threads.py measures it under load as well)
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("GOMP_SPINCOUNT", "1000")

_LIBS: dict[str, Any] = {}

#: the least team size that runs the team integrator's loops in parallel (measured with
#: benchmarks/bench_threads.py on 2 cores: two threads are 0.95× one at N = 10³ and 1.5× at
#: N = 10⁴ idle; with passive waiting a parallel region costs tens of µs, so small teams
#: lose up to 25× with two threads)
PAR_MIN = 4000


def threads_for(requested: int | None = None) -> int:
    """Threads for the c backend: ``requested`` if given (≥ 1), else the cores this process
    may use minus the load of *other* work (the 1-minute load average less the one core
    this process keeps busy itself), at least 1.  Results do not depend on it."""
    if requested is not None:
        if requested < 1:
            raise ShapeverifyError(f"--threads must be ≥ 1, got {requested}")
        return requested
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        cores = os.cpu_count() or 1
    try:
        busy = os.getloadavg()[0]
    except OSError:  # pragma: no cover
        busy = 0.0
    others = max(0.0, busy - 1.0)
    return max(1, min(cores, int(cores - others + 0.5)))


SUPPORTED = ("4.3", "4.8", "5.3", "hybrid", "user")


def c_supports(sc: Scenario) -> bool:
    """Whether the c backend runs the scenario's law (those of :data:`SUPPORTED`)."""
    return sc.controller.law in SUPPORTED


def cache_dir() -> Path:
    """The compiled-library cache: ``$SHAPEVERIFY_CACHE/fastsim`` (default
    ``~/.cache/shapeverify/fastsim``), private to the user (mode 0700, refused when others
    can write it)."""
    root = Path(os.environ.get("SHAPEVERIFY_CACHE", Path.home() / ".cache" / "shapeverify"))
    return root / "fastsim"


#: how the team library is compiled (part of the cache key)
CFLAGS = ("-std=c99", "-O2", "-fno-math-errno", "-fopenmp", "-fPIC", "-shared", "-I.")


@cache
def _compiler_id() -> str:
    try:
        res = subprocess.run(["gcc", "--version"], capture_output=True, text=True, check=False)
    except FileNotFoundError:
        raise ShapeverifyError(
            "the c backend needs gcc on PATH (Debian: apt-get install gcc); or use --backend casadi"
        ) from None
    return res.stdout.splitlines()[0] if res.stdout else "gcc"


def _key(sc: Scenario, K: int) -> str:
    """In-process key of a scenario's library (everything the generated sources depend on,
    the name included)."""
    blob = json.dumps(
        [
            __version__,
            sc.meta.name,
            sc.boundary.model_dump(mode="json"),
            sc.workspace.model_dump(mode="json"),
            sc.controller.model_dump(mode="json"),
            sc.vehicle.model_dump(mode="json"),
            K,
        ],
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()


def _slots(sc: Scenario, K: int) -> tuple[int, int]:
    """(nearest-neighbour slots, graph slots) of a scenario's team library."""
    c = data_form(sc).controller
    # the desired graph's neighbours of a graph pair term (Eq. (5.5) as data)
    ka = 2 if c.user is not None and c.user.has_graph_pair else 0
    return K, ka


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _verified_library(entry: Path) -> Path | None:
    """The cached library of a cache entry if its recorded digest matches its bytes
    (a truncated, replaced or planted file is not loaded), else ``None``."""
    rec = entry / "libteam.sha256"
    try:
        digest = rec.read_text(encoding="ascii").strip()
    except (OSError, UnicodeDecodeError):
        return None
    if len(digest) != 64 or any(ch not in "0123456789abcdef" for ch in digest):
        return None
    lib = entry / f"libteam-{digest[:16]}.so"
    try:
        if lib.is_symlink() or not lib.is_file() or _sha256(lib) != digest:
            return None
    except OSError:
        return None
    return lib


TEAM_NAME = "team_law"
#: the preprocessor definitions the team library is built with (the controller's keyed
#: entry, for the laws whose kernels have one: KernelSet.keyed — each robot's φ and θ key
#: computed once per RK4 stage and gathered for its neighbours)
TEAM_DEFINES = (f"-D{TEAM_NAME.upper()}_TEAM_KEYED",)


def write_team_sources(sc: Scenario, K: int, out: Path) -> Any:
    """Write the team library's C sources (``team_law.h/.c`` and ``team.c``) into ``out``;
    returns the :class:`~shapeverify.codegen.emit.Generated` of the controller."""
    from ..codegen.emit import c_env, generate

    kn, ka = _slots(sc, K)
    g = generate(sc, out, precision="double", K=kn + ka, name=TEAM_NAME, golden=False)
    text = (
        c_env()
        .get_template("team.c.j2")
        .render(
            name=TEAM_NAME,
            P=TEAM_NAME.upper(),
            scenario=sc.meta.name,
            version=__version__,
            order=g.kernelset.order,
            law=g.kernelset.law,
            switching=g.kernelset.switching,
            has_radius=any(p.name == "radius" for p in g.kernelset.params),
            keyed=g.kernelset.keyed,
        )
    )
    atomic_write_text(out / "team.c", text)
    return g


def _compile(sc: Scenario, K: int, root: Path) -> tuple[Path, Any]:
    """Generate the team library's sources in a fresh private folder, key the cache by
    the digest of those exact sources, the flags and the compiler, and return a verified
    library (built and placed atomically when the cache has none)."""
    name = TEAM_NAME
    work = Path(tempfile.mkdtemp(prefix=".build-", dir=root))
    try:
        g = write_team_sources(sc, K, work)
        h = hashlib.sha256()
        for rel in (f"{name}.h", f"{name}.c", "team.c"):
            h.update(rel.encode() + b"\0" + (work / rel).read_bytes() + b"\0")
        h.update(json.dumps([CFLAGS, _compiler_id()]).encode())
        entry = root / h.hexdigest()[:32]
        lib = _verified_library(entry)
        if lib is not None:
            return lib, g
        cmd = ["gcc", *CFLAGS, *TEAM_DEFINES, f"{name}.c", "team.c", "-lm", "-o", "libteam.so"]
        res = subprocess.run(cmd, cwd=work, capture_output=True, text=True)
        if res.returncode != 0:
            raise ShapeverifyError(f"compiling the c backend failed:\n{res.stderr[-3000:]}")
        digest = _sha256(work / "libteam.so")
        entry.mkdir(mode=0o700, exist_ok=True)
        final = entry / f"libteam-{digest[:16]}.so"
        os.replace(work / "libteam.so", final)  # atomic; a racing build writes its own name
        atomic_write_text(entry / "libteam.sha256", digest + "\n")
        lib = _verified_library(entry)
        if lib is None:  # another process replaced the record between our two writes
            if _sha256(final) != digest:
                raise ShapeverifyError(f"the c backend's library {final} changed while built")
            lib = final
        return lib, g
    finally:
        shutil.rmtree(work, ignore_errors=True)


def build(sc: Scenario, K: int = 8) -> tuple[Any, Any, list[str]]:
    """Generate, compile and load the team library of a scenario (cached on disk, keyed by
    the digest of the generated sources and verified before every load)."""
    if not c_supports(sc):
        raise ScenarioError(
            f"{sc.meta.name}: the c backend runs Eqs. (4.3), (4.8), (5.3), Fig. 4.13 and user "
            f"laws (law {sc.controller.law!r}); use --backend casadi"
        )
    sc = data_form(sc)  # every law is compiled from its data form (laws_as_data)
    key = _key(sc, K)
    if key in _LIBS:
        return _LIBS[key]
    root = private_dir(cache_dir())
    so, g = _compile(sc, K, root)
    params = [p.name for p in g.kernelset.params]
    lib = ctypes.CDLL(str(so))

    class Params(ctypes.Structure):
        _fields_ = [(p, ctypes.c_double) for p in params]

    dp, ip = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
    lib.sv_team_threads.restype = None
    lib.sv_team_threads.argtypes = [ctypes.c_int, ctypes.c_int]
    lib.sv_team_run.restype = ctypes.c_int
    lib.sv_team_run.argtypes = [
        ctypes.c_int, dp, dp, dp, ctypes.POINTER(ctypes.c_ubyte), ctypes.POINTER(Params),
        ctypes.c_double, ctypes.c_int, ctypes.c_double, ctypes.c_int, ctypes.c_int, ip,
        ctypes.c_int, ip, ip, ip, dp, ctypes.POINTER(ctypes.c_ubyte), dp, dp, ip, ctypes.c_double,
        ip, ip, ip, dp, dp, ip,
    ]  # fmt: skip
    _LIBS[key] = (lib, Params, params)
    return _LIBS[key]


def _ptr(a: np.ndarray, t: Any) -> Any:
    return a.ctypes.data_as(ctypes.POINTER(t))


class Team:
    """A loaded team integrator for one scenario and team size."""

    def __init__(self, sc: Scenario, n: int, K: int = 8, threads: int | None = None) -> None:
        sc = data_form(sc)  # the law as compiled: its data form (laws_as_data)
        self.lib, Params, names = build(sc, K)
        self.threads = threads_for(threads) if n >= PAR_MIN else 1
        c = sc.controller
        from ..codegen.emit import scenario_params

        vals = scenario_params(sc)
        self.params = Params(*(vals[p] for p in names))
        self.kn, self.ka = _slots(sc, K)
        self.n, self.K = n, self.kn + self.ka
        r = float(sc.robots.radius)
        # as teams.TeamUser: centre to centre (a built-in law's data form sets its range)
        order = c.user.order if c.user is not None else 1
        rng = sc.robots.influence_range if order == 1 else sc.robots.sensing_range
        self.range = float(rng if rng is not None else 4 * r)
        self.graph = (graph_slots(sc, n, self.ka) if self.ka else np.full((n, 1), -1)).astype(
            np.intc
        )
        self.graph = np.ascontiguousarray(self.graph)
        self.rad = np.full(n, r)
        self.cap = max(64, 16 * n)
        self.head = np.zeros(self.cap, dtype=np.intc)
        self.next = np.zeros(n, dtype=np.intc)
        self.idx = np.zeros(n * self.K, dtype=np.intc)
        self.work = np.zeros(20 * n)
        self.mode = np.zeros(n, dtype=np.ubyte)
        self.latch = np.zeros(3 * n)
        self.switch_t = np.full(n, np.nan)
        self.switch_j = np.full(n, -1, dtype=np.intc)
        self.out = np.zeros(4, dtype=np.intc)
        self.gap = np.zeros(2)

    def run(
        self,
        P: np.ndarray,
        failed: np.ndarray,
        h: float,
        steps: int,
        V: np.ndarray | None = None,
        t0: float = 0.0,
    ) -> dict[str, Any]:
        """Advance ``P`` (and ``V`` for Eq. (5.3); N×2, C-contiguous float64, updated in
        place) by ``steps`` steps.  ``out_of_memory`` in the result: the neighbour lists did
        not fit, after ``steps`` steps (whose state ``P`` holds; 0: nothing was changed)."""
        fl = np.ascontiguousarray(failed, dtype=np.ubyte)
        o = self.out
        self.lib.sv_team_threads(self.threads, PAR_MIN)
        Vb = V if V is not None else np.zeros_like(P)
        done = self.lib.sv_team_run(
            self.n, _ptr(P, ctypes.c_double), _ptr(Vb, ctypes.c_double),
            _ptr(self.rad, ctypes.c_double), _ptr(fl, ctypes.c_ubyte), ctypes.byref(self.params),
            h, steps, self.range, self.cap, self.kn, _ptr(self.graph, ctypes.c_int), self.ka,
            _ptr(self.head, ctypes.c_int), _ptr(self.next, ctypes.c_int),
            _ptr(self.idx, ctypes.c_int), _ptr(self.work, ctypes.c_double),
            _ptr(self.mode, ctypes.c_ubyte), _ptr(self.latch, ctypes.c_double),
            _ptr(self.switch_t, ctypes.c_double), _ptr(self.switch_j, ctypes.c_int), t0,
            _ptr(o[0:], ctypes.c_int), _ptr(o[1:], ctypes.c_int), _ptr(o[2:], ctypes.c_int),
            _ptr(self.gap[0:], ctypes.c_double), _ptr(self.gap[1:], ctypes.c_double),
            _ptr(o[3:], ctypes.c_int),
        )  # fmt: skip
        # out of memory for the neighbour lists: SV_ENOMEM before the first step (nothing
        # changed; the outputs are as sv_team_run reset them), or after `done` steps
        oom = done == -4 or int(o[0]) == 3
        done = 0 if done == -4 else done
        if done < 0:
            what = {
                -2: "a size or buffer argument out of range",
                -3: "a non-finite position, velocity, radius, parameter, step or range",
            }.get(int(done), f"error code {int(done)}")
            raise ShapeverifyError(
                f"the c backend refused the team state: {what}; check the scenario's "
                "positions and [controller] / [simulation] values (nothing was integrated)"
            )
        return {
            "out_of_memory": oom,
            "steps": int(done),
            "t": float(self.gap[1]),
            "contact": int(o[0]) == 1,
            "nonfinite": int(o[0]) == 2,
            "pair": (int(o[1]), int(o[2])),
            "gap": float(self.gap[0]),
            "list_builds": int(o[3]),
        }


def simulate_c(
    sc: Scenario,
    t_final: float | None = None,
    dt: float | None = None,
    record_every: int = 5,
    K: int = 8,
    threads: int | None = None,
    progress: Any = None,
) -> Any:
    """Run an Eq. (4.3)/(4.8) scenario on the c backend; returns a :class:`SimResult`.
    ``progress(fraction)`` is called after every chunk of ``record_every`` steps."""
    b, ws = sc.build_boundary(), sc.build_workspace()
    schedule = sorted(((float(e.t), e.boundary) for e in sc.schedule), key=lambda e: e[0])
    P = np.ascontiguousarray(sc.initial_positions(), dtype=float)
    for f in sc.failed:
        if f.position is not None:
            P[f.index] = [float(f.position[0]), float(f.position[1])]
    check_start(sc, b, ws, P)
    warnings = assumption_warnings(sc)
    T, h = run_horizon(sc, t_final, dt)
    n = len(P)
    fail_time = np.full(n, np.inf)
    for f in sc.failed:
        fail_time[f.index] = float(f.at_time)
    from ..boundary_distance import BoundaryDistance
    from ..model.navigation import ShapeModel

    xs, ys = sp.Symbol("x", real=True), sp.Symbol("y", real=True)
    cur: dict[str, Any] = {}

    def use(s2: Scenario) -> None:
        bb = s2.build_boundary()
        cur["team"] = Team(s2, n, K, threads)
        cur["phi"] = sp.lambdify((xs, ys), ShapeModel(bb, ws).phi, "numpy")
        cur["gamma"] = sp.lambdify((xs, ys), bb.gamma, "numpy")
        cur["bdist"] = BoundaryDistance.for_scenario(s2, bb, ws)

    use(sc)
    radii = np.full(n, float(sc.robots.radius))
    met: dict[str, list[float]] = {"V": [], "min_gap": [], "max_dist_to_boundary": []}
    events: list[dict[str, Any]] = []
    tol = float(sc.simulation.get("converge_tol", 0.5 * float(sc.robots.radius)))

    user = sc.controller.user
    second = sc.controller.law == "5.3" or (user is not None and user.order == 2)
    energy = energy_function(sc, n)
    V = np.zeros_like(P) if second else None
    met["E"], met["mean_tangential_speed"] = [], []
    prev: dict[str, Any] = {}

    def record(t: float) -> None:
        """The metrics of :func:`shapeverify.sim.simulate.simulate`; the first-order velocity
        is the displacement since the last record over the time between them."""
        live = fail_time > t
        with np.errstate(all="ignore"):
            met["V"].append(float(np.sum(cur["phi"](P[live, 0], P[live, 1]))))
            g = np.asarray(cur["gamma"](P[:, 0], P[:, 1]), dtype=float)
        vel = (
            V
            if V is not None
            else ((P - prev["P"]) / max(t - prev["t"], 1e-12) if prev else np.zeros_like(P))
        )
        met["E"].append(energy(P, vel, g) if energy is not None else float("nan"))
        met["min_gap"].append(min_gap(P, radii)[0])
        sw = None
        if cur["bdist"].has_hat:
            tm = cur["team"]
            j = np.maximum(tm.switch_j, 0)
            sw = np.where((tm.mode != 0)[:, None], np.column_stack([P[j], radii[j]]), np.nan)[live]
        d, tang = cur["bdist"].nearest(P[live], sw)
        met["max_dist_to_boundary"].append(float(np.max(d)) if len(d) else 0.0)
        vl = vel[live]
        met["mean_tangential_speed"].append(
            float(np.mean(np.sum(vl * tang, axis=1))) if len(vl) else 0.0
        )
        prev["P"], prev["t"] = P.copy(), t

    t, steps = 0.0, 0
    ts, traj = [0.0], [P.copy()]
    record(t)
    converged_at = None
    t0 = time.perf_counter()
    while t < T - 1e-12:
        if schedule and t >= schedule[0][0] - 1e-12:
            spec = schedule.pop(0)[1]
            use(sc.model_copy(update={"boundary": spec, "schedule": []}))
            converged_at = None
        failed = fail_time <= t
        horizon = min(T, schedule[0][0]) if schedule else T
        nfull = int(math.floor((horizon - t) / h + 1e-9))
        hh = h if nfull >= 1 else horizon - t
        chunk = min(record_every, max(nfull, 1))
        before = cur["team"].mode.copy()
        r = cur["team"].run(P, failed, hh, chunk, V, t)
        for i in np.nonzero(cur["team"].mode != before)[0]:
            j = int(cur["team"].switch_j[i])
            ts_ = float(cur["team"].switch_t[i])
            events.append(
                {
                    "kind": "switch",
                    "t": ts_,
                    "robots": [int(i), j],
                    "message": f"robot {i} senses failed robot {j} at t = {ts_:.4g} and "
                    "switches to φ̂",
                }
            )
        t += r["t"]
        steps += r["steps"]
        if r["out_of_memory"]:  # the steps done are kept (P is their state)
            events.append(
                {
                    "kind": "out of memory",
                    "t": t,
                    "robots": [],
                    "message": f"the c backend's neighbour lists did not fit in memory at "
                    f"t = {t:.4g} (the robots crowd more neighbours into range than fit): "
                    "the run stops here; reduce the team or the influence range, or use "
                    "--backend casadi",
                }
            )
            if r["steps"]:
                ts.append(t)
                traj.append(P.copy())
                record(t)
            break
        if r["nonfinite"]:
            events.append(
                {
                    "kind": "non-finite state",
                    "t": t,
                    "robots": [],
                    "message": f"the state became non-finite at t = {t:.4g} even with "
                    f"dt = {h / 4096:.2g}: the run stops here",
                }
            )
            break
        if r["contact"]:
            i, j = r["pair"]
            events.append(
                {
                    "kind": "contact",
                    "t": t,
                    "robots": [i, j],
                    "d_ij": r["gap"],
                    "message": f"contact d_ij = {r['gap']:.3g} ≤ 0 between robots {(i, j)} at "
                    f"t = {t:.4g}: a safety violation",
                }
            )
            break
        ts.append(t)
        traj.append(P.copy())
        record(t)
        if progress is not None:
            progress(min(1.0, t / T))
        if converged_at is None and met["max_dist_to_boundary"][-1] < tol:
            converged_at = t
    return SimResult(
        sc.meta.name,
        sc.controller.law,
        np.array(ts),
        np.array(traj),
        met,
        events,
        converged_at,
        time.perf_counter() - t0,
        steps,
        {
            "backend": "c",
            "t_final": T,
            "dt": h,
            "K": K,
            "record_every": record_every,
            "warnings": warnings,
            "converge_tol": tol,
            "user_law": describe(user) if user is not None else None,
        },
    )
