"""The API reference (docs/api.md) lists every public name: the package's
own names and every public module, whose pages document each name of its
``__all__``; and each of those names has a docstring."""

from __future__ import annotations

import importlib
import inspect
import re
import types
from pathlib import Path

import pytest

import smtrack_blocks as sb

API = Path(__file__).resolve().parents[1] / "docs" / "api.md"
# the packages and modules whose pages the reference generates
PUBLIC_PACKAGES = ("errors", "metrics", "blocks", "compiled",
                   "compiled.engine", "simulation", "simulation.runs",
                   "simulation.batches", "simulation.step_responses", "fmu",
                   "sweep", "studies", "testing", "testing.step_specs")


def _entries() -> set[str]:
    """The names the reference's autosummary tables list (relative to
    ``smtrack_blocks``)."""
    if not API.exists():
        pytest.skip("docs/api.md is not in this checkout")
    return set(re.findall(r"^   ([A-Za-z_][\w.]*)$", API.read_text(), re.M))


def _public_modules() -> list[str]:
    return sorted({*sb._MODULES.values(), *PUBLIC_PACKAGES})


def test_every_name_of_the_package_is_listed():
    entries = _entries()
    names = [name for name in sb.__all__
             if not isinstance(getattr(sb, name), types.ModuleType)]
    assert [name for name in names if name not in entries] == []


def test_every_public_module_has_a_page():
    entries = _entries()
    assert [m for m in _public_modules() if m not in entries] == []


def test_every_public_name_has_a_docstring():
    undocumented = []
    for where in _public_modules():
        module = importlib.import_module(f"smtrack_blocks.{where}")
        for name in getattr(module, "__all__", ()):
            value = getattr(module, name)
            if (inspect.isclass(value) or inspect.isfunction(value)) \
                    and not inspect.getdoc(value):
                undocumented.append(f"{where}.{name}")
    assert undocumented == []
