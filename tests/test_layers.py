"""The package's structure: no import cycle, imports inside functions
counted, and every exception and warning in one module."""

from __future__ import annotations

import ast
from pathlib import Path

import smtrack_blocks

PACKAGE = Path(smtrack_blocks.__file__).resolve().parent
ROOT = PACKAGE.parent


def _module(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module(p): p for p in PACKAGE.rglob("*.py")}


def _imports(name: str, path: Path) -> set[str]:
    """The package's modules ``name`` imports, anywhere in its code."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                base = ".".join(base + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            for alias in node.names:
                child = f"{base}.{alias.name}"
                found.add(child if child in MODULES else base)
    return {m for m in found if m in MODULES and m != name}


def _cycles(graph: dict) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    return out


def test_the_import_graph_has_no_cycle():
    graph = {name: _imports(name, path) for name, path in MODULES.items()}
    assert _cycles(graph) == []


def test_a_cycle_would_be_found():
    # the check itself, on a made-up graph
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [
        ["a", "b", "c"]]


def test_every_exception_and_warning_is_defined_in_errors():
    defined = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and any(
                    isinstance(base, ast.Name) and (
                        base.id.endswith(("Error", "Warning", "Exception"))
                        or base.id in ("ImportError",))
                    for base in node.bases):
                defined.append((name, node.name))
    elsewhere = [(m, c) for m, c in defined if m != "smtrack_blocks.errors"]
    assert elsewhere == []
    assert len(defined) == len(smtrack_blocks.errors.__all__)


# the framework and the paper's blocks, below everything that runs them
LOWER = ("smtrack_blocks.errors", "smtrack_blocks.checks",
         "smtrack_blocks.contract", "smtrack_blocks.diagram",
         "smtrack_blocks.arguments", "smtrack_blocks.numerics",
         "smtrack_blocks.switch_functions", "smtrack_blocks.locked",
         "smtrack_blocks.potential_functions", "smtrack_blocks.equation",
         "smtrack_blocks.discontinuities", "smtrack_blocks.translate",
         "smtrack_blocks.blocks")
UPPER = ("smtrack_blocks.compiled", "smtrack_blocks.fmu",
         "smtrack_blocks.sweep", "smtrack_blocks.studies",
         "smtrack_blocks.simulation", "smtrack_blocks.engine_choice",
         "smtrack_blocks.loops", "smtrack_blocks.scenarios",
         "smtrack_blocks.reproduce", "smtrack_blocks.report",
         "smtrack_blocks.cli")


def _within(name: str, prefixes) -> bool:
    return any(name == p or name.startswith(p + ".") for p in prefixes)


def test_the_framework_and_the_blocks_import_nothing_above_them():
    upward = sorted((name, target) for name, path in MODULES.items()
                    if _within(name, LOWER)
                    for target in _imports(name, path)
                    if _within(target, UPPER))
    assert upward == []


def test_the_renamed_modules_still_answer_with_a_deprecation():
    import pytest

    import smtrack_blocks as sb

    for old, new in (("switching", "switch_functions"),
                     ("potentials", "potential_functions"),
                     ("environments", "obstacle_fields")):
        with pytest.warns(DeprecationWarning,
                          match=f"smtrack_blocks.{old} is now "
                                f"smtrack_blocks.{new}"):
            assert getattr(sb, old) is getattr(sb, new)
