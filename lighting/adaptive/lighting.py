"""Lighting an adaptive tessellation's changing mesh: colors kept per tessellation vertex across updates.

`AdaptiveLighting(tessellation).update(lights, ambient)` refines the mesh for the lights and returns it
with its colors, `shade`'s to float32 rounding, while lighting only what the change needs:
- a vertex that persists from one mesh to the next keeps its color unless a light that changed
  (its old or new sphere) reaches it: the tessellation's vertex ids are stable across updates;
- a new vertex (a midpoint the refinement made or revived) is lit, under every light;
- a vertex the mesh dropped is simply not gathered (its color is kept for a later revival, and lit
  again then only if a light changed near it meanwhile: its stored color stays valid);
- a changed ambient lights every vertex again.
The lit vertices are shaded together by `shade` on a mesh of them alone (their own frame), so one
call per update does the work, whatever the mesh's size.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from ..light import PointLight, color_vector
from ..measuring.error import _light_list
from ..measuring.estimate import corner_mesh
from ..mesh import Mesh
from ..shading.shade import shade
from .tessellation import AdaptiveTessellation, changed_lights

#: A hair of relative widening of a changed light's sphere: float rounding never leaves a reached vertex stale.
_REACH_MARGIN = 1e-6


class AdaptiveLighting:
    """The adaptive mesh and its colors, updated together (see the module)."""

    def __init__(self, tessellation: AdaptiveTessellation) -> None:
        self.tessellation = tessellation
        self._colors = np.zeros((0, 3), dtype=np.float32)  # per tessellation vertex id
        self._valid = np.zeros(0, dtype=bool)  # whose stored color is that of the last lights
        self._lights: list[PointLight] | None = None
        self._ambient: tuple[float, float, float] | None = None
        self.lit = 0  # vertices lit by the last update
        self.mesh: Mesh | None = None  # the last update's mesh, and its colors
        self.colors = np.zeros((0, 3), dtype=np.float32)
        self.version = 0  # counts the updates whose mesh or colors changed: a drawer redraws when it moves on

    def update(
        self, lights: Iterable[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)
    ) -> tuple[Mesh, np.ndarray]:
        """The tessellation's mesh for these lights and its (V, 3) float32 colors, unclamped and finite."""
        lights = [light for light in _light_list(lights) if light.enabled]
        ambient = color_vector(ambient, "ambient")
        mesh = self.tessellation.update(lights, ambient)
        ids = self.tessellation.vertex_ids
        self._grow(int(ids.max()) + 1)
        if self._lights is None or ambient != self._ambient:
            self._valid[:] = False
        else:
            changed = changed_lights(self._lights, lights)
            if changed:
                self._invalidate(changed)
        self._lights, self._ambient = lights, ambient
        stale = np.flatnonzero(~self._valid[ids])  # rows of the mesh
        if len(stale):
            part = corner_mesh(mesh.positions[stale], mesh.normals[stale], np.zeros((0, 3), dtype=np.int64))
            self._colors[ids[stale]] = shade(part, lights, ambient)
            self._valid[ids[stale]] = True
        self.lit = len(stale)
        if mesh is not self.mesh or len(stale):
            self.mesh, self.colors = mesh, self._colors[ids]
            self.version += 1
        return mesh, self.colors

    def _grow(self, size: int) -> None:
        if size > len(self._valid):
            size = max(size, 2 * len(self._valid))
            colors = np.zeros((size, 3), dtype=np.float32)
            colors[: len(self._colors)] = self._colors
            valid = np.zeros(size, dtype=bool)
            valid[: len(self._valid)] = self._valid
            self._colors, self._valid = colors, valid

    def _invalidate(self, lights: list[PointLight]) -> None:
        """Mark stale every stored vertex that one of these lights' spheres reaches (halved: no overflow)."""
        positions = self.tessellation.vertex_positions
        known = np.flatnonzero(self._valid[: len(positions)])
        halves = positions[known] / 2  # once, not per light: only the stored colors can go stale
        for light in lights:
            gap = halves - np.asarray(light.position) / 2
            reach = light.radius / 2 * (1 + _REACH_MARGIN)
            with np.errstate(over="ignore"):
                inside = np.einsum("ij,ij->i", gap, gap) <= reach * reach
            self._valid[known[inside]] = False
