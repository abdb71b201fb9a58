"""The mesh's draw stage (app.gl.mesh_draw) in a real GL context: it decides scene changes and
returns them as edits, never making them itself; the viewer hands the panel's state to Controls
as one frozen value."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from app.gl.gl_view import begin_scene
from app.gl.mesh_draw import Frame, MeshDraw
from app.model.scene import Scene, load_scene
from app.ui.controls import PanelState
from app.ui.panel import PANEL_WIDTH
from tests.builders import DEFAULT_SCENE

pytestmark = pytest.mark.window

SIZE = (960, 540)


def lit(scene: Scene) -> np.ndarray:
    return np.full((scene.mesh.vertex_count, 3), 0.5, dtype=np.float32)


def test_where_the_per_pixel_view_cannot_run_the_stage_draws_vertex_lighting_and_returns_the_switch(open_viewer):
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, SIZE)
    viewer.step()
    stage = MeshDraw(scene.mesh, None, "compiled", "per-pixel view off: no GLSL 1.20 here")
    try:
        scene.view_mode = "split"
        assert begin_scene(scene.camera, scene.mesh.frame, *SIZE)
        edits = stage.draw(scene, Frame(lit(scene), True, None, SIZE))
        assert scene.view_mode == "split" and scene.notice is None  # the stage edited nothing
        assert [edit.method for edit in edits] == [Scene.set_view_mode, Scene.notify]
        scene.apply(edits)
        assert scene.view_mode == "vertex" and scene.notice.text == "per-pixel view off: no GLSL 1.20 here"
    finally:
        stage.close()


def test_the_render_path_probe_returns_the_measured_times_for_the_viewer_to_apply(open_viewer):
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, SIZE)
    viewer.step()
    assert scene.measured_frame_ms is None  # the viewer's own probe is under way
    stage = MeshDraw(scene.mesh, None, "compiled", None)
    try:
        for _ in range(100):
            assert begin_scene(scene.camera, scene.mesh.frame, *SIZE)
            edits = stage.draw(scene, Frame(lit(scene), False, None, SIZE))
            if edits:
                break
        assert scene.measured_frame_ms is None  # measured, but not yet told
        (edit,) = edits
        assert edit.method is Scene.set_frame_ms and edit.args[0] is scene.mesh
        scene.apply(edits)
        assert set(scene.measured_frame_ms) == {"immediate", "arrays"}
        assert stage.renderer.name == scene.render_path  # the faster one kept
    finally:
        stage.close()


def test_the_viewer_hands_controls_the_panels_rectangle_as_one_frozen_value(open_viewer):
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, SIZE)
    for _ in range(3):
        viewer.step()
    panel = viewer.controls.panel
    assert isinstance(panel, PanelState) and not panel.wants_mouse and not panel.popup_open
    x0, _, x1, y1 = panel.rect
    assert x0 < 20 and x1 == pytest.approx(x0 + PANEL_WIDTH) and y1 > SIZE[1] / 2
    with pytest.raises(dataclasses.FrozenInstanceError):
        panel.rect = None
    scene.show_panel = False
    viewer.step()
    assert viewer.controls.panel.rect is None
