"""One line on standard error while numba compiles.

A first compile of a diagram takes seconds (numba's type inference and
LLVM), a load from the disk cache a fraction of one.  A silent pause of
8-16 s in a notebook reads as a hang, and a line for every cache load is
noise, so :func:`compile_notice` says nothing unless the work is still going
after :data:`DELAY` seconds; then it writes ``smtrack_blocks: compiling
<what> ...`` and, when done, ``done in 8.3 s`` on the same line.  Standard
error shows in a terminal and in Jupyter alike.  ``SMTRACK_COMPILE_NOTICE=0``
in the environment, or :func:`set_enabled`, turns it off.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
import time

__all__ = ["compile_notice", "set_enabled", "DELAY"]

DELAY = 0.5          # seconds of silence before the notice appears
_ENABLED = os.environ.get("SMTRACK_COMPILE_NOTICE", "1") not in ("0", "")


def set_enabled(enabled: bool) -> None:
    """Turn the compile notice on or off for this process."""
    global _ENABLED
    _ENABLED = bool(enabled)


@contextlib.contextmanager
def compile_notice(what: str):
    """Announce a compile of ``what`` if it takes longer than DELAY.

    Parameters
    ----------
    what : str
        What is compiled (``"the kernel of 'loop' (7 blocks, 12 states)"``).
    """
    if not _ENABLED:
        yield
        return
    start = time.perf_counter()
    shown = threading.Event()
    lock = threading.Lock()

    def announce():
        with lock:
            if not finished:
                sys.stderr.write(f"smtrack_blocks: compiling {what} with "
                                 f"numba ... ")
                sys.stderr.flush()
                shown.set()

    finished = False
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
        if shown.is_set():
            seconds = time.perf_counter() - start
            sys.stderr.write("failed\n" if failed else
                             f"done in {seconds:.1f} s\n")
            sys.stderr.flush()
