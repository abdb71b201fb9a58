"""The stateful lighting engine the viewer keeps across frames: culled, cached, incremental.

`Lighting(mesh).update(lights, ambient)` gives the colors of `shade(mesh, lights,
ambient)` while doing only the work the change since the last call needs:

- culling: a uniform grid over the vertices (`VertexGrid`, built once per mesh,
  on first need, by compiled loops) yields the few contiguous runs of vertices
  whose cells overlap a light's sphere; the new lights of an update are culled
  and evaluated together by one compiled call (`kernels.footprints`, one per
  core for many lights) that walks those runs alone. A light whose sphere
  misses the vertices lights nothing and costs no vertex;
- caching: light is additive, so each small light keeps its `Footprint`, the
  factors att * ndotl of the vertices it lights; the color is applied only when
  accumulating, so its recolor or toggle re-accumulates without the kernel;
- incremental: lights are matched to the previous call's by position in the
  list (the light edited last first, the others compared as one list in C,
  `edited_alone`; a long list's, unless equal as a whole, by value in one
  compiled pass over their numbers; a short one's slices compared in C first,
  `other_lights`), then by value, then by geometry (position and radius); only
  what changed is accumulated again. Nothing changed: nothing computed. The
  usual frame of a drag, one small light moved, is one compiled call
  (`kernels.moved`) that holds the dragged light out of the local layer: its
  rows written as base + local + its contribution, the rows it left as base +
  local, the layer itself not edited, until an update doing anything else adds
  the light back (`_fold_held`);
- clustered: when many lights changed at once (`_CLUSTERED_LIGHTS`, a quarter of
  the list), matching and editing light by light costs more than recomputing
  them all: each core cuts their runs to its tiles of sorted vertices and
  sums each tile over its lights in list order (`kernels.cluster_shade`), what
  the general path's re-sum gives, bit for bit. Such a frame keeps no
  footprints; the first edit after it makes them (`_materialize`).

The colors are the sum of two layers:
- base, float32: ambient plus the lights covering most of the mesh ("dense"),
  summed by `shade_into` itself (its kernel, in list order, on both cores)
  whenever one of them or the ambient changes: a dense light keeps no factors,
  and a recolor of one costs one pass of `shade`'s kernel, the cost of `shade`.
  It never drifts, and with only large lights the colors are `shade`'s to the
  bit. With no small light applied the base is summed straight into the output;
  with no large light it is the ambient alone (one row, nothing summed);
- local, float64: the lights reaching a small part of the mesh ("sparse"),
  edited in place (subtract the old contribution, add the new one; a drag's
  frames leave it as it is, the dragged light held out of it) and
  re-summed from zero every `rebase_every` edits, when the edit costs more,
  or when its rounding-error bound nears float32 resolution of the colors.
  It holds sums of non-negative terms: a value within its rounding bound of 0
  is written as 0, so an edit never leaves a negative residue, and where no
  light reaches a vertex the color is exactly `shade`'s ambient.
A sparse edit rewrites only the output rows it touched.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, field
from itertools import compress
from operator import attrgetter
from typing import NamedTuple

import numpy as np

from ..geometry.tiles import mesh_tiles
from ..light import ENABLED, PointLight, check_lights, color_vector, edited_alone, light_numbers, other_lights
from ..mesh import Mesh
from .compiled import kernels
from .grid import VertexGrid, vertex_grid
from .shade import F32_MAX, FAR, PARALLEL_PAIRS, reaches_box, shade_into
from .tiled_engine import TiledEngines

#: A light whose candidates exceed this fraction of the mesh is evaluated on the
#: full arrays and joins the base layer: gathering and scattering a vertex costs
#: several times the kernel's pass over it.
DENSE_FRACTION = 0.2
#: Cost of re-summing the local layer from zero, per vertex, in sparse elements
#: (zero fill and the full output write against one 3-channel add.at element).
_RESUM_COST = 0.5
#: Re-sum the local layer when its error bound exceeds this many float32 roundings.
_ERROR_ULPS = 2.0
_EPS32 = float(np.finfo(np.float32).eps)
_EPS64 = float(np.finfo(np.float64).eps)
#: Relative and absolute widening of a light's sphere for the cell query: covers
#: float32 rounding of the kernel's distance, so no vertex with att > 0 is missed.
_REACH_MARGIN = 1e-5
_REACH_SLACK = 1e-30
#: Deltas (lights edited together) from which the local layer's edit and the rows' rewrite are each one
#: compiled call over the deltas joined, not one per delta: a call costs microseconds, a join a copy.
_JOINED_DELTAS = 8
#: Changed lights (and at least `_CLUSTERED_SHARE` of the list) from which an update recomputes every
#: light together, clustered (`FrameEngine._clustered`), instead of matching each light and editing its
#: footprint: per light, Python costs several microseconds where the compiled tiles cost a fraction of one.
_CLUSTERED_LIGHTS = 64
#: The share of the list that must have changed for a clustered frame: a changed light edited costs
#: about eight times its share of a clustered frame (64 of 256 moving: 5.2 ms edited, 2.6 clustered).
_CLUSTERED_SHARE = 0.25
#: Sorted positions per tile of a clustered frame: the tile's float64 sums (24 KB) stay in the first-level
#: cache while its lights pass; a light's run is cut at the tiles' bounds.
_CLUSTER_TILE = 1024
#: The marks of a drag's frame's rows (`FrameEngine._moved`, one byte a vertex), and the last before they
#: start again from zero.
_STAMPS = np.uint8
_LAST_STAMP = int(np.iinfo(_STAMPS).max)
#: New lights (to cull and evaluate) from which the engine splits them over the cores: a small
#: light's work (thousands of vertices) is about what waking the second thread costs.
_PARALLEL_LIGHTS = 16


class _Batch:
    """The arrays holding the footprints of the lights computed together, and how much of them
    the current lights still use: a view keeps all of its arrays alive."""

    __slots__ = ("live", "size")

    def __init__(self, size: int) -> None:
        self.size = size  # bytes, the unlit candidates' slack included (less than half: see `_culled`)
        self.live = 0  # bytes of its footprints the current entries hold


class Footprint:
    """One light's factors att * ndotl on the vertices it lights, without its color.

    `vertices` None marks a light covering most of the mesh ("dense"): it belongs to
    the base layer, which `shade`'s own kernel sums afresh, so it keeps no factors.
    Otherwise the vertices with a nonzero factor and their factors: views into the
    `batch` of the lights computed in one update, or arrays of their own once most
    of that batch is no longer used (`FrameEngine._compact`). Empty: lights nothing.
    Never changed once made; what the totals read of it is worked out once, here (a drag's
    frame reads it several times).
    """

    __slots__ = ("batch", "dense", "factors", "nbytes", "reached", "vertices")

    def __init__(self, vertices: np.ndarray | None, factors: np.ndarray, batch: _Batch | None = None) -> None:
        self.vertices = vertices  # int32 mesh vertex ids, or None for a dense light
        self.factors = factors  # float32, one per vertex of `vertices` (empty for a dense light)
        self.batch = batch
        self.dense = vertices is None
        self.reached = vertices is None or len(vertices) > 0
        self.nbytes = factors.nbytes + (0 if vertices is None else vertices.nbytes)


_UNREACHED = Footprint(np.empty(0, dtype=np.int32), np.empty(0, dtype=np.float32))
_DENSE = Footprint(None, np.empty(0, dtype=np.float32))

#: A sparse footprint and the color to add with it (negative to remove it).
Delta = tuple[Footprint, tuple[float, float, float]]
#: Footprints joined: (vertices, factors, first, colors), footprint d being vertices[first[d]:first[d + 1]]
#: and the same rows of factors, times colors[d] (`kernels.accumulate_all`'s arguments).
_Joined = tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]


class _Entry:
    """A light of the current list and its footprint (None: disabled, never computed)."""

    __slots__ = ("applied", "brightness", "footprint", "light")

    def __init__(self, light: PointLight, footprint: Footprint | None) -> None:
        self.light = light
        self.footprint = footprint
        self.applied = light.enabled and footprint is not None and footprint.reached
        self.brightness = max(light.color) if self.applied else 0.0

    def color(self, sign: float = 1.0) -> tuple[float, float, float]:
        """What the entry contributes, times `sign` (zero when not applied). Plain floats: a frame
        handles a few of them, where numpy's per-call cost would outweigh the arithmetic."""
        r, g, b = self.light.color if self.applied else (0.0, 0.0, 0.0)
        return (sign * r, sign * g, sign * b)


@dataclass
class _Totals:
    """Running sums over the current entries, updated with each change instead of recounted."""

    disabled: int = 0
    unreached: int = 0  # enabled but lighting no vertex
    cache_bytes: int = 0
    local_lights: int = 0  # applied sparse lights
    local_size: int = 0  # their footprints' vertices
    brightness: float = 0.0  # sum of applied lights' brightest component: bounds any color
    shrunk: set[_Batch] = field(default_factory=set)  # batches in use that lost a footprint since the last compaction

    def add(self, entry: _Entry, sign: int) -> None:
        """Count `entry` in (sign 1) or out (sign -1); a drag's frame counts two, so the usual case, an
        applied light, takes the fewest steps."""
        footprint = entry.footprint
        if entry.applied:  # enabled, with a footprint lighting a vertex
            if not footprint.dense:
                self.local_lights += sign
                self.local_size += sign * len(footprint.factors)
            self.brightness += sign * entry.brightness
        elif entry.light.enabled:
            self.unreached += sign
        else:
            self.disabled += sign
        if footprint is not None:
            self.cache_bytes += sign * footprint.nbytes
            batch = footprint.batch
            if batch is not None:
                batch.live += sign * footprint.nbytes
                if sign < 0 and batch.live > 0:  # a batch no entry uses is freed with its last view
                    self.shrunk.add(batch)


@dataclass
class EngineStats:
    """What the last `Lighting.update` did and what it left out (for the panel)."""

    lights: int = 0
    disabled: int = 0
    out_of_reach: int = 0  # sphere misses the mesh box, or lights no vertex of the cells it reaches
    changed: int = 0  # lights new in this list or moved: culled (and, if small, evaluated) anew
    reused: int = 0  # lights kept with a new color or toggled (a small one re-accumulated from its factors)
    vertices_visited: int = 0  # vertex-light pairs the kernel evaluated (large lights: every vertex, per base sum)
    vertices_written: int = 0  # output rows rewritten
    resummed_base: bool = False  # ambient and large lights summed again (by `shade`'s kernel)
    rebased: bool = False  # the local (small lights) layer summed from zero
    seconds: float = 0.0
    cache_bytes: int = 0  # the footprints of the current lights
    index_bytes: int = 0  # the vertex grid

    @property
    def skipped(self) -> int:
        return self.disabled + self.out_of_reach


class Placing(NamedTuple):
    """How the drag kernel places a light in a frame and culls it (`kernels.moved`'s arguments after
    the light's own): the frame's exponent and origin (`ShadingFrame.to_local`), the far path's bound,
    the inverse radius's scale and clamp (`near_rows`), and the culling sphere's box and widening (`spheres`)."""

    exponent: int
    origin: np.ndarray
    far: float
    scale: float
    largest: float
    half_extent: np.ndarray
    margin: float
    slack: float


class Lighting:
    """Vertex colors of one mesh under changing lights, recomputed only where they changed.

    `update` returns the same (V, 3) float32 array object on every call, a
    read-only view of the engine's output that it overwrites in place: copy it
    to keep a frame, clamp into your own buffer. It equals `shade(mesh, lights,
    ambient)` to float32 rounding. After each update, `stats` says what was done,
    `changed` whether the colors differ from the previous update's, and
    `written_rows` which rows were rewritten when changed: an index array (may
    repeat) after a small-light edit, None when any row may have been.

    A thin front: the mesh's engine is one `FrameEngine` when one shading frame resolves it, else
    `TiledEngines`, one per tile (see `tiles`).
    """

    def __init__(self, mesh: Mesh, rebase_every: int = 1 << 16) -> None:
        self.mesh = mesh
        tiles = mesh_tiles(mesh)
        self.engine: FrameEngine | TiledEngines = (
            FrameEngine(mesh, rebase_every)
            if tiles.single
            else TiledEngines(tiles, [FrameEngine(tile.mesh, rebase_every) for tile in tiles])
        )

    def update(self, lights: Sequence[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """The vertex colors for these lights and ambient: the reused read-only (V, 3) float32 array."""
        return self.engine.update(lights, ambient)

    @property
    def stats(self) -> EngineStats:
        return self.engine.stats

    @property
    def changed(self) -> bool:
        return self.engine.changed

    @property
    def written_rows(self) -> np.ndarray | None:
        return self.engine.written_rows


class FrameEngine:
    """`Lighting`'s engine for a mesh that one shading frame resolves: its output, layers, footprints and
    grid (see the module docstring); the same interface as `Lighting`."""

    def __init__(self, mesh: Mesh, rebase_every: int = 1 << 16) -> None:
        self.mesh = mesh
        self.rebase_every = rebase_every
        n = mesh.vertex_count
        frame = mesh.frame
        self._placing = Placing(
            -frame.scale_exponent, frame.origin_local, FAR, frame.scale, F32_MAX, frame.half_extent,
            _REACH_MARGIN, _REACH_SLACK,
        )  # fmt: skip
        self._grid: VertexGrid | None = None
        # (V, 3): a vertex's three channels share a cache line when edited at random. Not touched
        # here: a first update writes the output and the rows small lights reach, nothing more.
        self._out = np.empty((n, 3), dtype=np.float32)  # every row written by the first update
        self._local: np.ndarray | None = None  # made at the first small light
        self._local_zero = True  # the local layer holds zeros only (or is not made yet)
        self._local_stale = False  # a clustered frame did not keep the local layer's sums
        self._base: np.ndarray | None = None  # the base layer's rows, made when a sparse light meets a dense one
        #: what `_write_*` add the local layer to: the ambient as one row, `_base`, or None while the
        #: base is summed straight into the output (no sparse light applied)
        self._base_rows: np.ndarray | None = np.zeros((1, 3), dtype=np.float32)
        self._view = self._out.view()
        self._view.flags.writeable = False
        self._entries: list[_Entry] | None = []  # None after a clustered frame, until needed (`_materialize`)
        self._dense: list[PointLight] = []  # a clustered frame's dense lights, in list order (base layer)
        #: after a clustered frame, its pieces per tile (`kernels.cluster_shade`): the tiles whose rows
        #: hold more than the base; None when an update of another kind came since
        self._clusters: np.ndarray | None = None
        self._numbers: np.ndarray | None = None  # a clustered frame's lights' `light_numbers`
        self._lights: list[PointLight] = []  # the last update's lights: equal to its entries' lights
        self._edited: int | None = None  # the index of the one light the last update found changed, if one
        self._totals = _Totals()
        self._ambient: tuple[float, float, float] | None = None  # None: nothing summed yet
        self._error = 0.0  # bound on the local layer's accumulated rounding (absolute)
        self._edits = 0  # local edits since its last re-sum
        self._held: int | None = None  # the entry a drag holds out of the local layer (`_moved`), if one
        self._stamps: np.ndarray | None = None  # (V,) uint8: the rows a drag's frame lit, marked (`_moved`)
        self._stamp = 0  # the last frame's mark
        self._moved_args: tuple = ()  # `kernels.moved`'s arguments from the placing to the culling limit
        self.stats = EngineStats()
        self.changed = False
        self._written: list[np.ndarray] | np.ndarray | None = None  # `written_rows`, in parts until read

    @property
    def grid(self) -> VertexGrid:
        """The mesh's vertex grid, built on first use (lights covering the whole mesh need none)."""
        if self._grid is None:
            self._grid = vertex_grid(self.mesh)
        return self._grid

    def update(self, lights: Sequence[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """The vertex colors for these lights and ambient: the reused read-only (V, 3) float32 array."""
        start = time.perf_counter()
        if type(ambient) is tuple and ambient == self._ambient:
            ambient = self._ambient  # equal to the one validated last time: no need to validate again
        else:
            ambient = color_vector(ambient, "ambient")
        stats = EngineStats(lights=len(lights))
        lights = list(lights)
        previous = self._lights
        numbers = None
        unmatched = edited_alone(previous, lights, self._edited)  # a drag's frame: the light edited last
        if unmatched is None:
            if len(lights) < _CLUSTERED_LIGHTS:
                unmatched = _unmatched(previous, lights)
            elif len(lights) == len(previous) and previous == lights:  # in C, up to the first changed light
                unmatched = []
            else:
                check_lights(lights)
                numbers = light_numbers(lights)  # a long list: compared by value, in bulk
                unmatched = self._unmatched_many(previous, numbers)
        self._edited = unmatched[0] if len(unmatched) == 1 else None
        entries = None
        if len(unmatched) >= _CLUSTERED_LIGHTS and len(unmatched) >= _CLUSTERED_SHARE * len(lights):
            if numbers is None:
                check_lights(lights)
                numbers = light_numbers(lights)
            self._clustered(lights, unmatched, ambient, stats, numbers)
        elif self._entries is None and not unmatched and len(lights) == len(previous) and ambient == self._ambient:
            self.changed, self._written = False, None  # after a clustered frame, nothing changed: nothing done
        else:
            self._materialize()
            self._clusters = self._numbers = None
            if len(unmatched) == 1 and len(lights) == len(previous) and ambient == self._ambient:
                entries = self._moved(lights, unmatched[0], ambient, stats)
            if entries is None:
                matched = None
                if len(unmatched) >= _JOINED_DELTAS and len(lights) == len(previous):
                    matched = self._moved_together(lights, unmatched, stats)
                entries = self._edit(lights, unmatched, ambient, stats, matched)
        totals = self._totals
        stats.disabled, stats.out_of_reach, stats.cache_bytes = totals.disabled, totals.unreached, totals.cache_bytes
        stats.index_bytes = 0 if self._grid is None else self._grid.nbytes
        self._entries, self._lights = entries, lights
        if entries is not None:
            self._compact()
        stats.seconds = time.perf_counter() - start
        self.stats = stats
        return self._view

    def _edit(
        self,
        lights: Sequence[PointLight],
        unmatched: list[int],
        ambient: tuple[float, float, float],
        stats: EngineStats,
        matched: tuple[list[_Entry], bool, list[Delta]] | None = None,
    ) -> list[_Entry]:
        """The general update: the lights matched (`_match`, unless `matched` gives its result), the
        layers summed or edited, the output rows rewritten; the new entries."""
        entries, base_changed, deltas = matched or self._match(lights, unmatched, stats)
        base_changed = base_changed or ambient != self._ambient
        if base_changed or entries is not self._entries:  # the layer edited, re-summed or written, or the
            self._fold_held()  # entries reordered: the light a drag held out added back first
        self.changed = base_changed or bool(deltas)
        if base_changed:
            self._sum_base(entries, ambient, stats)
            stats.resummed_base = True
        touched = None
        if deltas:
            if self._local_due(entries, deltas, ambient):
                self._rebase_local(entries)
                stats.rebased = True
            else:
                self._scatter(deltas)
                if not base_changed:
                    touched = [fp.vertices for fp, _ in deltas]
                self._error = self._edited_error(_peaks(deltas), max(ambient) + self._totals.brightness)
                self._edits += len(deltas)
        self._written = touched
        if base_changed or stats.rebased:
            self._write_all()
            self._written = None
            stats.vertices_written = len(self._out)
        elif touched is not None:
            for rows in touched if len(touched) < _JOINED_DELTAS else [np.concatenate(touched)]:
                self._write_rows(rows)
            stats.vertices_written = sum(map(len, touched))
        return entries

    def _unmatched_many(self, previous: list[PointLight], numbers: np.ndarray) -> list[int]:
        """`_unmatched` for long lists, by value: the indices whose light's numbers (`light_numbers`, given
        for the new lights, kept from a clustered frame or read again for the previous ones) differ from
        those of the previous light at that index, in one compiled pass (`kernels.changed_rows`), and
        those past its end. Equal numbers are equal lights: a light compares its numbers and nothing else."""
        kept = min(len(previous), len(numbers))
        before = self._numbers if self._numbers is not None else light_numbers(previous)
        return kernels.changed_rows(numbers, before, kept).tolist() + list(range(kept, len(numbers)))

    def _clustered(
        self,
        lights: list[PointLight],
        unmatched: list[int],
        ambient: tuple[float, float, float],
        stats: EngineStats,
        numbers: np.ndarray,
    ) -> None:
        """Many lights changed: every light recomputed together, clustered, as `_edit` would after a re-sum.

        The lights are placed and culled in one call (`_placed`); far lights, spheres holding
        the mesh and lights whose runs exceed the dense limit (`kernels.cluster_kinds`) join the base, as
        `_footprints` decides; each core cuts the others' runs to its tiles of sorted positions and sums
        each tile's points over its lights in list order (`kernels.cluster_shade`): the local layer's re-sum
        and the output written with it, bit for bit what the general path's re-sum gives, at a cost growing
        with the pairs and vertices, not with the lights. No footprint is kept: the entries, and their footprints
        for later edits, are computed when an update edits one (`_materialize`)."""
        if all(map(attrgetter("enabled"), lights)):  # the usual case, told in one C loop (numpy's compare
            on, on_numbers = lights, numbers  # and reduction cost a frame's cold caches tens of microseconds)
            stats.changed = len(unmatched)
        else:
            enabled = numbers[:, ENABLED] != 0
            on = list(compress(lights, enabled.tolist()))
            on_numbers = light_numbers(on)  # read-only, as the kernels' one compiled version takes it
            stats.changed = int(np.count_nonzero(enabled[unmatched]))
        # kind: 0 lights nothing, 1 sparse (lights a vertex), 2 dense
        kind, places, table, centers, reaches = self._placed(on, on_numbers)
        grid = self.grid.arrays
        radii, sparse, bound, dense_lights = kernels.cluster_kinds(
            *grid[3:], centers, reaches, DENSE_FRACTION * len(self._out), kind, places
        )  # radii: the sparse lights' spheres, -1 for the dense ones (not shaded in the tiles)
        dense = [on[i] for i in np.flatnonzero(kind == 2).tolist()] if dense_lights else []
        base_changed = ambient != self._ambient or dense != self._dense_lights()
        if base_changed:
            stats.resummed_base = True
            self._shade_base(dense, ambient, sparse > 0, stats)
            self._ambient = ambient
        tile_pieces = np.zeros(-(-len(self._out) // _CLUSTER_TILE), dtype=np.int64)
        visited = 0
        if sparse:
            out, base = self._out, self._base_layer()
            # tiles no light lit in the last clustered frame (nor since) hold the base already, if the same
            unknown = self._clusters is None or base_changed
            was_lit = np.ones(len(tile_pieces), dtype=np.int64) if unknown else self._clusters
            lit = np.zeros((kernels.cores(), len(table)), dtype=np.int64)  # one row per core's piece
            rows, pieces = iter(lit), []  # made here: a worker taking the GIL to allocate may wait a switch interval

            def tiles(low: int, high: int) -> None:
                pieces.append(
                    kernels.cluster_shade(
                        *grid, table, centers, radii, _CLUSTER_TILE, was_lit, base, out, next(rows), tile_pieces,
                        low, high,
                    )
                )  # fmt: skip

            kernels.rows(tiles, len(tile_pieces), bound + len(out), PARALLEL_PAIRS, align=1)
            visited = sum(pairs for pairs, _ in pieces)
            stats.vertices_written = sum(written for _, written in pieces) * _CLUSTER_TILE
            unreached = kernels.lit_kinds(kind, places, radii, lit)
        else:  # no light reaches a vertex but through the base
            self._totals = _Totals()  # no sparse light applied: `_write_all` copies the base
            self._write_all()
            stats.vertices_written = len(self._out)
            unreached = int(np.count_nonzero(kind == 0))
        stats.vertices_visited += visited
        stats.vertices_written = min(stats.vertices_written, len(self._out))
        stats.rebased = True
        self._local_stale, self._local_zero = True, False  # the sums were not kept: `_materialize` makes them
        self._held = None  # the sums re-made from every footprint, the held light's too
        self._clusters = tile_pieces
        self._error, self._edits = 0.0, 0
        totals = self._totals = _Totals()  # the counts the stats report; `_materialize` counts the rest
        totals.disabled = len(lights) - len(on)
        totals.unreached = unreached
        self._dense, self._numbers = dense, numbers
        self._entries = None
        self._written = None
        self.changed = True

    def _dense_lights(self) -> list[PointLight]:
        """The applied dense lights of the last update, in list order (what its base layer sums)."""
        return self._dense if self._entries is None else _applied_dense(self._entries)

    def _materialize(self) -> None:
        """The entries of the last update's lights after a clustered frame, which kept none: each light's
        footprint computed as `_footprints` computes a new one (the factors the clustered sums used, bit for
        bit), so that an update can edit them; the totals counted from them."""
        if self._entries is not None:
            return
        batches: list[_Joined] = []
        footprints = self._footprints(self._lights, EngineStats(), batches)
        entries = [_Entry(light, footprint) for light, footprint in zip(self._lights, footprints, strict=True)]
        totals = self._totals = _Totals()
        for entry in entries:
            totals.add(entry, 1)
        totals.shrunk.clear()
        self._entries = entries
        if self._local_stale:  # the sums the clustered frame wrote the output with: `_rebase_local`'s, from
            self._zero_local()  # the footprints' batches as they came (the lit lights' footprints, in order)
            for batch in batches:
                self._accumulate(*batch)
            self._error, self._edits = 0.0, 0
            self._local_stale = False

    def _moved(
        self, lights: Sequence[PointLight], i: int, ambient: tuple[float, float, float], stats: EngineStats
    ) -> list[_Entry] | None:
        """The usual frame of a drag, one small light moved (or resized) and nothing else changed, in one
        compiled call (`kernels.moved`) instead of `_edit`'s dozen. The dragged light is held out of the
        local layer (`_held`): its first frame removes its old footprint from the layer, and each frame
        writes the rows the light lights as base + local + its contribution, the sums `_edit` would store,
        and the rows it left as base + local, so a drag's frames neither edit the layer nor add to its
        rounding; the first update to edit, re-sum or write the layer adds the light back (`_fold_held`).
        The new entries, or None when the frame is not that case or the edit is not due (nothing is
        changed then: `_edit` does the frame)."""
        light, old = lights[i], self._entries[i]
        footprint = old.footprint
        if not (
            isinstance(light, PointLight)
            and light.enabled
            and old.applied
            and not footprint.dense
            and any(light.color)
            and any(old.light.color)  # else `_merge` drops a delta
            and (light.position, light.radius) != (old.light.position, old.light.radius)  # else a recolor
        ):
            return None
        held = self._held == i
        if not held:
            self._fold_held()  # another light's drag ended
        totals = self._totals
        removed = len(footprint.factors)
        brightness = max(light.color)
        magnitude = max(ambient) + ((totals.brightness + brightness) - old.brightness)
        error = self._error
        if not held:  # `_local_due`'s checks for the old footprint's removal
            if self._edits + 1 > self.rebase_every or self._resum_cheaper(removed, totals.local_size - removed):
                return None
            error = self._edited_error((old.brightness,), magnitude)
        bound = error + _rounding((brightness,), magnitude)  # the layer's once the light is added back
        if _too_coarse(bound, magnitude):
            return None
        if self._stamps is None:
            self._stamps = np.zeros(len(self._out), dtype=_STAMPS)
            self._moved_args = (*self._placing, *self.grid.arrays, DENSE_FRACTION * len(self._out))
        elif self._stamp == _LAST_STAMP:
            self._stamps.fill(0)
            self._stamp = 0
        self._stamp += 1
        kind, vertices, factors, held_bytes, visited, written = kernels.moved(
            light.position, light.radius, light.color, *self._moved_args,
            self._out, self._base_layer(), self._local_layer(), bound, footprint.vertices, footprint.factors,
            old.color(-1.0), held, self._stamps, self._stamp,
        )  # fmt: skip
        if kind != 1:  # lit nothing, dense (by its candidates or its sphere) or far: nothing was written
            return None
        new = _Entry(light, Footprint(vertices, factors, _Batch(held_bytes)))
        totals.add(new, 1)
        totals.add(old, -1)
        self._error, self._edits, self._held = error, self._edits + (not held), i
        self._written = [vertices, footprint.vertices]
        self.changed = True
        stats.changed, stats.vertices_visited, stats.vertices_written = 1, visited, written
        entries = self._entries
        entries[i] = new  # in place: the update keeps them
        return entries

    def _fold_held(self) -> None:
        """The light a drag holds out of the local layer (`_moved`) added back to it, as `_edit` adds a
        footprint: its rows show it already. Before anything edits, re-sums or writes the layer."""
        if self._held is None:
            return
        entry = self._entries[self._held]
        self._held = None
        self._scatter([(entry.footprint, entry.color())])
        magnitude = max(self._ambient) + self._totals.brightness + entry.brightness
        self._error = self._edited_error((entry.brightness,), magnitude)
        self._edits += 1

    @property
    def written_rows(self) -> np.ndarray | None:
        """The rows the last update rewrote (may repeat), None when it rewrote every row; joined on first
        read: most frames nobody asks."""
        if isinstance(self._written, list):
            self._written = np.concatenate(self._written)
        return self._written

    # -- matching the new list against the previous one -------------------------------------

    def _match(
        self, lights: Sequence[PointLight], unmatched: list[int], stats: EngineStats
    ) -> tuple[list[_Entry], bool, list[Delta]]:
        """Entries for `lights` reusing the previous ones; whether the base changed; the local deltas.

        Same object or equal value at the same index: reused as is (the usual
        frame: nothing or one light edited); `unmatched` are the other indices
        (`_unmatched`). Those are matched by value (a reordering), then by
        geometry (a new color or a toggle keeps the factors), and whatever is
        left is computed anew or removed. A change to a dense light changes
        the base; a change to a sparse one is a delta of the local layer.
        """
        old = self._entries
        kept = min(len(old), len(lights))
        if not unmatched and len(old) == len(lights):
            return old, False, []
        entries: list[_Entry | None] = old[:kept] + [None] * (len(lights) - kept)
        for i in unmatched:
            entries[i] = None
        spare = [old[i] for i in unmatched if i < len(old)] + old[len(lights) :]
        by_value: dict[PointLight, list[_Entry]] = defaultdict(list)
        for entry in spare:
            by_value[entry.light].append(entry)
        rest = []
        for i in unmatched:
            light = lights[i]
            if not isinstance(light, PointLight):
                raise ValueError(f"lights[{i}]: expected a PointLight, got {light!r}")
            if by_value[light]:
                entries[i] = by_value[light].pop()
            else:
                rest.append(i)
        changes: list[tuple[_Entry | None, _Entry | None]] = []  # (previous, new)
        by_geometry: dict[tuple, list[_Entry]] = defaultdict(list)
        for group in by_value.values():
            for entry in group:
                if entry.footprint is None:
                    changes.append((entry, None))  # removed; never computed, nothing to reuse
                else:
                    by_geometry[entry.light.position, entry.light.radius].append(entry)
        computed: list[int] = []
        for i in rest:
            light = lights[i]
            same = by_geometry.get((light.position, light.radius))
            if same:
                previous = same.pop()
                entries[i] = _Entry(light, previous.footprint)
                if previous.applied or entries[i].applied:
                    stats.reused += 1
                changes.append((previous, entries[i]))
            else:
                computed.append(i)
        for i, footprint in zip(computed, self._footprints([lights[i] for i in computed], stats), strict=True):
            entries[i] = _Entry(lights[i], footprint)
            changes.append((None, entries[i]))
        changes += [(e, None) for group in by_geometry.values() for e in group]  # removed
        base_changed = False
        deltas: list[Delta] = []
        for previous, entry in changes:
            if previous is not None:
                self._totals.add(previous, -1)
            if entry is not None:
                self._totals.add(entry, 1)
            for e, sign in ((previous, -1.0), (entry, 1.0)):
                if e is not None and e.applied:
                    if e.footprint.dense:
                        base_changed = True
                    else:
                        deltas.append((e.footprint, e.color(sign)))
        return entries, base_changed, _merge(deltas)  # type: ignore[arg-type]

    def _moved_together(
        self, lights: Sequence[PointLight], unmatched: list[int], stats: EngineStats
    ) -> tuple[list[_Entry], bool, list[Delta]] | None:
        """`_match` for many small lights moved or resized together, nothing else changed, or None when
        the frame is not that: each changed light replaces the entry at its index, without `_match`'s
        search for lights of equal value or geometry elsewhere in the list (a light moved onto another's
        old place gets its footprint computed, not reused). The new footprints are computed together
        (`_footprints`); the deltas are `_match`'s, in its order: the new footprints, then the old ones."""
        old = self._entries
        for i in unmatched:
            light, entry = lights[i], old[i]
            if not (
                type(light) is PointLight
                and light.enabled
                and entry.light.enabled  # so its footprint was computed: sparse, or lighting nothing
                and not entry.footprint.dense
                and light.color == entry.light.color
            ):
                return None
        entries = old.copy()
        totals = self._totals
        added: list[Delta] = []
        removed: list[Delta] = []
        base_changed = False
        for i, footprint in zip(unmatched, self._footprints([lights[i] for i in unmatched], stats), strict=True):
            previous = old[i]
            entry = entries[i] = _Entry(lights[i], footprint)
            totals.add(previous, -1)
            totals.add(entry, 1)
            if entry.applied:
                if footprint.dense:
                    base_changed = True
                elif any(entry.light.color):
                    added.append((footprint, entry.color()))
            if previous.applied and any(previous.light.color):
                removed.append((previous.footprint, previous.color(-1.0)))
        return entries, base_changed, added + removed

    def _footprints(
        self, lights: list[PointLight], stats: EngineStats, batches: list[_Joined] | None = None
    ) -> list[Footprint | None]:
        """Footprints of new lights (None when disabled): far lights, whose mesh is a point, are dense or
        unreached, and spheres holding the whole mesh dense, without a vertex search (`_placed`); the
        others are culled and evaluated together (`_culled`, which adds their batches to `batches`)."""
        footprints: list[Footprint | None] = [None] * len(lights)
        indices = [i for i, light in enumerate(lights) if light.enabled]
        stats.changed += len(indices)
        if not indices:
            return footprints
        on = [lights[i] for i in indices]
        kind, places, table, centers, reaches = self._placed(on, light_numbers(on))
        for i, k in zip(indices, kind.tolist(), strict=True):
            footprints[i] = _DENSE if k == 2 else _UNREACHED
        if len(places):
            culled = self._culled(table, centers, reaches, stats, batches)
            for k, footprint in zip(places.tolist(), culled, strict=True):
                footprints[indices[k]] = footprint
        return footprints

    def _placed(
        self, on: list[PointLight], numbers: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(kind, places, table, centers, reaches) of enabled lights (their `light_numbers`), placed
        and culled in one call (`kernels.placed_kinds`, the path `localize` chooses): kind 2 (dense) for
        a far light reaching the mesh's box (the mesh a point from there) and for a sphere holding the
        whole mesh, else 0; `places` the lights whose vertices must be searched, with their light-table
        rows and culling spheres."""
        kind, places, table, centers, reaches, far = kernels.placed_kinds(numbers, *self._placing)
        if far:  # the mesh a point from there: lit whole or not at all
            for i in np.flatnonzero(kind < 0).tolist():
                kind[i] = 2 if reaches_box(on[i], *self.mesh.bounds) else 0
        return kind, places, table, centers, reaches

    def _culled(
        self,
        table: np.ndarray,
        centers: np.ndarray,
        reaches: np.ndarray,
        stats: EngineStats,
        batches: list[_Joined] | None = None,
    ) -> list[Footprint]:
        """Footprints of near lights (light-table rows) from their cell runs: one kernel call per core.
        Each call's batch, its footprints joined in order with their lights' colors, is added to `batches`."""
        grid = self.grid.arrays
        pieces: dict[int, tuple] = {}

        def evaluate(start: int, stop: int) -> None:
            pieces[start] = kernels.footprints(
                *grid, table[start:stop], centers[start:stop], reaches[start:stop], DENSE_FRACTION * len(self._out)
            )

        kernels.rows(evaluate, len(table), len(table), _PARALLEL_LIGHTS, align=1)
        footprints = []
        for start, (kinds, vertices, factors, first, visited) in sorted(pieces.items()):
            stats.vertices_visited += visited
            bounds = first.tolist()
            # most candidates unlit (small lights in large cells): a batch of the lit points alone, else
            # the batch is less than half used from the start and the first edit copies every footprint
            if 2 * bounds[-1] < len(vertices):
                vertices, factors = vertices[: bounds[-1]].copy(), factors[: bounds[-1]].copy()
            if batches is not None:
                colors = np.ascontiguousarray(table[start : start + len(kinds), kernels.COLOR : kernels.COLOR + 3])
                batches.append((vertices, factors, first, colors))
            batch = _Batch(vertices.nbytes + factors.nbytes)
            for k, kind in enumerate(kinds.tolist()):
                a, b = bounds[k], bounds[k + 1]
                footprints.append(
                    _DENSE if kind == 2 else Footprint(vertices[a:b], factors[a:b], batch) if kind else _UNREACHED
                )
        return footprints

    def _compact(self) -> None:
        """Footprints of batches now less than half used copied to arrays of their own, so that
        the batches' arrays are freed: the memory held stays within about twice what the current
        lights use, however they move (a few unmoved lights would otherwise keep every batch)."""
        shrunk = self._totals.shrunk
        if not shrunk:  # a drag's frame: its light's old footprint was the only one of its batch
            return
        wasteful = {id(batch) for batch in shrunk if 0 < 2 * batch.live < batch.size}
        shrunk.clear()
        if not wasteful:
            return
        for entry in self._entries:
            footprint = entry.footprint
            if footprint is not None and footprint.batch is not None and id(footprint.batch) in wasteful:
                entry.footprint = Footprint(footprint.vertices.copy(), footprint.factors.copy())

    # -- accumulation -------------------------------------------------------------------------

    def _sum_base(self, entries: list[_Entry], ambient: tuple[float, float, float], stats: EngineStats) -> None:
        """base = ambient + every applied dense light, in list order: `shade_into` itself, so with only
        large lights the colors are `shade`'s to the bit. Summed straight into the output when no
        sparse light is applied (the output is then the base), else into the base layer."""
        self._shade_base(_applied_dense(entries), ambient, self._totals.local_lights > 0, stats)
        self._ambient = ambient

    def _shade_base(
        self, dense: list[PointLight], ambient: tuple[float, float, float], local: bool, stats: EngineStats
    ) -> None:
        """The base rows: the ambient alone without dense lights; else `shade_into` of the dense lights,
        straight into the output when no `local` (sparse) light is applied, else into the base layer."""
        if not dense:
            self._base_rows = np.array([ambient], dtype=np.float32)
            return
        if not local:
            target, self._base_rows = self._out, None
        else:
            if self._base is None:
                self._base = np.empty_like(self._out)
            target = self._base_rows = self._base
        stats.vertices_visited += shade_into(self.mesh, dense, ambient, target).evaluations

    def _local_due(self, entries: list[_Entry], deltas: list[Delta], ambient: Sequence[float]) -> bool:
        """Whether to re-sum the local layer rather than apply the deltas."""
        if self._edits + len(deltas) > self.rebase_every:
            return True
        totals = self._totals
        if totals.local_lights == 0:
            return True  # back to exactly zero
        if self._resum_cheaper(sum(len(fp.factors) for fp, _ in deltas), totals.local_size):
            return True
        magnitude = max(ambient) + totals.brightness
        return _too_coarse(self._edited_error(_peaks(deltas), magnitude), magnitude)

    def _resum_cheaper(self, delta_cost: int, local_size: int) -> bool:
        """Whether re-summing the local layer (holding `local_size` factors once edited) costs less than
        an edit of `delta_cost` factors."""
        return delta_cost >= _RESUM_COST * len(self._out) + local_size

    def _edited_error(self, peaks: Sequence[float], magnitude: float) -> float:
        """The local layer's rounding bound once edited by deltas whose colors' largest components in
        magnitude are `peaks` (`_peaks`), on colors bounded by `magnitude` (ambient and applied lights)."""
        return self._error + _rounding(peaks, magnitude)

    def _zero_local(self) -> None:
        """The local layer set to zeros (if it holds more)."""
        if not self._local_zero and self._local is not None:
            self._local.fill(0)
            self._local_zero = True

    def _rebase_local(self, entries: list[_Entry]) -> None:
        """local = every applied sparse light, summed from zero."""
        self._zero_local()
        self._scatter([(e.footprint, e.color()) for e in entries if e.applied and not e.footprint.dense])
        self._error = 0.0
        self._edits = 0

    def _scatter(self, deltas: list[Delta]) -> None:
        """local += color * factors for each delta, float64, in order; many on both cores, each
        core the deltas' vertices in its range of rows (so in the same order: bit-identical). Many
        deltas (lights moved together) are joined into one compiled call per core, not one each."""
        if len(deltas) >= _JOINED_DELTAS:
            first = np.zeros(len(deltas) + 1, dtype=np.int64)
            np.cumsum([len(fp.factors) for fp, _ in deltas], out=first[1:])
            self._accumulate(
                np.concatenate([fp.vertices for fp, _ in deltas]),
                np.concatenate([fp.factors for fp, _ in deltas]),
                first,
                np.array([dc for _, dc in deltas], dtype=np.float64),
            )
            return
        local = self._local_layer()

        def rows(low: int, high: int) -> None:
            for footprint, color in deltas:
                kernels.accumulate(local, footprint.vertices, footprint.factors, color, low, high)

        kernels.rows(rows, len(local), sum(len(fp.factors) for fp, _ in deltas), PARALLEL_PAIRS)
        self._local_zero = self._local_zero and not deltas

    def _accumulate(self, vertices: np.ndarray, factors: np.ndarray, first: np.ndarray, colors: np.ndarray) -> None:
        """local += colors[d] * factors for footprint d, vertices[first[d]:first[d + 1]] and the same rows of
        `factors`, float64, in order: one compiled call per core, each core the rows in its range."""
        local = self._local_layer()
        work = int(first[-1])

        def rows(low: int, high: int) -> None:
            kernels.accumulate_all(local, vertices, factors, first, colors, low, high)

        kernels.rows(rows, len(local), work, PARALLEL_PAIRS)
        self._local_zero = self._local_zero and not work

    def _local_layer(self) -> np.ndarray:
        """The local layer, made (zeros) on first need."""
        if self._local is None:
            self._local = np.zeros((len(self._out), 3), dtype=np.float64)
        return self._local

    def _base_layer(self) -> np.ndarray:
        """The rows the local layer is added to; the base copied out of the output first if it was summed there."""
        if self._base_rows is None:  # the output is the base: no sparse light was applied since the sum
            if self._base is None:
                self._base = np.empty_like(self._out)
            np.copyto(self._base, self._out)
            self._base_rows = self._base
        return self._base_rows

    def _write_all(self) -> None:
        """out = base + local, every row (base alone when no small light is applied: local is then 0)."""
        if self._totals.local_lights == 0:
            if self._base_rows is not None:  # else the base was summed into the output
                np.copyto(self._out, self._base_rows)
        else:
            out, base, local, bound = self._out, self._base_layer(), self._local_layer(), self._error
            uniform = len(base) == 1

            def rows(start: int, stop: int) -> None:
                kernels.write_all(out[start:stop], base if uniform else base[start:stop], local[start:stop], bound)

            kernels.rows(rows, len(out), len(out), PARALLEL_PAIRS)

    def _write_rows(self, vertices: np.ndarray) -> None:
        """out = base + local on these rows only (rounded as `_write_all` rounds)."""
        kernels.write_rows(self._out, self._base_layer(), self._local_layer(), self._error, vertices)


def _unmatched(previous: list[PointLight], lights: list[PointLight]) -> list[int]:
    """The indices of `lights` whose light is neither the same object as `previous`'s at that index nor
    equal to it, and those past its end. Only the indices `other_lights` finds are compared whole."""
    unmatched = [i for i in other_lights(previous, lights) if previous[i] != lights[i]]
    unmatched += range(min(len(previous), len(lights)), len(lights))
    return unmatched


def _applied_dense(entries: list[_Entry]) -> list[PointLight]:
    """The lights of the applied dense entries, in list order: what the base layer sums."""
    return [e.light for e in entries if e.applied and e.footprint.dense]


def _peaks(deltas: list[Delta]) -> list[float]:
    """Each delta's largest color component in magnitude (what it adds to the local layer's rounding bound)."""
    return [max(map(abs, dc)) for _, dc in deltas]


def _rounding(peaks: Sequence[float], magnitude: float) -> float:
    """What deltas whose colors' largest components in magnitude are `peaks` add to the local layer's
    rounding bound, on colors bounded by `magnitude`: one float64 rounding of each sum they make."""
    return _EPS64 * (len(peaks) * magnitude + sum(peaks))


def _too_coarse(error: float, magnitude: float) -> bool:
    """Whether a local layer's rounding bound nears float32 resolution of colors bounded by `magnitude`."""
    return error > _ERROR_ULPS * _EPS32 * max(magnitude, 1.0)


def _merge(deltas: list[Delta]) -> list[Delta]:
    """One delta per footprint (a recolor is minus the old color plus the new); none that cancel."""
    merged: dict[int, Delta] = {}
    for footprint, dc in deltas:
        key = id(footprint)
        if key in merged:
            dc = tuple(a + b for a, b in zip(merged[key][1], dc, strict=True))
        merged[key] = (footprint, dc)
    return [(footprint, dc) for footprint, dc in merged.values() if any(dc)]
