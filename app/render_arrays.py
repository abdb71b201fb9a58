"""The fast render path, still fixed-function: vertex buffers drawn with glDrawElements.

Positions, uvs and triangle indices go to the GPU once; the colors buffer is
re-sent whenever the lighting changed (every frame while a light moves). One
draw call for the whole mesh instead of 6 to 9 PyOpenGL calls per triangle.
"""

from __future__ import annotations

import ctypes

import numpy as np
from OpenGL import GL

import lighting


def _buffer(target: int, data: np.ndarray, usage: int) -> int:
    handle = int(GL.glGenBuffers(1))
    GL.glBindBuffer(target, handle)
    GL.glBufferData(target, data.nbytes, data, usage)
    GL.glBindBuffer(target, 0)
    return handle


class ArraysRenderer:
    """Draws a mesh from GL buffers; colors are the (V, 3) float32 display colors in [0, 1]."""

    name = "arrays"

    def __init__(self, mesh: lighting.Mesh, textured: bool) -> None:
        frame = mesh.frame
        positions = np.ascontiguousarray(np.stack([frame.x, frame.y, frame.z], axis=1))
        indices = np.ascontiguousarray(mesh.triangles.ravel(), dtype=np.uint32)
        self._count = len(indices)
        self._color_bytes = mesh.vertex_count * 3 * 4
        self._positions = _buffer(GL.GL_ARRAY_BUFFER, positions, GL.GL_STATIC_DRAW)
        self._indices = _buffer(GL.GL_ELEMENT_ARRAY_BUFFER, indices, GL.GL_STATIC_DRAW)
        self._colors = _buffer(GL.GL_ARRAY_BUFFER, np.zeros((mesh.vertex_count, 3), np.float32), GL.GL_STREAM_DRAW)
        self._uvs = None
        if textured:
            uvs = np.ascontiguousarray(mesh.uvs, dtype=np.float32)
            self._uvs = _buffer(GL.GL_ARRAY_BUFFER, uvs, GL.GL_STATIC_DRAW)
        self._uploaded = False

    def draw(self, colors: np.ndarray, changed: bool) -> None:
        """Draw the mesh with `colors` (uploaded again only when `changed`)."""
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self._colors)
        if changed or not self._uploaded:
            GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, self._color_bytes, colors)
            self._uploaded = True
        GL.glEnableClientState(GL.GL_COLOR_ARRAY)
        GL.glColorPointer(3, GL.GL_FLOAT, 0, ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self._positions)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glVertexPointer(3, GL.GL_FLOAT, 0, ctypes.c_void_p(0))
        if self._uvs is not None:
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, self._uvs)
            GL.glEnableClientState(GL.GL_TEXTURE_COORD_ARRAY)
            GL.glTexCoordPointer(2, GL.GL_FLOAT, 0, ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, self._indices)
        GL.glDrawElements(GL.GL_TRIANGLES, self._count, GL.GL_UNSIGNED_INT, ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glDisableClientState(GL.GL_COLOR_ARRAY)
        GL.glDisableClientState(GL.GL_TEXTURE_COORD_ARRAY)

    def delete(self) -> None:
        """Free the GL buffers (the context must be current)."""
        buffers = [b for b in (self._positions, self._indices, self._colors, self._uvs) if b is not None]
        GL.glDeleteBuffers(len(buffers), buffers)
