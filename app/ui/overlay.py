"""What imgui draws over the scene outside the panel (light numbers, the split view's divider), in a
context of its own, every frame.

The panel's context is run only on frames that build the panel (`app.model.panel_refresh`); the
marker labels follow a moving light every frame, so they are drawn by a second imgui context that
shares the panel's font atlas (same glyphs, one texture) and takes no input. Its frame is a few
dozen vertices: ~0.1 ms. It is drawn before the panel, so the panel covers it, as it covers the
scene.
"""

from __future__ import annotations

from collections.abc import Callable

from imgui_bundle import imgui


class Overlay:
    """An imgui context for background drawing only; `draw` runs one frame of it."""

    def __init__(self, fonts: imgui.ImFontAtlas) -> None:
        """A context sharing `fonts` (the panel context's atlas); the panel's context stays current."""
        panel = imgui.get_current_context()
        if imgui.get_frame_count() == 0:  # the atlas is set up by its owner's first frame: an empty one
            imgui.new_frame()
            imgui.end_frame()
        limits = imgui.get_platform_io()
        self._context = imgui.create_context(fonts)
        imgui.set_current_context(self._context)
        try:
            io = imgui.get_io()
            io.set_ini_filename(None)
            io.delta_time = 1.0 / 60.0  # nothing in it depends on time
            io.backend_flags |= imgui.BackendFlags_.renderer_has_textures  # as the panel's: one atlas, one texture
            shared = imgui.get_platform_io()
            shared.renderer_texture_max_width = limits.renderer_texture_max_width
            shared.renderer_texture_max_height = limits.renderer_texture_max_height
        finally:
            imgui.set_current_context(panel)

    def draw(
        self,
        content: Callable[[], None],
        window_size: tuple[float, float],
        framebuffer_scale: tuple[float, float],
        render: Callable[[imgui.ImDrawData], None],
    ) -> None:
        """One frame: `content()` adds to the background draw list, `render` (the panel's renderer)
        draws the result; the panel's context is current again afterwards."""
        panel = imgui.get_current_context()
        imgui.set_current_context(self._context)
        try:
            io = imgui.get_io()
            io.display_size = imgui.ImVec2(*window_size)
            io.display_framebuffer_scale = imgui.ImVec2(*framebuffer_scale)
            imgui.new_frame()
            content()
            imgui.render()
            render(imgui.get_draw_data())
        finally:
            imgui.set_current_context(panel)

    def close(self) -> None:
        """Destroy the context (before the panel's, which owns the atlas). Idempotent."""
        if self._context is not None:
            panel = imgui.get_current_context()
            imgui.destroy_context(self._context)
            imgui.set_current_context(panel)
            self._context = None
