"""The test FMUs: small C models over the project's shared FMI layer.

Each model is a folder of ``models/`` (``model_variables.h``, ``model.c``)
and a variable table below, from which the FMI 2 and FMI 3 model
descriptions are written; :func:`build_fmu` compiles the model with the
layer and the API file of the version and zips the FMU, as
``smtrack_blocks.fmu.export_plant`` does for the plant.
"""

from __future__ import annotations

import hashlib
import tempfile
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path


import numpy as np

from smtrack_blocks.fmu import build as builder, export, sources

MODELS = Path(__file__).parent / "models"


@dataclass(frozen=True)
class Var:
    """One variable of a test model (FMI 3 type names; FMI 2 maps them)."""

    name: str
    vr: int
    type: str
    causality: str = "local"
    variability: str = "continuous"
    initial: str | None = None
    start: object = None
    dims: tuple = ()
    derivative: int | None = None     # vr of the state
    fmi2: bool = True                 # part of the FMI 2 description


MODE = ("Mode", ("low", 1), ("mid", 2), ("high", 3))
_INTS = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64",
         "UInt64")


def _types_variables() -> list[Var]:
    names = ["x", "f32"] + [t.lower() for t in _INTS] + ["b", "mode", "vec",
                                                         "ivec"]
    types = ["Float64", "Float32", *_INTS, "Boolean", "Enumeration",
             "Float64", "Int32"]
    vrs = list(range(1, 13)) + [13, 16]
    out = []
    for name, type_, vr in zip(names, types, vrs):
        dims = (3,) if name == "vec" else (2,) if name == "ivec" else ()
        continuous = type_ in ("Float64", "Float32")
        in_fmi2 = name in ("x", "int32", "b", "mode")
        zero = "false" if type_ == "Boolean" else 1 if name == "mode" else 0
        start = " ".join(["0"] * dims[0]) if dims else zero
        out.append(Var(name, vr, type_, "input",
                       "continuous" if continuous else "discrete",
                       start=start, dims=dims, fmi2=in_fmi2))
        out.append(Var(f"{name}_out", vr + 20, type_, "output",
                       "continuous" if continuous else "discrete",
                       initial="calculated", dims=dims, fmi2=in_fmi2))
    out += [Var("total", 40, "Float64", "output", "discrete",
                initial="calculated"),
            Var("gain", 41, "Float64", "parameter", "fixed", "exact", 2.0),
            Var("offset", 42, "Int32", "parameter", "fixed", "exact", 1),
            Var("flip", 43, "Boolean", "parameter", "fixed", "exact", "true"),
            Var("label", 44, "String", "parameter", "fixed", "exact", "abc")]
    return out


SPECS = {
    "bouncing_ball": dict(
        interfaces=("ME", "CS"), nz=1, indicators=[9], stop=3.0, variables=[
            Var("h", 1, "Float64", "output", initial="exact", start=1.0),
            Var("v", 2, "Float64", "output", initial="exact", start=0.0),
            Var("der(h)", 3, "Float64", derivative=1),
            Var("der(v)", 4, "Float64", derivative=2),
            Var("g", 5, "Float64", "parameter", "fixed", "exact", 9.81),
            Var("e", 6, "Float64", "parameter", "fixed", "exact", 0.7),
            Var("v_min", 7, "Float64", "parameter", "fixed", "exact", 0.5),
            Var("bounces", 8, "Int32", "output", "discrete", "calculated"),
            Var("z", 9, "Float64", fmi2=False)]),
    "staircase": dict(
        interfaces=("ME", "CS"), stop=2.0, variables=[
            Var("period", 1, "Float64", "parameter", "fixed", "exact", 0.5),
            Var("height", 2, "Float64", "parameter", "fixed", "exact", 1.0),
            Var("count", 3, "Int32", "output", "discrete", "calculated"),
            Var("y", 4, "Float64", "output", "discrete", "calculated"),
            Var("x", 5, "Float64", "output", initial="exact", start=0.0),
            Var("der(x)", 6, "Float64", derivative=5)]),
    "counter": dict(
        interfaces=("ME", "CS"), stop=2.0, step_events=True, variables=[
            Var("k", 1, "Int32", "input", "discrete", start=1),
            Var("r", 2, "Float64", "input", start=0.0),
            Var("x", 3, "Float64", "output", initial="exact", start=0.0),
            Var("der(x)", 4, "Float64", derivative=3),
            Var("x_stop", 5, "Float64", "parameter", "fixed", "exact",
                1e300)]),
    "types": dict(interfaces=("ME", "CS"), stop=1.0,
                  variables=_types_variables()),
}


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def _fmi2_type(var: Var) -> str:
    if var.type in ("Float64", "Float32"):
        return "Real"
    if var.type in _INTS:
        return "Integer"
    return var.type


def description(model: str, version: int, token: str) -> bytes:
    """``modelDescription.xml`` of ``model`` for FMI ``version``."""
    spec = SPECS[model]
    variables = [v for v in spec["variables"] if version == 3 or v.fmi2]
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0" if version == 2 else "3.0", "modelName": model,
        ("guid" if version == 2 else "instantiationToken"): token,
        "variableNamingConvention": "structured"})
    if version == 2:
        root.set("numberOfEventIndicators", str(spec.get("nz", 0)))
    state = "canGetAndSetFMUstate" if version == 2 else "canGetAndSetFMUState"
    if "ME" in spec["interfaces"]:
        me = ET.SubElement(root, "ModelExchange", {"modelIdentifier": model,
                                                   state: "true"})
        if version == 3 and spec.get("step_events"):
            # FMI 3's default is false (FMI 2 calls it unless told not to)
            me.set("needsCompletedIntegratorStep", "true")
    if "CS" in spec["interfaces"]:
        ET.SubElement(root, "CoSimulation", {
            "modelIdentifier": model, state: "true",
            "canHandleVariableCommunicationStepSize": "true"})
    if any(v.type == "Enumeration" for v in variables):
        types = ET.SubElement(root, "TypeDefinitions")
        name, *items = MODE
        if version == 2:
            enum = ET.SubElement(ET.SubElement(types, "SimpleType",
                                               {"name": name}), "Enumeration")
        else:
            enum = ET.SubElement(types, "EnumerationType", {"name": name})
        for item, value in items:
            ET.SubElement(enum, "Item", {"name": item, "value": str(value)})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0.0", "stopTime": repr(spec["stop"]),
        "stepSize": "0.01"})
    listing = ET.SubElement(root, "ModelVariables")
    index = {}
    if version == 3:
        ET.SubElement(listing, "Float64", {
            "name": "time", "valueReference": "0",
            "causality": "independent", "variability": "continuous"})
    for var in variables:
        attrs = {"name": var.name, "valueReference": str(var.vr),
                 "causality": var.causality, "variability": var.variability}
        if var.initial:
            attrs["initial"] = var.initial
        if version == 2:
            node = ET.SubElement(listing, "ScalarVariable", attrs)
            index[var.vr] = len(index) + 1
            typed = {}
            if var.start is not None:
                typed["start"] = _text(var.start)
            if var.type == "Enumeration":
                typed["declaredType"] = MODE[0]
            if var.derivative is not None:
                typed["derivative"] = str(index[var.derivative])
            ET.SubElement(node, _fmi2_type(var), typed)
            continue
        if var.type == "Enumeration":
            attrs["declaredType"] = MODE[0]
        if var.derivative is not None:
            attrs["derivative"] = str(var.derivative)
        if var.type == "String":
            node = ET.SubElement(listing, "String", attrs)
            ET.SubElement(node, "Start", {"value": _text(var.start)})
            continue
        if var.start is not None:
            attrs["start"] = _text(var.start)
        node = ET.SubElement(listing, var.type, attrs)
        for size in var.dims:
            ET.SubElement(node, "Dimension", {"start": str(size)})
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.causality == "output"]
    derivatives = [v for v in variables if v.derivative is not None]
    unknowns = [v for v in outputs if v.initial != "exact"] + derivatives
    if version == 2:
        for tag, group in (("Outputs", outputs), ("Derivatives", derivatives),
                           ("InitialUnknowns", unknowns)):
            if group:
                node = ET.SubElement(structure, tag)
                for var in group:
                    ET.SubElement(node, "Unknown",
                                  {"index": str(index[var.vr])})
    else:
        for tag, group in (("Output", outputs),
                           ("ContinuousStateDerivative", derivatives),
                           ("InitialUnknown", unknowns)):
            for var in group:
                ET.SubElement(structure, tag, {"valueReference": str(var.vr)})
        for vr in spec.get("indicators", []):
            ET.SubElement(structure, "EventIndicator",
                          {"valueReference": str(vr)})
    ET.indent(root)
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True)


def build_fmu(model: str, version: int, folder: Path) -> Path:
    """Compile ``model`` for FMI ``version`` into ``folder/<model><v>.fmu``."""
    source = MODELS / model
    layer = sources.source_dir()
    files = [source / "model.c"] + [layer / name for name in
                                     ("fmi_layer.c", sources.API_FILES[version])]
    token = "{" + hashlib.sha256(f"{model}{version}".encode()).hexdigest()[:32] + "}"
    path = folder / f"{model}{version}.fmu"
    with tempfile.TemporaryDirectory() as temp:
        temp = Path(temp)
        (temp / "config.h").write_text(
            f'#define MODEL_VARIABLES "model_variables.h"\n'
            f"#define MODEL_IDENTIFIER {model}\n"
            f'#define INSTANTIATION_TOKEN "{token}"\n')
        import fmpy

        binary = temp / f"{model}{fmpy.sharedLibraryExtension}"
        builder.compile_shared_library(
            builder.find_compiler(), files,
            [source, temp, layer, export.fmi_include_dir()], binary)
        platform = fmpy.platform if version == 2 else fmpy.platform_tuple
        builder.write_fmu(path, {
            "modelDescription.xml": description(model, version, token),
            f"binaries/{platform}/{binary.name}": binary})
    return path


def validate(path: Path) -> list[str]:
    """fmpy's schema and rule check of the FMU's model description."""
    from fmpy.validation import validate_fmu

    return validate_fmu(str(path))


def bounce_times(h0=1.0, g=9.81, e=0.7, v_min=0.5) -> np.ndarray:
    """Impact times of the ``bouncing_ball`` model dropped from ``h0``
    (the last one brings it to rest: its rebound speed is below
    ``v_min``)."""
    t, speed = np.sqrt(2 * h0 / g), np.sqrt(2 * g * h0)
    times = [t]
    while e * speed >= v_min:
        speed *= e
        t += 2 * speed / g
        times.append(t)
    return np.array(times)
