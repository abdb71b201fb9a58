"""Time and memory of gouraud_error (and subdivide) on a synthetic mesh; prints numbers, asserts nothing.

Target: samples=16 on a 100k-triangle mesh with 3 lights in under 5 s and 1 GiB.
Run: .venv/bin/python bench/bench_error.py [--triangles 100000] [--samples 16] [--lights 3]
For an outside view of memory: /usr/bin/time -v .venv/bin/python bench/bench_error.py
"""

from __future__ import annotations

import argparse
import math
import resource
import statistics
import time

import numpy as np
from machine import machine_name

import lighting


def wavy_grid(triangles: int) -> lighting.Mesh:
    """A 10 x 10 m height field with smooth normals, two triangles per cell, about `triangles` of them."""
    n = max(1, round(math.sqrt(triangles / 2)))
    u = np.linspace(-5, 5, n + 1)
    x, z = np.meshgrid(u, u, indexing="ij")
    y = 0.4 * np.sin(0.9 * x) * np.cos(0.7 * z)
    dydx, dydz = 0.36 * np.cos(0.9 * x) * np.cos(0.7 * z), -0.28 * np.sin(0.9 * x) * np.sin(0.7 * z)
    positions = np.stack([x, y, z], axis=-1).reshape(-1, 3)
    normals = np.stack([-dydx, np.ones_like(x), -dydz], axis=-1).reshape(-1, 3)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    return lighting.Mesh(positions, normals, np.concatenate([np.stack([a, c, b], 1), np.stack([a, d, c], 1)]))


def rig(count: int) -> list[lighting.PointLight]:
    """Red, blue and white first (the default scene's colors), then more on a circle; all reach most of the mesh."""
    colors = [(1.0, 0.2, 0.15), (0.25, 0.4, 1.0), (1.0, 1.0, 1.0)]
    lights = []
    for k in range(count):
        angle = 2 * math.pi * k / count
        position = (3 * math.cos(angle), 1.5, 3 * math.sin(angle))
        lights.append(lighting.PointLight(position, colors[k % 3], radius=9.0))
    return lights


def max_rss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--triangles", type=int, default=100_000)
    parser.add_argument("--samples", type=int, default=16)
    parser.add_argument("--lights", type=int, default=3)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    mesh = wavy_grid(args.triangles)
    lights = rig(args.lights)
    ambient = (0.1, 0.1, 0.1)
    lighting.gouraud_error(mesh, lights, ambient, samples=2)  # warm up caches (frame, areas)
    before = max_rss_mib()
    times, cpu_times = [], []  # wall, and the process's CPU time (steadier on a shared machine)
    for _ in range(args.repeat):
        start, cpu = time.perf_counter(), time.process_time()
        err = lighting.gouraud_error(mesh, lights, ambient, samples=args.samples)
        times.append(time.perf_counter() - start)
        cpu_times.append(time.process_time() - cpu)
    median = statistics.median(times)
    points = err.sampled * args.samples**2
    print(f"machine: {machine_name()}")
    print(f"mesh: {mesh.triangle_count} triangles, {mesh.vertex_count} vertices; {len(lights)} lights")
    print(
        f"gouraud_error samples={args.samples}: median {median:.3f} s over {args.repeat} "
        f"(min {min(times):.3f}, max {max(times):.3f}); {points / 1e6:.1f} M points, "
        f"{points * len(lights) / median / 1e6:.1f} M point-lights/s;"
        f" process CPU median {statistics.median(cpu_times):.3f} s"
    )
    print(
        f"  rms {err.rms:.6f}  max {err.max:.6f}  sampled {err.sampled}  out of reach {err.out_of_reach}"
        f"  zero area {err.zero_area}"
    )
    print(f"  peak RSS {max_rss_mib():.0f} MiB (before the timed calls {before:.0f} MiB)")

    coarse = wavy_grid(args.triangles // 16)
    start = time.perf_counter()
    fine = lighting.subdivide(coarse, max_edge=float(np.max(_edges(coarse))) / 4 * 1.01)
    elapsed = time.perf_counter() - start
    print(
        f"subdivide: {coarse.triangle_count} -> {fine.triangle_count} triangles, "
        f"{coarse.vertex_count} -> {fine.vertex_count} vertices in {elapsed:.3f} s"
    )
    print(f"peak RSS at exit {max_rss_mib():.0f} MiB")


def _edges(mesh: lighting.Mesh) -> np.ndarray:
    t, p = mesh.triangles, mesh.positions
    return np.linalg.norm(p[t[:, [1, 2, 0]]] - p[t], axis=2)


if __name__ == "__main__":
    main()
