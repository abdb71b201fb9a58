"""Windowed tests of the per-pixel view (app.gl.render_exact) on the bundled scene, checked on read-back pixels.

The exact view is compared with the lighting core's own exact evaluation (the one
`gouraud_error` samples) at the surface point under each sampled pixel, found by
unprojecting the depth buffer through the camera's matrices. Fail, never skip,
without a display.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from dataclasses import replace

import glfw
import numpy as np
import pytest
from OpenGL import GL

import lighting
from app.gl.gl_view import begin_scene, draw_mesh
from app.gl.render_arrays import ArraysRenderer
from app.gl.render_exact import ExactView, draw_split, missing_support, open_exact_view
from app.gl.screenshot import read_pixels
from app.gl.texture import Texture, load_texture
from app.gl.window import close_window, open_window
from app.model.heatmap import COLD, heat_colors
from app.model.scene import Scene, load_scene
from lighting.shading import kernels
from lighting.shading.shade import ShadeStats, light_table, localize, reaching_lights
from tests.builders import DEFAULT_SCENE, ROOT
from tests.test_viewer_tradeoff_window import WALL_LIGHT, WALL_Z, exact_ratio, plane_barycentrics
from tests.test_viewer_window import SIZE, on_screen, patch

pytestmark = pytest.mark.window

#: An exact color and the core's agree within this (the issue's bound), in 8-bit steps.
EXACT_TOLERANCE = 2
#: Sampled pixels lie at least this barycentric margin inside their triangle (off edges and silhouettes).
INSIDE = 0.02
#: Environment of a Mesa context capped at OpenGL 2.1 and GLSL 1.20 (issue 15).
LEGACY_ENV = {"MESA_GL_VERSION_OVERRIDE": "2.1", "MESA_GLSL_VERSION_OVERRIDE": "120"}


class Gl:
    """A hidden window's context, the scene's texture, and frames drawn into its back buffer."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.width, self.height = glfw.get_framebuffer_size(glfw.get_current_context())
        self.texture, _ = load_texture(scene.mesh)
        self.vertex_renderer = ArraysRenderer(scene.mesh, textured=self.texture is not None)
        self.colors = np.clip(lighting.shade(scene.mesh, scene.lights, scene.ambient), 0, 1)

    def frame(self, draw: Callable[[], None]) -> np.ndarray:
        """The (H, W, 3) uint8 picture of `draw` from the scene's camera, top row first."""
        assert begin_scene(self.scene.camera, self.scene.mesh.frame, self.width, self.height)
        draw()
        assert GL.glGetError() == GL.GL_NO_ERROR
        return read_pixels(self.width, self.height)

    def depth(self) -> np.ndarray:
        """The depth buffer of the last frame, (H, W) float32 in [0, 1], top row first."""
        data = GL.glReadPixels(0, 0, self.width, self.height, GL.GL_DEPTH_COMPONENT, GL.GL_FLOAT)
        return np.flipud(np.asarray(data, dtype=np.float32).reshape(self.height, self.width))

    def vertex(self, texture: Texture | None = None) -> None:
        """The normal vertex view (the arrays path), as the viewer draws it."""
        draw_mesh(self.vertex_renderer, self.colors, True, texture, cull=True)

    def exact(self, view: ExactView, texture: Texture | None = None) -> None:
        view.draw("exact", self.scene.lights, self.scene.ambient, self.colors, True, texture, cull=True)


@pytest.fixture
def gl() -> Iterator[Callable[[Scene], Gl]]:
    """gl(scene) -> a Gl on a hidden 1280 x 720 window, closed after the test."""
    window = open_window(*SIZE, "vertexlight exact test", visible=False)
    try:
        yield Gl
    finally:
        close_window(window)


@pytest.fixture
def room() -> Scene:
    """The bundled room with its red, blue and white rig."""
    return load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])


@pytest.fixture
def wall_room(room: Scene) -> Scene:
    """The room lit only by a small light in front of the middle of its back wall (one big quad)."""
    room.lights = [WALL_LIGHT]
    return room


def exact_view(mesh: lighting.Mesh, textured: bool, lights: int | None = None) -> ExactView:
    view, reason = open_exact_view(mesh, textured, lights)
    assert reason is None and view is not None
    return view


def surface_samples(scene: Scene, depth: np.ndarray, step: int = 23) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixels (N, 2) (x, y from the top-left) on a grid where the depth buffer holds the mesh, with the
    triangle under each (N,) and the barycentrics (N, 3) of the pixel centre's ray on its plane: the first
    front-facing triangle the ray meets, kept when the pixel lies well inside it and its unprojected depth
    lies on it."""
    mesh, camera = scene.mesh, scene.camera
    height, width = depth.shape
    inverse = np.linalg.inv(
        camera.projection_matrix(width, height) @ camera.view_matrix(mesh.frame.origin, mesh.frame.scale)
    )
    corners = mesh.frame.local64[mesh.triangles]  # (F, 3, 3) frame units
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    normal = np.cross(e1, e2)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)

    def unproject(x: float, y: float, z: float) -> np.ndarray:
        ndc = np.array([2 * (x + 0.5) / width - 1, 1 - 2 * (y + 0.5) / height, 2 * z - 1, 1.0])
        point = inverse @ ndc
        return point[:3] / point[3]

    pixels, triangles, barycentrics = [], [], []
    for y in range(step // 2, height, step):
        for x in range(step // 2, width, step):
            if depth[y, x] >= 1.0:
                continue  # background
            surface = unproject(x, y, float(depth[y, x]))
            near, far = unproject(x, y, 0.0), unproject(x, y, 1.0)
            ray = far - near
            facing = normal @ ray < 0
            gap = np.abs(np.einsum("ij,ij->i", surface - corners[:, 0], normal))
            t = np.einsum("ij,ij->i", corners[:, 0] - near, normal) / np.where(facing, normal @ ray, 1.0)
            hit = near + t[:, None] * ray  # the pixel centre's ray on each triangle's plane
            b = plane_barycentrics(hit, corners)
            hits = np.flatnonzero(facing & (t > 0) & (b.min(axis=1) > -INSIDE))
            if len(hits) == 0:
                continue
            k = hits[np.argmin(t[hits])]  # the first triangle the ray meets: the one drawn
            if b[k].min() < INSIDE or gap[k] > 1e-3:  # near its edge, or not where the depth buffer says
                continue
            pixels.append((x, y))
            triangles.append(k)
            barycentrics.append(b[k])
    return np.array(pixels), np.array(triangles), np.array(barycentrics)


def core_exact(scene: Scene, triangles: np.ndarray, barycentrics: np.ndarray) -> np.ndarray:
    """(N, 3) the core's clamped exact colors at these points, as `gouraud_error` evaluates them: float32
    frame positions and normals interpolated, the normal normalised, lights placed by `reaching_lights`."""
    mesh = scene.mesh
    frame = mesh.frame
    corners = mesh.triangles[triangles]
    b = barycentrics.astype(np.float32)
    sources = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz)
    x, y, z, nx, ny, nz = (np.einsum("ni,ni->n", s[corners], b).astype(np.float32) for s in sources)
    length = np.sqrt(nx * nx + ny * ny + nz * nz)
    nx, ny, nz = nx / length, ny / length, nz / length
    rgb = np.empty((len(x), 3), dtype=np.float32)
    table = light_table(frame, reaching_lights(frame, scene.lights, *mesh.bounds, ShadeStats()))
    p64 = np.stack([x, y, z], axis=1).astype(np.float64)  # the shader's float32 positions
    kernels.shade_serial(x, y, z, nx, ny, nz, p64, table, np.array(scene.ambient, dtype=np.float64), rgb)
    return np.clip(rgb, 0, 1)


def far_from_the_origin(room: Scene) -> Scene:
    """The room and its rig moved 1e6 away: float32 alone would lose its 0.06-wide steps there."""
    offset = np.array([1e6, -3e5, -2e6])
    mesh = room.mesh
    moved = lighting.Mesh(mesh.positions + offset, mesh.normals, mesh.triangles, mesh.uvs, mesh.texture)
    lights = [replace(light, position=tuple(np.add(light.position, offset))) for light in room.lights]
    return Scene(moved, lights, room.ambient, aspect=SIZE[0] / SIZE[1])


def far_and_touching_lights(room: Scene) -> Scene:
    """A light so far above that the core takes it as a direction, and one exactly on a floor vertex (d == 0)."""
    room.lights = [
        lighting.PointLight(position=(0.0, 1e9, 0.0), color=(1.0, 1.0, 1.0), radius=3e9),
        lighting.PointLight(position=(0.0, 0.0, 0.0), color=(0.2, 1.0, 0.4), radius=2.0),
    ]
    assert localize(room.mesh.frame, room.lights[:1])[0].far_direction is not None
    assert (room.mesh.positions == 0).all(axis=1).any()
    return room


@pytest.mark.parametrize("variant", [lambda room: room, far_from_the_origin, far_and_touching_lights])
def test_the_exact_view_matches_the_cores_exact_evaluation_at_the_unprojected_surface_points(gl, room, variant):
    scene = variant(room)
    g = gl(scene)
    view = exact_view(scene.mesh, textured=False)
    picture = g.frame(lambda: g.exact(view)).astype(np.float64)
    assert view.stats.lights == len(scene.lights) and view.stats.skipped == 0
    pixels, triangles, barycentrics = surface_samples(scene, g.depth())
    assert len(pixels) > 300  # floor, walls, boxes and sphere
    expected = core_exact(scene, triangles, barycentrics) * 255
    shown = picture[pixels[:, 1], pixels[:, 0]]
    np.testing.assert_allclose(shown, expected, atol=EXACT_TOLERANCE)
    assert (expected.max(axis=1) > 255 * (scene.ambient[0] + 0.3)).sum() > 50  # the lights' pools are sampled


def test_the_exact_view_lights_the_middle_of_the_big_back_wall_quad_where_the_vertex_view_misses_it(gl, wall_room):
    g = gl(wall_room)
    middle = np.array([0.0, 2.0, WALL_Z])
    xy = on_screen(wall_room, middle)
    view = exact_view(wall_room.mesh, textured=True)
    vertex = g.frame(lambda: g.vertex(g.texture)).astype(np.float64)
    exact = g.frame(lambda: g.exact(view, g.texture)).astype(np.float64)
    wall_room.lights = [replace(WALL_LIGHT, enabled=False)]
    g.colors = np.clip(lighting.shade(wall_room.mesh, wall_room.lights, wall_room.ambient), 0, 1)
    dark = g.frame(lambda: g.vertex(g.texture)).astype(np.float64)
    dark_exact = g.frame(lambda: g.exact(view, g.texture)).astype(np.float64)

    assert np.abs(patch(vertex, *xy) - patch(dark, *xy)).max() <= 1  # vertex lighting: ambient only there
    np.testing.assert_allclose(patch(dark_exact, *xy), patch(dark, *xy), atol=1)  # ambient x texel, both views
    y, x = round(xy[1]), round(xy[0])
    ratio = np.median((exact / np.maximum(dark, 1))[y - 3 : y + 4, x - 3 : x + 4].reshape(-1, 3), axis=0)
    wall_room.lights = [WALL_LIGHT]
    np.testing.assert_allclose(ratio, exact_ratio(middle, wall_room), rtol=0.1)  # the texel cancels out
    assert (patch(exact, *xy) - patch(vertex, *xy)).min() > 60


def test_without_lights_the_textured_exact_view_is_the_vertex_view_pixel_for_pixel(gl, room):
    room.lights = []
    g = gl(room)
    view = exact_view(room.mesh, textured=True)
    vertex = g.frame(lambda: g.vertex(g.texture)).astype(np.int64)
    exact = g.frame(lambda: g.exact(view, g.texture)).astype(np.int64)
    assert np.abs(exact - vertex).max() <= 1  # ambient x texel: same texture sampling, same fragments
    assert (vertex.max(axis=2) > 20).mean() > 0.2  # the room fills the view


def test_the_difference_view_is_cold_where_the_views_agree_and_hot_where_they_differ(gl, wall_room):
    g = gl(wall_room)
    view = exact_view(wall_room.mesh, textured=False)
    top = 0.5
    difference = g.frame(
        lambda: view.draw("difference", wall_room.lights, wall_room.ambient, g.colors, True, None, True, top)
    ).astype(np.float64)
    assert view.notice is None

    middle = np.array([0.0, 2.0, WALL_Z])  # vertex lighting: ambient (grey); exact: the white light's pool
    gap = (exact_ratio(middle, wall_room) - 1) * wall_room.ambient[0]
    assert gap > 0.4
    hot = heat_colors(np.array(gap), top) * 255
    np.testing.assert_allclose(patch(difference, *on_screen(wall_room, middle), r=1), hot, atol=3)

    floor = np.array([-3.1, 0.0, 2.85])  # no light reaches it: both views show ambient
    np.testing.assert_allclose(patch(difference, *on_screen(wall_room, floor)), np.array(COLD) * 255, atol=1)


def test_the_split_view_shows_the_vertex_view_left_of_the_divider_and_the_exact_view_right_of_it(gl, room):
    g = gl(room)
    view = exact_view(room.mesh, textured=True)
    vertex = g.frame(lambda: g.vertex(g.texture))
    exact = g.frame(lambda: g.exact(view, g.texture))
    assert np.abs(exact.astype(int) - vertex.astype(int)).max() > 60  # the back wall's pool at least
    for divider in (700, 450):
        split = g.frame(
            lambda d=divider: draw_split(
                d, g.width, g.height, lambda: g.vertex(g.texture), lambda: g.exact(view, g.texture)
            )
        )
        np.testing.assert_array_equal(split[:, :divider], vertex[:, :divider])  # the vertex view's own pixels
        np.testing.assert_array_equal(split[:, divider:], exact[:, divider:])
    differs = np.abs(exact.astype(int) - vertex.astype(int)).max(axis=(0, 2)) > 8
    assert differs[450:700].any()  # moving the divider from 700 to 450 changed what those columns show
    for divider, whole in ((g.width + 50, vertex), (-50, exact), (float("nan"), None)):
        split = g.frame(
            lambda d=divider: draw_split(
                d, g.width, g.height, lambda: g.vertex(g.texture), lambda: g.exact(view, g.texture)
            )
        )
        if whole is not None:  # a divider off the framebuffer: one view only
            np.testing.assert_array_equal(split, whole)
        else:  # no divider position: the middle
            middle = g.width // 2
            np.testing.assert_array_equal(split[:, :middle], vertex[:, :middle])
            np.testing.assert_array_equal(split[:, middle:], exact[:, middle:])


@pytest.mark.parametrize("textured", [False, True])
def test_more_lights_than_a_pass_holds_take_more_passes_and_give_the_same_picture(gl, room, textured):
    g = gl(room)
    texture = g.texture if textured else None
    one = exact_view(room.mesh, textured)
    several = exact_view(room.mesh, textured, lights=1)
    single = g.frame(lambda: g.exact(one, texture)).astype(int)
    assert one.passes == 1
    passes = g.frame(lambda: g.exact(several, texture)).astype(int)
    assert several.passes == 3 + textured  # one per light, then the texel's
    # each pass rounds to 8 bits: the sum of three within 1.5 steps, the texel's multiply one more
    assert np.abs(passes - single).max() <= 2 + textured
    assert (single.max(axis=2) > 100).mean() > 0.02  # lit, not all ambient

    room.lights = [*room.lights, replace(room.lights[0], enabled=False), replace(WALL_LIGHT, position=(0, 1e6, 0))]
    g.frame(lambda: g.exact(several, texture))
    assert (several.stats.lights, several.stats.disabled, several.stats.out_of_reach) == (5, 1, 1)
    g.frame(lambda: several.draw("difference", room.lights, room.ambient, g.colors, True, texture, True, 0.5))
    assert several.notice is not None and "3 lights reach the mesh, one pass holds 1" in several.notice


def test_without_shaders_or_glsl_1_20_the_view_reports_why_instead_of_failing(gl, room):
    assert missing_support("2.1 Mesa 22.3.6", "1.20") is None
    assert missing_support("4.5 (Compatibility Profile) Mesa 22.3.6", "4.50") is None
    old = missing_support("2.0 Mesa", "1.10")
    assert old is not None and "GLSL 1.20" in old and "OpenGL 2.0 Mesa with GLSL 1.10" in old
    none = missing_support("1.4 (2.1 Mesa 22.3.6)", "")
    assert none is not None and "OpenGL 1.4 (2.1 Mesa 22.3.6) with GLSL none" in none
    assert missing_support("2.1 Mesa", "1.20", has_shaders=False) is not None
    g = gl(room)
    view, reason = open_exact_view(room.mesh, textured=False, lights=10**6)  # beyond any uniform space
    assert view is None and reason.startswith("per-pixel view off: its shader")
    with pytest.raises(ValueError, match="view: expected one of exact, difference"):
        exact_view(room.mesh, textured=False).draw("phong", room.lights, room.ambient, g.colors, True, None, True)


def legacy_exact_picture(out: str) -> None:
    """In a process under LEGACY_ENV: the wall room's exact view on a context asked for no version
    (what a 2.1 driver gives), saved to `out` (.npy) with the context's versions in `out`.json."""
    assert glfw.init()
    glfw.window_hint(glfw.VISIBLE, False)
    glfw.window_hint(glfw.DEPTH_BITS, 24)
    window = glfw.create_window(*SIZE, "vertexlight legacy", None, None)
    assert window
    glfw.make_context_current(window)
    try:
        scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
        g = Gl(scene)
        view = exact_view(scene.mesh, textured=True)
        np.save(out, g.frame(lambda: g.exact(view, g.texture)))
        versions = [GL.glGetString(name).decode() for name in (GL.GL_VERSION, GL.GL_SHADING_LANGUAGE_VERSION)]
        with open(out + ".json", "w") as f:
            json.dump(versions, f)
    finally:
        glfw.terminate()


def test_the_exact_view_runs_on_an_opengl_2_1_context_with_glsl_1_20_and_draws_the_same(gl, room, tmp_path):
    g = gl(room)
    view = exact_view(room.mesh, textured=True)
    default = g.frame(lambda: g.exact(view, g.texture))
    out = str(tmp_path / "legacy.npy")
    code = f"from tests.test_render_exact_window import legacy_exact_picture; legacy_exact_picture({out!r})"
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, env={**os.environ, **LEGACY_ENV}, check=True, timeout=120)
    with open(out + ".json") as f:
        gl_version, glsl_version = json.load(f)
    assert gl_version.startswith("2.1") and glsl_version.startswith("1.20")
    np.testing.assert_array_equal(np.load(out), default)
