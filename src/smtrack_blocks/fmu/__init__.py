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

The names are imported on first use (the command line registers its
``fmu`` commands without loading fmpy).
"""

import lazy_loader as _lazy

__getattr__, __dir__, __all__ = _lazy.attach(__name__, submod_attrs={
    "block": ["FMUCoSimulationSystem", "FMUModelExchangeSampledSystem",
              "FMUModelExchangeSystem", "fmu_block"],
    "build": ["FMUExportError"],
    "crosscheck": ["crosscheck"],
    "export": ["export_plant"],
    "loader": ["FMUError"],
})
