"""`vertexlight report`, measuring: vertex-lighting error and run time over a series of tessellations.

For the mesh as authored and then `subdivide` at each max edge: triangles,
vertices, rms and max error (`lighting.measuring.tradeoff.measure`), shading time per
update and, where a GL context opens, the frame time of each render path
(`app.gl.frame_timing`), and the frame time of the exact per-pixel view of the
authored mesh (the reference the error is measured against, lit on the GPU),
gathered in a `Report`: the coarsest tessellation under a target error and what
it costs against the authored mesh, and the level under the target with the
least run time. `table`, `plot` and `command` show it.

Run time per update is shading plus drawing one frame on the render path the
viewer's automatic choice takes given these frame times, the faster one
(`app.model.scene.choose_render_path`); without GL, shading alone, and the report
says so.
"""

from __future__ import annotations

import dataclasses
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

import lighting
from app.model.scene import DEFAULT_MAX_ERROR, DEFAULT_TARGET_ERROR, RENDER_PATHS, Scene, choose_render_path
from lighting.measuring.error import SAMPLES
from lighting.measuring.machine import machine_name
from lighting.measuring.tradeoff import Level, coarsest_under, measure

#: Framebuffer the frames are timed at.
FRAME_SIZE = (1280, 720)
#: The adaptive row's update time: after a nudge of one light by this fraction of its radius (a drag's step).
NUDGE = 0.02

Progress = Callable[[int, int, str], None]


#: Run times within this fraction of the least are a tie, which goes to the fewer triangles: timings of
#: a few tens of microseconds on a shared machine differ by more than that from one run to the next.
RUN_TIME_TIE = 0.1


@dataclass(frozen=True)
class AdaptiveLevel(Level):
    """The adaptive mesh as a row: `shade_ms` is its update after a small move, the refinement and the
    shading of the new mesh together; `reached` whether every triangle met `max_error`."""

    max_error: float = DEFAULT_MAX_ERROR
    reached: bool = True

    @property
    def label(self) -> str:
        return f"adaptive, max error {self.max_error:g}"


def measure_adaptive(
    mesh: lighting.Mesh,
    lights: Sequence[lighting.PointLight],
    ambient: Sequence[float],
    max_error: float = DEFAULT_MAX_ERROR,
    samples: int = SAMPLES,
    repeat: int = 15,
) -> tuple[AdaptiveLevel, lighting.Mesh]:
    """The adaptive mesh for these lights, its error and its update time (median over `repeat` nudges of
    one light after another by NUDGE of its radius, back and forth: refinement plus `shade`), and the mesh."""
    tess = lighting.AdaptiveTessellation(mesh, max_error=max_error)
    fine = tess.update(lights, ambient)
    error = lighting.gouraud_error(fine, lights, ambient, samples)
    reached = tess.stats.reached
    movable = [k for k, light in enumerate(lights) if light.enabled]
    times = []
    for round_ in range(max(1, repeat)):
        moved = list(lights)
        if movable:
            k = movable[round_ % len(movable)]
            sign = 1.0 if (round_ // len(movable)) % 2 == 0 else -1.0
            x, y, z = lights[k].position
            moved[k] = dataclasses.replace(lights[k], position=(x + sign * NUDGE * lights[k].radius, y, z))
        start = time.perf_counter()
        lighting.shade(tess.update(moved, ambient), moved, ambient)
        times.append(time.perf_counter() - start)
    tess.update(lights, ambient)
    level = AdaptiveLevel(
        None, fine.triangle_count, fine.vertex_count, error.rms, error.max, statistics.median(times) * 1e3,
        max_error, reached,
    )  # fmt: skip
    return level, fine


@dataclass(frozen=True)
class Row:
    """One level of the table: the headless measures plus the GL frame times."""

    level: Level
    render_path: str  # the viewer's automatic choice for this level: the faster path timed
    frame_ms: dict[str, float | None] = field(default_factory=dict)  # per path; None: not timed
    not_timed: dict[str, str] = field(default_factory=dict)  # per path left out: why

    @property
    def run_ms(self) -> float | None:
        """Shading plus a frame on `render_path`; None when that path has no frame time."""
        frame = self.frame_ms.get(self.render_path)
        return None if frame is None else self.level.shade_ms + frame

    def as_dict(self) -> dict:
        return self.level.as_dict() | {
            "render_path": self.render_path,
            "frame_ms": self.frame_ms,
            "not_timed": self.not_timed,
            "run_ms": self.run_ms,
        }


@dataclass(frozen=True)
class Cost:
    """What the chosen level costs against the authored mesh."""

    triangles_ratio: float
    extra_ms: float
    basis: str  # what extra_ms counts: "shade + frame" or "shade"


@dataclass(frozen=True)
class FrameTiming:
    """How the frames were timed, or why they were not."""

    renderer: str | None  # the GL renderer; None: no frame times
    note: str | None = None  # why there are no frame times
    size: tuple[int, int] = FRAME_SIZE  # the framebuffer drawn into
    warnings: tuple[str, ...] = ()  # such as an unreadable texture, drawn white
    exact_ms: float | None = None  # a frame of the exact per-pixel view of the authored mesh; None: not timed
    exact_note: str | None = None  # why it was not timed (the driver lacks shaders)


@dataclass(frozen=True)
class Report:
    """Everything `vertexlight report` prints, plots and writes as JSON."""

    scene: str
    lights: int
    machine: str
    samples: int
    target: float
    rows: list[Row]
    timing: FrameTiming
    stopped: tuple[str, ...] = ()  # levels left out: over the triangle budget, or past the target
    over_budget: bool = False  # some finer levels were not built: over the triangle budget
    adaptive: Row | None = None  # the adaptive mesh's row, beside the uniform levels (None: not measured)

    @property
    def all_rows(self) -> list[Row]:
        """The uniform levels, then the adaptive row if measured."""
        return [*self.rows, *([self.adaptive] if self.adaptive is not None else [])]

    @property
    def timed(self) -> bool:
        """Whether the rows hold GL frame times."""
        return self.timing.renderer is not None

    @property
    def notes(self) -> list[str]:
        """Why frame times are missing: the footnotes of the "-" cells, in order of appearance."""
        return list(dict.fromkeys(reason for row in self.rows for reason in row.not_timed.values()))

    @property
    def chosen(self) -> Row | None:
        """The coarsest level whose rms error is under the target."""
        level = coarsest_under([row.level for row in self.rows], self.target)
        return None if level is None else next(row for row in self.rows if row.level is level)

    @property
    def fastest(self) -> Row | None:
        """The row under the target with the least run time among all rows, the adaptive one included
        (`run_ms`; None: no row is under); of rows within RUN_TIME_TIE of the least, the one with the
        fewest triangles."""
        under = [row for row in self.all_rows if row.level.rms < self.target and self.run_ms(row) is not None]
        if not under:
            return None
        least = min(self.run_ms(row) for row in under)
        tied = [row for row in under if self.run_ms(row) <= least * (1 + RUN_TIME_TIE)]
        return min(tied, key=lambda row: row.level.triangles)

    def run_ms(self, row: Row) -> float | None:
        """The plot's x: shading plus a frame when frames were timed, else shading alone."""
        return row.run_ms if self.timed else row.level.shade_ms

    def cost(self) -> Cost | None:
        """The chosen level against the authored mesh (None when no level meets the target)."""
        chosen, authored = self.chosen, self.rows[0]
        if chosen is None:
            return None
        ratio = chosen.level.triangles / max(1, authored.level.triangles)
        if self.timed and chosen.run_ms is not None and authored.run_ms is not None:
            return Cost(ratio, chosen.run_ms - authored.run_ms, "shade + frame")
        return Cost(ratio, chosen.level.shade_ms - authored.level.shade_ms, "shade")

    def as_dict(self) -> dict:
        chosen, cost, fastest = self.chosen, self.cost(), self.fastest
        return {
            "scene": self.scene,
            "lights": self.lights,
            "machine": self.machine,
            "gl": self.timing.renderer,
            "gl_note": self.timing.note,
            "frame_size": list(self.timing.size),
            "exact_ms": self.timing.exact_ms,
            "exact_note": self.timing.exact_note,
            "samples": self.samples,
            "target": self.target,
            "levels": [row.as_dict() for row in self.rows],
            "notes": self.notes,
            "stopped": list(self.stopped),
            "warnings": list(self.timing.warnings),
            "chosen": None
            if chosen is None
            else {
                "index": self.rows.index(chosen),
                "label": chosen.level.label,
                "triangles_ratio": cost.triangles_ratio,
                "extra_ms": cost.extra_ms,
                "extra_ms_counts": cost.basis,
            },
            "fastest": None
            if fastest is None
            else {
                "index": None if fastest is self.adaptive else self.rows.index(fastest),
                "label": fastest.level.label,
                "run_ms": self.run_ms(fastest),
            },
            "adaptive": None if self.adaptive is None else self.adaptive.as_dict(),
        }


def build_report(
    scene: Scene,
    scene_name: str,
    max_edges: Sequence[float],
    samples: int = SAMPLES,
    target: float = DEFAULT_TARGET_ERROR,
    gl: bool = True,
    progress: Progress | None = None,
    max_error: float | None = DEFAULT_MAX_ERROR,
) -> Report:
    """Measure the levels (bounded: see `lighting.measuring.tradeoff.measure`; ValueError naming the field
    for bad input) and the adaptive mesh for `max_error` (None: no adaptive row), then time their frames.

    progress(done, total, label) goes through two phases: error and shading, then frame times."""
    coarsest_under([], target)  # refuse a bad target before the long part
    tell = progress or (lambda _done, _total, _label: None)
    series = measure(
        scene.mesh,
        scene.lights,
        scene.ambient,
        max_edges,
        samples,
        progress=lambda done, total, label: tell(done, total, f"error and shading: {label}"),
        target=target,
    )
    levels = series.levels
    meshes = [
        scene.mesh if level.max_edge is None else lighting.subdivide(scene.mesh, level.max_edge) for level in levels
    ]
    if max_error is not None:
        tell(len(levels), len(levels) + 1, f"error and shading: adaptive, max error {max_error:g}")
        adaptive, fine = measure_adaptive(scene.mesh, scene.lights, scene.ambient, max_error, samples)
        levels, meshes = [*levels, adaptive], [*meshes, fine]
    times, timing = _frame_times(scene, levels, meshes, tell) if gl else (None, FrameTiming(None, "--no-gl given"))
    cells = times or [({}, {})] * len(levels)
    rows = [
        Row(level, choose_render_path(level.triangles, frame_ms or None), frame_ms, not_timed)
        for level, (frame_ms, not_timed) in zip(levels, cells, strict=True)
    ]
    adaptive_row = rows.pop() if max_error is not None else None
    return Report(
        scene_name,
        len(scene.lights),
        machine_name(),
        samples,
        target,
        rows,
        timing,
        series.notes,
        bool(series.over_budget),
        adaptive_row,
    )


FrameTimes = tuple[dict[str, float | None], dict[str, str]]  # ms per render path, why a path is not timed


def _frame_times(
    scene: Scene, levels: list[Level], meshes: list[lighting.Mesh], progress: Progress
) -> tuple[list[FrameTimes] | None, FrameTiming]:
    """Per level (its mesh beside it), the frame times of each render path (None: no GL), and how they were taken."""
    try:
        from OpenGL.error import Error as GLError

        from app.gl.frame_timing import FrameTimer, skip_reason
        from app.gl.window import WindowError
    except ImportError as e:
        return None, FrameTiming(None, f"cannot load OpenGL ({e})")
    results: list[FrameTimes] = [(dict.fromkeys(RENDER_PATHS), {}) for _ in levels]
    draws, cells = [], []
    for i, (level, mesh) in enumerate(zip(levels, meshes, strict=True)):
        colors = np.clip(lighting.shade(mesh, scene.lights, scene.ambient), 0.0, 1.0)
        for path in RENDER_PATHS:
            reason = skip_reason(path, mesh.triangle_count)
            if reason is None:
                draws.append((mesh, colors, path))
                cells.append((i, path, f"frame times: {level.label}, {path}"))
            else:
                results[i][1][path] = reason
    try:
        with FrameTimer(scene.mesh, FRAME_SIZE) as timer:
            milliseconds = timer.frame_ms(
                draws, scene.camera, lambda done, total: progress(done, total, cells[(done - 1) % len(cells)][2])
            )
            exact = timer.exact_frame_ms(scene.mesh, scene.lights, scene.ambient, scene.camera)
            exact_ms, exact_note = (exact, None) if isinstance(exact, float) else (None, exact)
            warnings = (timer.warning,) if timer.warning else ()
            timing = FrameTiming(timer.gl_renderer, None, timer.size, warnings, exact_ms, exact_note)
    except WindowError as e:
        return None, FrameTiming(None, str(e))
    except GLError as e:
        return None, FrameTiming(None, f"OpenGL error while timing frames ({e})")
    for (i, path, _), ms in zip(cells, milliseconds, strict=True):
        results[i][0][path] = ms
    return results, timing
