"""Soak: 20,000 frames of a scripted session under the real viewer, memory flat, last frame right.

Lights move every frame, are added and removed, the render path switches and the
tessellation changes. Resident memory is read from /proc after a warm-up and at
the end; the last frame is compared with a fresh viewer opened on the same state.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from app.model.scene import load_scene
from tests.builders import DEFAULT_SCENE

pytestmark = pytest.mark.window

FRAMES = 20_000
SIZE = (320, 240)  # small: llvmpipe's cost is per pixel, the test's is per frame
#: Growth of resident memory allowed between frame WARMUP and the end.
MAX_GROWTH_MB = 40
WARMUP = 2_000
SCENE = DEFAULT_SCENE


def resident_mb() -> float:
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


def script(frame: int, scene, levels) -> None:
    """The edits made before `frame`: deterministic, so a failure replays."""
    t = frame / 240
    if scene.lights:
        red = scene.lights[0]
        offset = np.array([math.cos(t) * 1.5, 0.2 * math.sin(3 * t), math.sin(t) * 1.5])
        scene.move_light(0, np.array([-3.2, 0.5, 0.8]) + offset)
        assert scene.lights[0].color == red.color
    if frame % 200 == 50:
        scene.add_light(np.array([math.sin(t) * 3, 1.0, math.cos(t) * 3]))
    if frame % 200 == 150 and len(scene.lights) > 3:
        scene.remove_light(len(scene.lights) - 1)
    if frame % 1000 in (0, 20):  # immediate mode for 20 frames in 1000: it costs ~12 ms a frame
        scene.set_render_path("immediate" if frame % 1000 == 0 else "arrays")
    if frame % 2500 == 0:
        scene.set_tessellation(levels[(frame // 2500) % len(levels)])


def test_twenty_thousand_frames_keep_memory_flat_and_end_on_a_right_frame(open_viewer):
    scene = load_scene(SCENE, None, None, aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, size=SIZE)
    levels = [None, *scene.tessellation.candidates[:2]]
    assert len(levels) == 3
    seen_paths, seen_levels, seen_counts = set(), set(), set()
    baseline = None
    for frame in range(FRAMES):
        script(frame, scene, levels)
        viewer.step()
        seen_paths.add(scene.render_path)
        seen_levels.add(scene.max_edge)
        seen_counts.add(len(scene.lights))
        if frame == WARMUP:
            baseline = resident_mb()
    growth = resident_mb() - baseline
    print(f"soak: {FRAMES} frames, resident memory {baseline:.0f} MB after warm-up, grew {growth:+.1f} MB")
    assert seen_paths == {"immediate", "arrays"} and seen_levels == set(levels) and {3, 4} <= seen_counts
    assert growth < MAX_GROWTH_MB
    scene.show_panel = False  # the panel's statistics differ from a fresh viewer's: compare the 3D view
    last = viewer.screenshot()
    camera = scene.camera
    state = (scene.rig(), scene.max_edge, scene.render_path, scene.selected)
    viewer.close()

    fresh_scene = load_scene(SCENE, None, None, aspect=SIZE[0] / SIZE[1])
    fresh_scene.apply_rig(state[0])
    fresh_scene.set_tessellation(state[1])
    fresh_scene.set_render_path(state[2])
    fresh_scene.select(state[3])
    fresh_scene.show_panel = False
    fresh = open_viewer(fresh_scene, size=SIZE)
    fresh_scene.camera = camera
    for _ in range(3):
        fresh.step()
    again = fresh.screenshot()
    assert last.shape == again.shape == (SIZE[1], SIZE[0], 3)
    diff = np.abs(last.astype(int) - again.astype(int))
    assert diff.max() <= 2, f"{(diff > 2).sum()} pixels differ"
    assert last.std() > 5  # the scene is there, not a blank frame
