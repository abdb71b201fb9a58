"""The mesh's diffuse texture (the MTL's map_Kd) as a GL texture, modulated by the vertex colors.

A mesh without a texture or without uvs gets no texture at all (no image read,
no texture unit enabled, no texture coordinates sent). A texture that is missing
or unreadable becomes a white one plus a warning: the lighting still shows.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import numpy as np
from OpenGL import GL
from PIL import Image, UnidentifiedImageError

import lighting
from lighting.io.files import read_file

WHITE = np.full((1, 1, 4), 255, dtype=np.uint8)
#: Grey levels of one channel at full intensity, for the modes Pillow's own conversion to 8 bits
#: clips at 255 instead of scaling: 16-bit grey (32-bit integer grey is read as 16-bit, its usual
#: source) and float grey (taken as [0, 1]).
_GREY_FULL_SCALE = {"I": 65535.0, "I;16": 65535.0, "I;16L": 65535.0, "I;16B": 65535.0, "I;16N": 65535.0, "F": 1.0}
#: Largest texture file read (bytes); the decoded size is bounded apart (Image.MAX_IMAGE_PIXELS).
MAX_TEXTURE_BYTES = 256 * 2**20


def read_image(path: str | Path, max_size: int) -> np.ndarray:
    """The image as (H, W, 4) uint8 RGBA, bottom row first (uv (0, 0) is the image's
    lower-left corner, as in OBJ), shrunk to fit `max_size`. Any mode is converted (palette,
    grey with or without alpha, 16-bit, CMYK...). Raises ValueError saying why a file cannot
    be used: missing, not a regular file, empty, not an image, truncated or corrupt, too large
    to decode safely (over MAX_TEXTURE_BYTES, or Pillow's decompression-bomb limit
    Image.MAX_IMAGE_PIXELS), or a mode with no RGB meaning."""
    data = read_file(Path(path), MAX_TEXTURE_BYTES, "a texture image")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)  # over the limit: refused, not decoded
            with Image.open(io.BytesIO(data)) as image:
                rgba = _rgba(image)
    except (Image.DecompressionBombError, Image.DecompressionBombWarning) as e:
        raise ValueError(f"too large to decode safely: {e}") from None
    except UnidentifiedImageError:
        raise ValueError("the file is empty" if not data else "not an image file that Pillow can read") from None
    except MemoryError:
        raise ValueError("not enough memory to decode it") from None
    except OSError as e:  # truncated or corrupt data
        raise ValueError(e.strerror or str(e)) from None
    if max(rgba.size) > max_size:
        rgba.thumbnail((max_size, max_size))
    return np.ascontiguousarray(np.flipud(np.asarray(rgba)))


def _rgba(image: Image.Image) -> Image.Image:
    """`image` as 8-bit RGBA; ValueError for a mode that has no RGB meaning."""
    if image.mode == "LAB":  # Pillow would copy L, a, b into R, G, B
        raise ValueError("CIELAB images are not supported: save the texture as RGB")
    full = _GREY_FULL_SCALE.get(image.mode)
    if full is not None:
        grey = np.nan_to_num(np.asarray(image, dtype=np.float64) * (255.0 / full))
        image = Image.fromarray(np.clip(np.round(grey), 0, 255).astype(np.uint8), "L")
    try:
        return image.convert("RGBA")
    except ValueError:
        raise ValueError(f"images of mode {image.mode} cannot be converted to RGB") from None


def mip_levels(pixels: np.ndarray) -> list[np.ndarray]:
    """The mipmap chain of (H, W, 4) uint8 pixels, level 0 first: each level half the one before
    (at least 1 texel a side), each texel the plain average of the 2x2 it covers (an odd last row
    or column is left out), down to 1x1.

    Built here, not by the driver: glGenerateMipmap (and 1.4's GL_GENERATE_MIPMAP) cost llvmpipe
    about 65 ms at their first use in a process (it compiles a shader for them), a tenth of the
    viewer's start; this takes about 1 ms for the bundled 256x256 texture, and uploading levels
    is OpenGL 1.0, so every context the viewer opens gets mipmaps.
    """
    levels = [pixels]
    while max(levels[-1].shape[:2]) > 1:
        total = levels[-1].astype(np.uint16)
        for axis in (0, 1):  # rows, then columns: pairs summed (a single one counted twice)
            total = np.moveaxis(total, axis, 0)
            even = len(total) // 2 * 2
            total = total[0:even:2] + total[1:even:2] if even else total * 2
            total = np.moveaxis(total, 0, axis)
        levels.append(np.ascontiguousarray((total + 2) // 4, dtype=np.uint8))
    return levels


class Texture:
    """A GL texture object holding RGBA pixels and their mipmaps (`mip_levels`), repeating, for GL_MODULATE."""

    def __init__(self, pixels: np.ndarray) -> None:
        self.height, self.width = pixels.shape[:2]
        self.gl_id = int(GL.glGenTextures(1))
        GL.glBindTexture(GL.GL_TEXTURE_2D, self.gl_id)
        GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 1)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_REPEAT)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR_MIPMAP_LINEAR)
        GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
        for level, texels in enumerate(mip_levels(pixels)):
            height, width = texels.shape[:2]
            GL.glTexImage2D(
                GL.GL_TEXTURE_2D, level, GL.GL_RGBA, width, height, 0, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, texels
            )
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
    except ValueError as e:
        pixels, warning = WHITE, f"texture {mesh.texture} unreadable ({e}): drawing it white"
    return Texture(pixels), warning
