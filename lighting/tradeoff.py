"""Error against run time: a series of tessellations, each with its error and shading cost.

The trade-off the product reports: vertex lighting misses lights that touch a
large polygon but none of its vertices; finer tessellation fixes that at a cost
in geometry. A level is the mesh as authored or `subdivide(mesh, max_edge)`.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from .error import ErrorResult, gouraud_error
from .light import PointLight
from .mesh import Mesh, safe_norm
from .shade import shade_into
from .subdivide import subdivide


@dataclass(frozen=True)
class Level:
    """One tessellation: its size, its error against exact lighting, its shading cost."""

    max_edge: float | None  # None: the mesh as authored
    triangles: int
    vertices: int
    rms: float
    max: float
    shade_ms: float  # median time of one full shading update

    @property
    def label(self) -> str:
        return level_label(self.max_edge)

    def as_dict(self) -> dict:
        return asdict(self) | {"label": self.label}


def level_label(max_edge: float | None) -> str:
    """How reports and the panel name a level."""
    return "as authored" if max_edge is None else f"max edge {max_edge:.4g}"


def longest_edge(mesh: Mesh) -> float:
    """Length of the mesh's longest triangle edge (world units; 0 for no triangles)."""
    if mesh.triangle_count == 0:
        return 0.0
    p = mesh.frame.local64
    t = mesh.triangles
    edges = np.concatenate([p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 1]], p[t[:, 0]] - p[t[:, 2]]])
    return float(safe_norm(edges).max()) * mesh.frame.scale


def default_max_edges(mesh: Mesh, levels: int = 6) -> list[float]:
    """`levels` limits halving from half the longest edge: the usual series for a report."""
    top = longest_edge(mesh) / 2
    return [top / 2**k for k in range(levels)] if top > 0 else []


def shade_milliseconds(mesh: Mesh, lights: Sequence[PointLight], ambient: Sequence[float], repeat: int) -> float:
    """Median wall time of one full shading update of `mesh`, in reused buffers."""
    rgb = np.empty((mesh.vertex_count, 3), dtype=np.float32)
    shade_into(mesh, lights, ambient, rgb)  # warm-up
    times = []
    for _ in range(max(1, repeat)):
        start = time.perf_counter()
        shade_into(mesh, lights, ambient, rgb)
        times.append(time.perf_counter() - start)
    return statistics.median(times) * 1e3


def measure_level(
    mesh: Mesh,
    max_edge: float | None,
    lights: Sequence[PointLight],
    ambient: Sequence[float],
    samples: int = 16,
    repeat: int = 15,
    evaluate: Callable[..., ErrorResult] = gouraud_error,
) -> tuple[Level, ErrorResult]:
    """One level (`mesh` is the level itself, already tessellated to `max_edge`) and its full error."""
    error = evaluate(mesh, lights, ambient, samples)
    cost = shade_milliseconds(mesh, lights, ambient, repeat)
    return Level(max_edge, mesh.triangle_count, mesh.vertex_count, error.rms, error.max, cost), error


def measure(
    mesh: Mesh,
    lights: Sequence[PointLight],
    ambient: Sequence[float],
    max_edges: Sequence[float],
    samples: int = 16,
    repeat: int = 15,
    progress: Callable[[int, int, str], None] | None = None,
) -> list[Level]:
    """The mesh as authored, then one level per limit in `max_edges` (each must be finite and > 0)."""
    steps = [None, *max_edges]
    levels = []
    for i, max_edge in enumerate(steps):
        if progress:
            progress(i, len(steps), level_label(max_edge))
        fine = mesh if max_edge is None else subdivide(mesh, max_edge)
        levels.append(measure_level(fine, max_edge, lights, ambient, samples, repeat)[0])
    if progress:
        progress(len(steps), len(steps), "done")
    return levels


def coarsest_under(levels: Sequence[Level], target: float) -> Level | None:
    """The level with the fewest triangles whose rms error is below `target` (None if none is)."""
    if not (math.isfinite(target) and target > 0):
        raise ValueError(f"target: must be finite and > 0, got {target}")
    good = [level for level in levels if level.rms < target]
    return min(good, key=lambda level: level.triangles) if good else None
