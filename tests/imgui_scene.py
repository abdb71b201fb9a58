"""One fixed imgui frame drawn by a chosen renderer, for comparing renderers pixel by pixel.

The frame holds what the viewer's panel holds (text, buttons, a slider, a checkbox, color
and drag widgets, an implot line plot) plus clipping: a child region whose lines overflow
it, a window hanging off the display's corner, and text on the foreground draw list. Time
and input are fixed, so every run draws the same pixels.

Also a program: `python -m tests.imgui_scene OUT.npy [--record-calls]` opens a window on
whatever context the driver gives (MESA_GL_VERSION_OVERRIDE and friends are read once per
process, so each forced version needs its own), draws the frame with our fixed-function
renderer, saves the pixels and prints the context and, with --record-calls, the GL entry
points the renderer used, as one JSON line.
"""

from __future__ import annotations

import argparse
import json
import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import glfw
import numpy as np
from imgui_bundle import imgui, implot
from OpenGL import GL

from app.gl.screenshot import read_pixels

#: Logical (window-coordinate) size of the frame.
SIZE = (520, 420)
#: The first frame sizes windows, the next ones draw them settled; four leave a margin.
FRAMES = 4
_PLOT = np.sin(np.linspace(0.0, 4.0 * math.pi, 120)) * 3.0 + 5.0


def draw_frame(width: float, height: float) -> None:
    """The frame's widgets; `width` x `height` is the display size in window coordinates."""
    imgui.set_next_window_pos((10, 10))
    imgui.set_next_window_size((300, 390))
    imgui.begin("vertexlight")
    imgui.text("scene.obj: 2048 triangles, 1089 vertices")
    imgui.button("Screenshot (P)")
    imgui.same_line()
    imgui.small_button("remove")
    imgui.separator_text("Lighting")
    imgui.checkbox("hide faces seen from behind", True)
    imgui.slider_float("radius", 2.5, 0.1, 10.0, "%.4g")
    imgui.color_edit3("ambient", [0.2, 0.3, 0.4], imgui.ColorEditFlags_.float)
    imgui.drag_float3("position", [1.0, 2.0, 3.0], 0.1, 0.0, 0.0, "%.3f")
    imgui.separator_text("Frame")
    if implot.begin_plot("##frame times", (-1, 110), implot.Flags_.no_legend | implot.Flags_.no_menus):
        implot.setup_axes_limits(0, len(_PLOT), 0, 10, imgui.Cond_.always)
        implot.plot_line("frame", _PLOT)
        implot.end_plot()
    imgui.begin_child("log", (0, 70), imgui.ChildFlags_.borders)
    for line in range(30):
        imgui.text(f"line {line}: clipped by the child region")
    imgui.end_child()
    imgui.end()
    imgui.set_next_window_pos((width - 140, height - 70))
    imgui.set_next_window_size((220, 140))
    imgui.begin("off the edge")
    imgui.text("this window is cut by the display's corner")
    imgui.end()
    imgui.get_foreground_draw_list().add_text((330, 30), imgui.IM_COL32(255, 230, 120, 255), "light 1 (selected)")


@contextmanager
def hidden_window(size: tuple[int, int]) -> Iterator[object]:
    """A hidden glfw window of `size` framebuffer pixels with a current context of whatever version the
    driver gives when asked for none; glfw is terminated afterwards."""
    if not glfw.init():
        raise RuntimeError("glfw.init failed: no display (run under xvfb-run)")
    try:
        glfw.default_window_hints()
        glfw.window_hint(glfw.VISIBLE, False)
        window = glfw.create_window(*size, "imgui renderer test", None, None)
        if not window:
            raise RuntimeError("glfw.create_window failed")
        glfw.make_context_current(window)
        yield window
    finally:
        glfw.terminate()


def render_frame(
    renderer_class: type,
    window: object,
    logical_size: tuple[int, int] = SIZE,
    before_render: Callable[[], None] | None = None,
) -> np.ndarray:
    """The frame drawn by a fresh imgui context and `renderer_class(window)`, read back as (H, W, 3) uint8.

    The display is `logical_size` window units over the whole framebuffer: a framebuffer
    larger than it injects a framebuffer scale (HiDPI), which Xvfb cannot give for real.
    `before_render` runs before each call of the renderer (to leave GL state behind, as a scene does).
    """
    context = imgui.create_context()
    implot_context = implot.create_context()
    try:
        io = imgui.get_io()
        io.set_ini_filename(None)
        renderer = renderer_class(window, attach_callbacks=False)
        framebuffer = glfw.get_framebuffer_size(window)
        try:
            for _ in range(FRAMES):
                renderer.process_inputs()
                io.delta_time = 1.0 / 60.0
                io.display_size = imgui.ImVec2(*logical_size)
                io.display_framebuffer_scale = imgui.ImVec2(
                    framebuffer[0] / logical_size[0], framebuffer[1] / logical_size[1]
                )
                imgui.new_frame()
                draw_frame(*logical_size)
                imgui.render()
                GL.glViewport(0, 0, *framebuffer)
                GL.glClearColor(0.1, 0.15, 0.2, 1.0)
                GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
                if before_render is not None:
                    before_render()
                renderer.render(imgui.get_draw_data())
            pixels = read_pixels(*framebuffer)
        finally:
            renderer.shutdown()
    finally:
        implot.destroy_context(implot_context)
        imgui.destroy_context(context)
    return pixels


class CallRecorder:
    """Stands in for the OpenGL.GL module and notes the name of every gl* function taken from it."""

    def __init__(self, module: object) -> None:
        self._module = module
        self.called: set[str] = set()

    def __getattr__(self, name: str) -> object:
        value = getattr(self._module, name)
        if name.startswith("gl") and callable(value):
            self.called.add(name)
        return value


@contextmanager
def recording_gl_calls() -> Iterator[CallRecorder]:
    """Our renderer and imgui-bundle's texture upload (its base class) call GL through the recorder."""
    import imgui_bundle.python_backends.opengl_base_backend as base

    import app.gl.imgui_fixed as fixed

    recorder = CallRecorder(GL)
    saved = fixed.GL, base.gl
    fixed.GL = base.gl = recorder
    try:
        yield recorder
    finally:
        fixed.GL, base.gl = saved


def _gl_string(name: int) -> str | None:
    """A glGetString value; None where the context has none (no GLSL version below OpenGL 2.0)."""
    value = GL.glGetString(name)
    return value.decode() if value else None


def main() -> None:
    from app.gl.imgui_fixed import FixedFunctionRenderer

    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("out", type=Path)
    parser.add_argument("--record-calls", action="store_true")
    args = parser.parse_args()
    with hidden_window(SIZE) as window:
        report = {"version": _gl_string(GL.GL_VERSION), "glsl": _gl_string(GL.GL_SHADING_LANGUAGE_VERSION)}
        if args.record_calls:
            with recording_gl_calls() as recorder:
                pixels = render_frame(FixedFunctionRenderer, window)
            report["calls"] = sorted(recorder.called)
        else:
            pixels = render_frame(FixedFunctionRenderer, window)
    np.save(args.out, pixels)
    print(json.dumps(report))


if __name__ == "__main__":
    main()
