"""Vertex lighting: ambient plus, per light, color * max(0, 1 - d/r) * max(0, n.L/d).

The kernel (`kernels`, compiled) works on float32 structure-of-arrays offsets from a
float64 origin (see `ShadingFrame`), block by block with every light per block. A mesh
that one such frame cannot resolve is shaded tile by tile, each tile in its own frame
(see `tiles`).

Edge cases, all finite by construction:
- light exactly on a vertex (d == 0): the vertex gets the light's full color
  (att = 1, n.L/d taken as 1, its limit when approaching along the normal);
  vertices within `kernels.NEAR` of a light take the difference from their float64
  offsets, so only a light within float64 resolution of the vertex counts as on it;
- light beyond the float32 range of the frame (over 2**24 mesh sizes away):
  its direction and distance are taken once from the mesh centre in float64,
  exact to float32 precision at that distance;
- a light whose sphere does not touch the mesh's box (a tile's box, tile by tile) is skipped.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import accumulate

import numpy as np

from ..frame import ShadingFrame
from ..geometry.tiles import mesh_tiles, scatter_rows
from ..light import COLOR, RADIUS, PointLight, color_vector, light_numbers
from ..mesh import Mesh, safe_norm
from .compiled import kernels

#: Lights farther than this many frame units (mesh half-sizes) from the centre
#: use the far path: the mesh is a point at float32 precision from there.
FAR = 2.0**24
#: The largest float32: the kernels read inverse radii in float32, clamped to it.
F32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class LocalLight:
    """A light expressed in a frame: what the kernel needs, all finite."""

    position: np.ndarray  # (3,) float64 frame units (near lights only)
    far_direction: np.ndarray | None  # unit (3,) when far, else None
    far_attenuation: float  # att at the mesh centre when far


def reaches_box(light: PointLight, lo: Sequence[float], hi: Sequence[float]) -> bool:
    """True when the light's sphere reaches into the box [lo, hi] (world units, float64).

    Plain floats, not numpy: this runs once per light per update. Gaps are halved
    so nothing overflows at 1e308; a light inside the box always reaches it, even
    when half its radius underflows to 0.
    """
    (qx, qy, qz), (ax, ay, az), (bx, by, bz) = light.position, lo, hi
    gap = math.hypot((qx - min(max(qx, ax), bx)) / 2, (qy - min(max(qy, ay), by)) / 2, (qz - min(max(qz, az), bz)) / 2)
    return gap == 0 or gap < light.radius / 2


def near(q_local: np.ndarray) -> np.ndarray:
    """Whether lights at these frame positions (..., 3) take the near path (else the far one): every
    coordinate within FAR (`kernels.near_flags`)."""
    q = np.asarray(q_local, dtype=np.float64)
    flags = np.empty(q.shape[:-1], dtype=np.bool_)
    kernels.near_flags(q.reshape(-1, 3), FAR, flags.reshape(-1))
    return flags


def localize(frame: ShadingFrame, lights: Sequence[PointLight]) -> list[LocalLight]:
    """Express lights in the frame's units, each on the near or far path: one compiled call each for
    all the lights' positions and paths, not one per light (at 3 lights, the calls of a small mesh's
    `shade` cost about what its kernel does)."""
    if not lights:
        return []
    q_local = frame.to_local(np.array([light.position for light in lights], dtype=np.float64))
    return [
        LocalLight(q, None, 0.0) if is_near else _far(frame, light, q)
        for light, q, is_near in zip(lights, q_local, near(q_local).tolist(), strict=True)
    ]


def _far(frame: ShadingFrame, light: PointLight, q_local: np.ndarray) -> LocalLight:
    """A light on the far path: its direction and attenuation from the mesh centre, in float64."""
    half = np.asarray(light.position, dtype=np.float64) / 2 - frame.origin / 2
    dist_half = float(safe_norm(half))
    att = max(0.0, 1.0 - dist_half / (light.radius / 2))
    return LocalLight(q_local, half / dist_half, att)


def near_table(frame: ShadingFrame, q_local: np.ndarray, lights: Sequence[PointLight]) -> np.ndarray:
    """(L, kernels.ROW) float64: near lights (frame positions q_local, (L, 3)) as the compiled kernels
    read them (see `kernels`), built for all at once."""
    table = np.zeros((len(lights), kernels.ROW))
    if lights:
        numbers = light_numbers(lights)
        radii, colors = np.ascontiguousarray(numbers[:, RADIUS]), np.ascontiguousarray(numbers[:, COLOR])
        kernels.near_rows(table, np.asarray(q_local, dtype=np.float64), radii, colors, frame.scale, F32_MAX)
    return table


def light_table(frame: ShadingFrame, lights: Sequence[tuple[PointLight, LocalLight]]) -> np.ndarray:
    """(L, kernels.ROW) float64: the lights as the compiled kernels read them (see `kernels`):
    `near_table`'s rows, the far lights' direction and attenuation in place of position and radius."""
    table = near_table(frame, np.array([local.position for _, local in lights]), [light for light, _ in lights])
    for row, (_, local) in zip(table, lights, strict=True):
        if local.far_direction is not None:
            row[kernels.Q64 : kernels.INV_R + 1] = 0.0
            row[kernels.FAR] = 1
            row[kernels.FAR_DIR : kernels.FAR_DIR + 3] = local.far_direction
            row[kernels.FAR_ATT] = local.far_attenuation
    return table


@dataclass(frozen=True, eq=False)
class PlacedLights:
    """Lights placed in a frame, as the kernels read them, by name: for a renderer that evaluates the
    formula itself (the GL exact view) and must read the very numbers the kernels do, the inverse radius
    clamped to float32 included. Rows are the lights, in order; far lights (the mesh a point from
    there) carry a direction and one attenuation instead of a position and an inverse radius (zeros)."""

    table: np.ndarray  # (L, kernels.ROW) float64, `light_table`'s rows
    far: np.ndarray  # (L,) bool: on the far path
    positions: np.ndarray  # (L, 3) frame positions
    inverse_radii: np.ndarray  # (L,) frame scale / radius, clamped to the float32 range
    far_directions: np.ndarray  # (L, 3) unit directions from the mesh centre
    far_attenuations: np.ndarray  # (L,) attenuation at the mesh centre
    colors: np.ndarray  # (L, 3)


def place_lights(frame: ShadingFrame, lights: Sequence[tuple[PointLight, LocalLight]]) -> PlacedLights:
    """The lights (with their `LocalLight`, as `reaching_lights` gives them) placed in the frame, by name:
    views of their `light_table`."""
    table = light_table(frame, lights)
    q, far, c = kernels.Q64, kernels.FAR_DIR, kernels.COLOR
    return PlacedLights(
        table, table[:, kernels.FAR] != 0, table[:, q : q + 3], table[:, kernels.INV_R], table[:, far : far + 3],
        table[:, kernels.FAR_ATT], table[:, c : c + 3],
    )  # fmt: skip


@dataclass
class ShadeStats:
    """What one shading pass did and what it left out."""

    lights: int = 0
    disabled: int = 0
    out_of_reach: int = 0
    evaluations: int = 0  # vertex-light pairs computed

    @property
    def skipped(self) -> int:
        return self.disabled + self.out_of_reach


def reaching_lights(
    frame: ShadingFrame, lights: Iterable[PointLight], lo: np.ndarray, hi: np.ndarray, stats: ShadeStats
) -> list[tuple[PointLight, LocalLight]]:
    """The enabled lights whose sphere reaches the box [lo, hi], in the frame; counts the others in stats."""
    lo, hi = np.asarray(lo, dtype=np.float64).tolist(), np.asarray(hi, dtype=np.float64).tolist()  # plain floats
    kept = []
    for light in lights:
        stats.lights += 1
        if not light.enabled:
            stats.disabled += 1
        elif not reaches_box(light, lo, hi):
            stats.out_of_reach += 1
        else:
            kept.append(light)
    return list(zip(kept, localize(frame, kept), strict=True))


#: Vertex-light pairs from which both cores pay for waking the second thread (measured by
#: bench/bench_shade.py: below it the parallel kernel is no faster).
PARALLEL_PAIRS = 1 << 18


def shade_into(mesh: Mesh, lights: Iterable[PointLight], ambient: Sequence[float], out: np.ndarray) -> ShadeStats:
    """Fill out (V, 3) float32 with ambient plus every light that reaches the mesh, tile by tile
    where one frame cannot resolve the whole mesh (see `tiles`)."""
    stats = ShadeStats()
    ambient = np.array(color_vector(ambient, "ambient"))
    tiles = mesh_tiles(mesh)
    lights = list(lights)
    enabled = [light for light in lights if light.enabled]
    stats.lights, stats.disabled = len(lights), len(lights) - len(enabled)
    # several tiles: the vectorised box test first, then the exact one on its few hits
    candidates = None if tiles.single else tiles.reached(enabled)  # (L, T)
    reached = np.zeros(len(enabled), dtype=bool)
    parts = []
    for t, tile in enumerate(tiles):
        frame, (lo, hi) = tile.frame, tile.mesh.bounds.tolist()  # plain floats for `reaches_box`
        near_box = range(len(enabled)) if candidates is None else np.flatnonzero(candidates[:, t]).tolist()
        kept = [i for i in near_box if reaches_box(enabled[i], lo, hi)]
        reached[kept] = True
        tile_lights = [enabled[i] for i in kept]
        parts.append((frame, light_table(frame, list(zip(tile_lights, localize(frame, tile_lights), strict=True)))))
    by_tile = out if tiles.single else np.empty_like(out)  # tile after tile, in `tiles.order`
    stats.evaluations = _shade_parts(parts, ambient, by_tile)
    if not tiles.single:
        scatter_rows(out, tiles.order, by_tile)
    stats.out_of_reach = len(enabled) - int(np.count_nonzero(reached))
    return stats


def _shade_parts(parts: list[tuple[ShadingFrame, np.ndarray]], ambient: np.ndarray, out: np.ndarray) -> int:
    """out = ambient plus each part's light table on its frame's vertices, the parts' rows one after
    the other, on both cores when the work is large; the vertex-light pairs computed."""
    sizes = [len(frame.x) for frame, _ in parts]
    firsts = list(accumulate(sizes, initial=0))
    evaluations = sum(len(table) * size for (_, table), size in zip(parts, sizes, strict=True))

    def rows(start: int, stop: int) -> None:
        for (frame, table), first, end in zip(parts, firsts[:-1], firsts[1:], strict=True):
            if first < stop and start < end:
                low, high = max(start, first) - first, min(stop, end) - first
                arrays = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz, frame.local64)
                if (low, high) != (0, end - first):  # a piece of the part: views of its rows
                    arrays = tuple(a[low:high] for a in arrays)
                kernels.shade_serial(*arrays, table, ambient, out[first + low : first + high])

    kernels.rows(rows, firsts[-1], evaluations, PARALLEL_PAIRS)
    return evaluations


def shade(mesh: Mesh, lights: Iterable[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Vertex colors (V, 3) float32, unclamped and always finite."""
    out = np.empty((mesh.vertex_count, 3), dtype=np.float32)
    shade_into(mesh, lights, ambient, out)
    return out
