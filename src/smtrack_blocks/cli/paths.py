"""Output paths of the commands, checked before any work starts, so that
an unwritable ``--out`` or ``--csv`` fails in a moment with the option's
name, not after the run."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["writable_folder", "writable_file"]


def writable_folder(option: str, folder) -> Path:
    """``folder``, created if missing, or :class:`OSError` naming
    ``option`` if this process cannot write a file into it."""
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as exc:
        raise OSError(f"{option} {str(folder)!r} is not a folder this "
                      f"process can write to ({exc.strerror or exc})") from None
    return path


def writable_file(option: str, file) -> Path:
    """``file``, whose folder must exist and take a new file, or
    :class:`OSError` naming ``option``; an existing file is left as it
    is."""
    path = Path(file)
    if path.is_dir():
        raise OSError(f"{option} {str(file)!r} is a folder; give a file name")
    existed = path.exists()
    try:
        with open(path, "a"):
            pass
    except OSError as exc:
        raise OSError(f"{option} {str(file)!r} cannot be written "
                      f"({exc.strerror or exc})") from None
    if not existed:
        os.remove(path)
    return path
