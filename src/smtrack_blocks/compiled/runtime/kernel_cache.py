"""On-disk cache of generated kernels, shared between Python processes.

Each diagram's kernel is written as a module ``k_<hash>.py`` in the cache
directory, the hash covering the generated source, the code of every block
function it calls (transitively), the engine's math (:mod:`.kernel_math`)
and the numba/numpy/Python versions.  All
its functions are ``@njit(cache=True)``, so numba stores the machine code
next to it (in ``__pycache__``); a second process that builds the same
diagram finds the same file unchanged and loads the code instead of
compiling.  A changed block function changes the hash, hence the file: numba
itself does not notice changes in called functions.

The directory is ``$SMTRACK_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/smtrack_blocks`` (default ``~/.cache/smtrack_blocks``).

Security: what is in that directory runs in this process (numba loads its
pickled machine code from ``__pycache__``).  The source executed is the one
generated in memory, never the file read back; and the directory, its
``__pycache__`` and each kernel file must belong to this user and be
writable by no one else, or :func:`cache_dir` / :func:`load_kernel` refuse
with the path and the fix.  A directory shared with other users (``/tmp``,
a team's scratch folder) would let any of them run code in every user's
process.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.machinery
import os
import platform
import sys
import tempfile
import types
import warnings
from pathlib import Path

from ...errors import UnsafeCacheError
from .cache_location import cache_dir, check_private
from .jitting import (JIT_OPTIONS, LANE_JIT_OPTIONS, function_fingerprint,
                      jitted)
from ..mathlib.kernel_math import math_fingerprint

__all__ = ["cache_dir", "cache_key", "kernel_key", "load_kernel", "is_cached",
           "entry_cached", "quiet_first_class", "check_private",
           "UnsafeCacheError"]

_LOADED: dict[str, types.ModuleType] = {}


def cache_key() -> str:
    """A name for the whole kernel cache of this installation and machine,
    for a CI cache that keeps :func:`cache_dir` between runs.

    It changes with everything the cached machine code depends on: this
    package's version, Python's, numba's and numpy's, and the CPU numba
    compiles for (its name and a hash of its features, or
    ``NUMBA_CPU_NAME``/``NUMBA_CPU_FEATURES`` when set).  Inside the cache
    each kernel's file name is a hash of its source and of the same
    versions, and numba checks the CPU again when it loads, so a cache
    restored under another key is never wrong, only unused.
    """
    import llvmlite.binding as llvm
    import numba
    import numpy

    from ... import __version__

    cpu = numba.config.CPU_NAME or llvm.get_host_cpu_name()
    features = numba.config.CPU_FEATURES or \
        llvm.get_host_cpu_features().flatten()
    digest = hashlib.sha256(features.encode()).hexdigest()[:8]
    python = ".".join(platform.python_version_tuple()[:2])
    return (f"smtrack_blocks-{__version__}-py{python}-numba{numba.__version__}"
            f"-numpy{numpy.__version__}-{platform.machine()}-{cpu}-{digest}")


def kernel_key(source: str, functions: dict) -> str:
    """Hash naming the kernel module (see module doc)."""
    import numba
    import numpy

    digest = hashlib.sha256(source.encode())
    for name in sorted(functions):
        digest.update(name.encode())
        digest.update(function_fingerprint(functions[name]).encode())
    digest.update(f"{numba.__version__} {numpy.__version__} "
                  f"{platform.python_version()} {JIT_OPTIONS} "
                  f"{LANE_JIT_OPTIONS} {math_fingerprint()}".encode())
    return digest.hexdigest()[:24]


def entry_cached(path: Path, name: str | None = None) -> bool:
    """Whether numba has cached machine code for the kernel module
    ``path`` (for its function ``name``, or any): its index file exists.

    What a compile notice says ("loading" or "compiling") rests on this;
    numba still checks the index's stamps when it loads.
    """
    pattern = f"{path.stem}.{name or '*'}-*.nbi"
    return any((path.parent / "__pycache__").glob(pattern))


def is_cached(source: str, functions: dict) -> bool:
    """Whether the kernel module of ``source`` was compiled on this
    machine before (see :func:`entry_cached`)."""
    path = cache_dir() / f"k_{kernel_key(source, functions)}.py"
    return path.exists() and entry_cached(path)


def _write_once(path: Path, text: str) -> None:
    # Rewriting would change the mtime numba checks and void its cache.
    if path.exists() and path.read_text() == text:
        return
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)


def load_kernel(source: str, functions: dict) -> tuple[types.ModuleType, Path]:
    """Import the kernel module of ``source`` (written to the cache once).

    ``functions`` (name -> plain block function) are injected as numba
    dispatchers before the module body runs.
    """
    key = kernel_key(source, functions)
    if key in _LOADED:
        return _LOADED[key], Path(_LOADED[key].__file__)
    path = cache_dir() / f"k_{key}.py"
    _write_once(path, source)
    check_private(path)
    name = f"_smtrack_kernel_{key}"
    module = types.ModuleType(name)
    module.__file__ = str(path)
    module.__loader__ = importlib.machinery.SourceFileLoader(name, str(path))
    for fname, func in functions.items():
        setattr(module, fname, jitted(func))
    # numba rebuilds a cached function's environment by importing its module
    # by name, so the module must be in sys.modules before the first call.
    sys.modules[name] = module
    # the source in memory, not the file read back: a file swapped since
    # it was written cannot run
    code = compile(source, str(path), "exec")
    with warnings.catch_warnings():
        # a diagram with an FMU block calls its instance's C functions by
        # address: numba compiles it each time instead of caching, by design
        warnings.filterwarnings("ignore", message="Cannot cache compiled")
        exec(code, module.__dict__)
    _LOADED[key] = module
    return module, path


@contextlib.contextmanager
def quiet_first_class():
    """Silence numba's 'first-class function type feature is experimental'
    (diagrams reach the library through that feature, available since
    numba 0.49), and nothing else."""
    from numba.core.errors import NumbaExperimentalFeatureWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaExperimentalFeatureWarning)
        yield
