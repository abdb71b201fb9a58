"""The adaptive tessellation's per-triangle error: the metric's own samples, plus what they can miss.

For each triangle the estimate is the larger of
- the metric's value: the largest e over the same samples² centroids the error module samples
  (`gouraud_error`'s kernel, on a mesh of the triangles' corners), so a triangle under the
  estimate is under the metric, up to the float32 rounding of a different frame (`SLACK`);
- a pool bound: a light whose sphere reaches the triangle but whose pool there (the disk where the
  sphere cuts the triangle's plane) is narrower than `POOL_SPAN` sample spacings can fall between
  the samples (a small torch over a big face: all three corners and most samples see only ambient).
  Its peak on the triangle, color x (1 - d/r) at the triangle's closest point d, is the error it
  may cause, so the triangle is split until the samples resolve the pool.
Vertex contrast alone never decides: it is blind to a pool wholly inside a triangle.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence

import numpy as np

from ..light import PointLight
from ..mesh import Mesh
from ..shading.shade import shade
from .error import SAMPLES, centroid_barycentrics, triangle_samples

#: A pool narrower (in radius) than this many sample spacings may hide between the samples:
#: two spacings put at least a few centroids inside a pool's disk whatever its position.
POOL_SPAN = 2.0
#: Triangle-light pairs per pass of the pool bound: its arrays (24 bytes a pair each) stay near 6 MB.
_PAIRS = 1 << 18
#: Absolute margin on the metric's value: the estimate is taken in a frame of its own triangles'
#: corners, whose float32 offsets round differently from the result mesh's (about 1e-6 on a color).
SLACK = 2.0**-12


def corner_mesh(positions: np.ndarray, normals: np.ndarray, triangles: np.ndarray) -> Mesh:
    """A mesh of these rows as they are (`Mesh.trusted`: not validated or normalised again):
    the estimate's and the tessellation's arrays are already checked unit normals on authored triangles."""
    return Mesh.trusted(positions, normals, triangles)


def triangle_errors(
    positions: np.ndarray,
    normals: np.ndarray,
    triangles: np.ndarray,
    lights: Sequence[PointLight],
    ambient: Sequence[float],
    samples: int = SAMPLES,
    floor: float = 0.0,
) -> np.ndarray:
    """(k,) float64: each triangle's estimate (see the module), corners ids into positions / normals.

    Pool bounds under `floor` are left out (a caller whose decisions all lie above it loses nothing):
    a light much wider than a triangle's samples needs none, so its pairs are never computed."""
    out = np.zeros(len(triangles))
    lights = [light for light in lights if light.enabled]
    if not lights or not len(triangles):
        return out
    ids, local = np.unique(triangles, return_inverse=True)
    part = corner_mesh(positions[ids], normals[ids], local.reshape(-1, 3))
    lights = _reaching(lights, *part.bounds)
    if not lights:
        return out
    displayed = np.clip(shade(part, lights, ambient), 0, 1)
    positive = np.flatnonzero(part.frame.areas > 0)
    out[positive] = triangle_samples(part, displayed, lights, ambient, _barycentrics(samples))[1]
    np.maximum(out, _pool_bounds(part, lights, samples, floor), out=out)
    return out


def _reaching(lights: list[PointLight], lo: np.ndarray, hi: np.ndarray) -> list[PointLight]:
    """The lights whose spheres may reach the box [lo, hi] (one vectorised test, a hair generous: `shade`
    and the metric's kernel cull exactly), so that a batch near one torch of many pays for a few lights."""
    if len(lights) <= 4:
        return lights
    q = np.array([light.position for light in lights]) / 2  # halves: no overflow at any scale
    radius = np.array([light.radius for light in lights]) / 2 * (1 + 1e-9)
    gap = q - np.clip(q, lo / 2, hi / 2)
    with np.errstate(over="ignore"):
        keep = np.einsum("ij,ij->i", gap, gap) <= radius * radius
    return [light for light, kept in zip(lights, keep.tolist(), strict=True) if kept]


_barycentrics = functools.cache(centroid_barycentrics)  # one lattice per sample count, kept


def _pool_bounds(part: Mesh, lights: Sequence[PointLight], samples: int, floor: float = 0.0) -> np.ndarray:
    """(k,) the largest peak, over the lights, of a pool too narrow for the samples on each triangle (0: none);
    each light against the triangles whose boxes its sphere reaches and where its bound may reach `floor`.

    A pool of radius under POOL_SPAN spacings s of a light of radius r lies on a plane at least
    sqrt(r² - (POOL_SPAN s)²) from it, so its peak is at most color x (POOL_SPAN s / r)²: where that is
    under `floor` the pair is not computed."""
    frame = part.frame
    corners = frame.local64[part.triangles]  # (k, 3, 3) frame units: no overflow at any scale
    lo, hi = corners.min(axis=1), corners.max(axis=1)
    edges = corners - corners[:, [1, 2, 0]]
    spacing = np.sqrt(np.max(np.einsum("ijk,ijk->ij", edges, edges), axis=1)) / samples
    bound = np.zeros(len(corners))
    q = frame.to_local(np.array([light.position for light in lights], dtype=np.float64))  # (L, 3)
    with np.errstate(over="ignore"):
        r = np.array([light.radius for light in lights]) / frame.scale
    usable = np.isfinite(q).all(axis=1) & np.isfinite(r)  # else out of the frame's range: lit evenly
    q, r = q[usable], r[usable]
    color = np.array([max(light.color) for light in lights])[usable]
    if not len(q):
        return bound
    step = max(1, _PAIRS // len(corners))  # lights per pass: the pairs' arrays stay small
    for first in range(0, len(q), step):
        chunk = slice(first, first + step)
        _pool_pass(corners, lo, hi, spacing, q[chunk], r[chunk], color[chunk], floor, bound)
    return bound


def _pool_pass(
    corners: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    spacing: np.ndarray,
    q: np.ndarray,
    r: np.ndarray,
    color: np.ndarray,
    floor: float,
    bound: np.ndarray,
) -> None:
    """`_pool_bounds` for some lights (frame positions q (L, 3), radii r, peak colors), every pair at once."""
    gap = np.maximum(lo[:, None] - q[None], 0.0) + np.maximum(q[None] - hi[:, None], 0.0)  # (k, L, 3)
    with np.errstate(over="ignore"):
        may = (np.einsum("ijk,ijk->ij", gap, gap) < r * r) & (color * (POOL_SPAN * spacing[:, None] / r) ** 2 >= floor)
    t, m = np.nonzero(may)
    if not len(t):
        return
    q, r = q[m], r[m]
    a, b, c = corners[t, 0], corners[t, 1], corners[t, 2]
    normal = _cross(b - a, c - a)
    twice_area = np.sqrt(np.einsum("ij,ij->i", normal, normal))
    flat = twice_area > 0
    unit = np.divide(normal, twice_area[:, None], out=np.zeros_like(normal), where=flat[:, None])
    d = _distances(q, a, b, c, unit, flat)
    h = np.abs(np.einsum("ij,ij->i", q - a, unit))
    pool = np.sqrt(np.maximum(r * r - h * h, 0.0))
    narrow = flat & (d < r) & (pool < POOL_SPAN * spacing[t])
    peak = np.minimum(color[m] * (1.0 - d / r), 1.0)
    np.maximum.at(bound, t, np.where(narrow, peak, 0.0))


def _distances(
    q: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, unit: np.ndarray, flat: np.ndarray
) -> np.ndarray:
    """(k,) distance from point q (3,), or each point q (k, 3), to each triangle (a, b, c rows): to the
    plane where q projects inside, else to the nearest edge."""
    to_edges = np.minimum(np.minimum(_segment(q, a, b), _segment(q, b, c)), _segment(q, c, a))
    h = np.einsum("ij,ij->i", q - a, unit)
    p = q - h[:, None] * unit  # q projected onto each plane
    inside = flat.copy()
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", _cross(v - u, p - u), unit) >= 0
    return np.where(inside, np.abs(h), to_edges)


def _segment(q: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(k,) distance from q (3,) or each q (k, 3) to each segment u-v."""
    e = v - u
    length2 = np.einsum("ij,ij->i", e, e)
    t = np.divide(np.einsum("ij,ij->i", q - u, e), length2, out=np.zeros(len(e)), where=length2 > 0)
    gap = q - (u + np.clip(t, 0.0, 1.0)[:, None] * e)
    return np.sqrt(np.einsum("ij,ij->i", gap, gap))


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Row-wise cross products of (k, 3) arrays (np.cross costs several times more on small batches)."""
    out = np.empty_like(u)
    out[:, 0] = u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1]
    out[:, 1] = u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2]
    out[:, 2] = u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]
    return out
