"""PNG files of frames and plots: encoded with Pillow, written whole or not at all; screenshots
named by time in the user's folder. No OpenGL here, so that `vertexlight report --plot` does not
load it."""

from __future__ import annotations

import io
import time
from pathlib import Path

import numpy as np
from PIL import Image

from lighting.io.files import write_atomic


def save_png(pixels: np.ndarray, path: Path) -> Path:
    """Write `pixels` (H, W, 3 uint8) to `path`: encoded in memory, then `write_atomic` (an
    existing file is replaced whole or not at all, keeping its permissions; through a symlink, the
    file it points to). Raises OSError naming `path` (not the temporary file) when it cannot be
    written, ValueError for an empty frame (a minimised window)."""
    path = Path(path)
    height, width = pixels.shape[:2]
    if width == 0 or height == 0:
        raise ValueError(f"{path}: the frame is empty ({width}x{height}: the window is minimised)")
    png = io.BytesIO()
    Image.fromarray(pixels, "RGB").save(png, format="PNG")
    write_atomic(path, png.getvalue())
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


def timestamped_path(stem: str, folder: Path | None = None, now: float | None = None, suffix: str = ".png") -> Path:
    """A new file name STEM-YYYYmmdd-HHMMSS.png (or `suffix`; -2, -3... if taken) in `folder`, by default the
    current directory (where a user looks for what a command wrote; never the checkout's
    assets), as an absolute path so that the message saying where it went is unambiguous."""
    if folder is None:
        try:
            folder = Path.cwd()
        except OSError:  # the current directory was deleted: the save fails there and says so
            folder = Path(".")
    folder = Path(folder)
    stamp = time.strftime("%Y%m%d-%H%M%S", time.localtime(now))
    candidate = folder / f"{stem}-{stamp}{suffix}"
    n = 2
    while candidate.exists():
        candidate = folder / f"{stem}-{stamp}-{n}{suffix}"
        n += 1
    return candidate
