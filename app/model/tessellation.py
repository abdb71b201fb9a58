"""The tessellations the viewer offers for one authored mesh, each built once and kept.

A level is the mesh as authored (`max_edge` None) or `lighting.subdivide(authored,
max_edge)`. The levels offered are `lighting.measuring.tradeoff.default_max_edges`, coarsest
first: the series the report measures, which auto mode searches. The user may
ask for any other limit; the last few of those are kept too. Meshes are built on
first request, within the report's triangle budget (`lighting.measuring.tradeoff.triangle_budget`:
20x the authored mesh, at least 200k, at most 2M), from the main thread (a choice in the panel) or from the error
watcher's background thread (auto mode), so the cache is guarded by a lock; the
subdivision itself runs outside it, so a frame never waits for the other thread.

Besides the levels, the adaptive mesh (`adaptive`): `lighting.AdaptiveTessellation` of the authored
mesh for one max error, kept while that max error is, and updated from the main thread each frame
in adaptive mode (`update_adaptive`): refined where the lights' pools need it, only what changed.
It is lit by `lighting.AdaptiveLighting` (`adaptive_lighting`), kept with it: the colors follow the
changing mesh (persisting vertices keep theirs, only new or reached ones are lit), and the viewer
draws them instead of lighting each new mesh from scratch.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Iterable, Sequence

import lighting
from lighting.adaptive.tessellation import AdaptiveStats
from lighting.light import PointLight, positive_finite
from lighting.measuring.tradeoff import default_max_edges, longest_edge, triangle_budget

#: Levels offered: half the longest edge, then halving this many times minus one.
LEVELS = 6
#: Levels of the user's own limits kept besides the offered ones (least recently used go).
CUSTOM_KEPT = 4


def _coarseness(max_edge: float | None) -> float:
    """Sort key of levels, coarsest first: as authored counts as an infinite limit."""
    return math.inf if max_edge is None else max_edge


class Tessellation:
    """The authored mesh and its subdivided levels, built on demand and cached (thread-safe)."""

    def __init__(self, authored: lighting.Mesh, levels: int = LEVELS, max_triangles: int | None = None) -> None:
        self.authored = authored
        self.longest_edge = longest_edge(authored)
        self.max_edges = tuple(default_max_edges(authored, levels))
        budget = triangle_budget(authored.triangle_count) if max_triangles is None else max_triangles
        self.max_triangles = budget  # the report's budget: a level beyond it is refused
        self._built: dict[float | None, lighting.Mesh] = {None: authored}
        self._custom: list[float] = []  # the user's own limits kept, least recently used first
        self._lock = threading.Lock()
        self._adaptive: lighting.AdaptiveTessellation | None = None  # for the last max error asked
        self._adaptive_lighting: lighting.AdaptiveLighting | None = None  # lights `_adaptive`'s mesh

    def adaptive(self, max_error: float) -> lighting.AdaptiveTessellation:
        """The adaptive tessellation for `max_error` (ValueError naming it unless finite and > 0), kept
        while the max error stays the same, within the levels' triangle budget."""
        max_error = positive_finite(max_error, "max_error")
        if self._adaptive is None or self._adaptive.max_error != max_error:
            self._adaptive = lighting.AdaptiveTessellation(self.authored, max_error, self.max_triangles)
            self._adaptive_lighting = lighting.AdaptiveLighting(self._adaptive)
        return self._adaptive

    def update_adaptive(
        self, max_error: float, lights: Iterable[PointLight], ambient: Sequence[float]
    ) -> lighting.Mesh:
        """The adaptive mesh for `max_error` and these lights (see `lighting.AdaptiveTessellation.update`),
        lit by `adaptive_lighting` on the way (its `colors` are the mesh's)."""
        self.adaptive(max_error)
        mesh, _ = self._adaptive_lighting.update(lights, ambient)
        return mesh

    @property
    def adaptive_lighting(self) -> lighting.AdaptiveLighting | None:
        """The lighting of the adaptive mesh, kept across updates (None before adaptive mode was used)."""
        return self._adaptive_lighting

    @property
    def adaptive_stats(self) -> AdaptiveStats | None:
        """What the adaptive tessellation's last update did (None before adaptive mode was used)."""
        return None if self._adaptive is None else self._adaptive.stats

    @property
    def candidates(self) -> tuple[float | None, ...]:
        """The levels offered, coarsest first: as authored, then each default limit."""
        return (None, *self.max_edges)

    def built(self, max_edge: float | None) -> lighting.Mesh | None:
        """The level's mesh if it is built already, else None (never builds)."""
        with self._lock:
            return self._built.get(max_edge)

    def mesh(self, max_edge: float | None) -> lighting.Mesh:
        """The level's mesh, subdivided on first request. Raises ValueError naming max_edge when
        the limit is not finite and > 0 or the level would exceed `max_triangles`."""
        if max_edge is not None:
            max_edge = positive_finite(max_edge, "max_edge")
        found = self._lookup(max_edge)
        if found is not None:
            return found
        mesh = lighting.subdivide(self.authored, max_edge, self.max_triangles)
        with self._lock:
            mesh = self._built.setdefault(max_edge, mesh)  # the other thread may have built it meanwhile
            self._keep(max_edge)
        return mesh

    def finer(self, max_edge: float | None, step: int = 1) -> float | None:
        """The offered level next to `max_edge` (any limit): the next finer one (step 1) or the
        next coarser one (step -1); `max_edge` itself at either end of the series."""
        key = _coarseness(max_edge)
        if step > 0:
            finer = [m for m in self.candidates if _coarseness(m) < key]
            return finer[0] if finer else max_edge
        coarser = [m for m in self.candidates if _coarseness(m) > key]
        return coarser[-1] if coarser else max_edge

    def _lookup(self, max_edge: float | None) -> lighting.Mesh | None:
        with self._lock:
            found = self._built.get(max_edge)
            if found is not None:
                self._keep(max_edge)
            return found

    def _keep(self, max_edge: float | None) -> None:
        """Mark a custom limit as just used; forget the oldest beyond CUSTOM_KEPT (lock held)."""
        if max_edge is None or max_edge in self.max_edges:
            return
        if max_edge in self._custom:
            self._custom.remove(max_edge)
        self._custom.append(max_edge)
        while len(self._custom) > CUSTOM_KEPT:
            del self._built[self._custom.pop(0)]
