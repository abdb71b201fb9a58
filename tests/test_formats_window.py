"""The viewer opens every format the loader reads, lit and framed: a screenshot of a corpus file of
each format shows the model's lit surface in the view, beside the panel."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app.main import main

pytestmark = pytest.mark.window
CORPUS = Path(__file__).parent / "data" / "formats"
FILES = ["ply/grid_binary_le_normals_uvs.ply", "stl/sphere_binary_solid_header.stl", "off/cube_quads_colors.off"]
FILES += ["gltf/sphere_interleaved_image.glb", "gltf/box_external/box.gltf"]


@pytest.mark.parametrize("name", FILES)
def test_the_viewer_opens_a_file_of_each_format_lit_and_framed(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # the GLB's image goes to the cache
    shot = tmp_path / "shot.png"
    assert main([str(CORPUS / name), "--screenshot", str(shot), "--size", "640x360"]) == 0
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    view = pixels[40:-40, 380:-40]  # right of the panel, inside the frame's margins
    background = np.median(pixels[5:15, -15:-5].reshape(-1, 3), axis=0)
    surface = np.abs(view - background).max(axis=2) > 40
    assert 0.05 < surface.mean() < 0.98, f"{surface.mean():.1%} of the view shows the model"
    lit = view[surface].max(axis=1)
    assert lit.max() >= 150 and np.median(lit) > 50  # lit where a light reaches it, not a dark silhouette


# ----- opening another model in the same window ------------------------------------------------


def _room():
    from app.model.scene import load_scene
    from tests.builders import DEFAULT_SCENE

    return load_scene(DEFAULT_SCENE, aspect=640 / 360)


def test_a_file_dropped_on_the_window_opens_in_place_of_the_scene_with_its_rig_and_texture(
    open_viewer, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from lighting.io.rig import Rig, save_rig
    from lighting.light import PointLight

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    model = tmp_path / "ball.glb"
    model.write_bytes((CORPUS / "gltf" / "sphere_interleaved_image.glb").read_bytes())
    rig = Rig([PointLight((1, 2, 9), (0.2, 1.0, 0.2), 20.0)], (0.1, 0.1, 0.1))
    save_rig(tmp_path / "ball_rig.json", rig)
    room = _room()
    viewer = open_viewer(room, (640, 360))
    viewer.step()
    viewer.on_drop([str(model)])
    pixels = viewer.screenshot()
    scene = viewer.scene
    assert scene is not room and scene.path == model and scene.mesh.triangle_count == 36
    assert scene.lights == list(rig.lights) and viewer.texture is not None
    assert scene.recent_files == [model, room.path] and scene.notice.text == f"opened {model}"
    assert viewer.engine is not None and viewer.controls.scene is scene
    view = pixels[40:-40, 380:-40].astype(float)
    green = (view[..., 1] - view[..., 0] > 60) & (view[..., 1] - view[..., 2] > 60)
    assert green.mean() > 0.02  # the green light of its rig, on the textured ball


def test_a_file_that_cannot_be_opened_is_a_red_status_line_and_the_scene_stays(open_viewer, tmp_path: Path) -> None:
    bad = tmp_path / "empty.stl"
    bad.write_text("solid x\nendsolid x\n")
    room = _room()
    viewer = open_viewer(room, (640, 360))
    viewer.step()
    before = viewer.screenshot()
    viewer.on_drop([str(bad)])
    after = viewer.screenshot()
    assert viewer.scene is room and room.notice.error
    assert room.notice.text == f"cannot open {bad}: no faces: nothing to draw (no facet); scene.obj kept"
    assert np.array_equal(before[:, 400:], after[:, 400:])  # the room is drawn as before


def test_the_panels_open_field_opens_the_typed_file_and_offers_the_recent_ones(
    open_viewer, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tests.test_viewer_first_minutes_window import Drawn, XInput

    room = _room()
    path = CORPUS / "stl" / "cube_ascii.stl"
    room.open_field = str(path)
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(room, (1280, 720)))
    assert ("button", "Open") not in drawn.items  # shown on demand: the panel's layout is kept
    x.click(*drawn.center("button", "Open..."))
    x.click(*drawn.center("button", "Open"))
    x.frames(2)
    assert x.viewer.scene.path == path and x.viewer.scene.mesh.triangle_count == 12
    assert x.viewer.scene.recent_files == [path, room.path]


def test_several_files_dropped_at_once_open_the_first_and_say_the_others_were_not(open_viewer, tmp_path: Path) -> None:
    first, second = tmp_path / "a.stl", tmp_path / "b.stl"
    for path in (first, second):
        path.write_bytes((CORPUS / "stl" / "cube_ascii.stl").read_bytes())
    viewer = open_viewer(_room(), (640, 360))
    viewer.step()
    viewer.on_drop([str(first), str(second)])
    viewer.step()
    assert viewer.scene.path == first
    assert viewer.scene.notice.text == f"opened {first} (the first of 2 files dropped: one model at a time)"
    viewer.on_drop([str(second)])  # one file alone: no such words
    viewer.step()
    assert viewer.scene.path == second and viewer.scene.notice.text == f"opened {second}"
