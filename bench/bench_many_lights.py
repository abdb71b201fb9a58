"""The viewer with many lights: 4,096 small lights on the bundled room against its 3, panel shown.

One viewer per case (1280x720, vsync off, the panel shown as the viewer draws it: built at its
refresh rate, its image between; the selected light circling as with --animate, so every frame
shades and draws): the bundled room with its 3 lights (the yardstick), then with LIGHTS small
lights on a grid over the floor (radius a fiftieth of the scene size, each reaching a small
patch). Per case the median, mean and 95th percentile of the frame (wall time of `Viewer.step`,
swap included: under llvmpipe it waits for the rasteriser) and of its drawing (the mesh, the
markers and drop lines) and panel phases (the light numbers and the panel, built or shown from
its image), and the frames per second of the median frame.

Run: xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python bench/bench_many_lights.py
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
from machine import machine_name

from app.model.scene import DEFAULT_SCENE, load_scene
from app.ui.viewer import Viewer, ViewerOptions
from lighting import PointLight

#: The many-lights case of issue 24: 4,096 lights, as in the engine's benchmark.
LIGHTS = 4096
WARM_UP = 40
#: Light radius in scene sizes: each reaches a patch of the floor a few tiles across.
RADIUS = 0.02


def grid_lights(scene, count: int) -> list[PointLight]:
    """`count` small lights on a square grid just above the floor, colors cycling."""
    lo, hi = scene.mesh.bounds
    side = int(np.ceil(np.sqrt(count)))
    xs = np.linspace(lo[0], hi[0], side + 2)[1:-1]
    zs = np.linspace(lo[2], hi[2], side + 2)[1:-1]
    y = lo[1] + 0.05 * (hi[1] - lo[1])
    colors = ((1.0, 0.3, 0.2), (0.3, 0.5, 1.0), (1.0, 1.0, 1.0), (0.4, 1.0, 0.4))
    points = [(float(x), float(y), float(z)) for x in xs for z in zs][:count]
    radius = RADIUS * scene.size
    return [PointLight(position=p, color=colors[k % 4], radius=radius, name=f"l{k + 1}") for k, p in enumerate(points)]


def measure(lights: int | None, frames: int) -> dict[str, list[float]]:
    """Frame, drawing and panel seconds of `frames` frames, the bundled rig or `lights` small ones."""
    scene = load_scene(DEFAULT_SCENE, render="immediate")
    if lights is not None:
        scene.lights = grid_lights(scene, lights)
        scene.select(0)
    times: dict[str, list[float]] = {"frame": [], "drawing": [], "panel": []}
    with Viewer(scene, ViewerOptions(vsync=False, animate=True)) as viewer:
        for _ in range(WARM_UP):
            viewer.step()
        for _ in range(frames):
            start = time.perf_counter()
            viewer.step()
            times["frame"].append(time.perf_counter() - start)
            times["drawing"].append(viewer.stats.last("drawing"))
            times["panel"].append(viewer.stats.last("panel"))
    return times


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=300, help="frames measured per case (default 300)")
    p.add_argument("--lights", type=int, default=LIGHTS, help=f"lights of the many-lights case (default {LIGHTS})")
    args = p.parse_args()
    print(machine_name(), f"load average {os.getloadavg()[0]:.1f}")
    cases = {"bundled rig, 3 lights (yardstick)": None, f"{args.lights:,} small lights": args.lights}
    print(f"\n{args.frames} frames per case, 1280x720, immediate path, panel shown, a light circling; ms")
    print("| case | fps (median frame) | frame median / mean / p95 | drawing median / p95 ", end="")
    print("| panel median / mean / p95 |")
    print("|---|---:|---:|---:|---:|")
    for name, lights in cases.items():
        t = {k: np.array(v) * 1e3 for k, v in measure(lights, args.frames).items()}
        f, d, q = t["frame"], t["drawing"], t["panel"]
        p95 = lambda a: float(np.percentile(a, 95))  # noqa: E731
        print(
            f"| {name} | {1e3 / statistics.median(f):.1f} | {np.median(f):.2f} / {f.mean():.2f} / {p95(f):.2f} "
            f"| {np.median(d):.2f} / {p95(d):.2f} | {np.median(q):.2f} / {q.mean():.2f} / {p95(q):.2f} |"
        )
    print(f"load average {os.getloadavg()[0]:.1f} after")


if __name__ == "__main__":
    main()
