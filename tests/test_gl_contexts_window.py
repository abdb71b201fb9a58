"""The viewer on contexts forced down by Mesa: OpenGL 2.1 with GLSL 1.20 (macOS's legacy context) and
OpenGL 1.4 without buffer objects, glGenerateMipmap or depth clamping (the lowest tested), against the
default context (OpenGL 4.5 compatibility on llvmpipe). Each runs `tests.viewer_run` in its own process
(Mesa reads its overrides once per process): the lit room, a drag of a light by its marker, the panel
built and the panel shown from its image (the next frame: the same pixels on every context).
Windowed: run under xvfb-run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from app.gl.imgui_fixed import version_tuple
from app.ui.panel import PANEL_WIDTH
from tests.viewer_run import SIZE

pytestmark = pytest.mark.window

ROOT = Path(__file__).resolve().parent.parent
#: macOS's legacy context: OpenGL 2.1, GLSL 1.20 (imgui-bundle's `#version 330` shaders do not compile).
OPENGL_2_1 = {"MESA_GL_VERSION_OVERRIDE": "2.1", "MESA_GLSL_VERSION_OVERRIDE": "120"}
#: OpenGL 1.4 with the extensions that would give it buffer objects, glGenerateMipmap and depth clamping
#: taken away (Mesa cannot take GL_EXT_framebuffer_object away; it only names glGenerateMipmapEXT).
OPENGL_1_4 = {
    "MESA_GL_VERSION_OVERRIDE": "1.4",
    "MESA_EXTENSION_OVERRIDE": "-GL_ARB_vertex_buffer_object -GL_ARB_framebuffer_object -GL_ARB_depth_clamp "
    "-GL_NV_depth_clamp",
}
#: imgui's panel window starts 10 window pixels from the left: its right edge, and its scrollbar's width.
PANEL_RIGHT = 10 + PANEL_WIDTH
SCROLLBAR = 14
#: From the first line saying what is off (the View section's) up to the greyed buttons above it: two rows.
OFF_BUTTON_ROWS = 60
#: The panel's color for what the context lacks (`app.ui.panel._ERROR`, 1.0 0.45 0.4).
ERROR_COLOR = (255, 115, 102)


def run_viewer(tmp_path: Path, env: dict[str, str]) -> tuple[dict, dict[str, np.ndarray]]:
    """tests.viewer_run in a process with these Mesa overrides (and no others): its report and frames."""
    out = tmp_path / "frames.npz"
    clean = {k: v for k, v in os.environ.items() if not k.startswith("MESA_")}
    command = [sys.executable, "-m", "tests.viewer_run", str(out)]
    done = subprocess.run(command, cwd=ROOT, env=clean | env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    with np.load(out) as frames:
        return json.loads(done.stdout.strip().splitlines()[-1]), {k: frames[k] for k in frames.files}


@pytest.fixture(scope="module")
def default_run(tmp_path_factory) -> tuple[dict, dict[str, np.ndarray]]:
    return run_viewer(tmp_path_factory.mktemp("default"), {})


def lit_room(frame: np.ndarray) -> bool:
    """The default room's look: its red and its blue pool of light."""
    pixels = frame.astype(int)
    return (pixels[..., 0] - pixels[..., 2]).max() > 80 and (pixels[..., 2] - pixels[..., 0]).max() > 80


def error_rows(frame: np.ndarray) -> np.ndarray:
    """Rows of the panel holding text in the panel's error color."""
    panel = frame[:, :PANEL_RIGHT].astype(int)
    return np.nonzero((np.abs(panel - ERROR_COLOR).max(axis=2) <= 2).any(axis=1))[0]


def test_the_default_context_draws_the_lit_room_with_everything_on_and_imgui_bundles_panel_renderer(default_run):
    report, frames = default_run
    assert version_tuple(report["version"]) >= (3, 3) and report["programmable_panel"]
    assert report["off"] == [] and report["depth_clamp"]
    assert report["paths_measured"]  # both render paths timed on the first frames
    assert all(frame.shape == (SIZE[1], SIZE[0], 3) for frame in frames.values())
    assert lit_room(frames["room"]) and report["after"] != report["before"]
    assert not (frames["panel"] == frames["room"]).all(axis=2)[:, :PANEL_RIGHT].all()  # the panel is there
    assert len(error_rows(frames["panel"])) == 0
    assert report["panel_reused"]
    np.testing.assert_array_equal(frames["panel_reused"], frames["panel"])


def test_on_opengl_2_1_with_glsl_1_20_room_drag_and_panel_are_pixel_identical_to_the_default_context(
    tmp_path, default_run
):
    report, frames = run_viewer(tmp_path, OPENGL_2_1)
    default_report, default_frames = default_run
    assert version_tuple(report["version"]) == (2, 1) and version_tuple(report["glsl"]) == (1, 20)
    assert not report["programmable_panel"]  # the fixed-function imgui renderer drew the panel
    assert report["off"] == []  # buffers (1.5) and the per-pixel view (GLSL 1.20) are there
    assert report["after"] == default_report["after"] != report["before"]
    assert report["marker_after"] == pytest.approx(report["cursor_after"], abs=0.5)  # the light followed the cursor
    assert report["panel_reused"]
    for name in ("room", "dragged", "panel", "panel_reused"):
        np.testing.assert_array_equal(frames[name], default_frames[name], err_msg=name)


def test_on_opengl_1_4_without_buffers_the_room_and_drag_are_identical_and_the_panel_says_what_is_off(
    tmp_path, default_run
):
    """Bound: the panel differs from the default one only from its View section downwards (the per-pixel
    modes and the arrays button greyed, the lines saying what is off, the lines below them moved down)
    and in its scrollbar (the content is longer)."""
    report, frames = run_viewer(tmp_path, OPENGL_1_4)
    default_report, default_frames = default_run
    assert version_tuple(report["version"]) == (1, 4)
    assert not report["depth_clamp"] and report["render_path"] == "immediate"
    assert not report["paths_measured"]  # one path drawable: none timed against another
    arrays, exact = report["off"]
    assert arrays.startswith("arrays path off: it needs OpenGL 1.5 or GL_ARB_vertex_buffer_object")
    assert exact.startswith("per-pixel view off: it needs OpenGL 2.0 with GLSL 1.20, the driver offers OpenGL 1.4")
    assert report["after"] == default_report["after"] != report["before"]
    for name in ("room", "dragged"):
        np.testing.assert_array_equal(frames[name], default_frames[name], err_msg=name)
    rows = error_rows(frames["panel"])
    assert len(rows) >= 2  # the reasons are on screen, in the error color
    differ = (frames["panel"] != default_frames["panel"]).any(axis=2)
    differ[:, PANEL_RIGHT - SCROLLBAR : PANEL_RIGHT] = False
    assert not differ[:, PANEL_RIGHT:].any()  # the scene beside the panel is the same
    assert not differ[: rows[0] - OFF_BUTTON_ROWS].any()  # above the View section: the same
    assert differ[rows[0] :].any()
    assert report["panel_reused"]
    np.testing.assert_array_equal(frames["panel_reused"], frames["panel"])
