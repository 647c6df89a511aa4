"""engine='auto' takes the path that answers first, as documented in
smtrack_blocks.simulation.engine_choice, and choose_engine compiles nothing."""

import os
import subprocess
import sys
import textwrap

import control as ct
import numpy as np
import pytest

import smtrack_blocks as sb
from smtrack_blocks.simulation import engine_choice

pytest.importorskip("numba")

CI_LOOP = textwrap.dedent("""
    import control as ct, numpy as np
    plant = ct.tf([1.0], [1.0, 1.0], inputs="u", outputs="y", name="plant")
    lag = ct.tf([1.0], [0.05, 1.0], inputs="v", outputs="u", name="lag")
    pi = ct.tf([2.0, 1.0], [1.0, 0.0], inputs="e", outputs="v", name="pi")
    error = ct.summing_junction(["r", "-y"], "e", name="error")
    loop = ct.interconnect([plant, lag, pi, error], inputs="r",
                           outputs="y")
    T = np.linspace(0.0, 5.0, 5001)
""")


def _ci_loop():
    namespace: dict = {}
    exec(CI_LOOP, namespace)
    return namespace["loop"], namespace["T"]


def test_an_lti_diagram_is_solved_exactly_and_equals_python_control():
    loop, T = _ci_loop()
    ours = sb.step_response(loop, T)
    theirs = ct.step_response(loop, T)
    assert ours.solver["method"] == "exact"
    assert "LTI" in ours.solver["choice"]
    assert ours.companion is None if hasattr(ours, "companion") else True
    np.testing.assert_array_equal(np.squeeze(ours.outputs),
                                  np.squeeze(theirs.outputs))
    # and with inputs linear between the points, as python-control means U
    U = np.sin(3.0 * T)
    run = sb.simulate(loop, T, inputs=U)
    ref = ct.forced_response(loop, T, U, return_states=True)
    np.testing.assert_allclose(run.outputs, np.squeeze(ref.outputs),
                               rtol=0, atol=1e-14)
    assert run.solver["exact"] and run.companion is None


@pytest.mark.slow
def test_a_fresh_process_with_an_empty_cache_answers_as_python_control(
        tmp_path):
    # the CI example as a user's test runs it: a new process, no kernels
    script = CI_LOOP + textwrap.dedent("""
        import smtrack_blocks as sb
        r = sb.step_response(loop, T)
        print(repr(np.asarray(r.outputs).tolist()))
        print(sorted(m for m in ("numba", "llvmlite") if m in __import__(
            "sys").modules))
    """)
    env = {**os.environ, "SMTRACK_CACHE_DIR": str(tmp_path / "cache")}
    done = subprocess.run([sys.executable, "-c", script], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    lines = done.stdout.strip().splitlines()
    loop, T = _ci_loop()
    expected = np.squeeze(ct.step_response(loop, T).outputs)
    np.testing.assert_array_equal(np.array(eval(lines[-2])), expected)
    assert lines[-1] == "[]"                 # nothing compiled, no numba
    assert "compil" not in done.stdout + done.stderr


def _smooth_loop(name, ki=1.0):
    # a nonlinear plant (cubic drag) under a PI law: no switch to locate
    # (abs(x[1]) would be one; ki is part of the diagram's structure: a new
    # kernel per value)
    plant = ct.nlsys(
        lambda t, x, u, p: [x[1], u[0] - p["c"] * x[1] ** 3 - x[0]],
        lambda t, x, u, p: [x[0]], inputs=["f"], outputs=["y"],
        states=2, name="plant", params={"c": 0.3})
    pi = ct.tf([2.0, ki], [1.0, 0.0], inputs="e", outputs="f", name="pi")
    error = ct.summing_junction(["r", "-y"], "e", name="error")
    return ct.interconnect([plant, pi, error], inputs="r", outputs="y",
                           name=name)


def test_a_small_smooth_diagram_answers_on_python_control_before_any_compile(
        tmp_path, monkeypatch):
    monkeypatch.setenv("SMTRACK_CACHE_DIR", str(tmp_path))   # a new machine
    loop = _smooth_loop("smooth_first", ki=1.125)
    ours = sb.step_response(loop, 5.0)
    assert ours.solver["engine"] == "python-control"
    assert ours.solver["method"] == "RK45" and ours.solver["rtol"] == 1e-7
    assert "smooth" in ours.solver["choice"]
    compiled = sb.step_response(loop, 5.0, engine="compiled")
    # the same method and step control at the same tolerances
    assert np.max(np.abs(np.asarray(ours.outputs)
                         - np.asarray(compiled.outputs))) < 1e-6
    # its kernel is loaded now: the next call runs compiled
    again = sb.step_response(loop, 5.0)
    assert again.solver["engine"] == "compiled"
    assert "loaded" in again.solver["choice"]


def test_a_smooth_run_that_outlasts_the_compile_is_taken_over(tmp_path,
                                                              monkeypatch):
    # python-control is given no time at all: the compiled engine answers
    monkeypatch.setenv("SMTRACK_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(engine_choice, "_COMPILE_BASE", 0.0)
    monkeypatch.setattr(engine_choice, "_COMPILE_PER_BLOCK", 0.0)
    monkeypatch.setattr(engine_choice, "_COMPILE_PER_LTI", 0.0)
    loop = _smooth_loop("smooth_taken_over", ki=1.25)
    ours = sb.simulate(loop, 5.0, inputs=1.0)
    assert ours.solver["engine"] == "compiled"
    assert "had not answered" in ours.solver["choice"]


@pytest.mark.parametrize("key", ["fig1", "fig3", "fig7"])
def test_the_papers_loops_run_compiled_to_locate_their_switches(key):
    scenario = sb.scenarios.get(key)
    system = scenario.system()
    T = np.linspace(0.0, 1.0, 1001)
    how = engine_choice.plan(system, "auto", None, T, discrete=False)
    assert how.engine == "compiled" and how.method is None
    assert "switch" in how.choice or "kernel" in how.choice


def test_choose_engine_compiles_nothing(tmp_path, monkeypatch):
    from smtrack_blocks.compiled import engine

    monkeypatch.setenv("SMTRACK_CACHE_DIR", str(tmp_path))
    lag = ct.nlsys(lambda t, x, u, p: [-p["a"] * x[0] + u[0]], None,
                   inputs=1, states=1, outputs=1, name="never_compiled",
                   params={"a": 1.7})
    structures = len(engine._STRUCTURES)
    assert sb.choose_engine(lag) == "compiled"
    assert len(engine._STRUCTURES) == structures
    assert not list(tmp_path.glob("k_*.py"))


def test_exact_needs_an_lti_system():
    lag = ct.nlsys(lambda t, x, u, p: -x + u, None, inputs=1, states=1,
                   outputs=1, name="nonlinear_lag")
    with pytest.raises(ValueError, match=r"parameter 'method' = 'exact' "
                                         r"needs an LTI system"):
        sb.simulate(lag, 1.0, method="exact")
