"""Where the kernel cache lives, and the ownership check that keeps
another user's code out of this process (see :mod:`.cache`)."""

from __future__ import annotations

import os
from pathlib import Path

from ...errors import UnsafeCacheError

__all__ = ["cache_dir", "check_private"]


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
