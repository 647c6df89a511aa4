/* The Python module that carries the library: smtrack_blocks loads its
 * file with ctypes and calls the smt_* functions, which release nothing
 * and need no interpreter (ctypes drops the GIL around each call). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include "smt.h"

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_integrators",
    "The compiled engine's adaptive integrators (C; called through ctypes).",
    -1, NULL, NULL, NULL, NULL, NULL};

PyMODINIT_FUNC PyInit__integrators(void)
{
    PyObject *mod = PyModule_Create(&module);
    if (mod != NULL
            && PyModule_AddIntConstant(mod, "ABI_VERSION",
                                       SMT_ABI_VERSION) < 0) {
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
