"""Writing a file whole or not at all: the one atomic save behind rig files, screenshots and plots."""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path


def write_atomic(path: str | Path, data: bytes) -> None:
    """Replace `path` with `data` so that a reader sees the old file or the new one, never a part.

    The bytes go to a synced temporary file in the same directory, renamed over `path`, then the
    directory is synced (where the OS allows). Writing through a symlink replaces the file it points
    to; an existing file keeps its permission bits, a new one gets what the umask gives. On any
    failure, Ctrl+C included, the temporary file is removed and the old file left as it was; an
    OSError names `path`, not the temporary file, and keeps its subclass (FileNotFoundError...).
    ValueError for a path no file can have (a NUL byte in it)."""
    target = Path(os.path.realpath(path))
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            with contextlib.suppress(FileNotFoundError):  # a new file: the umask decided
                os.chmod(tmp, stat.S_IMODE(os.stat(target).st_mode))
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
            raise
    except OSError as e:
        if e.errno is None or not e.strerror:
            raise OSError(f"{path}: {e}") from None
        raise OSError(e.errno, e.strerror, str(path)) from None  # OSError picks the subclass from errno
    _sync_directory(target.parent)


def _sync_directory(directory: Path) -> None:
    """Make the rename durable where the OS allows syncing a directory (POSIX); best effort."""
    if not hasattr(os, "O_DIRECTORY"):
        return
    try:
        fd = os.open(directory, os.O_RDONLY | os.O_DIRECTORY)
    except OSError:
        return
    try:
        with contextlib.suppress(OSError):
            os.fsync(fd)
    finally:
        os.close(fd)
