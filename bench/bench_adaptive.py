"""The adaptive tessellation against the coarsest uniform level at equal max error (not a test).

Five scenes: a floor of 8 big triangles (10 x 10) under three torches of radius 0.7-1.0; the Cornell
box (tinyobjloader's, 36 triangles) under three lights of radius 80-100; the bundled room under four
lights of radius 1.0; a scanned rabbit (trimesh's, 1,252 triangles) under three lights of radius 0.3;
a hall (a 40 x 40 floor) under 160 torches, at max error 0.02, for a large adaptive mesh.

Per scene: the coarsest level of `subdivide` (max edge halving from half the longest edge) whose max
error (`gouraud_error`, samples=16) is under the target, and the adaptive mesh for the same target:
triangles, max error, build time (the first update) and its peak memory (tracemalloc: numpy's arrays
included; beside it the arrays of the uniform level's mesh); then update times (p50 /
p95) after small moves (one light by 2 % of its radius, in turn) and while one light is dragged
across the scene (100 steps), with the largest mesh of the drag; beside the small moves' wall times,
the process's CPU time per update (both cores' kernels counted), what a machine free of other work
would wait. The yardstick, measured in the same
run: `shade` of the uniform level, the per-update cost that level would add to every frame.

    .venv/bin/python bench/bench_adaptive.py [--target 0.04] [--moves 60] [--scenes floor,cornell,room,rabbit,hall]
    xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python bench/bench_adaptive.py --viewer
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from machine import machine_name, median_seconds

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import lighting  # noqa: E402
from lighting import AdaptiveTessellation, Mesh, PointLight, gouraud_error, shade, subdivide  # noqa: E402
from lighting.measuring.tradeoff import longest_edge, triangle_budget  # noqa: E402

AMBIENT = (0.1, 0.1, 0.1)


def grid_floor(cells: int, size: float) -> Mesh:
    """A flat floor (y = 0, normal up) of cells x cells squares, two big triangles each."""
    s = np.linspace(-size / 2, size / 2, cells + 1)
    x, z = np.meshgrid(s, s, indexing="ij")
    positions = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij"))
    a, b = i * (cells + 1) + j, (i + 1) * (cells + 1) + j
    triangles = np.concatenate([np.stack([a, a + 1, b + 1], 1), np.stack([a, b + 1, b], 1)])
    return Mesh(positions, np.tile([0.0, 1.0, 0.0], (len(positions), 1)), triangles)


def floor() -> tuple[Mesh, list[PointLight]]:
    lights = [
        PointLight((1.3, 0.4, -2.1), (1.0, 0.8, 0.6), 1.0),
        PointLight((-2.2, 0.3, 2.4), (0.5, 0.6, 1.0), 0.7),
        PointLight((3.1, 0.5, 3.3), (0.9, 0.9, 0.9), 0.9),
    ]
    return grid_floor(2, 10.0), lights


def cornell() -> tuple[Mesh, list[PointLight]]:
    mesh = lighting.load_obj(ROOT / "tests/data/obj/tinyobjloader/cornell_box.obj")
    lights = [
        PointLight((150.0, 40.0, 200.0), (1.0, 0.9, 0.8), 90.0),
        PointLight((400.0, 300.0, 520.0), (0.8, 0.8, 1.0), 100.0),
        PointLight((278.0, 500.0, 280.0), (1.0, 1.0, 1.0), 80.0),
    ]
    return mesh, lights


def room() -> tuple[Mesh, list[PointLight]]:
    mesh = lighting.load_obj(ROOT / "assets/scene.obj")
    lights = [
        PointLight((-2.0, 0.4, 1.5), (1.0, 0.8, 0.6), 1.0),
        PointLight((2.5, 0.5, -1.0), (0.6, 0.7, 1.0), 1.0),
        PointLight((-4.6, 1.5, -2.0), (1.0, 1.0, 1.0), 1.0),
        PointLight((0.5, 3.6, 0.5), (1.0, 0.9, 0.7), 1.0),
    ]
    return mesh, lights


def rabbit() -> tuple[Mesh, list[PointLight]]:
    mesh = lighting.load_obj(ROOT / "tests/data/obj/trimesh/rabbit.obj")
    picks = [100, 350, 600]  # vertices on its back, flank and head
    lights = [PointLight(tuple(mesh.positions[k] + 0.1 * mesh.normals[k]), (1.0, 0.9, 0.8), 0.3) for k in picks]
    return mesh, lights


def hall() -> tuple[Mesh, list[PointLight]]:
    """A 40 x 40 floor of 32 triangles under 160 torches of radius 1.0: tens of thousands of refined
    triangles (at max error 0.02), for the update time of a large adaptive mesh."""
    mesh = grid_floor(4, 40.0)
    spots = np.random.default_rng(1).uniform(-19.0, 19.0, (160, 2))
    return mesh, [PointLight((float(x), 0.4, float(z)), (1.0, 0.9, 0.8), 1.0) for x, z in spots]


SCENES = {"floor": floor, "cornell": cornell, "room": room, "rabbit": rabbit, "hall": hall}
#: Scenes measured at their own max error (the hall: its many pools at 0.02 give a mesh of tens of thousands).
OWN_TARGET = {"hall": 0.02}


def coarsest_uniform(mesh: Mesh, lights, target: float) -> tuple[Mesh | None, float | None, str]:
    """The coarsest level of halving max edges whose max error is under target; (mesh, max edge, note)."""
    budget = triangle_budget(mesh.triangle_count)
    edge = longest_edge(mesh)
    if gouraud_error(mesh, lights, AMBIENT).max <= target:
        return mesh, None, "as authored"
    for _ in range(30):
        edge /= 2
        try:
            fine = subdivide(mesh, edge, budget)
        except ValueError:
            return None, edge, f"over the budget of {budget:,} triangles"
        if gouraud_error(fine, lights, AMBIENT).max <= target:
            return fine, edge, f"max edge {edge:.4g}"
    return None, edge, "not reached"


def _mesh_mib(mesh: Mesh) -> float:
    """The arrays a mesh holds (positions, normals, triangles), MiB."""
    return (mesh.positions.nbytes + mesh.normals.nbytes + mesh.triangles.nbytes) / 2**20


def percentiles(ms: list[float]) -> str:
    return f"{statistics.median(ms):.2f} / {np.percentile(ms, 95):.2f}"


def run(name: str, target: float, moves: int) -> dict:
    mesh, lights = SCENES[name]()
    target = OWN_TARGET.get(name, target)
    uniform, _, note = coarsest_uniform(mesh, lights, target)
    tracemalloc.start()  # a first build for its memory (tracemalloc slows it), a second one timed
    AdaptiveTessellation(mesh, max_error=target).update(lights, AMBIENT)
    peak = tracemalloc.get_traced_memory()[1] / 2**20
    tracemalloc.stop()
    start = time.perf_counter()
    tess = AdaptiveTessellation(mesh, max_error=target)
    result = tess.update(lights, AMBIENT)
    build = time.perf_counter() - start
    error = gouraud_error(result, lights, AMBIENT).max
    rng = np.random.default_rng(0)
    small, small_cpu, current = [], [], list(lights)
    for k in range(moves):
        which = k % len(current)
        step = rng.normal(size=3)
        step *= 0.02 * current[which].radius / np.linalg.norm(step)
        current[which] = dataclasses.replace(current[which], position=tuple(np.array(current[which].position) + step))
        cpu = time.process_time()
        tess.update(current, AMBIENT)
        small_cpu.append((time.process_time() - cpu) * 1e3)
        small.append(tess.stats.milliseconds)
    largest_small = tess.stats.triangles
    lo, hi = mesh.bounds
    base = np.array(lights[0].position)
    drag, largest = [], 0
    for t in np.linspace(0.0, 1.0, 100):
        where = base.copy()
        where[[0, 2]] = lo[[0, 2]] + t * (hi[[0, 2]] - lo[[0, 2]])  # across the scene at the light's height
        tess.update([dataclasses.replace(lights[0], position=tuple(where)), *lights[1:]], AMBIENT)
        drag.append(tess.stats.milliseconds)
        largest = max(largest, tess.stats.triangles)
    yardstick = None if uniform is None else median_seconds(lambda: shade(uniform, lights, AMBIENT), 15) * 1e3
    row = {
        "scene": name if name not in OWN_TARGET else f"{name} (max error {target:g})",
        "authored": mesh.triangle_count,
        "uniform": None if uniform is None else uniform.triangle_count,
        "uniform_level": note,
        "adaptive": result.triangle_count,
        "adaptive_max": error,
        "reached": tess.stats.reached,
        "build_ms": build * 1e3,
        "memory_mib": peak,
        "uniform_mib": None if uniform is None else _mesh_mib(uniform),
        "small": percentiles(small),
        "small_cpu": percentiles(small_cpu),
        "small_triangles": largest_small,
        "drag": percentiles(drag),
        "drag_largest": largest,
        "uniform_shade_ms": yardstick,
    }
    return row


def viewer_drag(frames: int = 200) -> None:
    """The viewer (1280x720, the panel shown) while the floor's first torch is dragged across it, in
    adaptive mode, against the same drag over the authored floor (the yardstick): median and p95 frame."""
    from app.model.scene import Scene
    from app.ui.viewer import Viewer, ViewerOptions

    mesh, lights = floor()
    scene = Scene(mesh, lights, AMBIENT, aspect=1280 / 720)
    with Viewer(scene, ViewerOptions(size=(1280, 720), vsync=False)) as viewer:
        for adaptive in (True, False):
            scene.set_adaptive(adaptive)
            for _ in range(30):  # the render path measured, the panel settled
                viewer.step()
            times = []
            for k in range(frames):
                x = -4.0 + 8.0 * (k % 100) / 100
                scene.lights[0] = dataclasses.replace(lights[0], position=(x, 0.4, -2.1))
                start = time.perf_counter()
                viewer.step()
                times.append((time.perf_counter() - start) * 1e3)
            what = "adaptive floor" if adaptive else "yardstick: the authored floor (8 triangles)"
            median = statistics.median(times)
            print(
                f"viewer, drag over the {what}: median frame {median:.1f} ms ({1e3 / median:.0f} fps), "
                f"p95 {np.percentile(times, 95):.1f} ms, {scene.render_path}"
            )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--target", type=float, default=0.04)
    p.add_argument("--moves", type=int, default=60)
    p.add_argument("--scenes", default=",".join(SCENES))
    p.add_argument("--viewer", action="store_true", help="the viewer's frame during a drag instead (needs a display)")
    args = p.parse_args()
    if args.viewer:
        print(f"machine: {machine_name()}; load average {os.getloadavg()[0]:.1f}")
        viewer_drag()
        return
    print(
        f"machine: {machine_name()}; target max error {args.target:g}; samples 16 (the metric's); "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    print("2 cores shared with other work: times vary between runs\n")
    header = (
        "| scene | authored | uniform (level) | adaptive | fewer | adaptive max | build ms "
        "| build peak MiB (uniform mesh) "
        "| small move p50 / p95 ms (CPU) | drag p50 / p95 ms (largest mesh) | yardstick: shade of uniform ms |"
    )
    print(header)
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name in args.scenes.split(","):
        r = run(name, args.target, args.moves)
        uniform = "-" if r["uniform"] is None else f"{r['uniform']:,}"
        ratio = "-" if r["uniform"] is None else f"x{r['uniform'] / r['adaptive']:.0f}"
        uniform_mib = "-" if r["uniform_mib"] is None else f"{r['uniform_mib']:.1f}"
        yard = "-" if r["uniform_shade_ms"] is None else f"{r['uniform_shade_ms']:.2f}"
        print(
            f"| {r['scene']} | {r['authored']:,} | {uniform} ({r['uniform_level']}) | {r['adaptive']:,}"
            f"{'' if r['reached'] else ' (target not reached)'} | {ratio} | {r['adaptive_max']:.4f} "
            f"| {r['build_ms']:.0f} | {r['memory_mib']:.1f} ({uniform_mib}) "
            f"| {r['small']} ({r['small_cpu']}) | {r['drag']} ({r['drag_largest']:,}) "
            f"| {yard} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
