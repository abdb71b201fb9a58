"""What a render path is (`Renderer`), and the renderer class of each one (`app.model.scene.RENDER_PATHS`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

import numpy as np

import lighting
from app.gl.render_arrays import ArraysRenderer
from app.gl.render_immediate import ImmediateRenderer


class Renderer(Protocol):
    """Draws one mesh in colors given per vertex (the lighting) or per triangle (the error heat map).

    Colors are float32 in [0, 1]; `changed` says whether they differ from the last call's, so a
    renderer may keep what it prepared from them. The GL context must be current for every call.
    """

    name: str

    def draw(self, colors: np.ndarray, changed: bool) -> None:
        """The mesh in (V, 3) vertex `colors`, textured when a texture is bound and the renderer has uvs."""

    def draw_flat(self, colors: np.ndarray, changed: bool) -> None:
        """Triangle t all in (F, 3) `colors[t]`, untextured."""

    def delete(self) -> None:
        """Free the GL objects."""


#: Makes the renderer of a mesh (textured: with texture coordinates).
RendererFactory = Callable[[lighting.Mesh, bool], Renderer]

RENDERERS: dict[str, RendererFactory] = {"immediate": ImmediateRenderer, "arrays": ArraysRenderer}
