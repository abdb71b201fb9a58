"""Shade throughput: million vertex-light evaluations per second (not a test).

Compares `lighting.shade` (float32 structure-of-arrays, in-place ufuncs) with a
plain numpy formulation of the same formula ((V, 3) float64 arrays, temporaries
everywhere) and with the tutorial's way: a Python loop per face corner.

    .venv/bin/python bench/bench_shade.py [--repeat N]
"""

from __future__ import annotations

import argparse
import math

import numpy as np
from machine import machine_name, median_seconds

from lighting import Mesh, PointLight, shade

LIGHTS = [
    PointLight((0.3, 0.8, 0.2), (1.0, 0.2, 0.2), 1.5),
    PointLight((-0.4, 0.6, -0.3), (0.2, 0.3, 1.0), 1.2),
    PointLight((0.0, 1.2, 0.0), (1.0, 1.0, 1.0), 2.0),
]
AMBIENT = (0.1, 0.1, 0.1)


def random_mesh(vertices: int, seed: int = 0) -> Mesh:
    """Vertices on a bumpy unit square with random upward-ish normals (triangles do not matter)."""
    rng = np.random.default_rng(seed)
    p = rng.uniform(-1, 1, (vertices, 3)) * [1, 0.1, 1]
    n = rng.normal(size=(vertices, 3)) * 0.3 + [0, 1, 0]
    return Mesh(p, n, np.zeros((0, 3), int))


def plain_numpy(mesh: Mesh, lights: list[PointLight], ambient) -> np.ndarray:
    """The formula as one would first write it in numpy."""
    colors = np.tile(np.asarray(ambient, float), (mesh.vertex_count, 1))
    for light in lights:
        L = np.asarray(light.position) - mesh.positions
        d = np.linalg.norm(L, axis=1)
        att = np.maximum(0, 1 - d / light.radius)
        ndotl = np.maximum(0, np.einsum("ij,ij->i", mesh.normals, L) / np.where(d > 0, d, 1))
        colors += np.outer(att * ndotl, light.color)
    return colors.astype(np.float32)


def tutorial_loop(mesh: Mesh, lights: list[PointLight], ambient) -> list[list[float]]:
    """The tutorial's addLight: for each light, for each face, for each corner."""
    pos, nor = mesh.positions.tolist(), mesh.normals.tolist()
    colors = [[list(ambient) for _ in range(3)] for _ in range(mesh.triangle_count)]
    tris = mesh.triangles.tolist()
    for light in lights:
        qx, qy, qz = light.position
        for f, tri in enumerate(tris):
            for j, v in enumerate(tri):
                px, py, pz = pos[v]
                nx, ny, nz = nor[v]
                lx, ly, lz = qx - px, qy - py, qz - pz
                d = math.sqrt(lx * lx + ly * ly + lz * lz)
                att = 1.0 - d / light.radius
                if d > 0:
                    lx, ly, lz = lx / d, ly / d, lz / d
                att = max(0.0, att) * max(0.0, lx * nx + ly * ny + lz * nz)
                c = colors[f][j]
                c[0] += light.color[0] * att
                c[1] += light.color[1] * att
                c[2] += light.color[2] * att
    return colors


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=21)
    args = ap.parse_args()
    print(f"machine: {machine_name()}")
    print(
        f"{'vertices':>9} {'lights':>6} {'shade ms':>9} {'M eval/s':>9} {'plain ms':>9} {'M eval/s':>9} {'speed-up':>8}"
    )
    for v in (10_000, 100_000, 1_000_000):
        mesh = random_mesh(v)
        np.testing.assert_allclose(shade(mesh, LIGHTS, AMBIENT), plain_numpy(mesh, LIGHTS, AMBIENT), atol=1e-5)
        repeat = max(3, args.repeat * 10_000 // v) if v > 100_000 else args.repeat
        t_fast = median_seconds(lambda m=mesh: shade(m, LIGHTS, AMBIENT), repeat)
        t_plain = median_seconds(lambda m=mesh: plain_numpy(m, LIGHTS, AMBIENT), repeat)
        evals = v * len(LIGHTS)
        print(
            f"{v:>9} {len(LIGHTS):>6} {t_fast * 1e3:>9.2f} {evals / t_fast / 1e6:>9.1f} "
            f"{t_plain * 1e3:>9.2f} {evals / t_plain / 1e6:>9.1f} {t_plain / t_fast:>7.1f}x"
        )
    # the tutorial's loop on a small mesh: one evaluation per face corner
    small = random_mesh(3_000, seed=1)
    tris = np.random.default_rng(2).integers(0, small.vertex_count, (2_000, 3))
    small = Mesh(small.positions, small.normals, tris)
    t_loop = median_seconds(lambda: tutorial_loop(small, LIGHTS, AMBIENT), 5)
    corner_evals = 3 * small.triangle_count * len(LIGHTS)
    rate = corner_evals / t_loop / 1e6
    print(
        f"tutorial loop (Python, per face corner): {small.triangle_count} triangles x 3 corners x {len(LIGHTS)} "
        f"lights in {t_loop * 1e3:.1f} ms = {rate:.2f} M eval/s; at that rate 100k vertices x 3 lights "
        f"would take {100_000 * len(LIGHTS) / (rate * 1e6) * 1e3:.0f} ms per frame"
    )


if __name__ == "__main__":
    main()
