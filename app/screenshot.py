"""Screenshots: read the frame back from GL and write it as a PNG without ever leaving half a file."""

from __future__ import annotations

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
    """Write `pixels` (H, W, 3 uint8) to `path` through a temporary file in the same
    directory, so an existing file is replaced whole or not at all. Raises OSError."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)  # the umask decides, as for any new file
    try:
        with os.fdopen(fd, "wb") as f:
            Image.fromarray(pixels, "RGB").save(f, format="PNG")
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def timestamped_path(scene_path: Path | None, now: float | None = None) -> Path:
    """A new file name next to the scene: SCENE-YYYYmmdd-HHMMSS.png (-2, -3... if taken);
    in the current directory when there is no scene file."""
    folder = scene_path.parent if scene_path is not None else Path.cwd()
    stem = scene_path.stem if scene_path is not None else "vertexlight"
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    candidate = folder / f"{stem}-{stamp}.png"
    n = 2
    while candidate.exists():
        candidate = folder / f"{stem}-{stamp}-{n}.png"
        n += 1
    return candidate
