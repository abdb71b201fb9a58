"""The mesh's diffuse texture (the MTL's map_Kd) as a GL texture, modulated by the vertex colors.

A mesh without a texture or without uvs gets no texture at all (no image read,
no texture unit enabled, no texture coordinates sent). A texture that is missing
or unreadable becomes a white one plus a warning: the lighting still shows.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from OpenGL import GL
from PIL import Image

import lighting

WHITE = np.full((1, 1, 4), 255, dtype=np.uint8)


def read_image(path: str | Path, max_size: int) -> np.ndarray:
    """The image as (H, W, 4) uint8 RGBA, bottom row first (uv (0, 0) is the image's
    lower-left corner, as in OBJ), shrunk to fit `max_size`. Raises OSError or
    ValueError for a missing or unreadable file."""
    try:
        with Image.open(path) as image:
            rgba = image.convert("RGBA")
    except Image.DecompressionBombError as e:
        raise ValueError(str(e)) from None
    if max(rgba.size) > max_size:
        rgba.thumbnail((max_size, max_size))
    return np.ascontiguousarray(np.flipud(np.asarray(rgba)))


class Texture:
    """A GL texture object holding RGBA pixels, mipmapped, repeating, for GL_MODULATE."""

    def __init__(self, pixels: np.ndarray) -> None:
        self.height, self.width = pixels.shape[:2]
        self.gl_id = int(GL.glGenTextures(1))
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.gl_id)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR_MIPMAP_LINEAR)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
        GL.glTexImage2D(
            GL.GL_TEXTURE_2D, 0, GL.GL_RGBA, self.width, self.height, 0, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, pixels
        )
        GL.glGenerateMipmap(GL.GL_TEXTURE_2D)
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)

    def bind(self) -> None:
        """Texture the following geometry: texel times vertex color (GL_MODULATE)."""
        GL.glEnable(GL.GL_TEXTURE_2D)
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.gl_id)
        GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, GL.GL_MODULATE)

    @staticmethod
    def unbind() -> None:
        GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
        GL.glDisable(GL.GL_TEXTURE_2D)

    def delete(self) -> None:
        GL.glDeleteTextures([self.gl_id])


def load_texture(mesh: lighting.Mesh) -> tuple[Texture | None, str | None]:
    """The mesh's texture and a warning (or None): no texture for a mesh without one or
    without uvs; a white texture when its image cannot be read."""
    if mesh.texture is None or mesh.uvs is None:
        warning = None if mesh.texture is None else f"texture {mesh.texture} ignored: the mesh has no uvs"
        return None, warning
    max_size = int(GL.glGetIntegerv(GL.GL_MAX_TEXTURE_SIZE))
    try:
        pixels, warning = read_image(mesh.texture, max_size), None
    except (OSError, ValueError) as e:
        pixels, warning = WHITE, f"texture {mesh.texture} unreadable ({e}): drawing it white"
    return Texture(pixels), warning
