"""The viewer at framebuffer scale 2 (Retina, scaled Wayland: two framebuffer pixels per window unit).

Xvfb has no such display, so the scale is injected where every part of the viewer and imgui-bundle's
backend reads it: glfw.get_window_size answers half the real framebuffer, which stays 1280x720.
Cursor events are then in window units (640x360), as glfw reports them on such displays. Picking,
dragging, the markers and their labels, the panel and the screenshot must agree with that.
"""

from __future__ import annotations

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui

from app.gl.markers import MARKER_PIXELS
from app.model.scene import load_scene
from app.ui.panel import PANEL_WIDTH
from tests.builders import DEFAULT_SCENE
from tests.viewer_run import marker

pytestmark = pytest.mark.window

FRAMEBUFFER = (1280, 720)
SCALE = 2
#: The selected marker's ring color (`app.gl.markers._SELECTED`) and white label text, as 8-bit RGB.
RING = (255, 217, 51)
WHITE = (255, 255, 255)


@pytest.fixture
def hidpi(monkeypatch):
    """glfw.get_window_size reporting half of each window's framebuffer."""
    real_framebuffer_size = glfw.get_framebuffer_size
    monkeypatch.setattr(
        glfw, "get_window_size", lambda window: tuple(v // SCALE for v in real_framebuffer_size(window))
    )


@pytest.fixture
def viewer(hidpi, open_viewer):
    scene = load_scene(DEFAULT_SCENE, aspect=FRAMEBUFFER[0] / FRAMEBUFFER[1])
    scene.show_panel = False
    return open_viewer(scene, FRAMEBUFFER)


def frame(viewer, frames: int = 3) -> np.ndarray:
    for _ in range(frames - 1):
        viewer.step()
    return viewer.screenshot().astype(int)


def where(image: np.ndarray, color: tuple[int, int, int], tolerance: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """(xs, ys) of the pixels within `tolerance` of `color` in every channel."""
    ys, xs = np.nonzero((np.abs(image - color) <= tolerance).all(axis=2))
    return xs, ys


def test_the_screenshot_is_the_whole_framebuffer_and_imgui_gets_window_units_and_the_scale(viewer):
    assert frame(viewer).shape == (FRAMEBUFFER[1], FRAMEBUFFER[0], 3)
    io = imgui.get_io()
    assert tuple(io.display_size) == (FRAMEBUFFER[0] / SCALE, FRAMEBUFFER[1] / SCALE)
    assert tuple(io.display_framebuffer_scale) == (SCALE, SCALE)
    assert viewer.controls.window_size == (FRAMEBUFFER[0] // SCALE, FRAMEBUFFER[1] // SCALE)


def test_the_selected_marker_is_drawn_twice_as_large_where_picking_looks_for_it(viewer):
    x, y = marker(viewer, 0)  # window units
    xs, ys = where(frame(viewer), RING)
    assert len(xs) > 50
    assert np.mean(xs) == pytest.approx(SCALE * x, abs=1.5) and np.mean(ys) == pytest.approx(SCALE * y, abs=1.5)
    ring = SCALE * (2 * MARKER_PIXELS + 8)  # the selected ring's diameter, in framebuffer pixels
    assert xs.max() - xs.min() + 1 == pytest.approx(ring, abs=3)
    assert ys.max() - ys.min() + 1 == pytest.approx(ring, abs=3)


def test_a_press_on_the_marker_in_window_units_drags_the_light_and_its_marker_follows_the_cursor(viewer):
    viewer.scene.select(1)  # light 1 is picked by the press, not already selected
    start = marker(viewer, 0)
    before = viewer.scene.lights[0].position
    frame(viewer, 2)
    viewer.on_cursor(*start)
    viewer.step()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    end = (start[0] + 40.0, start[1] + 20.0)
    for k in range(1, 9):
        viewer.on_cursor(start[0] + 40.0 * k / 8, start[1] + 20.0 * k / 8)
        viewer.step()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    assert viewer.scene.selected == 0 and viewer.scene.lights[0].position != before
    assert marker(viewer, 0) == pytest.approx(end, abs=0.5)
    xs, ys = where(frame(viewer), RING)
    assert np.mean(xs) == pytest.approx(SCALE * end[0], abs=1.5) and np.mean(ys) == pytest.approx(
        SCALE * end[1], abs=1.5
    )


def test_marker_labels_are_drawn_beside_their_markers_in_framebuffer_pixels(viewer):
    image = frame(viewer)
    for index in range(len(viewer.scene.lights)):
        x, y = marker(viewer, index)
        left, top = SCALE * (x + 11), SCALE * (y - 20)  # where app.ui.panel.draw_marker_labels puts the digit
        box = image[round(top) : round(top) + SCALE * 14, round(left) : round(left) + SCALE * 8]
        assert len(where(box, WHITE, 10)[0]) >= 10, index  # the digit, twice as large


def test_the_panel_covers_its_width_in_window_units_doubled(viewer):
    hidden = frame(viewer)
    viewer.scene.show_panel = True
    shown = frame(viewer)
    xs = np.nonzero((shown != hidden).any(axis=2).any(axis=0))[0]
    assert xs.min() == pytest.approx(SCALE * 10, abs=2)  # the panel starts 10 window units from the left
    assert xs.max() == pytest.approx(SCALE * (10 + PANEL_WIDTH) - 1, abs=2)
