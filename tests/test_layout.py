"""Layout (#19): no import cycles among the project's modules (runtime imports, function-
level ones included; ``if TYPE_CHECKING:`` blocks excepted)."""

from __future__ import annotations

import ast
from pathlib import Path

import networkx as nx

ROOT = Path(__file__).resolve().parents[1]


def _modules() -> dict[str, Path]:
    mods = {}
    for pkg in ("shapeverify", "planners", "proofs"):
        for f in (ROOT / pkg).rglob("*.py"):
            parts = f.relative_to(ROOT).with_suffix("").parts
            if pkg != "shapeverify":  # installed as shapeverify.planners / .proofs
                parts = ("shapeverify", *parts)
            name = ".".join(parts)
            mods[name.removesuffix(".__init__")] = f
    return mods


def _runtime_nodes(tree: ast.AST):  # type: ignore[no-untyped-def]
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip |= {id(n) for n in ast.walk(node)}
    return [n for n in ast.walk(tree) if id(n) not in skip]


def test_no_import_cycles() -> None:
    mods = _modules()
    g = nx.DiGraph()
    for name, f in mods.items():
        pkg = name if f.name == "__init__.py" else name.rsplit(".", 1)[0]
        for node in _runtime_nodes(ast.parse(f.read_text())):
            targets: list[str] = []
            if isinstance(node, ast.ImportFrom):
                base = (
                    pkg.split(".")[: len(pkg.split(".")) - (node.level - 1)] if node.level else []
                )
                mod = ".".join(base + ([node.module] if node.module else []))
                subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in mods]
                targets = subs or [mod]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            for t in targets:
                if t in mods and t != name:
                    g.add_edge(name, t)
    cycles = sorted(nx.simple_cycles(g), key=len)
    assert not cycles, f"import cycles: {cycles[:5]}"
