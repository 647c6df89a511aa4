"""A line while numba compiles or loads a diagram's code.

A diagram's first compile takes seconds; a load from the disk cache a
fraction of one.  :func:`compile_notice` says nothing unless the work is
still going after :data:`DELAY` seconds; then it writes one line, ``smtrack_blocks:
compiling <what> with numba ...`` (or ``loading <what> from the kernel
cache ...`` when the cache has it), and one more when the work is done,
with its duration.

The lines go to the ``smtrack_blocks`` logger at level INFO when logging
is configured (the logger or an ancestor has a handler), otherwise to
standard output, which Jupyter shows as plain output.
``SMTRACK_COMPILE_NOTICE=0`` in the environment, or :func:`set_enabled`,
turns them off.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import threading
import time

__all__ = ["compile_notice", "set_enabled", "DELAY", "totals"]

DELAY = 0.5          # seconds of silence before the notice appears
_ENABLED = os.environ.get("SMTRACK_COMPILE_NOTICE", "1") not in ("0", "")
_LOG = logging.getLogger("smtrack_blocks")
# this process's compile and load work, for reports (totals())
_TOTALS = {"compiled": 0, "loaded": 0, "compile_seconds": 0.0,
           "load_seconds": 0.0}
_TOTALS_LOCK = threading.Lock()


def set_enabled(enabled: bool) -> None:
    """Turn the compile notice on or off for this process."""
    global _ENABLED
    _ENABLED = bool(enabled)


def totals() -> dict:
    """What this process compiled and loaded so far: ``{'compiled',
    'loaded', 'compile_seconds', 'load_seconds'}`` (counts of kernels and
    their wall time)."""
    with _TOTALS_LOCK:
        return dict(_TOTALS)


def _emit(message: str) -> None:
    if _LOG.hasHandlers():
        _LOG.info(message)
        return
    sys.stdout.write(f"smtrack_blocks: {message}\n")
    sys.stdout.flush()


@contextlib.contextmanager
def compile_notice(what: str, cached: bool = False):
    """Announce the compile (or the load) of ``what`` if it takes longer
    than :data:`DELAY`.

    Parameters
    ----------
    what : str
        What is compiled (``"the kernel of 'loop' (7 blocks, 12 states)"``).
    cached : bool
        The disk cache has it: the line says "loading", not "compiling".
    """
    start = time.perf_counter()
    shown = threading.Event()
    lock = threading.Lock()
    finished = False

    def announce():
        with lock:
            if not finished and _ENABLED:
                _emit(f"loading {what} from the kernel cache ..." if cached
                      else f"compiling {what} with numba ...")
                shown.set()

    timer = threading.Timer(DELAY, announce)
    timer.daemon = True
    timer.start()
    failed = True
    try:
        yield
        failed = False
    finally:
        with lock:
            finished = True
        timer.cancel()
        seconds = time.perf_counter() - start
        kind = "loaded" if cached else "compiled"
        with _TOTALS_LOCK:
            _TOTALS[kind] += 1
            _TOTALS[f"{'load' if cached else 'compile'}_seconds"] += seconds
        if shown.is_set():
            _emit(f"{'loading' if cached else 'compiling'} {what} failed"
                  if failed else f"{kind} {what} in {seconds:.1f} s")
