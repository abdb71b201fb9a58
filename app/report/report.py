"""`vertexlight report`: vertex-lighting error against run time over a series of tessellations.

For the mesh as authored and then `subdivide` at each max edge: triangles,
vertices, rms and max error (`lighting.tradeoff.measure`), shading time per
update and, where a GL context opens, the frame time of each render path
(`app.gl.frame_timing`). One table (or one JSON object), an optional log-log plot
of error against run time, and the coarsest tessellation under a target error
with what it costs against the authored mesh.

Run time per update is shading plus drawing one frame on the render path the
viewer would choose for that size (`app.model.scene.choose_render_path`); without GL,
shading alone, and the output says so.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TextIO

import numpy as np

import lighting
from app.cli_args import attach_values, load_failure, positive_int
from app.model.machine import machine_name
from app.model.png import save_png, unwritable_reason
from app.model.scene import DEFAULT_SCENE, RENDER_PATHS, Scene, choose_render_path, load_scene
from lighting.light import positive_radius
from lighting.rig import RigError
from lighting.tradeoff import Level, coarsest_under, default_max_edges, measure

PROG = "vertexlight report"
#: Framebuffer the frames are timed at.
FRAME_SIZE = (1280, 720)
DEFAULT_LEVELS = 6
DEFAULT_TARGET = 0.02
#: Options whose value may look like an option (a negative number): see `attach_values`.
VALUE_OPTIONS = ("--max-edges", "--target", "--levels", "--samples")

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class Row:
    """One level of the table: the headless measures plus the GL frame times."""

    level: Level
    render_path: str  # the viewer's automatic choice for this many triangles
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
        chosen, cost = self.chosen, self.cost()
        return {
            "scene": self.scene,
            "lights": self.lights,
            "machine": self.machine,
            "gl": self.timing.renderer,
            "gl_note": self.timing.note,
            "frame_size": list(self.timing.size),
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
        }


# ----- measuring ---------------------------------------------------------------------------


def build_report(
    scene: Scene,
    scene_name: str,
    max_edges: Sequence[float],
    samples: int = 16,
    target: float = DEFAULT_TARGET,
    gl: bool = True,
    progress: Progress | None = None,
) -> Report:
    """Measure every level (ValueError naming the field for bad input), then time its frames.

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
    times, timing = _frame_times(scene, levels, tell) if gl else (None, FrameTiming(None, "--no-gl given"))
    rows = [
        Row(level, choose_render_path(level.triangles), *(times[i] if times else ({}, {})))
        for i, level in enumerate(levels)
    ]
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
    )


FrameTimes = tuple[dict[str, float | None], dict[str, str]]  # ms per render path, why a path is not timed


def _frame_times(scene: Scene, levels: list[Level], progress: Progress) -> tuple[list[FrameTimes] | None, FrameTiming]:
    """Per level, the frame times of each render path (None: no GL), and how they were taken.

    Each level's mesh is subdivided again (deterministic: the very mesh `measure` used)."""
    try:
        from OpenGL.error import Error as GLError

        from app.gl.frame_timing import FrameTimer, skip_reason
        from app.gl.window import WindowError
    except ImportError as e:
        return None, FrameTiming(None, f"cannot load OpenGL ({e})")
    results: list[FrameTimes] = [(dict.fromkeys(RENDER_PATHS), {}) for _ in levels]
    draws, cells = [], []
    for i, level in enumerate(levels):
        mesh = scene.mesh if level.max_edge is None else lighting.subdivide(scene.mesh, level.max_edge)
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
            timing = FrameTiming(timer.gl_renderer, None, timer.size, (timer.warning,) if timer.warning else ())
    except WindowError as e:
        return None, FrameTiming(None, str(e))
    except GLError as e:
        return None, FrameTiming(None, f"OpenGL error while timing frames ({e})")
    for (i, path, _), ms in zip(cells, milliseconds, strict=True):
        results[i][0][path] = ms
    return results, timing


# ----- output ------------------------------------------------------------------------------


def _ms(value: float) -> str:
    return f"{value:.3f}" if value < 10 else f"{value:.1f}"


def format_table(report: Report) -> str:
    """The report as text: header, one row per level, footnotes, the chosen level."""
    timed, timing = report.timed, report.timing
    frames = (
        f"frames at {timing.size[0]}x{timing.size[1]} on {timing.renderer}"
        if timed
        else f"no GL frame times: {timing.note}"
    )
    lines = [
        f"scene: {report.scene}, {report.lights} lights, error sampled {report.samples}x{report.samples} per triangle",
        f"machine: {report.machine}",
        frames,
        "",
    ]
    header = ["level", "triangles", "vertices", "rms error", "max error", "shade ms"]
    if timed:
        header += [f"{path} ms" for path in RENDER_PATHS] + ["path", "total ms"]
    table = [header]
    chosen, notes = report.chosen, report.notes
    for row in report.rows:
        level = row.level
        cells = [level.label, f"{level.triangles:,}", f"{level.vertices:,}", f"{level.rms:.4g}", f"{level.max:.4g}"]
        cells.append(_ms(level.shade_ms))
        if timed:
            for path in RENDER_PATHS:
                value = row.frame_ms.get(path)
                why = row.not_timed.get(path)
                cells.append(_ms(value) if value is not None else "-" + "*" * (notes.index(why) + 1 if why else 0))
            cells += [row.render_path, "-" if row.run_ms is None else _ms(row.run_ms)]
        if row is chosen:
            cells.append("<- coarsest under target")
        table.append(cells)
    widths = [max(len(cells[j]) for cells in table if j < len(cells)) for j in range(len(header))]
    for cells in table:
        text = [c.ljust(widths[0]) if j == 0 else c.rjust(widths[j]) for j, c in enumerate(cells[: len(header)])]
        lines.append("  ".join(text + cells[len(header) :]).rstrip())
    lines += [f"{'*' * (k + 1)} {note}" for k, note in enumerate(notes)]
    lines += report.stopped
    if timed:
        lines.append(
            "frame ms: drawing one frame with fresh colors (as while a light moves), glFinish included; "
            "total = shade + frame on the path the viewer picks for that size"
        )
    lines += ["", _verdict(report)]
    return "\n".join(lines)


def _verdict(report: Report) -> str:
    """The chosen level and its cost, in one line."""
    chosen, cost, authored = report.chosen, report.cost(), report.rows[0].level
    if chosen is None:
        lowest = min(report.rows, key=lambda row: row.level.rms).level
        advice = (
            "the finer levels are over the triangle budget"
            if report.over_budget
            else "try smaller --max-edges or more --levels"
        )
        lowest_text = f"lowest: {lowest.label}, rms {lowest.rms:.4g}"
        return f"no level has an rms error under {report.target:g} ({lowest_text}): {advice}"
    if chosen is report.rows[0]:
        return f"the mesh as authored is under rms {report.target:g} (rms {authored.rms:.4g}): nothing to tessellate"
    what = "per frame (shade + draw)" if cost.basis == "shade + frame" else "of shading per update (no GL frame times)"
    # more triangles on the same path cannot cost less: a negative difference is timing noise
    noise = cost.extra_ms < 0 and (cost.basis == "shade" or chosen.render_path == report.rows[0].render_path)
    extra = f"no measurable extra time {what}" if noise else f"{cost.extra_ms:+.3f} ms {what}"
    return (
        f"coarsest under rms {report.target:g}: {chosen.level.label} (rms {chosen.level.rms:.4g}), "
        f"{chosen.level.triangles:,} triangles: {cost.triangles_ratio:.3g}x the authored {authored.triangles:,}, "
        + extra
    )


def write_plot(report: Report, out: Path) -> None:
    """Log-log rms error against run time, points labelled by triangle count, the target as a
    line; rendered with Agg and written whole or not at all (raises OSError)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8, 5.5), dpi=100)
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    points = [(report.run_ms(row), row) for row in report.rows]
    shown = [(x, row) for x, row in points if x is not None and x > 0 and row.level.rms > 0]
    hidden = len(points) - len(shown)
    timed, size = report.timed, report.timing.size
    if shown:
        axes.set_xscale("log")
        axes.set_yscale("log")
        axes.margins(0.08)
        axes.plot([x for x, _ in shown], [row.level.rms for _, row in shown], color="0.6", zorder=1)
        groups = [(f"drawn {name}", [p for p in shown if p[1].render_path == name]) for name in RENDER_PATHS]
        for (label, group), marker in zip(groups if timed else [("levels", shown)], "os", strict=False):
            if group:
                axes.scatter([x for x, _ in group], [r.level.rms for _, r in group], marker=marker, label=label)
        for name, style in zip(RENDER_PATHS, (":", "--"), strict=True):  # each path at every level, for comparison
            series = [(r.level.shade_ms + r.frame_ms[name], r.level.rms) for _, r in shown if r.frame_ms.get(name)]
            if timed and series:
                axes.plot(*zip(*series, strict=True), style, color="0.75", lw=1, label=f"shade + {name}, every level")
        for x, row in shown:
            axes.annotate(
                f"{row.level.triangles:,}", (x, row.level.rms), textcoords="offset points", xytext=(6, 4), fontsize=8
            )
        chosen = report.chosen
        if any(row is chosen for _, row in shown):
            axes.scatter(
                [report.run_ms(chosen)],
                [chosen.level.rms],
                s=160,
                facecolors="none",
                edgecolors="black",
                label=f"coarsest under target: {chosen.level.label}",
                zorder=3,
            )
    axes.axhline(report.target, color="tab:red", linestyle="--", label=f"target rms {report.target:g}")
    if timed:
        xlabel = f"run time per update, ms (shade + frame at {size[0]}x{size[1]})"
    else:
        xlabel = "shade time per update, ms (no GL: drawing not measured)"
    axes.set_xlabel(xlabel)
    axes.set_ylabel("rms error (vertex against exact lighting)")
    title = f"{Path(report.scene).name}, {report.lights} lights: error against run time (labels: triangles)"
    if hidden:
        title += f"\n{hidden} level(s) not shown: zero error or no time"
    axes.set_title(title, fontsize=10)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    canvas.draw()
    save_png(np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3]), out)


class ProgressBar:
    """A text bar redrawn on one line of `stream` (stderr), only when it is a terminal."""

    WIDTH = 30

    def __init__(self, stream: TextIO) -> None:
        self.stream = stream
        self.enabled = stream.isatty()
        self._shown = 0

    def __call__(self, done: int, total: int, label: str) -> None:
        if not self.enabled:
            return
        filled = self.WIDTH * done // max(1, total)
        text = f"[{'#' * filled}{'.' * (self.WIDTH - filled)}] {done}/{total} {label}"
        self.stream.write("\r" + text.ljust(self._shown))
        self.stream.flush()
        self._shown = len(text)

    def clear(self) -> None:
        if self.enabled and self._shown:
            self.stream.write("\r" + " " * self._shown + "\r")
            self.stream.flush()
            self._shown = 0


# ----- command line ------------------------------------------------------------------------


class _UsageError(Exception):
    """A bad command line: one line on stderr, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


def _positive_number(text: str) -> float:
    try:
        return positive_radius(text, "value")
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}") from None


def _max_edges(text: str) -> list[float]:
    try:
        return [positive_radius(item, "value") for item in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected finite numbers > 0 separated by commas (such as 2,1,0.5), got {text!r}"
        ) from None


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Vertex-lighting error against run time over a series of tessellations.")
    p.add_argument("scene", nargs="?", type=Path, default=DEFAULT_SCENE, help="OBJ file (default: the bundled scene)")
    p.add_argument("--lights", type=Path, metavar="RIG.json", help="light rig (default: SCENE_rig.json)")
    series = p.add_mutually_exclusive_group()
    series.add_argument("--max-edges", type=_max_edges, metavar="E1,E2,...", help="the levels' max edge lengths")
    series.add_argument(
        "--levels",
        type=positive_int,
        default=DEFAULT_LEVELS,
        metavar="N",
        help=f"N max edges halving from half the longest edge (default {DEFAULT_LEVELS})",
    )
    p.add_argument("--samples", type=positive_int, default=16, metavar="S", help="error samples per edge (default 16)")
    p.add_argument(
        "--target", type=_positive_number, default=DEFAULT_TARGET, help=f"rms error to reach (default {DEFAULT_TARGET})"
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of the table")
    p.add_argument("--plot", type=Path, metavar="OUT.png", help="write the log-log plot of error against run time")
    p.add_argument("--no-gl", action="store_true", help="no frame times (shading and error only)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the report; the exit status (2: bad arguments or input)."""
    try:
        args = parser().parse_args(attach_values(sys.argv[1:] if argv is None else argv, VALUE_OPTIONS))
        if args.plot is not None:
            reason = unwritable_reason(args.plot)
            if reason is not None:
                raise _UsageError(f"--plot: cannot write {args.plot}: {reason}")
        scene = load_scene(args.scene, args.lights, aspect=FRAME_SIZE[0] / FRAME_SIZE[1])
    except _UsageError as e:
        return _fail(str(e))
    except RigError as e:
        return _fail(f"cannot use the rig {e}")
    except (lighting.ObjError, OSError, ValueError) as e:
        return _fail(load_failure(args.scene, e))
    if scene.notice is not None:
        print(f"{PROG}: warning: {scene.notice.text}", file=sys.stderr)
    max_edges = args.max_edges if args.max_edges is not None else default_max_edges(scene.mesh, args.levels)
    bar = ProgressBar(sys.stderr)
    try:
        try:
            report = build_report(scene, str(args.scene), max_edges, args.samples, args.target, not args.no_gl, bar)
        finally:
            bar.clear()
    except ValueError as e:
        return _fail(str(e))
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    for warning in report.timing.warnings:
        print(f"{PROG}: warning: {warning}", file=sys.stderr)
    print(json.dumps(report.as_dict(), indent=2, allow_nan=False) if args.json else format_table(report))
    if args.plot is not None:
        try:
            write_plot(report, args.plot)
        except OSError as e:
            return _fail(f"cannot write the plot {args.plot}: {e}")
        print(f"plot written to {args.plot}", file=sys.stderr if args.json else sys.stdout)
    return 0


def _fail(message: str) -> int:
    print(f"{PROG}: error: {message}", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main())
