"""The panel's pixels kept in a texture and drawn back: frames that do not build the panel show this.

`capture` copies a rectangle of the back buffer (the panel just drawn: opaque, as its rectangle
is cleared before imgui draws it) into a texture with glCopyTexSubImage2D; `draw` puts it back
at the same pixels as one screen-aligned quad, sampled GL_NEAREST at texel centres, not blended:
the same pixels as the build. OpenGL 1.1 calls only; the texture's sides are powers of two, so
contexts without non-power-of-two textures take it too.
"""

from __future__ import annotations

from OpenGL import GL

Box = tuple[int, int, int, int]  # x, y, width, height in framebuffer pixels, origin bottom-left (glScissor's)

#: Server state `draw` changes, restored by glPopAttrib: enables, texture binding and environment,
#: viewport, matrix mode and the current color.
_SAVED_STATE = GL.GL_ENABLE_BIT | GL.GL_TEXTURE_BIT | GL.GL_VIEWPORT_BIT | GL.GL_TRANSFORM_BIT | GL.GL_CURRENT_BIT


def power_of_two(n: int) -> int:
    """The least power of two >= n (n >= 1)."""
    return 1 << max(0, n - 1).bit_length()


def clamp_box(box: Box, framebuffer_size: tuple[int, int]) -> Box | None:
    """`box` cut to the framebuffer; None when nothing of it is inside."""
    x, y, width, height = box
    x0, y0 = max(x, 0), max(y, 0)
    x1, y1 = min(x + width, framebuffer_size[0]), min(y + height, framebuffer_size[1])
    return (x0, y0, x1 - x0, y1 - y0) if x1 > x0 and y1 > y0 else None


class PanelImage:
    """One texture holding the last captured panel (`box`: where it came from, None: nothing held)."""

    def __init__(self) -> None:
        self._gl_id: int | None = None
        self._texture_size = (0, 0)
        self._max_size = int(GL.glGetIntegerv(GL.GL_MAX_TEXTURE_SIZE))
        self.box: Box | None = None

    def capture(self, box: Box) -> bool:
        """Copy `box` of the back buffer (inside the framebuffer) into the texture; False, holding
        nothing, when the box is larger than the context's textures."""
        x, y, width, height = box
        size = (power_of_two(width), power_of_two(height))
        if max(size) > self._max_size:
            self.box = None
            return False
        last_texture = GL.glGetIntegerv(GL.GL_TEXTURE_BINDING_2D)
        if self._gl_id is None:
            self._gl_id = int(GL.glGenTextures(1))
        GL.glBindTexture(GL.GL_TEXTURE_2D, self._gl_id)
        if size != self._texture_size:
            for parameter, value in (
                (GL.GL_TEXTURE_MIN_FILTER, GL.GL_NEAREST),
                (GL.GL_TEXTURE_MAG_FILTER, GL.GL_NEAREST),
                (GL.GL_TEXTURE_WRAP_S, GL.GL_CLAMP),
                (GL.GL_TEXTURE_WRAP_T, GL.GL_CLAMP),
            ):
                GL.glTexParameteri(GL.GL_TEXTURE_2D, parameter, value)
            GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGB8, *size, 0, GL.GL_RGB, GL.GL_UNSIGNED_BYTE, None)
            self._texture_size = size
        GL.glReadBuffer(GL.GL_BACK)
        GL.glCopyTexSubImage2D(GL.GL_TEXTURE_2D, 0, 0, 0, x, y, width, height)
        GL.glBindTexture(GL.GL_TEXTURE_2D, int(last_texture))
        self.box = box
        return True

    def draw(self, framebuffer_size: tuple[int, int]) -> None:
        """The held image at the pixels it was captured from (nothing when none is held)."""
        if self.box is None or self._gl_id is None:
            return
        x, y, width, height = self.box
        u, v = width / self._texture_size[0], height / self._texture_size[1]
        GL.glPushAttrib(_SAVED_STATE)
        try:
            for capability in (GL.GL_BLEND, GL.GL_DEPTH_TEST, GL.GL_CULL_FACE, GL.GL_LIGHTING, GL.GL_SCISSOR_TEST):
                GL.glDisable(capability)
            GL.glEnable(GL.GL_TEXTURE_2D)
            GL.glBindTexture(GL.GL_TEXTURE_2D, self._gl_id)
            GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, GL.GL_REPLACE)
            GL.glViewport(0, 0, *framebuffer_size)
            GL.glMatrixMode(GL.GL_PROJECTION)
            GL.glPushMatrix()
            GL.glLoadIdentity()
            GL.glOrtho(0, framebuffer_size[0], 0, framebuffer_size[1], -1.0, 1.0)  # one unit a pixel
            GL.glMatrixMode(GL.GL_MODELVIEW)
            GL.glPushMatrix()
            GL.glLoadIdentity()
            GL.glColor4f(1.0, 1.0, 1.0, 1.0)
            GL.glBegin(GL.GL_QUADS)
            right, top = x + width, y + height
            for s, t, corner_x, corner_y in ((0, 0, x, y), (u, 0, right, y), (u, v, right, top), (0, v, x, top)):
                GL.glTexCoord2f(s, t)
                GL.glVertex2f(corner_x, corner_y)
            GL.glEnd()
            GL.glPopMatrix()
            GL.glMatrixMode(GL.GL_PROJECTION)
            GL.glPopMatrix()
        finally:
            GL.glPopAttrib()

    def delete(self) -> None:
        """Free the texture (idempotent)."""
        if self._gl_id is not None:
            GL.glDeleteTextures([self._gl_id])
            self._gl_id = None
        self.box = None
