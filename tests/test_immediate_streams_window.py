"""Windowed: every immediate-mode stream (the tutorial's glColor3f / glTexCoord2f / glVertex3f,
the pointer entry points, glArrayElement) draws the bundled scene in exactly the same pixels,
lit and textured, untextured, and as the flat heat map; the tutorial's stream is the reference.

One hidden window (the report's FrameTimer: the viewer's lit draw, back faces culled) for the
module; it fails, never skips, without a display.
"""

from __future__ import annotations

from collections.abc import Iterator
from functools import partial

import numpy as np
import pytest

import lighting
from app.gl.frame_timing import FrameTimer
from app.gl.gl_view import begin_scene, cull_back_faces
from app.gl.render_immediate import STREAMS, ImmediateRenderer
from app.gl.screenshot import read_pixels
from app.model.heatmap import heat_colors
from app.model.scene import Scene, load_scene
from tests.builders import DEFAULT_SCENE

pytestmark = pytest.mark.window

SIZE = (640, 360)
REFERENCE = "tutorial"


@pytest.fixture(scope="module")
def scene() -> Scene:
    return load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])


@pytest.fixture(scope="module")
def timer(scene: Scene) -> Iterator[FrameTimer]:
    with FrameTimer(scene.mesh, SIZE) as timer:
        yield timer


def lit_colors(scene: Scene, mesh: lighting.Mesh, ambient: tuple[float, float, float]) -> np.ndarray:
    """The scene's lighting of `mesh` for display: (V, 3) float32 in [0, 1]."""
    return np.clip(lighting.Lighting(mesh).update(scene.lights, ambient), 0.0, 1.0).astype(np.float32)


def frame(timer: FrameTimer, scene: Scene, draw) -> np.ndarray:
    """One frame of `draw()` from the scene's camera, back faces culled, read back."""
    assert begin_scene(scene.camera, scene.mesh.frame, *timer.size)
    cull_back_faces(True)
    if timer.texture is not None:
        timer.texture.bind()
    draw()
    if timer.texture is not None:
        timer.texture.unbind()
    cull_back_faces(False)
    return read_pixels(*timer.size)


def streams_frames(timer: FrameTimer, scene: Scene, draws, textured: bool = True) -> dict[str, list[np.ndarray]]:
    """For each stream, a fresh renderer of the scene's mesh and the frames of `draws`, a list of
    functions of the renderer each making one draw call."""
    shots = {}
    for stream in STREAMS:
        renderer = ImmediateRenderer(scene.mesh, textured=textured, stream=stream)
        shots[stream] = [frame(timer, scene, partial(d, renderer)) for d in draws]
    return shots


def assert_all_like_the_tutorial(shots: dict[str, list[np.ndarray]]) -> None:
    reference = shots[REFERENCE]
    assert all(image.std() > 10 for image in reference)  # pictures, not blanks
    for stream, images in shots.items():
        for k, (image, expected) in enumerate(zip(images, reference, strict=True)):
            differing = int(np.any(image != expected, axis=2).sum())
            assert differing == 0, f"{stream} frame {k}: {differing} pixels differ from the tutorial's stream"


def test_the_streams_are_named_and_the_tutorials_literal_calls_are_one_of_them():
    assert REFERENCE in STREAMS and len(set(STREAMS)) == len(STREAMS) >= 3


def test_an_unknown_stream_is_refused_naming_the_option(scene):
    with pytest.raises(ValueError, match="stream: expected one of compiled, elements, pointers, tutorial, got 'fast'"):
        ImmediateRenderer(scene.mesh, textured=True, stream="fast")


def test_every_stream_draws_the_lit_textured_scene_in_the_tutorials_pixels_and_follows_a_color_change(timer, scene):
    assert timer.texture is not None
    first = lit_colors(scene, scene.mesh, scene.ambient)
    second = lit_colors(scene, scene.mesh, (0.5, 0.1, 0.3))
    shots = streams_frames(
        timer,
        scene,
        [
            lambda r: r.draw(first, changed=True),
            lambda r: r.draw(second, changed=True),  # the colors taken in again
            lambda r: r.draw(first, changed=False),  # not changed: the second colors stay
        ],
    )
    assert_all_like_the_tutorial(shots)
    a, b, kept = shots[REFERENCE]
    assert np.any(a != b) and np.array_equal(b, kept)


def test_every_stream_draws_an_untextured_mesh_in_the_tutorials_pixels(timer, scene):
    colors = lit_colors(scene, scene.mesh, scene.ambient)
    texture, timer.texture = timer.texture, None  # no texture bound, no texture coordinates sent
    try:
        shots = streams_frames(timer, scene, [lambda r: r.draw(colors, changed=True)], textured=False)
    finally:
        timer.texture = texture
    assert_all_like_the_tutorial(shots)


def test_every_stream_draws_the_flat_heat_map_in_the_tutorials_pixels_after_the_lit_scene(timer, scene):
    lit = lit_colors(scene, scene.mesh, scene.ambient)
    count = scene.mesh.triangle_count
    heat = heat_colors(np.linspace(0.0, 1.0, count), 1.0)
    cooler = heat_colors(np.linspace(0.0, 0.5, count), 1.0)
    texture, timer.texture = timer.texture, None  # the viewer draws the heat map untextured
    try:
        shots = streams_frames(
            timer,
            scene,
            [
                lambda r: r.draw(lit, changed=True),
                lambda r: r.draw_flat(heat, changed=True),
                lambda r: r.draw_flat(cooler, changed=True),
                lambda r: r.draw_flat(heat, changed=False),  # not changed: the cooler colors stay
            ],
        )
    finally:
        timer.texture = texture
    assert_all_like_the_tutorial(shots)
    lit_shot, hot, cool, kept = shots[REFERENCE]
    assert np.any(lit_shot != hot) and np.any(hot != cool) and np.array_equal(cool, kept)


def test_only_the_compiled_stream_runs_the_compiled_loop_and_it_is_the_default(timer, scene, monkeypatch):
    from app.gl import element_loop

    calls = []
    original = element_loop.array_elements
    monkeypatch.setattr(element_loop, "array_elements", lambda *args: calls.append(args) or original(*args))
    colors = lit_colors(scene, scene.mesh, scene.ambient)
    ran = {}
    for stream in STREAMS:
        calls.clear()
        frame(timer, scene, lambda s=stream: ImmediateRenderer(scene.mesh, textured=True, stream=s).draw(colors, True))
        ran[stream] = len(calls)
    assert ran == {"compiled": 1, "elements": 0, "pointers": 0, "tutorial": 0}
    assert STREAMS[0] == "compiled"
