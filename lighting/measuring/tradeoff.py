"""Error against run time: a series of tessellations, each with its error and shading cost.

The trade-off the product reports: vertex lighting misses lights that touch a
large polygon but none of its vertices; finer tessellation fixes that at a cost
in geometry. A level is the mesh as authored or `subdivide(mesh, max_edge)`.

A series is bounded: no level beyond `triangle_budget` triangles is built, and
refining stops one level after the first under the target error (that level
shows the trend). What was measured is always returned, with why it stopped.
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from ..geometry.subdivide import subdivide
from ..light import PointLight, positive_finite
from ..mesh import Mesh, safe_norm
from ..shading.shade import shade_into
from .error import SAMPLES, ErrorResult, gouraud_error

#: A level holds at most this many times the authored triangles...
BUDGET_FACTOR = 20
#: ...and at most this many: a 2M-triangle level takes ~10 s of error sampling (samples=16)
#: and ~0.5 GB here; a scanned model of 100k triangles cannot grow to 9.9M (3 GB, minutes).
BUDGET_MAX_TRIANGLES = 2_000_000
#: A small mesh may still grow to this many (a level of 200k triangles measures in ~1 s).
BUDGET_MIN_TRIANGLES = 200_000


def triangle_budget(authored_triangles: int) -> int:
    """The most triangles a tessellation level of a mesh may hold: 20x the authored mesh,
    at least 200k and at most 2M (the report and the viewer's levels share it)."""
    return min(max(BUDGET_FACTOR * authored_triangles, BUDGET_MIN_TRIANGLES), BUDGET_MAX_TRIANGLES)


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
    samples: int = SAMPLES,
    repeat: int = 15,
    evaluate: Callable[..., ErrorResult] = gouraud_error,
) -> tuple[Level, ErrorResult]:
    """One level (`mesh` is the level itself, already tessellated to `max_edge`) and its full error."""
    error = evaluate(mesh, lights, ambient, samples)
    cost = shade_milliseconds(mesh, lights, ambient, repeat)
    return Level(max_edge, mesh.triangle_count, mesh.vertex_count, error.rms, error.max, cost), error


@dataclass(frozen=True)
class Series:
    """The levels measured, in the order asked, and why the series ended before its last
    limit or left a level out (empty when every level was measured); `over_budget` names the
    levels not built because they would hold more than `budget` triangles."""

    levels: list[Level]
    notes: tuple[str, ...] = ()
    budget: int = 0
    over_budget: tuple[str, ...] = ()


def measure(
    mesh: Mesh,
    lights: Sequence[PointLight],
    ambient: Sequence[float],
    max_edges: Sequence[float],
    samples: int = SAMPLES,
    repeat: int = 15,
    progress: Callable[[int, int, str], None] | None = None,
    target: float | None = None,
    budget: int | None = None,
) -> Series:
    """The mesh as authored, then one level per limit in `max_edges` (each finite and > 0),
    bounded: a level over `budget` triangles (default `triangle_budget` of the mesh) is not
    built, nor is one that runs out of memory; after the first level whose rms is under
    `target`, one more is measured and the rest skipped. Returns what was measured."""
    budget = triangle_budget(mesh.triangle_count) if budget is None else budget
    steps = [None, *(positive_finite(max_edge, "max_edges") for max_edge in max_edges)]
    levels: list[Level] = []
    notes: list[str] = []
    over: list[str] = []  # levels left out for the budget
    under: tuple[int, Level] | None = None  # the step and level first under the target
    for i, max_edge in enumerate(steps):
        if under is not None and i > under[0] + 1:
            notes.append(f"{len(steps) - i} finer level(s) not measured: {under[1].label} is under rms {target:g}")
            break
        if progress:
            progress(i, len(steps), level_label(max_edge))
        try:
            fine = mesh if max_edge is None else subdivide(mesh, max_edge, budget)
        except ValueError:  # over the budget: subdivide finds out before it allocates the level
            over.append(level_label(max_edge))
            continue
        try:
            levels.append(measure_level(fine, max_edge, lights, ambient, samples, repeat)[0])
        except MemoryError:
            notes.append(f"{level_label(max_edge)} and finer not measured: out of memory")
            break
        if under is None and target is not None and levels[-1].rms < target:
            under = (i, levels[-1])
    if over:
        notes.insert(0, f"not built, over the budget of {budget:,} triangles: {', '.join(over)}")
    if progress:
        progress(len(steps), len(steps), "done")
    return Series(levels, tuple(notes), budget, tuple(over))


def coarsest_under(levels: Sequence[Level], target: float) -> Level | None:
    """The level with the fewest triangles whose rms error is below `target` (None if none is)."""
    if not (math.isfinite(target) and target > 0):
        raise ValueError(f"target: must be finite and > 0, got {target}")
    good = [level for level in levels if level.rms < target]
    return min(good, key=lambda level: level.triangles) if good else None
