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

from .jitlib import (JIT_OPTIONS, LANE_JIT_OPTIONS, function_fingerprint,
                     jitted)
from .kernel_math import math_fingerprint

__all__ = ["cache_dir", "kernel_key", "load_kernel", "load_library",
           "load_batch_library", "quiet_first_class", "check_private",
           "UnsafeCacheError"]

_LOADED: dict[str, types.ModuleType] = {}


class UnsafeCacheError(PermissionError):
    """The kernel cache can be written by another user (see module doc)."""


def check_private(path: Path) -> None:
    """Refuse ``path`` unless this user owns it and no one else may write
    it (POSIX; elsewhere the platform's ACLs are the user's business).

    Raises
    ------
    UnsafeCacheError
        Naming the path, what is wrong and the fix.
    """
    if os.name != "posix" or not path.exists():
        return
    info = path.stat()
    me = os.geteuid()
    fix = (f"make it private (chown {me} and chmod go-w {str(path)!r}) or "
           f"point SMTRACK_CACHE_DIR at a directory only you can write")
    if info.st_uid != me:
        raise UnsafeCacheError(
            f"kernel cache {str(path)!r} belongs to user id {info.st_uid}, "
            f"not to this user ({me}); its code would run in this process: "
            f"{fix}")
    if info.st_mode & 0o022:
        raise UnsafeCacheError(
            f"kernel cache {str(path)!r} is writable by other users (mode "
            f"{oct(info.st_mode & 0o777)}); its code would run in this "
            f"process: {fix}")


def cache_dir() -> Path:
    """The kernel cache directory (created private if missing).

    Raises
    ------
    UnsafeCacheError
        If it, or its ``__pycache__``, can be written by another user.
    """
    env = os.environ.get("SMTRACK_CACHE_DIR")
    if env:
        path = Path(env).expanduser()
    else:
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
        path = Path(base) / "smtrack_blocks"
    if not path.exists():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.mkdir(mode=0o700, exist_ok=True)
    check_private(path)
    check_private(path / "__pycache__")
    return path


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


def load_library() -> types.ModuleType:
    """The diagram-independent adaptive integrators (:mod:`.adaptive`).

    Written to the cache directory like a diagram's kernel, so numba
    compiles it once per machine and every diagram reuses it; its file
    name is a hash of its text, so a change to it is a new file.
    """
    from . import adaptive, metrics_kernel

    with quiet_first_class():
        module, _ = load_kernel(adaptive.source(metrics_kernel.SOURCE), {})
    return module


def load_batch_library() -> types.ModuleType:
    """``adaptive_batch`` over :func:`load_library`'s integrator, compiled
    once per machine like it (see :func:`.adaptive.batch_source`)."""
    from . import adaptive

    library = load_library()
    key = Path(library.__file__).stem
    with quiet_first_class():
        module, _ = load_kernel(adaptive.batch_source(key), {
            name: getattr(library, name) for name in
            ("_integrate", "_metric_start", "_metric_finish")})
    return module
