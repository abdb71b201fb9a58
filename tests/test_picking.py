"""Picking and dragging: rays, projection, marker picks, light drags, degenerate cases (headless)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import lighting
from app.model.camera import MAX_PITCH, OrbitCamera
from app.model.picking import (
    DRAG_REACH_RADII,
    MIN_HORIZONTAL_VIEW_ANGLE,
    MIN_VERTICAL_VIEW_ANGLE,
    UP,
    FootPoints,
    drag_in_plane,
    drag_plane_normal,
    drag_reach,
    drag_vertical,
    keyboard_move,
    pick_marker,
    pick_sphere,
    project,
    ray_from_pixel,
    surface_below,
)
from tests.strategies import cameras

W, H = 1280, 720
pixels = st.tuples(st.floats(0, W), st.floats(0, H))


def default_camera(**kwargs) -> OrbitCamera:
    return OrbitCamera(**{"target": (0, 0, 0), "distance": 10, "scene_radius": 3, **kwargs})


@settings(max_examples=300)
@given(cameras, pixels, st.floats(0.01, 1000))
def test_ray_from_pixel_round_trips_through_project(camera, pixel, t):
    origin, direction = ray_from_pixel(camera, *pixel, W, H)
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    np.testing.assert_allclose(origin, camera.eye())
    x, y, depth = project(camera, origin + t * direction, W, H)
    assert x == pytest.approx(pixel[0], abs=1e-6)
    assert y == pytest.approx(pixel[1], abs=1e-6)
    assert depth == pytest.approx(t * (direction @ camera.forward()))


def test_pixel_conventions_top_left_origin_y_down():
    camera = default_camera(yaw=0, pitch=0)  # looking down -z, right is +x, up is +y
    _, centre = ray_from_pixel(camera, W / 2, H / 2, W, H)
    np.testing.assert_allclose(centre, camera.forward(), atol=1e-12)
    _, top_left = ray_from_pixel(camera, 0, 0, W, H)
    assert top_left[0] < 0 and top_left[1] > 0
    x, y, _ = project(camera, (1, 1, 0), W, H)
    assert x > W / 2 and y < H / 2
    # The top edge of the viewport is half the vertical field of view above the axis.
    assert math.degrees(math.atan2(top_left[1], -top_left[2])) == pytest.approx(camera.fov_y / 2)


def test_project_behind_or_at_the_eye_is_none():
    camera = default_camera()
    eye, forward = camera.eye(), camera.forward()
    assert project(camera, eye - forward, W, H) is None
    assert project(camera, eye, W, H) is None
    assert project(camera, eye + 1e-300 * forward + camera.right(), W, H) is None  # off to infinity
    assert project(camera, eye + forward, W, H) is not None
    with pytest.raises(ValueError, match="point"):
        project(camera, (0, math.nan, 0), W, H)


def test_pick_sphere_takes_the_nearest_hit():
    origin, direction = np.zeros(3), np.array([0.0, 0.0, -2.0])  # not unit: normalised inside
    centers = np.array([[0, 0, -10], [0, 0, -5], [0, 0, 5], [3, 0, -2], [0.9, 0, -7]])
    assert pick_sphere(origin, direction, centers, 1.0) == 1
    assert pick_sphere(origin, direction, centers, [1, 0.5, 1, 1, 4]) == 4  # the big one is reached first
    assert pick_sphere(origin, direction, centers[[0, 3]], 1.0) == 0
    assert pick_sphere(origin, direction, centers[[2, 3]], 1.0) is None  # behind the origin / beside the ray
    assert pick_sphere(origin, direction, [[0, 0, 0.5], [0, 0, -3]], 1.0) == 0  # the origin is inside it
    assert pick_sphere(origin, direction, [[1.0, 0, -4]], 1.0) == 0  # grazing
    assert pick_sphere(origin, direction, np.zeros((0, 3)), 1.0) is None
    assert pick_sphere(origin, np.zeros(3), centers, 1.0) is None
    with pytest.raises(ValueError, match="radii"):
        pick_sphere(origin, direction, centers, -1.0)
    with pytest.raises(ValueError, match="radii"):
        pick_sphere(origin, direction, centers, math.nan)


def test_pick_sphere_far_away_small_sphere():
    """No cancellation in the miss distance: a 1e-3 sphere 1e7 away is still hit, its neighbour missed."""
    origin = np.array([1e6, 1e6, 1e6])
    direction = np.array([1.0, 2.0, 3.0]) / math.sqrt(14)
    hit = origin + 1e7 * direction
    assert pick_sphere(origin, direction, hit + np.array([[0, 0.01, 0], [0, 1e-4, 0]]), 1e-3) == 1


def test_pick_marker_front_most_within_radius_wins():
    camera = default_camera(yaw=0, pitch=0)
    x, y = W / 2 + 100, H / 2 - 40
    origin, direction = ray_from_pixel(camera, x, y, W, H)
    right = camera.right()
    near_one = origin + 6 * direction + 0.03 * right  # a few pixels off, but closer to the eye
    far_one = origin + 14 * direction  # exactly under the cursor, behind the first
    elsewhere = origin + 8 * direction + 3 * right  # far off on screen
    centers = np.array([far_one, elsewhere, near_one])
    off = project(camera, near_one, W, H)[0] - x
    assert 1 < off < 12
    assert pick_marker(camera, x, y, W, H, centers) == 2
    assert pick_marker(camera, x, y, W, H, centers, pixel_radius=off / 2) == 0  # only the exact one in reach
    assert pick_marker(camera, x, y, W, H, centers[[0, 1]]) == 0
    assert pick_marker(camera, x + 300, y, W, H, centers) is None
    # At equal depth the one nearer the cursor wins.
    side = origin + 6 * direction - 0.01 * right
    assert pick_marker(camera, x, y, W, H, np.array([near_one, side])) == 1


def test_pick_marker_ignores_markers_behind_the_eye_and_empty_input():
    camera = default_camera()
    eye, forward = camera.eye(), camera.forward()
    behind = eye - 5 * forward  # projects, mirrored, right onto the centre
    assert pick_marker(camera, W / 2, H / 2, W, H, [behind]) is None
    assert pick_marker(camera, W / 2, H / 2, W, H, [behind, camera.target]) == 1
    assert pick_marker(camera, W / 2, H / 2, W, H, np.zeros((0, 3))) is None
    assert pick_marker(camera, W / 2, H / 2, 0, 0, [camera.target]) is None


@settings(max_examples=300)
@given(cameras, pixels, pixels, st.floats(0.2, 3))
def test_drag_in_the_view_plane_keeps_the_point_on_its_plane_under_the_cursor(camera, start_px, cursor, depth_factor):
    origin, direction = ray_from_pixel(camera, *start_px, W, H)
    start = origin + depth_factor * camera.distance * direction
    forward = camera.forward()
    moved = drag_in_plane(camera, start, forward, *cursor, W, H)
    assert (moved - start) @ forward == pytest.approx(0, abs=1e-9 * (1 + np.abs(start).max()))
    reach = drag_reach(camera, start)
    assert np.linalg.norm(moved - camera.scene_center) <= reach * (1 + 1e-9)
    ray = ray_from_pixel(camera, *cursor, W, H)[1]
    exact = origin + ((start - origin) @ forward) / (ray @ forward) * ray
    if np.linalg.norm(exact - camera.scene_center) > reach * (1 - 1e-9):  # out of reach: at the bound
        assert np.linalg.norm(moved - camera.scene_center) == pytest.approx(reach, rel=1e-6)
        return
    x, y, _ = project(camera, moved, W, H)
    assert x == pytest.approx(cursor[0], abs=1e-6)
    assert y == pytest.approx(cursor[1], abs=1e-6)


@settings(max_examples=300)
@given(cameras, pixels, pixels, st.floats(0.2, 3))
def test_drag_in_the_horizontal_plane_keeps_the_height_and_the_point_under_the_cursor(
    camera, start_px, cursor, depth_factor
):
    origin, direction = ray_from_pixel(camera, *start_px, W, H)
    start = origin + depth_factor * camera.distance * direction
    moved = drag_in_plane(camera, start, UP, *cursor, W, H)
    ray = ray_from_pixel(camera, *cursor, W, H)[1]
    if moved is None:  # only a ray parallel to the plane has no direction to go
        assert abs(ray[1]) <= 1e-6
        return
    assert moved[1] == pytest.approx(start[1], abs=1e-9 * (1 + np.abs(start).max()))
    reach = drag_reach(camera, start)
    assert np.linalg.norm(moved - camera.scene_center) <= reach * (1 + 1e-9)
    t = (start[1] - origin[1]) / ray[1]
    if t <= 0 or np.linalg.norm(origin + t * ray - camera.scene_center) > reach * (1 - 1e-9):  # out of reach
        assert np.linalg.norm(moved - camera.scene_center) == pytest.approx(reach, rel=1e-6)
        return
    x, y, _ = project(camera, moved, W, H)
    assert (x, y) == pytest.approx(cursor, abs=1e-5)


def test_a_plain_drag_uses_the_horizontal_plane_unless_the_view_is_nearly_horizontal():
    steep = default_camera(pitch=math.radians(25))
    np.testing.assert_array_equal(drag_plane_normal(steep, steep.target), UP)
    flat = default_camera(pitch=MIN_HORIZONTAL_VIEW_ANGLE / 2)
    np.testing.assert_allclose(drag_plane_normal(flat, flat.target), flat.forward())
    below = default_camera(pitch=-math.radians(40))  # looking up at the light: still its height
    np.testing.assert_array_equal(drag_plane_normal(below, below.target), UP)
    np.testing.assert_allclose(drag_plane_normal(steep, steep.eye()), steep.forward())  # at the eye: no sight line


def test_drag_in_plane_degenerate_cases_give_none_or_the_bound():
    camera = default_camera()
    start = camera.eye() - camera.forward()  # behind the eye
    behind_eye = drag_in_plane(camera, start, camera.forward(), 10, 10, W, H)  # the ray meets its plane behind
    assert np.linalg.norm(behind_eye - camera.scene_center) == pytest.approx(drag_reach(camera, start))
    assert drag_in_plane(camera, camera.target, camera.forward(), 10, 10, 0, 0) is None
    above = drag_in_plane(camera, camera.target, UP, W / 2, 0, W, H)  # above the horizon: the far bound
    assert above[1] == pytest.approx(camera.target[1])
    reach = DRAG_REACH_RADII * camera.scene_radius
    assert np.linalg.norm(above - camera.scene_center) == pytest.approx(reach)
    far_off = drag_in_plane(camera, camera.target, camera.forward(), 1e300, -1e300, W, H)  # ray almost in the plane
    assert far_off is None or np.isfinite(far_off).all()


def test_surface_below_is_the_highest_surface_under_the_point(floor):
    mesh = floor(cells=4, size=4.0)  # y = 0 over [-2, 2]^2
    np.testing.assert_allclose(surface_below(mesh, (0.3, 1.5, -0.7)), (0.3, 0.0, -0.7))
    np.testing.assert_allclose(surface_below(mesh, (1.0, 0.0, 1.0)), (1.0, 0.0, 1.0))  # on a vertex
    assert surface_below(mesh, (0.3, -0.5, 0.2)) is None  # under the floor
    assert surface_below(mesh, (3.0, 1.0, 0.0)) is None  # beside it
    shelf = lighting.Mesh(
        [[-1, 1, -1], [1, 1, -1], [1, 1, 1], [-1, 1, 1]], [[0, 1, 0]] * 4, [[0, 2, 1], [0, 3, 2]]
    )  # a second floor at y = 1 over [-1, 1]^2
    both = lighting.Mesh(
        np.concatenate([mesh.positions, shelf.positions]),
        np.concatenate([mesh.normals, shelf.normals]),
        np.concatenate([mesh.triangles, shelf.triangles + mesh.vertex_count]),
    )
    np.testing.assert_allclose(surface_below(both, (0.5, 2.0, 0.5)), (0.5, 1.0, 0.5))
    np.testing.assert_allclose(surface_below(both, (0.5, 0.8, 0.5)), (0.5, 0.0, 0.5))
    moved_far = lighting.Mesh(mesh.positions + 1e6, mesh.normals, mesh.triangles)
    np.testing.assert_allclose(surface_below(moved_far, (1e6 + 0.3, 1e6 + 2, 1e6)), (1e6 + 0.3, 1e6, 1e6))


def test_foot_points_recompute_only_new_positions(floor, monkeypatch):
    import app.model.picking as picking

    mesh = floor(cells=2)
    feet = FootPoints()
    calls = []
    real = picking.surface_below
    monkeypatch.setattr(picking, "surface_below", lambda m, p: calls.append(tuple(p)) or real(m, p))
    first = feet.below(mesh, [(0.0, 1.0, 0.0), (0.5, 2.0, 0.5)])
    np.testing.assert_allclose(first[1], (0.5, 0.0, 0.5))
    feet.below(mesh, [(0.0, 1.0, 0.0), (0.6, 2.0, 0.5)])
    assert calls == [(0.0, 1.0, 0.0), (0.5, 2.0, 0.5), (0.6, 2.0, 0.5)]


@settings(max_examples=300)
@given(
    cameras.filter(lambda c: abs(c.pitch) < math.radians(75)),
    st.tuples(st.floats(0.2, 0.8), st.floats(0.2, 0.8)),
    st.floats(-1, 1),
)
def test_drag_vertical_follows_the_cursor_along_the_vertical_line(camera, start_uv, lift_factor):
    origin, direction = ray_from_pixel(camera, start_uv[0] * W, start_uv[1] * H, W, H)
    start = origin + camera.distance * direction
    # a vertical line seen nearly end-on maps pixels to height instead (its own test)
    assume(abs(direction[1]) < math.cos(MIN_VERTICAL_VIEW_ANGLE) - 0.01)
    target = start + lift_factor * camera.distance * np.array([0.0, 1.0, 0.0])
    seen = project(camera, target, W, H)
    assume(seen is not None and np.linalg.norm(target - camera.scene_center) < drag_reach(camera, start))
    x, y, depth = seen
    assume(depth > 1e-3 * camera.distance)
    moved = drag_vertical(camera, start, (start_uv[0] * W, start_uv[1] * H), x, y, W, H)
    assert (moved[0], moved[2]) == (start[0], start[2])  # only y changes
    assert moved[1] == pytest.approx(target[1], abs=1e-6 * camera.distance)


@given(cameras, pixels, pixels)
def test_drag_vertical_changes_only_y_and_stays_finite(camera, start_px, cursor):
    origin, direction = ray_from_pixel(camera, *start_px, W, H)
    start = origin + camera.distance * direction
    moved = drag_vertical(camera, start, start_px, *cursor, W, H)
    assert np.isfinite(moved).all()
    assert (moved[0], moved[2]) == (start[0], start[2])
    assert abs(moved[1] - start[1]) <= camera.max_distance
    assert np.linalg.norm(moved - camera.scene_center) <= drag_reach(camera, start) * (1 + 1e-9)


def test_drag_vertical_from_above_maps_cursor_height_to_light_height():
    camera = default_camera(pitch=MAX_PITCH)  # looking (almost) straight down at the target
    start = camera.target.copy()
    sx, sy, _ = project(camera, start, W, H)
    pixel = camera.pixel_size(camera.distance, H)
    up = drag_vertical(camera, start, (sx, sy), sx + 7, sy - 50, W, H)  # cursor 50 px up the screen
    assert up[1] - start[1] == pytest.approx(50 * pixel)
    down = drag_vertical(camera, start, (sx, sy), sx, sy + 20, W, H)
    assert down[1] - start[1] == pytest.approx(-20 * pixel)
    np.testing.assert_array_equal(drag_vertical(camera, start, (sx, sy), sx, sy, W, H), start)


def test_drag_vertical_ray_parallel_to_the_line_or_pointing_away_keeps_the_start_point():
    camera = default_camera(yaw=0, pitch=math.radians(60))
    start = np.array([0.0, 0.0, -20.0])  # well in front, seen 30 degrees from end-on at most
    nadir = camera.eye() - [0, 1, 0]  # the cursor on the vanishing point of straight down
    nx, ny, _ = project(camera, nadir, W, H)
    sx, sy, _ = project(camera, start, W, H)
    for x, y in [(nx, ny), (nx, ny + 200)]:  # parallel, then past it: the ray turns away from the line
        np.testing.assert_array_equal(drag_vertical(camera, start, (sx, sy), x, y, W, H), start)
    np.testing.assert_array_equal(drag_vertical(camera, start, (sx, sy), nx, ny, 0, 0), start)
    np.testing.assert_array_equal(drag_vertical(camera, start, (math.nan, sy), sx, sy - 9, W, H), start)


@pytest.mark.parametrize("pitch", [0.0, 25.0, 89.0, -89.0])
@pytest.mark.parametrize("yaw", [0.0, 30.0, -135.0])
def test_keyboard_move_is_horizontal_and_relative_to_the_view(pitch, yaw):
    camera = default_camera(yaw=math.radians(yaw), pitch=math.radians(pitch))
    point = np.array([1.0, 2.0, 3.0])
    ahead = keyboard_move(camera, point, 0, 1, 0.5)
    right = keyboard_move(camera, point, 1, 0, 0.5)
    for moved in (ahead, right):
        assert moved[1] == point[1]
        assert np.linalg.norm(moved - point) == pytest.approx(0.5)
    assert (ahead - point) @ camera.forward() > 0  # Up arrow: away from the viewer
    assert (ahead - point) @ camera.right() == pytest.approx(0, abs=1e-12)
    assert (right - point) @ camera.right() == pytest.approx(0.5)
    np.testing.assert_allclose(keyboard_move(camera, point, -1, -1, 0.5) - point, -(ahead - point) - (right - point))
    np.testing.assert_array_equal(keyboard_move(camera, point, 1e308, 0, 1e308), point)  # overflow: stay put
