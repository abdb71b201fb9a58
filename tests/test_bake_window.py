"""The panel's Bake button writes the mesh as drawn with the colors on screen, and says where."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from plyfile import PlyData

from app.model.bake import displayed_colors
from app.model.scene import load_scene
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_first_minutes_window import Drawn, XInput
from tests.test_viewer_window import SIZE

pytestmark = pytest.mark.window


def test_the_bake_button_writes_the_displayed_colors_into_the_screenshot_folder_and_says_so(
    open_viewer, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel, scene.screenshot_folder = True, tmp_path
    assert scene.show_level(2.0)  # a finer level than authored: the mesh as drawn is what is baked
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(scene, SIZE))
    x.click(*drawn.center("button", "Bake"))
    (written,) = tmp_path.glob("scene_lit-*.ply")
    assert scene.notice is not None and not scene.notice.error
    assert scene.notice.text.startswith(f"lighting baked into {written}")
    vertex = PlyData.read(written)["vertex"]
    rgb = np.stack([vertex[c] for c in ("red", "green", "blue")], axis=1) / 255.0
    assert len(rgb) == scene.mesh.vertex_count > load_scene(DEFAULT_SCENE).mesh.vertex_count
    assert np.abs(rgb - displayed_colors(scene)).max() <= 1 / 255 + 1e-9
