"""Frame cost of the viewer's imgui panel: our fixed-function renderer against imgui-bundle's programmable one.

Both draw the real panel (app.panel.draw_panel on the default scene, its frame-time plot
fed) and, with --demo, imgui's demo window too, in the same process on the same context.
Each renderer has its own imgui context and the two take turns frame by frame, so the
machine's load (shared CPUs) falls on both alike. A frame is imgui's new_frame .. render,
the renderer's render and glFinish (llvmpipe rasterises at the finish); `render` is the
renderer's share alone (its GL calls and their rasterisation). Prints numbers, asserts nothing.
Run: xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python bench/bench_imgui_renderers.py
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import dataclass, field
from pathlib import Path

from imgui_bundle import imgui, implot
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer
from machine import machine_name
from OpenGL import GL

from app.gl.imgui_fixed import FixedFunctionRenderer
from app.gl.window import close_window, open_window
from app.model.error_watch import ErrorWatch
from app.model.scene import Scene, load_scene
from app.model.stats import FrameStats
from app.ui.panel import draw_panel

SCENE = Path(__file__).resolve().parent.parent / "assets" / "scene.obj"
RENDERERS = {"programmable (imgui-bundle, GLSL 330)": GlfwRenderer, "fixed function (ours)": FixedFunctionRenderer}
#: Untimed frames first: windows settle, the font texture is uploaded.
WARMUP = 20


@dataclass
class Contender:
    """One renderer with its own imgui and implot contexts, panel statistics and timings."""

    renderer_class: type
    window: object
    scene: Scene
    stats: FrameStats = field(default_factory=FrameStats)
    frame: list[float] = field(default_factory=list)
    render: list[float] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.context = imgui.create_context()
        imgui.set_current_context(self.context)  # create_context keeps the current one current
        imgui.get_io().set_ini_filename(None)
        self.implot_context = implot.create_context()
        implot.set_current_context(self.implot_context)
        self.renderer = self.renderer_class(self.window, attach_callbacks=False)

    def draw(self, watch: ErrorWatch, demo: bool, timed: bool) -> None:
        imgui.set_current_context(self.context)
        implot.set_current_context(self.implot_context)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT)
        GL.glFinish()  # the clear is rasterised outside the timed frame
        start = time.perf_counter()
        self.renderer.process_inputs()
        imgui.new_frame()
        draw_panel(self.scene, self.stats, watch)
        if demo:
            imgui.show_demo_window()
        imgui.render()
        built = time.perf_counter()
        self.renderer.render(imgui.get_draw_data())
        GL.glFinish()
        end = time.perf_counter()
        self.stats.record({"shading": 0.0, "drawing": 0.0, "panel": end - start, "swap": 0.0})
        if timed:
            self.frame.append(end - start)
            self.render.append(end - built)

    def close(self) -> None:
        imgui.set_current_context(self.context)
        implot.set_current_context(self.implot_context)
        self.renderer.shutdown()
        implot.destroy_context(self.implot_context)
        imgui.destroy_context(self.context)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=600, help="timed frames per renderer")
    parser.add_argument("--demo", action="store_true", help="draw imgui's demo window as well")
    parser.add_argument("--size", type=int, nargs=2, default=(1280, 720))
    args = parser.parse_args()
    window = open_window(*args.size, "bench imgui renderers", visible=False)
    scene = load_scene(SCENE)
    watch = ErrorWatch(scene)
    contenders = {name: Contender(renderer_class, window, scene) for name, renderer_class in RENDERERS.items()}
    try:
        print(machine_name())
        print(f"OpenGL {GL.glGetString(GL.GL_VERSION).decode()} on {GL.glGetString(GL.GL_RENDERER).decode()}")
        drawn = "panel + demo window" if args.demo else "panel"
        print(f"{args.size[0]}x{args.size[1]}, {drawn}, median of {args.frames} frames each, taking turns")
        for frame in range(WARMUP + args.frames):
            for contender in contenders.values():
                contender.draw(watch, args.demo, timed=frame >= WARMUP)
    finally:
        for contender in contenders.values():
            contender.close()
        watch.close()
        close_window(window)
    for name, contender in contenders.items():
        frame_ms, render_ms = 1e3 * statistics.median(contender.frame), 1e3 * statistics.median(contender.render)
        print(f"  {name:40s} frame {frame_ms:6.2f} ms   render {render_ms:6.2f} ms")


if __name__ == "__main__":
    main()
