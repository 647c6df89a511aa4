"""Where the C sources of the exported plant FMU live.

The sources are the top-level ``fmu/`` folder of the repository; an installed
package carries them as the data package ``smtrack_blocks.fmu_sources``
(mapped onto ``fmu/`` in ``pyproject.toml``).  A checkout used without
installation, or an editable install made before that mapping existed, finds
them next to the package.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

__all__ = ["source_dir", "MODEL_FILES", "LAYER_FILES", "API_FILES",
           "CONFIG_TEMPLATE"]

MODEL_FILES = ("plant_variables.h", "plant.c")
LAYER_FILES = ("model.h", "fmi_layer.h", "fmi_layer.c")
API_FILES = {2: "fmi2_api.c", 3: "fmi3_api.c"}
CONFIG_TEMPLATE = "config.h.in"


def source_dir() -> Path:
    """Folder holding the FMU's C sources.

    Raises
    ------
    RuntimeError
        If neither the installed data package nor a checkout's ``fmu/``
        folder holds them.
    """
    candidates = []
    try:  # a namespace package: look at its search locations
        spec = importlib.util.find_spec("smtrack_blocks.fmu_sources")
    except ModuleNotFoundError:
        spec = None
    if spec is not None and spec.submodule_search_locations:
        candidates += [Path(p) for p in spec.submodule_search_locations]
    candidates.append(Path(__file__).resolve().parents[3] / "fmu")
    for folder in candidates:
        if (folder / "plant.c").is_file() and (folder / CONFIG_TEMPLATE).is_file():
            return folder
    raise RuntimeError(
        "the FMU C sources (plant.c, fmi_layer.c, ...) were not found in the "
        f"installed package or in {candidates[-1]}; reinstall smtrack_blocks "
        "(pip install 'smtrack_blocks[fmu]')")
