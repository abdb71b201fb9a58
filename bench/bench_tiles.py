"""What per-tile frames cost: a 100k-vertex grid 2e6 wide with a 1e-3 sphere in it (several tiles)
against the same grid without it (one tile, the yardstick), in the same run (not a test).

Times (medians of interleaved rounds): the mesh's own frame, finding the tiles and their frames, `shade`,
an engine update moving a small light and one changing the ambient (every row re-summed), and
`gouraud_error` (4 x 4 samples per triangle).

    .venv/bin/python bench/bench_tiles.py [--rounds N]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from machine import machine_name, median_seconds

from lighting import Lighting, Mesh, PointLight, gouraud_error, shade, subdivide
from lighting.geometry.tiles import MeshTiles, mesh_tiles
from lighting.mesh import ShadingFrame

HALF = 1e6  # the grid spans [-HALF, HALF]²
FEATURE_AT = np.array([0.9 * HALF, 0.3 * HALF, 1e3])  # 1000 above the grid


def grid(n: int = 316) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    u = np.linspace(-HALF, HALF, n + 1)
    x, y = (c.ravel() for c in np.meshgrid(u, u, indexing="ij"))
    positions = np.stack([x, y, 0.02 * HALF * np.sin(3 * x / HALF) * np.cos(2 * y / HALF)], axis=1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    triangles = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return positions, np.tile([0.0, 0.0, 1.0], (len(positions), 1)), triangles


def sphere() -> Mesh:
    """A 1e-3 subdivided icosahedron (162 vertices) at the origin."""
    t = (1 + 5**0.5) / 2
    p = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=float,
    )  # fmt: skip
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    faces = [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
        [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
        [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ]  # fmt: skip
    unit = subdivide(Mesh(p, p, faces), 0.3)
    return Mesh(unit.positions * 5e-4, unit.normals, unit.triangles)


def meshes() -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The arrays of the two meshes."""
    p, n, t = grid()
    ball = sphere()
    with_ball = (
        np.vstack([p, ball.positions + FEATURE_AT]),
        np.vstack([n, ball.normals]),
        np.vstack([t, ball.triangles + len(p)]),
    )
    return {"one tile": (p, n, t), "grid + 1e-3 sphere": with_ball}


LIGHTS = [
    PointLight((0.0, 0.0, 0.5 * HALF), (0.6, 0.6, 0.6), 4 * HALF),
    PointLight((-0.5 * HALF, 0.2 * HALF, 0.1 * HALF), (0.2, 0.3, 1.0), HALF),
    PointLight(tuple(FEATURE_AT + np.array([2e-3, 0, 0])), (1.0, 0.5, 0.2), 4e-3),
]
AMBIENT = (0.05, 0.05, 0.05)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    print(f"machine: {machine_name()}")
    built = {name: Mesh(*a) for name, a in meshes().items()}
    engines = {name: Lighting(mesh) for name, mesh in built.items()}
    steps = {name: 0 for name in built}

    def tiles_and_frames(name: str) -> None:
        for tile in MeshTiles(built[name]):  # found anew (mesh_tiles keeps them per mesh)
            tile.frame  # noqa: B018 (built on first read; the one tile's is the mesh's, built already)

    def move(name: str) -> None:
        steps[name] += 1
        where = FEATURE_AT + np.array([2e-3 + 1e-5 * (steps[name] % 50), 0, 0])
        engines[name].update([*LIGHTS[:2], PointLight(tuple(where), (1.0, 0.5, 0.2), 4e-3)], AMBIENT)

    def ambient(name: str) -> None:
        steps[name] += 1
        engines[name].update(LIGHTS, (0.05 + 1e-3 * (steps[name] % 2), 0.05, 0.05))

    cases = {
        "the mesh's frame (yardstick)": (lambda name: ShadingFrame(built[name]), 5),
        "tiles found + their frames": (tiles_and_frames, 5),
        "shade": (lambda name: shade(built[name], LIGHTS, AMBIENT), 21),
        "engine: small light moved": (move, 21),
        "engine: ambient (all rows)": (ambient, 21),
        "gouraud_error 4x4": (lambda name: gouraud_error(built[name], LIGHTS, AMBIENT, samples=4), 3),
    }
    runs: dict[tuple[str, str], list[float]] = {(c, m): [] for c in cases for m in built}
    for _ in range(args.rounds):  # interleaved: both meshes see the same machine load
        for case, (fn, repeat) in cases.items():
            for name in built:
                runs[case, name].append(median_seconds(lambda f=fn, n=name: f(n), repeat, warmup=True))
    counts = {name: len(mesh_tiles(mesh)) for name, mesh in built.items()}
    print(f"{built['one tile'].vertex_count} and {built['grid + 1e-3 sphere'].vertex_count} vertices; tiles: {counts}")
    print(f"{'ms (median of ' + str(args.rounds) + ' rounds)':32} | {'one tile':>10} | {'grid + sphere':>14} | ratio")
    for case in cases:
        one, tiled = (statistics.median(runs[case, name]) * 1e3 for name in built)
        print(f"{case:32} | {one:10.3f} | {tiled:14.3f} | {tiled / one:5.2f}")
    start = time.perf_counter()
    worst = float(np.abs(shade(built["grid + 1e-3 sphere"], LIGHTS, AMBIENT)[-162:]).max())
    print(f"(feature lit up to {worst:.3f}; check call {1e3 * (time.perf_counter() - start):.2f} ms)")


if __name__ == "__main__":
    main()
