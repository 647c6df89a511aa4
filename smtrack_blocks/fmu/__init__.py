"""FMUs: export the pursuer plant, import any FMU as a python-control block.

* :func:`export_plant` writes an FMI 2.0 or 3.0 FMU (Model Exchange and
  Co-Simulation) of the point-mass plant, compiled from C by the system
  compiler.
* :func:`fmu_block` loads any FMI 2.0 / 3.0 FMU as a python-control system
  (Model Exchange: continuous, or sampled with its events handled when
  given ``dt``; Co-Simulation: discrete, dt = communication step), with
  signals and parameters of every numeric type.
* :func:`crosscheck` runs the paper's dynamic loop with the Python plant and
  with the FMU plant and reports the deviations.
"""

from .block import (FMUCoSimulationSystem, FMUModelExchangeSampledSystem,
                    FMUModelExchangeSystem, fmu_block)
from .build import FMUExportError
from .crosscheck import crosscheck
from .export import export_plant
from .loader import FMUError

__all__ = ["export_plant", "fmu_block", "crosscheck", "FMUError",
           "FMUExportError", "FMUModelExchangeSystem",
           "FMUModelExchangeSampledSystem", "FMUCoSimulationSystem"]
