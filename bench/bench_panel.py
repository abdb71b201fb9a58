"""The panel's share of the viewer's frame: the same viewer, frames with and without the panel, interleaved.

One viewer on the bundled scene (1280x720, vsync off, immediate path, the light circling as
with --animate) draws blocks of BLOCK frames in turn: panel hidden; panel shown as the viewer
draws it (built by imgui at its refresh rate, `app.model.panel_refresh.REFRESH_HZ`, and shown
from its image on the frames between: the mix is counted); and panel built by imgui on every
frame (the yardstick: how it was drawn before the image was kept). Per variant the median and
mean frame (wall time of `Viewer.step`, swap included, which under llvmpipe waits for the
rasteriser) and the median panel phase (imgui's CPU side and its GL calls, or the image's
quad); for the viewer's own variant also the median of its built and of its reused frames.
The panel's share of a frame is (frame - hidden frame) / frame, from the means (the builds'
cost is spread over the frames between them) and from the medians.

Run: xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python bench/bench_panel.py
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from machine import machine_name

from app.model.scene import DEFAULT_SCENE, load_scene
from app.ui.viewer import Viewer, ViewerOptions

#: Frames per block: at ~10 ms a frame, a few of the viewer's 10 Hz builds fall in each block.
BLOCK = 30
WARM_UP = 30
#: A refresh period so short that every frame builds the panel.
EVERY_FRAME = 1e-9


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=8, help=f"rounds of {BLOCK} frames per variant (default 8)")
    args = p.parse_args()
    print(machine_name(), f"load average {os.getloadavg()[0]:.1f}")
    scene = load_scene(DEFAULT_SCENE, render="immediate")
    variants = ("panel hidden", "panel shown (built at its refresh rate, image between)", "panel built every frame")
    frames: dict[str, list[float]] = {v: [] for v in variants}
    phase: dict[str, list[float]] = {v: [] for v in variants}
    by_kind: dict[bool, list[float]] = {True: [], False: []}  # the viewer's variant: built, reused
    with Viewer(scene, ViewerOptions(vsync=False, animate=True)) as viewer:
        period = viewer._refresh.period
        for _ in range(WARM_UP):
            viewer.step()
        for _ in range(args.rounds):
            for variant in variants:
                scene.show_panel = variant != "panel hidden"
                viewer._refresh.period = EVERY_FRAME if "every frame" in variant else period
                for _ in range(viewer._refresh.settle_frames):  # the change settles (the panel built anew)
                    viewer.step()
                for _ in range(BLOCK):
                    start = time.perf_counter()
                    viewer.step()
                    spent = time.perf_counter() - start
                    frames[variant].append(spent)
                    phase[variant].append(viewer.stats.last("panel"))
                    if "refresh rate" in variant:
                        by_kind[viewer.panel_built].append(spent)
    hidden = frames["panel hidden"]
    print(f"\n{args.rounds} rounds of {BLOCK} frames per variant, 1280x720, immediate path; ms")
    print("| variant | frame median | frame mean | panel phase median | panel's share (means / medians) |")
    print("|---|---:|---:|---:|---:|")
    for variant in variants:
        median, mean = statistics.median(frames[variant]), statistics.fmean(frames[variant])
        share = "-"
        if variant != "panel hidden":
            by_mean = (mean - statistics.fmean(hidden)) / mean * 100
            by_median = (median - statistics.median(hidden)) / median * 100
            share = f"{by_mean:.0f} % / {by_median:.0f} %"
        panel_phase = statistics.median(phase[variant]) * 1e3
        print(f"| {variant} | {median * 1e3:.2f} | {mean * 1e3:.2f} | {panel_phase:.2f} | {share} |")
    built, reused = by_kind[True], by_kind[False]
    print(
        f"\nthe viewer's variant: {len(built)} frames built the panel, {len(reused)} showed its image "
        f"({len(built) / max(1, len(built) + len(reused)) * 100:.0f} % built); medians: built "
        f"{statistics.median(built) * 1e3 if built else float('nan'):.2f} ms, reused "
        f"{statistics.median(reused) * 1e3 if reused else float('nan'):.2f} ms"
    )
    print(f"load average {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    main()
