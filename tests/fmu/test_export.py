"""The exported FMU: validation, contents, determinism, fmpy simulation."""

import shutil
import subprocess
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy.validation import validate_fmu

from smtrack_blocks.fmu import export_plant
from smtrack_blocks.fmu.variables import plant_parameters, plant_variables


@pytest.mark.parametrize("version", [2, 3])
def test_validates_without_messages(fmus, version):
    assert validate_fmu(str(fmus[version])) == []


@pytest.mark.parametrize("version", [2, 3])
def test_archive_holds_sources_and_binary(fmus, version):
    names = zipfile.ZipFile(fmus[version]).namelist()
    platform = fmpy.platform if version == 2 else fmpy.platform_tuple
    assert f"binaries/{platform}/smtrack_plant.so" in names
    for name in ("plant.c", "model.h", "fmi_layer.c", "fmi_layer.h",
                 "config.h", f"fmi{version}_api.c"):
        assert f"sources/{name}" in names
    assert ("sources/buildDescription.xml" in names) == (version == 3)
    md = fmpy.read_model_description(str(fmus[version]))
    assert md.modelExchange and md.coSimulation
    assert md.coSimulation.canGetAndSetFMUstate


@pytest.mark.skipif(shutil.which("readelf") is None, reason="needs readelf")
def test_binary_needs_only_libc_and_libm(fmus, tmp_path):
    with zipfile.ZipFile(fmus[2]) as archive:
        archive.extractall(tmp_path)
    so = next(tmp_path.glob("binaries/*/*.so"))
    dynamic = subprocess.run(["readelf", "-d", str(so)], capture_output=True,
                             text=True, check=True).stdout
    needed = {line.split("[")[1].split("]")[0] for line in dynamic.splitlines()
              if "(NEEDED)" in line}
    assert needed <= {"libc.so.6", "libm.so.6"}, needed
    assert "python" not in dynamic.lower()


def test_token_is_a_hash_of_sources_and_settings(fmus, tmp_path):
    def token(path):
        return fmpy.read_model_description(str(path)).guid

    again = export_plant(tmp_path / "again.fmu", fmi_version=2)
    heavier = export_plant(tmp_path / "heavier.fmu", fmi_version=2, mass=2.0)
    assert token(again) == token(fmus[2])
    assert token(heavier) != token(fmus[2])
    md = zipfile.ZipFile(heavier).read("modelDescription.xml")
    assert zipfile.ZipFile(again).read("modelDescription.xml") != md


def test_variables_match_the_c_layout(fmus):
    """Python's table and model.h agree (the FMU echoes every start)."""
    values = plant_parameters(2)
    table = plant_variables(2, values)
    md = fmpy.read_model_description(str(fmus[3]))
    assert [(v.name, v.valueReference) for v in md.modelVariables] == [
        (v.name, v.vr) for v in table]


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("fmi_type", ["ModelExchange", "CoSimulation"])
def test_fmpy_simulates_both_interfaces(fmus, version, fmi_type):
    result = fmpy.simulate_fmu(str(fmus[version]), fmi_type=fmi_type,
                               stop_time=2.0, output_interval=0.5,
                               start_values={"u[0]": 1.0})
    # u = 1 against sin(0.2 t): x(2) = 2 - 10 + sin(0.4) / 0.04
    expected = 2.0 - 10.0 + np.sin(0.4) / 0.04
    assert result["x[0]"][-1] == pytest.approx(expected, abs=1e-4)
    assert result["v[1]"][-1] == pytest.approx(-(1 - np.cos(0.4)) / 0.2,
                                               abs=1e-4)


def test_export_other_dimension_and_parameters(tmp_path):
    path = export_plant(tmp_path / "n3.fmu", fmi_version=3, n=3, mass=1.5,
                        disturbance_amplitude=[1.0, 0.0, 2.0])
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    starts = {v.name: v.start for v in md.modelVariables}
    assert float(starts["mass"]) == 1.5
    assert float(starts["disturbance_amplitude[2]"]) == 2.0
    assert "u[2]" in starts and len(md.derivatives) == 6


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_needs_no_completed_integrator_step(fmus, version):
    # FMI 2 says completedIntegratorStepNotNeeded="true"; fmpy reads both
    # versions into needsCompletedIntegratorStep
    md = fmpy.read_model_description(str(fmus[version]))
    assert md.modelExchange.needsCompletedIntegratorStep is False


@pytest.mark.parametrize("version, fmi_type", [(2, "ModelExchange"),
                                               (2, "CoSimulation"),
                                               (3, "CoSimulation")])
def test_logged_calls_carry_their_fmi_names(fmus, version, fmi_type):
    messages = []

    def logger(*args):
        messages.append(args[-1].decode())

    fmpy.simulate_fmu(str(fmus[version]), fmi_type=fmi_type, stop_time=0.01,
                      output_interval=0.005, debug_logging=True,
                      logger=logger)
    called = {m for m in messages if m.isidentifier()}
    assert called, messages[:5]
    prefix = f"fmi{version}"
    assert all(name.startswith(prefix) for name in called), sorted(called)
    step = "DoStep" if fmi_type == "CoSimulation" else "SetTime"
    assert f"{prefix}{step}" in called
    # an importer that reads the description skips it
    assert f"{prefix}CompletedIntegratorStep" not in called
