"""The `vertexlight report` command line: parse, load the scene, measure with a progress bar, print
the table (or JSON) and write the plot; bad input is one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TextIO

import lighting
from app.cli_args import (
    FORMATS_EPILOG,
    SCENE_HELP,
    add_normals_option,
    attach_values,
    load_failure,
    positive_float,
    positive_floats,
    positive_int,
    replaced_input,
)
from app.model.png import unwritable_reason
from app.model.scene import DEFAULT_SCENE, DEFAULT_TARGET_ERROR, load_scene
from app.report.measure import DEFAULT_MAX_ERROR, FRAME_SIZE, build_report
from app.report.plot import write_plot
from app.report.table import format_table
from app.warm import warm_if_first_run
from lighting.io.rig import RigError
from lighting.measuring.error import SAMPLES
from lighting.measuring.tradeoff import default_max_edges

PROG = "vertexlight report"
DEFAULT_LEVELS = 6
#: Options whose value may look like an option (a negative number): see `attach_values`.
VALUE_OPTIONS = ("--max-edges", "--target", "--levels", "--samples", "--max-error")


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


class _UsageError(Exception):
    """A bad command line: one line on stderr, exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # type: ignore[override]
        raise _UsageError(message)


def parser() -> argparse.ArgumentParser:
    p = _Parser(
        prog=PROG,
        description="Vertex-lighting error against run time over a series of tessellations.",
        epilog=FORMATS_EPILOG,
    )
    p.add_argument("scene", nargs="?", type=Path, default=DEFAULT_SCENE, help=SCENE_HELP)
    p.add_argument("--lights", type=Path, metavar="RIG.json", help="light rig (default: SCENE_rig.json)")
    add_normals_option(p)
    series = p.add_mutually_exclusive_group()
    series.add_argument("--max-edges", type=positive_floats, metavar="E1,E2,...", help="the levels' max edge lengths")
    series.add_argument(
        "--levels",
        type=positive_int,
        default=DEFAULT_LEVELS,
        metavar="N",
        help=f"N max edges halving from half the longest edge (default {DEFAULT_LEVELS})",
    )
    p.add_argument(
        "--samples", type=positive_int, default=SAMPLES, metavar="S", help=f"error samples per edge (default {SAMPLES})"
    )
    p.add_argument(
        "--target",
        type=positive_float,
        default=DEFAULT_TARGET_ERROR,
        help=f"rms error to reach (default {DEFAULT_TARGET_ERROR})",
    )
    adaptive = p.add_mutually_exclusive_group()
    adaptive.add_argument(
        "--max-error",
        type=positive_float,
        default=DEFAULT_MAX_ERROR,
        metavar="E",
        help=f"the adaptive row's max error (default {DEFAULT_MAX_ERROR})",
    )
    adaptive.add_argument("--no-adaptive", action="store_true", help="no adaptive row")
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
            if reason is None and args.plot.suffix.lower() != ".png":
                reason = "the plot is a PNG file: name it .png"
            if reason is not None:
                raise _UsageError(f"--plot: cannot write {args.plot}: {reason}")
        scene = load_scene(args.scene, args.lights, aspect=FRAME_SIZE[0] / FRAME_SIZE[1], normals=args.normals)
    except _UsageError as e:
        return _fail(str(e))
    except RigError as e:
        return _fail(f"cannot use the rig {e}")
    except (lighting.ObjError, OSError, ValueError) as e:
        return _fail(load_failure(args.scene, e))
    replaced = replaced_input([args.plot], [args.scene, args.lights, scene.mesh.texture]) if args.plot else None
    if replaced is not None:
        return _fail(f"--plot: cannot write {args.plot}: it would replace {replaced}")
    if scene.notice is not None:
        print(f"{PROG}: warning: {scene.notice.text}", file=sys.stderr)
    warm_if_first_run()
    max_edges = args.max_edges if args.max_edges is not None else default_max_edges(scene.mesh, args.levels)
    bar = ProgressBar(sys.stderr)
    try:
        try:
            max_error = None if args.no_adaptive else args.max_error
            report = build_report(
                scene, str(args.scene), max_edges, args.samples, args.target, not args.no_gl, bar, max_error
            )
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
