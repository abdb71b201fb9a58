"""The renderer class of each render path (`app.model.scene.RENDER_PATHS`), without the viewer's imgui."""

from __future__ import annotations

from app.gl.render_arrays import ArraysRenderer
from app.gl.render_immediate import ImmediateRenderer

Renderer = ImmediateRenderer | ArraysRenderer
RENDERERS: dict[str, type[Renderer]] = {"immediate": ImmediateRenderer, "arrays": ArraysRenderer}
