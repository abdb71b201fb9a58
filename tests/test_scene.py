"""Headless tests of the viewer's scene: edits, selection, render-path choice, loading with rigs."""

from __future__ import annotations

import json
import math
import re
import shutil

import numpy as np
import pytest

from app.model.scene import (
    AUTO_IMMEDIATE_MAX_TRIANGLES,
    RADIUS_RANGE,
    Edit,
    Scene,
    choose_render_path,
    default_rig_path,
    load_scene,
    render_path_reason,
)
from lighting import PointLight
from lighting.io.rig import RigError, load_rig
from tests.builders import DEFAULT_SCENE

RED = PointLight(position=(1.0, 1.0, 0.0), color=(1.0, 0.0, 0.0), radius=2.0, name="red")
BLUE = PointLight(position=(-1.0, 1.0, 0.0), color=(0.0, 0.0, 1.0), radius=3.0, name="blue")


def scene_with(floor, lights=(RED, BLUE), **kwargs) -> Scene:
    return Scene(floor(), list(lights), (0.1, 0.1, 0.1), **kwargs)


def test_render_path_is_immediate_up_to_the_threshold_then_arrays():
    assert choose_render_path(AUTO_IMMEDIATE_MAX_TRIANGLES) == "immediate"
    assert choose_render_path(AUTO_IMMEDIATE_MAX_TRIANGLES + 1) == "arrays"


def test_measured_frame_times_choose_the_faster_path_whatever_the_size():
    small, big = AUTO_IMMEDIATE_MAX_TRIANGLES // 2, AUTO_IMMEDIATE_MAX_TRIANGLES * 4
    assert choose_render_path(small, {"immediate": 9.0, "arrays": 4.1}) == "arrays"
    assert choose_render_path(big, {"immediate": 3.0, "arrays": 4.1}) == "immediate"
    assert choose_render_path(big, {"immediate": 3.0, "arrays": None}) == "arrays"  # one path untimed: the size rule
    assert choose_render_path(small, {}) == "immediate"
    measured = {"immediate": 9.0, "arrays": 4.1}
    assert render_path_reason(small, measured) == "auto: arrays, 4.1 ms vs immediate 9.0 ms measured"
    guess = render_path_reason(small)
    assert "not measured" in guess and str(AUTO_IMMEDIATE_MAX_TRIANGLES) in guess


def test_the_scene_takes_the_measured_faster_path_per_level_unless_a_path_is_forced(floor):
    scene = scene_with(floor)
    assert (scene.render_path, scene.measured_frame_ms) == ("immediate", None)
    authored = scene.mesh
    scene.set_frame_ms(authored, {"immediate": 9.0, "arrays": 4.1})
    assert (scene.render_path, scene.measured_frame_ms) == ("arrays", {"immediate": 9.0, "arrays": 4.1})
    assert scene.auto_render_reason == "auto: arrays, 4.1 ms vs immediate 9.0 ms measured"
    scene.show_level(0.5)  # another level: not measured yet, the size rule again
    assert (scene.render_path, scene.measured_frame_ms) == ("immediate", None)
    scene.show_level(None)  # back: its measurement is kept
    assert scene.render_path == "arrays"
    scene.set_render_path("immediate")
    scene.set_frame_ms(authored, {"immediate": 9.0, "arrays": 2.0})
    assert (scene.render_path, scene.auto_render_path) == ("immediate", "arrays")


def test_forced_render_path_and_back_to_automatic(floor):
    scene = scene_with(floor, render="arrays")
    assert (scene.render_path, scene.render_forced) == ("arrays", True)
    scene.set_render_path(None)
    assert (scene.render_path, scene.render_forced) == ("immediate", False)
    with pytest.raises(ValueError, match="render"):
        scene.set_render_path("shaders")


def test_selection_by_index_and_tab_wraps_both_ways(floor):
    scene = scene_with(floor)
    assert scene.selected == 0
    scene.select(5)  # no light 6: selection kept
    assert scene.selected == 0
    scene.select_next()
    assert scene.selected == 1
    scene.select_next()
    assert scene.selected == 0
    scene.select_next(-1)
    assert scene.selected == 1
    scene.select(None)
    scene.select_next(-1)
    assert scene.selected == 1


def test_edits_replace_the_light_and_invalid_values_are_refused(floor):
    scene = scene_with(floor)
    before = scene.lights[0]
    scene.update_light(0, color=(0.5, 0.5, 0.0))
    assert scene.lights[0] is not before and scene.lights[0].color == (0.5, 0.5, 0.0)
    with pytest.raises(ValueError, match="radius"):
        scene.update_light(0, radius=0.0)
    scene.move_light(0, np.array([np.nan, 0.0, 0.0]))
    assert scene.lights[0].position == RED.position
    scene.toggle_light(1)
    assert scene.lights[1].enabled is False


def test_radius_scaling_stays_in_the_slider_range(floor):
    scene = scene_with(floor)
    for _ in range(500):
        scene.scale_radius(0, 1.5)
    assert scene.lights[0].radius == pytest.approx(scene.size * RADIUS_RANGE[1])
    for _ in range(1000):
        scene.scale_radius(0, 1 / 1.5)
    assert scene.lights[0].radius == pytest.approx(scene.size * RADIUS_RANGE[0])


def test_add_light_takes_the_selected_radius_and_remove_moves_the_selection(floor):
    scene = scene_with(floor)
    scene.select(1)
    index = scene.add_light(np.array([0.0, 2.0, 0.0]))
    assert index == 2 and scene.selected == 2
    assert scene.lights[2].radius == BLUE.radius and scene.lights[2].position == (0.0, 2.0, 0.0)
    scene.remove_light(2)
    assert scene.selected == 1
    scene.select(0)
    scene.remove_light(1)  # removing a light after the selected one keeps the selection
    assert scene.selected == 0 and scene.lights == [RED]
    scene.remove_light(0)
    assert scene.selected is None and scene.selected_light is None


def test_a_mesh_without_rig_gets_three_lights_above_it_each_reaching_all_of_it(floor):
    mesh = floor()
    scene = Scene(mesh)
    assert len(scene.lights) == 3
    lo, hi = mesh.bounds
    for light in scene.lights:
        assert light.position[1] > hi[1]
        corner_distance = max(math.dist(light.position, c) for c in (lo, hi))
        assert light.radius > corner_distance


def test_rig_file_round_trip_and_a_malformed_rig_keeps_the_lights(floor, tmp_path):
    scene = scene_with(floor)
    path = tmp_path / "rig.json"
    assert scene.save_rig_file(path)
    loaded = load_rig(path)
    assert list(loaded.lights) == [RED, BLUE] and [light.name for light in loaded.lights] == ["red", "blue"]
    assert loaded.ambient == scene.ambient
    bad = tmp_path / "bad.json"
    bad.write_text('{"version": 1, "ambient": [0, 0, 0], "lights": [{"name": "x"}]}')
    scene.remove_light(0)
    assert not scene.load_rig_file(bad)
    assert scene.lights == [BLUE] and scene.notice.error and "refused" in scene.notice.text
    assert scene.load_rig_file(path)
    assert scene.lights == [RED, BLUE] and not scene.notice.error


def test_saving_a_rig_into_a_missing_directory_reports_it(floor, tmp_path):
    scene = scene_with(floor)
    assert not scene.save_rig_file(tmp_path / "missing" / "rig.json")
    assert scene.notice.error and "not saved" in scene.notice.text


def test_default_scene_loads_its_red_blue_and_white_rig():
    scene = load_scene(DEFAULT_SCENE)
    assert [light.name for light in scene.lights] == ["red", "blue", "white"]
    assert scene.rig_path == default_rig_path(DEFAULT_SCENE)
    assert scene.notice is None


def test_a_malformed_rig_the_user_named_is_an_error_naming_the_file(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(RigError, match=f"^{re.escape(str(bad))}: not valid JSON"):
        load_scene(DEFAULT_SCENE, bad)


def test_a_malformed_scene_rig_falls_back_to_the_default_rig(tmp_path):
    for name in ("scene.obj", "scene.mtl", "scene_texture.png"):
        shutil.copy(DEFAULT_SCENE.parent / name, tmp_path / name)
    (tmp_path / "scene_rig.json").write_text(json.dumps({"version": 1, "ambient": [0, 0, 0], "lights": 3}))
    scene = load_scene(tmp_path / "scene.obj")
    assert len(scene.lights) == 3 and scene.notice.error and "default rig" in scene.notice.text


def test_obj_warnings_become_the_scene_notice(tmp_path):
    obj = tmp_path / "quad.obj"
    obj.write_text("mtllib missing.mtl\nv 0 0 0\nv 1 0 0\nv 1 0 -1\nvn 0 1 0\nf 1//1 2//1 3//1\n")
    scene = load_scene(obj)
    assert scene.notice.error and "missing.mtl" in scene.notice.text


def test_apply_makes_the_edits_in_order_and_turns_a_refused_value_into_a_notice_when_asked(floor):
    scene = Scene(floor(1, 10.0))
    light, count = scene.lights[0], len(scene.lights)
    scene.apply(
        [
            Edit(Scene.add_light, ((1.0, 1.0, 1.0),)),
            Edit(Scene.select, (0,)),
            Edit(Scene.update_light, (0,), {"radius": -1.0}, refused="light 1"),
        ]
    )
    assert len(scene.lights) == count + 1 and scene.selected == 0 and scene.lights[0] == light
    assert scene.notice.error and scene.notice.text.startswith("light 1: ") and "radius" in scene.notice.text
    with pytest.raises(ValueError, match="radius"):
        scene.apply([Edit(Scene.update_light, (0,), {"radius": -1.0})])


def test_the_view_mode_starts_on_vertex_lighting_cycles_both_ways_and_refuses_an_unknown_mode(floor):
    scene = scene_with(floor)
    assert scene.view_mode == "vertex" and scene.split == 0.5
    scene.cycle_view_mode()
    scene.cycle_view_mode()
    assert scene.view_mode == "split"
    scene.cycle_view_mode(-1)
    scene.cycle_view_mode(-1)
    scene.cycle_view_mode(-1)
    assert scene.view_mode == "difference"
    with pytest.raises(ValueError, match="view_mode: expected one of vertex, exact, split, difference"):
        scene.set_view_mode("phong")
    assert scene.view_mode == "difference"


def test_the_split_divider_stays_within_the_window_and_ignores_a_non_finite_position(floor):
    scene = scene_with(floor)
    scene.set_split(0.3)
    scene.set_split(float("nan"))
    assert scene.split == 0.3
    scene.set_split(1.7)
    assert scene.split == 1.0
    scene.set_split(-2.0)
    assert scene.split == 0.0
