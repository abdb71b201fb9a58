"""GL frame time of each render path for a mesh: a hidden window, the viewer's renderers, glFinish.

A timed frame is the viewer's drawing phase while a light moves: the mesh
drawn from the scene's camera with fresh vertex colors (gathered again for
immediate mode, uploaded again for arrays), textured as the scene is, back
faces culled, then glFinish so that rasterising is counted. No panel, light
markers or buffer swap (the window is hidden and vsync is off). The per-pixel
view (`exact_frame_ms`) is timed the same way: its lit draw, then glFinish.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager
from functools import partial

import glfw
import numpy as np
from OpenGL import GL

import lighting
from app.gl.gl_view import begin_scene, draw_mesh
from app.gl.render_exact import open_exact_view
from app.gl.renderers import RENDERERS, Renderer
from app.gl.texture import load_texture
from app.gl.window import close_window, open_window
from app.model.camera import OrbitCamera

#: Immediate mode is not timed above this many triangles: at ~5.5 us per textured
#: triangle (Mesa llvmpipe) a frame takes 0.11 s here and the 11 frames timed per level
#: about a second; a scanned model of 124k triangles took 3 s a frame, 70 s a report.
#: The viewer draws immediate only up to 2,500 triangles, so the comparison is kept.
TIMED_IMMEDIATE_MAX_TRIANGLES = 20_000
#: Every draw is timed in ROUNDS interleaved rounds, so that all see the same machine
#: load; per round, after one warm-up frame in the first, at least MIN_FRAMES frames,
#: more while they take under ROUND_BUDGET_S, at most MAX_FRAMES.
ROUNDS = 5
MIN_FRAMES = 2
MAX_FRAMES = 20
ROUND_BUDGET_S = 0.08

#: What to time: a mesh, its display colors ((V, 3) float32 in [0, 1]) and a render path.
Draw = tuple[lighting.Mesh, np.ndarray, str]


def skip_reason(path: str, triangles: int) -> str | None:
    """Why a render path is not timed for a mesh of this size (None: it is timed)."""
    if path == "immediate" and triangles > TIMED_IMMEDIATE_MAX_TRIANGLES:
        return f"immediate mode not timed above {TIMED_IMMEDIATE_MAX_TRIANGLES:,} triangles (over 0.1 s per frame)"
    return None


class FrameTimer(AbstractContextManager):  # `with`: closed at the end
    """A hidden window holding the scene's texture, timing frames of its tessellations.

    Opening it initialises glfw and raises WindowError when there is no display
    or no suitable OpenGL context; `close()` (or the `with` block) terminates glfw.
    """

    def __init__(self, mesh: lighting.Mesh, size: tuple[int, int]) -> None:
        self.window = open_window(*size, "vertexlight report", visible=False)
        try:
            glfw.swap_interval(0)
            self.size: tuple[int, int] = glfw.get_framebuffer_size(self.window)
            self.gl_renderer = GL.glGetString(GL.GL_RENDERER).decode(errors="replace")
            self.texture, self.warning = load_texture(mesh)
        except BaseException:
            close_window(self.window)
            raise

    def frame_ms(
        self, draws: Sequence[Draw], camera: OrbitCamera, progress: Callable[[int, int], None] | None = None
    ) -> list[float]:
        """Median milliseconds of one frame of each draw, from `camera`; progress(done, total)
        after each draw of each round. Each mesh carries the texture's uvs if the scene's does."""
        renderers: list[Renderer] = []
        try:
            for mesh, _, path in draws:
                renderers.append(RENDERERS[path](mesh, textured=self.texture is not None))
            frames = [
                partial(self.draw, renderer, mesh, colors, camera)
                for renderer, (mesh, colors, _) in zip(renderers, draws, strict=True)
            ]
            return self.median_frame_ms(frames, progress)
        finally:
            for renderer in renderers:
                renderer.delete()

    def exact_frame_ms(
        self, mesh: lighting.Mesh, lights: Sequence[lighting.PointLight], ambient: Sequence[float], camera: OrbitCamera
    ) -> float | str:
        """Median milliseconds of one frame of the per-pixel view (`app.gl.render_exact`) of `mesh`
        under `lights` and `ambient`, from `camera`; or why that view cannot run here."""
        view, reason = open_exact_view(mesh, textured=self.texture is not None)
        if view is None:
            return reason
        colors = np.zeros((mesh.vertex_count, 3), dtype=np.float32)  # the exact view does not read them

        def frame() -> None:
            if begin_scene(camera, mesh.frame, *self.size):
                view.draw("exact", lights, ambient, colors, changed=True, texture=self.texture, cull=True)
            GL.glFinish()

        try:
            return self.median_frame_ms([frame])[0]
        finally:
            view.delete()

    @staticmethod
    def median_frame_ms(
        frames: Sequence[Callable[[], None]], progress: Callable[[int, int], None] | None = None
    ) -> list[float]:
        """Median milliseconds of each of `frames` (each draws and finishes one frame), timed in
        interleaved rounds after one warm-up frame each; progress(done, total) after each."""
        times: list[list[float]] = [[] for _ in frames]
        for round_ in range(ROUNDS):
            for k, frame in enumerate(frames):
                if round_ == 0:
                    frame()  # warm-up: first upload, driver state
                spent: list[float] = []
                while len(spent) < MIN_FRAMES or (sum(spent) < ROUND_BUDGET_S and len(spent) < MAX_FRAMES):
                    start = time.perf_counter()
                    frame()
                    spent.append(time.perf_counter() - start)
                times[k] += spent
                if progress:
                    progress(round_ * len(frames) + k + 1, ROUNDS * len(frames))
        return [statistics.median(t) * 1e3 for t in times]

    def draw(self, renderer: Renderer, mesh: lighting.Mesh, colors: np.ndarray, camera: OrbitCamera) -> None:
        """One frame into the back buffer, finished."""
        if begin_scene(camera, mesh.frame, *self.size):
            draw_mesh(renderer, colors, changed=True, texture=self.texture, cull=True)
        GL.glFinish()

    def close(self) -> None:
        """Free the texture, destroy the window, terminate glfw. Idempotent."""
        if self.window is None:
            return
        if self.texture is not None:
            self.texture.delete()
            self.texture = None
        close_window(self.window)
        self.window = None

    def __exit__(self, *exc: object) -> None:
        self.close()
