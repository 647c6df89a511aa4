"""Compile the FMU's C sources and write the .fmu archive atomically."""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path
from typing import Mapping, Sequence

from ..errors import FMUExportError

__all__ = ["FMUExportError", "find_compiler", "compile_shared_library",
           "check_output_path", "write_fmu"]


def find_compiler(compiler: str | None = None) -> str:
    """Path of the C compiler: ``compiler``, else ``$CC``, cc, gcc, clang.

    Raises
    ------
    FMUExportError
        If none is found, saying what to install.
    """
    wanted = [compiler] if compiler else [os.environ.get("CC"), "cc", "gcc",
                                          "clang"]
    for name in wanted:
        if name:
            path = shutil.which(name)
            if path:
                return path
    tried = compiler if compiler else "$CC, cc, gcc, clang"
    raise FMUExportError(
        f"no C compiler found (tried {tried}): exporting an FMU compiles C "
        "sources; install gcc or clang (Debian/Ubuntu: apt-get install gcc; "
        "macOS: xcode-select --install) or set CC to a compiler")


def compile_shared_library(compiler: str, sources: Sequence[Path],
                           include_dirs: Sequence[Path], output: Path) -> None:
    """Build ``output`` (a shared library) from C99 ``sources`` with libm.

    Raises
    ------
    FMUExportError
        If the compiler fails, with its command and diagnostics.
    """
    command = [compiler, "-std=c99", "-O2", "-fPIC", "-shared",
               "-fvisibility=hidden"]
    for folder in include_dirs:
        command += ["-I", str(folder)]
    command += [str(s) for s in sources] + ["-lm", "-o", str(output)]
    try:
        done = subprocess.run(command, capture_output=True, text=True,
                              timeout=300)
    except OSError as exc:
        raise FMUExportError(f"the C compiler {compiler!r} could not be "
                             f"run: {exc}") from exc
    if done.returncode != 0 or not output.is_file():
        raise FMUExportError(
            f"compiling the FMU failed (exit code {done.returncode}) with "
            f"command:\n  {' '.join(command)}\ncompiler output:\n"
            f"{done.stderr.strip() or done.stdout.strip()}")


def check_output_path(path: Path) -> Path:
    """Return ``path`` resolved if an FMU can be written there.

    Raises
    ------
    FMUExportError
        If the folder is missing or not writable, or ``path`` is a folder.
    """
    path = Path(path).expanduser().resolve()
    if path.suffix.lower() != ".fmu":
        raise FMUExportError(f"output path {str(path)!r} must end in '.fmu'")
    if path.is_dir():
        raise FMUExportError(f"output path {str(path)!r} is a directory; give "
                             f"a file name ending in '.fmu'")
    folder = path.parent
    if not folder.is_dir():
        raise FMUExportError(f"output folder {str(folder)!r} does not exist; "
                             f"create it or choose another path")
    unwritable = FMUExportError(f"output path {str(path)!r} is not "
                                f"writable; fix the permissions or choose "
                                f"another path")
    if path.exists() and not os.access(path, os.W_OK):
        raise unwritable
    try:  # the real test (os.access says yes to root on read-only mounts)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as exc:
        raise unwritable from exc
    return path


def write_fmu(path: Path, files: Mapping[str, bytes | Path]) -> None:
    """Zip ``files`` (archive name -> bytes or file) to ``path`` atomically.

    The archive is written next to ``path`` under a temporary name and
    renamed only when complete, so a failure leaves no partial FMU.  Entries
    are sorted and time-stamped 1980-01-01 so equal inputs give equal bytes.
    """
    handle, temp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part",
                                    dir=path.parent)
    os.close(handle)
    try:
        with zipfile.ZipFile(temp, "w", zipfile.ZIP_DEFLATED) as archive:
            for name in sorted(files):
                data = files[name]
                if isinstance(data, Path):
                    data = data.read_bytes()
                info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
                info.compress_type = zipfile.ZIP_DEFLATED
                info.external_attr = 0o644 << 16
                archive.writestr(info, data)
        os.replace(temp, path)
    except BaseException:
        try:
            os.unlink(temp)
        except FileNotFoundError:
            pass
        raise
