"""The draw stage of the mesh: renderer choice, the render-path probe, the exact per-pixel view and
the error heat map's colors, drawn in the scene's view mode.

Like the panel and the error watcher, it decides scene changes but does not make them: `draw`
returns its `Edit`s (the measured frame times of the render paths; the view mode put back to
vertex lighting, with the reason, where the per-pixel view cannot run), which the viewer applies
with the others in one place. It owns the GL objects of the mesh it draws and frees them when the
mesh changes (`set_mesh`) or it is closed.

To add a way of drawing the mesh (an overlay over it, another mode): a method drawing it from the
`Frame` it is given, called from `draw` (or `_draw_vertex`) where it belongs in the order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import lighting
from app.gl.gl_view import draw_mesh
from app.gl.path_probe import PathProbe
from app.gl.render_exact import ExactView, draw_split, open_exact_view
from app.gl.render_immediate import ImmediateRenderer
from app.gl.renderers import RENDERERS, Renderer
from app.gl.texture import Texture
from app.model.error_watch import Reading
from app.model.heatmap import DIFFERENCE_TOP, heat_colors, heat_top
from app.model.scene import RENDER_PATHS, Edit, Scene, choose_render_path


def measuring_paths(scene: Scene) -> bool:
    """Whether the automatic render path still needs frames timed on both paths for the mesh drawn
    (never where the context cannot draw them all: there is nothing to choose)."""
    return not scene.render_forced and not scene.render_paths_off and scene.measured_frame_ms is None


@dataclass(frozen=True)
class Frame:
    """What one frame of the mesh is drawn from: the vertex colors (clamped, (V, 3) float32) and
    whether they changed since the last frame, the heat map's reading (None: the lighting is drawn)
    and the framebuffer's size."""

    display: np.ndarray
    changed: bool
    heat: Reading | None
    size: tuple[int, int]


class MeshDraw:
    """The GL side of drawing one mesh at a time; `draw` once a frame, `close` at the end."""

    def __init__(self, mesh: lighting.Mesh, texture: Texture | None, stream: str, exact_off: str | None) -> None:
        self.texture = texture
        self.stream = stream  # immediate mode's stream (app.gl.render_immediate.STREAMS)
        self.exact_off = exact_off  # why the per-pixel view cannot run here (None: it can)
        self.renderer: Renderer | None = None
        self.exact: ExactView | None = None  # the per-pixel view of the mesh, built when first shown
        self._probe: PathProbe | None = None  # auto render path: both paths timed on the first frames
        self._drawn: tuple | None = None  # what the renderer's colors were last prepared from
        self._heat: tuple[Reading, np.ndarray] | None = None  # a reading and its heat-map colors
        self._stale = {"vertex", "exact"}  # the draws not yet given the latest vertex colors
        self.mesh = mesh

    def set_mesh(self, mesh: lighting.Mesh) -> None:
        """A new mesh to draw (a change of tessellation level): its GL objects are made when first drawn."""
        if mesh is self.mesh:
            return
        self.close()
        self.mesh = mesh
        self._stale = {"vertex", "exact"}

    def draw(self, scene: Scene, frame: Frame) -> list[Edit]:
        """The mesh in the scene's view mode: the vertex view, the per-pixel view (exact or
        difference), or the two split at the divider; the scene edits this frame decided."""
        edits: list[Edit] = []
        if frame.changed:
            self._stale = {"vertex", "exact"}
        mode = self._view_mode(scene, edits)
        width, height = frame.size
        if mode == "vertex":
            self._draw_vertex(scene, frame, edits)
        elif mode == "split":
            draw_split(
                scene.split * width,
                width,
                height,
                lambda: self._draw_vertex(scene, frame, edits),
                lambda: self._draw_exact(scene, frame, "exact"),
            )
        else:
            self._draw_exact(scene, frame, mode)
        return edits

    def _view_mode(self, scene: Scene, edits: list[Edit]) -> str:
        """The scene's view mode as drawn: the per-pixel ones need the exact view, built here for
        the current mesh when first shown; where it cannot run, vertex lighting is drawn and the
        scene is told to go back to it, the notice saying why."""
        mode = scene.view_mode
        if mode != "vertex" and self.exact is None and self.exact_off is None:
            self.exact, self.exact_off = open_exact_view(self.mesh, self.texture is not None)
            self._stale.add("exact")
        if mode != "vertex" and self.exact_off is not None:
            edits.append(Edit(Scene.set_view_mode, ("vertex",)))
            edits.append(Edit(Scene.notify, (self.exact_off,), {"error": True}))
            return "vertex"
        return mode

    def _make_renderer(self, path: str) -> Renderer:
        """The renderer of `path` for the mesh; immediate mode on the stage's stream."""
        textured = self.texture is not None
        if path == "immediate":
            return ImmediateRenderer(self.mesh, textured, self.stream)
        return RENDERERS[path](self.mesh, textured)

    def _draw_probed(self, scene: Scene, frame: Frame, edits: list[Edit]) -> bool:
        """While `measuring_paths`: this frame's mesh on the path whose turn it is (identical
        pixels), and once both are timed, their times returned as an edit and the faster renderer
        kept; False when not measuring (the error heat map and the split view are not timed)."""
        if not measuring_paths(scene) or frame.heat is not None or scene.view_mode != "vertex":
            self._end_probe()
            return False
        if self._probe is None:
            self._delete_renderer()
            self._probe = PathProbe(self.mesh, {path: self._make_renderer(path) for path in RENDER_PATHS})
        self._probe.draw(frame.display, self.texture, scene.cull_back_faces)
        if self._probe.done:
            measured = self._probe.frame_ms()
            edits.append(Edit(Scene.set_frame_ms, (self._probe.mesh, measured)))
            self.renderer = self._probe.keep(choose_render_path(self.mesh.triangle_count, measured))
            self._drawn = None  # its colors may be a frame old
            self._probe = None
        return True

    def _draw_vertex(self, scene: Scene, frame: Frame, edits: list[Edit]) -> None:
        """The mesh on the scene's render path: lit and textured, or flat in heat-map colors."""
        if self._draw_probed(scene, frame, edits):
            return
        path = scene.render_path
        if self.renderer is None or self.renderer.name != path:
            self._delete_renderer()
            self.renderer = self._make_renderer(path)
            self._drawn = None
        source = ("heat", frame.heat) if frame.heat is not None else ("lit",)
        changed = "vertex" in self._stale or source != self._drawn
        self._stale.discard("vertex")
        self._drawn = source
        cull = scene.cull_back_faces
        if frame.heat is None:
            draw_mesh(self.renderer, frame.display, changed, self.texture, cull)
        else:
            draw_mesh(self.renderer, self._heat_colors(frame.heat), changed, None, cull, flat=True)

    def _draw_exact(self, scene: Scene, frame: Frame, mode: str) -> None:
        """The per-pixel view ("exact" or "difference", see `ExactView.draw`) of the mesh."""
        stale = "exact" in self._stale
        self._stale.discard("exact")
        self.exact.draw(
            mode, scene.lights, scene.ambient, frame.display, stale, self.texture, scene.cull_back_faces, DIFFERENCE_TOP
        )

    def _heat_colors(self, reading: Reading) -> np.ndarray:
        """(F, 3) heat-map colors of a reading, from 0 to its largest per-triangle error; kept."""
        if self._heat is None or self._heat[0] is not reading:
            per_triangle = reading.error.per_triangle
            self._heat = (reading, heat_colors(per_triangle, heat_top(per_triangle)))
        return self._heat[1]

    def _delete_renderer(self) -> None:
        if self.renderer is not None:
            self.renderer.delete()
            self.renderer = None

    def _end_probe(self) -> None:
        if self._probe is not None:
            self._probe.delete()
            self._probe = None

    def close(self) -> None:
        """Free the renderer, the probe's renderers and the per-pixel view (made again when drawn). Idempotent."""
        self._delete_renderer()
        self._end_probe()
        if self.exact is not None:
            self.exact.delete()
            self.exact = None
