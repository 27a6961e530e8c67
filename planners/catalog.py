"""The planner instances shapeverify ships, by name: what ``plan solve NAME``,
``plan compare --instance NAME``, ``plan check`` and :func:`shapeverify.api.plan` accept,
and what ``shapeverify plan list`` prints.

* ``seed_small_k2``, ``seed_small_k3`` (alias ``seed_small``) — the example of
  Figs. 3.3–3.5 (:func:`~shapeverify.planners.instances.seed_small`);
* ``mout_L12`` … ``mout_L20`` and ``mout_L12_return`` … (alias ``mout`` = ``mout_L16``) —
  the MOUT-like site of Figs. 3.6–3.7 with the first L radiomap pairs, optionally
  returning to the start (:func:`~shapeverify.planners.instances.mout`);
* ``{grid|geometric|urban}_n{N}_k{K}_s{SEED}[_p{PAIRS}][_return]`` — a seeded random
  roadmap (:func:`~shapeverify.planners.instances.random_instance`); the names
  ``plan compare`` and ``plan sweep`` print are of this form, so every name a report
  prints can be passed back;
* ``warehouse`` — the example instance file ``examples/warehouse.json``.

Anything else is read as a file (JSON or GraphML).  An unknown name is one line naming
the closest shipped names.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from shapeverify.errors import did_you_mean

from . import instances as shipped
from .errors import PlannerError
from .instance import Instance, load

_MOUT = re.compile(r"mout(?:_L(\d{1,3}))?(_return)?")
_RANDOM = re.compile(
    r"(grid|geometric|urban)_n(\d{1,4})_k(\d{1,2})_s(\d{1,9})(?:_p(\d{1,5}))?(_return)?"
)
#: Bounds of the random roadmaps a name may ask for (their cost grows fast with n and k).
MAX_RANDOM_NODES = 80
MAX_ROBOTS = 5

#: the random roadmaps of ``plan compare`` (the names its report prints)
COMPARE_RANDOM = ("grid_n12_k2_s3_p10", "urban_n14_k3_s4_p12", "geometric_n14_k3_s5_p12")


def examples_dir() -> Path:
    """The folder of the example files that ship with the package."""
    from importlib import resources

    return Path(str(resources.files("shapeverify.examples")))


@dataclass(frozen=True)
class Entry:
    name: str
    what: str


def entries() -> list[Entry]:
    """Every shipped instance name with a one-line description (``plan list``)."""
    out = [
        Entry("seed_small_k2", "Figs. 3.3-3.5 example, k = 2"),
        Entry("seed_small_k3", "Figs. 3.3-3.5 example, k = 3 (alias seed_small)"),
    ]
    top = len(shipped.MOUT_RADIOMAP)
    for ret in (False, True):
        for p in range(12, top + 1):
            tail = ", back to the start" if ret else ""
            alias = " (alias mout)" if p == 16 and not ret else ""
            out.append(
                Entry(
                    f"mout_L{p}" + ("_return" if ret else ""),
                    f"MOUT-like site, k = 3, {p} pairs{tail}{alias}",
                )
            )
    for n in COMPARE_RANDOM:
        out.append(Entry(n, "seeded random roadmap of `plan compare`"))
    out.append(Entry("warehouse", "example instance file examples/warehouse.json"))
    return out


def names() -> list[str]:
    return [e.name for e in entries()] + ["seed_small", "mout"]


def resolve(name: str | Path) -> Instance:
    """The instance ``name`` stands for: a shipped name (module docstring) or a file."""
    if isinstance(name, Path):
        return load(name)
    if not isinstance(name, str) or not name:
        raise PlannerError(f"an instance is a shipped name or a file, got {name!r}")
    if name in ("seed_small", "seed_small_k3"):
        return shipped.seed_small(3)
    if name == "seed_small_k2":
        return shipped.seed_small(2)
    if name == "warehouse":
        return load(examples_dir() / "warehouse.json")
    m = _MOUT.fullmatch(name)
    if m:
        pairs, top = int(m.group(1) or 16), len(shipped.MOUT_RADIOMAP)
        if not 12 <= pairs <= top:
            raise PlannerError(
                f"{name}: the MOUT site has names mout_L12 ... mout_L{top} (12 to {top} "
                f"radiomap pairs), not {pairs}"
            )
        return shipped.mout(pairs, return_to_start=bool(m.group(2)))
    m = _RANDOM.fullmatch(name)
    if m:
        return _random(name, m)
    p = Path(name)
    if p.exists() or p.suffix.lower() in (".json", ".graphml"):
        if not p.exists():
            raise PlannerError(
                f"{name}: no such instance file{did_you_mean(name, names())}; "
                "`shapeverify plan list` lists the shipped instances"
            )
        return load(p)
    raise PlannerError(
        f"{name!r} is neither a shipped instance nor a file{did_you_mean(name, names())}; "
        "`shapeverify plan list` lists the shipped instances"
    )


def _random(name: str, m: re.Match[str]) -> Instance:
    kind, n, k, seed = m.group(1), int(m.group(2)), int(m.group(3)), int(m.group(4))
    pairs = int(m.group(5)) if m.group(5) else None
    if not 2 <= k <= MAX_ROBOTS:
        raise PlannerError(f"{name}: k (robots) must be 2 to {MAX_ROBOTS}, not {k}")
    if not k + 1 <= n <= MAX_RANDOM_NODES:
        raise PlannerError(f"{name}: n (nodes) must be {k + 1} to {MAX_RANDOM_NODES}, not {n}")
    if pairs is not None and not 1 <= pairs <= n * (n - 1) // 2:
        raise PlannerError(f"{name}: p (radiomap pairs) must be 1 to {n * (n - 1) // 2}")
    try:
        inst = shipped.random_instance(
            kind, n, k, pairs=pairs, seed=seed, return_to_start=bool(m.group(6))
        )
    except ValueError as exc:
        raise PlannerError(f"{name}: {exc}") from None
    if inst.name != name:  # the canonical spelling (no _p for p = n)
        raise PlannerError(f"{name}: write it as {inst.name}")
    return inst


__all__ = ["entries", "examples_dir", "names", "resolve"]
