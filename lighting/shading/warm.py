"""Compile the lighting kernels ahead of use: `python -m lighting.shading.warm`.

numba compiles each kernel the first time a process calls it and caches the machine code
(once per machine). The setup scripts run this right after installing, so that a user's
first viewer start does not wait for the compiler; `bench/bench_startup.py` times the same
calls. A small scene with one light covering it and one small light, dragged, takes every kernel
the viewer's frames and its error readout use.
"""

from __future__ import annotations

import dataclasses
import sys
import time

from ..geometry.subdivide import subdivide
from ..light import PointLight
from ..measuring.error import gouraud_error
from ..mesh import Mesh
from .engine import Lighting
from .shade import shade


def first_frame() -> tuple[Mesh, list[PointLight]]:
    """What the viewer's first frame runs: shade and a fresh engine's first update; the scene, for the rest."""
    triangle = Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    mesh = subdivide(triangle, 0.02)  # fine enough for the small light to reach a few % of it
    lights = [PointLight((0.3, 0.3, 0.5), (1, 1, 1), 2.0), PointLight((0.2, 0.2, 0.05), (1, 1, 1), 0.1)]
    shade(mesh, lights)
    Lighting(mesh).update(lights)
    return mesh, lights


def first_edits(mesh: Mesh, lights: list[PointLight]) -> None:
    """What the first edits of the lights run: a reordering, the small light moved (its rows rewritten),
    then dragged (a drag's one-call path), then a few small lights moved together (one joined edit),
    many at once (a clustered frame) and one of them moved after (the entries made)."""
    engine = Lighting(mesh)
    engine.update(lights)
    engine.update(lights[::-1])
    engine.update([lights[0], dataclasses.replace(lights[1], position=(0.3, 0.2, 0.05))])
    engine.update([lights[0], dataclasses.replace(lights[1], position=(0.3, 0.25, 0.05))])
    for step in (0.0, 0.01):
        engine.update([dataclasses.replace(lights[1], position=(0.1 + 0.04 * k + step, 0.2, 0.05)) for k in range(12)])
    many = [
        dataclasses.replace(lights[1], position=(0.05 + 0.1 * (k % 8), 0.05 + 0.1 * (k // 8), 0.05)) for k in range(64)
    ]
    engine.update(many)  # many lights changed at once: the clustered frame
    engine.update([*many[:-1], dataclasses.replace(many[-1], position=(0.3, 0.3, 0.05))])  # then an edit


def first_error(mesh: Mesh, lights: list[PointLight]) -> None:
    """What the viewer's background error readout runs first."""
    gouraud_error(mesh, lights, samples=4)


def compile_all() -> None:
    """Every kernel the viewer runs: its first frame's, the first edits', the error readout's."""
    mesh, lights = first_frame()
    first_edits(mesh, lights)
    first_error(mesh, lights)


def main() -> int:
    start = time.perf_counter()
    compile_all()
    print(f"lighting kernels compiled and cached ({time.perf_counter() - start:.1f} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
