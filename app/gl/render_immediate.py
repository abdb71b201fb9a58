"""The reference render path, as in the tutorial: glBegin(GL_TRIANGLES), then per corner
glColor3f, glTexCoord2f (textured meshes only) and glVertex3f.

Every call crosses PyOpenGL (~1.4 us each here, with or without its error
checking: PyOpenGL already skips glGetError between glBegin and glEnd), so the
loop runs over flat Python lists prepared once (positions, uvs) or once per
color change (colors), with the GL functions bound to local names.
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

import lighting


class ImmediateRenderer:
    """Draws a mesh corner by corner, with per-vertex colors (`draw`) or one color per
    triangle, untextured (`draw_flat`, the error heat map); colors are float32 in [0, 1]."""

    name = "immediate"

    def __init__(self, mesh: lighting.Mesh, textured: bool) -> None:
        frame = mesh.frame
        self._corners = np.ascontiguousarray(mesh.triangles.ravel())
        local = np.stack([frame.x, frame.y, frame.z], axis=1)
        self._positions = local[self._corners].ravel().tolist()
        self._uvs = mesh.uvs[self._corners].astype(np.float32).ravel().tolist() if textured else None
        self._corner_colors = np.empty((len(self._corners), 3), dtype=np.float32)
        self._colors: list[float] | None = None

    def draw(self, colors: np.ndarray, changed: bool) -> None:
        """Draw the mesh with (V, 3) vertex `colors`; gathered per corner again only when `changed`."""
        if changed or self._colors is None:
            np.take(colors, self._corners, axis=0, out=self._corner_colors)
            self._colors = self._corner_colors.ravel().tolist()
        self._emit(self._uvs)

    def draw_flat(self, colors: np.ndarray, changed: bool) -> None:
        """Draw triangle t all in (F, 3) `colors[t]`, without texture coordinates; the corner
        colors are prepared again only when `changed`."""
        if changed or self._colors is None:
            self._corner_colors.reshape(-1, 3, 3)[:] = colors[:, None, :]
            self._colors = self._corner_colors.ravel().tolist()
        self._emit(None)

    def _emit(self, uvs: list[float] | None) -> None:
        color, vertex = GL.glColor3f, GL.glVertex3f
        c, p = iter(self._colors), iter(self._positions)
        GL.glBegin(GL.GL_TRIANGLES)
        if uvs is None:
            for r, g, b, x, y, z in zip(c, c, c, p, p, p, strict=True):
                color(r, g, b)
                vertex(x, y, z)
        else:
            texcoord, t = GL.glTexCoord2f, iter(uvs)
            for r, g, b, u, v, x, y, z in zip(c, c, c, t, t, p, p, p, strict=True):
                color(r, g, b)
                texcoord(u, v)
                vertex(x, y, z)
        GL.glEnd()

    def delete(self) -> None:
        """Nothing to free: the data lives in Python lists."""
