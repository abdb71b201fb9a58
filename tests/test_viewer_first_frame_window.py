"""The first frame goes out before the background error readout starts (they would share the cores)."""

from __future__ import annotations

from app.model.scene import load_scene
from tests.builders import DEFAULT_SCENE


def test_the_error_readout_is_asked_for_on_the_second_frame_not_during_the_first(open_viewer):
    viewer = open_viewer(load_scene(DEFAULT_SCENE))
    viewer.step()
    assert not viewer.watch.computing and viewer.watch.reading is None
    viewer.step()
    assert viewer.watch.computing or viewer.watch.reading is not None
