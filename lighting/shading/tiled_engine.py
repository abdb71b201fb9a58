"""The engine of a mesh of several tiles (see `tiles`): one engine per tile, composed into one output."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

import numpy as np

from ..geometry.tiles import MeshTiles, scatter_rows
from ..light import PointLight, check_lights, color_vector

#: Stats that describe the engine's state, not the last update's work: a tile left alone keeps its own.
_STATE = ("cache_bytes", "index_bytes")
#: Stats counted once per light over the whole mesh.
_COUNTS = ("lights", "disabled", "out_of_reach")


class TiledEngines:
    """One `FrameEngine` per tile, on the tile's own mesh and frame; `update` gives each tile the enabled
    lights that may reach its box (one vectorised test), leaves alone the tiles whose lights and
    ambient are as last time, and scatters what the others rewrote into one reused (V, 3) float32
    array (read-only view), as `Lighting.update` does.

    `changed`, `written_rows` (mesh rows, None when every row was rewritten) and `stats` (the tiles'
    counts summed; lights, disabled and out of reach counted once per light, out of reach meaning
    reaching no tile's box) follow `Lighting`'s.
    """

    def __init__(self, tiles: MeshTiles, engines: Sequence) -> None:
        self.tiles = tiles
        self.engines = list(engines)
        self._out = np.zeros((tiles.mesh.vertex_count, 3), dtype=np.float32)
        self._view = self._out.view()
        self._view.flags.writeable = False
        self._lights: list[PointLight] | None = None  # the last update's lights, its enabled ones and their reach
        self._enabled: list[PointLight] | None = None
        self._reach = np.zeros((0, len(self.engines)), dtype=bool)
        self._ambient: tuple[float, float, float] | None = None
        self.stats = self.engines[0].stats  # the tiles' engines' kind of stats, empty until an update
        self.changed = False
        self.written_rows: np.ndarray | None = None

    def update(self, lights: Sequence[PointLight], ambient: Sequence[float]) -> np.ndarray:
        start = time.perf_counter()
        ambient = color_vector(ambient, "ambient")
        lights = list(lights)
        check_lights(lights)
        if lights == self._lights and ambient == self._ambient:  # nothing changed: nothing to do
            self.changed, self.written_rows = False, None
            kept = {field: getattr(self.stats, field) for field in _COUNTS + _STATE}
            self.stats = dataclasses.replace(type(self.stats)(**kept), seconds=time.perf_counter() - start)
            return self._view
        self._lights = lights
        enabled = [light for light in lights if light.enabled]
        reach = self.tiles.reached(enabled)  # (L, T), a hair generous: each engine tests exactly
        dirty = self._dirty(enabled, reach, ambient)
        self._enabled, self._reach = enabled, reach
        written: list[np.ndarray] = []
        every_row = bool(dirty.all())
        worked = []
        for t in np.flatnonzero(dirty).tolist():
            tile, engine = self.tiles[t], self.engines[t]
            colors = engine.update([enabled[i] for i in np.flatnonzero(reach[:, t])], ambient)
            worked.append(engine.stats)
            if not engine.changed:
                every_row = False
            elif engine.written_rows is None:
                scatter_rows(self._out, tile.vertices, colors)
                written.append(tile.vertices)
            else:
                rows = engine.written_rows
                scatter_rows(self._out, tile.vertices[rows], colors[rows])
                written.append(tile.vertices[rows])
                every_row = False
        idle = [self.engines[t].stats for t in np.flatnonzero(~dirty).tolist()]
        self._ambient = ambient
        self.changed = bool(written)
        self.written_rows = None if every_row or not written else np.concatenate(written)
        self.stats = _summed(worked, idle)
        self.stats.lights, self.stats.disabled = len(lights), len(lights) - len(enabled)
        self.stats.out_of_reach = int(np.count_nonzero(~reach.any(axis=1)))
        self.stats.seconds = time.perf_counter() - start
        return self._view

    def _dirty(self, enabled: list[PointLight], reach: np.ndarray, ambient: tuple[float, float, float]) -> np.ndarray:
        """(T,) bool: the tiles whose lights (the enabled ones that may reach them) or ambient may have
        changed since the last update, from the light-tile reach matrices (no loop over tiles)."""
        before, reach_before = self._enabled, self._reach
        if before is None or ambient != self._ambient:
            return np.ones(len(self.engines), dtype=bool)
        if len(before) != len(enabled):  # lights shifted: every tile reached before or now (their engines match)
            return reach.any(axis=0) | reach_before.any(axis=0)
        moved = np.array([a is not b and a != b for a, b in zip(enabled, before, strict=True)], dtype=bool)
        return (reach != reach_before).any(axis=0) | (reach[moved] | reach_before[moved]).any(axis=0)


def _summed(worked: list, idle: list):
    """The stats of the tiles that updated summed (flags: any), plus the state of those left alone."""
    first = (worked or idle)[0]
    summed = {}
    for field in dataclasses.fields(first):
        values = [getattr(s, field.name) for s in worked + (idle if field.name in _STATE else [])]
        summed[field.name] = any(values) if isinstance(getattr(first, field.name), bool) else sum(values)
    return dataclasses.replace(first, **summed)
