"""The fixed-function imgui renderer against imgui-bundle's programmable one, on the default context
and on contexts forced down to OpenGL 2.1 and 1.4 (Mesa's MESA_GL_VERSION_OVERRIDE, in a subprocess
each because Mesa reads it once per process). Windowed: run under xvfb-run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer
from OpenGL import GL
from OpenGL.raw.GL.VERSION import GL_1_0, GL_1_1

from app.gl import imgui_fixed
from app.gl.imgui_fixed import FixedFunctionRenderer, missing_entry_points, version_tuple
from tests.imgui_scene import SIZE, hidden_window, render_frame

pytestmark = pytest.mark.window

ROOT = Path(__file__).resolve().parent.parent
OPENGL_1_1 = {name for module in (GL_1_0, GL_1_1) for name in dir(module) if name.startswith("gl")}
#: A 2.1 driver such as macOS's legacy context: GLSL 1.20, so imgui-bundle's `#version 330` shaders do not compile.
OPENGL_2_1 = {"MESA_GL_VERSION_OVERRIDE": "2.1", "MESA_GLSL_VERSION_OVERRIDE": "120"}
OPENGL_1_4 = {"MESA_GL_VERSION_OVERRIDE": "1.4"}


@pytest.fixture(scope="module")
def programmable_picture() -> np.ndarray:
    """The frame as imgui-bundle's own renderer draws it on the default context (OpenGL 4.5 on llvmpipe)."""
    with hidden_window(SIZE) as window:
        return render_frame(GlfwRenderer, window)


def run_forced(tmp_path: Path, env: dict[str, str], *args: str) -> tuple[subprocess.CompletedProcess, Path]:
    """tests.imgui_scene in a subprocess with the given Mesa overrides; its result and picture file."""
    out = tmp_path / "picture.npy"
    command = [sys.executable, "-m", "tests.imgui_scene", str(out), *args]
    done = subprocess.run(command, cwd=ROOT, env={**os.environ, **env}, capture_output=True, text=True, timeout=300)
    return done, out


def forced_picture(tmp_path: Path, env: dict[str, str], *args: str) -> tuple[dict, np.ndarray]:
    done, out = run_forced(tmp_path, env, *args)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1]), np.load(out)


def test_the_frame_is_a_real_panel_not_an_empty_framebuffer(programmable_picture):
    assert programmable_picture.shape == (SIZE[1], SIZE[0], 3)
    assert len(np.unique(programmable_picture.reshape(-1, 3), axis=0)) > 100  # text, widgets, plot, antialiasing


def test_ours_draws_the_frame_pixel_identical_to_the_programmable_renderer_on_the_default_context(
    programmable_picture,
):
    with hidden_window(SIZE) as window:
        ours = render_frame(FixedFunctionRenderer, window)
    np.testing.assert_array_equal(ours, programmable_picture)


def test_at_framebuffer_scale_two_scissor_and_projection_are_in_framebuffer_pixels_like_the_programmable_renderer():
    framebuffer = (2 * SIZE[0], 2 * SIZE[1])
    with hidden_window(framebuffer) as window:
        theirs = render_frame(GlfwRenderer, window, logical_size=SIZE)
        ours = render_frame(FixedFunctionRenderer, window, logical_size=SIZE)
    assert ours.shape == (framebuffer[1], framebuffer[0], 3)
    background = ours[-1, 0]
    # the window hanging off the display's bottom-right corner reaches the framebuffer's corner
    assert (ours[-40:, -40:] != background).any()
    np.testing.assert_array_equal(ours, theirs)


def _scene_state(program: int, buffers: tuple[int, int], texture: int) -> None:
    """What a scene may leave behind when the panel is drawn: the opposite of imgui's state everywhere."""
    for capability in (GL.GL_DEPTH_TEST, GL.GL_CULL_FACE, GL.GL_LIGHTING):
        GL.glEnable(capability)
    GL.glDisable(GL.GL_BLEND)
    GL.glDisable(GL.GL_SCISSOR_TEST)
    GL.glScissor(3, 4, 50, 60)
    GL.glViewport(5, 6, 100, 80)
    GL.glMatrixMode(GL.GL_PROJECTION)
    GL.glLoadMatrixf(np.diag([0.5, 0.25, 1.0, 1.0]).astype(np.float32))
    GL.glMatrixMode(GL.GL_MODELVIEW)
    GL.glLoadMatrixf(np.eye(4, dtype=np.float32) * 3.0)
    GL.glPolygonMode(GL.GL_FRONT_AND_BACK, GL.GL_LINE)
    GL.glShadeModel(GL.GL_FLAT)
    GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
    GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, GL.GL_REPLACE)
    GL.glBindBuffer(GL.GL_ARRAY_BUFFER, buffers[0])
    GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, buffers[1])
    GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
    GL.glUseProgram(program)


def _state() -> dict[str, object]:
    """The GL state the renderer changes, as comparable values."""
    enabled = ("GL_DEPTH_TEST", "GL_CULL_FACE", "GL_LIGHTING", "GL_BLEND", "GL_SCISSOR_TEST", "GL_TEXTURE_2D")
    state: dict[str, object] = {name: bool(GL.glIsEnabled(getattr(GL, name))) for name in enabled}
    for name in ("GL_VERTEX_ARRAY", "GL_TEXTURE_COORD_ARRAY", "GL_COLOR_ARRAY", "GL_NORMAL_ARRAY"):
        state[name] = bool(GL.glIsEnabled(getattr(GL, name)))
    for name in (
        "GL_SCISSOR_BOX",
        "GL_VIEWPORT",
        "GL_MATRIX_MODE",
        "GL_POLYGON_MODE",
        "GL_SHADE_MODEL",
        "GL_TEXTURE_BINDING_2D",
        "GL_ARRAY_BUFFER_BINDING",
        "GL_ELEMENT_ARRAY_BUFFER_BINDING",
        "GL_CURRENT_PROGRAM",
        "GL_BLEND_SRC",
        "GL_BLEND_DST",
    ):
        state[name] = np.array(GL.glGetIntegerv(getattr(GL, name))).tolist()
    for name in ("GL_PROJECTION_MATRIX", "GL_MODELVIEW_MATRIX"):
        state[name] = np.array(GL.glGetFloatv(getattr(GL, name))).tolist()
    state["GL_TEXTURE_ENV_MODE"] = np.array(GL.glGetTexEnviv(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE)).tolist()
    return state


def _red_program() -> int:
    """A GLSL 1.20 program that paints everything red: left current, it would hide imgui behind it."""
    shaders = []
    for kind, source in (
        (GL.GL_VERTEX_SHADER, "#version 120\nvoid main() { gl_Position = ftransform(); }"),
        (GL.GL_FRAGMENT_SHADER, "#version 120\nvoid main() { gl_FragColor = vec4(1.0, 0.0, 0.0, 1.0); }"),
    ):
        shader = GL.glCreateShader(kind)
        GL.glShaderSource(shader, source)
        GL.glCompileShader(shader)
        shaders.append(shader)
    program = GL.glCreateProgram()
    for shader in shaders:
        GL.glAttachShader(program, shader)
    GL.glLinkProgram(program)
    assert GL.glGetProgramiv(program, GL.GL_LINK_STATUS)
    return program


def test_the_scenes_gl_state_is_restored_and_does_not_change_the_panels_pixels(programmable_picture):
    with hidden_window(SIZE) as window:
        program = _red_program()
        buffers = (int(GL.glGenBuffers(1)), int(GL.glGenBuffers(1)))
        for target, buffer in zip((GL.GL_ARRAY_BUFFER, GL.GL_ELEMENT_ARRAY_BUFFER), buffers, strict=True):
            GL.glBindBuffer(target, buffer)
            GL.glBufferData(target, 256, None, GL.GL_STATIC_DRAW)
        texture = int(GL.glGenTextures(1))
        left_behind: list[dict] = []

        def leave_scene_state() -> None:
            _scene_state(program, buffers, texture)
            left_behind.append(_state())

        ours = render_frame(FixedFunctionRenderer, window, before_render=leave_scene_state)
        after = _state()
    assert left_behind[-1]["GL_POLYGON_MODE"] == [GL.GL_LINE, GL.GL_LINE]  # the state really was set
    assert after == left_behind[-1]
    np.testing.assert_array_equal(ours, programmable_picture)


def test_the_glfw_input_handling_is_imgui_bundles():
    with hidden_window(SIZE) as window:
        context = imgui.create_context()
        imgui.get_io().set_ini_filename(None)
        try:
            renderer = FixedFunctionRenderer(window, attach_callbacks=False)
            renderer.keyboard_callback(window, glfw.KEY_A, 0, glfw.PRESS, 0)
            renderer.process_inputs()
            imgui.new_frame()
            assert imgui.is_key_down(imgui.Key.a)
            assert tuple(imgui.get_io().display_size) == SIZE
            imgui.end_frame()
            renderer.shutdown()
        finally:
            imgui.destroy_context(context)


def test_on_an_opengl_2_1_context_with_glsl_1_20_ours_draws_the_same_pixels(tmp_path, programmable_picture):
    report, ours = forced_picture(tmp_path, OPENGL_2_1)
    assert version_tuple(report["version"]) == (2, 1)
    assert version_tuple(report["glsl"]) == (1, 20)
    np.testing.assert_array_equal(ours, programmable_picture)


def test_on_an_opengl_1_4_context_ours_draws_the_same_pixels_calling_only_opengl_1_1(tmp_path, programmable_picture):
    report, ours = forced_picture(tmp_path, OPENGL_1_4, "--record-calls")
    assert version_tuple(report["version"]) == (1, 4)
    calls = set(report["calls"])
    assert {"glDrawElements", "glVertexPointer", "glScissor", "glTexImage2D"} <= calls
    assert calls <= OPENGL_1_1, calls - OPENGL_1_1  # no buffer objects (1.5) or programs (2.0)
    assert calls <= set(imgui_fixed.REQUIRED_ENTRY_POINTS)
    np.testing.assert_array_equal(ours, programmable_picture)


def test_on_an_opengl_1_1_context_ours_refuses_naming_the_version_needed(tmp_path):
    done, _ = run_forced(tmp_path, {"MESA_GL_VERSION_OVERRIDE": "1.1"})
    assert done.returncode != 0
    assert "the imgui panel needs OpenGL 1.2, found 1.1" in done.stderr


def test_the_required_entry_points_are_all_opengl_1_1_and_present_here():
    assert set(imgui_fixed.REQUIRED_ENTRY_POINTS) <= OPENGL_1_1
    assert missing_entry_points() == []


def test_a_missing_entry_point_is_named(monkeypatch):
    monkeypatch.setattr(imgui_fixed.GL, "glPushClientAttrib", None)
    assert missing_entry_points() == ["glPushClientAttrib"]


@pytest.mark.parametrize(
    "text, version", [("2.1 Mesa 22.3.6", (2, 1)), ("4.5 (Compatibility Profile) Mesa", (4, 5)), ("1.20", (1, 20))]
)
def test_a_version_string_gives_major_and_minor(text, version):
    assert version_tuple(text) == version


def test_a_string_without_a_version_gives_none():
    assert version_tuple("OpenGL ES") is None
