"""The transcendental functions every compiled kernel calls.

The engine computes ``tanh``, ``exp``, ``sin`` and ``cos`` with the
call-free versions of :mod:`.vmath` in *every* kernel it compiles: the
lane kernels, whose loops they let LLVM vectorise, and the scalar kernels
of single runs and of one-run-per-thread batches alike.  So a run gives
the same bits whichever path computes it.  That matters at the default
accuracy: an adaptive step is a continuous function of the state, so two
paths whose functions differ by an ulp (vmath against libm) give rows
that differ by what one ulp of initial state moves them; with the same functions everywhere the lane rows and
single ``sb.simulate`` runs are equal bit for bit.  vmath is within 2 ulp
of libm (:mod:`.vmath`), far below any step's truncation error.

What is swapped, in a function's globals (:func:`kernel_globals`, called
by :func:`.jitting.jitted` for every function it compiles):

* ``math`` (and a name bound to ``math.tanh`` and the like) becomes a
  stand-in module whose four functions are vmath's;
* ``numpy`` likewise, in a user's module only (the package's own kernels
  call ``math``; vmath is written with numpy).  In a lane kernel every
  value is a number, so the stand-in holds vmath's functions themselves;
  a scalar kernel may call ``np.sin`` on an array, so its stand-in holds
  functions that are vmath's on a real number and numpy's on anything
  else (:func:`.jitting.numpy_functions`).

The python-control engine is not touched: it calls the block functions in
Python, with libm.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import math
import sys
import types

import numpy as np

from . import vmath

__all__ = ["MATH", "STAND_INS", "kernel_globals", "math_fingerprint"]

# math's functions -> their versions in .vmath
MATH = {"tanh": "vtanh", "exp": "vexp", "sin": "vsin", "cos": "vcos"}


def _stand_in_name(module: types.ModuleType, flavour: str) -> str:
    # inside the package, so that jitting proxies the stand-in and jits the
    # vmath functions it holds
    return f"{__package__}.{flavour}_{module.__name__}"


# names of the stand-ins: math's (one for all kernels) and numpy's (one
# for lane kernels, one for scalar kernels)
STAND_INS = (_stand_in_name(math, "engine"), _stand_in_name(np, "lane"),
             _stand_in_name(np, "engine"))


@functools.lru_cache(maxsize=None)
def math_fingerprint() -> str:
    """Hash of vmath's source and this module's, their module names (a
    cached function refers to them by name), and of whether vmath's
    ``fma`` is fused on this machine (:mod:`.fma`): part of every kernel's
    cache key, since the swap is in the globals, which numba's cache does
    not see."""
    from . import fma

    digest = hashlib.sha256(inspect.getsource(vmath).encode())
    digest.update(f"{vmath.__name__} {__name__} {fma.__name__}".encode())
    digest.update(inspect.getsource(sys.modules[__name__]).encode())
    digest.update(inspect.getsource(fma).encode())
    digest.update(f"fused {fma.FUSED}".encode())
    return digest.hexdigest()[:16]


@functools.lru_cache(maxsize=None)
def _stand_in(module: types.ModuleType, lanes: bool,
              numpy_functions=None) -> types.ModuleType:
    """``module`` with tanh, exp, sin and cos swapped (one stand-in per
    module and flavour, per process); ``numpy_functions()`` gives numpy's
    for scalar kernels."""
    if module is np and not lanes:
        if numpy_functions is None:
            raise ValueError("kernel_globals: a scalar kernel outside the "
                             "package needs numpy_functions "
                             "(jitting.numpy_functions)")
        flavour, functions = "engine", numpy_functions()
    else:
        flavour = "lane" if module is np else "engine"
        functions = {name: getattr(vmath, vname)
                     for name, vname in MATH.items()}
    proxy = types.ModuleType(_stand_in_name(module, flavour))
    proxy.__dict__.update({key: value for key, value in module.__dict__.items()
                           if not key.startswith("__")})
    for name, function in functions.items():
        setattr(proxy, name, function)
    return proxy


def kernel_globals(namespace: dict, lanes: bool,
                   numpy_functions=None) -> dict:
    """A copy of a function's globals with the engine's math swapped in.

    Parameters
    ----------
    namespace : dict
        The function's ``__globals__``.
    lanes : bool
        For a lane kernel or a helper it calls (every value a number).
    numpy_functions : callable, optional
        For a scalar kernel outside this package (``lanes`` False):
        ``numpy_functions()`` gives the dispatchers that stand in for
        numpy's four functions (:func:`.jitting.numpy_functions`).

    Returns
    -------
    dict
        ``namespace`` with ``math``, and ``numpy`` outside this package,
        replaced by their stand-ins, and a name bound to one of their four
        functions by the stand-in's function (see the module doc).
    """
    own = namespace.get("__name__", "").split(".")[0] == \
        __name__.split(".")[0]
    modules = (math,) if own else (math, np)
    stand_ins = {id(module): _stand_in(module, lanes and module is np,
                                       numpy_functions)
                 for module in modules}
    swaps = {id(getattr(module, name)): getattr(stand_ins[id(module)], name)
             for module in modules for name in MATH}
    out = dict(namespace)
    for name, value in namespace.items():
        if id(value) in stand_ins and isinstance(value, types.ModuleType):
            out[name] = stand_ins[id(value)]
        elif id(value) in swaps:
            out[name] = swaps[id(value)]
    return out
