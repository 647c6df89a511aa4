"""Export the point-mass pursuer plant as an FMU (FMI 2.0 or 3.0).

The FMU holds Model Exchange and Co-Simulation, a binary for this machine
compiled from the C sources in ``fmu/`` by the system C compiler (libc and
libm only), those sources under ``sources/`` (plus FMI 3's
``buildDescription.xml``) and a ``modelDescription.xml`` generated here.
"""

from __future__ import annotations

import hashlib
import json
import re
import tempfile
from pathlib import Path

import numpy as np

from . import build, description, sources
from .variables import plant_parameters, plant_variables

__all__ = ["export_plant", "fmi_include_dir"]

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def fmi_include_dir() -> Path:
    """fmpy's folder of the official FMI 2.0 / 3.0 headers."""
    try:
        import fmpy
    except ImportError:
        raise build.FMUExportError(
            "exporting an FMU needs fmpy for the FMI headers: pip install "
            "'smtrack_blocks[fmu]'") from None
    folder = Path(fmpy.__file__).parent / "c-code"
    if not (folder / "fmi3Functions.h").is_file():
        raise build.FMUExportError(f"the FMI headers are missing from {folder}; "
                                   f"reinstall fmpy")
    return folder


def _c_list(values) -> str:
    return ", ".join(repr(float(v)) for v in values)


def _token(files: dict[str, bytes], settings: dict) -> str:
    """GUID / instantiation token: a hash of the sources and the settings."""
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name] + b"\0")
    digest.update(json.dumps(settings, sort_keys=True).encode())
    h = digest.hexdigest()
    return f"{{{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}}}"


def export_plant(path, fmi_version: int = 2, n: int = 2, mass=1.0,
                 damping=0.0, disturbance_amplitude=1.0,
                 disturbance_frequency=0.2, disturbance_phase=0.0, *,
                 model_identifier: str = "smtrack_plant",
                 compiler: str | None = None, stop_time: float = 60.0,
                 step_size: float = 1e-3, wall: float | None = None,
                 wall_restitution: float = 0.5,
                 wall_rest_speed: float = 0.01) -> Path:
    """Export the point-mass plant ``M x'' + c x' + a sin(w t + phi) = u``.

    Parameters
    ----------
    path : str or path-like
        Output file, ending in ``.fmu``.  Written atomically.
    fmi_version : {2, 3}
        FMI version.
    n : int
        Dimension (number of axes), fixed in the binary.
    mass, damping : float
        Start values of the parameters ``mass`` (> 0) and ``damping``
        (>= 0).
    disturbance_amplitude, disturbance_frequency, disturbance_phase :
        float or array_like (n,)
        Start values of the per-axis parameters
        ``disturbance_amplitude[i]`` etc. (default: the paper's sin(0.2 t)).
    model_identifier : str
        C identifier naming the binary.
    compiler : str, optional
        C compiler (default: ``$CC``, cc, gcc or clang).
    stop_time, step_size : float
        The DefaultExperiment.
    wall : float, optional
        An end stop on axis 0 at ``x[0] = wall`` (parameter ``wall``): the
        mass rebounds with ``wall_restitution`` times its impact speed and
        stays on the wall once that speed is below ``wall_rest_speed``
        while the force pushes it there.  Its two event indicators make the
        FMU Model Exchange only: a continuous block on the compiled
        engine, or ``fmu_block(path, 'ME', dt=h)``, a sampled block that
        handles the events itself.

    Returns
    -------
    pathlib.Path
        The written FMU.

    Raises
    ------
    ValueError, TypeError
        For a bad argument (named in the message).
    FMUExportError
        No C compiler, a failing compile, or an unwritable output path.
    """
    from ..framework.checks import check_dimension
    from .. import __version__

    if fmi_version not in (2, 3) or isinstance(fmi_version, bool):
        raise ValueError(f"fmi_version = {fmi_version!r} must be 2 or 3")
    n = check_dimension(n)
    if not isinstance(model_identifier, str) or not _IDENTIFIER.match(
            model_identifier):
        raise ValueError(f"model_identifier = {model_identifier!r} must be a "
                         f"C identifier (letters, digits, '_')")
    for name, value in (("stop_time", stop_time), ("step_size", step_size)):
        if not np.isfinite(value) or value <= 0:
            raise ValueError(f"{name} = {value!r} must be finite and > 0")
    values = plant_parameters(n, mass, damping, disturbance_amplitude,
                              disturbance_frequency, disturbance_phase,
                              wall, wall_restitution, wall_rest_speed)
    out = build.check_output_path(Path(path))
    cc = build.find_compiler(compiler)
    include = fmi_include_dir()

    src = sources.source_dir()
    names = list(sources.MODEL_FILES + sources.LAYER_FILES) + [
        sources.API_FILES[fmi_version]]
    files = {f"sources/{name}": (src / name).read_bytes() for name in names}
    settings = {"fmi_version": fmi_version, "n": n,
                "model_identifier": model_identifier,
                "mass": values["mass"], "damping": values["damping"],
                **{k: values[k].tolist() for k in (
                    "disturbance_amplitude", "disturbance_frequency",
                    "disturbance_phase")}}
    has_wall = values["wall"] is not None
    if has_wall:
        settings.update({k: values[k] for k in (
            "wall", "wall_restitution", "wall_rest_speed")})
    token = _token(files, settings)
    config = (src / sources.CONFIG_TEMPLATE).read_text()
    for key, value in {
            "SETTINGS": json.dumps(settings, sort_keys=True),
            "N": str(n), "IDENTIFIER": model_identifier, "TOKEN": token,
            "MASS": repr(values["mass"]), "DAMPING": repr(values["damping"]),
            "AMPLITUDE": _c_list(values["disturbance_amplitude"]),
            "FREQUENCY": _c_list(values["disturbance_frequency"]),
            "PHASE": _c_list(values["disturbance_phase"]),
            "WALL": "1" if has_wall else "0",
            **{key: repr(values[name]) if has_wall else "0.0"
               for key, name in (("WALL_POSITION", "wall"),
                                 ("RESTITUTION", "wall_restitution"),
                                 ("REST_SPEED", "wall_rest_speed"))}}.items():
        config = config.replace(f"@{key}@", value)
    files["sources/config.h"] = config.encode()
    source_names = [name for name in names] + ["config.h"]

    variables = plant_variables(n, values)
    files["modelDescription.xml"] = description.model_description(
        fmi_version, variables, n=n, model_identifier=model_identifier,
        token=token, source_files=source_names,
        generation_tool=f"smtrack_blocks {__version__}",
        stop_time=stop_time, step_size=step_size)
    if fmi_version == 3:
        files["sources/buildDescription.xml"] = description.build_description(
            model_identifier, source_names)

    import fmpy
    platform = fmpy.platform if fmi_version == 2 else fmpy.platform_tuple
    library = f"{model_identifier}{fmpy.sharedLibraryExtension}"
    with tempfile.TemporaryDirectory(prefix="smtrack_fmu_") as tmp:
        tmp = Path(tmp)
        (tmp / "sources").mkdir()
        for name, data in files.items():
            if name.startswith("sources/"):
                (tmp / name).write_bytes(data)
        binary = tmp / library
        c_files = [tmp / "sources" / name for name in source_names
                   if name.endswith(".c")]
        build.compile_shared_library(cc, c_files, [tmp / "sources", include],
                                     binary)
        files[f"binaries/{platform}/{library}"] = binary.read_bytes()
        build.write_fmu(out, files)
    return out
