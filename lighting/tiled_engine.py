"""The engine of a mesh of several tiles (see `tiles`): one engine per tile, composed into one output."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence

import numpy as np

from .light import PointLight
from .tiles import MeshTiles


class TiledEngines:
    """One `Lighting` per tile, on the tile's own mesh and frame; `update` runs them all and scatters
    what each rewrote into one reused (V, 3) float32 array (read-only view), as `Lighting.update` does.

    `changed`, `written_rows` (mesh rows, None when every row was rewritten) and `stats` (counts summed
    over the tiles; lights, disabled and out of reach counted per light, once) follow `Lighting`'s.
    """

    def __init__(self, tiles: MeshTiles, engines: Sequence) -> None:
        self.tiles = tiles
        self.engines = list(engines)
        self._out = np.zeros((tiles.mesh.vertex_count, 3), dtype=np.float32)
        self._view = self._out.view()
        self._view.flags.writeable = False
        self.stats = None
        self.changed = False
        self.written_rows: np.ndarray | None = None

    def update(self, lights: Sequence[PointLight], ambient: Sequence[float]) -> np.ndarray:
        start = time.perf_counter()
        written: list[np.ndarray] = []
        every_row = True
        tile_stats = []
        for tile, engine in zip(self.tiles, self.engines, strict=True):
            colors = engine.update(lights, ambient)
            tile_stats.append(engine.stats)
            if not engine.changed:
                every_row = False
            elif engine.written_rows is None:
                self._out[tile.vertices] = colors
                written.append(tile.vertices)
            else:
                rows = engine.written_rows
                self._out[tile.vertices[rows]] = colors[rows]
                written.append(tile.vertices[rows])
                every_row = False
        self.changed = bool(written)
        self.written_rows = None if every_row or not written else np.concatenate(written)
        self.stats = self._sum(tile_stats, lights)
        self.stats.seconds = time.perf_counter() - start
        return self._view

    def _sum(self, tile_stats: list, lights: Sequence[PointLight]):
        """The tiles' stats summed (flags: any), with the per-light counts taken once over the mesh."""
        first = tile_stats[0]
        summed = {}
        for field in dataclasses.fields(first):
            values = [getattr(s, field.name) for s in tile_stats]
            summed[field.name] = any(values) if isinstance(values[0], bool) else sum(values)
        enabled = [light for light in lights if light.enabled]
        summed["lights"], summed["disabled"] = len(lights), len(lights) - len(enabled)
        summed["out_of_reach"] = int(np.count_nonzero(~self.tiles.reached(enabled).any(axis=1)))
        return dataclasses.replace(first, **summed)
