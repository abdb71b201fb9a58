"""Save rig as a user meets it (issue 22): on the bundled scene it writes into the current directory,
never over the rig shipped in the checkout, and the numbers typed in the panel are saved as typed."""

from __future__ import annotations

import json

from app.model.scene import DEFAULT_SCENE, default_rig_path, load_scene
from tests.test_panel_layout_window import scroll_to_the_end
from tests.test_viewer_first_minutes_window import SCENE_SPOT, Drawn, ItemRects, XInput
from tests.test_viewer_window import SIZE


def test_save_rig_on_the_bundled_scene_writes_the_current_directory_and_keeps_the_shipped_rig(
    open_viewer, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    shipped = default_rig_path(DEFAULT_SCENE)
    original = shipped.read_bytes()
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    assert scene.rig_path == shipped
    items = ItemRects(monkeypatch, "color_edit3")
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(scene, SIZE))
    try:
        x.scroll_panel(3)  # the ambient color in view, clear of the status line
        x0, y0, _, y1 = items.rects["ambient"]  # its first component, red: ctrl+click types into it
        x.move(x0 + 20, (y0 + y1) / 2)
        x.run("keydown", "ctrl", frames=1)
        x.run("click", 1, frames=2)
        x.run("keyup", "ctrl", frames=2)
        x.key("ctrl+a")
        x.run("type", "0.3")
        x.key("Return")
        x.move(*SCENE_SPOT)
        assert scene.ambient[0] == 0.3, scene.ambient
        scroll_to_the_end(x)
        x.click(*drawn.center("button", "Save rig"))
        x.move(*SCENE_SPOT)
        assert shipped.read_bytes() == original
    finally:
        shipped.write_bytes(original)  # whatever happened, the checkout keeps its rig
    saved = tmp_path / shipped.name
    assert scene.notice.text == f"rig saved to {saved}" and not scene.notice.error
    assert scene.rig_path == saved  # the field shows where it went
    text = saved.read_text()
    assert json.loads(text)["ambient"][0] == 0.3 and "0.30000001" not in text
