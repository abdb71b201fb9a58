"""The fast render path, still fixed-function: vertex buffers drawn in one call.

Positions, uvs and triangle indices go to the GPU once; the colors buffer is
re-sent whenever the lighting changed (every frame while a light moves). One
draw call for the whole mesh instead of 6 to 9 PyOpenGL calls per triangle.
Per-vertex colors draw indexed (glDrawElements); one color per triangle (the
error heat map) needs the corners apart, so it draws from a second set of
buffers, three vertices per triangle (glDrawArrays), built on its first use.
Built with `normals`, it also sends the vertex normals (gl_Normal), for the
per-pixel view's shader (`app.gl.render_exact`).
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


def _upload(handle: int, data: np.ndarray) -> None:
    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, handle)
    GL.glBufferSubData(GL.GL_ARRAY_BUFFER, 0, data.nbytes, data)
    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)


def _normal_pointer(size: int, kind: int, stride: int, pointer: ctypes.c_void_p) -> None:
    """glNormalPointer in the shape of the other pointer calls (a normal always has 3 components)."""
    GL.glNormalPointer(kind, stride, pointer)


def _draw(
    colors: int, positions: int, uvs: int | None, count: int, indices: int | None, normals: int | None = None
) -> None:
    """Draw `count` vertices from these buffers: indexed when `indices` is a buffer."""
    arrays = [(colors, GL.GL_COLOR_ARRAY, GL.glColorPointer, 3), (positions, GL.GL_VERTEX_ARRAY, GL.glVertexPointer, 3)]
    if uvs is not None:
        arrays.append((uvs, GL.GL_TEXTURE_COORD_ARRAY, GL.glTexCoordPointer, 2))
    if normals is not None:
        arrays.append((normals, GL.GL_NORMAL_ARRAY, _normal_pointer, 3))
    for handle, kind, pointer, size in arrays:
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, handle)
        GL.glEnableClientState(kind)
        pointer(size, GL.GL_FLOAT, 0, ctypes.c_void_p(0))
    if indices is None:
        GL.glDrawArrays(GL.GL_TRIANGLES, 0, count)
    else:
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, indices)
        GL.glDrawElements(GL.GL_TRIANGLES, count, GL.GL_UNSIGNED_INT, ctypes.c_void_p(0))
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)
    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
    for _, kind, _, _ in arrays:
        GL.glDisableClientState(kind)


class ArraysRenderer:
    """Draws a mesh from GL buffers, with per-vertex colors (`draw`) or one color per
    triangle, untextured (`draw_flat`); colors are float32 in [0, 1]. With `normals`, `draw`
    also sends the unit vertex normals (float32, as the lighting core uses them)."""

    name = "arrays"

    def __init__(self, mesh: lighting.Mesh, textured: bool, normals: bool = False) -> None:
        frame = mesh.frame
        self._local = np.ascontiguousarray(np.stack([frame.x, frame.y, frame.z], axis=1))
        self._triangles = mesh.triangles
        indices = np.ascontiguousarray(mesh.triangles.ravel(), dtype=np.uint32)
        self._count = len(indices)
        self._positions = _buffer(GL.GL_ARRAY_BUFFER, self._local, GL.GL_STATIC_DRAW)
        self._indices = _buffer(GL.GL_ELEMENT_ARRAY_BUFFER, indices, GL.GL_STATIC_DRAW)
        self._colors = _buffer(GL.GL_ARRAY_BUFFER, np.zeros((mesh.vertex_count, 3), np.float32), GL.GL_STREAM_DRAW)
        self._uvs = None
        if textured:
            uvs = np.ascontiguousarray(mesh.uvs, dtype=np.float32)
            self._uvs = _buffer(GL.GL_ARRAY_BUFFER, uvs, GL.GL_STATIC_DRAW)
        self._normals = None
        if normals:
            unit = np.ascontiguousarray(np.stack([frame.nx, frame.ny, frame.nz], axis=1))
            self._normals = _buffer(GL.GL_ARRAY_BUFFER, unit, GL.GL_STATIC_DRAW)
        self._uploaded = False
        self._flat: tuple[int, int] | None = None  # (positions, colors) per corner, once drawn flat
        self._flat_colors: np.ndarray | None = None
        self._flat_uploaded = False

    def draw(self, colors: np.ndarray, changed: bool) -> None:
        """Draw the mesh with (V, 3) vertex `colors` (uploaded again only when `changed`)."""
        if changed or not self._uploaded:
            _upload(self._colors, colors)
            self._uploaded = True
        _draw(self._colors, self._positions, self._uvs, self._count, self._indices, self._normals)

    def draw_flat(self, colors: np.ndarray, changed: bool) -> None:
        """Draw triangle t all in (F, 3) `colors[t]`, untextured (uploaded again only when `changed`)."""
        if self._flat is None:
            corners = self._local[self._triangles.ravel()]
            self._flat_colors = np.empty_like(corners)
            self._flat = (
                _buffer(GL.GL_ARRAY_BUFFER, corners, GL.GL_STATIC_DRAW),
                _buffer(GL.GL_ARRAY_BUFFER, self._flat_colors, GL.GL_STREAM_DRAW),
            )
        positions, flat_colors = self._flat
        if changed or not self._flat_uploaded:
            self._flat_colors.reshape(-1, 3, 3)[:] = colors[:, None, :]
            _upload(flat_colors, self._flat_colors)
            self._flat_uploaded = True
        _draw(flat_colors, positions, None, self._count, None)

    def delete(self) -> None:
        """Free the GL buffers (the context must be current)."""
        buffers = [
            b
            for b in (self._positions, self._indices, self._colors, self._uvs, self._normals, *(self._flat or ()))
            if b is not None
        ]
        GL.glDeleteBuffers(len(buffers), buffers)
