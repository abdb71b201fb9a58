"""Windowed tests of the trade-off in the viewer: tessellation levels and the error heat map, on screenshots.

The default room's back wall is one quad of two triangles: a small light near its
middle reaches none of its four corners, so vertex lighting draws nothing there
until the wall is subdivided. Fail, never skip, without a display.
"""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np
import pytest
from imgui_bundle import imgui

import lighting
from app.model.heatmap import COLD, heat_colors, heat_top
from app.model.panel_refresh import REFRESH_HZ
from app.model.scene import Scene, load_scene
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_window import SIZE, hidden, on_screen, patch, render

pytestmark = pytest.mark.window

WALL_Z = -5.0  # the back wall's plane (scripts/make_scene.py: a 10 x 4 quad facing +z)
WALL_LIGHT = lighting.PointLight(position=(0.0, 2.0, -4.4), color=(1.0, 1.0, 1.0), radius=1.5, name="wall")
WAIT = 60.0  # seconds: bound on waiting for the background error (liveness, not speed)


def step_until(viewer, done) -> None:
    deadline = time.monotonic() + WAIT
    while not done():
        assert time.monotonic() < deadline, "the background error never arrived"
        viewer.step()


def visible(scene: Scene, point) -> tuple[float, float]:
    point = np.asarray(point, dtype=np.float64)
    assert not hidden(scene.mesh, scene.camera.eye(), point)
    return on_screen(scene, point)


def triangle_at(mesh: lighting.Mesh, point: np.ndarray, normal: np.ndarray) -> int:
    """The triangle of `mesh` facing `normal` that holds `point` (on its plane)."""
    p = mesh.positions[mesh.triangles]  # (F, 3, 3)
    facing = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]) @ normal > 0
    on_plane = np.abs((p - point) @ normal).max(axis=1) < 1e-9
    inside = plane_barycentrics(np.broadcast_to(point, (len(p), 3)), p).min(axis=1) > 1e-6
    (found,) = np.flatnonzero(facing & on_plane & inside)
    return int(found)


def plane_barycentrics(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """(F, 3) barycentrics of points (F, 3) projected on the planes of triangles (F, 3, 3); -1 for a
    degenerate triangle."""
    e1, e2, d = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0], points - corners[:, 0]
    a, b, c = (np.einsum("ij,ij->i", u, v) for u, v in ((e1, e1), (e1, e2), (e2, e2)))
    p, q = np.einsum("ij,ij->i", d, e1), np.einsum("ij,ij->i", d, e2)
    det = a * c - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        u, v = (c * p - b * q) / det, (a * q - b * p) / det
    return np.nan_to_num(np.stack([1 - u - v, u, v], axis=1), nan=-1.0)


@pytest.fixture
def wall_scene() -> Scene:
    """The default room lit only by a small light in front of the middle of its back wall."""
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    scene.lights = [WALL_LIGHT]
    return scene


def exact_ratio(point: np.ndarray, scene: Scene) -> float:
    """Exact lighting over ambient at a back-wall point (normal +z): what GL_MODULATE multiplies the texel by."""
    tiny = lighting.Mesh(point + np.array([[0, 0, 0], [1e-3, 0, 0], [0, 1e-3, 0]]), [[0, 0, 1]] * 3, [[0, 1, 2]])
    return float(np.clip(lighting.shade(tiny, scene.lights, scene.ambient)[0, 0], 0, 1) / scene.ambient[0])


def test_subdividing_lights_the_pool_on_the_back_wall_that_the_authored_quad_misses(open_viewer, wall_scene):
    scene = wall_scene
    viewer = open_viewer(scene, SIZE)
    middle = np.array([0.0, 2.0, WALL_Z])
    xy = visible(scene, middle)
    distances = np.linalg.norm(scene.mesh.positions - WALL_LIGHT.position, axis=1)
    wall = scene.mesh.positions[:, 2] == WALL_Z
    assert distances[wall].min() > WALL_LIGHT.radius  # as authored, no wall vertex is reached

    authored = render(viewer)
    scene.lights = [replace(WALL_LIGHT, enabled=False)]
    dark = render(viewer)
    scene.lights = [WALL_LIGHT]
    assert np.abs(patch(authored, *xy) - patch(dark, *xy)).max() <= 1  # the wall stays ambient

    camera = scene.camera.view_matrix(scene.mesh.frame.origin, scene.mesh.frame.scale)
    limit = scene.tessellation.max_edges[0]  # halves the quad's diagonal: a vertex right under the light
    assert scene.set_tessellation(limit)  # as the panel's level list does
    lit = render(viewer)
    assert scene.mesh.triangle_count > scene.tessellation.authored.triangle_count
    assert scene.render_path == "immediate"  # same path: only the new mesh makes the renderer anew
    assert viewer.stats.counts.triangles == scene.mesh.triangle_count
    np.testing.assert_array_equal(scene.camera.view_matrix(scene.mesh.frame.origin, scene.mesh.frame.scale), camera)
    assert scene.lights == [WALL_LIGHT]

    y, x = round(xy[1]), round(xy[0])
    ratio = np.median((lit / np.maximum(dark, 1))[y - 3 : y + 4, x - 3 : x + 4].reshape(-1, 3), axis=0)
    expected = exact_ratio(middle, scene)  # 0.75 / 0.15 = 5: the texture cancels out
    assert expected > 4
    np.testing.assert_allclose(ratio, expected, rtol=0.1)
    assert (patch(lit, *xy) - patch(dark, *xy)).min() > 60

    viewer.on_char(ord("t"))  # T: finer (the pool stays), Shift+T twice: back to as authored
    assert scene.max_edge == scene.tessellation.max_edges[1]
    viewer.on_char(ord("T"))
    viewer.on_char(ord("T"))
    assert scene.max_edge is None and scene.mesh is scene.tessellation.authored
    assert np.abs(render(viewer) - authored).max() <= 1


def test_auto_mode_switches_the_viewer_to_a_level_that_lights_the_pool(open_viewer, wall_scene):
    scene = wall_scene
    viewer = open_viewer(scene, SIZE)
    xy = visible(scene, [0.0, 2.0, WALL_Z])
    authored = render(viewer)
    scene.set_auto_tessellation(True)
    step_until(viewer, lambda: viewer.watch.auto is not None)
    auto = viewer.watch.auto
    assert auto.met and auto.chosen.rms < scene.target_error < auto.levels[0].rms
    assert scene.max_edge == auto.chosen.max_edge and scene.mesh.triangle_count == auto.chosen.triangles
    assert scene.render_path == scene.auto_render_path
    lit = render(viewer)
    assert (patch(lit, *xy) - patch(authored, *xy)).min() > 60
    assert viewer.watch.reading.level is auto.chosen and not viewer.watch.stale


def test_the_auto_table_at_1280x720_shows_each_number_on_one_line(open_viewer, wall_scene, monkeypatch):
    heights: dict[str, float] = {}  # a cell's text -> the height it took, over the line's
    for name in ("text", "text_colored"):
        real = getattr(imgui, name)

        def drawn(*args, real=real):
            real(*args)
            label = next(a for a in args if isinstance(a, str))
            heights[label] = imgui.get_item_rect_size()[1] / imgui.get_text_line_height()

        monkeypatch.setattr(imgui, name, drawn)
    wall_scene.show_panel = True
    viewer = open_viewer(wall_scene, SIZE)
    wall_scene.set_auto_tessellation(True)
    step_until(viewer, lambda: viewer.watch.auto is not None)
    deadline = time.monotonic() + 2.0 / REFRESH_HZ  # frames over two of the panel's refresh periods, however fast
    while time.monotonic() < deadline:
        viewer.step()
    render(viewer)
    levels = viewer.watch.auto.levels
    cells = [c for level in levels for c in (f"{level.triangles:,}", f"{level.rms:.4f}", f"{level.max:.3f}")]
    assert len(levels) > 1 and set(cells) <= set(heights)
    assert max(heights[c] for c in [*cells, "as authored"]) < 1.5, heights


@pytest.mark.parametrize("path", ["immediate", "arrays"])
def test_the_heat_map_is_hot_on_the_back_wall_where_the_error_is_and_cold_elsewhere(open_viewer, wall_scene, path):
    scene = wall_scene
    scene.set_render_path(path)
    viewer = open_viewer(scene, SIZE)
    viewer.on_char(ord("e"))
    assert scene.show_error
    step_until(viewer, lambda: viewer.heat_map() is not None)
    heat = render(viewer)
    per_triangle = viewer.heat_map().error.per_triangle
    top = heat_top(per_triangle)
    mesh = scene.mesh

    on_wall = np.array([-1.0, 2.6, WALL_Z])  # off the quad's diagonal: inside one triangle
    t = triangle_at(mesh, on_wall, np.array([0.0, 0.0, 1.0]))
    expected = heat_colors(per_triangle[t : t + 1], top)[0] * 255
    assert per_triangle[t] > 0.5 * top  # the wall holds the scene's error
    np.testing.assert_allclose(patch(heat, *visible(scene, on_wall)), expected, atol=2)
    assert expected[0] > 200  # hot

    floor = np.array([-3.1, 0.0, 2.85])  # no light reaches it: no error, the cold end
    assert per_triangle[triangle_at(mesh, floor, np.array([0.0, 1.0, 0.0]))] == 0
    np.testing.assert_allclose(patch(heat, *visible(scene, floor)), np.array(COLD) * 255, atol=2)

    corners = mesh.positions[mesh.triangles[np.argmax(per_triangle)]]
    assert (corners[:, 2] == WALL_Z).all()  # the worst triangle is a back-wall one
    scene.toggle_error_view()
    assert np.abs(render(viewer) - heat).max() > 100  # back to the textured lighting
