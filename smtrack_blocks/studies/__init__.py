"""Studies beyond the paper: each writes ``NAME.json``, its PNGs and a short
``NAME.md`` (``smtrack study NAME``).

Built so far: ``constraints`` (:func:`~.constraints.constraints`: capture
against the pursuer's speed limit).
"""

from .constraints import constraints

STUDIES = {"constraints": constraints}

__all__ = ["constraints", "STUDIES"]
