"""Headless tests of the input handling: synthetic glfw events into `Controls`, checked on the scene."""

from __future__ import annotations

import math
from dataclasses import replace

import glfw
import numpy as np
import pytest

from app.model.camera import ORBIT_RADIANS_PER_PIXEL
from app.model.picking import DRAG_REACH_RADII, project
from app.ui.controls import KEY_STEP, PICK_PIXELS, RADIUS_FACTOR, Controls, PanelState
from tests.builders import LIGHTS, SIZE


def screen(c: Controls, index: int) -> tuple[float, float, float]:
    return project(c.scene.camera, np.array(c.scene.lights[index].position), *SIZE)


def press(c: Controls, x: float, y: float, button: int = glfw.MOUSE_BUTTON_LEFT, mods: int = 0) -> None:
    c.cursor_moved(x, y)
    c.mouse_button(button, glfw.PRESS, mods)


def drag_to(c: Controls, x: float, y: float, button: int = glfw.MOUSE_BUTTON_LEFT, steps: int = 5) -> None:
    x0, y0 = c.cursor
    for k in range(1, steps + 1):
        c.cursor_moved(x0 + (x - x0) * k / steps, y0 + (y - y0) * k / steps)
    c.mouse_button(button, glfw.RELEASE, 0)


def key(c: Controls, k: int, action: int = glfw.PRESS, mods: int = 0) -> None:
    c.key(k, action, mods)


def test_dragging_a_marker_selects_the_light_and_slides_it_under_the_cursor_at_its_height(controls):
    c = controls
    x, y, _ = screen(c, 1)
    yaw = c.scene.camera.yaw
    press(c, x, y)
    assert c.scene.selected == 1
    drag_to(c, x + 120, y + 120)  # down the screen: towards the viewer, not through the floor
    nx, ny, _ = screen(c, 1)
    assert (nx, ny) == pytest.approx((x + 120, y + 120), abs=1e-6)
    assert c.scene.lights[1].position[1] == pytest.approx(LIGHTS[1].position[1], abs=1e-12)
    assert c.scene.lights[0].position == LIGHTS[0].position
    assert c.scene.camera.yaw == yaw and c.drag is None


def test_grabbing_a_marker_off_centre_does_not_make_it_jump(controls):
    c = controls
    x, y, _ = screen(c, 0)
    press(c, x + 0.6 * PICK_PIXELS, y - 0.5 * PICK_PIXELS)
    assert c.scene.selected == 0
    c.cursor_moved(*c.cursor)  # no motion: no move
    assert c.scene.lights[0].position == pytest.approx(LIGHTS[0].position, abs=1e-12)
    drag_to(c, c.cursor[0] - 30, c.cursor[1] + 10)
    # the grab offset is kept in the floor plane, so on screen it follows within perspective's change
    assert screen(c, 0)[:2] == pytest.approx((x - 30, y + 10), abs=2)
    assert c.scene.lights[0].position[1] == LIGHTS[0].position[1]


def test_in_a_nearly_horizontal_view_a_drag_moves_the_light_facing_the_camera(controls):
    c = controls
    c.scene.camera.pitch = math.radians(2.0)
    x, y, depth = screen(c, 0)
    press(c, x, y)
    drag_to(c, x - 40, y - 70)
    nx, ny, ndepth = screen(c, 0)
    assert (nx, ny) == pytest.approx((x - 40, y - 70), abs=1e-6)
    assert ndepth == pytest.approx(depth, rel=1e-9)


def test_a_drag_toward_and_above_the_horizon_stops_the_light_at_three_scene_sizes_at_its_height(controls):
    c = controls
    x, y, _ = screen(c, 0)
    press(c, x, y)
    c.cursor_moved(x, y - 20)
    held = c.scene.lights[0].position
    reach = DRAG_REACH_RADII * c.scene.camera.scene_radius
    for cursor_y in (y - 200, 0.0, -SIZE[1]):  # toward the horizon, at it, far above it
        c.cursor_moved(x, cursor_y)
        moved = np.array(c.scene.lights[0].position)
        assert np.linalg.norm(moved - c.scene.camera.scene_center) <= reach * (1 + 1e-9)
        assert moved[1] == pytest.approx(LIGHTS[0].position[1], abs=1e-12)
    assert np.linalg.norm(moved - c.scene.camera.scene_center) > 0.9 * reach  # at the bound, not left behind
    c.cursor_moved(x, y - 10)  # back in reach
    assert c.scene.lights[0].position != held and c.scene.lights[0].position[1] == LIGHTS[0].position[1]


def test_shift_drag_moves_the_light_along_the_vertical_only(controls):
    c = controls
    x, y, _ = screen(c, 0)
    press(c, x, y, mods=glfw.MOD_SHIFT)
    drag_to(c, x, y - 60)
    moved = c.scene.lights[0].position
    assert (moved[0], moved[2]) == (LIGHTS[0].position[0], LIGHTS[0].position[2])
    assert moved[1] > LIGHTS[0].position[1]
    assert screen(c, 0)[1] == pytest.approx(y - 60, abs=0.5)  # the closest point of the vertical line


def test_pressing_shift_during_a_drag_switches_to_vertical_without_a_jump(controls):
    c = controls
    x, y, _ = screen(c, 0)
    press(c, x, y)
    c.cursor_moved(x + 40, y)
    at_switch = c.scene.lights[0].position
    key(c, glfw.KEY_LEFT_SHIFT)
    assert c.scene.lights[0].position == at_switch
    c.cursor_moved(x + 40, y - 50)
    now = c.scene.lights[0].position
    assert (now[0], now[2]) == pytest.approx((at_switch[0], at_switch[2])) and now[1] > at_switch[1]
    key(c, glfw.KEY_LEFT_SHIFT, glfw.RELEASE)
    c.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    assert c.drag is None


def test_left_drag_on_empty_space_orbits_and_leaves_the_lights(controls):
    c = controls
    yaw, pitch = c.scene.camera.yaw, c.scene.camera.pitch
    press(c, 5, 5)
    drag_to(c, 45, 25)
    assert c.scene.camera.yaw == pytest.approx(yaw - 40 * ORBIT_RADIANS_PER_PIXEL)
    assert c.scene.camera.pitch == pytest.approx(pitch + 20 * ORBIT_RADIANS_PER_PIXEL)
    assert c.scene.lights == LIGHTS and c.scene.selected == 0


@pytest.mark.parametrize("button", [glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_MIDDLE])
def test_right_or_middle_drag_pans_the_target_with_the_cursor(controls, button):
    c = controls
    camera = c.scene.camera
    target = camera.target.copy()
    press(c, 400, 300, button)
    drag_to(c, 460, 300, button)
    pixel = camera.pixel_size(camera.distance, SIZE[1])
    assert camera.target - target == pytest.approx(-60 * pixel * camera.right())


def test_wheel_zooms_in_and_out(controls):
    c = controls
    d = c.scene.camera.distance
    c.scroll(0, 2)
    assert c.scene.camera.distance < d
    c.scroll(0, -2)
    assert c.scene.camera.distance == pytest.approx(d)


def test_input_the_panel_uses_does_not_reach_the_scene(controls):
    c = controls
    x, y, _ = screen(c, 1)
    yaw, distance = c.scene.camera.yaw, c.scene.camera.distance
    c.panel = PanelState(wants_mouse=True, wants_keyboard=True)
    press(c, x, y)
    drag_to(c, x + 50, y)
    c.scroll(0, 3)
    c.char(ord("2"))
    key(c, glfw.KEY_DELETE)
    assert c.scene.selected == 0 and c.scene.lights == LIGHTS
    assert (c.scene.camera.yaw, c.scene.camera.distance) == (yaw, distance)


def test_a_drag_begun_in_the_scene_continues_over_the_panel_and_ends_on_release(controls):
    c = controls
    x, y, _ = screen(c, 0)
    press(c, x, y)
    c.panel = PanelState(wants_mouse=True)  # the cursor went over the panel
    drag_to(c, x + 30, y)
    assert screen(c, 0)[0] == pytest.approx(x + 30, abs=1e-6) and c.drag is None


def test_number_keys_and_tab_select(controls):
    c = controls
    c.char(ord("2"))
    assert c.scene.selected == 1
    c.char(ord("9"))  # no light 9
    assert c.scene.selected == 1
    key(c, glfw.KEY_TAB)
    assert c.scene.selected == 0
    key(c, glfw.KEY_TAB, mods=glfw.MOD_SHIFT)
    assert c.scene.selected == 1


def test_arrow_keys_move_the_light_horizontally_relative_to_the_view(controls):
    c = controls
    camera, step = c.scene.camera, KEY_STEP * c.scene.size
    start = np.array(c.scene.lights[0].position)
    key(c, glfw.KEY_RIGHT)
    assert np.array(c.scene.lights[0].position) - start == pytest.approx(step * camera.right())
    key(c, glfw.KEY_LEFT)
    key(c, glfw.KEY_UP)
    moved = np.array(c.scene.lights[0].position) - start
    ahead = camera.forward() * [1, 0, 1]
    assert moved[1] == 0 and np.linalg.norm(moved) == pytest.approx(step)
    assert moved @ ahead == pytest.approx(step * np.linalg.norm(ahead))
    key(c, glfw.KEY_DOWN, glfw.REPEAT)  # held keys repeat
    assert np.array(c.scene.lights[0].position) == pytest.approx(start)


def test_page_keys_move_the_light_up_and_down(controls):
    c = controls
    step = KEY_STEP * c.scene.size
    key(c, glfw.KEY_PAGE_UP)
    key(c, glfw.KEY_PAGE_UP, glfw.REPEAT)
    assert c.scene.lights[0].position[1] == pytest.approx(LIGHTS[0].position[1] + 2 * step)
    key(c, glfw.KEY_PAGE_DOWN)
    assert c.scene.lights[0].position[1] == pytest.approx(LIGHTS[0].position[1] + step)


def test_plus_minus_scale_the_radius_and_space_toggles_once_per_press(controls):
    c = controls
    c.char(ord("+"))
    assert c.scene.lights[0].radius == pytest.approx(LIGHTS[0].radius * RADIUS_FACTOR)
    c.char(ord("-"))
    c.char(ord("-"))
    assert c.scene.lights[0].radius == pytest.approx(LIGHTS[0].radius / RADIUS_FACTOR)
    key(c, glfw.KEY_SPACE)
    key(c, glfw.KEY_SPACE, glfw.REPEAT)
    assert c.scene.lights[0].enabled is False


def test_n_adds_a_light_at_the_view_target_and_delete_removes_it(controls):
    c = controls
    c.char(ord("N"))
    assert len(c.scene.lights) == 3 and c.scene.selected == 2
    assert c.scene.lights[2].position == pytest.approx(tuple(c.scene.camera.target))
    key(c, glfw.KEY_DELETE)
    assert c.scene.lights == LIGHTS


def test_f_frames_r_resets_h_hides_p_and_ctrl_q_raise_requests(controls):
    c = controls
    camera = c.scene.camera
    home = (camera.yaw, camera.pitch, camera.distance)
    press(c, 10, 10)
    drag_to(c, 90, 50)
    c.scroll(0, 4)
    c.char(ord("r"))
    assert (camera.yaw, camera.pitch, camera.distance) == pytest.approx(home)
    camera.pan(200, 0, SIZE[1])
    c.char(ord("f"))
    lo, hi = c.scene.mesh.bounds
    assert camera.target == pytest.approx((lo + hi) / 2)
    c.char(ord("h"))
    assert c.scene.show_panel is False
    c.char(ord("p"))
    key(c, glfw.KEY_Q, mods=glfw.MOD_CONTROL)
    assert c.screenshot_requested and c.quit_requested


def test_a_zero_size_window_ignores_clicks_drags_and_framing(controls):
    c = controls
    c.window_size = (0, 0)
    camera = c.scene.camera
    target, yaw = camera.target.copy(), camera.yaw
    for button in (glfw.MOUSE_BUTTON_LEFT, glfw.MOUSE_BUTTON_RIGHT):
        press(c, 0, 0, button)
        drag_to(c, 30, 30, button)
    c.char(ord("f"))
    assert c.scene.lights == LIGHTS
    assert camera.target == pytest.approx(target) and camera.yaw == yaw
    assert math.isfinite(camera.distance) and c.drag is None


def test_deleting_the_dragged_light_ends_its_drag_without_orbiting(controls):
    c = controls
    x, y, _ = screen(c, 1)
    yaw = c.scene.camera.yaw
    press(c, x, y)
    key(c, glfw.KEY_DELETE)
    c.cursor_moved(x + 20, y)
    assert c.drag is None
    c.cursor_moved(x + 40, y)
    c.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    assert c.scene.lights == LIGHTS[:1] and c.scene.camera.yaw == yaw


def test_a_light_edited_elsewhere_during_its_drag_is_left_as_edited(controls):
    c = controls
    x, y, _ = screen(c, 0)
    press(c, x, y)
    c.cursor_moved(x + 10, y)
    c.scene.move_light(0, np.array([2.0, 2.0, 2.0]))  # e.g. typed into the panel
    c.cursor_moved(x + 30, y)
    assert c.scene.lights[0].position == (2.0, 2.0, 2.0) and c.drag is None


def test_framing_centres_the_mesh_in_the_part_of_the_window_the_panel_leaves_free(controls):
    c = controls
    c.panel_margin = 300.0
    c.frame_scene(home=True)
    lo, hi = c.scene.mesh.bounds
    center = (lo + hi) / 2
    x, y, _ = project(c.scene.camera, center, *SIZE)
    assert (x, y) == pytest.approx(((SIZE[0] + 300) / 2, SIZE[1] / 2))
    c.scene.camera.orbit(50, 20)
    c.char(ord("r"))  # reset returns to the framed view
    assert project(c.scene.camera, center, *SIZE)[:2] == pytest.approx((x, y))
    c.char(ord("h"))
    c.char(ord("f"))  # panel hidden: centred in the whole window
    assert project(c.scene.camera, center, *SIZE)[:2] == pytest.approx((SIZE[0] / 2, SIZE[1] / 2))


def test_r_after_f_returns_to_the_startup_view_not_to_the_framed_one(controls):
    c = controls
    c.frame_scene(home=True)  # the viewer's first view
    camera = c.scene.camera
    startup = (camera.target.copy(), camera.distance, camera.yaw, camera.pitch)
    press(c, 10, 10)
    drag_to(c, 150, 60)  # orbit to another direction
    c.char(ord("f"))
    framed = (camera.target.copy(), camera.distance, camera.yaw, camera.pitch)
    assert framed[2] != startup[2]
    c.scroll(0, 3)
    c.char(ord("r"))
    np.testing.assert_array_equal(camera.target, startup[0])
    assert (camera.distance, camera.yaw, camera.pitch) == startup[1:]


def test_a_press_or_wheel_where_the_panel_is_never_reaches_the_scene_whatever_imgui_saw_last(controls):
    c = controls
    c.panel = PanelState(rect=(0.0, 0.0, 300.0, 600.0))
    distance, yaw = c.scene.camera.distance, c.scene.camera.yaw
    c.cursor_moved(150, 300)  # onto the panel: imgui has not seen this position yet
    c.scroll(0, 2)
    press(c, 150, 300)
    drag_to(c, 250, 300)
    assert (c.scene.camera.distance, c.scene.camera.yaw) == (distance, yaw)
    c.cursor_moved(500, 300)
    c.scroll(0, 2)
    assert c.scene.camera.distance < distance


def test_esc_closes_an_open_popup_and_never_quits_ctrl_q_quits_and_q_alone_does_nothing(controls):
    c = controls
    c.panel = replace(c.panel, popup_open=True)
    key(c, glfw.KEY_ESCAPE)
    assert c.close_popups_requested and not c.quit_requested
    c.panel = replace(c.panel, popup_open=False)
    c.close_popups_requested = False
    for panel in (PanelState(), PanelState(wants_keyboard=True)):  # over the scene, or ending a field's edit
        c.panel = panel
        key(c, glfw.KEY_ESCAPE)
        assert not c.quit_requested and not c.close_popups_requested
    c.panel = PanelState()
    key(c, glfw.KEY_Q)
    assert not c.quit_requested
    key(c, glfw.KEY_Q, mods=glfw.MOD_CONTROL)
    assert c.quit_requested


def test_a_resize_keeps_the_framed_model_in_the_middle_of_the_part_the_panel_leaves_free(controls):
    c = controls
    c.panel_margin = 300.0
    c.frame_scene(home=True)
    lo, hi = c.scene.mesh.bounds
    for size in ((1200, 600), (500, 400), (800, 600)):
        c.new_frame(size)
        x, y, _ = project(c.scene.camera, (lo + hi) / 2, *size)
        assert (x, y) == pytest.approx(((size[0] + 300) / 2, size[1] / 2))


def test_a_slider_held_in_the_panel_is_one_undo_step_however_many_values_it_gave(controls):
    c, scene = controls, controls.scene
    c.set_panel(PanelState(wants_mouse=True))  # the radius slider taken
    for radius in (2.5, 3.0, 3.5, 4.0):
        scene.update_light(0, radius=radius)
    c.set_panel(PanelState())  # let go
    scene.update_light(0, radius=5.0)  # a second gesture
    c.set_panel(PanelState(wants_mouse=True))
    c.set_panel(PanelState())
    key(c, glfw.KEY_Z, mods=glfw.MOD_CONTROL)
    assert scene.lights[0].radius == 4.0
    key(c, glfw.KEY_Z, mods=glfw.MOD_CONTROL)
    assert scene.lights[0] == LIGHTS[0]
