"""Vertex lighting against exact per-point lighting: the error metric of docs/design.md.

Each triangle is cut into samples² equal sub-triangles; at each centroid b the
drawn color g(b) = Σ b_i c_i (c_i the displayed, clamped vertex colors) is
compared with the exact color f(b) = clamp(shade(Σ b_i p_i, normalize(Σ b_i n_i))),
e = max over r, g, b of |g - f|, weighted by sub-triangle area.

The exact colors come from the same compiled kernel as the vertex colors
(`kernels.block_factors` on float32 offsets in the mesh's `ShadingFrame`),
one triangle's sample points at a time, on both cores for large meshes.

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

from ..geometry.tiles import triangle_groups
from ..light import PointLight, color_vector
from ..mesh import Mesh
from ..shading.compiled import kernels
from ..shading.shade import ShadeStats, light_table, reaching_lights, shade

#: Largest accepted `samples` (samples² points per triangle).
MAX_SAMPLES = 1024
#: Default `samples`: 256 points per triangle, the report's and the viewer's live readout's.
SAMPLES = 16
#: Sample points from which both cores pay for waking the second thread (bench/bench_error.py).
PARALLEL_POINTS = 1 << 14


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
    mesh: Mesh, lights: Iterable[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0), samples: int = SAMPLES
) -> ErrorResult:
    """How far the drawn (vertex-interpolated) colors are from exact lighting (the metric of docs/design.md).

    Raises ValueError naming the field for a bad `samples`, `ambient` or light.
    """
    steps = _sample_steps(samples)
    lights = _light_list(lights)
    ambient = color_vector(ambient, "ambient")
    displayed = np.clip(shade(mesh, lights, ambient), 0, 1)
    areas = mesh.frame.areas  # frame units: finite at any scale, same ratios as world areas
    total_area = float(areas.sum())
    positive = np.flatnonzero(areas > 0)
    mean_square, largest = triangle_samples(mesh, displayed, lights, ambient, centroid_barycentrics(steps))
    lit = mean_square >= 0
    per_triangle = np.zeros(mesh.triangle_count)
    per_triangle[positive[lit]] = np.sqrt(mean_square[lit])
    # a pairwise sum, not `@`: above 10k elements OpenBLAS wakes its threads for a dot product, and they
    # spin for ~0.1 s after it, stealing a core from the next call's kernel (0.18 against 0.125 s at 100k)
    weighted = float(np.sum(mean_square[lit] * areas[positive[lit]]))
    sampled = int(np.count_nonzero(lit))
    per_triangle.setflags(write=False)
    return ErrorResult(
        rms=float(np.sqrt(weighted / total_area)) if total_area > 0 else 0.0,
        max=float(largest.max()) if len(largest) else 0.0,
        per_triangle=per_triangle,
        samples=steps,
        sampled=sampled,
        out_of_reach=len(positive) - sampled,
        zero_area=mesh.triangle_count - len(positive),
    )


def triangle_samples(
    mesh: Mesh, displayed: np.ndarray, lights: list[PointLight], ambient: Sequence[float], bary: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The mean square and largest e over the sample points `bary` of each triangle of positive frame
    area, in the order of `np.flatnonzero(mesh.frame.areas > 0)` (-1 and 0 where no light reaches);
    `displayed` the vertices' clamped colors. Each group of triangles is evaluated in the frame of its
    own corners (see `tiles`)."""
    count = int(np.count_nonzero(mesh.frame.areas > 0))
    mean_square, largest = np.empty(count), np.empty(count, dtype=np.float32)
    for group in triangle_groups(mesh):
        colors = displayed if group.corners is None else displayed[group.corners]  # None: the mesh's own
        squares, worst = np.empty(len(group.rows)), np.empty(len(group.rows), dtype=np.float32)
        _sampled_errors(group.mesh, group.triangles, colors, lights, ambient, bary, squares, worst)
        mean_square[group.rows], largest[group.rows] = squares, worst
    return mean_square, largest


def _sampled_errors(
    mesh: Mesh,
    triangles: np.ndarray,
    displayed: np.ndarray,
    lights: list[PointLight],
    ambient: Sequence[float],
    bary: np.ndarray,
    mean_square: np.ndarray,
    largest: np.ndarray,
) -> None:
    """mean_square and largest e of each triangle (corner ids into `mesh`, whose frame evaluates them;
    `displayed` its vertices' colors) over the sample points `bary`; -1 and 0 where no light reaches."""
    frame = mesh.frame
    reaching = reaching_lights(frame, lights, *mesh.bounds, ShadeStats())
    bary32 = np.ascontiguousarray(bary[:, :2].T, dtype=np.float32)
    table, ambient_row = light_table(frame, reaching), np.array(ambient)

    def rows(start: int, stop: int) -> None:
        kernels.triangle_errors_serial(
            triangles[start:stop], frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz, frame.local64,
            displayed, bary, bary32, table, ambient_row, mean_square[start:stop], largest[start:stop],
        )  # fmt: skip

    kernels.rows(rows, len(triangles), len(triangles) * len(bary), PARALLEL_POINTS, align=1)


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
