"""numba source the generated kernel modules include, as real files (read
as text, never imported by the package)."""

from pathlib import Path

__all__ = ["text"]


def text(name: str) -> str:
    """The code of template ``name``, from its first decorator on."""
    source = (Path(__file__).parent / f"{name}.py").read_text()
    return source[source.index("\n@") + 1:]
