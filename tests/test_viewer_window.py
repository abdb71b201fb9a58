"""Windowed tests: the real viewer in a real window (Xvfb in CI), checked on its screenshots.

They fail, never skip, without a display: opening the viewer raises WindowError.
Expected colors come from the scene (light colors, positions, radii, shading),
positions on screen from the camera's projection.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from dataclasses import replace

import glfw
import numpy as np
import pytest
from PIL import Image

import lighting
from app.gl.gl_view import BACKGROUND
from app.model.picking import project, ray_triangles
from app.model.scene import Scene, load_scene
from app.ui.panel import PANEL_WIDTH
from tests.builders import DEFAULT_SCENE, ROOT

pytestmark = pytest.mark.window

SIZE = (1280, 720)
#: Tall enough for every section of the panel without scrolling (at SIZE, those below the lights and
#: the first rows of the tessellation are scrolled into view).
TALL = (1280, 1000)


def render(viewer, frames: int = 3) -> np.ndarray:
    """A few frames (imgui lays its window out over two), then the last one."""
    for _ in range(frames - 1):
        viewer.step()
    return viewer.screenshot().astype(np.float64)


def patch(image: np.ndarray, x: float, y: float, r: int = 3) -> np.ndarray:
    """Median color of the (2r+1)^2 pixels around (x, y)."""
    xi, yi = round(x), round(y)
    return np.median(image[yi - r : yi + r + 1, xi - r : xi + r + 1].reshape(-1, 3), axis=0)


def on_screen(scene: Scene, point) -> tuple[float, float]:
    at = project(scene.camera, np.asarray(point, dtype=np.float64), *SIZE)
    assert at is not None and 10 <= at[0] <= SIZE[0] - 10 and 10 <= at[1] <= SIZE[1] - 10, (point, at)
    return at[0], at[1]


def hidden(mesh: lighting.Mesh, eye: np.ndarray, point: np.ndarray) -> bool:
    """True when a front-facing triangle (back faces are culled) lies between the eye and the point."""
    a, b, c = (mesh.positions[mesh.triangles[:, k]] for k in range(3))
    d = point - eye
    front = np.cross(b - a, c - a) @ d < 0
    t = ray_triangles(eye, d, a, b, c, parallel=1e-12)
    return bool((front & (t > 1e-6) & (t < 1 - 1e-4)).any())


def in_view(scene: Scene, point: np.ndarray, spread: float = 0.1) -> bool:
    """The point and its neighbours within `spread` on the floor are on screen and unoccluded."""
    eye = scene.camera.eye()
    for dx, dz in ((0, 0), (spread, 0), (-spread, 0), (0, spread), (0, -spread)):
        q = point + np.array([dx, 0.0, dz])
        at = project(scene.camera, q, *SIZE)
        if at is None or not (10 <= at[0] <= SIZE[0] - 10 and 10 <= at[1] <= SIZE[1] - 10):
            return False
        if hidden(scene.mesh, eye, q):
            return False
    return True


def floor_below(scene: Scene, position) -> np.ndarray:
    return np.array([position[0], scene.mesh.bounds[0][1], position[2]])


def floor_beside(scene: Scene, position) -> np.ndarray:
    """A floor point in the light's pool, clear of its drop line and foot point."""
    return floor_below(scene, position) + np.array([0.3, 0.0, 0.3])


def lit_color(point: np.ndarray, lights, ambient) -> np.ndarray:
    """The clamped color that shading gives a floor point (normal up) under these lights."""
    mesh = lighting.Mesh(point + np.array([[0, 0, 0], [1e-3, 0, 0], [0, 0, 1e-3]]), [[0, 1, 0]] * 3, [[0, 2, 1]])
    return np.clip(lighting.shade(mesh, lights, ambient)[0], 0, 1)


def cosine(a: np.ndarray, b: np.ndarray) -> float:
    return float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))


def drag(viewer, start: tuple[float, float], delta: tuple[float, float], mods: int = 0, steps: int = 10) -> None:
    """A left drag through the viewer's input handlers, one frame per motion event. The first
    frames let the window's own events arrive (X reports the real pointer when it maps it)."""
    for _ in range(2):
        viewer.step()
    x, y = start
    viewer.on_cursor(x, y)
    viewer.step()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.PRESS, mods)
    for k in range(1, steps + 1):
        viewer.on_cursor(x + delta[0] * k / steps, y + delta[1] * k / steps)
        viewer.step()
    viewer.on_mouse_button(glfw.MOUSE_BUTTON_LEFT, glfw.RELEASE, mods)


@pytest.fixture
def default_scene() -> Scene:
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    return scene


def test_default_scene_shows_each_light_color_where_it_lights_the_floor_and_ambient_elsewhere(
    open_viewer, default_scene
):
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    lights, ambient = list(scene.lights), scene.ambient
    lit = render(viewer)
    scene.lights = [replace(light, enabled=False) for light in lights]
    dark = render(viewer)
    scene.ambient = (0.0, 0.0, 0.0)
    black = render(viewer)

    assert [light.name for light in lights] == ["red", "blue", "white"]
    for light in lights:
        point = floor_beside(scene, light.position)
        assert in_view(scene, point), light.name
        gain = patch(lit, *on_screen(scene, point)) - patch(dark, *on_screen(scene, point))
        expected = lit_color(point, lights, ambient) - np.array(ambient)
        assert gain.max() > 60, (light.name, gain)
        assert cosine(gain, expected) > 0.97, (light.name, gain, expected)

    # floor vertices in view that no light reaches, nor any vertex of their triangles:
    # every pixel around them is ambient only
    mesh = scene.mesh
    lo, hi = mesh.bounds
    unlit = (lighting.shade(mesh, lights, ambient) == np.float32(ambient)).all(axis=1)
    ring_unlit = np.ones(mesh.vertex_count, dtype=bool)
    for corner in range(3):
        np.logical_and.at(ring_unlit, mesh.triangles[:, corner], unlit[mesh.triangles].all(axis=1))
    p = mesh.positions
    inner = (p[:, 1] == lo[1]) & (np.abs(p[:, [0, 2]]) < hi[[0, 2]] - 0.1).all(axis=1) & (mesh.normals[:, 1] > 0.99)
    unreached = [q for q in p[ring_unlit & inner] if in_view(scene, q)]
    assert len(unreached) >= 3
    for point in unreached:
        xy = on_screen(scene, point)
        assert np.abs(patch(lit, *xy) - patch(dark, *xy)).max() <= 1
        assert (patch(dark, *xy) - patch(black, *xy)).min() >= 8  # the ambient is drawn

    assert lit[3, 3] == pytest.approx(np.round(np.array(BACKGROUND) * 255), abs=1)


def test_the_panel_is_drawn_on_the_left_and_h_hides_it(open_viewer, default_scene):
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    bare = render(viewer)
    scene.show_panel = True
    with_panel = render(viewer)
    inside = (slice(12, SIZE[1] - 12), slice(12, PANEL_WIDTH + 8))
    outside = (slice(0, SIZE[1]), slice(PANEL_WIDTH + 20, SIZE[0]))
    changed = np.abs(with_panel - bare).max(axis=2) > 0
    assert changed[inside].mean() > 0.9
    assert not changed[outside].any()
    viewer.on_char(ord("h"))
    assert np.array_equal(render(viewer), bare)


def test_dragging_the_white_marker_slides_the_light_and_its_pool_with_the_cursor_at_its_height(
    open_viewer, default_scene
):
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    before = render(viewer)
    old = np.array(scene.lights[2].position)
    x, y, _ = project(scene.camera, old, *SIZE)
    delta = (-150.0, 50.0)
    drag(viewer, (x, y), delta)
    after = render(viewer)

    new = np.array(scene.lights[2].position)
    assert scene.selected == 2
    nx, ny, _ = project(scene.camera, new, *SIZE)
    assert (nx, ny) == pytest.approx((x + delta[0], y + delta[1]), abs=1e-6)
    assert new[1] == pytest.approx(old[1], abs=1e-12)
    assert np.linalg.norm(new - old) > 1.0
    assert [light.position for light in scene.lights[:2]] == [(-3.2, 0.5, 0.8), (3.6, 1.6, -3.6)]

    old_pool, new_pool = on_screen(scene, floor_beside(scene, old)), on_screen(scene, floor_beside(scene, new))
    assert (patch(before, *old_pool) - patch(after, *old_pool)).min() > 40
    assert (patch(after, *new_pool) - patch(before, *new_pool)).min() > 40


def test_shift_dragging_the_red_marker_raises_the_light_along_the_vertical(open_viewer, default_scene):
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    old = scene.lights[0].position
    x, y, _ = project(scene.camera, np.array(old), *SIZE)
    drag(viewer, (x, y), (0.0, -60.0), mods=glfw.MOD_SHIFT)
    new = scene.lights[0].position
    assert (new[0], new[2]) == (old[0], old[2]) and new[1] > old[1] + 0.3
    assert project(scene.camera, np.array(new), *SIZE)[1] == pytest.approx(y - 60, abs=0.5)


def test_a_drag_over_the_panel_does_not_orbit_the_camera(open_viewer, default_scene):
    scene = default_scene
    scene.show_panel = True
    viewer = open_viewer(scene, SIZE)
    render(viewer)
    yaw = scene.camera.yaw
    drag(viewer, (PANEL_WIDTH / 2, SIZE[1] - 40), (60.0, 0.0))
    assert scene.camera.yaw == yaw
    drag(viewer, (SIZE[0] - 100, SIZE[1] - 40), (60.0, 0.0))
    assert scene.camera.yaw != yaw


@pytest.mark.parametrize("textured", [True, False])
def test_immediate_and_arrays_paths_draw_the_same_image(open_viewer, default_scene, textured):
    scene = default_scene
    if not textured:
        m = scene.mesh
        scene.replace_mesh(lighting.Mesh(m.positions, m.normals, m.triangles))
    viewer = open_viewer(scene, SIZE)
    assert (viewer.texture is not None) == textured
    scene.set_render_path("immediate")
    immediate = render(viewer)
    scene.set_render_path("arrays")
    arrays = render(viewer)
    diff = np.abs(immediate - arrays)
    assert diff.max() <= 2 and diff.mean() < 0.01
    assert immediate.std() > 10  # a picture, not a blank


def test_a_zero_size_framebuffer_renders_nothing_and_survives_input(open_viewer, default_scene, monkeypatch):
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    normal = render(viewer)
    with monkeypatch.context() as m:  # what glfw reports for a minimised window
        m.setattr(glfw, "get_framebuffer_size", lambda _w: (0, 0))
        m.setattr(glfw, "get_window_size", lambda _w: (0, 0))
        assert viewer.screenshot().shape == (0, 0, 3)
        drag(viewer, (0.0, 0.0), (30.0, 30.0))
        viewer.on_scroll(0.0, 2.0)
        viewer.on_char(ord("f"))
        viewer.step()
    assert np.isfinite(scene.camera.target).all() and math.isfinite(scene.camera.distance)
    viewer.on_scroll(0.0, -2.0)
    assert np.abs(render(viewer) - normal).max() <= 1


@pytest.mark.parametrize("content", [None, b"this is not an image"])
def test_a_missing_or_unreadable_texture_draws_white_with_a_warning(open_viewer, tmp_path, capsys, content):
    if content is not None:
        (tmp_path / "stone.png").write_bytes(content)
    (tmp_path / "room.mtl").write_text("newmtl m\nmap_Kd stone.png\n")
    obj = "mtllib room.mtl\nusemtl m\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    obj += "vn 0 1 0\nf 1/1/1 2/2/1 3/3/1 4/4/1\n"
    (tmp_path / "room.obj").write_text(obj)
    scene = load_scene(tmp_path / "room.obj")
    scene.show_panel = False
    viewer = open_viewer(scene, SIZE)
    warning = capsys.readouterr().err
    assert "stone.png" in warning and "white" in warning
    assert scene.notice.error and "stone.png" in scene.notice.text
    assert viewer.texture is not None
    white = render(viewer)
    viewer.close()
    m = scene.mesh
    plain = Scene(lighting.Mesh(m.positions, m.normals, m.triangles), scene.lights, scene.ambient)
    plain.show_panel = False
    assert np.abs(render(open_viewer(plain, SIZE)) - white).max() <= 1


def test_p_saves_a_timestamped_screenshot_in_the_current_directory_and_says_where(
    open_viewer, floor, tmp_path, monkeypatch
):
    (tmp_path / "models").mkdir()
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    scene = Scene(floor(), path=tmp_path / "models" / "floor.obj")
    viewer = open_viewer(scene, (640, 360))
    viewer.step()
    viewer.on_char(ord("p"))
    frame = viewer.screenshot()
    (saved,) = (tmp_path / "work").glob("floor-*.png")
    with Image.open(saved) as image:
        assert np.array_equal(np.asarray(image), frame)
    assert not scene.notice.error and str(saved) in scene.notice.text
    assert not list((tmp_path / "models").iterdir())  # nothing beside the model (was: into assets/)
    scene.screenshot_folder = tmp_path / "shots"
    scene.screenshot_folder.mkdir()
    viewer.on_char(ord("p"))
    viewer.step()
    (chosen,) = scene.screenshot_folder.glob("floor-*.png")
    assert str(chosen) in scene.notice.text


def run_cli(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "app.main", *args], cwd=ROOT, capture_output=True, text=True, timeout=300, env=env
    )


def test_cli_screenshot_run_writes_the_png_and_prints_the_frame_time_split(tmp_path):
    out = tmp_path / "out.png"
    done = run_cli("--screenshot", str(out), "--frames", "4", "--stats", "--size", "960x540")
    assert done.returncode == 0, done.stderr
    with Image.open(out) as image:
        assert image.size == (960, 540)
        pixels = np.asarray(image).astype(int)
    assert (pixels[..., 0] - pixels[..., 2]).max() > 80  # the red pool
    assert (pixels[..., 2] - pixels[..., 0]).max() > 80  # the blue one
    assert all(word in done.stdout for word in ("shading", "drawing", "panel", "fps", "triangles 2194"))


NEGATIVE_RADIUS = {"name": "a", "position": [0, 1, 0], "color": [1, 1, 1], "radius": -1, "enabled": True}


@pytest.mark.parametrize(
    ("content", "says"),
    [
        ("{not json", "not valid JSON"),
        (json.dumps({"version": 1, "ambient": [0, 0, 0], "lights": [NEGATIVE_RADIUS]}), "radius"),
        (None, "no such file"),
        ("directory", "is a directory"),
    ],
)
def test_cli_with_a_named_rig_that_cannot_be_used_exits_2_with_one_line_and_no_screenshot(tmp_path, content, says):
    rig = tmp_path / "rig.json"
    if content == "directory":
        rig.mkdir()
    elif content is not None:
        rig.write_text(content)
    out = tmp_path / "o.png"
    done = run_cli("--lights", str(rig), "--screenshot", str(out), "--frames", "2")
    assert done.returncode == 2, done.stderr
    assert done.stderr.count("\n") == 1 and done.stderr.startswith(f"vertexlight: cannot use the rig {rig}")
    assert says in done.stderr and not out.exists()


def test_cli_without_a_display_exits_with_a_clear_message():
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = run_cli("--frames", "1", env=env)
    assert done.returncode == 2
    assert "no display" in done.stderr and "xvfb-run" in done.stderr and "Traceback" not in done.stderr


def test_without_the_required_gl_context_the_viewer_says_what_is_missing(monkeypatch, floor, open_viewer):
    from app.gl import window
    from app.gl.window import WindowError

    monkeypatch.setattr(window, "NEEDED_VERSION", (9, 9))  # no driver offers it
    with pytest.raises(WindowError, match=r"needs OpenGL 9\.9 or newer"):
        open_viewer(Scene(floor()))
    monkeypatch.undo()
    assert open_viewer(Scene(floor())).screenshot().shape == (720, 1280, 3)  # glfw was left clean


@pytest.mark.parametrize("moved", ["at 1e9", "2**130 times larger"])
def test_a_small_scene_far_away_or_beyond_float32_is_framed_and_drawn_as_at_the_origin(open_viewer, floor, moved):
    """The first view of 0.08 m of floor a billion units from the origin (survey coordinates in
    millimetres), and of the same floor 2**130 times larger (1e39: beyond float32's 3.4e38), as at the
    origin: framed to fill the view, lit, its light's marker where it is."""
    images = []
    for far in (False, True):
        base = floor(16, 0.08)
        positions, position, radius = base.positions, np.array([0.01, 0.02, 0.0]), 0.05
        if far and moved == "at 1e9":
            positions, position = positions + np.array([1e9, 0.0, 1e9]), position + np.array([1e9, 0.0, 1e9])
        elif far:
            positions, position, radius = positions * 2.0**130, position * 2.0**130, radius * 2.0**130
        mesh = lighting.Mesh(positions, base.normals, base.triangles)
        scene = Scene(mesh, [lighting.PointLight(tuple(position), radius=radius)], (0.4, 0.4, 0.4))
        scene.show_panel = False
        viewer = open_viewer(scene, SIZE)
        images.append(render(viewer).astype(int))
        viewer.close()
    lit = np.abs(images[0] - np.array(BACKGROUND) * 255).max(axis=2) > 12
    assert lit.mean() > 0.08, lit.mean()  # the floor, seen from above at a slant, framed
    same = (np.abs(images[1] - images[0]).max(axis=2) <= 1).mean()
    assert same > 0.999, same


def test_a_small_scene_far_from_the_origin_draws_as_it_does_at_the_origin(open_viewer, floor):
    """0.08 m of floor at x = z = 1e6: float32 alone would round it to 0.06 m steps."""
    images = []
    for offset in (0.0, 1e6):
        base = floor(16, 0.08)
        mesh = lighting.Mesh(base.positions + np.array([offset, 0.0, offset]), base.normals, base.triangles)
        scene = Scene(mesh, [lighting.PointLight((offset + 0.01, 0.02, offset), radius=0.05)], (0.1, 0.1, 0.1))
        scene.show_panel = False
        viewer = open_viewer(scene, SIZE)
        scene.camera.distance = 0.15
        images.append(render(viewer))
        viewer.close()
    assert images[0].std() > 10 and np.array_equal(images[0], images[1])


def test_a_screenshot_without_frames_is_taken_once_the_error_of_the_level_drawn_is_known(open_viewer):
    """`--screenshot` alone waits for the panel's readouts to settle (`main.settle`): the error of the
    level drawn known and current, the readouts refreshed since, so a shared picture does not say
    "computing" beside the first frames' start-up times."""
    from app.main import SETTLE_FRAMES, settle

    viewer = open_viewer(load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1]), SIZE)
    for _ in range(SETTLE_FRAMES - 1):
        viewer.step()
    settle(viewer)
    watch = viewer.watch
    assert watch.reading is not None and not watch.stale and not watch.computing
    assert viewer.stats.count >= SETTLE_FRAMES


@pytest.mark.parametrize(("extra", "settles"), [((), True), (("--animate",), False), (("--frames", "3"), False)])
def test_the_cli_settles_a_screenshot_unless_its_light_is_animated_or_its_frames_are_given(
    tmp_path, monkeypatch, floor, extra, settles
):
    """An animated light never rests (its error never current): its screenshot is the frames alone."""
    import app.main

    settled = []
    monkeypatch.setattr(app.main, "settle", settled.append)
    model = tmp_path / "floor.obj"
    mesh = floor(4, 1.0)
    lines = [f"v {x} {y} {z}" for x, y, z in mesh.positions] + [
        f"f {a + 1} {b + 1} {c + 1}" for a, b, c in mesh.triangles
    ]
    model.write_text("\n".join(lines) + "\n")
    shot = tmp_path / "shot.png"
    assert app.main.main([str(model), "--screenshot", str(shot), "--size", "640x360", *extra]) == 0
    assert shot.exists() and len(settled) == settles
