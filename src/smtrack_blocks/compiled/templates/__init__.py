"""numba source the generated kernel modules include, as real files (read
as text, never imported by the package).

A template is a module that stands alone for readers and linters: its
imports, and placeholders for the names the generated module defines,
come first; the line ``CUT`` follows, and what is below it is the text
the generated modules get.
"""

from pathlib import Path

__all__ = ["CUT", "text"]

# the line after which a template's text starts
CUT = "# ---- templates.text(): the generated module's text from here on ----"


def _source(name: str) -> str:
    return (Path(__file__).parent / f"{name}.py").read_text()


def text(name: str) -> str:
    """The code of template ``name``: what follows its line ``CUT``."""
    _, cut, tail = _source(name).partition(f"\n{CUT}\n")
    if not cut:
        raise ValueError(f"template {name!r} has no line {CUT!r}")
    return tail

