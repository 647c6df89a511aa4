"""numba's disk cache for the block functions a kernel calls, by content.

A diagram's kernel module is cached as a whole (:mod:`.cache`); the block
functions and helpers it calls are compiled as numba functions of their
own (:func:`.jitting.jitted`), which every new diagram with the same blocks
compiled again.  Cached here, a new diagram of known blocks (another loop
of the paper's, a test's variant, the next pursuer count of a study)
compiles only its own evaluation.

numba caches a function next to its source file, keyed by its bytecode
and that file's time stamp, and does not notice a change in a function it
calls.  :class:`ContentLocator` puts each function in a folder of the
kernel cache named by a hash of everything its machine code depends on:
its fingerprint (its code, closure values and every function it calls,
:func:`.jitting.function_fingerprint`), the engine's math, the numba
options and the numba, numpy and Python versions.  A changed function or
callee is a new folder.
"""

from __future__ import annotations

import functools
import hashlib
import os
import platform
from pathlib import Path

__all__ = ["cache_folder", "register"]

# the attribute of a function numba compiles that names its cache folder
ATTRIBUTE = "_smtrack_function_cache"


@functools.lru_cache(maxsize=None)
def register() -> None:
    """Put :class:`ContentLocator` first among numba's cache locators
    (once per process): it takes only the functions :func:`cache_folder`
    marked and leaves every other function to numba's own."""
    from numba.core.caching import CacheImpl, _CacheLocator

    class ContentLocator(_CacheLocator):
        def __init__(self, folder: str):
            self._folder = folder

        def ensure_cache_path(self):
            # private, as the kernel cache is (numba would use the umask)
            Path(self._folder).mkdir(mode=0o700, parents=True, exist_ok=True)
            super().ensure_cache_path()

        def get_cache_path(self):
            return self._folder

        def get_source_stamp(self):
            # the folder's name is the hash of the source: no stamp to check
            return os.path.basename(self._folder)

        def get_disambiguator(self):
            return ""

        @classmethod
        def from_function(cls, py_func, py_file):
            folder = getattr(py_func, ATTRIBUTE, None)
            return None if folder is None else cls(folder)

    CacheImpl._locator_classes.insert(0, ContentLocator)


def cache_folder(fingerprint: str, options: dict, lanes: bool) -> str:
    """The cache folder of a function of ``fingerprint`` compiled with
    numba ``options`` (a lane helper or not)."""
    import numba
    import numpy

    from .cache_location import cache_dir
    from ..mathlib.kernel_math import math_fingerprint

    digest = hashlib.sha256(
        f"{fingerprint} {sorted(options.items())} lanes={lanes} "
        f"{math_fingerprint()} {numba.__version__} {numpy.__version__} "
        f"{platform.python_version()}".encode()).hexdigest()[:24]
    return str(cache_dir() / "functions" / digest)
