"""The stateful lighting engine the viewer keeps across frames.

First version: a full recompute through `shade_into` into reused buffers,
skipped entirely when the lights and ambient equal the last call's. (The
spatial index and per-light contribution cache come next.)
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .light import PointLight, color_vector
from .mesh import Mesh
from .shade import Scratch, shade_into


@dataclass
class EngineStats:
    """What the last `Lighting.update` did and what it left out."""

    lights: int = 0
    disabled: int = 0
    out_of_reach: int = 0  # sphere misses the mesh bounds or reaches no vertex cell
    changed: int = 0  # lights recomputed this update
    vertices_visited: int = 0  # vertex-light pairs evaluated this update
    seconds: float = 0.0
    cache_bytes: int = 0

    @property
    def skipped(self) -> int:
        return self.disabled + self.out_of_reach


class Lighting:
    """Vertex colors of one mesh, recomputed only where the lights changed.

    `update` returns the same (V, 3) float32 array every call (overwritten in
    place; copy it to keep a frame), equal to `shade(mesh, lights, ambient)`.
    """

    def __init__(self, mesh: Mesh) -> None:
        self.mesh = mesh
        n = mesh.vertex_count
        self._rgb = np.empty((3, n), dtype=np.float32)
        self._colors = np.empty((n, 3), dtype=np.float32)
        self._scratch = Scratch(n)
        self._key: tuple | None = None
        self.stats = EngineStats()
        self.changed = False

    def update(self, lights: Sequence[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """The vertex colors for these lights: the reused (V, 3) float32 buffer."""
        start = time.perf_counter()
        ambient = color_vector(ambient, "ambient")
        key = (tuple(lights), ambient)
        self.changed = key != self._key
        if self.changed:
            shaded = shade_into(self.mesh, key[0], ambient, self._rgb, self._scratch)
            self._colors[...] = self._rgb.T
            self._key = key
            self.stats = EngineStats(
                shaded.lights,
                shaded.disabled,
                shaded.out_of_reach,
                shaded.lights - shaded.skipped,
                shaded.evaluations,
            )
        else:
            self.stats = EngineStats(self.stats.lights, self.stats.disabled, self.stats.out_of_reach)
        self.stats.cache_bytes = self._rgb.nbytes + self._colors.nbytes
        self.stats.seconds = time.perf_counter() - start
        return self._colors
