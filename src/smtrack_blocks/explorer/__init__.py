"""Live tuning: sliders over a loop's parameters that re-simulate and
redraw it (:func:`explore`)."""

from .live import Explorer, explore

__all__ = ["explore", "Explorer"]
