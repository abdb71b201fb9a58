"""GL state for drawing the scene from the camera (viewport, clear, matrices, depth), and the lit mesh.

Geometry is drawn in the mesh's local frame (`ShadingFrame`: small float32
offsets from a float64 origin, in units of a power of two of its size): the camera's
matrices take those local coordinates, formed in float64 with eye space in the same
units (`OrbitCamera.local_matrices`), so a scene far from the origin keeps its detail
and one of any finite size fits float32.
"""

from __future__ import annotations

import numpy as np
from OpenGL import GL

from app.gl.renderers import Renderer
from app.gl.texture import Texture
from app.model.camera import OrbitCamera, gl_matrix
from lighting.mesh import ShadingFrame

BACKGROUND = (0.10, 0.11, 0.13)


def begin_scene(camera: OrbitCamera, frame: ShadingFrame, width: int, height: int) -> bool:
    """Clear a width x height framebuffer and load the camera's matrices for the mesh's
    local frame; False (nothing more to draw) for a zero-size framebuffer."""
    matrices = camera.local_matrices(width, height, frame.origin, frame.scale)
    if matrices is None:
        return False
    projection, view = matrices
    GL.glViewport(0, 0, width, height)
    GL.glClearColor(*BACKGROUND, 1.0)
    GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
    GL.glMatrixMode(GL.GL_PROJECTION)
    GL.glLoadMatrixf(gl_matrix(projection))
    GL.glMatrixMode(GL.GL_MODELVIEW)
    GL.glLoadMatrixf(gl_matrix(view))
    GL.glDisable(GL.GL_LIGHTING)
    GL.glDisable(GL.GL_BLEND)
    GL.glShadeModel(GL.GL_SMOOTH)
    GL.glEnable(GL.GL_DEPTH_TEST)
    GL.glDepthFunc(GL.GL_LESS)
    return True


def clear_box(box: tuple[int, int, int, int], color: tuple[float, float, float]) -> None:
    """Fill glScissor's box (x, y, width, height in framebuffer pixels) with an opaque `color`:
    a clear, which costs the rasteriser far less than blending a rectangle over the scene."""
    GL.glEnable(GL.GL_SCISSOR_TEST)
    GL.glScissor(*box)
    GL.glClearColor(*color, 1.0)
    GL.glClear(GL.GL_COLOR_BUFFER_BIT)
    GL.glDisable(GL.GL_SCISSOR_TEST)


def cull_back_faces(enabled: bool) -> None:
    """Skip faces seen from behind (clockwise on screen): the lighting is one-sided (n.L < 0
    gives nothing), so a back face would show the other side's colors. The default room is
    built to be seen from inside this way."""
    if enabled:
        GL.glEnable(GL.GL_CULL_FACE)
        GL.glCullFace(GL.GL_BACK)
        GL.glFrontFace(GL.GL_CCW)
    else:
        GL.glDisable(GL.GL_CULL_FACE)


def draw_mesh(
    renderer: Renderer, colors: np.ndarray, changed: bool, texture: Texture | None, cull: bool, flat: bool = False
) -> None:
    """The mesh in (V, 3) vertex `colors` (gathered again if `changed`), modulating `texture` when
    there is one, or with `flat` in (F, 3) per-triangle colors (the error heat map: pass no texture);
    back faces culled if `cull`; texturing and culling are off again afterwards. The one mesh draw of
    the viewer (lit or heat map) and of the report's frame timing, so both time the same thing."""
    cull_back_faces(cull)
    if texture is not None:
        texture.bind()
    if flat:
        renderer.draw_flat(colors, changed)
    else:
        renderer.draw(colors, changed)
    if texture is not None:
        Texture.unbind()
    cull_back_faces(False)
