"""Verification reports: JSON (machine-readable), Markdown and self-contained HTML.

The HTML renders statements as MathML (native in current browsers, no network)
and embeds its figures as base64 PNG.  Every report records the seed, the
versions of the tools that decided the verdicts, the machine and the timings.
"""

from __future__ import annotations

import base64
import hashlib
import html
import io
import json
import platform
import time
from collections import Counter
from importlib import metadata
from pathlib import Path
from typing import Any, Literal

from jinja2 import Environment, PackageLoader, select_autoescape

from ..engine.verdict import Result
from ..safety import ReportSet, atomic_write_text, check_name, ensure_out_dir, safe_mkdir


def versions() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("shapeverify", "sympy", "mpmath", "python-flint", "numpy", "scipy"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:  # pragma: no cover
            out[pkg] = "not installed"
    return out


def summary(results: list[Result]) -> dict[str, Any]:
    counts = Counter(r.verdict.value for r in results)
    by_id = {r.claim.id: r for r in results}
    errata = []
    for r in results:
        if r.claim.erratum_of:
            lit = by_id.get(r.claim.erratum_of)
            errata.append(
                {
                    "literal": r.claim.erratum_of,
                    "literal_verdict": lit.verdict.value if lit else "not in this run",
                    "corrected": r.claim.id,
                    "corrected_verdict": r.verdict.value,
                    "note": r.claim.note,
                }
            )
    return {
        "total": len(results),
        "PROVED": counts.get("PROVED", 0),
        "REFUTED": counts.get("REFUTED", 0),
        "UNKNOWN": counts.get("UNKNOWN", 0),
        "literal_refuted": sum(
            1 for r in results if r.claim.literal and r.verdict.value == "REFUTED"
        ),
        "errata": errata,
    }


def report_dict(
    results: list[Result],
    *,
    title: str,
    seed: int,
    elapsed: float,
    generated_by: str = "shapeverify prove",
) -> dict[str, Any]:
    return {
        "title": title,
        "generated_by": generated_by,
        "seed": seed,
        "versions": versions(),
        "machine": {"platform": platform.platform(), "processor": platform.machine()},
        "elapsed_seconds": round(elapsed, 3),
        "summary": summary(results),
        "statements": [
            {
                "statement": r.claim.thesis_statement,
                "id": r.claim.id,
                "title": r.claim.title,
                "verdict": r.verdict.value,
                "evidence": r.evidence,
                "literal": r.claim.literal,
            }
            for r in results
            if r.claim.thesis_statement
        ],
        "claims": [r.to_json() for r in results],
    }


SEED_FIGURE_TITLE = "The seed's star: φ of Eq. (4.2) and the fields of Fig. 4.2"


def _figure_png(boundary: Any = None, workspace: Any = None, title: str | None = None) -> str:
    """φ and the fields of Fig. 4.2 for a boundary (default: the seed's star), base64 PNG."""
    import matplotlib.pyplot as plt

    from ..model.boundaries import Workspace, star
    from .plotting import shape_figure

    fig = shape_figure(
        boundary if boundary is not None else star(),
        workspace if workspace is not None else Workspace.of(50),
        title=title or "The seed's star (Figs. 4.1–4.2), R0 = 50",
        n_grid=161,
        n_arrows=25,
    )
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=80)
    plt.close(fig)
    return base64.b64encode(buf.getvalue()).decode()


def certificate_path(out_dir: Path, claim_id: str, taken: set[str] | None = None) -> Path:
    """``out_dir/certificates/<id>.json`` with the id made a plain file name: ``/`` becomes
    ``_``, other characters outside ASCII letters, digits and ``-._`` become ``_`` with a
    short digest of the id appended (also when ``taken`` already holds the name), so two
    ids never share a file and no id names a path."""
    safe = claim_id.replace("/", "_")
    cleaned = "".join(ch if (ch.isascii() and ch.isalnum()) or ch in "-._" else "_" for ch in safe)
    if cleaned != safe or not cleaned.strip(".") or (taken is not None and cleaned in taken):
        cleaned = f"{cleaned[:80]}-{hashlib.sha256(claim_id.encode()).hexdigest()[:8]}"
    if taken is not None:
        taken.add(cleaned)
    return out_dir / "certificates" / f"{cleaned}.json"


def _draw(task: tuple[dict[str, Any], Path, str]) -> Path:
    from ..engine.certified import draw_certificate

    cert, png, title = task
    return draw_certificate(cert, png, title=title)


#: the keys that hold wall-clock measurements (they differ from run to run): times, and a
#: planner's "stages" (how its plan was found, each with its time)
TIMING_KEYS = frozenset({"seconds", "elapsed_seconds", "wall_seconds", "stages"})


def split_timings(data: Any) -> tuple[Any, Any]:
    """``data`` without its timings (every :data:`TIMING_KEYS` entry and the machine), and
    the timings alone in the same shape (lists of claims keyed by id): the report is then
    the same bytes on every run of the same commit, and the timings live beside it in
    ``<stem>.timings.json`` (not tracked)."""
    if isinstance(data, dict):
        kept: dict[str, Any] = {}
        timed: dict[str, Any] = {}
        for k, v in data.items():
            if k in TIMING_KEYS or k == "machine":
                timed[k] = v
                continue
            a, b = split_timings(v)
            kept[k] = a
            if b not in (None, {}, []):
                timed[k] = b
        return kept, timed
    if isinstance(data, list):
        pairs = [split_timings(v) for v in data]
        kept_list = [a for a, _ in pairs]
        if any(b not in (None, {}, []) for _, b in pairs):
            keyed = {}
            for i, (item, (_, b)) in enumerate(zip(data, pairs, strict=True)):
                key = item.get("id", item.get("strategy", str(i))) if isinstance(item, dict) else i
                keyed[str(key) if not isinstance(key, str) else key] = b
            return kept_list, keyed
        return kept_list, None
    return data, None


def save_certificates(
    results: list[Result],
    out_dir: Path,
    data: dict[str, Any],
    draw: bool = True,
    jobs: int = 1,
) -> dict[str, str]:
    """Write each branch-and-bound certificate beside the report (and a picture of 2-D
    subdivisions, returned base64-encoded for the HTML); the pictures are drawn in
    ``jobs`` processes."""
    pics: dict[str, str] = {}
    drawings: list[tuple[str, tuple[dict[str, Any], Path, str]]] = []
    taken: set[str] = set()
    by_id = {c["id"]: c for c in data["claims"]}
    for r in results:
        d = r.derivation
        if d is not None and d.strategy == "packing":  # the centres of the circle packing
            p = certificate_path(out_dir, r.claim.id, taken)
            safe_mkdir(p.parent)
            body = {"claim": r.claim.id, "kind": "packing", **d.replay}
            atomic_write_text(p, json.dumps(body) + "\n")
            by_id[r.claim.id]["certificate"] = {
                "file": str(p.relative_to(out_dir)),
                "centres": len(d.replay["angles"]),
                "upper_bound": d.replay["upper_bound"],
            }
            continue
        if d is None or d.strategy != "certified-bnb":
            continue
        cert = d.replay["certificate"]
        p = certificate_path(out_dir, r.claim.id, taken)
        safe_mkdir(p.parent)
        # the file is the same bytes on every run: its time is in the report's timings
        atomic_write_text(p, json.dumps({k: v for k, v in cert.items() if k != "seconds"}) + "\n")
        by_id[r.claim.id]["certificate"] = {
            "file": str(p.relative_to(out_dir)),
            "boxes": cert["leaves"],
            "depth": cert["depth"],
            "seconds": cert["seconds"],
        }
        if draw and len(cert["variables"]) == 2:
            png = p.with_suffix(".png")
            drawings.append((r.claim.id, (cert, png, f"{r.claim.id}: {cert['leaves']} boxes")))
    if jobs > 1 and len(drawings) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as ex:
            done = list(ex.map(_draw, [t for _, t in drawings]))
    else:
        done = [_draw(t) for _, t in drawings]
    for (cid, _), png in zip(drawings, done, strict=True):
        pics[cid] = base64.b64encode(png.read_bytes()).decode()
    return pics


def _md_escape(value: object) -> object:
    """Every value a Markdown report prints, with ``& < >`` escaped: a Markdown viewer
    that renders raw HTML never sees a tag from a claim's text."""
    if value is None or isinstance(value, bool | int | float):
        return value
    s = str(value)
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _md_env() -> Environment:
    return Environment(
        loader=PackageLoader("shapeverify.reports", "templates"),
        autoescape=False,
        finalize=_md_escape,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )


def _env() -> Environment:
    return Environment(
        loader=PackageLoader("shapeverify.reports", "templates"),
        # the HTML template is report.html.j2: escape by the name's inner extension too
        autoescape=select_autoescape(
            enabled_extensions=("html", "html.j2"), default_for_string=True, default=False
        ),
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
    )


def write_reports(
    results: list[Result],
    out_dir: Path,
    *,
    title: str,
    seed: int,
    stem: str = "verification",
    elapsed: float | None = None,
    figures: bool = True,
    jobs: int = 1,
    generated_by: str = "shapeverify prove",
    figure: tuple[Any, Any, str] | Literal["seed"] | None = "seed",
    timings: bool = False,
) -> list[Path]:
    """Write ``<stem>.json``, ``<stem>.md`` and ``<stem>.html`` into ``out_dir``, atomically
    as a set (a kill leaves the previous set whole).

    The three are the same bytes on every run of the same input and versions: the wall
    times (per claim, per strategy, per certificate, in all) and the machine go to
    ``<stem>.timings.json`` beside them; with ``timings=True`` (``--timings``) they are
    also printed in the reports, as before."""
    check_name(stem, "report name")
    ensure_out_dir(out_dir)
    el = elapsed if elapsed is not None else sum(r.seconds for r in results)
    data = report_dict(results, title=title, seed=seed, elapsed=el, generated_by=generated_by)
    pictures = save_certificates(results, out_dir, data, draw=figures, jobs=jobs)
    stable, timed = split_timings(data)
    if not timings:
        data = stable
    # figure: "seed" (the seed's star, for the ledger), a user's (boundary, workspace,
    # title), or None (no figure)
    fig_args = (None, None, None) if figure == "seed" or figure is None else figure
    env = _env()
    md = _md_env().get_template("report.md.j2").render(d=data)
    mathml = {r.claim.id: r.claim.mathml() for r in results}
    page = env.get_template("report.html.j2").render(
        d=data,
        mathml=mathml,
        figure=None if not figures or figure is None else _figure_png(*fig_args),
        figure_title=SEED_FIGURE_TITLE if figure == "seed" else fig_args[2],
        pictures=pictures,
        generated=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()) if timings else None,
        esc=html.escape,
    )
    # the three files are replaced as a set: all staged first, then renamed
    with ReportSet(out_dir) as rs:
        paths = [
            rs.add(f"{stem}.json", json.dumps(data, indent=1, ensure_ascii=False) + "\n"),
            rs.add(f"{stem}.md", md),
            rs.add(f"{stem}.html", page),
            rs.add(f"{stem}.timings.json", json.dumps(timed, indent=1, ensure_ascii=False) + "\n"),
        ]
    return paths
