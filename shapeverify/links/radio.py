"""Radio models of Sec. 2.2 and Sec. 3.2.2: path loss, shadowing, signal strength, throughput.

Path loss (Sec. 2.2), as printed: PL(d) = −20 log10(d^a (1 + d/g)^b) + c [dBμV/m], with the
short-range form −20 log10 d^a + c (d ≪ g) and the printed beyond-breakpoint form
−20 log10 d^(a+b) + c.  The latter is *not* the d ≫ g asymptote of the full model: that is
−20 log10 d^(a+b) + 20 b log10 g + c (the printed form drops 20 b log10 g); both are
available (``far_form``), and the ledger records the claim (``proofs/ch2_radio.py``).

Signal strength, normalised to 0–100 like Fig. 1.1: SS = clip(100 + κ (PL(d) − PL(d_ref)) + X,
0, 100), with κ units per dB, d_ref = 1 m, and X the shadowing: a seeded, spatially
correlated Gaussian field (random Fourier features with a squared-exponential covariance
of length ``corr_length``; the link's value is the mean of the field at both ends, scaled to
keep its variance) plus independent measurement noise.  Defaults (a = 2, b = 2, g = 50 m,
κ = 0.55/dB) are chosen so that SS ≈ 75 at 10 m, 63 at 30 m, 51 at 70 m, 39 at 150 m —
the shape of Fig. 1.1, not its numbers (the seed gives none).

Throughput (Sec. 3.2.2, Fig. 1.2): one transaction is a ~10 KB image plus its
acknowledgement; an attempt takes T = 8·size/rate + t_ack and succeeds with probability
p(SS) = 1/(1 + exp(−(SS − s50)/w)).  The n transmitting robots share the channel max–min
fairly, and contention leaves only η(n) = 1/(1 + ζ (n − 1)) of the airtime usable, so both
each robot's and the total throughput fall as robots join (Fig. 1.2(a)) while signal
strengths stay put (Fig. 1.2(b)).  A robot's capacity is its airtime share × p / T
transactions per second; what it achieves is min(offered, capacity), counted as Poisson
events.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
import sympy as sp

D, A, B, G, C = sp.symbols("d a b g c", positive=True)


def path_loss(form: str = "full") -> sp.Expr:
    """PL of Sec. 2.2 in sympy (log10 written as log/log(10)).

    ``"full"``: −20 log(d^a (1 + d/g)^b) + c; ``"short"``: −20 log d^a + c;
    ``"far"``: −20 log d^(a+b) + c as printed; ``"far-corrected"``: the same plus
    20 b log g, the true d ≫ g asymptote of the full model.
    """
    l10 = sp.log(10)
    if form == "full":
        return -20 * sp.log(D**A * (1 + D / G) ** B) / l10 + C
    if form == "short":
        return -20 * sp.log(D**A) / l10 + C
    if form == "far":
        return -20 * sp.log(D ** (A + B)) / l10 + C
    if form == "far-corrected":
        return -20 * sp.log(D ** (A + B)) / l10 + 20 * B * sp.log(G) / l10 + C
    raise ValueError(f"unknown path-loss form {form!r}")


@cache
def _numeric(form: str):
    return sp.lambdify((D, A, B, G, C), path_loss(form), "numpy")


@dataclass(frozen=True)
class PathLoss:
    """PL(d) of Sec. 2.2, evaluated from :func:`path_loss` (the one sympy model)."""

    a: float = 2.0
    b: float = 2.0
    g: float = 50.0
    c: float = 0.0

    def _eval(self, form: str, d: np.ndarray | float) -> np.ndarray:
        d = np.maximum(np.asarray(d, dtype=float), 1e-3)
        return np.asarray(_numeric(form)(d, self.a, self.b, self.g, self.c), dtype=float)

    def full(self, d: np.ndarray | float) -> np.ndarray:
        return self._eval("full", d)

    def short(self, d: np.ndarray | float) -> np.ndarray:
        return self._eval("short", d)

    def far(self, d: np.ndarray | float, *, corrected: bool = True) -> np.ndarray:
        """Beyond the breakpoint: printed −20 log d^(a+b) + c, corrected + 20 b log g."""
        return self._eval("far-corrected" if corrected else "far", d)


@dataclass(frozen=True)
class ShadowField:
    """A seeded stationary Gaussian field of standard deviation ``sigma`` (dB) with
    covariance σ² exp(−‖Δ‖² / (2 ℓ²)), by M random Fourier features."""

    sigma: float
    length: float
    seed: int
    features: int = 64

    def __post_init__(self) -> None:
        rng = np.random.default_rng(self.seed)
        object.__setattr__(
            self, "_w", rng.normal(0, 1 / max(self.length, 1e-9), (self.features, 2))
        )
        object.__setattr__(self, "_phase", rng.uniform(0, 2 * math.pi, self.features))

    def __call__(self, p: np.ndarray) -> np.ndarray:
        if self.sigma == 0:
            return np.zeros(np.shape(p)[:-1])
        p = np.asarray(p, dtype=float)
        arg = p @ self._w.T + self._phase  # type: ignore[attr-defined]
        return self.sigma * math.sqrt(2 / self.features) * np.cos(arg).sum(axis=-1)


@dataclass(frozen=True)
class RadioModel:
    """Signal strength (0–100) of a link and the channel's throughput model."""

    pl: PathLoss = PathLoss()
    kappa: float = 0.55  # SS units per dB
    d_ref: float = 1.0
    shadow_sigma: float = 4.0  # dB
    corr_length: float = 10.0  # m
    noise_sigma: float = 2.0  # dB, per measurement
    seed: int = 0
    # throughput
    image_kb: float = 10.0
    phy_mbps: float = 2.0
    ack_s: float = 0.004
    s50: float = 58.0
    width: float = 4.0
    zeta: float = 0.15

    @property
    def field(self) -> ShadowField:
        return ShadowField(self.shadow_sigma, self.corr_length, self.seed)

    def mean_ss(self, d: np.ndarray | float) -> np.ndarray:
        """Distance-only signal strength (no shadowing, no noise)."""
        v = 100 + self.kappa * (self.pl.full(d) - self.pl.full(self.d_ref))
        return np.clip(v, 0, 100)

    def ss(
        self,
        p: np.ndarray,
        q: np.ndarray,
        rng: np.random.Generator | None = None,
        field: ShadowField | None = None,
    ) -> float:
        """A measurement of the signal strength between positions p and q."""
        d = float(np.hypot(*(np.asarray(p) - np.asarray(q))))
        x = 0.0
        if self.shadow_sigma:
            f = field or self.field
            x += float(f(np.asarray(p)) + f(np.asarray(q))) / math.sqrt(2)
        if rng is not None and self.noise_sigma:
            x += float(rng.normal(0, self.noise_sigma))
        v = 100 + self.kappa * (float(self.pl.full(d)) - float(self.pl.full(self.d_ref)) + x)
        return float(min(100.0, max(0.0, v)))

    @property
    def attempt_s(self) -> float:
        """Seconds per transaction attempt (image + acknowledgement)."""
        return 8 * self.image_kb * 1024 / (self.phy_mbps * 1e6) + self.ack_s

    def success(self, ss: float) -> float:
        return 1 / (1 + math.exp(-(ss - self.s50) / self.width))

    def efficiency(self, n: int) -> float:
        return 1 / (1 + self.zeta * max(n - 1, 0))

    def capacities(self, ss: list[float], offered: list[float]) -> list[float]:
        """Transactions/s each transmitter could achieve: max–min fair airtime shares of
        η(n), where a robot needing less than its share leaves the rest to the others."""
        n = len(ss)
        if n == 0:
            return []
        T = self.attempt_s
        per = [T / max(self.success(s), 1e-9) for s in ss]  # airtime per success
        need = [o * t for o, t in zip(offered, per, strict=True)]
        budget = self.efficiency(n)
        share = [0.0] * n
        left = list(range(n))
        while left:
            fair = budget / len(left)
            small = [i for i in left if need[i] <= fair]
            if not small:
                for i in left:
                    share[i] = fair
                break
            for i in small:
                share[i] = need[i]
                budget -= need[i]
                left.remove(i)
        # capacity: what i would get if it asked for more (its share, at least the fair one)
        fair_all = self.efficiency(n) / n
        return [max(share[i], fair_all) / per[i] for i in range(n)]
