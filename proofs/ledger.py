"""The whole ledger of the seed's claims, in the order of the seed."""

from __future__ import annotations

from pathlib import Path

from shapeverify.engine import Claim

from . import (
    ch2_radio,
    ch2_vehicles,
    ch3_exploration,
    ch3_links,
    ch4_dynamic,
    ch4_extension,
    ch4_navigation,
    ch4_obstacle,
    ch4_stability,
    ch4_statements,
    ch4_switching,
    ch4_vorticity_instances,
    ch5_analysis,
    ch5_potentials,
    ch5_statements,
    regions,
)

MODULES = (
    ch2_radio,
    ch2_vehicles,
    ch3_exploration,
    ch3_links,
    ch4_navigation,
    ch4_switching,
    ch4_obstacle,
    ch4_vorticity_instances,
    ch4_dynamic,
    ch4_stability,
    ch4_extension,
    ch4_statements,
    ch5_potentials,
    ch5_analysis,
    ch5_statements,
    regions,
)


#: claims that are the thesis's own statements (not steps of their proofs): id → statement.
#: An id ending in "/" matches every claim below it.
STATEMENTS: dict[str, str] = {
    "2.2/path-loss-far": "Sec. 2.2, the path-loss model beyond the breakpoint",
    "3.1.2/algorithm-1/": "Algorithm 1 (k = 2)",
    "3.1.2/algorithm-2/": "Algorithm 2 (G3)",
    "3.1.2/G3-example-optimum": "Sec. 3.1.2, the k = 3 example",
    "3.1.3/": "Sec. 3.1.3, the MOUT experiment",
    "3.2/algorithm-4/": "Algorithm 4 (Sec. 3.2, link maintenance)",
    "4.2.1/assumption-1/": "Assumption 1 (N < N_max)",
    "4.2.1/assumption-2/": "Assumption 2 (|ρ_min| > R)",
    "4.2.1/assumption-3/": "Assumption 3 (no narrow corridors)",
    "5.2.1/assumption-1/": "Assumption 1 of Ch. 5",
    "5.2.1/assumption-3/": "Assumption 3 of Ch. 5",
    "4.2.2/critical-points/star4": "Prop. 4.3.4: ∇φ = 0 iff q ∈ ∂S",
    "4.2.2/critical-points/star5": "Prop. 4.3.4: ∇φ = 0 iff q ∈ ∂S",
    "4.2.2/critical-points/star6": "Prop. 4.3.4: ∇φ = 0 iff q ∈ ∂S",
    "4.3.1/collision-avoidance/": "Prop. 4.3.1 (collision avoidance)",
    "4.5/hat-boundary/assumption-2": "Sec. 4.5: ∂Ŝ satisfies the assumptions of Sec. 4.2",
    "4.5/phi-hat-minima/": "Sec. 4.5: the local minima of φ̂ lie on ∂Ŝ",
    "5.3.3/hessian-P-near-boundary/": "Prop. 5.3.3 (Hessian condition)",
    "5.3.1/statement/": "Lemma 5.3.1 (equilibria are extremal for φ_S)",
    "4.3.3/statement/": "Prop. 4.3.3 (liveness: no configuration at rest off ∂S)",
    "4.3.4/statement/": "Prop. 4.3.4 (convergence to ∂S under Eq. (4.3))",
    "5.3.2/statement/": "Prop. 5.3.2 (convergence to an invariant set)",
    "5.3.4/statement/": "Prop. 5.3.4 (convergence to ∂S with g_ij = 0)",
    "4.3.5/statement/": "Prop. 4.3.5 (convergence under Eq. (4.8))",
    "5.3.5/statement/": "Prop. 5.3.5 (repulsion: stable equilibria on ∂S)",
    "5.3.6/statement/": "Prop. 5.3.6 (tree G^d: stable equilibria on ∂S)",
}


def _statement_of(cid: str) -> str | None:
    for key, name in STATEMENTS.items():
        if (key.endswith("/") and cid.startswith(key)) or cid == key:
            return name
    return None


#: the ledger's claim ids in order, written by ``python -m shapeverify.proofs.ledger`` and
#: checked against :func:`all_claims` by the tests: ``prove --list`` and a ``--only`` that
#: matches nothing answer from it at once instead of building every claim (about 17 s)
IDS_FILE = Path(__file__).resolve().parent / "data" / "ledger_ids.json"


def claim_ids() -> list[str]:
    """The ledger's claim ids, from :data:`IDS_FILE` (no claim is built)."""
    import json

    return list(json.loads(IDS_FILE.read_text(encoding="utf-8"))["ids"])


def write_ids() -> Path:
    """Rewrite :data:`IDS_FILE` from the claims themselves."""
    import json

    IDS_FILE.write_text(json.dumps({"ids": [c.id for c in all_claims()]}, indent=0) + "\n")
    return IDS_FILE


def all_claims() -> list[Claim]:
    """Every claim of the ledger; ids are unique."""
    out: list[Claim] = []
    for m in MODULES:
        out.extend(m.claims())
    for c in out:
        c.thesis_statement = c.thesis_statement or _statement_of(c.id)
    ids = [c.id for c in out]
    dup = {i for i in ids if ids.count(i) > 1}
    if dup:
        raise RuntimeError(f"duplicate claim ids in the ledger: {sorted(dup)}")
    return out


if __name__ == "__main__":  # pragma: no cover - a maintainer's command
    print(write_ids())
