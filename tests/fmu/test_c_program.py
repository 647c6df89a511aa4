"""The exported binary loaded and stepped by a C program, without Python."""

import shutil
import subprocess
import zipfile

import fmpy
import numpy as np
import pytest

PROGRAM = r"""
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name,
                   fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env; (void)name; (void)status; (void)category;
    fprintf(stderr, "FMU: %s\n", message);
}

#define BIND(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

int main(int argc, char **argv)
{
    void *lib;
    fmi2CallbackFunctions cb = { logger, calloc, free, NULL, NULL };
    fmi2Component c;
    const fmi2ValueReference u0 = (fmi2ValueReference)atoi(argv[3]);
    const fmi2ValueReference out[2] = { (fmi2ValueReference)atoi(argv[4]),
                                        (fmi2ValueReference)atoi(argv[5]) };
    const fmi2Real one = 1.0;
    fmi2Real y[2];
    int k;
    if (argc != 6) return 2;
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 2; }
    {
        BIND(fmi2Instantiate) BIND(fmi2SetupExperiment)
        BIND(fmi2EnterInitializationMode) BIND(fmi2ExitInitializationMode)
        BIND(fmi2SetReal) BIND(fmi2GetReal) BIND(fmi2DoStep)
        BIND(fmi2Terminate) BIND(fmi2FreeInstance)
        c = fmi2Instantiate("c", fmi2CoSimulation, argv[2], "", &cb,
                            fmi2False, fmi2False);
        if (!c) return 3;
        if (fmi2SetupExperiment(c, fmi2False, 0, 0.0, fmi2False, 0) ||
            fmi2EnterInitializationMode(c) || fmi2ExitInitializationMode(c) ||
            fmi2SetReal(c, &u0, 1, &one))
            return 4;
        for (k = 0; k < 200; k++)
            if (fmi2DoStep(c, k * 0.01, 0.01, fmi2True) != fmi2OK) return 5;
        if (fmi2GetReal(c, out, 2, y)) return 6;
        printf("%.17g %.17g\n", y[0], y[1]);
        fmi2Terminate(c);
        fmi2FreeInstance(c);
    }
    dlclose(lib);
    return 0;
}
"""


@pytest.fixture
def driver(fmus, tmp_path):
    """The FMI 2 binary unpacked, and PROGRAM compiled against fmpy's
    headers: (program, shared library)."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("needs a C compiler")
    with zipfile.ZipFile(fmus[2]) as archive:
        archive.extractall(tmp_path / "fmu")
    so = tmp_path / "fmu" / "binaries" / fmpy.platform / "smtrack_plant.so"
    source = tmp_path / "drive.c"
    source.write_text(PROGRAM)
    exe = tmp_path / "drive"
    include = fmpy.__file__.replace("__init__.py", "c-code")
    subprocess.run([cc, "-std=c99", "-I", include, str(source), "-o", str(exe),
                    "-ldl"], check=True, capture_output=True)
    return exe, so


def test_c_program_steps_the_binary(fmus, driver, analytic):
    exe, so = driver
    md = fmpy.read_model_description(str(fmus[2]))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    done = subprocess.run([str(exe), str(so), md.guid, str(vr["u[0]"]),
                           str(vr["x[0]"]), str(vr["v[0]"])],
                          capture_output=True, text=True, env={}, timeout=60)
    assert done.returncode == 0, done.stderr
    x, v = map(float, done.stdout.split())
    xa, va = analytic(np.array([2.0]), 0, 0, 1.0, 1.0, 0.0, 1.0, 0.2, 0.0)
    assert x == pytest.approx(xa[0], abs=1e-10)
    assert v == pytest.approx(va[0], abs=1e-10)


def test_c_program_sees_a_wrong_guid_refused(driver):
    """The same program, wrong token: instantiate returns NULL (exit 3)."""
    exe, so = driver
    done = subprocess.run([str(exe), str(so), "{wrong}", "9", "11", "13"],
                          capture_output=True, text=True, env={}, timeout=60)
    assert done.returncode == 3
    assert "does not match" in done.stderr
