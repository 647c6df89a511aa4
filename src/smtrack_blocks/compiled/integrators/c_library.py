"""The adaptive integrators, compiled ahead of time: a C library.

Dormand-Prince 5(4) with its fourth-order dense output (scipy's ``RK45``
step control and initial step) and Bogacki-Shampine 3(2) with Hermite
dense output (scipy's ``RK23``), every switch locked between located zero
crossings of its signal and sliding where the field pushes back from both
sides.  The sources are in ``csrc/``; ``pip install`` builds them into the
extension module ``smtrack_blocks.compiled._integrators``, whose file this
module loads with :mod:`ctypes`.  A diagram reaches the library as three
numba ``cfunc`` s (:mod:`.fused_source`) whose addresses go into an
``smt_model`` (:class:`Model`), so only the diagram's own code is compiled
on a new machine.

:func:`integrate` is one run, :func:`run_rows` many runs spread over a
:class:`concurrent.futures.ThreadPoolExecutor` (ctypes releases the GIL
for each call), and :func:`lane_functions` the entry points the lane
groups of :mod:`.adaptive_groups` call from numba code.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import importlib
import sys
import threading
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from ...errors import IntegratorsMissing
from ...framework.numerics import ADAPTIVE_SCHEMES

__all__ = ["METHODS", "STATUS", "EVENT_KINDS", "FMU_EVENT_CAUSES", "Model",
           "integrate", "run_rows", "lane_functions", "library",
           "IntegratorsMissing", "interruptible", "stop_flag_array",
           "run_on_threads", "NFIGURES"]

# scheme -> method code of the library
METHODS = {scheme: code for code, scheme in enumerate(ADAPTIVE_SCHEMES)}

STATUS = {
    0: "finished",
    1: "the state became non-finite",
    2: "the adaptive step fell below the spacing of floating-point numbers",
    3: "a switch chatters without sliding (Zeno): its signal keeps "
       "crossing zero at one instant",
    4: "the sliding switches' equivalent values are not determined "
       "(singular system)",
    5: "the integrator could not allocate its scratch memory",
    6: "interrupted",
    7: "an FMU ended the simulation (terminateSimulation)",
    8: "an FMU's event handling returned an error",
}

EVENT_KINDS = {0: "crossing", 1: "sliding starts", 2: "sliding ends",
               3: "FMU event", 4: "FMU event, states re-initialised"}
# an FMU event's cause, logged as switch number -1 - cause
FMU_EVENT_CAUSES = ("FMU state event", "FMU time event", "FMU step event",
                    "FMU discrete inputs at the start")

# figures a batch row gets (metric_accumulators's METRIC_NAMES and SCALE_NAMES)
NFIGURES = 10

_ABI_VERSION = 3

_P = ctypes.c_void_p
_I = ctypes.c_int64
_F = ctypes.c_double


class _Model(ctypes.Structure):
    _fields_ = [("eval_dx", _P), ("eval_all", _P), ("outputs", _P),
                ("nx", _I), ("ny", _I), ("nu", _I), ("no", _I),
                ("nind", _I), ("rows", _P), ("slot_ptr", _P),
                ("slot_idx", _P), ("event", _P), ("nzi", _I),
                ("zrows", _P)]


class _Record(ctypes.Structure):
    _fields_ = [("store", _I), ("Xo", _P), ("Yo", _P), ("ycols", _I),
                ("So", _P), ("Lo", _P), ("Ro", _P), ("srows", _I),
                ("scols", _I), ("metric", _I), ("acc", _P), ("mi", _P),
                ("mf", _P), ("EV", _P), ("ev_cap", _I)]


_SIGNATURES = {
    "smt_integrate": (_I, [_P, _I, _P, _I, _P, _P, _I, _F, _F, _F, _P, _P]),
    "smt_run_rows": (None, [_P, _I, _P, _I, _P, _P, _I, _F, _F, _F, _I, _P,
                            _P, _I, _P, _P, _I, _I, _P, _P, _P, _I, _I]),
    "smt_run_row": (_I, [_P, _I, _P, _I, _P, _P, _I, _F, _F, _F, _I, _P, _P,
                         _I, _P, _P, _I, _I, _P, _P, _P]),
    "smt_lane_start": (_I, [_P, _I, _F, _P, _P, _P, _F, _F, _F, _F, _P, _P,
                            _P, _P]),
    "smt_lane_event": (_I, [_P, _F, _F, _F, _F, _F, _P, _P, _P, _P, _F, _F,
                            _P, _P, _P, _P]),
    "smt_margin": (_F, [_I, _P, _P, _P, _P, _P, _F]),
    "smt_metric_start": (None, [_P, _I]),
    "smt_metric_add": (None, [_P, _I, _F, _P, _P, _P, _P, _P]),
    "smt_metric_finish": (None, [_P, _P, _I, _P, _P, _I, _I]),
    "smt_abi_version": (_I, []),
}


@functools.lru_cache(maxsize=None)
def library() -> ctypes.CDLL:
    """The loaded C library, its functions typed.

    Raises
    ------
    IntegratorsMissing
        If the extension was not built, with how to build it.
    """
    try:
        module = importlib.import_module(f"{__package__}._integrators")
    except ImportError as err:
        raise IntegratorsMissing(
            f"the compiled engine's integrator library "
            f"({__package__}._integrators) is not built ({err}); it is C, "
            f"built by pip when smtrack_blocks is installed: install a C "
            f"compiler (gcc or clang) and reinstall, or use "
            f"engine='python-control'") from None
    lib = ctypes.CDLL(module.__file__)
    for name, (restype, argtypes) in _SIGNATURES.items():
        function = getattr(lib, name)
        function.restype = restype
        function.argtypes = argtypes
    if lib.smt_abi_version() != _ABI_VERSION:
        raise IntegratorsMissing(
            f"the integrator library {module.__file__} is of ABI version "
            f"{lib.smt_abi_version()}, this package expects {_ABI_VERSION}: "
            f"reinstall smtrack_blocks")
    return lib


def _address(array: np.ndarray | None, dtype) -> int | None:
    """The data address of ``array``, which must be C-contiguous ``dtype``
    (the library reads it by that layout)."""
    if array is None:
        return None
    if array.dtype != dtype or not array.flags.c_contiguous:
        raise TypeError(f"the integrator library needs C-contiguous "
                        f"{np.dtype(dtype)} arrays, not {array.dtype} "
                        f"{'C' if array.flags.c_contiguous else 'strided'}")
    return array.ctypes.data if array.size else None


def _bools(array: np.ndarray) -> np.ndarray:
    # numpy's bool is one byte, as the library's uint8_t
    return array.view(np.uint8)


class Model:
    """One diagram as the library takes it: its ``smt_model``.

    Parameters
    ----------
    module : module
        The diagram's loaded kernel module (:mod:`.fused_source`'s source): its
        cfuncs ``eval_dx_c``, ``eval_all_c``, ``outputs_c`` and sizes
        ``NX``, ``NY``, ``NU``, ``NO``; with FMU events, ``event_c`` and
        ``ZROWS``, the rows of ``U`` holding the event indicators.
    switches : Switches
        The diagram's switches (:mod:`.switches`).
    """

    def __init__(self, module, switches):
        zrows = getattr(module, "ZROWS", ())
        self.zrows = np.ascontiguousarray(zrows or [0], dtype=np.int64)
        self.nzi = len(zrows)
        event = getattr(module, "event_c", None)
        # the arrays are kept here: the struct holds their addresses only
        self.rows = np.ascontiguousarray(switches.rows, dtype=np.int64)
        self.slot_ptr = np.ascontiguousarray(switches.slot_ptr,
                                             dtype=np.int64)
        self.slot_idx = np.ascontiguousarray(switches.slot_idx,
                                             dtype=np.int64)
        if self.slot_idx.size == 0:
            self.slot_idx = np.zeros(1, dtype=np.int64)
        self.nind = int(self.rows.shape[0])
        self.nx, self.no = int(module.NX), int(module.NO)
        self._cfuncs = (module.eval_dx_c, module.eval_all_c, module.outputs_c,
                        event)
        self.struct = _Model(
            module.eval_dx_c.address, module.eval_all_c.address,
            module.outputs_c.address, self.nx, int(module.NY),
            int(module.NU), self.no, self.nind,
            self.rows.ctypes.data if self.nind else None,
            self.slot_ptr.ctypes.data, self.slot_idx.ctypes.data,
            event.address if event is not None else None, self.nzi,
            self.zrows.ctypes.data)

    @property
    def address(self) -> int:
        """Address of the ``smt_model`` (for the lane groups)."""
        return ctypes.addressof(self.struct)


def _stop_flag() -> ctypes.c_int32:
    return ctypes.c_int32.in_dll(library(), "smt_stop")


@functools.lru_cache(maxsize=None)
def stop_flag_array() -> np.ndarray:
    """The library's stop flag as a one-entry int32 array over its memory:
    the fixed-step numba kernels take it as an argument and read it every
    1024 steps, so that :func:`interruptible` stops them too."""
    flag = _stop_flag()
    return np.ctypeslib.as_array(
        (ctypes.c_int32 * 1).from_address(ctypes.addressof(flag)))


# a call of fewer steps is made directly: it ends before a wait for it
# would matter, and a thread costs a short run more than the check
DIRECT_STEPS = 100_000


def interruptible(function, *args, steps: int | None = None):
    """``function(*args)``, a call into the library or into a numba kernel
    that reads :func:`stop_flag_array`, stopped by Ctrl-C.

    ``steps``, the call's work in steps if known: below
    :data:`DIRECT_STEPS` the call is made directly.

    A signal reaches Python only between bytecodes, never inside a C call,
    so in the main thread the call runs on a helper thread (ctypes and
    ``nogil`` kernels release the GIL) while this one waits in short
    sleeps; on ``KeyboardInterrupt`` the stop flag ends every run at its
    next step (the kernels' at their next 1024), and the interrupt is
    raised again once the call has returned.  An exception the call raises
    is raised here.  Elsewhere (a worker thread) the call is made directly.
    """
    if threading.current_thread() is not threading.main_thread() or \
            (steps is not None and steps < DIRECT_STEPS):
        return function(*args)
    outcome = {}

    def call():
        try:
            outcome["value"] = function(*args)
        except BaseException as err:     # carried to the caller's thread
            outcome["error"] = err

    worker = threading.Thread(target=call, daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(0.05)
    except KeyboardInterrupt:
        _stop(worker.join)
        raise
    if "error" in outcome:
        raise outcome["error"]
    return outcome["value"]


def _stop(wait) -> None:
    """Raise the stop flag, ``wait()`` for the runs to end, lower it."""
    flag = _stop_flag()
    flag.value = 1
    try:
        wait()
    finally:
        flag.value = 0


@contextlib.contextmanager
def raised_in_kernels():
    """The first exception a block raised inside a call into the library.

    numba cannot carry an exception out of a ``cfunc``: it reports it as
    unraisable and the call goes on with whatever the block had written.
    Inside this context such a report is kept instead, and it raises the
    stop flag, so the run ends at its next step; the caller re-raises it.

    Yields
    ------
    list
        Empty, or the exception after the call.
    """
    caught = []
    previous = sys.unraisablehook

    def keep(unraisable):
        # numba names its context as the object, in a string
        if "numba" in str(unraisable.object) and \
                isinstance(unraisable.exc_value, Exception):
            if not caught:
                caught.append(unraisable.exc_value)
                _stop_flag().value = 1
        else:
            previous(unraisable)

    sys.unraisablehook = keep
    try:
        yield caught
    finally:
        sys.unraisablehook = previous
        if caught:
            _stop_flag().value = 0


def integrate(method: int, model: Model, T, x0, P, rtol, atol, max_step,
              store, Xo, Yo, So, Lo, Ro, metric, acc, mi, mf, EV,
              info) -> int:
    """One run (the signature of the numba ``adaptive_run`` it replaced).

    ``Xo``/``Yo`` (``nT`` rows), ``So``/``Lo``/``Ro`` (``nT`` rows, or 0
    without switches) get what ``store`` records, ``acc`` what ``metric``
    accumulates (layout of ``mi``, ``mf`` and ``acc``: :mod:`.metric_accumulators`),
    ``EV`` the first events (time, switch, kind) and ``info`` the counters.
    Returns the status (:data:`STATUS`); an exception a block raised is
    raised again, with a note of the last output time reached.
    """
    lib = library()
    f8, i8 = np.float64, np.int64
    rec = _Record(int(bool(store)), _address(Xo, f8), _address(Yo, f8),
                  Yo.shape[1], _address(So, f8), _address(_bools(Lo), np.uint8),
                  _address(Ro, f8), So.shape[0], So.shape[1],
                  int(bool(metric)), _address(acc, f8), _address(mi, i8),
                  _address(mf, f8), _address(EV, f8), EV.shape[0])
    with raised_in_kernels() as caught:
        status = interruptible(
            lib.smt_integrate, ctypes.byref(model.struct), int(method),
            _address(T, f8), T.shape[0], _address(x0, f8), _address(P, f8),
            P.shape[0], float(rtol), float(atol), float(max_step),
            ctypes.byref(rec), _address(info, i8))
    if caught:
        reached = T[max(int(info[4]) - 1, 0)]
        caught[0].add_note(f"raised in the compiled engine's adaptive run, "
                           f"at a time t <= {reached:g}")
        raise caught[0]
    return int(status)


def _threads() -> int:
    import numba

    return numba.get_num_threads()


def run_rows(method: int, model: Model, T, X0, PP, rtol, atol, max_step,
             store, XS, YS, mi, mf, nacc, M, OK, INFO) -> None:
    """Many runs, metrics only (the signature of the numba
    ``adaptive_batch`` it replaced): row ``r`` of ``X0``/``PP`` in, row
    ``r`` of ``M`` (figures), ``OK``, ``INFO`` (8 counters) and, with
    ``store``, of ``XS``/``YS`` out.  The rows are spread over
    ``numba.get_num_threads()`` threads."""
    lib = library()
    f8, i8 = np.float64, np.int64
    runs = X0.shape[0]
    ycols = YS.shape[2] if store else 1
    args = (ctypes.byref(model.struct), int(method), _address(T, f8),
            T.shape[0], _address(X0, f8), _address(PP, f8), PP.shape[1],
            float(rtol), float(atol), float(max_step), int(bool(store)),
            _address(XS, f8) if store else None,
            _address(YS, f8) if store else None, ycols, _address(mi, i8),
            _address(mf, f8), int(nacc), M.shape[1], _address(M, f8),
            _address(_bools(OK), np.uint8), _address(INFO, i8))
    with raised_in_kernels() as caught:
        _spread_rows(lib, args, runs)
    if caught:
        caught[0].add_note("raised in a run of the compiled engine's "
                           "adaptive batch")
        raise caught[0]


def _spread_rows(lib, args, runs) -> None:
    """``smt_run_rows`` over the runs, on ``numba.get_num_threads()``
    threads."""
    workers = min(_threads(), runs)
    if workers <= 1:
        interruptible(lib.smt_run_rows, *args, 0, runs)
        return
    # small tasks: a free thread takes the next, so unequal runs balance
    size = max(1, runs // (4 * workers))
    run_on_threads([functools.partial(lib.smt_run_rows, *args, a,
                                      min(a + size, runs))
                    for a in range(0, runs, size)], workers)


def run_on_threads(calls, workers: int) -> None:
    """Each of ``calls`` (callables without arguments) on a pool of
    ``workers`` threads, a free thread taking the next.  On Ctrl-C the
    calls not started are cancelled, the stop flag ends those running at
    their next step, and the interrupt is raised once they have
    returned."""
    with ThreadPoolExecutor(max_workers=workers) as pool:
        tasks = [pool.submit(call) for call in calls]
        try:
            for done in tasks:
                done.result()
        except KeyboardInterrupt:
            for task in tasks:
                task.cancel()
            _stop(lambda: [task.result() for task in tasks
                           if not task.cancelled()])
            raise


# numba signatures of the entry points the lane groups call (in the
# names of numba.types; every pointer an uintp)
LANE_SIGNATURES = {
    "smt_lane_start": "int64(uintp, int64, float64, uintp, uintp, uintp, "
                      "float64, float64, float64, float64, uintp, uintp, "
                      "uintp, uintp)",
    "smt_lane_event": "int64(uintp, float64, float64, float64, float64, "
                      "float64, uintp, uintp, uintp, uintp, float64, "
                      "float64, uintp, uintp, uintp, uintp)",
    "smt_run_row": "int64(uintp, int64, uintp, int64, uintp, uintp, int64, "
                   "float64, float64, float64, int64, uintp, uintp, int64, "
                   "uintp, uintp, int64, int64, uintp, uintp, uintp)",
}


@functools.lru_cache(maxsize=None)
def lane_functions() -> tuple:
    """``(smt_lane_start, smt_lane_event, smt_run_row)`` as numba
    first-class functions (numba's wrapper address protocol): the lane
    groups receive them as arguments, so that their cached code holds no
    address."""
    from numba.core.sigutils import normalize_signature
    from numba.core.types import WrapperAddressProtocol

    class CFunction(WrapperAddressProtocol):
        def __init__(self, name: str, signature):
            self.name = name
            self._signature = signature
            self._address = ctypes.cast(getattr(library(), name),
                                        ctypes.c_void_p).value

        def __wrapper_address__(self):
            return self._address

        def signature(self):
            return self._signature

    functions = []
    for name, text in LANE_SIGNATURES.items():
        args, result = normalize_signature(text)
        functions.append(CFunction(name, result(*args)))
    return tuple(functions)
