"""Windowed tests of when the viewer draws: through its real loop (`Viewer.run`), frames after input
and none while nothing changes; and the automatic render path, taken from timed frames of both paths."""

from __future__ import annotations

import time

import glfw
import numpy as np
import pytest

from app.gl.path_probe import PROBE_FRAMES
from app.model.scene import RENDER_PATHS, load_scene
from tests.builders import DEFAULT_SCENE

pytestmark = pytest.mark.window

#: Bound on reaching idle (background error, render-path frames): a liveness bound, not a speed claim.
WAIT = 60.0


def run_until_idle(viewer) -> None:
    deadline = time.monotonic() + WAIT
    while not (viewer.idle and not viewer.watch.computing and viewer.watch.due_in() is None):
        assert time.monotonic() < deadline, "the viewer never went idle"
        viewer.run(0.1)


def test_the_loop_draws_after_an_input_and_nothing_while_idle_even_when_woken(open_viewer):
    viewer = open_viewer(load_scene(DEFAULT_SCENE))
    run_until_idle(viewer)
    idle_count = viewer.frame_count
    viewer.run(1.0)
    assert viewer.frame_count == idle_count  # a second of nothing changing: no frame
    glfw.post_empty_event()  # a wake-up with nothing behind it draws nothing either
    viewer.run(0.3)
    assert viewer.frame_count == idle_count

    position = viewer.scene.lights[0].position
    viewer.on_key(glfw.KEY_RIGHT, 0, glfw.PRESS, 0)  # moves the selected light
    viewer.on_key(glfw.KEY_RIGHT, 0, glfw.RELEASE, 0)
    assert not viewer.idle
    viewer.run(0.1)
    assert viewer.frame_count > idle_count and viewer.scene.lights[0].position != position

    run_until_idle(viewer)  # the light's new error is computed, then idle again
    settled = viewer.frame_count
    viewer.run(0.5)
    assert viewer.frame_count == settled


def test_a_window_event_draws_again(open_viewer):
    viewer = open_viewer(load_scene(DEFAULT_SCENE))
    run_until_idle(viewer)
    count = viewer.frame_count
    glfw.set_window_size(viewer.window, 1000, 600)  # resize: glfw calls the framebuffer-size handler
    viewer.run(0.3)
    assert viewer.frame_count > count


def test_auto_times_both_paths_on_identical_frames_then_keeps_the_faster(open_viewer):
    scene = load_scene(DEFAULT_SCENE)
    scene.show_panel = False  # the panel's frame times differ from frame to frame
    viewer = open_viewer(scene)
    frames = [viewer.screenshot() for _ in range(2 * PROBE_FRAMES + 2)]  # warm-up + timed frames of each path
    measured = scene.measured_frame_ms
    assert measured is not None and set(measured) == set(RENDER_PATHS)
    assert all(ms > 0 for ms in measured.values())
    faster = min(measured, key=measured.get)
    assert scene.render_path == scene.auto_render_path == faster
    assert scene.auto_render_reason.startswith(f"auto: {faster}, {measured[faster]:.1f} ms vs ")
    assert viewer.screenshot() is not None and viewer._renderer.name == faster
    for other in frames[1:]:  # alternate paths, one picture
        np.testing.assert_array_equal(other, frames[0])
