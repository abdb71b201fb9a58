"""Vertex lighting against exact per-point lighting: the error metric of DESIGN.md.

Each triangle is cut into samples² equal sub-triangles; at each centroid b the
drawn color g(b) = Σ b_i c_i (c_i the displayed, clamped vertex colors) is
compared with the exact color f(b) = clamp(shade(Σ b_i p_i, normalize(Σ b_i n_i))),
e = max over r, g, b of |g - f|, weighted by sub-triangle area.

The exact colors come from the same kernel as the vertex colors
(`shade.light_factor` on float32 offsets in the mesh's `ShadingFrame`),
evaluated for a bounded chunk of triangles at a time.

Choices, documented because the formula leaves them open:
- where the interpolated normal vanishes (corner normals cancelling, to
  float32 precision) a point faces no direction: its exact color is ambient;
- zero-area triangles weigh nothing and are not sampled (per-triangle 0);
- triangles that no light reaches are lit by ambient alone at every point,
  exactly as at their corners: their error is 0 and they are not sampled;
- `max` is the largest e over sampled points, 0 when nothing is sampled.
"""

from __future__ import annotations

import operator
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .light import PointLight, color_vector
from .mesh import Mesh, ShadingFrame
from .shade import LocalLight, Scratch, ShadeStats, reaching_lights, shade, shade_points

#: Sample points evaluated at once: bounds memory to about 16 float32 arrays of this length.
CHUNK_SAMPLES = 1 << 18
#: Largest accepted `samples` (samples² points per triangle).
MAX_SAMPLES = 1024


@dataclass(frozen=True, eq=False)
class ErrorResult:
    """The error of vertex lighting against exact lighting over a mesh."""

    rms: float  # sqrt(Σ w e² / Σ w) over the mesh
    max: float  # largest e over the sampled points
    per_triangle: np.ndarray  # (F,) float64 rms of e within each triangle (Σ area·per² / Σ area = rms²)
    samples: int  # steps per edge: samples² points per triangle
    sampled: int  # triangles evaluated
    out_of_reach: int  # triangles no light reaches: error 0, not sampled
    zero_area: int  # triangles of zero area: weight 0, not sampled


def centroid_barycentrics(samples: int) -> np.ndarray:
    """(samples², 3) barycentric coordinates of the centroids of samples² equal sub-triangles.

    The sub-triangles are those of the lattice b = (i, j, samples - i - j) / samples:
    samples(samples+1)/2 pointing like the triangle and samples(samples-1)/2 the other way.
    """
    i, j = np.meshgrid(np.arange(samples), np.arange(samples), indexing="ij")
    up, down = i + j <= samples - 1, i + j <= samples - 2
    b0 = np.concatenate([3 * i[up] + 1, 3 * i[down] + 2])
    b1 = np.concatenate([3 * j[up] + 1, 3 * j[down] + 2])
    return np.stack([b0, b1, 3 * samples - b0 - b1], axis=1) / (3 * samples)


def gouraud_error(
    mesh: Mesh, lights: Iterable[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0), samples: int = 16
) -> ErrorResult:
    """How far the drawn (vertex-interpolated) colors are from exact lighting, per DESIGN.md.

    Raises ValueError naming the field for a bad `samples`, `ambient` or light.
    """
    steps = _sample_steps(samples)
    lights = _light_list(lights)
    ambient = color_vector(ambient, "ambient")
    frame = mesh.frame
    displayed = np.clip(shade(mesh, lights, ambient), 0, 1)
    reaching = reaching_lights(frame, lights, *mesh.bounds, ShadeStats())

    areas = frame.areas  # frame units: finite at any scale, same ratios as world areas
    total_area = float(areas.sum())
    per_triangle = np.zeros(mesh.triangle_count)
    weighted = 0.0
    largest = 0.0
    sampled = 0
    positive = np.flatnonzero(areas > 0)
    per_chunk = max(1, CHUNK_SAMPLES // steps**2)
    sampler = _Sampler(mesh, displayed, ambient, centroid_barycentrics(steps), min(per_chunk, len(positive)))
    for start in range(0, len(positive), per_chunk):
        triangles = positive[start : start + per_chunk]
        reach = _reach(frame, mesh.triangles[triangles], reaching)
        lit = reach.any(axis=1)
        if not lit.any():
            continue
        triangles = triangles[lit]
        chunk_lights = [light for k, light in enumerate(reaching) if reach[lit, k].any()]
        error = sampler.errors(triangles, chunk_lights)  # (k, S²) float32
        mean_square = np.einsum("ts,ts->t", error, error, dtype=np.float64) / steps**2
        per_triangle[triangles] = np.sqrt(mean_square)
        weighted += float(mean_square @ areas[triangles])
        largest = max(largest, float(error.max()))
        sampled += len(triangles)
    per_triangle.setflags(write=False)
    return ErrorResult(
        rms=float(np.sqrt(weighted / total_area)) if total_area > 0 else 0.0,
        max=largest,
        per_triangle=per_triangle,
        samples=steps,
        sampled=sampled,
        out_of_reach=len(positive) - sampled,
        zero_area=mesh.triangle_count - len(positive),
    )


def _sample_steps(samples: int) -> int:
    try:
        if isinstance(samples, bool):
            raise TypeError
        steps = operator.index(samples)
    except TypeError:
        raise ValueError(f"samples: expected an integer, got {samples!r}") from None
    if not 1 <= steps <= MAX_SAMPLES:
        raise ValueError(f"samples: must lie in [1, {MAX_SAMPLES}], got {steps}")
    return steps


def _light_list(lights: Iterable[PointLight]) -> list[PointLight]:
    try:
        lights = list(lights)
    except TypeError:
        raise ValueError(f"lights: expected an iterable of PointLight, got {lights!r}") from None
    for k, light in enumerate(lights):
        if not isinstance(light, PointLight):
            raise ValueError(f"lights: item {k} is a {type(light).__name__}, not a PointLight")
    return lights


def _reach(frame: ShadingFrame, corners: np.ndarray, lights: list[tuple[PointLight, LocalLight]]) -> np.ndarray:
    """(k, lights) bool: whether each light's sphere reaches each triangle's box (frame units)."""
    points = frame.local64[corners]  # (k, 3, 3)
    lo, hi = points.min(axis=1), points.max(axis=1)
    reach = np.empty((len(corners), len(lights)), dtype=bool)
    for k, (light, local) in enumerate(lights):
        if local.far_direction is not None:  # the mesh is a point from there: all or nothing
            reach[:, k] = local.far_attenuation > 0
            continue
        gap = local.position - np.clip(local.position, lo, hi)
        with np.errstate(over="ignore"):
            reach[:, k] = np.einsum("ij,ij->i", gap, gap) < (light.radius / frame.scale) ** 2
    return reach


class _Sampler:
    """Exact and interpolated colors at the sample points of a chunk of triangles, in reused buffers."""

    def __init__(
        self, mesh: Mesh, displayed: np.ndarray, ambient: Sequence[float], bary: np.ndarray, triangles: int
    ) -> None:
        frame = mesh.frame
        self.mesh = mesh
        self.ambient = ambient
        # rows (1, b0, b1) against corner values (v2, v0 - v2, v1 - v2): exact where the corners agree
        self.weights = np.vstack([np.ones(len(bary)), bary[:, 0], bary[:, 1]]).astype(np.float32)
        self.point_sources = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz)
        self.color_sources = tuple(np.ascontiguousarray(displayed[:, k]) for k in range(3))
        size = triangles * self.weights.shape[1]
        self.points = np.empty((6, size), dtype=np.float32)  # x y z nx ny nz
        self.rgb = np.empty((3, size), dtype=np.float32)
        self.factor = np.empty(size, dtype=np.float32)
        self.scratch = Scratch(size)

    def _interpolate(self, per_vertex: np.ndarray, corners: np.ndarray, out: np.ndarray) -> None:
        """out[t * S² + s] = Σ_i b_i[s] per_vertex[corners[t, i]], sample s of triangle t."""
        values = per_vertex[corners]
        values[:, :2] -= values[:, 2:]
        np.matmul(values[:, [2, 0, 1]], self.weights, out=out.reshape(len(corners), -1))

    def errors(self, triangles: np.ndarray, lights: list[tuple[PointLight, LocalLight]]) -> np.ndarray:
        """(k, S²) e = max over rgb |g - f| at each sample of each triangle."""
        corners = self.mesh.triangles[triangles]
        size = len(corners) * self.weights.shape[1]
        x, y, z, nx, ny, nz = self.points[:, :size]
        for source, out in zip(self.point_sources, (x, y, z, nx, ny, nz), strict=True):
            self._interpolate(source, corners, out)
        facing_nowhere = self._normalize(nx, ny, nz)
        rgb, factor = self.rgb[:, :size], self.factor[:size]
        shade_points((x, y, z, nx, ny, nz), lights, self.ambient, rgb, factor, self.scratch, unlit=facing_nowhere)
        np.clip(rgb, 0, 1, out=rgb)
        error, drawn = self.scratch.get(size)[:2]
        for k in range(3):
            self._interpolate(self.color_sources[k], corners, drawn)
            np.subtract(drawn, rgb[k], out=drawn)
            np.abs(drawn, out=drawn)
            if k == 0:
                error[:] = drawn
            else:
                np.maximum(error, drawn, out=error)
        return error.reshape(len(corners), -1)

    def _normalize(self, nx: np.ndarray, ny: np.ndarray, nz: np.ndarray) -> np.ndarray:
        """Scale interpolated normals to unit length in place; indices of those of zero length."""
        length, square = self.scratch.get(len(nx))[:2]
        np.multiply(nx, nx, out=length)
        np.multiply(ny, ny, out=square)
        np.add(length, square, out=length)
        np.multiply(nz, nz, out=square)
        np.add(length, square, out=length)
        np.sqrt(length, out=length)
        zero = np.flatnonzero(length == 0)
        length[zero] = 1
        for n in (nx, ny, nz):
            np.divide(n, length, out=n)
        return zero
