"""OrbitCamera: matrices, framing, orbit/pan/zoom, home, degenerate viewports (headless)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from app.model.camera import FAR_FLOOR, MAX_DEPTH_RATIO, MAX_PITCH, ZOOM_FACTOR_PER_STEP, OrbitCamera, gl_matrix
from app.model.picking import project, ray_from_pixel
from tests.strategies import cameras


def clip(camera: OrbitCamera, point, width: float, height: float) -> np.ndarray:
    """Normalised device coordinates of a world point through both matrices."""
    p = camera.projection_matrix(width, height) @ camera.view_matrix() @ np.append(point, 1.0)
    return p[:3] / p[3]


def corners(lo, hi) -> np.ndarray:
    return np.array(list(itertools.product(*zip(lo, hi, strict=True))), dtype=np.float64)


@settings(max_examples=200)
@given(cameras)
def test_view_matrix_maps_eye_to_origin_and_target_onto_minus_z(camera):
    v = camera.view_matrix()
    np.testing.assert_allclose(v @ np.append(camera.eye(), 1.0), [0, 0, 0, 1], atol=1e-9)
    np.testing.assert_allclose(v @ np.append(camera.target, 1.0), [0, 0, -camera.distance, 1], atol=1e-9)
    rotation = v[:3, :3]
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)  # right-handed
    assert (v @ [0, 1, 0, 0])[1] > 0  # world up stays up on screen
    np.testing.assert_allclose(np.linalg.norm(camera.target - camera.eye()), camera.distance)


@given(cameras)
def test_basis_is_orthonormal_and_right_is_horizontal(camera):
    basis = np.stack([camera.right(), camera.up(), camera.forward()])
    np.testing.assert_allclose(basis @ basis.T, np.eye(3), atol=1e-12)
    assert camera.right()[1] == 0.0
    np.testing.assert_allclose(np.cross(camera.right(), camera.up()), -camera.forward(), atol=1e-12)


@given(cameras, st.integers(1, 4000), st.integers(1, 4000))
def test_target_projects_to_viewport_centre(camera, width, height):
    np.testing.assert_allclose(clip(camera, camera.target, width, height)[:2], [0, 0], atol=1e-9)
    x, y, depth = project(camera, camera.target, width, height)
    assert (x, y) == (pytest.approx(width / 2), pytest.approx(height / 2))
    assert depth == pytest.approx(camera.distance)
    near, far = camera.near_far()
    assert 0 < near < camera.distance < far
    assert far / near <= MAX_DEPTH_RATIO * (1 + 1e-12)


def test_projection_matches_picking_projection():
    camera = OrbitCamera(target=(1, 2, 3), distance=5, yaw=0.3, pitch=-0.4, fov_y=60, scene_radius=2)
    point = np.array([1.5, 2.5, 2.0])
    ndc = clip(camera, point, 800, 600)
    x, y, _ = project(camera, point, 800, 600)
    assert x == pytest.approx((ndc[0] + 1) * 400)
    assert y == pytest.approx((1 - ndc[1]) * 300)


@pytest.mark.parametrize("aspect", [0.2, 0.5, 1.0, 16 / 9, 3.0, 8.0])
@pytest.mark.parametrize(
    ("lo", "hi"),
    [((-1, -1, -1), (1, 1, 1)), ((0, 0, 0), (10, 0.1, 3)), ((1e6, 1e6, 1e6), (1e6 + 0.5, 1e6 + 0.01, 1e6 + 2))],
)
@pytest.mark.parametrize(("yaw", "pitch"), [(30, 25), (0, 0), (-170, 80), (95, -60)])
def test_framing_puts_every_box_corner_in_view_and_depth_range(aspect, lo, hi, yaw, pitch):
    height = 600
    width = aspect * height
    camera = OrbitCamera.framing(lo, hi, aspect=aspect, yaw=math.radians(yaw), pitch=math.radians(pitch))
    ndc = np.array([clip(camera, c, width, height) for c in corners(lo, hi)])
    assert (np.abs(ndc) <= 1.0).all(), ndc
    np.testing.assert_allclose(camera.target, np.add(lo, hi) / 2)


@pytest.mark.parametrize("aspect", [0.2, 0.5, 1.0, 16 / 9, 3.0, 8.0])
def test_framing_is_tight(aspect):
    """The bounding sphere touches the narrower field of view, so a cube fills a good part of it."""
    camera = OrbitCamera.framing((-1, -1, -1), (1, 1, 1), aspect=aspect)
    ndc = np.array([clip(camera, c, aspect * 600, 600) for c in corners((-1, -1, -1), (1, 1, 1))])
    assert np.abs(ndc[:, :2]).max() > 0.5


def test_framing_default_view_looks_slightly_down():
    camera = OrbitCamera.framing((-1, -1, -1), (1, 1, 1))
    assert math.degrees(camera.yaw) == pytest.approx(30)
    assert math.degrees(camera.pitch) == pytest.approx(25)
    assert camera.eye()[1] > camera.target[1]
    assert camera.fov_y == 45


def test_framing_a_point_gives_a_finite_view():
    camera = OrbitCamera.framing((5, 5, 5), (5, 5, 5))
    assert camera.distance > 0 and camera.scene_radius > 0
    assert np.isfinite(camera.projection_matrix(640, 480)).all()
    x, y, _ = project(camera, (5, 5, 5), 640, 480)
    assert (x, y) == (pytest.approx(320), pytest.approx(240))


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"target": (0, math.nan, 0), "distance": 1}, "target"),
        ({"target": (0, 0), "distance": 1}, "target"),
        ({"target": (0, 0, 0), "distance": 0}, "distance"),
        ({"target": (0, 0, 0), "distance": -2}, "distance"),
        ({"target": (0, 0, 0), "distance": 1, "fov_y": 0}, "fov_y"),
        ({"target": (0, 0, 0), "distance": 1, "fov_y": 180}, "fov_y"),
        ({"target": (0, 0, 0), "distance": 1, "yaw": math.inf}, "yaw"),
        ({"target": (0, 0, 0), "distance": 1, "scene_radius": 0}, "scene_radius"),
        ({"target": (0, 0, 0), "distance": 1e308}, "distance"),
        ({"target": (0, 0, 0), "distance": 1, "scene_radius": 1e306}, "scene_radius"),
    ],
)
def test_invalid_camera_is_refused_naming_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        OrbitCamera(**kwargs)


@pytest.mark.parametrize(
    ("lo", "hi", "field"),
    [((1, 0, 0), (0, 1, 1), "lo/hi"), ((0, 0, math.inf), (1, 1, 1), "lo"), ((-1e308,) * 3, (1e308,) * 3, "lo/hi")],
)
def test_invalid_box_is_refused(lo, hi, field):
    with pytest.raises(ValueError, match=field):
        OrbitCamera.framing(lo, hi)
    with pytest.raises(ValueError, match="aspect"):
        OrbitCamera.framing((0, 0, 0), (1, 1, 1), aspect=0)


@given(cameras, st.floats(-5000, 5000), st.floats(-5000, 5000))
def test_orbit_keeps_target_and_distance_and_clamps_pitch(camera, dx, dy):
    target, distance = camera.target.copy(), camera.distance
    camera.orbit(dx, dy)
    np.testing.assert_array_equal(camera.target, target)
    assert camera.distance == distance
    assert np.linalg.norm(camera.eye() - target) == pytest.approx(distance)
    assert -MAX_PITCH <= camera.pitch <= MAX_PITCH
    assert -math.pi <= camera.yaw <= math.pi


def test_orbit_directions_and_pole_clamp():
    camera = OrbitCamera(target=(0, 0, 0), distance=10, yaw=0, pitch=0)
    eye, right = camera.eye(), camera.right()
    camera.orbit(20, 0)  # drag right: the scene turns right, so the eye moves to its left
    assert (camera.eye() - eye) @ right < 0
    camera.orbit(0, 30)  # drag down: see more of the top
    assert camera.eye()[1] > 0
    camera.orbit(0, 1e6)
    assert camera.pitch == MAX_PITCH
    assert camera.up()[1] > 0  # not flipped over the pole
    camera.orbit(0, -1e6)
    assert camera.pitch == -MAX_PITCH
    camera.orbit(math.nan, 3)
    assert camera.pitch == -MAX_PITCH and math.isfinite(camera.yaw)


def test_zoom_is_multiplicative_and_reversible():
    camera = OrbitCamera(target=(0, 0, 0), distance=10, scene_radius=5)
    camera.zoom(1)
    assert camera.distance == pytest.approx(10 / ZOOM_FACTOR_PER_STEP)
    camera.zoom(2.5)
    camera.zoom(-3.5)
    assert camera.distance == pytest.approx(10)


@pytest.mark.parametrize("steps", [1e3, 1e9, math.inf, -1e3, -1e9, -math.inf, math.nan, 1e308])
def test_zoom_stays_in_range_and_positive(steps):
    camera = OrbitCamera(target=(0, 0, 0), distance=10, scene_radius=5)
    camera.zoom(steps)
    assert camera.min_distance <= camera.distance <= camera.max_distance
    assert camera.distance > 0
    if not math.isfinite(steps):  # ignored
        assert camera.distance == 10
    elif steps > 100:
        assert camera.distance == camera.min_distance
    else:
        assert camera.distance == camera.max_distance
    assert np.isfinite(camera.projection_matrix(800, 600)).all()
    assert np.isfinite(camera.view_matrix()).all()


@settings(max_examples=200)
@given(cameras, st.floats(0, 1), st.floats(0, 1), st.floats(-300, 300), st.floats(-300, 300))
def test_pan_keeps_the_point_under_the_cursor(camera, u, v, dx, dy):
    width, height = 1024, 768
    x, y = u * width, v * height
    origin, direction = ray_from_pixel(camera, x, y, width, height)
    grabbed = origin + direction * camera.distance / (direction @ camera.forward())  # at the target's depth
    yaw, pitch, distance = camera.yaw, camera.pitch, camera.distance
    camera.pan(dx, dy, height)
    px, py, _ = project(camera, grabbed, width, height)
    assert px == pytest.approx(x + dx, abs=1e-6)
    assert py == pytest.approx(y + dy, abs=1e-6)
    assert (camera.yaw, camera.pitch, camera.distance) == (yaw, pitch, distance)


def test_pan_with_zero_viewport_or_nan_does_nothing():
    camera = OrbitCamera(target=(1, 2, 3), distance=4)
    camera.pan(10, 10, 0)
    camera.pan(math.nan, 10, 600)
    camera.pan(1e308, 1e308, 1e-300)
    np.testing.assert_array_equal(camera.target, [1, 2, 3])


def test_reset_returns_to_home_and_frame_moves_the_view_but_not_home():
    camera = OrbitCamera.framing((-1, -1, -1), (1, 1, 1), aspect=4 / 3)
    home = (camera.target.copy(), camera.distance, camera.yaw, camera.pitch)
    camera.orbit(100, 50)
    camera.pan(30, -20, 600)
    camera.zoom(3)
    assert not np.allclose(camera.target, home[0])
    camera.reset()
    np.testing.assert_array_equal(camera.target, home[0])
    assert (camera.distance, camera.yaw, camera.pitch) == home[1:]
    camera.pan(50, 0, 600)
    camera.reset()  # reset must not have shared the home target array
    np.testing.assert_array_equal(camera.target, home[0])

    camera.orbit(40, 0)
    camera.frame((10, 10, 10), (12, 14, 16))
    framed = (camera.target.copy(), camera.distance, camera.yaw)
    assert framed[2] != home[2]  # frame keeps the current view direction
    camera.reset()  # frame did not move home
    np.testing.assert_array_equal(camera.target, home[0])
    assert (camera.distance, camera.yaw, camera.pitch) == home[1:]
    camera.frame((10, 10, 10), (12, 14, 16))
    camera.set_home()
    camera.zoom(-2)
    camera.reset()
    np.testing.assert_array_equal(camera.target, framed[0])
    assert camera.distance == framed[1]


@pytest.mark.parametrize(("width", "height"), [(0, 0), (0, 600), (800, 0), (-1, 600), (math.nan, 600)])
def test_zero_size_viewport_gives_none(width, height):
    camera = OrbitCamera(target=(0, 0, 0), distance=3)
    assert camera.projection_matrix(width, height) is None
    if not height > 0:
        assert camera.pixel_size(3.0, height) is None
    assert project(camera, (0, 0, 0), width, height) is None
    assert ray_from_pixel(camera, 0, 0, width, height) is None


def test_near_far_follow_the_scene_when_zoomed_in_and_out():
    camera = OrbitCamera.framing((-1, -1, -1), (1, 1, 1))
    radius = camera.scene_radius
    for steps in (0, 20, 60, -40, -80):
        camera.zoom(steps)
        near, far = camera.near_far()
        assert 0 < near < camera.distance < far
        assert far / near <= MAX_DEPTH_RATIO * (1 + 1e-12)
        depth_to_center = np.linalg.norm(camera.eye() - camera.scene_center)
        assert far >= depth_to_center + radius  # the whole scene sphere stays before the far plane
        if depth_to_center > 3 * radius:
            assert far / near <= 6 + 1e-9  # and near is not needlessly small


def test_local_view_matrix_keeps_small_features_far_from_the_origin():
    lo = np.full(3, 1e6)
    hi = lo + np.array([0.05, 0.01, 0.03])
    camera = OrbitCamera.framing(lo, hi)
    origin, scale = lo / 2 + hi / 2, 0.0625
    world = corners(lo, hi)
    local = ((world - origin) / scale).astype(np.float32)  # what a renderer would upload
    exact = (camera.view_matrix() @ np.c_[world, np.ones(8)].T).T
    m32 = camera.view_matrix(origin, scale).astype(np.float32)
    eye_space = (m32 @ np.c_[local, np.ones(8, dtype=np.float32)].T).T
    np.testing.assert_allclose(eye_space, exact, atol=1e-6)
    # The same corners sent as float32 world coordinates are off by about the float32 step at 1e6.
    naive = (camera.view_matrix().astype(np.float32) @ np.c_[world, np.ones(8)].astype(np.float32).T).T
    assert np.abs(naive - exact).max() > 1e-3


@pytest.mark.parametrize("offset", [1e6, 1e9, 1e12])
def test_a_small_box_far_from_the_origin_is_framed_as_at_the_origin(offset):
    """A 2-unit part at 1e9 (survey coordinates in millimetres) fills the view as at the origin, and
    the zoom still closes in on it: the eye keeps thousands of float64 steps from the target."""
    near = OrbitCamera.framing((-1, -1, -1), (1, 1, 1))
    far = OrbitCamera.framing((offset - 1,) * 3, (offset + 1,) * 3)
    assert far.scene_radius == near.scene_radius and far.distance == pytest.approx(near.distance)
    ndc = np.array([clip(far, c, 800, 600) for c in corners((offset - 1,) * 3, (offset + 1,) * 3)])
    assert 0.5 < np.abs(ndc[:, :2]).max() <= 1.0
    far.zoom(1e3)
    assert far.distance == far.min_distance >= FAR_FLOOR * offset
    assert far.distance - math.ulp(offset) * 4096 >= -1e-300  # thousands of steps of the coordinate
    assert np.linalg.norm(far.eye() - far.target) == pytest.approx(far.distance, rel=1e-3)


@pytest.mark.parametrize("exponent", [-120, 0, 130, 1000])
def test_local_matrices_fit_float32_at_any_scale_and_draw_what_the_world_matrices_draw(exponent):
    """The matrices for a mesh's frame offsets, eye space in frame units: of the order of one for a
    mesh of size 2**exponent (1e39 overflows float32's 3.4e38 in world units), the same picture."""
    lo, hi = np.array([1.0, 2.0, 3.0]), np.array([3.0, 3.0, 4.0])
    unit = OrbitCamera.framing(lo, hi, aspect=4 / 3)  # the same box at size one: the picture to draw
    unit.orbit(40, -25)
    scale = math.ldexp(1.0, exponent)
    camera = OrbitCamera.framing(lo * scale, hi * scale, aspect=4 / 3)
    camera.orbit(40, -25)
    origin = (lo / 2 + hi / 2) * scale
    projection, view = camera.local_matrices(800, 600, origin, scale)
    for m in (projection, view):
        with np.errstate(over="raise", under="raise"):
            m32 = gl_matrix(m)
        assert np.isfinite(m32).all() and np.abs(m32).max() < 1e3
    for corner in corners(lo, hi):
        p = projection @ view @ np.append(corner - lo / 2 - hi / 2, 1.0)
        np.testing.assert_allclose(p[:3] / p[3], clip(unit, corner, 800, 600), atol=1e-9)
    assert camera.local_matrices(0, 600, origin, scale) is None


def test_gl_matrix_is_column_major_float32():
    camera = OrbitCamera(target=(1, 2, 3), distance=4, yaw=0.5, pitch=0.2)
    m = camera.view_matrix()
    flat = gl_matrix(m)
    assert flat.dtype == np.float32 and flat.shape == (16,)
    np.testing.assert_allclose(flat[12:15], m[:3, 3], rtol=1e-6)  # translation in the last column
    np.testing.assert_allclose(flat.reshape(4, 4).T, m, rtol=1e-6, atol=1e-6)
    p = camera.projection_matrix(800, 600)
    assert gl_matrix(p)[11] == -1.0  # m[3, 2]: the perspective divide
