"""Which render path draws a mesh faster on this machine: a few of the viewer's own frames on each.

Both paths draw identical pixels, so the viewer can alternate them frame by frame
without the user seeing it: each probed frame draws the mesh on one path with
fresh colors (as while a light moves) and is timed up to glFinish, so that the
driver's work counts (the rest of the frame is the same on both paths). After one
untimed warm-up frame of each (first upload, driver state) and PROBE_FRAMES timed
ones each, `frame_ms` holds the medians and `keep` hands over the renderer of
the path chosen, freeing the other.
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from OpenGL import GL

import lighting
from app.gl.gl_view import draw_mesh
from app.gl.renderers import Renderer
from app.gl.texture import Texture
from app.model.scene import RENDER_PATHS

#: Timed frames per path: 4 each (8 frames, a fraction of a second) put the median within
#: the noise of a busy machine while the paths differ by 2x or more on the bundled scene.
PROBE_FRAMES = 4


class PathProbe:
    """Alternates the render paths over the frames of one mesh and times each (see the module)."""

    def __init__(self, mesh: lighting.Mesh, renderers: dict[str, Renderer]) -> None:
        """Probe `mesh` drawn by `renderers`, one for each of RENDER_PATHS (the probe owns them)."""
        self.mesh = mesh
        self._renderers = dict(renderers)
        self._seconds: dict[str, list[float]] = {path: [] for path in RENDER_PATHS}
        self._turn = 0

    @property
    def done(self) -> bool:
        return all(len(times) >= PROBE_FRAMES for times in self._seconds.values())

    def draw(self, colors: np.ndarray, texture: Texture | None, cull: bool) -> None:
        """Draw the mesh in (V, 3) `colors` on the path whose turn it is, timed to glFinish."""
        path = RENDER_PATHS[self._turn % len(RENDER_PATHS)]
        GL.glFinish()  # the time starts with an idle driver
        start = time.perf_counter()
        draw_mesh(self._renderers[path], colors, True, texture, cull)
        GL.glFinish()
        if self._turn >= len(RENDER_PATHS):  # the first frame of each path is the warm-up
            self._seconds[path].append(time.perf_counter() - start)
        self._turn += 1

    def frame_ms(self) -> dict[str, float]:
        """Median milliseconds of each path's timed frames (once `done`)."""
        return {path: statistics.median(times) * 1e3 for path, times in self._seconds.items()}

    def keep(self, path: str) -> Renderer:
        """The renderer of `path`, the others freed; the probe is finished with."""
        kept = self._renderers.pop(path)
        self.delete()
        return kept

    def delete(self) -> None:
        """Free the renderers still held."""
        for renderer in self._renderers.values():
            renderer.delete()
        self._renderers = {}
