"""The panel's share of the viewer's frame: the same viewer, frames with and without the panel, interleaved.

One viewer on the bundled scene (1280x720, vsync off, immediate path, the light circling as
with --animate) draws blocks of BLOCK frames in turn: panel hidden, panel shown, and panel
shown the way it was drawn before (imgui's own window background, alpha-blended over the
scene, instead of a glClear of its rectangle: the yardstick of the cut). Per variant the
median frame (wall time of `Viewer.step`, swap included, which under llvmpipe waits for the
rasteriser) and the median panel phase (imgui's CPU side and its GL calls).

Run: xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python bench/bench_panel.py
"""

from __future__ import annotations

import argparse
import contextlib
import os
import statistics
import time

from machine import machine_name

import app.ui.panel as panel
from app.model.scene import DEFAULT_SCENE, load_scene
from app.ui.viewer import Viewer, ViewerOptions

BLOCK = 10
WARM_UP = 30


class _BlendedBackground:
    """imgui_ctx with the panel window's background drawn by imgui (the flags dropped)."""

    def __init__(self, real) -> None:
        self._real = real

    def begin(self, name, p_open=None, flags=0):  # the flags are what is dropped
        return self._real.begin(name, p_open)

    def __getattr__(self, name):
        return getattr(self._real, name)


@contextlib.contextmanager
def blended(viewer: Viewer):
    """The panel as before the cut: imgui's blended window background, no clear."""
    real = panel.imgui_ctx
    panel.imgui_ctx = _BlendedBackground(real)
    viewer._clear_panel_background = lambda rect: None
    try:
        yield
    finally:
        panel.imgui_ctx = real
        del viewer._clear_panel_background


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=8, help=f"rounds of {BLOCK} frames per variant (default 8)")
    args = p.parse_args()
    print(machine_name(), f"load average {os.getloadavg()[0]:.1f}")
    scene = load_scene(DEFAULT_SCENE, render="immediate")
    variants = ("panel hidden", "panel shown", "panel, blended background (before)")
    frames: dict[str, list[float]] = {v: [] for v in variants}
    phase: dict[str, list[float]] = {v: [] for v in variants}
    with Viewer(scene, ViewerOptions(vsync=False, animate=True)) as viewer:
        for _ in range(WARM_UP):
            viewer.step()
        for _ in range(args.rounds):
            for variant in variants:
                scene.show_panel = variant != "panel hidden"
                with blended(viewer) if "before" in variant else contextlib.nullcontext():
                    viewer.step()  # the first frame of a block settles the change
                    for _ in range(BLOCK):
                        start = time.perf_counter()
                        viewer.step()
                        frames[variant].append(time.perf_counter() - start)
                        phase[variant].append(viewer.stats.last("panel"))
    hidden = statistics.median(frames["panel hidden"])
    print(f"\n{args.rounds} rounds of {BLOCK} frames per variant, 1280x720, immediate path; medians, ms")
    print("| variant | frame | panel phase | panel's share of the frame |")
    print("|---|---:|---:|---:|")
    for variant in variants:
        frame = statistics.median(frames[variant])
        share = "-" if variant == "panel hidden" else f"{(frame - hidden) / frame * 100:.0f} %"
        print(f"| {variant} | {frame * 1e3:.2f} | {statistics.median(phase[variant]) * 1e3:.2f} | {share} |")
    print(f"load average {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    main()
