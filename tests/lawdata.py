"""Test helper: one robot's control input of a scenario's law as the simulator runs it —
its data form (:func:`shapeverify.laws_as_data.as_data`) through
:meth:`shapeverify.user_law.UserLaw.function` — for tests that compare it with the sympy
model, the C kernels or another law."""

from __future__ import annotations

from typing import Any

import numpy as np

from shapeverify.laws_as_data import as_data
from shapeverify.scenario import Scenario, scenario_from_dict


def scenario(law: str, radius: float = 0.5, **controller: Any) -> Scenario:
    """A star scenario (R0 = 50) with the given built-in ``law`` and controller options."""
    d: dict[str, Any] = {
        "format": 1,
        "meta": {"name": "t"},
        "boundary": {"type": "star"},
        "workspace": {"R0": 50},
        "robots": {"count": 2, "radius": radius, "positions": [[30, 0], [-30, 0]]},
        "controller": {"law": law, **controller},
    }
    return scenario_from_dict(d)


class DataLaw:
    """``u(q, Qx, Qy, mask, ...)`` of one robot, K neighbour slots, KA graph slots."""

    def __init__(self, sc: Scenario, K: int, KA: int = 2) -> None:
        data = sc if sc.controller.law == "user" else as_data(sc)
        self.law = data.user_law(sc.build_boundary())
        self.f = self.law.function(K, KA)
        self.K, self.KA = K, KA
        self.p = self.law.parameter_vector()
        self.r = float(sc.robots.radius)

    def __call__(
        self,
        q: Any,
        Qx: Any,
        Qy: Any,
        mask: Any,
        *,
        imm: Any = None,
        rj: Any = None,
        ri: float | None = None,
        v: Any = (0.0, 0.0),
        A: Any = None,
        amask: Any = None,
        z: Any = (0.0, 0.0, 0.0, 0.0),
        p: Any = None,
    ) -> np.ndarray:
        K, KA = self.K, self.KA
        Ax, Ay = (np.full(KA, 1e6), np.full(KA, 1e6)) if A is None else (A[0], A[1])
        u = self.f(
            np.asarray(q, float), np.asarray(v, float), np.asarray(Qx, float),
            np.asarray(Qy, float), np.asarray(mask, float),
            np.zeros(K) if imm is None else np.asarray(imm, float),
            np.full(K, self.r) if rj is None else np.asarray(rj, float),
            Ax, Ay, np.zeros(KA) if amask is None else np.asarray(amask, float),
            np.full(KA, self.r), self.r if ri is None else ri, np.asarray(z, float),
            self.p if p is None else p,
        )  # fmt: skip
        return np.asarray(u, dtype=float).ravel()
