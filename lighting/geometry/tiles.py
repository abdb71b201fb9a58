"""Tiles: parts of a mesh, each shaded in a float32 frame of its own, where one frame cannot resolve them all.

One `ShadingFrame` per mesh resolves about 2**-24 of the mesh's half-size: a 1e-3
feature inside a 2e6-wide mesh is then below float32 resolution. The vertices are
split recursively at the midpoint of their box's widest axis (not the median: a
midpoint split isolates a small cluster far from the rest, so its tile's box is the
cluster's own box). A part is a tile when its frame resolves the local geometry:

    box extent <= 2**RESOLUTION_BITS x the shortest positive edge incident to any of its vertices

(vertices on no positive edge impose nothing), or when its points coincide. Ordinary
meshes (a few thousand edges across) are one tile and shade exactly as before. Each
tile's frame resolves every vertex to 2**(RESOLUTION_BITS - 24) of its shortest incident
edge. The split is bounded (`MAX_TILES`, `WORK`): no input makes it explode; past the
bound the parts left become tiles as they are, each still no coarser than the mesh's frame.

The error metric groups triangles by the same rule (a triangle's box, its own shortest edge).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..frame import ShadingFrame
from ..light import PointLight
from ..mesh import Mesh, safe_norm

#: A part's box may span 2**16 of its shortest edge: the 100k-vertex grid (316 edges across), the
#: bundled scene and scanned models stay one tile, even those with a few sliver edges (ogre: box 29,000
#: shortest edges across, beast: 48,000; 2**12 would cut them into 18 and 19 tiles), and float32
#: offsets (2**-24 of the box) still resolve 2**-8 of the shortest edge.
RESOLUTION_BITS = 16
#: At most this many tiles per mesh (or triangle groups): the per-tile Python work of a shading pass
#: stays in the milliseconds.
MAX_TILES = 1024
#: The split visits at most WORK x (items) items in all: a balanced split into T tiles visits about
#: items x log2(T), and a chain of ever smaller clusters (each split peeling off a few) cannot make
#: it quadratic.
WORK = 64


def _halved(a: np.ndarray) -> np.ndarray:
    """a / 2: differences of halves never overflow, at any finite coordinate."""
    return np.ldexp(a, -1)


def _edge_lengths(positions: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(F, 3) half max-norm lengths of each triangle's edges, corner k to k + 1 (0 where they coincide).

    Column by column (one-dimensional gathers): several times faster than on (F, 3, 3) corner arrays.
    """
    half = _halved(positions).T.copy()
    corners = triangles.T.copy()
    lengths = np.empty((3, len(triangles)))
    for k in range(3):
        a, b = corners[k], corners[(k + 1) % 3]
        longest = lengths[k]
        np.abs(half[0][a] - half[0][b], out=longest)
        for c in (1, 2):
            np.maximum(longest, np.abs(half[c][a] - half[c][b]), out=longest)
    return lengths.T


def partition(centres: np.ndarray, lo: np.ndarray, hi: np.ndarray, finest: np.ndarray) -> list[np.ndarray]:
    """Groups of item ids (every item in one group): items with boxes [lo, hi], centres, and the
    finest length each must resolve (half lengths, as `_edge_lengths`; inf: none), split at the
    midpoint of the widest axis of the centres' box until each group's box spans at most
    2**RESOLUTION_BITS of its finest length (see the module docstring)."""
    count = len(centres)
    groups: list[np.ndarray] = []
    queue = deque([np.arange(count)] if count else [])
    budget = WORK * count
    while queue:
        ids = queue.popleft()
        if len(groups) + len(queue) + 2 > MAX_TILES or budget < len(ids):
            groups.append(ids)
            continue
        budget -= len(ids)
        c = centres[ids]
        c_lo, c_hi = c.min(axis=0), c.max(axis=0)
        box_lo, box_hi = (c_lo, c_hi) if lo is centres and hi is centres else (lo[ids].min(0), hi[ids].max(0))
        if float(np.max(_halved(box_hi) - _halved(box_lo))) <= 2.0**RESOLUTION_BITS * float(finest[ids].min()):
            groups.append(ids)
            continue
        axis = int(np.argmax(_halved(c_hi) - _halved(c_lo)))
        low, high = float(c_lo[axis]), float(c_hi[axis])
        if low == high:  # every centre the same point: nothing to split
            groups.append(ids)
            continue
        middle = low / 2 + high / 2  # in [low, high]; `<` below when it rounds onto `high`
        left = c[:, axis] <= middle if middle < high else c[:, axis] < middle
        queue.extend((ids[left], ids[~left]))
    return groups


@dataclass(frozen=True, eq=False)
class Tile:
    """Some vertices of a mesh (`vertices`, ids into it) and their own mesh, without triangles, whose
    `frame` shades them and whose `bounds` cull lights."""

    vertices: np.ndarray
    mesh: Mesh

    @property
    def frame(self) -> ShadingFrame:
        return self.mesh.frame


def mesh_tiles(mesh: Mesh) -> MeshTiles:
    """The parts of a mesh shaded each in a frame of its own (see the module docstring), found once per
    mesh (`Mesh.derived`): one, the mesh itself, for ordinary meshes."""
    return mesh.derived(MeshTiles)


class MeshTiles(Sequence[Tile]):
    """A mesh's tiles (`mesh_tiles`): one (the mesh itself) for ordinary meshes, else its parts by the
    rule above.

    `order` lists the vertices tile by tile (tile t's are `order[starts[t]:starts[t + 1]]`), so a
    (V, 3) array filled tile by tile reaches mesh order in one scatter.
    """

    def __init__(self, mesh: Mesh) -> None:
        self.mesh = mesh
        edges = _edge_lengths(mesh.positions, mesh.triangles)
        lo, hi = mesh.bounds
        extent = float(np.max(_halved(hi) - _halved(lo)))
        if extent <= 2.0**RESOLUTION_BITS * float(np.min(edges, where=edges > 0, initial=np.inf)):  # the usual case
            groups = [np.arange(mesh.vertex_count)]
        else:
            finest = np.full(mesh.vertex_count, np.inf)
            shortest = np.where(edges > 0, edges, np.inf)
            for k in range(3):  # each edge k (corner k to k + 1) bounds both its ends
                np.minimum.at(finest, mesh.triangles[:, k], shortest[:, k])
                np.minimum.at(finest, mesh.triangles[:, (k + 1) % 3], shortest[:, k])
            groups = partition(mesh.positions, mesh.positions, mesh.positions, finest)
        self.tiles = [Tile(ids, mesh if len(groups) == 1 else mesh.vertex_subset(ids)) for ids in groups]
        self.order = np.concatenate(groups)
        self.starts = np.cumsum([0] + [len(ids) for ids in groups])
        self.boxes = np.stack([tile.mesh.bounds for tile in self.tiles])  # (T, 2, 3) float64: each tile's box

    @property
    def single(self) -> bool:
        """Whether the mesh is one tile, the mesh itself: its colors need no scatter."""
        return len(self.tiles) == 1

    def __len__(self) -> int:
        return len(self.tiles)

    def __getitem__(self, index):  # type: ignore[override]
        return self.tiles[index]

    @property
    def triangle_groups(self) -> list[TriangleGroup]:
        """The mesh's triangles of positive area split by the tile rule (`triangle_groups`), found once."""
        return self.mesh.derived(triangle_groups)

    def reached(self, lights: Sequence[PointLight]) -> np.ndarray:
        """(L, T) bool: which tiles' boxes each light's sphere may reach, in one vectorised test.

        A hair generous (the distance to the box taken a relative 1e-9 short), so that the exact
        per-light test (`shade.reaches_box`), run on the candidates alone, decides as it would alone.
        """
        if not lights:
            return np.zeros((0, len(self)), dtype=bool)
        q = _halved(np.array([light.position for light in lights]))[:, None, :]  # (L, 1, 3)
        lo, hi = _halved(self.boxes[:, 0])[None], _halved(self.boxes[:, 1])[None]  # (1, T, 3)
        gap = safe_norm(q - np.clip(q, lo, hi))  # (L, T) half distances
        radius = np.array([light.radius for light in lights])[:, None] / 2
        return (gap == 0) | (gap * (1 - 1e-9) < radius)


@dataclass(frozen=True, eq=False)
class TriangleGroup:
    """Triangles of a mesh evaluated in one frame: `rows`, their rows among the mesh's triangles of
    positive area (in `frame.areas > 0` order); `corners`, their vertices (ids into the mesh), None when
    they are the mesh's own; `triangles`, renumbered into `corners`; `mesh`, the mesh of the corners
    (without triangles, or the mesh itself), whose frame resolves them."""

    rows: np.ndarray
    corners: np.ndarray | None
    triangles: np.ndarray
    mesh: Mesh


def triangle_groups(mesh: Mesh) -> list[TriangleGroup]:
    """The mesh's triangles of positive area in groups by the tile rule (each triangle's box and its own
    shortest edge); one group, the mesh itself, when the mesh is one tile."""
    positive = mesh.frame.areas > 0
    triangles = mesh.triangles[positive]
    if mesh_tiles(mesh).single:
        return [TriangleGroup(np.arange(len(triangles)), None, triangles, mesh)]
    edges = _edge_lengths(mesh.positions, triangles)
    corners = mesh.positions[triangles]
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    finest = np.where(edges > 0, edges, np.inf).min(axis=1)
    groups = []
    for rows in partition(_halved(lo) + _halved(hi), lo, hi, finest):
        vertices, local = np.unique(triangles[rows], return_inverse=True)
        groups.append(TriangleGroup(rows, vertices, local.reshape(-1, 3), mesh.vertex_subset(vertices)))
    return groups


def scatter_rows(out: np.ndarray, rows: np.ndarray, values: np.ndarray) -> None:
    """out[rows] = values for C-contiguous (N, 3) arrays, each row moved as one 12-byte item
    (three times faster than numpy's row-wise fancy assignment)."""
    row = np.dtype((np.void, out.strides[0]))
    np.put(out.view(row).ravel(), rows, np.ascontiguousarray(values).view(row).ravel())
