"""Shade throughput against the C yardstick: million vertex-light evaluations per second (not a test).

Builds bench/shade_loop.c (the per-vertex loop in plain C) with gcc -O3 -march=native and times,
in the same run and on the same float32 frame data:
- C: the loop, single thread (the single-core anchor);
- kernel 1T / 2T: the compiled kernel `lighting.shading.kernels.shade_serial` alone, in one call / split over
  the cores by `kernels.on_cores` (Python threads; the kernel releases the GIL);
- shade(): the public call (validation, light table, kernel choice by size, output transpose);
- numpy: the formula as one would first write it in numpy ((V, 3) float64 temporaries).
Peak is the process's resident high-water mark during the timed calls, above what it held before.

    .venv/bin/python bench/bench_shade.py [--repeat N]
"""

from __future__ import annotations

import argparse
import ctypes
import statistics
import subprocess
import tempfile
from pathlib import Path

import numpy as np
from machine import PeakMemory, machine_name, median_seconds

from lighting import Mesh, PointLight, ShadeStats, shade
from lighting.shading import kernels
from lighting.shading.shade import light_table, reaching_lights

LIGHTS = [
    PointLight((0.3, 0.8, 0.2), (1.0, 0.2, 0.2), 1.5),
    PointLight((-0.4, 0.6, -0.3), (0.2, 0.3, 1.0), 1.2),
    PointLight((0.0, 1.2, 0.0), (1.0, 1.0, 1.0), 2.0),
]
AMBIENT = (0.1, 0.1, 0.1)
#: Table columns after the vertex count: case and whether its speed against "C vec" follows.
CASES = [("c", False), ("vec", False), ("one", True), ("two", True), ("shade", True), ("numpy", False)]
#: The yardsticks' build commands ({out} and {src} filled in): as asked, and with the one flag that
#: lets gcc vectorise it (sqrtf need not set errno; results unchanged): the single-core anchor.
BUILDS = {
    "C": "gcc -O3 -march=native -shared -fPIC -o {out} {src} -lm",
    "C vec": "gcc -O3 -march=native -fno-math-errno -shared -fPIC -o {out} {src} -lm",
}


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


def build_c(folder: Path, name: str, source: str = "shade_loop.c") -> ctypes.CDLL:
    """bench/`source` built into `folder` with the command BUILDS[name] (printed) and loaded."""
    src = Path(__file__).with_name(source)
    stem = src.stem
    out = folder / f"{stem}{len(name)}.so"
    command = BUILDS[name].format(out=out, src=src)
    subprocess.run(command.split(), check=True)
    print(f"{name}: {command.replace(str(out), f'{stem}.so').replace(str(src), f'bench/{source}')}")
    return ctypes.CDLL(str(out))


def build_c_loop(folder: Path, name: str) -> ctypes.CDLL:
    """The all-pairs C loop (bench/shade_loop.c) built with BUILDS[name]."""
    lib = build_c(folder, name)
    lib.shade_loop.restype = None
    return lib


def c_caller(lib: ctypes.CDLL, mesh: Mesh, lights: list[PointLight] = LIGHTS, ambient=AMBIENT):
    """A no-argument call of the C loop on the mesh's frame data, and its output (3, V)."""
    frame = mesh.frame
    table = frame_lights(mesh, lights)
    columns = [*range(kernels.Q64, kernels.Q64 + 3), kernels.INV_R, *range(kernels.COLOR, kernels.COLOR + 3)]
    rows = np.ascontiguousarray(table[:, columns], dtype=np.float32)
    ambient = np.array(ambient, dtype=np.float32)
    rgb = np.empty((3, mesh.vertex_count), dtype=np.float32)
    ptr = [a.ctypes.data_as(ctypes.c_void_p) for a in (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz)]
    args = (ctypes.c_int(mesh.vertex_count), *ptr, ctypes.c_int(len(rows)), rows.ctypes, ambient.ctypes)
    outs = [rgb[k].ctypes for k in range(3)]
    return (lambda: lib.shade_loop(*args, *outs)), rgb


def kernel_caller(mesh: Mesh, cores: bool):
    """A call of the shade kernel on the mesh (on every core or one) and the array it fills."""
    frame = mesh.frame
    table, ambient = frame_lights(mesh), np.array(AMBIENT)
    rgb = np.empty((mesh.vertex_count, 3), dtype=np.float32)
    columns = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz, frame.local64)

    def rows(start: int, stop: int) -> None:
        kernels.shade_serial(*(c[start:stop] for c in columns), table, ambient, rgb[start:stop])

    if cores:
        return (lambda: kernels.on_cores(rows, mesh.vertex_count)), rgb
    return (lambda: rows(0, mesh.vertex_count)), rgb


def frame_lights(mesh: Mesh, lights: list[PointLight] = LIGHTS) -> np.ndarray:
    """The lights (LIGHTS by default) as the kernel's light table in the mesh's frame."""
    return light_table(mesh.frame, reaching_lights(mesh.frame, lights, *mesh.bounds, ShadeStats()))


def cell(t: dict[str, float], peak: dict[str, float], evals: int, name: str, ratio: bool = False) -> str:
    """'ms (M eval/s) peak' of one case, and its speed against the vectorised C loop."""
    text = f"{t[name] * 1e3:.3f} ({evals / t[name] / 1e6:.0f}) {peak[name]:.0f}M"
    return f"{text:>22} | {t['c'] / t[name]:>8.2f}x / {t['vec'] / t[name]:.2f}x" if ratio else f"{text:>22}"


def timed(fn, repeat: int) -> tuple[float, float]:
    """Median seconds of `repeat` calls and the peak memory (MiB) above the start during them."""
    fn()
    with PeakMemory() as memory:
        seconds = median_seconds(fn, repeat, warmup=False)
    return seconds, memory.extra


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=21)
    args = ap.parse_args()
    print(f"machine: {machine_name()}")
    with tempfile.TemporaryDirectory() as folder:
        libs = {name: build_c_loop(Path(folder), name) for name in BUILDS}
        header = ["vertices", "C", "C vec", "kernel 1T", "x vs C / C vec", "kernel 2T", "x vs C / C vec", "shade()"]
        header += ["x vs C / C vec", "numpy"]
        print(f"{len(LIGHTS)} lights; each cell: ms (M eval/s), peak MiB above start")
        print(" | ".join(f"{h:>22}" if i else f"{h:>9}" for i, h in enumerate(header)))
        for v in (10_000, 100_000, 1_000_000):
            mesh = random_mesh(v)
            evals = v * len(LIGHTS)
            repeat = max(5, args.repeat * 100_000 // v) if v > 100_000 else args.repeat
            c_call, c_rgb = c_caller(libs["C"], mesh)
            vec_call, vec_rgb = c_caller(libs["C vec"], mesh)
            one, one_rgb = kernel_caller(mesh, cores=False)
            two, two_rgb = kernel_caller(mesh, cores=True)
            cases = {"c": c_call, "vec": vec_call, "one": one, "two": two}
            cases["shade"] = lambda m=mesh: shade(m, LIGHTS, AMBIENT)
            cases["numpy"] = lambda m=mesh: plain_numpy(m, LIGHTS, AMBIENT)
            runs: dict[str, list[tuple[float, float]]] = {name: [] for name in cases}
            for _ in range(3):  # interleaved rounds: every case sees the same machine load
                for name, fn in cases.items():
                    runs[name].append(timed(fn, max(1, repeat // 3)))
            t = {name: statistics.median(s for s, _ in r) for name, r in runs.items()}
            peak = {name: max(m for _, m in r) for name, r in runs.items()}
            wanted = shade(mesh, LIGHTS, AMBIENT)
            assert np.array_equal(one_rgb, wanted) and np.array_equal(two_rgb, wanted)
            for rgb in (c_rgb, vec_rgb):  # gcc fuses multiply-adds (-ffp-contract=fast): not bit-equal
                np.testing.assert_allclose(rgb.T, wanted, atol=1e-5)

            row = [cell(t, peak, evals, name, ratio) for name, ratio in CASES]
            print(f"{v:>9} | " + " | ".join(row), flush=True)


if __name__ == "__main__":
    main()
