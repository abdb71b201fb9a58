"""What a new user meets in the first minutes, in the real window: dragging lights over the
floor, the views F and R, the keyboard and the panel (issue 10). Checked on the scene and on
screenshots; input goes through the viewer's glfw callbacks (or the X server, with xdotool)."""

from __future__ import annotations

import numpy as np
import pytest

from app.gl.markers import display_color
from app.model.picking import project
from app.model.scene import Scene, load_scene
from tests.conftest import DEFAULT_SCENE
from tests.test_viewer_window import SIZE, drag, render


@pytest.fixture
def room() -> Scene:
    """The bundled room with its red, blue and white lights, panel hidden."""
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    return scene


def line_pixel_near(image: np.ndarray, x: float, y: float, color: np.ndarray, reach: int = 3) -> bool:
    """Whether a pixel of `color` (within 4 levels) lies within `reach` pixels of (x, y)."""
    xi, yi = round(x), round(y)
    window = image[yi - reach : yi + reach + 1, xi - reach : xi + reach + 1]
    return bool((np.abs(window - color).max(axis=2) <= 4).any())


def test_dragging_the_red_light_down_the_screen_slides_it_over_the_floor_with_a_drop_line(open_viewer, room):
    scene = room
    viewer = open_viewer(scene, SIZE)
    red = scene.lights[0]
    x, y, _ = project(scene.camera, np.array(red.position), *SIZE)
    drag(viewer, (x, y), (0.0, 120.0))
    image = render(viewer)

    moved = np.array(scene.lights[0].position)
    floor_y = scene.mesh.bounds[0][1]
    assert moved[1] == pytest.approx(red.position[1], abs=1e-9)  # it kept its height: 0.5 above the floor
    assert project(scene.camera, moved, *SIZE)[:2] == pytest.approx((x, y + 120.0), abs=1e-6)
    # the drop line: the light's color between the light and its foot on the floor, and the foot dot
    color = np.array(display_color(red.color)) * 255
    foot = np.array([moved[0], floor_y, moved[2]])
    for t in (0.3, 0.5, 0.7):
        at = project(scene.camera, moved + t * (foot - moved), *SIZE)
        assert line_pixel_near(image, at[0], at[1], color), t
    fx, fy, _ = project(scene.camera, foot, *SIZE)
    assert line_pixel_near(image, fx, fy, color, reach=1)


def test_a_window_too_large_for_memory_is_refused_at_once_with_its_size_and_the_limit():
    from app.gl.window import WindowError, open_window

    with pytest.raises(WindowError, match=r"^a 9000x9000 window needs about 1\.1 GiB .* limit of 1 GiB"):
        open_window(9000, 9000, "too large", visible=False)


def test_a_window_larger_than_the_gl_viewport_is_refused_naming_both_sizes(monkeypatch):
    from app.gl import window

    monkeypatch.setattr(window.GL, "glGetIntegerv", lambda name: (1024, 1024))
    with pytest.raises(window.WindowError, match=r"^a 1280x720 window is larger than this OpenGL draws \(1024x1024"):
        window.open_window(1280, 720, "too wide", visible=False)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--size", "-5x10"], "--size: width and height must lie in 1..16384, got '-5x10'"),
        (["--frames", "-3"], "--frames: expected a whole number >= 1, got '-3'"),
        (["report", "--max-edges", "-1,2", "--no-gl"], "--max-edges: expected finite numbers > 0"),
    ],
)
def test_a_negative_value_is_refused_by_its_own_check_not_as_a_missing_argument(capsys, argv, says):
    from app.main import main

    try:
        status = main(argv)
    except SystemExit as e:  # argparse's usage error
        status = e.code
    err = capsys.readouterr().err
    assert status == 2 and says in err and "expected one argument" not in err, err


@pytest.mark.parametrize("command", [[], ["report", "--no-gl"]])
def test_a_scene_that_cannot_be_loaded_is_named_once(capsys, tmp_path, command):
    from app.main import main

    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv x 0 0\nf 1 2 3\n")
    assert main([*command[:1], str(bad), *command[1:]]) == 2
    err = capsys.readouterr().err
    assert err.count(str(bad)) == 1 and f"cannot load {bad}:2: v: bad number 'x'" in err, err
