"""The `vertexlight` command: open the viewer on a scene, or run `vertexlight report ...` or `vertexlight bake ...`."""

from __future__ import annotations

import argparse
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING

from app.cli_args import (
    FORMATS_EPILOG,
    SCENE_HELP,
    add_normals_option,
    attach_values,
    load_failure,
    positive_int,
    replaced_input,
    window_size,
)
from app.model.autosave import restore_unsaved, user_folder
from app.model.keys import controls_text
from app.model.panel_refresh import REFRESH_HZ
from app.model.scene import DEFAULT_SCENE, IMMEDIATE_STREAMS, RENDER_PATHS, VIEW_MODES, load_scene
from app.warm import warm_if_first_run
from lighting import ObjError
from lighting.io.rig import RigError

if TYPE_CHECKING:
    from app.ui.viewer import Viewer

#: Options whose value may look like an option (a negative number): see `attach_values`.
VALUE_OPTIONS = ("--size", "--frames")
#: A screenshot without --frames is taken once the panel's readouts are settled: after this many frames
#: (the frame times a median over steady frames, not the first ones' start-up), and once the error of the
#: level drawn is known, waiting for it at most SETTLE_SECONDS.
SETTLE_FRAMES = 30
SETTLE_SECONDS = 30.0


def version() -> str:
    """The installed distribution's version (that of pyproject.toml when run from a checkout)."""
    try:
        return metadata.version("vertexlight")
    except metadata.PackageNotFoundError:
        return "unknown (not installed)"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="vertexlight",
        description="Interactive per-vertex lighting viewer. `vertexlight report --help` for the error/time report, "
        "`vertexlight bake --help` to write the lighting into vertex colors.",
        epilog=FORMATS_EPILOG
        + "\n\nmouse and key controls in the window (F1 or ? shows them there too):\n\n"
        + controls_text(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--version", action="version", version=f"%(prog)s {version()}")
    p.add_argument("scene", nargs="?", type=Path, default=DEFAULT_SCENE, help=SCENE_HELP)
    p.add_argument(
        "--render",
        choices=RENDER_PATHS,
        help="force a render path (default: both timed on the first frames of each level and the faster kept; "
        "until measured, chosen from the mesh size)",
    )
    p.add_argument(
        "--size", type=window_size, default=(1280, 720), metavar="WxH", help="window size (default 1280x720)"
    )
    p.add_argument("--lights", type=Path, metavar="RIG.json", help="light rig to start with (default: SCENE_rig.json)")
    add_normals_option(p)
    p.add_argument("--screenshot", type=Path, metavar="OUT.png", help="render --frames frames, save the last, exit")
    p.add_argument(
        "--frames",
        type=positive_int,
        metavar="N",
        help=f"render N frames and exit (with --screenshot, by default: {SETTLE_FRAMES} frames and, unless"
        " --animate, until the error of the level drawn is known, so the panel's readouts are the steady ones)",
    )
    p.add_argument(
        "--view", choices=VIEW_MODES, help="start in this view: vertex lighting (default), exact, split or difference"
    )
    p.add_argument("--stats", action="store_true", help="print the frame-time split when exiting")
    p.add_argument("--animate", action="store_true", help="circle the selected light every frame (as when dragged)")
    p.add_argument(
        "--stream",
        choices=IMMEDIATE_STREAMS,
        default=IMMEDIATE_STREAMS[0],
        help=f"immediate mode's per-corner calls (default {IMMEDIATE_STREAMS[0]}; tutorial: the glColor3f... calls)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the viewer (or the report); returns the process exit status."""
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "report":
        from app.report.command import main as report_main

        return report_main(argv[1:])
    if argv and argv[0] == "bake":
        from app.bake import main as bake_main

        return bake_main(argv[1:])
    args = parser().parse_args(attach_values(argv, VALUE_OPTIONS))
    return run(args)


def run(args: argparse.Namespace) -> int:
    """Open the viewer as the options say; the exit status: 0, or 2 when it cannot run (bad input, no
    display or no suitable OpenGL context, a screenshot that cannot be written), with one line on stderr."""
    # imported here: glfw, OpenGL and imgui (the window, the viewer) load in ~0.3-0.5 s, which --help and
    # `report` need not wait for (a test checks they are not imported)
    from app.gl.window import WindowError
    from app.model.png import save_png, unwritable_reason
    from app.ui.viewer import Viewer, ViewerOptions

    problem = unwritable_reason(args.screenshot) if args.screenshot else None
    if not problem and args.screenshot and args.screenshot.suffix.lower() != ".png":
        problem = "a screenshot is a PNG file: name it .png"
    if problem:
        print(f"vertexlight: cannot write the screenshot {args.screenshot}: {problem}", file=sys.stderr)
        return 2
    width, height = args.size
    try:
        scene = load_scene(args.scene, args.lights, args.render, aspect=width / height, normals=args.normals)
    except RigError as e:  # the rig the user named: refusing it beats showing other lights
        print(f"vertexlight: cannot use the rig {e}", file=sys.stderr)
        return 2
    except (ObjError, OSError, ValueError) as e:
        print(f"vertexlight: {load_failure(args.scene, e)}", file=sys.stderr)
        return 2
    replaced = (
        replaced_input([args.screenshot], [args.scene, args.lights, scene.mesh.texture]) if args.screenshot else None
    )
    if replaced is not None:
        print(
            f"vertexlight: cannot write the screenshot {args.screenshot}: it would replace {replaced}", file=sys.stderr
        )
        return 2
    if scene.notice is not None and scene.notice.error:
        print(f"vertexlight: {scene.notice.text}", file=sys.stderr)
    warm_if_first_run()  # after loading: a file that cannot be opened is said at once
    if args.view:
        scene.set_view_mode(args.view)
    frames = args.frames or (SETTLE_FRAMES if args.screenshot else None)
    interactive = frames is None
    unsaved_folder = user_folder() if interactive else None
    if unsaved_folder is not None and args.lights is None:  # the lights left unsaved when this scene was last closed
        restore_unsaved(scene, unsaved_folder)
    try:
        options = ViewerOptions(
            size=args.size,
            vsync=interactive,
            animate=args.animate,
            stream=args.stream,
            unsaved_folder=unsaved_folder,
        )
        viewer = Viewer(scene, options)
    except WindowError as e:
        print(f"vertexlight: {e}", file=sys.stderr)
        return 2
    with viewer:
        if frames is None:
            try:
                viewer.run()
            except KeyboardInterrupt:  # Ctrl+C in the terminal: the light edits are kept as on closing
                viewer.keep_unsaved()
                return 130
        else:
            for _ in range(frames - 1):
                viewer.step()
            if args.screenshot and args.frames is None and not args.animate:  # an animated light never rests
                settle(viewer)
            pixels = viewer.screenshot()
            if args.screenshot:
                try:
                    save_png(pixels, args.screenshot)
                except (OSError, ValueError) as e:
                    print(f"vertexlight: screenshot not saved: {e}", file=sys.stderr)
                    return 2
                print(f"screenshot saved to {args.screenshot}")
        if args.stats:
            print(viewer.stats.summary(scene.render_path))
    return 0


def settle(viewer: Viewer) -> None:
    """Frames until the error of the level drawn is known and current (at most SETTLE_SECONDS): a
    screenshot's panel then shows it, not "computing"."""
    watch, deadline = viewer.watch, time.monotonic() + SETTLE_SECONDS
    while watch is not None and (watch.reading is None or watch.stale or watch.computing):
        if time.monotonic() > deadline:
            return
        viewer.step()
        time.sleep(0.01)  # the error is computed on another thread: leave it the cores
    shown = time.monotonic() + 1.5 / REFRESH_HZ  # the readouts' next refresh shows it
    while time.monotonic() < shown:
        viewer.step()


if __name__ == "__main__":
    sys.exit(main())
