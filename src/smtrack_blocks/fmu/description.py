"""modelDescription.xml and buildDescription.xml of the plant FMU.

Generated with :mod:`xml.etree.ElementTree` from the variable table in
:mod:`.variables`.  States x[i], v[i] are outputs with ``initial="exact"``
(their start values are the initial state); the derivatives are locals with
``initial="calculated"``.  Dependencies are declared exactly: outputs depend
on their own state only (no feed-through), ``der(x[i])`` on ``v[i]``,
``der(v[i])`` on ``v[i]`` and ``u[i]`` (and at initialization also on the
parameters of axis i).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from .variables import Variable

__all__ = ["model_description", "build_description"]

LOG_CATEGORIES = (("logStatusError", "errors (always logged)"),
                  ("logCalls", "every FMI call (debug logging)"))


def _num(value: float) -> str:
    return repr(float(value))


def _deps(n: int, var: Variable, by_name: dict[str, Variable],
          initial: bool) -> list[Variable]:
    """Knowns ``var`` depends on (outputs/derivatives of the plant)."""
    name = var.name
    if var.kind == "state":                     # an output that is a state
        return [var]
    i = name[name.index("[") + 1:name.index("]")]
    if name.startswith("der(x"):
        return [by_name[f"v[{i}]"]]
    deps = [by_name[f"v[{i}]"], by_name[f"u[{i}]"]]
    if initial:
        deps += [by_name["mass"], by_name["damping"]] + [
            by_name[f"disturbance_{p}[{i}]"]
            for p in ("amplitude", "frequency", "phase")]
    return deps


def _xml(root: ET.Element) -> bytes:
    ET.indent(root, space="  ")
    return ET.tostring(root, encoding="UTF-8", xml_declaration=True) + b"\n"


def model_description(fmi_version: int, variables: list[Variable], *,
                      n: int, model_identifier: str, token: str,
                      source_files: list[str], generation_tool: str,
                      stop_time: float, step_size: float) -> bytes:
    """The bytes of modelDescription.xml for FMI ``fmi_version`` (2 or 3)."""
    by_name = {v.name: v for v in variables}
    indicators = [v for v in variables if v.kind == "indicator"]
    description = (f"Point-mass pursuer plant, n = {n}: per axis "
                   "M x'' + c x' + a sin(w t + phi) = u")
    if fmi_version == 2:
        root = ET.Element("fmiModelDescription", {
            "fmiVersion": "2.0", "modelName": model_identifier, "guid": token,
            "description": description, "generationTool": generation_tool,
            "variableNamingConvention": "structured",
            "numberOfEventIndicators": str(len(indicators))})
        common = {"modelIdentifier": model_identifier,
                  "canGetAndSetFMUstate": "true",
                  "canNotUseMemoryManagementFunctions": "true"}
        # the plant has no step events (model_step_event is 0): importers
        # need not call fmi2CompletedIntegratorStep after each step
        model_exchange = ("ModelExchange",
                          {"completedIntegratorStepNotNeeded": "true"})
        co_simulation = ("CoSimulation",
                         {"canHandleVariableCommunicationStepSize": "true"})
        # a plant with an end stop is Model Exchange only (its exact
        # Co-Simulation step knows no wall)
        interfaces = [model_exchange] + ([] if indicators else
                                         [co_simulation])
        for tag, extra in interfaces:
            element = ET.SubElement(root, tag, {**common, **extra})
            files = ET.SubElement(element, "SourceFiles")
            for name in source_files:
                if name.endswith(".c"):
                    ET.SubElement(files, "File", {"name": name})
    else:
        root = ET.Element("fmiModelDescription", {
            "fmiVersion": "3.0", "modelName": model_identifier,
            "instantiationToken": token, "description": description,
            "generationTool": generation_tool,
            "variableNamingConvention": "structured"})
        common = {"modelIdentifier": model_identifier,
                  "canGetAndSetFMUState": "true"}
        ET.SubElement(root, "ModelExchange", common)
        if not indicators:
            ET.SubElement(root, "CoSimulation", {
                **common, "canHandleVariableCommunicationStepSize": "true"})
    cats = ET.SubElement(root, "LogCategories")
    for name, doc in LOG_CATEGORIES:
        ET.SubElement(cats, "Category", {"name": name, "description": doc})
    ET.SubElement(root, "DefaultExperiment", {
        "startTime": "0.0", "stopTime": _num(stop_time),
        "stepSize": _num(step_size)})

    model_vars = ET.SubElement(root, "ModelVariables")
    listed = [v for v in variables if fmi_version == 3 or v.kind != "time"]
    index = {v.vr: k + 1 for k, v in enumerate(listed)}   # FMI 2 indices
    ref = (lambda v: str(index[v.vr])) if fmi_version == 2 else (
        lambda v: str(v.vr))
    attrs_of = {
        "time": {"causality": "independent", "variability": "continuous"},
        "parameter": {"causality": "parameter", "variability": "fixed",
                      "initial": "exact"},
        "input": {"causality": "input", "variability": "continuous"},
        "state": {"causality": "output", "variability": "continuous",
                  "initial": "exact"},
        "derivative": {"causality": "local", "variability": "continuous",
                       "initial": "calculated"},
        "indicator": {"causality": "local", "variability": "continuous",
                      "initial": "calculated"},
    }
    for v in listed:
        attrs = {"name": v.name, "valueReference": str(v.vr),
                 "description": v.description, **attrs_of[v.kind]}
        typed = {}
        if v.start is not None:
            typed["start"] = _num(v.start)
        if v.state is not None:
            state = next(s for s in variables if s.vr == v.state)
            typed["derivative"] = ref(state)
        if fmi_version == 2:
            element = ET.SubElement(model_vars, "ScalarVariable", attrs)
            ET.SubElement(element, "Real", typed)
        else:
            ET.SubElement(model_vars, "Float64", {**attrs, **typed})

    structure = ET.SubElement(root, "ModelStructure")
    outputs = [v for v in variables if v.kind == "state"]
    derivatives = [v for v in variables if v.kind == "derivative"]

    def unknown(parent, tag, var, initial=False):
        deps = " ".join(ref(d) for d in _deps(n, var, by_name, initial))
        key = "index" if fmi_version == 2 else "valueReference"
        ET.SubElement(parent, tag, {key: ref(var), "dependencies": deps})

    if fmi_version == 2:
        groups = [ET.SubElement(structure, t) for t in
                  ("Outputs", "Derivatives", "InitialUnknowns")]
        for v in outputs:
            unknown(groups[0], "Unknown", v)
        for v in derivatives:
            unknown(groups[1], "Unknown", v)
        for v in derivatives:
            unknown(groups[2], "Unknown", v, initial=True)
    else:
        for v in outputs:
            unknown(structure, "Output", v)
        for v in derivatives:
            unknown(structure, "ContinuousStateDerivative", v)
        for v in derivatives:
            unknown(structure, "InitialUnknown", v, initial=True)
        for v in indicators:
            ET.SubElement(structure, "EventIndicator",
                          {"valueReference": ref(v)})
    return _xml(root)


def build_description(model_identifier: str, source_files: list[str]) -> bytes:
    """The bytes of FMI 3's sources/buildDescription.xml."""
    root = ET.Element("fmiBuildDescription", {"fmiVersion": "3.0"})
    config = ET.SubElement(root, "BuildConfiguration",
                           {"modelIdentifier": model_identifier})
    files = ET.SubElement(config, "SourceFileSet", {"language": "C99"})
    for name in source_files:
        if name.endswith(".c"):
            ET.SubElement(files, "SourceFile", {"name": name})
    ET.SubElement(files, "IncludeDirectory", {"name": "."})
    ET.SubElement(config, "Library", {"name": "m", "external": "true",
                                      "description": "C math library"})
    return _xml(root)
