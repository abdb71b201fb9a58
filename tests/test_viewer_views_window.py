"""Windowed tests of the viewer's view modes (vertex, exact, split, difference), checked on its screenshots.

The bundled room lit only by a small light in front of the middle of its back wall:
vertex lighting misses that light's pool on the wall's one big quad, the exact
per-pixel view shows it. Fail, never skip, without a display.
"""

from __future__ import annotations

from dataclasses import replace

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui
from PIL import Image

import app.ui.panel
from app.gl.capabilities import Features, current_features
from app.main import main
from app.model.heatmap import COLD, DIFFERENCE_TOP, HOT
from app.model.scene import Scene
from app.ui.panel import PANEL_WIDTH
from tests import test_viewer_tradeoff_window
from tests.test_viewer_tradeoff_window import WALL_Z
from tests.test_viewer_window import SIZE, TALL, drag, on_screen, patch, render

pytestmark = pytest.mark.window

#: The middle of the back wall, in the small light's pool; a floor corner no light reaches.
WALL_MIDDLE = np.array([0.0, 2.0, WALL_Z])
DARK_FLOOR = np.array([-3.1, 0.0, 2.85])
#: Columns this close to the divider hold its line and grip (drawn over both halves).
DIVIDER_BAND = 6
#: The room lit only by the small light in front of the middle of its back wall, no panel (a fixture).
wall_scene = test_viewer_tradeoff_window.wall_scene


def views(viewer, scene: Scene) -> dict[str, np.ndarray]:
    """The frame in each view mode, from the same camera."""
    shots = {}
    for mode in ("vertex", "exact", "difference"):
        scene.set_view_mode(mode)
        shots[mode] = render(viewer)
    return shots


def test_the_exact_view_lights_the_middle_of_the_big_wall_quad_where_the_vertex_view_misses_it(open_viewer, wall_scene):
    viewer = open_viewer(wall_scene, SIZE)
    shots = views(viewer, wall_scene)
    at = on_screen(wall_scene, WALL_MIDDLE)
    assert (patch(shots["exact"], *at) - patch(shots["vertex"], *at)).min() > 60
    floor = on_screen(wall_scene, DARK_FLOOR)  # ambient only in both: the same pixels
    assert np.abs(patch(shots["exact"], *floor) - patch(shots["vertex"], *floor)).max() <= 1


def test_the_difference_view_is_dark_where_the_views_agree_and_hot_where_the_vertex_view_misses_the_pool(
    open_viewer, wall_scene
):
    viewer = open_viewer(wall_scene, SIZE)
    difference = views(viewer, wall_scene)["difference"]
    np.testing.assert_allclose(patch(difference, *on_screen(wall_scene, DARK_FLOOR)), np.array(COLD) * 255, atol=1)
    # the gap there is over DIFFERENCE_TOP: HOT
    assert DIFFERENCE_TOP < 0.4
    np.testing.assert_allclose(patch(difference, *on_screen(wall_scene, WALL_MIDDLE)), np.array(HOT) * 255, atol=3)


def test_a_left_drag_on_the_divider_moves_it_without_orbiting_and_the_halves_show_vertex_and_exact(
    open_viewer, wall_scene
):
    viewer = open_viewer(wall_scene, SIZE)
    shots = views(viewer, wall_scene)
    wall_scene.set_view_mode("split")
    render(viewer)
    eye = wall_scene.camera.eye()
    x = on_screen(wall_scene, WALL_MIDDLE)[0]
    start = wall_scene.split * SIZE[0]
    assert start < x - 50  # the wall's pool starts right of the divider: shown exact
    drag(viewer, (start + 3, 100.0), (x + 80 - start - 3, 0.0))
    np.testing.assert_array_equal(wall_scene.camera.eye(), eye)  # the divider moved, the camera did not
    divider = round(wall_scene.split * SIZE[0])
    assert divider == pytest.approx(x + 80, abs=1)
    split = render(viewer)
    left, right = slice(0, divider - DIVIDER_BAND), slice(divider + DIVIDER_BAND, SIZE[0])
    np.testing.assert_array_equal(split[:, left], shots["vertex"][:, left])
    np.testing.assert_array_equal(split[:, right], shots["exact"][:, right])
    middle = on_screen(wall_scene, WALL_MIDDLE)  # now left of the divider: the vertex view's ambient, not the pool
    assert (patch(shots["exact"], *middle) - patch(split, *middle)).min() > 60
    assert (split[100:-100, divider] > 200).all()  # the divider's line, bright over the dark wall

    drag(viewer, (SIZE[0] / 2, 100.0), (40.0, 0.0))  # away from the divider: an orbit
    assert not np.array_equal(wall_scene.camera.eye(), eye)
    assert round(wall_scene.split * SIZE[0]) == divider


def test_the_divider_keeps_its_place_in_the_window_when_the_window_is_resized(open_viewer, wall_scene):
    viewer = open_viewer(wall_scene, SIZE)
    wall_scene.set_view_mode("split")
    wall_scene.set_split(0.7)
    render(viewer)
    glfw.set_window_size(viewer.window, 1000, 600)
    for _ in range(20):
        if glfw.get_window_size(viewer.window) == (1000, 600):
            break
        glfw.wait_events_timeout(0.05)
    shot = render(viewer)
    assert shot.shape[:2] == (600, 1000)
    assert wall_scene.split == 0.7 and viewer.controls.divider_x == pytest.approx(700)
    assert (shot[100:-100, 700] > 200).all()


def test_v_and_shift_v_cycle_the_view_modes(open_viewer, wall_scene):
    viewer = open_viewer(wall_scene, SIZE)
    shots = views(viewer, wall_scene)
    wall_scene.set_view_mode("vertex")
    render(viewer)
    seen = []
    for _ in range(4):
        viewer.on_char(ord("v"))
        seen.append(wall_scene.view_mode)
    assert seen == ["exact", "split", "difference", "vertex"]
    viewer.on_char(ord("V"))
    assert wall_scene.view_mode == "difference"
    np.testing.assert_array_equal(render(viewer), shots["difference"])


def test_the_panels_view_section_switches_the_mode(open_viewer, wall_scene, monkeypatch):
    wall_scene.show_panel = True
    viewer = open_viewer(wall_scene, TALL)  # the View section in view
    buttons: dict[str, tuple[float, float]] = {}
    real = imgui.radio_button

    def recording(label: str, active: bool) -> bool:  # where each radio button is drawn
        pressed = real(label, active)
        low, high = imgui.get_item_rect_min(), imgui.get_item_rect_max()
        buttons[label] = ((low.x + high.x) / 2, (low.y + high.y) / 2)
        return pressed

    monkeypatch.setattr(app.ui.panel.imgui, "radio_button", recording)
    render(viewer)
    for label, mode in (("exact per pixel", "exact"), ("difference", "difference"), ("vertex lighting", "vertex")):
        x, y = buttons[label]
        viewer.on_cursor(x, y)
        viewer.step()
        viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
        viewer.step()
        viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
        viewer.step()
        assert wall_scene.view_mode == mode


def test_without_shaders_the_per_pixel_modes_fall_back_to_vertex_lighting_and_say_why(
    open_viewer, wall_scene, monkeypatch
):
    def without_glsl() -> Features:  # what a context below OpenGL 2.0 reports: no GLSL version
        return replace(current_features(), glsl=None)

    monkeypatch.setattr("app.ui.viewer.current_features", without_glsl)
    viewer = open_viewer(wall_scene, SIZE)
    vertex = render(viewer)
    wall_scene.set_view_mode("exact")
    np.testing.assert_array_equal(render(viewer), vertex)
    assert wall_scene.view_mode == "vertex"
    assert wall_scene.notice.error and wall_scene.notice.text == viewer.features.exact_view_off
    assert viewer.features.exact_view_off.startswith("per-pixel view off: it needs OpenGL 2.0 with GLSL 1.20")


def test_view_split_on_the_command_line_starts_with_the_divider_in_the_middle_of_the_area_the_panel_leaves(
    tmp_path, capsys
):
    out = tmp_path / "split.png"
    assert main(["--view", "split", "--screenshot", str(out), "--frames", "3"]) == 0
    capsys.readouterr()
    with Image.open(out) as image:
        shot = np.asarray(image.convert("RGB")).astype(np.float64)
    margin = PANEL_WIDTH + 10  # the panel's share of the window (Controls.panel_margin)
    divider = round((SIZE[0] + margin) / 2)
    assert (shot[:100, divider] > 200).all()  # the divider's line over the background above the room
    assert (shot[:100, divider + DIVIDER_BAND] < 60).all()
