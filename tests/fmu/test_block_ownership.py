"""FMU blocks own their instance: copies, interconnects of one block twice,
pickling; start values; parameter names per instance; a failed load leaves
the working directory alone; a Co-Simulation FMU that terminates."""

import copy
import gc
import os
import pickle
import warnings
import zipfile

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.fmu import FMUError, fmu_block

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def _run(block, horizon=1.0, x0=None):
    return sb.simulate(block, horizon, initial_state=x0, inputs=1.0, method="rk4",
                       error_estimate=False, engine="python-control")


def _gap(a, b):
    return float(np.max(np.abs(np.asarray(a.outputs) - np.asarray(b.outputs))))


@pytest.mark.parametrize("version", [2, 3])
def test_a_copy_collected_leaves_the_original_working(fmus, version):
    block = fmu_block(fmus[version], "ME", name="plant")
    before = _run(block, x0=np.zeros(4))
    duplicate = copy.copy(block)
    assert duplicate._inst is not block._inst
    del duplicate
    gc.collect()
    assert _gap(_run(block, x0=np.zeros(4)), before) == 0.0


def test_copy_interconnect_twice_and_pickle(fmus):
    block = fmu_block(fmus[3], "ME", name="plant", params={"mass": 2.0})
    other = block.copy(name="other")
    assert other._inst is not block._inst and other.params == block.params
    twice = ct.interconnect([block, block], inplist=[], outlist=[])
    assert twice.nstates == 8
    again = pickle.loads(pickle.dumps(block))
    assert again.name == "plant" and again.params == block.params
    assert _gap(_run(again, x0=np.zeros(4)), _run(block, x0=np.zeros(4))) \
        == 0.0


def test_param_names_give_two_instances_their_own_values(fmus):
    left = fmu_block(fmus[3], "ME", name="left", param_names="left.",
                     params={"left.mass": 2.0})
    right = fmu_block(fmus[3], "ME", name="right", param_names="right.")
    assert "left.mass" in left.params and "mass" not in left.params
    both = ct.interconnect([left, right], inplist=["left.u[0]", "right.u[0]"],
                           outlist=["left.x[0]", "right.x[0]"])
    r = sb.simulate(both, 1.0, inputs=1.0, method="rk4", error_estimate=False,
                    engine="python-control")
    y = np.asarray(r.outputs)[:, -1]
    # same force, twice the mass: about half the displacement
    assert y[0] == pytest.approx(y[1] / 2.0, rel=0.05)
    renamed = fmu_block(fmus[3], "ME", param_names={"mass": "m_plant"})
    assert "m_plant" in renamed.params
    with pytest.raises(ValueError, match=r"param_names has \['weight'\]"):
        fmu_block(fmus[3], "ME", param_names={"weight": "w"})
    with pytest.raises(ValueError, match=r"param_names must map to distinct, "
                                         r"non-empty strings"):
        fmu_block(fmus[3], "ME", param_names={"mass": "damping"})
    with pytest.raises(TypeError, match=r"param_names = 3 must be a prefix"):
        fmu_block(fmus[3], "ME", param_names=3)


@pytest.mark.parametrize("interface", ["ME", "CS"])
def test_start_values_are_the_default_initial_state(fmus, interface):
    kwargs = dict(dt=0.01) if interface == "CS" else {}
    block = fmu_block(fmus[2], interface, name="plant",
                      start={"x[0]": 0.5}, **kwargs)
    x0 = block.initial_state()
    assert x0[0] == 0.5 and np.all(x0[1:] == 0.0)
    r = sb.simulate(block, 0.5, inputs=0.0, error_estimate=False,
                    engine="python-control")
    assert np.asarray(r.states)[0, 0] == 0.5


def test_a_binary_that_fails_to_load_leaves_the_working_directory(
        fmus, tmp_path, monkeypatch):
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(fmus[2]) as source, \
            zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename.startswith("binaries/") and \
                    not item.filename.endswith("/"):
                data = b"not a shared library"
            target.writestr(item, data)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FMUError, match="(cannot|could not) be loaded"):
        fmu_block(broken, "CS", dt=0.01)
    assert os.getcwd() == str(tmp_path)


def _stopping_at(block, stop):
    """Make the FMI 3 block's doStep report terminateSimulation from
    ``stop`` on (as an FMU whose stop time is ``stop`` does)."""
    step = block._do_step

    def do_step(t):
        status = step(t)
        if t >= stop - 1e-9:
            block._step_flags[1].value = True
        return status

    block._do_step = do_step


def test_a_cs_fmu_that_terminates_at_the_last_point_completes(fmus):
    block = fmu_block(fmus[3], "CS", dt=0.01, name="plant")
    _stopping_at(block, 0.5)
    T = 0.01 * np.arange(51)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        r = ct.input_output_response(block, T, 1.0, block.initial_state())
    assert np.all(np.isfinite(r.states))
    # a longer run: NaN after the termination, said once
    with pytest.warns(RuntimeWarning, match=r"terminated the simulation at "
                                            r"t = 0.5"):
        r = ct.input_output_response(block, 0.01 * np.arange(61), 1.0,
                                     block.initial_state())
    assert np.isfinite(np.asarray(r.states)[0]).sum() == 51


def test_cs_communication_points_are_t0_plus_k_h(fmus):
    block = fmu_block(fmus[2], "CS", dt=0.01, name="plant")
    T = 0.01 * np.arange(51)
    ct.input_output_response(block, T, 1.0, block.initial_state())
    # 51 updates from t = 0 (the last one past the horizon): 51 h exactly,
    # where adding h 51 times gives 0.5100000000000002
    assert block._time == 51 * 0.01


def _two_plants(fmus, **a_options):
    a = fmu_block(fmus[2], "ME", name="a", **a_options)
    b = fmu_block(fmus[2], "ME", name="b")
    inputs = [f"{name}.u[{i}]" for name in "ab" for i in range(2)]
    outputs = [f"{name}.x[0]" for name in "ab"]
    return ct.interconnect([a, b], inplist=inputs, outlist=outputs,
                           inputs=4, outputs=2, name="two_plants")


def test_two_fmu_blocks_with_one_parameter_name_are_refused_by_name(fmus):
    both = _two_plants(fmus, params={"mass": 2.0})
    with pytest.raises(ValueError, match=r"parameter 'mass' is 2.0 in block "
                                         r"'a' and 1.0 in block 'b'.*"
                                         r"param_names="):
        sb.simulate(both, 1.0, 1.0)
    # a value the run gives is every block's, as the caller chose
    same = sb.simulate(both, 1.0, 1.0, params={"mass": 4.0})
    x = np.asarray(same.outputs)[:, -1]
    assert x[0] == pytest.approx(x[1])


def test_two_fmu_blocks_with_their_own_names_run_with_their_own_values(fmus):
    both = _two_plants(fmus, params={"a.mass": 2.0}, param_names="a.")
    assert {"a.mass", "mass"} <= set(both.params)
    run = sb.simulate(both, 1.0, 1.0)
    alone = [sb.simulate(fmu_block(fmus[2], "ME", params={"mass": mass}),
                         1.0, 1.0) for mass in (2.0, 1.0)]
    x = np.asarray(run.outputs)[:, -1]
    assert x[0] == pytest.approx(np.asarray(alone[0].outputs)[0, -1],
                                 rel=1e-9)
    assert x[1] == pytest.approx(np.asarray(alone[1].outputs)[0, -1],
                                 rel=1e-9)
    assert x[0] < x[1]             # the heavier one moved less


def test_python_controls_zero_start_is_refused_where_the_fmu_starts_elsewhere(
        fmus):
    plant = fmu_block(fmus[2], "ME", start={"x[0]": 2.0})
    T = np.linspace(0.0, 0.5, 6)
    U = np.zeros((2, T.size))
    with pytest.raises(ValueError, match=r"the FMU's start values are "
                                         r"\[2.0, 0.0, 0.0, 0.0\]: "
                                         r"python-control's "
                                         r"input_output_response starts "
                                         r"from zeros.*X0=block.initial_"
                                         r"state\(\)"):
        ct.input_output_response(plant, T, U)
    given = ct.input_output_response(plant, T, U, plant.initial_state())
    assert given.outputs[0][0] == 2.0
    # sb.simulate starts from the FMU's start, or from what it is given
    for engine in ("compiled", "python-control"):
        assert sb.simulate(plant, T, U, engine=engine).outputs[0][0] == 2.0
        zeros = sb.simulate(plant, T, U, initial_state=np.zeros(4),
                            engine=engine)
        assert zeros.outputs[0][0] == 0.0
