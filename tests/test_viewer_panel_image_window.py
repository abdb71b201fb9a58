"""Windowed tests of the panel's image (issue 12, item 4): frames that show the panel's last build
instead of building it look the same, and the panel still reacts at once to what is aimed at it
(keys, clicks, hovering: input through the X server with xdotool), shows values that change without
input within its refresh period, keeps its tooltips, and survives a resize and a minimised window."""

from __future__ import annotations

import math
import time

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui

from app.gl.panel_image import clamp_box, power_of_two
from app.model.picking import project
from app.model.scene import Scene, load_scene
from app.ui.panel import PANEL_WIDTH
from app.ui.viewer import SETTLE_SECONDS
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_first_minutes_window import SCENE_SPOT, ItemRects, XInput
from tests.test_viewer_redraw_window import run_until_idle
from tests.test_viewer_window import SIZE, TALL

pytestmark = pytest.mark.window

#: The panel window's right edge (it starts 10 window pixels from the left).
PANEL_RIGHT = 10 + PANEL_WIDTH


@pytest.fixture
def room() -> Scene:
    """The bundled room, panel shown, immediate mode forced (no render-path measurement changes the panel)."""
    return load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1], render="immediate")


def frozen(viewer, monkeypatch, period: float = math.inf):
    """The viewer with its frame statistics frozen (the panel's readouts stay as they are) and the
    panel's refresh period set; after the error of the level is known and the viewer idle."""
    run_until_idle(viewer)
    monkeypatch.setattr(viewer.stats, "record", lambda phases: None)
    viewer._refresh.period = period
    return viewer


def built_then_reused(viewer) -> tuple[np.ndarray, np.ndarray]:
    """A frame that builds the panel (after an event aimed at it and its settle frames), then one that reuses it."""
    viewer.on_panel_event()
    for _ in range(viewer._refresh.settle_frames - 1):
        viewer.step()
    built = viewer.screenshot()
    assert viewer.panel_built
    count = imgui.get_frame_count()
    reused = viewer.screenshot()
    assert not viewer.panel_built and imgui.get_frame_count() == count  # imgui did not run
    return built, reused


def panel_of(image: np.ndarray) -> np.ndarray:
    return image[:, :PANEL_RIGHT]


def at_rest(open_viewer, room, monkeypatch, *recorded: str):
    """A frozen viewer with X input, the mouse over the scene, the panel reused: (viewer, input,
    the rectangles of the `recorded` imgui items, the frame); every section of the panel in view."""
    rects = ItemRects(monkeypatch, *recorded)
    viewer = frozen(open_viewer(room, TALL), monkeypatch)
    x = XInput(viewer)
    x.move(*SCENE_SPOT)
    _, before = built_then_reused(viewer)
    return viewer, x, rects, before


def settled(viewer) -> np.ndarray:
    """The frame once the builds owed to the last event are done: the panel's image reused."""
    for _ in range(viewer._refresh.settle_frames):
        viewer.step()
    frame = viewer.screenshot()
    assert not viewer.panel_built
    return frame


def test_a_frame_showing_the_panels_image_is_pixel_identical_to_the_frame_that_built_it(open_viewer, room, monkeypatch):
    viewer = frozen(open_viewer(room, SIZE), monkeypatch)
    built, reused = built_then_reused(viewer)
    np.testing.assert_array_equal(reused, built)
    assert panel_of(built).std() > 10  # the panel is there: text and widgets, not a blank
    for _ in range(3):  # and it stays so
        np.testing.assert_array_equal(viewer.screenshot(), built)


def label_white(image: np.ndarray, scene: Scene, index: int) -> int:
    """White pixels where light `index`'s number is drawn (right of and above its marker)."""
    x, y, _ = project(scene.camera, np.array(scene.lights[index].position), SIZE[0], SIZE[1])
    x0, y0 = round(x + 11), round(y - 20)
    return int((image[y0 : y0 + 14, x0 : x0 + 9] >= 250).all(axis=2).sum())


def test_the_light_numbers_follow_a_moving_light_on_frames_that_reuse_the_panel(open_viewer, room, monkeypatch):
    viewer = frozen(open_viewer(room, SIZE), monkeypatch)
    before, _ = built_then_reused(viewer)
    assert label_white(before, room, 1) > 5  # the blue light's "2"
    light = room.lights[1]
    room.move_light(1, np.array(light.position) + np.array([-1.0, 0.0, 0.5]))  # no input: the panel is reused
    moved = viewer.screenshot()
    assert not viewer.panel_built
    np.testing.assert_array_equal(panel_of(moved), panel_of(before))
    assert label_white(moved, room, 1) > 5 and label_white(before, room, 1) == 0  # its number went with it


def test_a_key_that_changes_what_the_panel_shows_is_in_the_panel_on_that_very_frame(open_viewer, room, monkeypatch):
    viewer, x, _, before = at_rest(open_viewer, room, monkeypatch)
    x.run("key", "e", frames=0)  # the heat map's key: its checkbox in the panel is ticked
    after = viewer.screenshot()
    assert room.show_error and viewer.panel_built
    assert (panel_of(after) != panel_of(before)).any()


def test_a_click_on_a_panel_checkbox_shows_at_once_and_stays_when_the_panel_is_reused(open_viewer, room, monkeypatch):
    viewer, x, rects, before = at_rest(open_viewer, room, monkeypatch, "checkbox")
    label = "hide faces seen from behind"
    x.move(*rects.center(label))
    x.run("click", 1, frames=0)
    changed_at = None
    for k in range(viewer._refresh.settle_frames + 1):  # imgui takes the press, then the release, then shows it
        viewer.step()
        assert viewer.panel_built  # the cursor is over the panel: every frame builds it
        if changed_at is None and not room.cull_back_faces:
            changed_at = k
    assert changed_at is not None and changed_at <= 2
    x.move(*SCENE_SPOT)  # off the panel: it is built once more without the hover, then reused
    reused = settled(viewer)
    assert (panel_of(reused) != panel_of(before)).any()
    x0, y0, x1, y1 = (round(v) for v in rects.rects[label])
    tick = (reused[y0:y1, x0:x1] != before[y0:y1, x0:x1]).any(axis=2)
    assert tick.sum() > 10  # the checkbox lost its tick


def test_a_value_that_changes_without_input_is_in_the_panel_within_its_refresh_period(open_viewer, room, monkeypatch):
    period = 2.0
    viewer = frozen(open_viewer(room, SIZE), monkeypatch, period)
    _, before = built_then_reused(viewer)
    built_at = time.monotonic()
    time.sleep(SETTLE_SECONDS + 0.1)  # the frames drawn after an event are over
    room.set_ambient((0.5, 0.05, 0.05))  # the ambient fields of the panel change: no input
    viewer.step()
    if time.monotonic() - built_at < period:  # inside the period: the old image
        assert not viewer.panel_built
    count = viewer.frame_count
    viewer.run(period + 1.0)  # nothing else happens: the loop draws the refresh when it is due
    assert viewer.frame_count > count and viewer.panel_built
    after = viewer.screenshot()
    assert (panel_of(after) != panel_of(before)).any()


def test_hovering_a_widget_builds_the_panel_every_frame_and_shows_its_tooltip_over_the_scene(
    open_viewer, room, monkeypatch
):
    viewer, x, rects, before = at_rest(open_viewer, room, monkeypatch, "checkbox")
    x.move(*rects.center("heat map of the error (E)"))
    deadline = time.monotonic() + 1.5  # imgui shows a tooltip once the mouse has rested ~0.5 s
    while time.monotonic() < deadline:
        frame = viewer.screenshot()
        assert viewer.panel_built
    tooltip = (frame != before).any(axis=2)[:, PANEL_RIGHT:]
    assert tooltip.sum() > 200  # the tooltip's box and text reach over the scene
    x.move(*SCENE_SPOT)
    np.testing.assert_array_equal(settled(viewer), before)  # gone, and the panel reused again


def test_an_open_combo_list_is_drawn_on_every_frame_and_once_closed_the_panel_is_reused_as_before(
    open_viewer, room, monkeypatch
):
    viewer, x, rects, before = at_rest(open_viewer, room, monkeypatch, "begin_combo")
    x.click(*rects.center("level (T)"))
    x.move(*SCENE_SPOT)  # the list stays open with the mouse elsewhere
    for _ in range(5):
        frame = viewer.screenshot()
        assert viewer.panel_built and viewer.controls.panel.popup_open
        assert (panel_of(frame) != panel_of(before)).any(axis=2).sum() > 200  # the list of levels
    x.key("Escape")
    assert not viewer.controls.panel.popup_open and not viewer.controls.quit_requested
    np.testing.assert_array_equal(settled(viewer), before)


def test_after_a_resize_the_panel_is_built_for_the_new_size_then_reused_identically(open_viewer, room, monkeypatch):
    viewer = frozen(open_viewer(room, SIZE), monkeypatch)
    built_then_reused(viewer)
    glfw.set_window_size(viewer.window, 900, 560)
    deadline = time.monotonic() + 5.0
    while viewer.controls.window_size != (900, 560):
        assert time.monotonic() < deadline, "the window was not resized"
        viewer.step()
    built, reused = built_then_reused(viewer)
    assert built.shape == (560, 900, 3)
    np.testing.assert_array_equal(reused, built)


def test_a_minimised_window_draws_nothing_and_the_panel_comes_back_as_it_was(open_viewer, room, monkeypatch):
    viewer = frozen(open_viewer(room, SIZE), monkeypatch)
    built, _ = built_then_reused(viewer)
    with monkeypatch.context() as m:  # what glfw reports for a minimised window
        m.setattr(glfw, "get_framebuffer_size", lambda _w: (0, 0))
        m.setattr(glfw, "get_window_size", lambda _w: (0, 0))
        assert viewer.screenshot().shape == (0, 0, 3)
        viewer.step()
    again, reused = built_then_reused(viewer)
    np.testing.assert_array_equal(again, built)
    np.testing.assert_array_equal(reused, built)


def test_the_texture_holding_the_panel_has_power_of_two_sides_and_the_box_is_cut_to_the_framebuffer():
    assert [power_of_two(n) for n in (1, 2, 3, 380, 700, 1024, 1025)] == [1, 2, 4, 512, 1024, 1024, 2048]
    assert clamp_box((10, 10, 380, 700), (1280, 720)) == (10, 10, 380, 700)
    assert clamp_box((-20, 600, 380, 700), (1280, 720)) == (0, 600, 360, 120)
    assert clamp_box((1300, 10, 380, 700), (1280, 720)) is None
