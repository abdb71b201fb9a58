"""The viewer on the default scene, driven the same way on whatever context the driver gives, for comparing contexts.

`python -m tests.viewer_run OUT.npz` opens the real viewer (MESA_GL_VERSION_OVERRIDE and friends are
read once per process, so each forced version needs its own process) and saves four frames:
"room" (the lit room, panel hidden), "dragged" (after dragging light 1 by its marker), "panel"
(the panel shown, once the error of the level is known) and "panel_reused" (the next frame, showing
the panel's image instead of building it). The clocks the picture depends on (the frame statistics',
the render paths' timing, imgui's, and the panel's refresh, which sees a second pass between calls so
that every frame builds the panel) are faked, so every run draws the same panel. Prints the context's
features, the render path and light 1 before and after the drag as one JSON line.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import time
from pathlib import Path
from types import SimpleNamespace

import glfw
import numpy as np

import app.ui.viewer as viewer_module
from app.gl import path_probe
from app.model.picking import project
from app.model.scene import load_scene
from app.model.stats import FrameStats
from app.ui.viewer import Viewer, ViewerOptions
from tests.builders import DEFAULT_SCENE

#: Window size: room for the panel (380 wide) and the scene beside it, tall enough to show the render-path section.
SIZE = (960, 1000)
#: The drag of light 1, in window pixels, one frame per step.
DRAG = (60.0, 30.0)
DRAG_STEPS = 8
#: How long the background error computation may take, at most (seconds).
READING_TIMEOUT = 120.0


def fake_clock(step: float) -> object:
    """A perf_counter-like function advancing `step` seconds per call."""
    ticks = itertools.count()
    return lambda: next(ticks) * step


def frames(viewer: Viewer, count: int) -> np.ndarray:
    for _ in range(count - 1):
        viewer.step()
    return viewer.screenshot()


def marker(viewer: Viewer, index: int) -> tuple[float, float]:
    """Where light `index`'s marker is, in window coordinates."""
    scene = viewer.scene
    x, y, _ = project(scene.camera, np.array(scene.lights[index].position), *viewer.controls.window_size)
    return x, y


def drag_light(viewer: Viewer, index: int) -> tuple[float, float]:
    """Press on light `index`'s marker and drag it by DRAG, through the viewer's input handlers; where the
    cursor ends."""
    at = marker(viewer, index)
    frames(viewer, 2)  # the window's own events arrive first
    viewer.on_cursor(at[0], at[1])
    viewer.step()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    for k in range(1, DRAG_STEPS + 1):
        viewer.on_cursor(at[0] + DRAG[0] * k / DRAG_STEPS, at[1] + DRAG[1] * k / DRAG_STEPS)
        viewer.step()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    return at[0] + DRAG[0], at[1] + DRAG[1]


def await_reading(viewer: Viewer) -> None:
    """Frames until the error watcher has a current reading of the level drawn."""
    deadline = time.monotonic() + READING_TIMEOUT
    while viewer.watch.reading is None or viewer.watch.stale or viewer.watch.computing:
        if time.monotonic() > deadline:
            raise RuntimeError("no error reading in time")
        viewer.step()
        time.sleep(0.02)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    args = parser.parse_args()
    # frame statistics, and the panel's refresh: each frame builds it
    viewer_module.time = SimpleNamespace(monotonic=fake_clock(1.0), perf_counter=fake_clock(0.004))
    path_probe.time = SimpleNamespace(perf_counter=fake_clock(0.004))  # the render paths' measured frame times
    glfw.get_time = fake_clock(1.0 / 60.0)  # imgui's frame time (imgui-bundle's backend reads it)
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    with Viewer(scene, ViewerOptions(size=SIZE, vsync=False)) as viewer:
        room = frames(viewer, 3)
        before = scene.lights[0].position
        cursor = drag_light(viewer, 0)
        dragged = frames(viewer, 2)
        viewer.on_cursor(SIZE[0] - 5, SIZE[1] - 5)  # off the panel: hovered, imgui would build it every frame
        scene.show_panel = True
        await_reading(viewer)
        viewer.stats = FrameStats()
        panel = frames(viewer, 6)
        viewer._refresh.period = math.inf  # the readouts are fresh enough: the next frame shows the panel's image
        panel_reused = viewer.screenshot()
        reused = not viewer.panel_built
        features = viewer.features
        report = {
            "version": features.version,
            "glsl": features.glsl,
            "off": [reason for reason in (features.arrays_off, features.exact_view_off) if reason],
            "depth_clamp": features.depth_clamp,
            "programmable_panel": features.programmable_panel,
            "render_path": scene.render_path,
            "paths_measured": scene.measured_frame_ms is not None,
            "before": list(before),
            "after": list(scene.lights[0].position),
            "cursor_after": list(cursor),
            "marker_after": list(marker(viewer, 0)),
            "panel_reused": reused,
        }
    np.savez(args.out, room=room, dragged=dragged, panel=panel, panel_reused=panel_reused)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
