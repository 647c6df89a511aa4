"""FMUs: export the pursuer plant, import any FMU as a python-control block.

* :func:`export_plant` writes an FMI 2.0 or 3.0 FMU (Model Exchange and
  Co-Simulation) of the point-mass plant, compiled from C by the system
  compiler.
"""

from .build import FMUExportError
from .export import export_plant

__all__ = ["export_plant", "FMUExportError"]
