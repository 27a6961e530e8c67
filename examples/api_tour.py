"""A tour of the Python API (no TOML): boundary → scenario → simulation → figure → a
verified claim → an exploration plan.  Run: ``python examples/api_tour.py [OUT_DIR]``."""

from __future__ import annotations

import sys
from pathlib import Path

from shapeverify import api
from shapeverify.planners.instances import seed_small


def main(out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    boundary = api.star(a0=20, b0=1, c0=5)  # the seed's star (Figs. 4.1, 4.8)
    sc = api.scenario(boundary, R0=50, robots=8, radius=1.0, law="4.3", t_final=60)
    res = api.simulate(sc)  # the generated-C backend where it can run, as the CLI
    print(f"simulated {res.steps} steps; min d_ij = {min(res.metrics['min_gap']):.3g}")
    fig = api.plot(res, sc)
    fig.savefig(out / "api_tour.png", dpi=80)
    r = api.verify_identity("pythagoras", "sin(x)**2 + cos(x)**2", "1")
    print(f"{r.verdict.value}: {r.summary}")
    p = api.plan(seed_small(3))
    print(f"plan: {p.describe()}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("api_out"))
