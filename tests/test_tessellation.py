"""Headless tests of the viewer's tessellation levels, their scene edits and the heat-map colors."""

from __future__ import annotations

import subprocess
import sys

import glfw
import numpy as np
import pytest

import lighting
from app.model.heatmap import COLD, HOT, STOPS, heat_colors, heat_top
from app.model.scene import AUTO_IMMEDIATE_MAX_TRIANGLES, Scene
from app.model.tessellation import CUSTOM_KEPT, Tessellation
from app.ui.controls import Controls, PanelState
from lighting import PointLight
from lighting.measuring.tradeoff import default_max_edges, level_label, longest_edge, triangle_budget

LIGHT = PointLight(position=(0.0, 0.5, 0.0), color=(1.0, 1.0, 1.0), radius=2.0)


def test_levels_are_offered_coarsest_first_built_on_demand_once_and_equal_subdivide(floor):
    mesh = floor(2, 4.0)
    t = Tessellation(mesh)
    assert t.candidates == (None, *default_max_edges(mesh))
    assert t.longest_edge == pytest.approx(longest_edge(mesh))
    assert t.mesh(None) is mesh
    limit = t.max_edges[2]
    assert t.built(limit) is None
    fine = t.mesh(limit)
    assert t.built(limit) is fine and t.mesh(limit) is fine
    expected = lighting.subdivide(mesh, limit)
    np.testing.assert_array_equal(fine.positions, expected.positions)
    np.testing.assert_array_equal(fine.triangles, expected.triangles)
    assert longest_edge(fine) <= limit < longest_edge(mesh)


def test_the_last_custom_levels_are_kept_and_the_offered_ones_never_forgotten(floor):
    t = Tessellation(floor(2, 4.0))
    offered = t.mesh(t.max_edges[0])
    customs = [0.9 - 0.1 * k for k in range(CUSTOM_KEPT + 1)]
    first = t.mesh(customs[0])
    for limit in customs[1:]:
        t.mesh(limit)
    assert t.built(customs[0]) is None  # the oldest went
    assert all(t.built(limit) is not None for limit in customs[1:])
    assert t.built(t.max_edges[0]) is offered
    rebuilt = t.mesh(customs[0])
    assert rebuilt is not first and np.array_equal(rebuilt.triangles, first.triangles)
    assert t.built(customs[1]) is None  # now the least recently used


def test_t_steps_through_the_offered_levels_from_any_limit(floor):
    t = Tessellation(floor(2, 4.0))
    edges = t.max_edges
    assert t.finer(None) == edges[0] and t.finer(None, -1) is None
    assert t.finer(edges[0], -1) is None and t.finer(edges[-1]) == edges[-1]
    between = (edges[1] + edges[2]) / 2
    assert t.finer(between) == edges[2] and t.finer(between, -1) == edges[1]


def test_level_labels_name_the_limit():
    assert level_label(None) == "as authored"
    assert level_label(0.123456) == "max edge 0.1235"


def test_showing_a_level_swaps_the_mesh_keeps_lights_and_camera_and_picks_the_render_path(floor):
    mesh = floor(8, 4.0)
    scene = Scene(mesh, [LIGHT], (0.1, 0.1, 0.1))
    camera = scene.camera
    yaw, target = camera.yaw, camera.target.copy()
    big = next(e for e in scene.tessellation.max_edges if scene.tessellation.mesh(e).triangle_count > 2500)
    assert scene.render_path == "immediate"
    assert scene.set_tessellation(big)
    assert scene.mesh is scene.tessellation.built(big) and scene.mesh.triangle_count > AUTO_IMMEDIATE_MAX_TRIANGLES
    assert (scene.max_edge, scene.render_path, scene.auto_render_path) == (big, "arrays", "arrays")
    assert scene.lights == [LIGHT] and scene.camera is camera and camera.yaw == yaw
    np.testing.assert_array_equal(camera.target, target)
    np.testing.assert_array_equal(scene.mesh.bounds, mesh.bounds)  # same shading frame: markers stay put
    assert scene.set_tessellation(None) and scene.mesh is mesh and scene.render_path == "immediate"
    scene.set_render_path("arrays")
    scene.set_tessellation(scene.tessellation.max_edges[0])
    assert scene.render_path == "arrays" and scene.render_forced  # a forced path stays
    assert scene.tessellation.authored is mesh


def test_a_manual_level_leaves_auto_mode_and_a_refused_limit_keeps_the_level(floor):
    scene = Scene(floor(2, 4.0), [LIGHT])
    scene.set_auto_tessellation(True)
    scene.set_tessellation(scene.tessellation.max_edges[0])
    assert not scene.auto_tessellation
    shown = scene.mesh
    for bad in (0.0, -1.0, float("nan"), 1e-6):  # the last needs billions of triangles
        assert not scene.set_tessellation(bad)
        assert scene.mesh is shown and scene.max_edge == scene.tessellation.max_edges[0]
        assert scene.notice.error and "max_edge" in scene.notice.text and "kept" in scene.notice.text
    with pytest.raises(ValueError, match="target_error"):
        scene.set_target_error(0.0)
    scene.set_target_error(0.05)
    assert scene.target_error == 0.05


def test_assigning_a_mesh_loads_it_as_authored_with_its_own_levels(floor):
    scene = Scene(floor(2, 4.0), [LIGHT])
    scene.set_tessellation(scene.tessellation.max_edges[1])
    other = floor(4, 8.0)
    scene.replace_mesh(other)
    assert scene.mesh is other and scene.max_edge is None and scene.tessellation.authored is other
    assert scene.size == pytest.approx(np.linalg.norm(other.bounds[1] - other.bounds[0]) / 2)


def test_t_and_shift_t_step_the_tessellation_and_e_toggles_the_heat_map(floor):
    scene = Scene(floor(2, 4.0), [LIGHT])
    controls = Controls(scene)
    controls.char(ord("t"))
    controls.char(ord("t"))
    assert scene.max_edge == scene.tessellation.max_edges[1]
    controls.char(ord("T"))
    assert scene.max_edge == scene.tessellation.max_edges[0]
    controls.char(ord("e"))
    assert scene.show_error
    controls.panel = PanelState(wants_keyboard=True)  # typing in the panel
    controls.char(ord("e"))
    controls.char(ord("t"))
    assert scene.show_error and scene.max_edge == scene.tessellation.max_edges[0]
    controls.panel = PanelState()
    controls.char(ord("E"))
    controls.key(glfw.KEY_E, glfw.PRESS, 0)  # the key event alone does nothing: chars act
    assert not scene.show_error


def luminance(colors: np.ndarray) -> np.ndarray:
    return np.asarray(colors, dtype=np.float64) @ np.array([0.2126, 0.7152, 0.0722])


def test_heat_colors_run_from_cold_at_zero_to_hot_at_the_top_growing_brighter():
    top = 0.37
    colors = heat_colors(np.linspace(0.0, top, 2001), top)
    assert colors.dtype == np.float32 and colors.shape == (2001, 3)
    np.testing.assert_allclose(colors[0], COLD, atol=1e-7)
    np.testing.assert_allclose(colors[-1], HOT, atol=1e-7)
    assert (np.diff(luminance(colors)) > 0).all()
    assert (np.diff(colors[:, 0]) >= -1e-7).all()  # redder all along: warmer, never back to blue
    quarters = heat_colors(np.arange(len(STOPS)) / (len(STOPS) - 1) * top, top)
    np.testing.assert_allclose(quarters, STOPS, atol=1e-6)


def test_heat_colors_clip_out_of_range_values_and_no_error_is_all_cold():
    colors = heat_colors(np.array([-1.0, np.nan, 2.0, np.inf]), 1.0)
    np.testing.assert_allclose(colors, [COLD, COLD, HOT, HOT], atol=1e-7)
    np.testing.assert_allclose(heat_colors(np.zeros(3), 0.0), [COLD] * 3, atol=1e-7)
    assert heat_top(np.array([0.1, 0.4, 0.2])) == 0.4 and heat_top(np.zeros(0)) == 0.0


def test_the_tradeoff_logic_is_headless():
    code = (
        "import sys, app.model.error_watch, app.model.heatmap, app.model.tessellation\n"
        "print(','.join(sorted(m for m in sys.modules if m.split('.')[0] in {'OpenGL', 'glfw', 'imgui_bundle'})))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_the_viewer_refuses_a_level_beyond_the_reports_triangle_budget(floor):
    mesh = floor(2, 4.0)  # 8 triangles: budget 200,000
    scene = Scene(mesh, [LIGHT])
    assert scene.tessellation.max_triangles == triangle_budget(8) == 200_000
    assert scene.set_tessellation(0.02) is False  # ~300k triangles (was accepted up to 1M)
    assert scene.mesh is mesh and scene.notice.error and "limit of 200,000" in scene.notice.text
    assert scene.set_tessellation(0.05) is True and scene.mesh.triangle_count <= 200_000
