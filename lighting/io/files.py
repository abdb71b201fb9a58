"""The core's file access: reading a bounded regular file (`read_file`: OBJ, MTL, rigs, textures) and
writing one whole or not at all (`write_atomic`: rigs, screenshots, plots)."""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from pathlib import Path


class MeshError(ValueError):
    """A mesh file (any format) that cannot be drawn; the message names the file and what is wrong."""


class MeshWarning(UserWarning):
    """Something in a mesh file (any format) that was left out or repaired; the mesh still loads."""


def colors_not_read(path: object) -> str:
    """The note for a file that holds vertex colors, which a Mesh does not keep: the lights give its colors."""
    return f"{path}: its vertex colors are not read: the lights color the mesh (a bake writes them for other programs)"


def named(path: object, error: Exception) -> str:
    """`error`'s text naming `path` once: a loader's message usually starts with it ("x.obj:2: v: bad number")."""
    text = str(error)
    return text if text.startswith(str(path)) else f"{path}: {text}"


def read_file(path: Path, limit: int, what: str) -> bytes:
    """The bytes of a regular file of at most `limit` bytes, or ValueError saying why not (without the path).

    Opened without blocking and checked before reading, so that a pipe (which would wait for a
    writer), a device (/dev/zero never ends) or a file over the limit fails at once instead of
    hanging or filling memory. `what` names the expected file in messages ("an OBJ file").
    """
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_BINARY", 0))
    except FileNotFoundError:
        raise ValueError("no such file") from None
    except (OSError, ValueError) as e:  # ValueError: a NUL byte in the path
        if os.path.isdir(path):  # Windows does not open directories
            raise ValueError(f"is a directory, not {what}") from None
        raise ValueError(f"cannot be read: {getattr(e, 'strerror', None) or e}") from None
    try:
        problem = file_problem(os.fstat(fd), limit, what)
        if problem:
            raise ValueError(problem)
        with os.fdopen(fd, "rb", closefd=False) as f:
            data = f.read(limit + 1)
    except OSError as e:
        raise ValueError(f"cannot be read: {e.strerror or e}") from None
    finally:
        os.close(fd)
    if len(data) > limit:  # the file grew while being read
        raise ValueError(_over_limit(len(data), limit, what))
    return data


def file_problem(info: os.stat_result, limit: int, what: str) -> str | None:
    """Why a file of this status cannot be read as `what` (without the path), or None: not a regular
    file, or over `limit` bytes. For `read_file`, and for loaders whose library opens the file itself."""
    if stat.S_ISDIR(info.st_mode):
        return f"is a directory, not {what}"
    if not stat.S_ISREG(info.st_mode):
        return f"is not a regular file (a device, pipe or socket), not {what}"
    if info.st_size > limit:
        return _over_limit(info.st_size, limit, what)
    return None


def _over_limit(size: int, limit: int, what: str) -> str:
    return f"is {size / 2**20:.1f} MB, over the {limit / 2**20:g} MB limit for {what}"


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
