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


# The layers, bottom up: a module imports only from its own layer or below.
LAYERS = [("errors",), ("framework",), ("blocks",), ("metrics",),
          ("compiled",), ("simulation",), ("paper",),
          ("explorer", "fmu", "sweep", "studies", "testing"), ("cli",)]
RANK = {part: rank for rank, parts in enumerate(LAYERS) for part in parts}


def _layer(name: str) -> int | None:
    """The rank of module ``name``'s layer (None for the package itself)."""
    parts = name.split(".")
    return RANK[parts[1]] if len(parts) > 1 else None


def _upward(graph: dict) -> list[tuple[str, str]]:
    return sorted((name, target) for name, targets in graph.items()
                  for target in targets
                  if _layer(name) is not None and _layer(target) is not None
                  and _layer(target) > _layer(name))


def test_every_top_level_part_has_a_layer():
    tops = {name.split(".")[1] for name in MODULES if "." in name}
    assert tops == set(RANK)


def test_no_module_imports_from_a_layer_above_it():
    graph = {name: _imports(name, path) for name, path in MODULES.items()}
    assert _upward(graph) == []


def test_an_upward_import_would_be_found():
    graph = {"smtrack_blocks.blocks.smc": {"smtrack_blocks.paper.gains"},
             "smtrack_blocks.paper.loops": {"smtrack_blocks.blocks.smc"}}
    assert _upward(graph) == [("smtrack_blocks.blocks.smc",
                               "smtrack_blocks.paper.gains")]


def test_no_two_modules_share_a_name():
    # a package counts by its folder's name; __init__ files do not count
    names: dict[str, list[str]] = {}
    for name in MODULES:
        names.setdefault(name.rpartition(".")[2], []).append(name)
    twins = {short: full for short, full in names.items() if len(full) > 1}
    assert twins == {}


def test_the_short_module_names_answer():
    import smtrack_blocks as sb

    for short, where in sb._MODULES.items():
        module = getattr(sb, short)
        assert module.__name__ == f"smtrack_blocks.{where}"
        assert short in dir(sb)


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
