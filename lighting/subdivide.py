"""Tessellation: split triangles until no edge is longer than a limit.

Each round splits every edge longer than the limit at its midpoint, once, for
all triangles that share it (an edge is its pair of vertex indices), then
re-triangulates each triangle by how many of its edges were split: 1 -> 2
(bisection), 2 -> 3 (the shorter diagonal across the remaining quad),
3 -> 4 (midpoint triangle). Both triangles on an edge see the same length, so
they agree on the split: the result is conforming by construction. Vertices
kept apart by a different normal or uv split their edges separately, at the
same float64 midpoint, so a seam never cracks.

Termination: every new edge is a half edge, a midline (half an edge) or a
median drawn towards a split edge in a triangle with an unsplit one; a median
is shorter than the root mean square of its two neighbouring edges, one of
which is at most max_edge. So each round at least halves longest² - max_edge²
and the rounds end after about log2(longest / max_edge) of them.
"""

from __future__ import annotations

import math

import numpy as np

from .light import positive_finite
from .mesh import Mesh, safe_norm

#: Refuse a subdivision whose result would hold more triangles than this
#: (about 2 GiB of arrays once positions, normals and uvs are counted).
SUBDIVIDE_MAX_TRIANGLES = 20_000_000

#: Two endpoint normals whose sum is shorter than this point opposite ways:
#: the midpoint takes the normal of the endpoint with the lower index.
_OPPOSITE = 1e-12


def subdivide(mesh: Mesh, max_edge: float, max_triangles: int = SUBDIVIDE_MAX_TRIANGLES) -> Mesh:
    """A mesh covering the same surface with no edge longer than `max_edge`.

    New vertices interpolate normals (renormalised) and uvs at edge midpoints;
    the texture path is kept. Returns `mesh` itself when no edge is too long.
    Raises ValueError naming max_edge when it is not finite and > 0, or when
    the result would exceed `max_triangles` (checked before allocating).
    """
    limit = positive_finite(max_edge, "max_edge")
    _check_area_bound(mesh, limit, max_triangles)
    positions, normals, uvs = mesh.positions, mesh.normals, mesh.uvs
    finished: list[np.ndarray] = []
    finished_origin: list[np.ndarray] = []
    finished_count = 0
    active = mesh.triangles
    origin = np.arange(mesh.triangle_count)
    while len(active):
        ends = active[:, [1, 2, 0]]  # edge k runs from corner k to corner k+1
        long = _half_lengths(positions, active, ends) > limit / 2
        splits = long.sum(axis=1)
        done = splits == 0
        finished.append(active[done])
        finished_origin.append(origin[done])
        finished_count += int(done.sum())
        if done.all():
            break
        total = finished_count + int(splits.sum()) + int((~done).sum())
        if total > max_triangles:
            raise ValueError(
                f"max_edge: {max_edge:.6g} needs over {total:,} triangles, more than the limit of {max_triangles:,}"
            )
        first = np.minimum(active, ends)[long]
        second = np.maximum(active, ends)[long]
        keys, which = np.unique(first * len(positions) + second, return_inverse=True)
        lo, hi = keys // len(positions), keys % len(positions)
        midpoint = np.full(active.shape, -1, dtype=np.int64)
        midpoint[long] = len(positions) + which.ravel()
        positions = np.concatenate([positions, positions[lo] / 2 + positions[hi] / 2])
        normals = np.concatenate([normals, _mid_normals(normals[lo], normals[hi])])
        if uvs is not None:
            uvs = np.concatenate([uvs, uvs[lo] / 2 + uvs[hi] / 2])
        keep = ~done
        active, origin = _split(positions, active[keep], midpoint[keep], origin[keep])
    if len(positions) == mesh.vertex_count:
        return mesh
    triangles = np.concatenate(finished)
    order = np.argsort(np.concatenate(finished_origin), kind="stable")  # keep each source triangle's pieces together
    return Mesh(positions, normals, triangles[order], uvs, mesh.texture)


def _check_area_bound(mesh: Mesh, limit: float, max_triangles: int) -> None:
    """Refuse early when area alone proves the result too large.

    A triangle whose edges are at most `limit` covers at most sqrt(3)/4 limit².
    Computed in frame units, where areas are finite at any scale.
    """
    frame = mesh.frame
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        pieces = np.ceil(frame.areas / (math.sqrt(3) / 4 * np.float64(limit / frame.scale) ** 2))
        needed = float(np.fmax(pieces, 1).sum())  # inf / inf at absurd scales: leave it to the count
    if not needed <= max_triangles:
        raise ValueError(
            f"max_edge: {limit:.6g} needs at least {needed:,.0f} triangles, more than the limit of {max_triangles:,}"
        )


def _half_lengths(positions: np.ndarray, starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """(k, 3) half lengths of the edges starts[:, e] -> ends[:, e], without overflow.

    An edge gives the same value in both directions, so every triangle on it agrees.
    """
    out = np.empty(starts.shape)
    for e in range(3):
        out[:, e] = safe_norm(positions[ends[:, e]] / 2 - positions[starts[:, e]] / 2)
    return out


def _mid_normals(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """normalize(a + b), or `a` where a and b point opposite ways."""
    total = a + b
    length = safe_norm(total)
    opposite = ~(length > _OPPOSITE)
    length[opposite] = 1.0
    return np.where(opposite[:, None], a, total / length[:, None])


def _split(
    positions: np.ndarray, triangles: np.ndarray, midpoint: np.ndarray, origin: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Re-triangulate triangles with 1 to 3 split edges (midpoint index per edge, -1 if unsplit).

    Each triangle is first rotated (keeping its winding) so that its split
    edges come first: a single split on edge 0, two splits on edges 0 and 1.
    """
    split = midpoint >= 0
    count = split.sum(axis=1)
    unsplit_edge = np.argmin(split, axis=1)
    shift = np.select([count == 1, count == 2], [np.argmax(split, axis=1), (unsplit_edge + 1) % 3], 0)
    turn = (np.arange(3) + shift[:, None]) % 3
    v = np.take_along_axis(triangles, turn, axis=1)
    m = np.take_along_axis(midpoint, turn, axis=1)
    pieces = []
    origins = []

    one = count == 1
    v0, v1, v2, m0 = v[one, 0], v[one, 1], v[one, 2], m[one, 0]
    pieces += [np.stack([v0, m0, v2], 1), np.stack([m0, v1, v2], 1)]
    origins += [origin[one]] * 2

    two = count == 2
    v0, v1, v2, m0, m1 = v[two, 0], v[two, 1], v[two, 2], m[two, 0], m[two, 1]
    # quad v0 m0 m1 v2: cut along its shorter diagonal
    from_v0 = safe_norm(positions[m1] / 2 - positions[v0] / 2) <= safe_norm(positions[v2] / 2 - positions[m0] / 2)
    pieces += [
        np.stack([m0, v1, m1], 1),
        np.where(from_v0[:, None], np.stack([v0, m0, m1], 1), np.stack([v0, m0, v2], 1)),
        np.where(from_v0[:, None], np.stack([v0, m1, v2], 1), np.stack([m0, m1, v2], 1)),
    ]
    origins += [origin[two]] * 3

    three = count == 3
    v0, v1, v2 = (v[three, k] for k in range(3))
    m0, m1, m2 = (m[three, k] for k in range(3))
    pieces += [
        np.stack([v0, m0, m2], 1),
        np.stack([m0, v1, m1], 1),
        np.stack([m2, m1, v2], 1),
        np.stack([m0, m1, m2], 1),
    ]
    origins += [origin[three]] * 4
    return np.concatenate(pieces), np.concatenate(origins)
