"""Every refusal and failure, with its message; the process carries on."""

import shutil
import zipfile

import control as ct
import fmpy
import numpy as np
import pytest

import smtrack_blocks as sb

from smtrack_blocks.fmu import FMUError, FMUExportError, export_plant, fmu_block
from smtrack_blocks.fmu import sources as fmu_sources


def _rewrite(src, dst, change):
    """Copy an FMU, passing each member through change(name, data)."""
    with zipfile.ZipFile(src) as a, zipfile.ZipFile(dst, "w") as b:
        for item in a.infolist():
            out = change(item.filename, a.read(item.filename))
            if out is not None:
                b.writestr(out[0], out[1])
    return dst


# ---- export -------------------------------------------------------------

def test_no_compiler(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.delenv("CC", raising=False)
    with pytest.raises(FMUExportError, match="no C compiler found.*install gcc"):
        export_plant(tmp_path / "p.fmu")
    assert list(tmp_path.iterdir()) == []


def test_failing_compile_leaves_nothing(tmp_path, monkeypatch):
    broken = tmp_path / "src"
    shutil.copytree(fmu_sources.source_dir(), broken)
    (broken / "plant.c").write_text("this is not C;\n")
    monkeypatch.setattr(fmu_sources, "source_dir", lambda: broken)
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(FMUExportError, match="compiling the FMU failed"
                       r"(.|\n)*plant.c"):
        export_plant(out / "p.fmu")
    assert list(out.iterdir()) == []


def test_existing_fmu_survives_a_failed_export(fmus, tmp_path, monkeypatch):
    target = tmp_path / "p.fmu"
    shutil.copy(fmus[2], target)
    before = target.read_bytes()
    monkeypatch.setattr(fmu_sources, "source_dir", lambda: tmp_path / "none")
    with pytest.raises(FileNotFoundError):
        export_plant(target)
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.fmu"]


@pytest.mark.parametrize("path, words", [
    ("/proc/plant.fmu", "is not writable"),
    ("{tmp}/missing/plant.fmu", "does not exist"),
    ("{tmp}/plant.zip", "must end in '.fmu'"),
])
def test_unwritable_or_bad_output_path(tmp_path, path, words):
    with pytest.raises(FMUExportError, match=words):
        export_plant(path.format(tmp=tmp_path))


@pytest.mark.parametrize("kwargs, words", [
    ({"fmi_version": 1}, "fmi_version = 1 must be 2 or 3"),
    ({"n": 0}, "dimension n = 0"),
    ({"mass": -1.0}, "mass = -1.0 must be finite and > 0"),
    ({"disturbance_phase": [0, 1, 2]}, "disturbance_phase has shape"),
    ({"model_identifier": "a-b"}, "must be a C identifier"),
])
def test_bad_export_arguments(tmp_path, kwargs, words):
    with pytest.raises(ValueError, match=words):
        export_plant(tmp_path / "p.fmu", **kwargs)


# ---- import -------------------------------------------------------------

def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="does not exist"):
        fmu_block(tmp_path / "nope.fmu")


def test_not_an_fmu(tmp_path):
    text = tmp_path / "text.fmu"
    text.write_text("hello")
    with pytest.raises(FMUError, match="is not an FMU: an FMU is a zip"):
        fmu_block(text)
    empty = tmp_path / "empty.fmu"
    with zipfile.ZipFile(empty, "w") as archive:
        archive.writestr("readme.txt", "x")
    with pytest.raises(FMUError, match="has no modelDescription.xml"):
        fmu_block(empty)


def test_broken_model_description(fmus, tmp_path):
    bad = _rewrite(fmus[2], tmp_path / "bad.fmu", lambda n, d: (
        n, d[:len(d) // 2] if n == "modelDescription.xml" else d))
    with pytest.raises(FMUError, match="broken modelDescription.xml"):
        fmu_block(bad)


def test_no_binary_for_this_platform(fmus, tmp_path):
    other = _rewrite(fmus[2], tmp_path / "win.fmu", lambda n, d: (
        n.replace(f"binaries/{fmpy.platform}/", "binaries/win64/")
        .replace(".so", ".dll"), d))
    with pytest.raises(FMUError, match=r"no binary for this machine "
                       rf"\({fmpy.platform}\).*win64"):
        fmu_block(other)


def test_fmu_error_carries_its_log(fmus):
    block = fmu_block(fmus[3], "CS", dt=0.01, params={"mass": -1.0})
    with pytest.raises(FMUError) as info:
        ct.input_output_response(block, np.array([0, 0.01, 0.02]), 0, np.zeros(4))
    message = str(info.value)
    assert "exitInitializationMode" in message
    assert "mass = -1 must be finite and > 0" in message
    assert any("mass = -1" in m for m in info.value.messages)
    # the process and the block carry on with a good value
    ok = ct.input_output_response(block, np.array([0, 0.01, 0.02]), 0, np.zeros(4),
                                  params={"mass": 1.0})
    assert np.all(np.isfinite(ok.outputs))


def test_wrong_token_is_refused_with_the_log(fmus, tmp_path):
    md = fmpy.read_model_description(str(fmus[2]))
    forged = _rewrite(fmus[2], tmp_path / "forged.fmu", lambda n, d: (
        n, d.replace(md.guid.encode(), b"{00000000-0000-0000-0000-000000000000}")
        if n == "modelDescription.xml" else d))
    with pytest.raises(FMUError, match="instantiation failed(.|\n)*does not "
                       "match this binary"):
        fmu_block(forged)


def test_python_control_refuses_event_indicators_and_names_both_ways(
        fmus, tmp_path):
    events = _rewrite(fmus[2], tmp_path / "events.fmu", lambda n, d: (
        n, d.replace(b'numberOfEventIndicators="0"',
                     b'numberOfEventIndicators="1"')
        if n == "modelDescription.xml" else d))
    block = fmu_block(events, "ME")
    assert block.has_events
    ways = r"engine='compiled'.*dt="
    with pytest.raises(FMUError, match=r"1 event indicator\(s\); python-"
                                       r"control's solvers cannot stop at its "
                                       r"events.*" + ways):
        ct.input_output_response(block, np.array([0, 0.01]), 0,
                                 block.initial_state())
    with pytest.raises(FMUError, match=ways):
        sb.simulate(block, np.array([0, 0.01]), engine="python-control")
    # Co-Simulation handles its events inside the FMU: accepted
    assert fmu_block(events, "CS", dt=0.01).dt == 0.01


def _schedule_a_time_event(monkeypatch):
    """From here on, every FMI 2 FMU's event iteration (that of its
    initialization too) schedules a time event at t = 1.5."""
    from fmpy.fmi2 import FMU2Model

    original = FMU2Model.newDiscreteStates

    def with_time_event(self):
        flags = list(original(self))
        flags[4], flags[5] = True, 1.5
        return tuple(flags)

    monkeypatch.setattr(FMU2Model, "newDiscreteStates", with_time_event)


def test_python_control_refuses_time_events_and_names_both_ways(
        fmus, monkeypatch):
    """An FMU that schedules a time event at initialization."""
    _schedule_a_time_event(monkeypatch)
    block = fmu_block(fmus[2], "ME")
    with pytest.raises(FMUError, match=r"has time events; python-control's "
                                       r"solvers cannot stop.*"
                                       r"engine='compiled'.*dt="):
        ct.input_output_response(block, np.array([0, 0.1]), 0, np.zeros(4))


def test_a_time_event_the_kernel_was_built_without_is_refused(fmus,
                                                             monkeypatch):
    """The exported plant has no events, so its kernel has no event calls;
    a run in which it schedules a time event cannot stop at it."""
    block = fmu_block(fmus[2], "ME")
    assert block.kernel_definition().events is None
    _schedule_a_time_event(monkeypatch)
    with pytest.raises(FMUError, match=r"schedules a time event, which it "
                                       r"did not when the kernel was built; "
                                       r"build the block again"):
        sb.simulate(block, np.array([0, 0.1]), initial_state=np.zeros(4),
                    engine="compiled")


def test_bad_block_arguments(fmus):
    with pytest.raises(TypeError, match="unknown parameter.*'mas'"):
        fmu_block(fmus[2], params={"mas": 1})
    with pytest.raises(ValueError, match="interface = 'XY'"):
        fmu_block(fmus[2], "XY")
    with pytest.raises(ValueError, match="dt = -1 must be"):
        fmu_block(fmus[2], "CS", dt=-1)
    with pytest.raises(ValueError, match="start value for 'mass' cannot"):
        fmu_block(fmus[2], start={"mass": 2})
    block = fmu_block(fmus[2], "CS", dt=0.1)
    with pytest.raises(ValueError, match="parameter 'mass' = nan must be"):
        ct.input_output_response(block, np.array([0, 0.1]), 0, np.zeros(4),
                                 params={"mass": float("nan")})


# ---- what a file or an argument can be -------------------------------------

@pytest.mark.parametrize("path", [None, 3])
def test_a_path_that_is_not_one_is_named(path):
    with pytest.raises(TypeError, match=rf"parameter 'path' = {path} must be "
                                        rf"the path of an .fmu file"):
        fmu_block(path)


def _zip_with(tmp_path, xml: str):
    path = tmp_path / "model.fmu"
    with zipfile.ZipFile(path, "w") as archive:
        archive.writestr("modelDescription.xml", xml)
    return path


def test_fmi_1_is_refused_as_unsupported(tmp_path):
    path = _zip_with(tmp_path, '<?xml version="1.0"?><fmiModelDescription '
                               'fmiVersion="1.0" modelName="m" guid="{1}"/>')
    with pytest.raises(FMUError, match=r"is an FMI 1.0 FMU: FMI 1.0 is not "
                                       r"supported \(FMI 2.0 and 3.0 are\)"):
        fmu_block(path)


def test_an_xml_that_is_not_fmi_is_named(tmp_path):
    path = _zip_with(tmp_path, "<html><body/></html>")
    with pytest.raises(FMUError, match=r"is not an FMU: the root element of "
                                       r"its modelDescription.xml is <html>"):
        fmu_block(path)


def test_bad_steps_integrators_and_start_values_are_named(fmus):
    # numpy's integers are steps, a bool is not one
    block = fmu_block(fmus[2], "CS", dt=np.int64(1))
    assert block.dt == 1.0
    with pytest.raises(TypeError, match=r"dt = True must be a number"):
        fmu_block(fmus[2], "CS", dt=True)
    with pytest.raises(ValueError, match=r"dt = -0.5 must be the "
                                         r"communication step"):
        fmu_block(fmus[2], "ME", dt=-0.5)
    with pytest.raises(ValueError, match=r"'integrator' has unknown key\(s\) "
                                         r"\['solver'\]; its keys are "
                                         r"\['method', 'rtol', 'atol'\]"):
        fmu_block(fmus[2], "ME", dt=0.1, integrator={"solver": "RK45"})
    with pytest.raises(ValueError, match="sets the integration of a sampled "
                                         "Model Exchange block"):
        fmu_block(fmus[2], "CS", dt=0.1, integrator={"rtol": 1e-8})
    with pytest.raises(ValueError, match=r"start value for 'x\[0\]' = 'two' "
                                         r"must be a number"):
        fmu_block(fmus[2], "ME", start={"x[0]": "two"})


def _with_binary(fmus, tmp_path, change):
    def cut(name, data):
        return name, change(data) if name.endswith(".so") else data
    return _rewrite(fmus[2], tmp_path / "changed.fmu", cut)


@pytest.mark.parametrize("change, message", [
    (lambda data: data[:len(data) // 2], "it is truncated"),
    (lambda data: data[:40], "it is not an ELF shared library|truncated"),
    (lambda data: b"#!/bin/sh\necho not a library\n",
     "it is not an ELF shared library"),
])
def test_a_cut_or_foreign_binary_is_an_exception_not_a_crash(
        fmus, tmp_path, change, message):
    import subprocess
    import sys

    broken = _with_binary(fmus, tmp_path, change)
    # in a process of its own: a dlopen that crashes must not take the
    # test run with it
    script = (f"from smtrack_blocks.fmu import fmu_block, FMUError\n"
              f"try:\n    fmu_block({str(broken)!r}, 'ME')\n"
              f"except FMUError as e:\n    print(e)\n")
    done = subprocess.run([sys.executable, "-c", script],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "the FMU's binary 'smtrack_plant.so' cannot be loaded" in \
        done.stdout
    import re
    assert re.search(message, done.stdout), done.stdout


def test_a_discrete_type_declared_continuous_loads_with_a_warning(fmus,
                                                                  tmp_path):
    from smtrack_blocks.errors import FMUStandardWarning

    extra = ('<ScalarVariable name="count" valueReference="9999" '
             'causality="local" variability="continuous">'
             '<Integer start="0"/></ScalarVariable>')

    def add(name, data):
        if name == "modelDescription.xml":
            data = data.decode().replace("</ModelVariables>",
                                         extra + "</ModelVariables>").encode()
        return name, data

    changed = _rewrite(fmus[2], tmp_path / "pythonfmu_like.fmu", add)
    with pytest.warns(FMUStandardWarning,
                      match=r"variable 'count' is of type Integer with "
                            r"variability='continuous'; FMI 2.0 allows "
                            r"continuous variability for Real variables") \
            as caught:
        block = fmu_block(changed, "ME")
    assert block.nstates == 4
    # the description is read once: one warning
    assert len([w for w in caught
                if issubclass(w.category, FMUStandardWarning)]) == 1


def _plant_binary(fmus) -> bytes:
    with zipfile.ZipFile(fmus[2]) as archive:
        name, = [n for n in archive.namelist() if n.endswith(".so")]
        return archive.read(name)


@pytest.mark.parametrize("offset, value, message", [
    (4, b"\x01", "it is a 32-bit library; this Python is 64-bit"),
    (5, b"\x02", "its byte order is not this machine's"),
    (16, b"\x02\x00", r"it is an ELF file of type 2, not a shared library"),
    (18, b"\xb7\x00", r"it is built for ELF machine 183"),
])
def test_each_rule_of_the_binary_check_is_named(fmus, tmp_path, offset,
                                                value, message):
    import platform
    import sys

    from smtrack_blocks.fmu.binary_check import check_shared_library

    if not sys.platform.startswith("linux") or \
            platform.machine() != "x86_64":
        pytest.skip("the cases are written for an x86_64 Linux binary")
    data = bytearray(_plant_binary(fmus))
    data[offset:offset + len(value)] = value
    binary = tmp_path / "smtrack_plant.so"
    binary.write_bytes(bytes(data))
    with pytest.raises(FMUError, match=r"the FMU's binary 'smtrack_plant.so'"
                                       r" cannot be loaded: " + message):
        check_shared_library(binary)
    binary.write_bytes(_plant_binary(fmus))
    check_shared_library(binary)                  # the whole one passes


@pytest.mark.parametrize("xml, message", [
    ("<fmiModelDescription", "has a broken modelDescription.xml"),
    ('<fmiModelDescription fmiVersion="4.0"/>',
     r"fmiVersion = '4.0' in its modelDescription.xml; FMI 2.0 and 3.0 are "
     r"supported"),
])
def test_a_broken_or_unknown_description_is_named(tmp_path, xml, message):
    with pytest.raises(FMUError, match=message):
        fmu_block(_zip_with(tmp_path, xml))


def test_a_co_simulation_step_and_an_integrator_of_the_wrong_kind(fmus,
                                                                  tmp_path):
    # an FMU without a default step: dt must be given
    def no_step(name, data):
        if name == "modelDescription.xml":
            data = data.replace(b'stepSize="', b'stepSizeGone="')
        return name, data

    stepless = _rewrite(fmus[2], tmp_path / "stepless.fmu", no_step)
    with pytest.raises(ValueError, match="dt = None: give the communication "
                                         "step of the Co-Simulation block"):
        fmu_block(stepless, "CS")
    with pytest.raises(TypeError, match=r"'integrator' = 'RK45' must be a "
                                        r"dict with keys"):
        fmu_block(fmus[2], "ME", dt=0.1, integrator="RK45")
