"""Every refusal and failure, with its message; the process carries on."""

import shutil
import zipfile

import control as ct
import fmpy
import numpy as np
import pytest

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


def test_a_continuous_block_refuses_event_indicators_and_says_dt(fmus,
                                                                 tmp_path):
    events = _rewrite(fmus[2], tmp_path / "events.fmu", lambda n, d: (
        n, d.replace(b'numberOfEventIndicators="0"',
                     b'numberOfEventIndicators="1"')
        if n == "modelDescription.xml" else d))
    with pytest.raises(FMUError, match=r"1 event indicator.*cannot carry "
                                       r"the jumps.*Give dt="):
        fmu_block(events, "ME")
    # Co-Simulation handles its events inside the FMU: accepted
    assert fmu_block(events, "CS", dt=0.01).dt == 0.01


def test_a_continuous_block_refuses_time_events_and_says_dt(fmus,
                                                             monkeypatch):
    """An FMU that schedules a time event at initialization."""
    from fmpy.fmi2 import FMU2Model

    original = FMU2Model.newDiscreteStates

    def with_time_event(self):
        flags = list(original(self))
        flags[4], flags[5] = True, 1.5
        return tuple(flags)

    monkeypatch.setattr(FMU2Model, "newDiscreteStates", with_time_event)
    block = fmu_block(fmus[2], "ME")
    with pytest.raises(FMUError, match=r"time event at t = 1.5.*cannot stop "
                                       r"at it. Give dt="):
        ct.input_output_response(block, np.array([0, 0.1]), 0, np.zeros(4))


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
