"""The vendored benchmark instances (``data/``) are the files their README describes."""

from __future__ import annotations

import hashlib
from pathlib import Path

DATA = Path(__file__).resolve().parents[1] / "data"


def test_vendored_instances_match_their_checksums() -> None:
    rows = [ln.split() for ln in (DATA / "SHA256SUMS").read_text().splitlines() if ln.strip()]
    assert len(rows) >= 16  # 9 TSPLIB + 7 GTSPLIB instances, plus the GK text sources
    for digest, rel in rows:
        path = DATA / rel.removeprefix("./")
        assert hashlib.sha256(path.read_bytes()).hexdigest() == digest, rel
    names = {Path(r).name for _, r in rows}
    assert {"pr76.tsp", "burma14.tsp", "20kroA100.gtsp", "11eil51.gtsp"} <= names
