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
and the rounds end after about log2(longest / max_edge) of them, as long as
rounding cannot undo a split: max_edge must exceed _MIN_STEPS float64 steps of
the coordinates it splits, or subdivide refuses it.

Before building, the rounds are replayed on edge lengths alone (a triangle's
pieces depend only on its own lengths), which counts the result exactly up to
rounding: a result over `max_triangles` is refused in milliseconds.
"""

from __future__ import annotations

import math

import numpy as np

from ..light import positive_finite
from ..mesh import Mesh, safe_norm

#: Refuse a subdivision whose result would hold more triangles than this
#: (about 2 GiB of arrays once positions, normals and uvs are counted).
SUBDIVIDE_MAX_TRIANGLES = 20_000_000

#: A computed midpoint is off the exact one by at most one "step" (the norm of `_rounding_steps`).
#: With max_edge over this many steps, rounding cannot undo a split: halves stay shorter than the
#: edge and a median drawn in a triangle with an unsplit edge (under 0.87 max_edge) under the limit.
_MIN_STEPS = 8

#: Two endpoint normals whose sum is shorter than this point opposite ways:
#: the midpoint takes the normal of the endpoint with the lower index.
_OPPOSITE = 1e-12


def subdivide(mesh: Mesh, max_edge: float, max_triangles: int = SUBDIVIDE_MAX_TRIANGLES) -> Mesh:
    """A mesh covering the same surface with no edge longer than `max_edge`.

    New vertices interpolate normals (renormalised) and uvs at edge midpoints;
    the texture path is kept. Returns `mesh` itself when no edge is too long.
    Raises ValueError naming max_edge when it is not finite and > 0, or when
    the result would exceed `max_triangles` or the float64 resolution of the
    coordinates (both checked before building anything).
    """
    limit = positive_finite(max_edge, "max_edge")
    _check_before_building(mesh, limit, max_triangles)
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


def _check_before_building(mesh: Mesh, limit: float, max_triangles: int) -> None:
    """Refuse, before building anything, a `limit` the coordinates cannot resolve or a result too large."""
    half = _half_lengths(mesh.positions, mesh.triangles, mesh.triangles[:, [1, 2, 0]])
    needs_split = (half > limit / 2).any(axis=1)
    corners = mesh.positions[mesh.triangles[needs_split]]  # (k, 3 corners, 3)
    step = safe_norm(_rounding_steps(corners))
    if len(step) and not limit > _MIN_STEPS * step.max():
        where = float(np.abs(corners[np.argmax(step)]).max())
        raise ValueError(
            f"max_edge: {limit:.6g} is below the float64 resolution of the coordinates it must split "
            f"(it needs over {_MIN_STEPS} steps of {step.max():.3g}, the step near {where:.3g})"
        )
    needed = _count_triangles(half[needs_split], limit / 2, max_triangles) + int((~needs_split).sum())
    if not needed <= max_triangles:
        raise ValueError(
            f"max_edge: {limit:.6g} needs at least {needed:,.0f} triangles, more than the limit of {max_triangles:,}"
        )


def _rounding_steps(corners: np.ndarray) -> np.ndarray:
    """(k, 3) per axis, the most by which a midpoint of points in the box of each (k, n, 3) corner
    set can be off the exact one: a float64 step there, or 0 along an axis where the corners
    agree (halving and adding equal coordinates is exact, except below twice the smallest normal)."""
    largest = np.abs(corners).max(axis=1)
    inexact = (corners.min(axis=1) != corners.max(axis=1)) | (largest < 2 * np.finfo(np.float64).smallest_normal)
    return np.where(inexact, np.spacing(largest), 0.0)


def _count_triangles(half: np.ndarray, limit: float, stop_above: int) -> float:
    """How many triangles the rounds cut triangles with these (F, 3) half edge lengths into, edges
    over `limit` (a half length) splitting; from the lengths alone, by the rules of `_split`.

    A triangle's pieces depend on its own edge lengths only (a shared edge splits for both sides
    alike), so each is a row of sorted lengths with a weight (how many such triangles), equal rows
    merged. A triangle with three long edges becomes four copies at half size: j such rounds at
    once multiply the weight by 4**j. Stops once the count must exceed `stop_above`, returning
    a count above it.
    """
    rows, weight = _merge(np.sort(half, axis=1), np.ones(len(half)))
    total = 0.0
    while len(rows):
        three = rows[:, 0] > limit
        j = _long_rounds(rows[three, 0], limit)
        rows[three] = np.ldexp(rows[three], -j[:, None])
        with np.errstate(over="ignore"):
            weight[three] *= np.exp2(2.0 * j)
        splits = (rows > limit).sum(axis=1)
        done = splits == 0
        total += float(weight[done].sum())
        at_least = total + float(np.sum(weight[~done] * (splits[~done] + 1)))  # not `@`: see gouraud_error
        if not at_least <= stop_above:
            return at_least
        c, b, a = rows[splits == 1].T  # a long: bisected by the median d to it
        d = _median(b, c, a)
        w1 = weight[splits == 1]
        c2, b2, a2 = rows[splits == 2].T  # a and b long: a midline triangle and the quad's two
        w2 = weight[splits == 2]
        to_b, to_a = _median(a2, c2, b2), _median(b2, c2, a2)
        from_v0 = to_b <= to_a  # the shorter diagonal, as in _split
        diagonal = np.minimum(to_b, to_a)
        pieces = [
            (a / 2, d, c),
            (a / 2, b, d),
            (a2 / 2, b2 / 2, c2 / 2),
            (a2 / 2, np.where(from_v0, c2 / 2, c2), diagonal),
            (b2 / 2, np.where(from_v0, c2, c2 / 2), diagonal),
        ]
        rows = np.sort(np.concatenate([np.stack(p, 1) for p in pieces]), axis=1)
        rows, weight = _merge(rows, np.concatenate([w1, w1, w2, w2, w2]))
    return total


def _merge(rows: np.ndarray, weight: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Equal rows as one, their weights summed."""
    if not len(rows):
        return rows, weight
    order = np.lexsort(rows.T[::-1])
    rows, weight = rows[order], weight[order]
    first = np.flatnonzero(np.concatenate([[True], (rows[1:] != rows[:-1]).any(axis=1)]))
    return rows[first], np.add.reduceat(weight, first)


def _long_rounds(shortest: np.ndarray, limit: float) -> np.ndarray:
    """For shortest > limit: the number j of halvings that keep it over `limit` (the rounds in which
    all three edges of a triangle split), exactly: the largest j with shortest * 2**(1 - j) > limit."""
    j = np.frexp(shortest)[1] - math.frexp(limit)[1]  # within one of the answer
    j = np.where(np.ldexp(shortest, -j) > limit, j + 1, j)
    return np.where(np.ldexp(shortest, 1 - j) > limit, j, j - 1)


def _median(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """The median to side z of triangles with sides x, y, z, scaled exactly so no square overflows."""
    exponent = np.frexp(np.maximum(np.maximum(x, y), z))[1]
    x, y, z = (np.ldexp(v, -exponent) for v in (x, y, z))
    return np.ldexp(np.sqrt(np.maximum(2 * x * x + 2 * y * y - z * z, 0)) / 2, exponent)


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
