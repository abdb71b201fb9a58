"""Undo and redo of light and ambient edits, and the unsaved lights kept across quitting (headless)."""

from __future__ import annotations

import glfw
import numpy as np
import pytest

from app.model.autosave import autosave_path, keep_unsaved, restore_unsaved
from app.model.history import History, LightState
from app.model.picking import project
from app.model.scene import load_scene
from app.ui.controls import Controls
from tests.builders import LIGHTS, SIZE

CTRL = glfw.MOD_CONTROL


def key(c: Controls, k: int, mods: int = 0) -> None:
    c.key(k, glfw.PRESS, mods)


def test_a_drag_of_many_moves_is_one_step_undone_by_ctrl_z_and_redone_by_ctrl_shift_z_and_ctrl_y(controls):
    c = controls
    x, y, _ = project(c.scene.camera, np.array(LIGHTS[0].position), *SIZE)
    c.cursor_moved(x, y)
    c.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, 0)
    for k in range(1, 11):
        c.cursor_moved(x + 6 * k, y + 3 * k)
    c.mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, 0)
    dragged = c.scene.lights[0]
    assert dragged.position != LIGHTS[0].position
    key(c, glfw.KEY_Z, CTRL)
    assert c.scene.lights == LIGHTS  # the whole drag, in one step
    key(c, glfw.KEY_Z, CTRL | glfw.MOD_SHIFT)
    assert c.scene.lights[0] == dragged
    key(c, glfw.KEY_Z, CTRL)
    key(c, glfw.KEY_Y, CTRL)
    assert c.scene.lights[0] == dragged
    key(c, glfw.KEY_Y, CTRL)  # nothing left to redo
    assert c.scene.lights[0] == dragged and c.scene.notice.text == "nothing to redo"
    key(c, glfw.KEY_Z)  # Z alone is no command
    assert c.scene.lights[0] == dragged


def test_radius_color_add_remove_on_off_and_ambient_are_each_undone_in_reverse_order(controls):
    c, scene = controls, controls.scene
    states = [scene.light_state()]
    edits = [
        lambda: c.char(ord("+")),
        lambda: scene.update_light(0, color=(0.0, 1.0, 0.0)),
        lambda: c.char(ord("n")),
        lambda: key(c, glfw.KEY_DELETE),
        lambda: key(c, glfw.KEY_SPACE),
        lambda: scene.set_ambient((0.3, 0.2, 0.1)),
    ]
    for edit in edits:
        scene.history.seal()  # as between two gestures
        edit()
        assert scene.light_state() != states[-1]
        states.append(scene.light_state())
    for state in reversed(states[:-1]):
        key(c, glfw.KEY_Z, CTRL)
        assert scene.light_state() == state
    for state in states[1:]:
        key(c, glfw.KEY_Y, CTRL)
        assert scene.light_state() == state


def test_the_history_skips_steps_that_changed_nothing_and_keeps_at_most_max_steps():
    light = LIGHTS[0]
    history = History(max_steps=3)
    states = [LightState((light,), (float(k), 0.0, 0.0)) for k in range(6)]
    for before in states[:-1]:
        history.before_edit(before)
        history.seal()
    assert history.undo(states[-1]) == states[4]
    assert history.undo(states[4]) == states[3] and history.undo(states[3]) == states[2]
    assert history.undo(states[2]) is None  # older steps were dropped
    with pytest.raises(ValueError, match="max_steps"):
        History(max_steps=0)


def test_unsaved_lights_are_kept_in_the_user_folder_restored_on_the_next_open_and_never_beside_the_scene(tmp_path):
    obj = tmp_path / "scene" / "room.obj"
    obj.parent.mkdir()
    obj.write_text("v -2 0 -2\nv 2 0 -2\nv 2 0 2\nv -2 0 2\nvn 0 1 0\nf 1//1 3//1 2//1\nf 1//1 4//1 3//1\n")
    folder = tmp_path / "state"
    scene = load_scene(obj)
    assert keep_unsaved(scene, folder) is None and not folder.exists()  # nothing edited: nothing kept
    scene.move_light(0, np.array([0.25, 1.5, 0.25]))
    kept = keep_unsaved(scene, folder)
    assert kept == autosave_path(obj, folder) and kept.is_file()
    assert sorted(p.name for p in obj.parent.iterdir()) == ["room.obj"]  # the scene's folder untouched
    again = load_scene(obj)
    assert restore_unsaved(again, folder)
    assert again.lights == scene.lights and "restored the unsaved lights" in again.notice.text
    again.undo()  # back to the scene's own lights
    assert again.lights == load_scene(obj).lights and not again.unsaved
    assert keep_unsaved(again, folder) is None and not kept.exists()  # quitting saved: the kept file goes
