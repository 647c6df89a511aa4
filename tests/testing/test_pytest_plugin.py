"""The pytest plugin in a fresh pytest process: the fixture, the kernel
cache option and the session's compile report."""

import pytest

pytest_plugins = ["pytester"]

LOOP = '''
import control as ct

LOOP = ct.feedback(ct.tf([4.0], [1.0, 2.0, 0.0]), name="servo")


def test_passes(assert_step_response):
    assert_step_response(LOOP, overshoot=20)


def test_fails(assert_step_response):
    assert_step_response(LOOP, overshoot=10)
'''


def test_the_fixture_passes_and_fails_with_the_png_in_tmp_path(pytester):
    pytester.makepyfile(test_loop=LOOP)
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider")
    result.assert_outcomes(passed=1, failed=1)
    text = result.stdout.str()
    assert "overshoot" in text and "<= 10 %" in text
    # the PNG is in the failing test's own tmp_path
    assert "test_fails0/step_response_servo.png" in text


@pytest.mark.slow
def test_the_cache_option_points_the_compiles_at_its_folder(pytester):
    pytest.importorskip("numba")
    folder = pytester.path / "kernels"
    pytester.makepyfile(test_compiles='''
import os

import control as ct
import numpy as np


def test_a_switching_block_compiles(assert_step_response):
    relay = ct.nlsys(lambda t, x, u, p: np.sign(u[0] - x[0]) - x[0], None,
                     inputs=1, states=1, outputs=1, name="relay")
    assert os.environ["SMTRACK_CACHE_DIR"].endswith("kernels")
    assert_step_response(relay, 5.0, final_value=(1.0, 0.05))
''')
    result = pytester.runpytest_subprocess("-p", "no:cacheprovider",
                                           f"--smtrack-cache-dir={folder}")
    result.assert_outcomes(passed=1)
    result.stdout.re_match_lines([r"smtrack_blocks: compiled [1-9]\d* "
                                  r"kernel\(s\) in [\d.]+ s, loaded \d+ "
                                  r".*kernels\)"])
    assert any(folder.iterdir())


@pytest.mark.slow
def test_the_ci_example_passes_in_a_fresh_process(pytester):
    pytest.importorskip("numba")
    from pathlib import Path

    example = Path(__file__).resolve().parents[2] / "examples" / "ci" / \
        "test_step_specs.py"
    if not example.exists():
        pytest.skip("examples/ci is not in this checkout")
    pytester.makepyfile(test_step_specs=example.read_text())
    result = pytester.runpytest_subprocess(
        "-p", "no:cacheprovider",
        f"--smtrack-cache-dir={pytester.path / 'kernels'}")
    result.assert_outcomes(passed=2)
