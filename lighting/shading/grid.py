"""The engine's spatial index: a mesh's vertices bucketed in a uniform grid of its shading frame.

Built once per mesh on first need (`vertex_grid`, kept by `Mesh.derived`), by compiled loops on every
core; a light's sphere then yields the few contiguous runs of vertices its cells overlap
(`kernels.grid_runs`, inside `kernels.footprints`, `kernels.moved` and `kernels.cluster_shade`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from ..frame import ShadingFrame
from ..mesh import Mesh
from .compiled import kernels
from .shade import PARALLEL_PAIRS

#: Vertices per occupied grid cell, at least and at most: a light's cell runs cost about 0.1 us each
#: whatever their length, and its query reaches past its sphere by up to a cell. On a large mesh 64 (a
#: surface's cells about 8 x 8 vertices) halves a many-lights frame against 16 for the same drag
#: (`bench_engine.py`); a small mesh keeps `CELLS` cells, so that a small light visits a small share of it.
PER_CELL = (16, 64)
CELLS = 4096


class GridArrays(NamedTuple):
    """What the compiled cell walks read of a grid, in their argument order (`kernels.footprints`,
    `kernels.moved`, `kernels.cluster_shade`): a named record passed as `*grid.arrays`."""

    sorted_points: np.ndarray  # (6, V) float32 coordinates and normals in cell order
    order: np.ndarray  # (V,) int32 mesh vertex id of each sorted position
    p64: np.ndarray  # (V, 3) float64 frame offsets, mesh order (`ShadingFrame.local64`)
    lo: np.ndarray  # (3,) the points' box
    hi: np.ndarray
    cell: float  # cell edge, frame units
    dims: np.ndarray  # (3,) int64 cells per axis
    offsets: np.ndarray  # (cells + 1,) int64 each cell's first sorted position


class VertexGrid:
    """The mesh's vertices bucketed in a uniform grid of its shading frame.

    Vertices are sorted by cell id (z, y, x), and their coordinates and normals
    gathered once in that order (`sorted`, (6, V) float32), so the vertices of a
    run of cells along x are one contiguous slice. `offsets[c]:offsets[c + 1]`
    is cell c's range. The cell size is chosen for about `per_cell` vertices per
    occupied cell (by default from `PER_CELL` and `CELLS`), whatever the mesh's
    dimension (volume, surface, line). Built by
    compiled loops on every core (`kernels.cell_counts`, `grid_fill`, `gather`): a few passes over the vertices.
    """

    def __init__(self, frame: ShadingFrame, per_cell: int | None = None) -> None:
        start = time.perf_counter()
        coords = (frame.x, frame.y, frame.z)
        self.lo = np.array([float(c.min()) for c in coords])
        self.hi = np.array([float(c.max()) for c in coords])
        if per_cell is None:
            per_cell = min(PER_CELL[1], max(PER_CELL[0], len(coords[0]) // CELLS))
        ids, pieces, total = self._cells(coords, self.hi - self.lo, per_cell)
        self.order, self.offsets = self._sorted(ids, pieces, total)
        count = len(self.order)
        self.sorted = np.empty((6, count), dtype=np.float32)
        sources = (*coords, frame.nx, frame.ny, frame.nz)

        def gather(start: int, stop: int) -> None:
            for row, source in enumerate(sources):
                kernels.gather(source, self.order, self.sorted, row, start, stop)

        kernels.rows(gather, count, 6 * count, PARALLEL_PAIRS)
        self.arrays = GridArrays(
            self.sorted, self.order, frame.local64, self.lo, self.hi, self.cell, self.dims, self.offsets
        )
        self.nbytes = self.order.nbytes + self.sorted.nbytes + self.offsets.nbytes  # read by every update's stats
        self.build_seconds = time.perf_counter() - start

    def _cells(
        self, coords: tuple[np.ndarray, ...], span: np.ndarray, per_cell: int
    ) -> tuple[np.ndarray, dict, np.ndarray]:
        """The cell size (`cell`, `dims`, `occupied`) for about `per_cell` points per occupied cell, the
        points' cell ids, the cell counts of each piece of the points (by first point) as the cores
        counted them (`kernels.cell_counts`), and their sum, for `_sorted`.

        First guess: the edge whose grid over the box has the target count of cells, exact for a box
        filled evenly (a volume, or a surface as thin as a cell). Occupied cells grow like cell**-D
        for points of dimension D (3 for a volume, 2 for a surface, 1 for a curve): each further try
        corrects with D measured from the last two, at most 4 (one pass over the points each, on
        every core). The cell table is capped at 4 cells per point.
        """
        count = len(coords[0])
        ids = np.empty(count, dtype=np.int32)  # cells <= 4 per point + 64
        if not span.max() > 0:  # every point in one cell
            self.cell, self.dims, self.occupied = 1.0, np.ones(3, dtype=np.int64), 1
            pieces = self._counted(coords, self.cell, self.dims, ids)
            return ids, pieces, sum(pieces.values())
        target = max(1.0, count / per_cell)
        max_cells = 4.0 * count + 64.0
        cell = _cell_guess(span.tolist(), target)
        previous_cell, previous_occupied = cell, 0
        for attempt in range(4):
            while True:
                dims = np.floor(span / cell).astype(np.int64) + 1
                if float(dims[0]) * float(dims[1]) * float(dims[2]) <= max_cells:
                    break
                cell *= 1.25
            pieces = self._counted(coords, cell, dims, ids)
            total = sum(pieces.values())
            occupied = int(np.count_nonzero(total))
            if attempt == 3 or target / 1.5 <= occupied <= target * 1.5:
                break
            dimension = 2.0
            if attempt > 0 and previous_cell != cell and previous_occupied != occupied:
                dimension = min(3.0, max(1.0, math.log(occupied / previous_occupied) / math.log(previous_cell / cell)))
            previous_cell, previous_occupied = cell, occupied
            cell *= (occupied / target) ** (1.0 / dimension)
        self.cell, self.dims, self.occupied = cell, dims, occupied
        return ids, pieces, total

    def _counted(self, coords: tuple[np.ndarray, ...], cell: float, dims: np.ndarray, ids: np.ndarray) -> dict:
        """The points' cell ids written into `ids`, and each core's piece's cell counts (by first point)."""
        pieces: dict[int, np.ndarray] = {}
        cells = int(dims[0] * dims[1] * dims[2])

        def count(start: int, stop: int) -> None:
            counts = pieces[start] = np.zeros(cells, dtype=np.int32)
            kernels.cell_counts(*coords, self.lo, cell, dims, ids, counts, start, stop)

        kernels.rows(count, len(ids), len(ids), PARALLEL_PAIRS)
        return pieces

    @staticmethod
    def _sorted(ids: np.ndarray, pieces: dict[int, np.ndarray], total: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(order, offsets): the stable order of the points by cell id, and each cell's start (cells + 1
        offsets). A counting sort, each piece of the points placed by the core that counted it, from
        where the pieces before it end in each cell: the order of one serial pass."""
        offsets = np.zeros(len(total) + 1, dtype=np.int64)
        np.cumsum(total, out=offsets[1:])
        fills, fill = {}, offsets[:-1].copy()
        for start in sorted(pieces):
            fills[start] = fill
            fill = fill + pieces[start]
        order = np.empty(len(ids), dtype=np.int32)

        def place(start: int, stop: int) -> None:  # the counting pass's pieces: same count and threshold
            kernels.grid_fill(ids, fills[start], order, start, stop)

        kernels.rows(place, len(ids), len(ids), PARALLEL_PAIRS)
        return order, offsets

    def runs(self, center: Sequence[float], radius: float) -> tuple[np.ndarray, np.ndarray]:
        """Start and end positions (in sorted order) of the runs of cells a sphere overlaps (`kernels.grid_runs`)."""
        query = (np.array([center], dtype=np.float64), np.array([radius], dtype=np.float64))
        everywhere = (0, len(self.order))  # no cut to a range of sorted positions
        starts, ends, _ = kernels.grid_runs(self.lo, self.hi, self.cell, self.dims, self.offsets, *query, *everywhere)
        return starts, ends


def _cell_guess(span: list[float], target: float) -> float:
    """The cell edge whose grid over a box of sides `span` (each axis at least one cell) has `target`
    cells: a bisection in the logarithm (the box's widest side must be > 0). Plain floats: once per
    grid, where loading a compiled version would cost the first frame milliseconds."""
    widest = max(span)
    low, high = widest / (target + 1.0), widest * 2.0  # box cells: over the target at low, 1 at high
    for _ in range(60):
        middle = math.sqrt(low * high)
        if (span[0] / middle + 1.0) * (span[1] / middle + 1.0) * (span[2] / middle + 1.0) > target:
            low = middle
        else:
            high = middle
    return high


def vertex_grid(mesh: Mesh) -> VertexGrid:
    """The grid of a mesh, built once and shared by every engine on it (`Mesh.derived`: a mesh never changes)."""
    return mesh.derived(_grid_of)


def _grid_of(mesh: Mesh) -> VertexGrid:
    return VertexGrid(mesh.frame)
