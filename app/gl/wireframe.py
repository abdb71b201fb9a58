"""The wireframe overlay (W): the triangles' edges drawn over whatever the view drew.

The mesh's triangles again, as outlines (`glPolygonMode` GL_LINE, OpenGL 1.0), from client-side
vertex arrays (the render paths leave no buffer object bound), in the mesh's local frame like the
mesh itself: the same faces are culled as in the view (the mesh draw turns culling off after
itself, so the overlay sets it again), so the edges of hidden back faces do not show: the room's
near walls, seen from behind, are not drawn as a cage in front of it. The outlines are pulled
towards the viewer by a polygon offset (OpenGL 1.1), so they lie on the surface they outline and
stay hidden behind nearer geometry, in every render path and view.
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

import lighting
from app.gl.gl_view import cull_back_faces

#: Line color: a green that reads over the ambient-dark surface and over a warm lit pool alike.
WIRE_COLOR = (0.1, 0.85, 0.55)
#: Polygon offset of the outlines (factor, units): ahead of their own faces at any slope.
OFFSET = (-1.0, -1.0)


class Wireframe:
    """The outlines of one mesh's triangles, ready to draw (`draw` each frame the overlay is on)."""

    def __init__(self, mesh: lighting.Mesh) -> None:
        frame = mesh.frame
        self.mesh = mesh
        self._points = np.ascontiguousarray(np.stack([frame.x, frame.y, frame.z], axis=1), dtype=np.float32)
        self._corners = np.ascontiguousarray(mesh.triangles.ravel(), dtype=np.uint32)

    def draw(self, pixel_scale: float = 1.0, cull: bool = True) -> None:
        """The outlines, `pixel_scale` framebuffer pixels wide, untextured and unlit, over the scene;
        those of faces seen from behind left out if `cull` (as the view culls them)."""
        if not len(self._corners):
            return
        GL.glPushAttrib(GL.GL_ENABLE_BIT | GL.GL_CURRENT_BIT | GL.GL_LINE_BIT | GL.GL_POLYGON_BIT)
        GL.glDisable(GL.GL_TEXTURE_2D)
        GL.glDisable(GL.GL_LIGHTING)
        cull_back_faces(cull)  # restored by glPopAttrib (enable and polygon bits)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_LINE)
        GL.glEnable(GL.GL_POLYGON_OFFSET_LINE)
        GL.glPolygonOffset(*OFFSET)
        GL.glLineWidth(max(1.0, float(pixel_scale)))
        GL.glColor3f(*WIRE_COLOR)
        GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
        GL.glVertexPointer(3, GL.GL_FLOAT, 0, self._points)
        GL.glDrawElements(GL.GL_TRIANGLES, len(self._corners), GL.GL_UNSIGNED_INT, self._corners)
        GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
        GL.glPopAttrib()
