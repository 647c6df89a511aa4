"""numba versions of the blocks' plain kernel functions.

The block contract keeps every kernel function plain Python (so that
``import smtrack_blocks`` needs no numba).  numba resolves a function's
globals when it compiles it, and a plain helper such as
:func:`smtrack_blocks.framework.switch_functions.switch` is not callable from nopython code.
:func:`jitted` therefore compiles a *copy* of the function whose globals see
numba dispatchers instead of the plain helpers (recursively; modules of the
same package are replaced by proxies with the same substitution), and
whose ``math.tanh`` and the like are the engine's (:mod:`.kernel_math`).
The original functions are left untouched.
"""

from __future__ import annotations

import dis
import functools
import hashlib
import inspect
import marshal
import types

import numpy as np

from .jit_options import JIT_OPTIONS, LANE_JIT_OPTIONS

__all__ = ["jitted", "function_fingerprint", "reachable_functions",
           "scalar_overloads", "numpy_functions", "JIT_OPTIONS",
           "LANE_JIT_OPTIONS"]

# Libraries numba implements itself: never jit their Python functions.
_FOREIGN = ("numpy", "math", "numba", "scipy", "cmath", "builtins")

_CACHE: dict[int, object] = {}
# dispatchers by what they compile: (fingerprint, globals, lanes)
_BY_CONTENT: dict[tuple, object] = {}


def _is_foreign(module_name: str | None) -> bool:
    root = (module_name or "").split(".")[0]
    return root in _FOREIGN


def _uses(code: types.CodeType) -> tuple[set[str], set[tuple[str, str]]]:
    """Globals read by ``code`` and ``(global, attribute)`` pairs on them.

    Read from the bytecode (nested code included) so that an attribute name
    (``potentials.potential_gradient``) is not mistaken for a global of the
    same name.
    """
    globals_, attrs = set(), set()
    last_global = None
    for ins in dis.get_instructions(code):
        if ins.opname == "LOAD_GLOBAL":
            last_global = ins.argval
            globals_.add(ins.argval)
            continue
        if ins.opname in ("LOAD_ATTR", "LOAD_METHOD") and last_global:
            attrs.add((last_global, ins.argval))
        last_global = None
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            g, a = _uses(const)
            globals_ |= g
            attrs |= a
    return globals_, attrs


def _is_plain(value) -> bool:
    return isinstance(value, types.FunctionType) and not _is_foreign(
        getattr(value, "__module__", None))


def _is_own_module(value, root: str) -> bool:
    return (isinstance(value, types.ModuleType)
            and (value.__name__.split(".")[0] == root)
            and not _is_foreign(value.__name__))


def reachable_functions(func) -> list:
    """``func`` and every plain Python function it calls, transitively.

    Follows globals and attribute accesses on modules of ``func``'s own
    top-level package (``gains.switching_gain``).
    """
    seen: dict[int, object] = {}
    stack = [func]
    while stack:
        f = stack.pop()
        if id(f) in seen:
            continue
        seen[id(f)] = f
        root = (f.__module__ or "").split(".")[0]
        used, attrs = _uses(f.__code__)
        for name in used:
            value = f.__globals__.get(name)
            if _is_plain(value):
                stack.append(value)
        for cell in f.__closure__ or ():
            if _is_plain(cell.cell_contents):
                stack.append(cell.cell_contents)
        for name, attr in attrs:
            value = f.__globals__.get(name)
            if _is_own_module(value, root) and _is_plain(
                    getattr(value, attr, None)):
                stack.append(getattr(value, attr))
    return list(seen.values())


_FINGERPRINTS: dict[tuple, tuple] = {}


def _value_repr(value) -> str:
    """A closure value as the cache key sees it: an array by its dtype,
    shape and bytes (numpy's repr rounds to 8 digits and elides long
    arrays, and numba freezes the array into the code as it is)."""
    if isinstance(value, np.ndarray):
        data = hashlib.sha256(np.ascontiguousarray(value).tobytes())
        return f"<ndarray {value.dtype} {value.shape} {data.hexdigest()}>"
    return repr(value)


def _closure_repr(func) -> str:
    """The closure's values; a function among them by its own fingerprint
    (code, closure and callees), not by its address."""
    return "[" + ", ".join(
        f"<function {function_fingerprint(c.cell_contents)}>"
        if _is_plain(c.cell_contents) and c.cell_contents is not func
        else _value_repr(c.cell_contents)
        for c in func.__closure__ or ()) + "]"


def function_fingerprint(func) -> str:
    """Hash of the code of ``func`` and everything it calls (cache key part).

    Memoized per code object, globals and closure values: the block
    factories make a new closure per block from one code object, and
    reading the sources again cost ~7 ms per diagram.
    """
    func = getattr(func, "py_func", func)       # a numba dispatcher
    closure = _closure_repr(func)
    key = (id(func.__code__), id(func.__globals__), closure)
    hit = _FINGERPRINTS.get(key)
    if hit is not None and hit[0] is func.__code__:
        return hit[1]
    value = _fingerprint(func)
    # the code object is kept so that its id is not reused
    _FINGERPRINTS[key] = (func.__code__, value)
    return value


def _fingerprint(func) -> str:
    digest = hashlib.sha256()
    for f in sorted(reachable_functions(func),
                    key=lambda g: (g.__module__ or "", g.__qualname__)):
        digest.update(f"{f.__module__}:{f.__qualname__}".encode())
        try:
            digest.update(inspect.getsource(f).encode())
        except (OSError, TypeError):
            digest.update(marshal.dumps(f.__code__))
        if f.__closure__:
            digest.update(_closure_repr(f).encode())
    return digest.hexdigest()


@functools.lru_cache(maxsize=None)
def scalar_overloads() -> None:
    """Teach numba ``np.clip`` on numbers (it implements it for arrays
    only): a user's ``ct.nlsys`` saturates a scalar input with it, as
    python-control's own examples do.  Once per process, before the first
    kernel compiles; numpy's semantics, NaN propagating."""
    from numba.core import types
    from numba.extending import overload

    @overload(np.clip)
    def _clip_numbers(a, a_min, a_max):
        if not all(isinstance(v, types.Number) for v in (a, a_min, a_max)):
            return None

        def clip(a, a_min, a_max):
            r = a_min if a < a_min else a
            r = a_max if r > a_max else r
            if a != a or a_min != a_min or a_max != a_max:
                r = a + a_min + a_max           # NaN, as numpy gives
            return r
        return clip


@functools.lru_cache(maxsize=None)
def numpy_functions() -> dict:
    """numpy's four functions for scalar kernels: vmath's on a real number
    (an int or bool as numpy would, converted to float), numpy's own on
    an array, a complex number or with an out array (``np.exp(x, out)``).
    numba dispatchers, each calling a stub whose overload picks by the
    arguments' types when the caller compiles."""
    import numba
    from numba.core import types as nbtypes
    from numba.extending import overload

    from ..mathlib import vmath
    from ..mathlib.kernel_math import MATH

    real = (nbtypes.Float, nbtypes.Integer, nbtypes.Boolean)

    def dispatcher(on_number, on_other):
        def stub(x, out=None):
            raise NotImplementedError("compiled by numba only")

        @overload(stub, jit_options=JIT_OPTIONS)
        def typed(x, out=None):
            if out is None or isinstance(out, nbtypes.NoneType):
                if isinstance(x, real):
                    return lambda x, out=None: on_number(float(x))
                return lambda x, out=None: on_other(x)
            return lambda x, out=None: on_other(x, out)

        return numba.njit(lambda x, out=None: stub(x, out), **JIT_OPTIONS)

    return {name: dispatcher(jitted(getattr(vmath, vname)), getattr(np, name))
            for name, vname in MATH.items()}


def jitted(func, lanes: bool = False):
    """A numba dispatcher for ``func`` with its plain helpers jitted too.

    Parameters
    ----------
    func : function
        A block kernel function ``(t, x, u, p, out)`` or a helper.
    lanes : bool
        Lane code: compiled to be inlined by LLVM, with numpy's functions
        taken for functions of numbers (:func:`.kernel_math.kernel_globals`;
        every kernel gets :mod:`.vmath`'s ``tanh`` and the like); implied
        for a kernel rewritten by :func:`.lanes.lane_kernel`.

    Returns
    -------
    numba.core.registry.CPUDispatcher
    """
    import numba

    if isinstance(func, numba.core.dispatcher.Dispatcher):
        return func
    scalar_overloads()
    lanes = lanes or hasattr(func, "__lane_source__")
    key = (id(func), lanes)
    hit = _CACHE.get(key)
    if hit is not None and hit[0] is func:
        return hit[1]
    # Blocks built by one factory with equal structure (the N pursuers of
    # an enclosing loop) are one function to numba: same code, closure
    # values, callees and globals (the fingerprint is the disk cache's).
    content = (function_fingerprint(func), id(func.__globals__), lanes)
    same = _BY_CONTENT.get(content)
    if same is not None and same[0].__globals__ is func.__globals__:
        _CACHE[key] = (func, same[1])
        return same[1]
    from ..mathlib.kernel_math import STAND_INS, kernel_globals

    root = (func.__module__ or "").split(".")[0]
    used, attrs = _uses(func.__code__)
    namespace = kernel_globals(func.__globals__, lanes, numpy_functions)
    for name in used:
        value = namespace.get(name)
        if _is_plain(value) and value is not func:
            namespace[name] = jitted(value, lanes)
        elif _is_own_module(value, root) or (
                # a user's kernel lives outside the package; the vmath
                # functions of its stand-ins are jitted all the same
                isinstance(value, types.ModuleType)
                and value.__name__ in STAND_INS):
            namespace[name] = _proxy(value, {a for g, a in attrs if g == name},
                                     lanes)
    # A kernel may call a function it closes over (a sampled block calls
    # the continuous block's update): that one is jitted too.
    closure = tuple(
        types.CellType(jitted(cell.cell_contents, lanes))
        if _is_plain(cell.cell_contents) and cell.cell_contents is not func
        else cell for cell in func.__closure__ or ()) or None
    copy = types.FunctionType(func.__code__, namespace, func.__name__,
                              func.__defaults__, closure)
    copy.__qualname__ = func.__qualname__
    copy.__module__ = func.__module__
    copy.__doc__ = func.__doc__
    options = LANE_JIT_OPTIONS if lanes else JIT_OPTIONS
    cacheable = _cacheable(copy)
    if cacheable:
        # compiled once per machine, for every diagram that calls it
        from . import function_cache

        function_cache.register()
        setattr(copy, function_cache.ATTRIBUTE,
                function_cache.cache_folder(content[0], options, lanes))
    dispatcher = numba.njit(copy, cache=cacheable, **options)
    _CACHE[key] = (func, dispatcher)
    _BY_CONTENT[content] = (func, dispatcher)
    return dispatcher


def _cacheable(func) -> bool:
    """Whether numba can cache ``func`` on disk: it comes from a file (a
    function made by ``exec`` has no source to key it by) and its closure
    values pickle (numba keys the cache by them; an FMU block's ctypes
    pointers do not, and an address would be wrong in the next process
    anyway)."""
    import os

    from numba.core.serialize import dumps

    name = func.__code__.co_filename
    if name.startswith("<") or not os.path.exists(name):
        return False
    if func.__closure__:
        try:
            dumps(tuple(cell.cell_contents for cell in func.__closure__))
        except Exception:        # noqa: BLE001 - whatever will not pickle
            return False
    return True


def _proxy(module: types.ModuleType, names: set[str],
           lanes: bool = False) -> types.ModuleType:
    """Stand-in for ``module`` whose used functions are dispatchers."""
    proxy = types.ModuleType(module.__name__)
    proxy.__dict__.update(module.__dict__)
    for attr in names:
        value = module.__dict__.get(attr)
        if _is_plain(value):
            setattr(proxy, attr, jitted(value, lanes))
    return proxy


