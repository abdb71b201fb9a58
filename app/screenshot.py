"""Screenshots: read the frame back from GL and write it as a PNG without ever leaving half a file."""

from __future__ import annotations

import contextlib
import io
import os
import secrets
import time
from pathlib import Path

import numpy as np
from OpenGL import GL
from PIL import Image


def read_pixels(width: int, height: int) -> np.ndarray:
    """The back buffer (the frame just drawn, before the swap) as (height, width, 3) uint8, top row first."""
    if width <= 0 or height <= 0:
        return np.zeros((max(height, 0), max(width, 0), 3), dtype=np.uint8)
    GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
    GL.glReadBuffer(GL.GL_BACK)
    data = GL.glReadPixels(0, 0, width, height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE)
    return np.flipud(np.frombuffer(data, dtype=np.uint8).reshape(height, width, 3)).copy()


def save_png(pixels: np.ndarray, path: Path) -> Path:
    """Write `pixels` (H, W, 3 uint8) to `path`: encoded in memory, written to a synced temporary
    file in the same directory, renamed over `path`. An existing file is replaced whole or not at
    all and no partial PNG is ever left, even on a full disk. Saving through a symlink replaces the
    file it points to. Raises OSError naming `path` (not the temporary file) when it cannot be
    written, ValueError for an empty frame (a minimised window)."""
    path = Path(path)
    height, width = pixels.shape[:2]
    if width == 0 or height == 0:
        raise ValueError(f"{path}: the frame is empty ({width}x{height}: the window is minimised)")
    png = io.BytesIO()
    Image.fromarray(pixels, "RGB").save(png, format="PNG")
    target = Path(os.path.realpath(path))
    tmp = target.with_name(f".{target.name}.{secrets.token_hex(6)}.tmp")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask decides, as for any new file
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(png.getbuffer())
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink(missing_ok=True)
            raise
    except OSError as e:
        if e.errno is None or not e.strerror:
            raise OSError(f"{path}: {e}") from None
        raise OSError(e.errno, e.strerror, str(path)) from None  # keeps the subclass (FileNotFoundError...)
    return path


def unwritable_reason(path: Path) -> str | None:
    """Why no file can be written at `path` whatever happens (its directory is missing, or a
    directory stands in its place); None when it may be. Lets the CLI refuse before opening a
    window; `save_png` still reports what this cannot foresee (permissions, a full disk)."""
    folder = Path(path).parent
    if Path(path).is_dir():
        return "it is a directory"
    if not folder.is_dir():
        return f"{folder} is not a directory" if folder.exists() else f"no directory {folder}"
    return None


def timestamped_path(scene_path: Path | None, now: float | None = None) -> Path:
    """A new file name SCENE-YYYYmmdd-HHMMSS.png (-2, -3... if taken) next to the scene; in the
    current directory when there is no scene file or its directory has gone since it was loaded."""
    folder = _screenshot_folder(scene_path)
    stem = scene_path.stem if scene_path is not None else "vertexlight"
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    candidate = folder / f"{stem}-{stamp}.png"
    n = 2
    while candidate.exists():
        candidate = folder / f"{stem}-{stamp}-{n}.png"
        n += 1
    return candidate


def _screenshot_folder(scene_path: Path | None) -> Path:
    if scene_path is not None and scene_path.parent.is_dir():
        return scene_path.parent
    try:
        return Path.cwd()
    except OSError:  # the current directory was deleted too: the save fails there and says so
        return scene_path.parent if scene_path is not None else Path(".")
