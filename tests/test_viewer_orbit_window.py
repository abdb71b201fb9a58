"""The viewer's second round in the real window (issue 22): the orbit about the model beside the
panel, the wheel toward the cursor, a drag toward the horizon, the F1 help and closing with unsaved
lights. Input goes through the viewer's glfw callbacks; checked on the scene and on screenshots."""

from __future__ import annotations

import glfw
import numpy as np
import pytest

from app.gl.gl_view import BACKGROUND
from app.gl.markers import display_color
from app.model.autosave import autosave_path, restore_unsaved
from app.model.picking import DRAG_REACH_RADII, project, ray_from_pixel
from app.model.scene import load_scene
from app.ui.panel import PANEL_WIDTH
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_window import SIZE, drag, render

pytestmark = pytest.mark.window


@pytest.fixture
def room():
    """The bundled room with its lights and the panel shown, as a user first meets it."""
    return load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])


def center_of(scene) -> np.ndarray:
    lo, hi = scene.mesh.bounds
    return lo / 2 + hi / 2


def corners(scene) -> np.ndarray:
    lo, hi = scene.mesh.bounds
    return np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def test_a_300_pixel_orbit_turns_the_room_about_its_centre_beside_the_panel_and_n_adds_a_light_there(open_viewer, room):
    viewer = open_viewer(room, SIZE)
    middle = ((SIZE[0] + PANEL_WIDTH + 10) / 2, SIZE[1] / 2)  # the middle of the part the panel leaves free
    assert project(room.camera, center_of(room), *SIZE)[:2] == pytest.approx(middle, abs=1e-6)
    drag(viewer, (SIZE[0] - 150, SIZE[1] - 100), (-300.0, 0.0))  # on the floor, clear of the markers
    assert room.camera.yaw != pytest.approx(0.5235987755982988)  # it orbited
    assert project(room.camera, center_of(room), *SIZE)[:2] == pytest.approx(middle, abs=1e-6)
    image = render(viewer)
    seen = [project(room.camera, p, *SIZE) for p in corners(room)]
    floor_corners = [at for at, p in zip(seen, corners(room), strict=True) if p[1] == room.mesh.bounds[0][1]]
    assert min(at[0] for at in floor_corners) > PANEL_WIDTH * 0.6  # the room kept beside the panel
    at = project(room.camera, center_of(room) * np.array([1, 0, 1]) + room.mesh.bounds[0] * np.array([0, 1, 0]), *SIZE)
    assert np.abs(image[round(at[1]), round(at[0])] - np.array(BACKGROUND) * 255).max() > 20  # the floor drawn there
    viewer.on_char(ord("n"))
    render(viewer)
    assert room.lights[-1].position == pytest.approx(tuple(center_of(room)))


def test_ctrl_drag_orbits_about_the_surface_point_under_the_cursor_which_stays_under_it(open_viewer, room):
    viewer = open_viewer(room, SIZE)
    floor_point = center_of(room) * np.array([1, 0, 1]) + np.array([1.5, room.mesh.bounds[0][1], 2.0])
    start = project(room.camera, floor_point, *SIZE)[:2]
    drag(viewer, start, (-200.0, 40.0), mods=glfw.MOD_CONTROL)
    assert room.camera.yaw != pytest.approx(0.5235987755982988)  # it orbited
    assert project(room.camera, floor_point, *SIZE)[:2] == pytest.approx(start, abs=0.5)


def test_the_wheel_zooms_toward_the_cursor_keeping_the_point_under_it(open_viewer, room):
    viewer = open_viewer(room, SIZE)
    render(viewer)  # the window's own events first (X reports the real pointer when it maps it)
    cursor = (SIZE[0] - 250.0, 200.0)
    camera = room.camera
    origin, direction = ray_from_pixel(camera, *cursor, *SIZE)
    under = origin + camera.distance / float(direction @ camera.forward()) * direction  # at the target's depth
    distance = camera.distance
    viewer.on_cursor(*cursor)
    for _ in range(3):
        viewer.on_scroll(0.0, 1.0)
        viewer.step()
    assert camera.distance < distance
    assert project(camera, under, *SIZE)[:2] == pytest.approx(cursor, abs=1e-6)


def test_dragging_a_light_toward_the_horizon_stops_it_within_three_scene_sizes_with_its_drop_line(open_viewer, room):
    room.show_panel = False
    viewer = open_viewer(room, SIZE)
    red = room.lights[0]
    x, y, _ = project(room.camera, np.array(red.position), *SIZE)
    drag(viewer, (x, y), (0.0, -y + 5.0), steps=20)  # up the screen to the window's top, past the horizon
    image = render(viewer)
    moved = np.array(room.lights[0].position)
    reach = DRAG_REACH_RADII * room.camera.scene_radius
    assert np.linalg.norm(moved - room.camera.scene_center) <= reach * (1 + 1e-9)
    assert np.linalg.norm(moved - np.array(red.position)) > 1.0  # it did move, toward the horizon
    assert moved[1] == pytest.approx(red.position[1])
    foot = np.array([moved[0], room.mesh.bounds[0][1], moved[2]])
    color = np.array(display_color(red.color)) * 255
    at = project(room.camera, moved + 0.5 * (foot - moved), *SIZE)
    window = image[round(at[1]) - 3 : round(at[1]) + 4, round(at[0]) - 3 : round(at[0]) + 4]
    assert (np.abs(window - color).max(axis=2) <= 4).any()  # the drop line's middle


def test_f1_shows_the_controls_table_over_the_scene_and_f1_again_hides_it(open_viewer, room):
    viewer = open_viewer(room, SIZE)
    before = render(viewer)
    viewer.on_key(glfw.KEY_F1, 0, glfw.PRESS, 0)
    viewer.on_key(glfw.KEY_F1, 0, glfw.RELEASE, 0)
    shown = render(viewer)
    free = (slice(40, SIZE[1] - 40), slice(PANEL_WIDTH + 40, SIZE[0] - 40))
    dark = (shown[free].max(axis=2) < 25).mean()
    assert room.show_help and dark > 0.5  # a dark box over most of the free part
    assert (shown[free].min(axis=2) > 180).mean() > 0.01  # with light text in it
    viewer.on_char(ord("?"))
    assert not room.show_help
    assert np.array_equal(render(viewer)[free], before[free])


def test_closing_the_window_with_moved_lights_keeps_them_and_the_next_open_restores_them(open_viewer, room, tmp_path):
    from app.ui.viewer import Viewer, ViewerOptions

    folder = tmp_path / "state"
    viewer = Viewer(room, ViewerOptions(size=SIZE, vsync=False, unsaved_folder=folder))
    try:
        render(viewer)
        viewer.on_char(ord("n"))  # a light added, not saved
        viewer.step()
        glfw.set_window_should_close(viewer.window, True)  # the window's close button
        viewer.run(seconds=5)
    finally:
        viewer.close()
    kept = autosave_path(DEFAULT_SCENE, folder)
    assert kept.is_file() and not (DEFAULT_SCENE.parent / kept.name).exists()
    again = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    assert restore_unsaved(again, folder) and len(again.lights) == len(room.lights)
    assert again.lights == room.lights and str(kept) in again.notice.text
