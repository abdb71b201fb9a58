"""Screenshots: the frame read back from GL (`app.model.png` writes it to a file)."""

from __future__ import annotations

import numpy as np
from OpenGL import GL


def read_pixels(width: int, height: int) -> np.ndarray:
    """The back buffer (the frame just drawn, before the swap) as (height, width, 3) uint8, top row first."""
    if width <= 0 or height <= 0:
        return np.zeros((max(height, 0), max(width, 0), 3), dtype=np.uint8)
    GL.glPixelStorei(GL.GL_PACK_ALIGNMENT, 1)
    GL.glReadBuffer(GL.GL_BACK)
    data = GL.glReadPixels(0, 0, width, height, GL.GL_RGB, GL.GL_UNSIGNED_BYTE)
    return np.flipud(np.frombuffer(data, dtype=np.uint8).reshape(height, width, 3)).copy()
