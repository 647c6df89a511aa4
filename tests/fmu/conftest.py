"""Fixtures of the FMU tests: the plant exported once per session."""

import shutil

import numpy as np
import pytest
from scipy.linalg import expm

pytest.importorskip("fmpy")

if shutil.which("cc") is None and shutil.which("gcc") is None:
    pytest.skip("no C compiler on this machine", allow_module_level=True)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    """FMI version -> path of the default exported plant FMU (n = 2)."""
    from smtrack_blocks.fmu import export_plant

    folder = tmp_path_factory.mktemp("fmus")
    return {v: export_plant(folder / f"plant{v}.fmu", fmi_version=v)
            for v in (2, 3)}


@pytest.fixture(scope="session")
def analytic():
    """The analytic step response (see :func:`analytic_response`)."""
    return analytic_response


def analytic_response(t, x0, v0, u, mass, damping, amp, freq, phase):
    """x(t), v(t) of M x'' + c x' + a sin(w t + phi) = u, constant u.

    The plant with the disturbance's generator appended,
    z = (x, v, sin(w t + phi), cos(w t + phi), u / M), is z' = A z, so
    z(t) = expm(A t) z(0): exact up to rounding.
    """
    k, g = damping / mass, amp / mass
    a = np.zeros((5, 5))
    a[0, 1] = 1.0
    a[1, 1], a[1, 2], a[1, 4] = -k, -g, 1.0
    a[2, 3], a[3, 2] = freq, -freq
    z0 = np.array([x0, v0, np.sin(phase), np.cos(phase), u / mass])
    t = np.atleast_1d(np.asarray(t, float))
    steps = np.diff(t)
    if len(t) > 1 and np.allclose(steps, steps[0], rtol=1e-12, atol=0):
        # uniform grid: propagate with one exponential (rounding ~1e-14)
        phi, z = expm(a * steps[0]), expm(a * t[0]) @ z0
        out = [z]
        for _ in steps:
            z = phi @ z
            out.append(z)
        out = np.array(out)
    else:
        out = np.array([expm(a * s) @ z0 for s in t])
    return out[:, 0], out[:, 1]


@pytest.fixture(scope="session")
def test_fmus(tmp_path_factory):
    """(model, FMI version) -> path of the test FMUs of ``testmodels``."""
    from testmodels import SPECS, build_fmu

    folder = tmp_path_factory.mktemp("test_fmus")
    return {(model, v): build_fmu(model, v, folder)
            for model in SPECS for v in (2, 3)}


from testmodels import bounce_times  # noqa: E402,F401 (the tests' import)
