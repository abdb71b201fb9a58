"""The status line's refusals as a user meets them (issue 22): named as the panel names the field,
and gone once the value typed there is accepted; typed through the X server (xdotool)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.model.scene import Edit, Scene, load_scene
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_first_minutes_window import SCENE_SPOT, ItemRects, XInput
from tests.test_viewer_redraw_window import run_until_idle
from tests.test_viewer_window import SIZE


def type_into(x: XInput, items: ItemRects, label: str, text: str) -> None:
    x.click(*items.start(label))
    x.key("ctrl+a")
    x.run("type", "--", text, frames=len(text) + 3)  # imgui takes in a few typed characters a frame
    x.key("Return")
    x.move(*SCENE_SPOT)


def test_a_refused_target_is_named_as_the_panel_shows_it_and_cleared_when_a_good_value_is_typed(
    open_viewer, monkeypatch
):
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    items = ItemRects(monkeypatch, "input_text", "checkbox")
    x = XInput(open_viewer(scene, SIZE))
    type_into(x, items, "target (Enter)", "0")
    assert scene.notice.error and scene.notice.text == "target: must be finite and > 0, got 0.0", scene.notice
    type_into(x, items, "target (Enter)", "0.05")
    x.click(*items.center("auto:"))
    assert scene.target_error == 0.05 and scene.auto_tessellation
    assert scene.notice is None or not scene.notice.error, scene.notice


def test_a_refused_max_edge_says_max_edge_and_a_later_accepted_one_clears_it(open_viewer, monkeypatch):
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    items = ItemRects(monkeypatch, "input_text")
    x = XInput(open_viewer(scene, SIZE))
    type_into(x, items, "max edge (Enter)", "-2")
    assert scene.notice.error and "max edge: must be finite and > 0, got -2.0" in scene.notice.text, scene.notice
    assert "max_edge" not in scene.notice.text
    type_into(x, items, "max edge (Enter)", "4")
    assert scene.max_edge == 4.0 and scene.notice is None, scene.notice


def test_a_success_clears_only_the_refusal_about_its_own_field(floor):
    scene = Scene(floor(4))
    target = Edit(Scene.set_target_error, (0.0,), refused="target", code_name="target_error")
    scene.apply([target])
    assert scene.notice.text == "target: must be finite and > 0, got 0.0" and scene.notice.about == "target"
    scene.apply([Edit(Scene.update_light, (0,), {"radius": 2.0}, refused="light 1")])  # another field
    assert scene.notice is not None and scene.notice.about == "target"
    scene.apply([Edit(Scene.set_target_error, (0.05,), refused="target", code_name="target_error")])
    assert scene.notice is None and scene.target_error == 0.05


def test_a_message_that_is_not_a_refusal_stays_after_an_accepted_value(floor):
    scene = Scene(floor(4))
    scene.notify("rig saved to r.json")
    scene.apply([Edit(Scene.set_target_error, (0.05,), refused="target", code_name="target_error")])
    assert scene.notice.text == "rig saved to r.json"


def test_a_model_file_typed_into_the_screenshot_folder_beside_open_is_said_at_once_and_cleared_by_a_folder(
    open_viewer, monkeypatch, tmp_path
):
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    items = ItemRects(monkeypatch, "input_text_with_hint")
    x = XInput(open_viewer(scene, SIZE))
    monkeypatch.chdir(tmp_path)  # short relative names: xdotool's typing outruns a long one
    (tmp_path / "b.ply").write_text("ply\n")
    (tmp_path / "shots").mkdir()
    type_into(x, items, "##screenshots", "b.ply")
    assert scene.notice is not None and scene.notice.error, (scene.screenshot_folder, scene.notice)
    assert scene.notice.text == "screenshot folder: b.ply is a file, not a folder (to open a model: Open...)"
    type_into(x, items, "##screenshots", "shots")
    assert scene.screenshot_folder == Path("shots") and scene.notice is None, scene.notice


def test_the_idle_word_at_the_end_of_the_fps_line_does_not_print_over_it_at_1280x720(open_viewer, monkeypatch):
    items = ItemRects(monkeypatch, "text", "text_disabled")
    viewer = open_viewer(load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1]), (1280, 720))
    run_until_idle(viewer)
    ends = {label: items.rects[label][2] for label in items.rects if " fps, frame " in label}  # every frame's line
    assert ends and max(ends.values()) < items.rects["idle"][0], (ends, items.rects["idle"])


def test_a_position_typed_far_from_the_origin_is_kept_to_the_last_digit_and_the_other_coordinates_too(
    open_viewer, floor, monkeypatch
):
    """A light over a small floor at x = z = 1e6: its x typed in the panel lands where typed (a float32
    field would have rounded it to 1/16), y and z stay as they were, bit for bit."""
    import lighting

    base = floor(16, 0.08)
    mesh = lighting.Mesh(base.positions + np.array([1e6, 0.0, 1e6]), base.normals, base.triangles)
    start = (1e6 + 0.013, 0.021, 1e6 - 0.007)
    scene = Scene(mesh, [lighting.PointLight(start, radius=0.05)], (0.1, 0.1, 0.1))
    items = ItemRects(monkeypatch, "input_double")
    x = XInput(open_viewer(scene, SIZE))
    type_into(x, items, "##position 0", "1000000.031")
    assert scene.lights[0].position == (1000000.031, start[1], start[2]), scene.lights[0].position
    type_into(x, items, "##position 1", "abc")  # not a number: imgui keeps the field as it was
    assert scene.lights[0].position == (1000000.031, start[1], start[2])


def test_a_click_into_the_radius_field_takes_what_is_typed_and_the_scene_keys_do_not(open_viewer, monkeypatch):
    """One click (no drag) into a drag field makes it a text field, as the typed fields are: "2.5"
    sets the radius, its digits do not select lights 2 and 5."""
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    items = ItemRects(monkeypatch, "drag_float")
    x = XInput(open_viewer(scene, SIZE))
    assert scene.selected == 0
    type_into(x, items, "radius", "2.5")
    assert scene.lights[0].radius == 2.5 and scene.selected == 0, (scene.lights[0].radius, scene.selected)
