"""The stateful lighting engine the viewer keeps across frames: culled, cached, incremental.

`Lighting(mesh).update(lights, ambient)` gives the colors of `shade(mesh, lights,
ambient)` while doing only the work the change since the last call needs:

- culling: a light whose sphere misses the mesh box is skipped; otherwise a
  uniform grid over the vertices (`VertexGrid`, built once per mesh, on first
  need) yields the few contiguous runs of vertices whose cells overlap the
  sphere, and the compiled kernel (`kernels.footprint`) walks those runs alone;
- caching: light is additive, so each light keeps its `Footprint`, the factors
  att * ndotl of the vertices it reaches; the color is applied only when
  accumulating, so a recolor or a toggle re-accumulates without the kernel;
- incremental: lights are matched to the previous call's by position in the
  list, then by value, then by geometry (position and radius); only what
  changed is accumulated again. Nothing changed: nothing computed.

The colors are the sum of two layers:
- base, float32: ambient plus the lights covering most of the mesh ("dense"),
  re-summed from their cached factors whenever one of them or the ambient
  changes, in list order exactly as `shade` sums (so it never drifts, and with
  only large lights the colors are `shade`'s to the bit);
- local, float64: the lights reaching a small part of the mesh ("sparse"),
  edited in place (subtract the old contribution, add the new one) and
  re-summed from zero every `rebase_every` edits, when the edit costs more,
  or when its rounding-error bound nears float32 resolution of the colors.
  It holds sums of non-negative terms: a value within its rounding bound of 0
  is written as 0, so an edit never leaves a negative residue, and where no
  light reaches a vertex the color is exactly `shade`'s ambient.
A sparse edit rewrites only the output rows it touched.
"""

from __future__ import annotations

import math
import time
import weakref
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .compiled import kernels
from .light import PointLight, color_vector
from .mesh import Mesh, ShadingFrame
from .shade import PARALLEL_PAIRS, light_table, localize, reaches_box
from .tiled_engine import TiledEngines

#: Target number of vertices per occupied grid cell.
PER_CELL = 16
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
#: Absolute slack (frame units, where coordinates are <= 1) on cell bounds.
_CELL_SLACK = 1e-12


class VertexGrid:
    """The mesh's vertices bucketed in a uniform grid of its shading frame.

    Vertices are sorted by cell id (z, y, x), and their coordinates and normals
    gathered once in that order (`sorted`, (6, V) float32), so the vertices of a
    run of cells along x are one contiguous slice. `offsets[c]:offsets[c + 1]`
    is cell c's range. The cell size is chosen for about `per_cell` vertices per
    occupied cell, whatever the mesh's dimension (volume, surface, line).
    """

    def __init__(self, frame: ShadingFrame, per_cell: int = PER_CELL) -> None:
        start = time.perf_counter()
        coords = (frame.x, frame.y, frame.z)
        self.lo = np.array([float(c.min()) for c in coords])
        span = np.array([float(c.max()) for c in coords]) - self.lo
        count = len(frame.x)
        self.cell, self.dims = _cell_size(coords, self.lo, span, count, per_cell)
        ids = self._cell_ids(coords)
        self.order, self.offsets = kernels.counting_order(ids, int(np.prod(self.dims)))
        self.sorted = np.stack([c[self.order] for c in (*coords, frame.nx, frame.ny, frame.nz)])
        self.occupied = int(np.count_nonzero(np.diff(self.offsets)))
        self.build_seconds = time.perf_counter() - start

    @property
    def nbytes(self) -> int:
        return self.order.nbytes + self.sorted.nbytes + self.offsets.nbytes

    def _cell_ids(self, coords: Sequence[np.ndarray]) -> np.ndarray:
        nx, ny, _ = self.dims
        ix, iy, iz = (np.floor((c - lo) / self.cell).astype(np.int64) for c, lo in zip(coords, self.lo, strict=True))
        return (iz * ny + iy) * nx + ix

    def _cell_span(self, low: float, high: float, axis: int) -> tuple[int, int]:
        """First and last cell index along `axis` overlapping [low, high], clipped to the grid."""
        last, lo = float(self.dims[axis] - 1), float(self.lo[axis])
        return (
            math.floor(min(max((low - lo) / self.cell, 0.0), last)),
            math.floor(min(max((high - lo) / self.cell, 0.0), last)),
        )

    def _gaps(self, q: float, first: int, last: int, axis: int) -> np.ndarray:
        """Distance from q to each cell slab first..last along `axis` (0 inside), a hair short."""
        low = float(self.lo[axis]) + np.arange(first, last + 1) * self.cell
        return np.maximum(np.maximum(low - q, q - low - self.cell) - _CELL_SLACK, 0.0)

    def runs(self, center: Sequence[float], radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Start and end positions (in sorted order) of the runs of cells a sphere overlaps.

        One run per (z, y) row of cells the sphere reaches, trimmed along x to the
        sphere's chord through that row; empty runs are dropped. Cell indices are
        computed exactly as for the vertices, so the runs hold every vertex in the sphere.
        """
        cx, cy, cz = (float(c) for c in center)
        y0, y1 = self._cell_span(cy - radius, cy + radius, 1)
        z0, z1 = self._cell_span(cz - radius, cz + radius, 2)
        gy, gz = self._gaps(cy, y0, y1, 1), self._gaps(cz, z0, z1, 2)
        with np.errstate(over="ignore", invalid="ignore"):
            room = radius * radius - (gz * gz)[:, None] - (gy * gy)[None, :]
        inside = room >= 0
        rows = (np.arange(z0, z1 + 1)[:, None] * int(self.dims[1]) + np.arange(y0, y1 + 1)[None, :])[inside]
        half = np.sqrt(room[inside])
        last, lo = float(self.dims[0] - 1), float(self.lo[0])
        x0 = np.floor(np.clip((cx - half - lo) / self.cell, 0.0, last)).astype(np.int64)
        x1 = np.floor(np.clip((cx + half - lo) / self.cell, 0.0, last)).astype(np.int64)
        base = rows * int(self.dims[0])
        starts, ends = self.offsets[base + x0], self.offsets[base + x1 + 1]
        nonempty = ends > starts
        return starts[nonempty], ends[nonempty]


_GRIDS: weakref.WeakKeyDictionary[Mesh, VertexGrid] = weakref.WeakKeyDictionary()


def vertex_grid(mesh: Mesh) -> VertexGrid:
    """The grid of a mesh, built once and shared by every engine on it (a mesh never changes)."""
    grid = _GRIDS.get(mesh)
    if grid is None:
        grid = _GRIDS[mesh] = VertexGrid(mesh.frame)
    return grid


def _cell_size(
    coords: Sequence[np.ndarray], lo: np.ndarray, span: np.ndarray, count: int, per_cell: int
) -> tuple[float, np.ndarray]:
    """Cell edge and grid dimensions giving about `per_cell` vertices per occupied cell.

    Occupied cells grow like cell**-D for a mesh of dimension D (3 for a volume,
    2 for a surface, 1 for a curve): start from the volume guess, then correct
    with D measured from the last two tries. The dense cell table is capped at
    4 cells per vertex.
    """
    widest = float(span.max())
    if widest <= 0:
        return 1.0, np.ones(3, dtype=np.int64)
    target = max(1.0, count / per_cell)
    max_cells = 4 * count + 64
    cell = widest / target ** (1 / 3)
    tries: list[tuple[float, int]] = []
    while True:
        dims = np.floor(span / cell).astype(np.int64) + 1
        while np.prod(dims.astype(float)) > max_cells:
            cell *= 1.25
            dims = np.floor(span / cell).astype(np.int64) + 1
        marks = np.zeros(int(np.prod(dims)), dtype=bool)
        ix, iy, iz = (np.floor((c - c0) / cell).astype(np.int64) for c, c0 in zip(coords, lo, strict=True))
        marks[(iz * dims[1] + iy) * dims[0] + ix] = True
        occupied = int(np.count_nonzero(marks))
        tries.append((cell, occupied))
        if len(tries) == 4 or target / 1.5 <= occupied <= target * 1.5:
            return cell, dims
        dimension = 2.0
        (c_a, o_a), (c_b, o_b) = tries[-2:] if len(tries) >= 2 else (tries[-1], tries[-1])
        if c_a != c_b and o_a != o_b:
            dimension = min(3.0, max(1.0, math.log(o_b / o_a) / math.log(c_a / c_b)))
        cell *= (occupied / target) ** (1 / dimension)


@dataclass(frozen=True, eq=False)
class Footprint:
    """One light's factors att * ndotl on the vertices it may light, without its color.

    `vertices` None means every vertex, in mesh order (a light covering most of
    the mesh: it belongs to the base layer); otherwise the vertices with a
    nonzero factor. An empty footprint lights nothing.
    """

    vertices: np.ndarray | None  # intp mesh vertex ids, or None for all
    factors: np.ndarray  # float32, one per vertex of `vertices` (or of the mesh)

    @property
    def dense(self) -> bool:
        return self.vertices is None

    @property
    def reached(self) -> bool:
        return self.vertices is None or len(self.vertices) > 0

    @property
    def nbytes(self) -> int:
        return self.factors.nbytes + (0 if self.vertices is None else self.vertices.nbytes)


_UNREACHED = Footprint(np.empty(0, dtype=np.intp), np.empty(0, dtype=np.float32))

#: A sparse footprint and the color to add with it (negative to remove it).
Delta = tuple[Footprint, np.ndarray]


class _Entry:
    """A light of the current list and its footprint (None: disabled, never computed)."""

    __slots__ = ("applied", "brightness", "footprint", "light")

    def __init__(self, light: PointLight, footprint: Footprint | None) -> None:
        self.light = light
        self.footprint = footprint
        self.applied = light.enabled and footprint is not None and footprint.reached
        self.brightness = max(light.color) if self.applied else 0.0

    def color(self) -> np.ndarray:
        """What the entry contributes (zero when not applied)."""
        return np.array(self.light.color if self.applied else (0.0, 0.0, 0.0))


@dataclass
class _Totals:
    """Running sums over the current entries, updated with each change instead of recounted."""

    disabled: int = 0
    unreached: int = 0  # enabled but lighting no vertex
    cache_bytes: int = 0
    local_lights: int = 0  # applied sparse lights
    local_size: int = 0  # their footprints' vertices
    brightness: float = 0.0  # sum of applied lights' brightest component: bounds any color

    def add(self, entry: _Entry, sign: int) -> None:
        footprint = entry.footprint
        self.disabled += sign * (not entry.light.enabled)
        self.unreached += sign * (entry.light.enabled and not entry.applied)
        self.cache_bytes += sign * (0 if footprint is None else footprint.nbytes)
        if entry.applied and not footprint.dense:
            self.local_lights += sign
            self.local_size += sign * len(footprint.factors)
        self.brightness += sign * entry.brightness


@dataclass
class EngineStats:
    """What the last `Lighting.update` did and what it left out (for the panel)."""

    lights: int = 0
    disabled: int = 0
    out_of_reach: int = 0  # sphere misses the mesh box, or lights no vertex of the cells it reaches
    changed: int = 0  # lights whose factors were recomputed by the kernel
    reused: int = 0  # lights re-accumulated from cached factors (new color, toggled)
    vertices_visited: int = 0  # vertex-light pairs the kernel evaluated
    vertices_written: int = 0  # output rows rewritten
    resummed_base: bool = False  # ambient and large lights summed again
    rebased: bool = False  # the local (small lights) layer summed from zero
    seconds: float = 0.0
    cache_bytes: int = 0  # the footprints of the current lights
    index_bytes: int = 0  # the vertex grid

    @property
    def skipped(self) -> int:
        return self.disabled + self.out_of_reach


class Lighting:
    """Vertex colors of one mesh under changing lights, recomputed only where they changed.

    `update` returns the same (V, 3) float32 array object on every call, a
    read-only view of the engine's output that it overwrites in place: copy it
    to keep a frame, clamp into your own buffer. It equals `shade(mesh, lights,
    ambient)` to float32 rounding. After each update, `stats` says what was done,
    `changed` whether the colors differ from the previous update's, and
    `written_rows` which rows were rewritten when changed: an index array (may
    repeat) after a small-light edit, None when every row was.
    """

    def __init__(self, mesh: Mesh, rebase_every: int = 1 << 16) -> None:
        self.mesh = mesh
        self.rebase_every = rebase_every
        tiles = mesh.tiles
        #: a mesh of several tiles: one engine per tile, each in its own frame, composed
        self._tiled = TiledEngines(tiles, [Lighting(t.mesh, rebase_every) for t in tiles]) if len(tiles) > 1 else None
        n = mesh.vertex_count if self._tiled is None else 0  # tiled: the tiles' engines hold the buffers
        self._frame = mesh.frame
        self._grid: VertexGrid | None = None
        # allocated and touched here, not in the first frame
        # (V, 3): a vertex's three channels share a cache line when edited at random
        self._base = np.zeros((n, 3), dtype=np.float32)
        self._local = np.zeros((n, 3), dtype=np.float64)
        self._out = np.zeros((n, 3), dtype=np.float32)
        for buffer in (self._base, self._local, self._out):
            buffer.fill(0)
        self._view = self._out.view()
        self._view.flags.writeable = False
        self._entries: list[_Entry] = []
        self._totals = _Totals()
        self._ambient: tuple[float, float, float] | None = None  # None: nothing summed yet
        self._error = 0.0  # bound on the local layer's accumulated rounding (absolute)
        self._edits = 0  # local edits since its last re-sum
        self.stats = EngineStats()
        self.changed = False
        self.written_rows: np.ndarray | None = None

    @property
    def grid(self) -> VertexGrid:
        """The mesh's vertex grid, built on first use (lights covering the whole mesh need none)."""
        if self._grid is None:
            self._grid = vertex_grid(self.mesh)
        return self._grid

    def update(self, lights: Sequence[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
        """The vertex colors for these lights and ambient: the reused read-only (V, 3) float32 array."""
        if self._tiled is not None:  # several tiles: their engines do the work
            tiled = self._tiled
            colors = tiled.update(lights, ambient)
            self.stats, self.changed, self.written_rows = tiled.stats, tiled.changed, tiled.written_rows
            return colors
        start = time.perf_counter()
        ambient = color_vector(ambient, "ambient")
        stats = EngineStats(lights=len(lights))
        entries, base_changed, deltas = self._match(lights, stats)
        base_changed = base_changed or ambient != self._ambient
        self.changed = base_changed or bool(deltas)
        if base_changed:
            self._sum_base(entries, ambient)
            stats.resummed_base = True
        touched = None
        if deltas:
            if self._local_due(entries, deltas, ambient):
                self._rebase_local(entries)
                stats.rebased = True
            else:
                self._scatter(deltas)
                touched = np.concatenate([fp.vertices for fp, _ in deltas])
                magnitude = max(ambient) + self._totals.brightness
                self._error += _EPS64 * sum(magnitude + float(np.abs(dc).max()) for _, dc in deltas)
                self._edits += len(deltas)
        self.written_rows = touched
        if base_changed or stats.rebased:
            self._write_all()
            self.written_rows = None
            stats.vertices_written = len(self._out)
        elif touched is not None:
            self._write_rows(touched)
            stats.vertices_written = len(touched)
        totals = self._totals
        stats.disabled, stats.out_of_reach, stats.cache_bytes = totals.disabled, totals.unreached, totals.cache_bytes
        stats.index_bytes = 0 if self._grid is None else self._grid.nbytes
        self._entries = entries
        stats.seconds = time.perf_counter() - start
        self.stats = stats
        return self._view

    # -- matching the new list against the previous one -------------------------------------

    def _match(self, lights: Sequence[PointLight], stats: EngineStats) -> tuple[list[_Entry], bool, list[Delta]]:
        """Entries for `lights` reusing the previous ones; whether the base changed; the local deltas.

        Same object or equal value at the same index: reused as is (the usual
        frame: nothing or one light edited). The rest is matched by value (a
        reordering), then by geometry (a new color or a toggle keeps the
        factors), and whatever is left is computed anew or removed. A change
        to a dense light changes the base; a change to a sparse one is a
        delta of the local layer.
        """
        old = self._entries
        entries: list[_Entry | None] = [None] * len(lights)
        unmatched: list[int] = []
        for i, light in enumerate(lights):
            if i < len(old) and (old[i].light is light or old[i].light == light):
                entries[i] = old[i]
            else:
                unmatched.append(i)
        if not unmatched and len(old) == len(lights):
            return old, False, []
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
                        deltas.append((e.footprint, sign * e.color()))
        return entries, base_changed, _merge(deltas)  # type: ignore[arg-type]

    def _footprints(self, lights: list[PointLight], stats: EngineStats) -> list[Footprint | None]:
        """Footprints of new lights (None when disabled)."""
        return [self._footprint(light, stats) if light.enabled else None for light in lights]

    def _footprint(self, light: PointLight, stats: EngineStats) -> Footprint:
        """A light's factors: none, on every vertex (dense), or on the vertices of the cell runs it reaches."""
        frame = self._frame
        if not reaches_box(light, *self.mesh.bounds):
            return _UNREACHED
        local = localize(frame, light)
        row = light_table(frame, [(light, local)])[0]
        stats.changed += 1
        n = self.mesh.vertex_count
        if local.far_direction is None:
            # the kernel's own sphere: its float32 center and radius
            inv_radius = float(np.float32(local.inv_radius))
            reach = (1 + _REACH_MARGIN) / inv_radius + _REACH_SLACK if inv_radius > 0 else math.inf
            center = [float(v) for v in local.position.astype(np.float32)]
            corner = [abs(c) + h for c, h in zip(center, frame.half_extent, strict=True)]
            if math.hypot(*corner) > reach:  # not trivially covering the whole mesh
                grid = self.grid
                starts, ends = grid.runs(center, reach)
                lengths = ends - starts
                if int(lengths.sum()) <= DENSE_FRACTION * n:
                    vertices, factors, kept, visited = kernels.footprint(
                        grid.sorted, grid.order, frame.local64, row, starts, lengths
                    )
                    stats.vertices_visited += visited
                    return Footprint(vertices[:kept].copy(), factors[:kept].copy()) if kept else _UNREACHED
        factors = np.empty(n, np.float32)
        columns = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz, frame.local64)

        def rows(start: int, stop: int) -> None:
            kernels.factors_all(*(c[start:stop] for c in columns), row, factors[start:stop])

        kernels.rows(rows, n, n, PARALLEL_PAIRS)
        stats.vertices_visited += n
        return Footprint(None, factors)

    # -- accumulation -------------------------------------------------------------------------

    def _sum_base(self, entries: list[_Entry], ambient: tuple[float, float, float]) -> None:
        """base = ambient + every applied dense light, in list order, float32 as `shade` sums."""
        base = self._base
        dense = [(e.footprint.factors, np.array(e.light.color)) for e in entries if e.applied and e.footprint.dense]
        if not dense:
            base[:] = ambient
        ambient_row = np.array(ambient)

        def rows(start: int, stop: int) -> None:
            for k, (factors, color) in enumerate(dense):
                kernels.add_dense(base[start:stop], factors[start:stop], color, ambient_row, k == 0)

        kernels.rows(rows, len(base), len(base) * len(dense), PARALLEL_PAIRS)
        self._ambient = ambient

    def _local_due(self, entries: list[_Entry], deltas: list[Delta], ambient: Sequence[float]) -> bool:
        """Whether to re-sum the local layer rather than apply the deltas."""
        if self._edits + len(deltas) > self.rebase_every:
            return True
        totals = self._totals
        if totals.local_lights == 0:
            return True  # back to exactly zero
        delta_cost = sum(len(fp.factors) for fp, _ in deltas)
        if delta_cost >= _RESUM_COST * len(self._out) + totals.local_size:
            return True
        magnitude = max(ambient) + totals.brightness
        error = self._error + _EPS64 * sum(magnitude + float(np.abs(dc).max()) for _, dc in deltas)
        return error > _ERROR_ULPS * _EPS32 * max(magnitude, 1.0)

    def _rebase_local(self, entries: list[_Entry]) -> None:
        """local = every applied sparse light, summed from zero."""
        self._local.fill(0)
        self._scatter([(e.footprint, e.color()) for e in entries if e.applied and not e.footprint.dense])
        self._error = 0.0
        self._edits = 0

    def _scatter(self, deltas: list[Delta]) -> None:
        """local += color * factors for each delta, float64, in order."""
        for footprint, color in deltas:
            kernels.accumulate(self._local, footprint.vertices, footprint.factors, color)

    def _write_all(self) -> None:
        """out = base + local, every row (base alone when no small light is applied: local is then 0)."""
        if self._totals.local_lights == 0:
            np.copyto(self._out, self._base)
        else:
            kernels.write_all(self._out, self._base, self._local, self._error)

    def _write_rows(self, vertices: np.ndarray) -> None:
        """out = base + local on these rows only (rounded as `_write_all` rounds)."""
        kernels.write_rows(self._out, self._base, self._local, self._error, vertices)


def _merge(deltas: list[Delta]) -> list[Delta]:
    """One delta per footprint (a recolor is minus the old color plus the new); none that cancel."""
    merged: dict[int, Delta] = {}
    for footprint, dc in deltas:
        key = id(footprint)
        merged[key] = (footprint, merged[key][1] + dc) if key in merged else (footprint, dc)
    return [(footprint, dc) for footprint, dc in merged.values() if dc.any()]
