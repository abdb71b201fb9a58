"""imgui's draw data drawn with the OpenGL 1.x fixed-function pipeline, for contexts without GLSL 3.30.

imgui-bundle's Python renderer compiles `#version 330` shaders, so it needs OpenGL 3.3;
its fixed-pipeline renderer is marked broken and disabled in the package. This one
follows Dear ImGui's `imgui_impl_opengl2.cpp`: client arrays over each ImDrawVert buffer
(position at byte 0, uv at 8, color as 4 unsigned bytes at 16, stride 20), one glScissor
and glDrawElements per command, a glOrtho projection, and every piece of GL state it
touches saved and restored. It keeps imgui-bundle's glfw input handling (key map,
callbacks, clipboard, display size and framebuffer scale) and its font texture upload
by subclassing `GlfwRenderer` and replacing only the drawing.

OpenGL 1.2 is enough (1.1 entry points; the font texture's GL_CLAMP_TO_EDGE is 1.2).
Where the context has buffer objects (1.5) or programs (2.0), the ones bound by the
scene are unbound while imgui draws and bound again afterwards: client arrays and the
fixed pipeline would otherwise read from them.
"""

from __future__ import annotations

import ctypes
import re

from imgui_bundle import imgui
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer
from OpenGL import GL

from app.model.framebuffer import scissor_box

Version = tuple[int, int]

#: The oldest context this renderer draws on: GL_CLAMP_TO_EDGE (font texture) is OpenGL 1.2.
MINIMUM_VERSION: Version = (1, 2)
#: From this version on, a buffer bound by the scene would turn client-array pointers into offsets.
BUFFER_OBJECTS_VERSION: Version = (1, 5)
#: From this version on, a program left current by the scene would replace the fixed pipeline.
PROGRAMS_VERSION: Version = (2, 0)
#: Every entry point called on a context of MINIMUM_VERSION (here and in imgui-bundle's texture upload).
REQUIRED_ENTRY_POINTS = (
    "glBindTexture",
    "glBlendFunc",
    "glColorPointer",
    "glDeleteTextures",
    "glDisable",
    "glDisableClientState",
    "glDrawElements",
    "glEnable",
    "glEnableClientState",
    "glGenTextures",
    "glGetIntegerv",
    "glGetString",
    "glGetTexEnviv",
    "glLoadIdentity",
    "glMatrixMode",
    "glOrtho",
    "glPixelStorei",
    "glPolygonMode",
    "glPopAttrib",
    "glPopClientAttrib",
    "glPopMatrix",
    "glPushAttrib",
    "glPushClientAttrib",
    "glPushMatrix",
    "glScissor",
    "glShadeModel",
    "glTexCoordPointer",
    "glTexEnvi",
    "glTexImage2D",
    "glTexParameteri",
    "glTexSubImage2D",
    "glVertexPointer",
    "glViewport",
)
#: Server state changed while drawing, restored by glPopAttrib: enables (blend, cull, depth, stencil,
#: lighting, scissor, texture), blend function, matrix mode, polygon mode, scissor box, viewport, shade model.
_SAVED_STATE = (
    GL.GL_ENABLE_BIT
    | GL.GL_COLOR_BUFFER_BIT
    | GL.GL_TRANSFORM_BIT
    | GL.GL_POLYGON_BIT
    | GL.GL_SCISSOR_BIT
    | GL.GL_VIEWPORT_BIT
    | GL.GL_LIGHTING_BIT
)
_INDEX_TYPE = GL.GL_UNSIGNED_SHORT if imgui.INDEX_SIZE == 2 else GL.GL_UNSIGNED_INT


def version_tuple(text: str) -> Version | None:
    """(major, minor) from a GL_VERSION or GL_SHADING_LANGUAGE_VERSION string ("2.1 Mesa 22.3.6" -> (2, 1),
    "1.20" -> (1, 20)); None when it does not start with a version."""
    found = re.match(r"\s*(\d+)\.(\d+)", text)
    return (int(found[1]), int(found[2])) if found else None


def gl_string(name: int) -> str | None:
    """A glGetString value (GL_VERSION, GL_RENDERER, ...) as text; None where the context gives none."""
    value = GL.glGetString(name)
    return value.decode(errors="replace") if value else None


def context_version() -> Version | None:
    """The current context's OpenGL version, None if it does not say."""
    text = gl_string(GL.GL_VERSION)
    return version_tuple(text) if text else None


def missing_entry_points() -> list[str]:
    """REQUIRED_ENTRY_POINTS the GL library does not provide (empty on any OpenGL >= 1.2)."""
    return [name for name in REQUIRED_ENTRY_POINTS if not bool(getattr(GL, name, None))]


class FixedFunctionRenderer(GlfwRenderer):
    """Drop-in for imgui-bundle's `GlfwRenderer(window, attach_callbacks)` that draws with OpenGL 1.x.

    Input: the same glfw callbacks and `process_inputs`. Output: `render(draw_data)` into the
    current framebuffer, in framebuffer pixels (draw_data.framebuffer_scale), leaving the GL state
    as it found it. Raises RuntimeError on a context older than MINIMUM_VERSION.
    Known limits (as imgui_impl_opengl2): no draw callbacks (imgui-bundle does not expose them),
    vertex offsets are not used (the renderer does not set RendererHasVtxOffset, so they are 0),
    texture unit 0 and the texture matrix are assumed to be the scene's defaults.
    """

    def _create_device_objects(self) -> None:
        """Called by the base class's constructor: what the context offers (no GL objects are needed)."""
        version = context_version() or MINIMUM_VERSION
        if version < MINIMUM_VERSION:
            found = f"{version[0]}.{version[1]}"
            raise RuntimeError(f"the imgui panel needs OpenGL {MINIMUM_VERSION[0]}.{MINIMUM_VERSION[1]}, found {found}")
        self._buffer_objects = version >= BUFFER_OBJECTS_VERSION
        self._programs = version >= PROGRAMS_VERSION

    def _invalidate_device_objects(self) -> None:
        """Nothing to free but the textures, which the base class's `shutdown` destroys."""

    def render(self, draw_data: imgui.ImDrawData) -> None:
        """Upload new or changed imgui textures, then draw every command list."""
        self._update_textures()
        scale = (draw_data.framebuffer_scale.x, draw_data.framebuffer_scale.y)
        framebuffer_width = int(draw_data.display_size.x * scale[0])
        framebuffer_height = int(draw_data.display_size.y * scale[1])
        if framebuffer_width <= 0 or framebuffer_height <= 0:
            return  # minimised
        last_texture = GL.glGetIntegerv(GL.GL_TEXTURE_BINDING_2D)
        last_env_mode = GL.glGetTexEnviv(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE)
        last_program = GL.glGetIntegerv(GL.GL_CURRENT_PROGRAM) if self._programs else 0
        GL.glPushAttrib(_SAVED_STATE)
        GL.glPushClientAttrib(GL.GL_CLIENT_VERTEX_ARRAY_BIT)  # array enables, pointers and buffer bindings
        try:
            if last_program:
                GL.glUseProgram(0)
            if self._buffer_objects:
                GL.glBindBuffer(GL.GL_ARRAY_BUFFER, 0)
                GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, 0)
            self._set_up(draw_data, framebuffer_width, framebuffer_height)
            try:
                self._draw_lists(draw_data, scale, framebuffer_height)
            finally:
                GL.glMatrixMode(GL.GL_MODELVIEW)
                GL.glPopMatrix()
                GL.glMatrixMode(GL.GL_PROJECTION)
                GL.glPopMatrix()
        finally:
            GL.glPopClientAttrib()
            GL.glPopAttrib()
            GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, int(last_env_mode))
            GL.glBindTexture(GL.GL_TEXTURE_2D, int(last_texture))
            if last_program:
                GL.glUseProgram(int(last_program))

    @staticmethod
    def _set_up(draw_data: imgui.ImDrawData, framebuffer_width: int, framebuffer_height: int) -> None:
        """imgui's render state: alpha blending, no culling, depth or lighting, scissor on, textured
        client arrays, filled polygons, and display coordinates mapped onto the whole framebuffer."""
        GL.glEnable(GL.GL_BLEND)
        GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
        for capability in (GL.GL_CULL_FACE, GL.GL_DEPTH_TEST, GL.GL_STENCIL_TEST, GL.GL_LIGHTING, GL.GL_COLOR_MATERIAL):
            GL.glDisable(capability)
        GL.glEnable(GL.GL_SCISSOR_TEST)
        GL.glEnable(GL.GL_TEXTURE_2D)
        for array in (GL.GL_VERTEX_ARRAY, GL.GL_TEXTURE_COORD_ARRAY, GL.GL_COLOR_ARRAY):
            GL.glEnableClientState(array)
        GL.glDisableClientState(GL.GL_NORMAL_ARRAY)
        GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_FILL)
        GL.glShadeModel(GL.GL_SMOOTH)
        GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, GL.GL_MODULATE)
        GL.glViewport(0, 0, framebuffer_width, framebuffer_height)
        left, top = draw_data.display_pos.x, draw_data.display_pos.y
        GL.glMatrixMode(GL.GL_PROJECTION)
        GL.glPushMatrix()
        GL.glLoadIdentity()
        GL.glOrtho(left, left + draw_data.display_size.x, top + draw_data.display_size.y, top, -1.0, 1.0)
        GL.glMatrixMode(GL.GL_MODELVIEW)
        GL.glPushMatrix()
        GL.glLoadIdentity()

    @staticmethod
    def _draw_lists(draw_data: imgui.ImDrawData, scale: tuple[float, float], framebuffer_height: int) -> None:
        """Each command list's vertices as client arrays; each command clipped by its scissor box."""
        origin = (draw_data.display_pos.x, draw_data.display_pos.y)
        stride = imgui.VERTEX_SIZE
        for draw_list in draw_data.cmd_lists:
            vertices = draw_list.vtx_buffer.data_address()
            indices = draw_list.idx_buffer.data_address()
            GL.glVertexPointer(2, GL.GL_FLOAT, stride, ctypes.c_void_p(vertices + imgui.VERTEX_BUFFER_POS_OFFSET))
            GL.glTexCoordPointer(2, GL.GL_FLOAT, stride, ctypes.c_void_p(vertices + imgui.VERTEX_BUFFER_UV_OFFSET))
            GL.glColorPointer(
                4, GL.GL_UNSIGNED_BYTE, stride, ctypes.c_void_p(vertices + imgui.VERTEX_BUFFER_COL_OFFSET)
            )
            for command in draw_list.cmd_buffer:
                box = scissor_box(tuple(command.clip_rect), origin, scale, framebuffer_height)
                if box is None or command.elem_count == 0:
                    continue
                GL.glScissor(*box)
                GL.glBindTexture(GL.GL_TEXTURE_2D, command.get_tex_id())
                first = ctypes.c_void_p(indices + command.idx_offset * imgui.INDEX_SIZE)
                GL.glDrawElements(GL.GL_TRIANGLES, command.elem_count, _INDEX_TYPE, first)
