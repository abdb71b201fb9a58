"""Benchmark of the incremental engine `Lighting` against the stateless all-pairs `shade`.

Prints one table (median milliseconds per update, speed-ups, cache memory):
- full updates, 3 large lights all moving, 100k and 1M vertices: engine vs shade;
- many lights: 256 small lights each reaching ~0.5% of a 500k- and a 1M-vertex grid:
  index build, first full update of a fresh engine, vs all-pairs shade, and the floor
  any first update meets: one pass writing the (V, 3) output;
- drag: the same 256 lights, one moving per frame (the middle one of the list), in blocks of frames
  between all-pairs `shade`s of the same lights, each block's ratio to the `shade` before it;
- the contribution cache and index memory of the many-lights case;
- many lights in motion (`bench_moving`): 256 lights of ~0.5 % with all or 64 of them moving every
  frame, 4,096 lights of ~0.05 % all moving, on the 500k grid, the engine kept across frames, each
  beside all-pairs `shade` of the same lights measured in turn with it (the same machine minute),
  and in runs of consecutive frames between those, and one call of the all-pairs C loop
  (`bench/shade_loop.c`, built with gcc), and the frame's memory floor (`bench/memory_pass.c`: its
  traffic with none of its arithmetic, on both cores, in turn with `shade` as the engine is); the same
  lights again (nothing changed); then the first drag after such frames.

Run: .venv/bin/python bench/bench_engine.py [--quick | --moving]
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import tempfile
import time
from pathlib import Path

import numpy as np
from bench_shade import build_c, build_c_loop, c_caller
from machine import PeakMemory, machine_name, median_ms

from lighting import Lighting, Mesh, PointLight, shade
from lighting.geometry.tiles import mesh_tiles
from lighting.shading import kernels
from lighting.shading.grid import vertex_grid

#: Drag frames measured between two all-pairs `shade`s (`bench_many`).
_DRAG_BLOCK = 30


def height_field(side: int) -> Mesh:
    """A side x side grid over [-1, 1]^2, gently waved (z = 0.02 sin sin), with exact normals."""
    t = np.linspace(-1.0, 1.0, side)
    x, y = (a.ravel() for a in np.meshgrid(t, t))
    z = 0.02 * np.sin(4 * x) * np.sin(4 * y)
    normals = np.stack(
        [-0.08 * np.cos(4 * x) * np.sin(4 * y), -0.08 * np.sin(4 * x) * np.cos(4 * y), np.ones_like(x)], 1
    )
    return Mesh(np.stack([x, y, z], axis=1), normals, np.zeros((0, 3), dtype=np.int64))


def large_lights(step: int) -> list[PointLight]:
    """Red, blue, white, each lighting most of the grid, positions moving with `step`."""
    a = 0.1 * step
    return [
        PointLight((0.5 * np.cos(a), 0.5 * np.sin(a), 0.6), (1.0, 0.2, 0.2), 2.5),
        PointLight((-0.5 * np.cos(a), 0.3, 0.5), (0.2, 0.3, 1.0), 2.5),
        PointLight((0.0, -0.4 * np.sin(a), 0.8), (1.0, 1.0, 1.0), 3.0),
    ]


def small_lights(count: int, reach: float, seed: int = 0) -> list[PointLight]:
    """Lights 0.02 above the grid whose disk of influence holds `reach` of its vertices."""
    rng = np.random.default_rng(seed)
    disk = np.sqrt(4 * reach / np.pi)  # pi * disk^2 / area 4 == reach
    radius = float(np.hypot(disk, 0.02))
    return [
        PointLight((*rng.uniform(-0.9, 0.9, 2), 0.02), tuple(rng.uniform(0.2, 1.0, 3)), radius) for _ in range(count)
    ]


def row(table: list[tuple[str, str, str]], case: str, value: str, note: str = "") -> None:
    table.append((case, value, note))
    print(f"{case:<58} {value:>14}  {note}", flush=True)


def bench_full(table, side: int, repeat: int) -> None:
    mesh = height_field(side)
    n = mesh.vertex_count
    engine = Lighting(mesh)
    engine.update(large_lights(0))
    steps = iter(range(1, 10**9))
    plain, full = [], []
    with PeakMemory() as memory:
        for _ in range(repeat):  # interleaved, so both see the same machine load
            plain.append(median_ms(lambda: shade(mesh, large_lights(0)), 1))
            full.append(median_ms(lambda: engine.update(large_lights(next(steps))), 1))
    plain, full = float(np.median(plain)), float(np.median(full))
    exact = bool(np.array_equal(engine.update(large_lights(7)), shade(mesh, large_lights(7))))
    label = f"{n // 1000}k vertices, 3 large lights"
    row(table, f"{label}: shade (all pairs)", f"{plain:.2f} ms")
    row(
        table,
        f"{label}: engine, all 3 moving",
        f"{full:.2f} ms",
        f"x{plain / full:.2f} vs shade; equal to shade bit for bit: {exact}; peak +{memory.extra:.0f} MiB (both)",
    )
    lights = large_lights(0)

    def one_moves() -> None:
        lights[0] = dataclasses.replace(lights[0], position=(np.random.uniform(-0.5, 0.5), 0.1, 0.6))
        engine.update(lights)

    row(table, f"{label}: engine, 1 of 3 moving", f"{median_ms(one_moves, repeat):.2f} ms")
    row(table, f"{label}: engine, nothing changed", f"{median_ms(lambda: engine.update(lights), repeat):.3f} ms")


def bench_many(table, side: int, count: int, reach: float, frames: int) -> None:
    mesh = height_field(side)
    n = mesh.vertex_count
    lights = small_lights(count, reach)
    label = f"{n // 1000}k vertices, {count} lights of ~{100 * reach:g}%"
    with PeakMemory() as memory:
        plain = float(np.median([median_ms(lambda: shade(mesh, lights), 1) for _ in range(3)]))
    plain_colors = shade(mesh, lights)
    row(table, f"{label}: shade (all pairs)", f"{plain:.1f} ms", f"peak +{memory.extra:.0f} MiB")

    grid = vertex_grid(mesh)
    row(
        table,
        f"{label}: index build (once per mesh)",
        f"{1e3 * grid.build_seconds:.1f} ms",
        f"cells {grid.dims.tolist()}, {n / grid.occupied:.1f} vertices per occupied cell",
    )
    firsts, builds = [], []
    with PeakMemory() as memory:
        for _ in range(5):
            start = time.perf_counter()
            engine = Lighting(mesh)
            builds.append(time.perf_counter() - start)
            firsts.append(median_ms(lambda: engine.update(lights), 1))  # noqa: B023 - called right here
    first_peak = memory.extra
    fresh, fresh_cpu, fresh_index, fresh_peak, tiles_ms = [], [], [], [], []
    for _ in range(3):  # a fresh mesh each time: the first update builds the vertex grid too
        twin = Mesh(mesh.positions, mesh.normals, mesh.triangles)
        twin.frame  # noqa: B018 - the frame and the tiles belong to the mesh, not to the engine
        start = time.perf_counter()
        mesh_tiles(twin)
        tiles_ms.append(1e3 * (time.perf_counter() - start))
        with PeakMemory() as memory:
            start, cpu = time.perf_counter(), time.process_time()
            fresh_engine = Lighting(twin)
            fresh_engine.update(lights)
            fresh.append(1e3 * (time.perf_counter() - start))
            fresh_cpu.append(1e3 * (time.process_time() - cpu))
        fresh_index.append(1e3 * fresh_engine.engine.grid.build_seconds)
        fresh_peak.append(memory.extra)
        del twin, fresh_engine
    first = float(np.median(firsts))
    with_index = float(np.median(fresh))
    row(table, f"{label}: engine construction (buffers)", f"{1e3 * float(np.median(builds)):.2f} ms")
    s = engine.stats
    worst = float(abs(engine.update(lights) - plain_colors).max())
    row(
        table,
        f"{label}: engine, first full update",
        f"{first:.1f} ms",
        f"x{plain / first:.0f} vs shade (runs {', '.join(f'{t:.0f}' for t in firsts)});"
        f" visited {s.vertices_visited / n:.2f} V; max |diff| {worst:.1e}; peak +{first_peak:.0f} MiB",
    )
    row(
        table,
        f"{label}: fresh engine, first update incl. index build",
        f"{with_index:.1f} ms",
        f"x{plain / with_index:.0f} vs shade; process CPU {float(np.median(fresh_cpu)):.1f} ms;"
        f" of it the index {float(np.median(fresh_index)):.1f} ms; peak +{max(fresh_peak):.0f} MiB;"
        f" not counted: the mesh's frame and its tiles ({float(np.median(tiles_ms)):.1f} ms)",
    )
    floor = median_ms(lambda: np.copyto(engine.engine._out, plain_colors), 9)
    fresh_floor = median_ms(lambda: np.copyto(np.empty_like(plain_colors), plain_colors), 9)
    row(
        table,
        f"{label}: floor: one pass writing the output",
        f"{floor:.2f} ms",
        f"x{plain / floor:.0f} vs shade; into a new array (its pages mapped): {fresh_floor:.2f} ms",
    )
    moved = iter(  # the frames' light lists, made beforehand: the timing is the update's alone
        [
            [dataclasses.replace(li, position=(li.position[0] + 1e-3 * k, *li.position[1:])) for li in lights]
            for k in range(1, 7)
        ]
    )
    with PeakMemory() as memory:
        every = median_ms(lambda: engine.update(next(moved)), 5)
    row(
        table,
        f"{label}: engine, all {count} moving",
        f"{every:.1f} ms",
        f"x{plain / every:.0f} vs shade; peak +{memory.extra:.0f} MiB",
    )
    engine.update(lights)
    row(
        table,
        f"{label}: contribution cache",
        f"{s.cache_bytes / 2**20:.1f} MiB",
        f"{s.cache_bytes / count / 1024:.0f} KiB per light"
        " (8 B per lit vertex; a batch keeps its unlit candidates' slack while under half)",
    )
    row(table, f"{label}: index", f"{s.index_bytes / 2**20:.1f} MiB")

    times, cpu_times = [], []  # wall, and this thread's CPU time (not counting preemption by other processes)
    ratios, beside = [], []  # per block of frames: `shade` measured just before it, and its ratio to the block
    middle = count // 2  # the engine matches lights in list order: not its first one
    steps = iter(range(10**9))

    def drag_frame() -> np.ndarray:
        a = 0.02 * next(steps)
        lights[middle] = dataclasses.replace(lights[middle], position=(0.6 * np.cos(a), 0.6 * np.sin(a), 0.02))
        cpu = time.thread_time()  # read outside the wall time: the call costs about 0.7 us on this machine
        start = time.perf_counter()
        colors = engine.update(lights)
        times.append(time.perf_counter() - start)
        cpu_times.append(time.thread_time() - cpu)
        return colors

    for _ in range(frames // _DRAG_BLOCK):  # the machine's speed drifts over seconds: the yardstick in turn
        beside.append(median_ms(lambda: shade(mesh, lights), 1))
        for _ in range(_DRAG_BLOCK):
            drag_frame()
        ratios.append(beside[-1] / (1e3 * float(np.median(times[-_DRAG_BLOCK:]))))
    with PeakMemory() as memory:  # the drag's own memory: more frames, without the `shade`s and their results
        for _ in range(_DRAG_BLOCK):
            colors = drag_frame()
    times, cpu_times = times[: len(ratios) * _DRAG_BLOCK], cpu_times[: len(ratios) * _DRAG_BLOCK]
    drag = 1e3 * float(np.median(times))
    worst = float(abs(colors - shade(mesh, lights)).max())
    row(
        table,
        f"{label}: drag one light, per frame",
        f"{drag:.3f} ms",
        f"x{float(np.median(ratios)):.0f} vs shade in turn ({len(ratios)} blocks of {_DRAG_BLOCK} frames,"
        f" x{min(ratios):.0f}-{max(ratios):.0f}; shade {min(beside):.0f}-{max(beside):.0f} ms);"
        f" p95 {1e3 * np.percentile(times, 95):.3f} ms;"
        f" max {1e3 * max(times):.2f} ms; CPU p95 {1e3 * np.percentile(cpu_times, 95):.3f} ms,"
        f" max {1e3 * max(cpu_times):.2f} ms; {engine.stats.vertices_written} rows written; max |diff| {worst:.1e};"
        f" peak +{memory.extra:.0f} MiB",
    )
    recolor = [0.0]

    def recolored() -> None:
        recolor[0] = 1.0 - recolor[0]
        lights[5] = dataclasses.replace(lights[5], color=(recolor[0], 0.5, 0.5))
        engine.update(lights)

    with PeakMemory() as memory:
        recolor_ms = median_ms(recolored, 50)
        still_ms = median_ms(lambda: engine.update(lights), 50)
    row(table, f"{label}: recolor one light, per frame", f"{recolor_ms:.3f} ms", f"peak +{memory.extra:.0f} MiB")
    row(table, f"{label}: nothing changed", f"{still_ms:.3f} ms")


def memory_floor(lib: ctypes.CDLL, mesh: Mesh, rows: int):
    """A no-argument call of the C memory pass (`bench/memory_pass.c`) on both cores over the first
    `rows` positions of the mesh's vertex grid, into an output of its own; and the bytes it moves: each
    point's 24 bytes read, its 4-byte row index, its 12-byte row written (and read first by the cache)."""
    grid = vertex_grid(mesh)
    out = np.zeros((mesh.vertex_count, 3), dtype=np.float32)
    arguments = (grid.sorted.ctypes, ctypes.c_int(mesh.vertex_count), grid.order.ctypes, out.ctypes)

    def piece(start: int, stop: int) -> None:
        lib.memory_pass(ctypes.c_int(start), ctypes.c_int(stop), *arguments)

    return (lambda: kernels.on_cores(piece, rows)), rows * (24 + 4 + 2 * 12)


def bench_moving(
    table, side: int, count: int, reach: float, moving: list[int], frames: int, c_loop, floor_pass
) -> None:
    """The engine kept across frames while `m` of `count` small lights move every frame (the first m of
    the list, each a small step), against all-pairs `shade` of the same lights. Two orders: in turn (an
    update, then a `shade`: both see the same machine load, and `shade`'s 18 MB pass evicts the
    engine's arrays from the cache between its frames), and consecutive (`frames` updates back to back,
    as in a viewer whose frames only shade, between the `shade`s of the in-turn rounds). Beside them, one
    call of the all-pairs C loop (`bench/shade_loop.c`, vectorised by gcc, one core) on the same lights."""
    mesh = height_field(side)
    lights = small_lights(count, reach)
    label = f"{mesh.vertex_count // 1000}k vertices, {count} lights of ~{100 * reach:g}%"
    engine = Lighting(mesh)
    engine.update(lights)
    steps = iter(range(1, 10**9))
    for m in moving:
        frame_lights, making = [], []  # the frames' light lists, made beforehand: the timing is the update's alone
        for _ in range(3 * frames + 1):
            dx = 1e-4 * (next(steps) % 200)  # back and forth over 0.02, so the lights stay on the grid
            start = time.perf_counter()
            lights[:m] = [
                dataclasses.replace(li, position=(li.position[0] + dx, *li.position[1:])) for li in lights[:m]
            ]
            making.append(time.perf_counter() - start)
            frame_lights.append(list(lights))
        engine.update(frame_lights[0])
        plain, every, consecutive, written = [], [], [], []
        with PeakMemory() as memory:
            for k, frame in enumerate(frame_lights[1 : frames + 1]):  # in turn: the same machine load
                every.append(median_ms(lambda: engine.update(frame), 1))  # noqa: B023 - called right here
                written.append(engine.stats.vertices_written)
                plain.append(median_ms(lambda: shade(mesh, frame), 1))  # noqa: B023
                cold, warm = frame_lights[frames + 1 + 2 * k : frames + 3 + 2 * k]
                engine.update(cold)  # the first after a `shade` is not counted: its caches are cold
                consecutive.append(median_ms(lambda: engine.update(warm), 1))  # noqa: B023
        plain_ms, every_ms = float(np.median(plain)), float(np.median(every))
        consecutive_ms = float(np.median(consecutive))
        again = list(frame_lights[3 * frames])  # the lights of the last update, in a new list
        still_ms = median_ms(lambda: engine.update(again), 9)  # noqa: B023 - called right here
        assert not engine.changed
        worst = float(abs(engine.update(lights) - shade(mesh, lights)).max())
        s = engine.stats
        row(table, f"{label}: shade (all pairs), in turn", f"{plain_ms:.1f} ms")
        c_call, _ = c_caller(c_loop, mesh, frame_lights[frames])
        c_ms = median_ms(c_call, 1)
        row(table, f"{label}: C loop (all pairs, one core)", f"{c_ms:.1f} ms", f"x{plain_ms / c_ms:.2f} vs shade")
        memory_note = (
            f"cache {s.cache_bytes / 2**20:.1f} MiB, index {s.index_bytes / 2**20:.1f} MiB;"
            f" peak +{memory.extra:.0f} MiB (both); max |diff| {worst:.1e}"
        )
        kind = "clustered" if s.cache_bytes == 0 else "edited"
        rows = int(np.median(written))
        floor_call, floor_bytes = memory_floor(floor_pass, mesh, rows)
        floors, floor_plain = [], []
        for frame in frame_lights[1 : frames + 1]:  # as the engine's in-turn updates: two after a `shade`
            floor_plain.append(median_ms(lambda: shade(mesh, frame), 1))  # noqa: B023 - called right here
            floor_call(), floor_call()
            floors.append(median_ms(floor_call, 1))
        floor_ms, floor_plain_ms = float(np.median(floors)), float(np.median(floor_plain))
        row(
            table,
            f"{label}: engine, {m} of {count} moving, in turn",
            f"{every_ms:.2f} ms",
            f"x{plain_ms / every_ms:.1f} vs shade; {kind}; {memory_note}",
        )
        row(
            table,
            f"{label}: memory floor of such a frame (C, both cores)",
            f"{floor_ms:.2f} ms",
            f"x{every_ms / floor_ms:.2f} of it the engine; shade x{floor_plain_ms / floor_ms:.1f} of it (in turn,"
            f" {floor_plain_ms:.1f} ms); {floor_bytes / 2**20:.0f} MiB moved, the frame's {rows} rows",
        )
        row(
            table,
            f"{label}: engine, {m} of {count} moving, consecutive",
            f"{consecutive_ms:.2f} ms",
            f"x{plain_ms / consecutive_ms:.1f} vs shade; {kind}",
        )
        row(table, f"{label}: nothing changed after {m} moving", f"{still_ms:.3f} ms", "the same lights in a new list")
        row(
            table,
            f"{label}: the {m} moved lights made (dataclasses.replace)",
            f"{1e3 * float(np.median(making)):.2f} ms",
            "the program's part of such a frame, not the engine's",
        )
        middle = count // 2  # then one light dragged: the first edit makes the entries a clustered frame left out
        firsts, seconds = [], []
        with PeakMemory() as memory:
            for k in range(5):  # the first round also loads the drag's compiled code (once per process)
                engine.update(frame_lights[-1 - k % 2])  # all m moved since the last update
                dragged = list(frame_lights[-1 - k % 2])
                dragged[middle] = dataclasses.replace(lights[middle], position=(0.1, 0.1 + 0.01 * k, 0.02))
                firsts.append(median_ms(lambda: engine.update(dragged), 1))  # noqa: B023 - called right here
                dragged[middle] = dataclasses.replace(lights[middle], position=(0.11, 0.1 + 0.01 * k, 0.02))
                seconds.append(median_ms(lambda: engine.update(dragged), 1))  # noqa: B023
        engine.update(lights)
        first_edit = float(np.median(firsts))
        row(
            table,
            f"{label}: first drag after {m} moved",
            f"{first_edit:.2f} ms",
            f"x{plain_ms / first_edit:.1f} vs shade (median of 5 rounds; the first {firsts[0]:.1f} ms);"
            f" the next drag {float(np.median(seconds)):.3f} ms; cache {engine.stats.cache_bytes / 2**20:.1f} MiB;"
            f" peak +{memory.extra:.0f} MiB",
        )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller meshes and fewer repeats")
    parser.add_argument("--moving", action="store_true", help="only the many lights in motion")
    args = parser.parse_args()
    table: list[tuple[str, str, str]] = []
    print(f"machine: {machine_name()}")
    with tempfile.TemporaryDirectory() as folder:
        c_loop = build_c_loop(Path(folder), "C vec")
        floor_pass = build_c(Path(folder), "C vec", "memory_pass.c")
        floor_pass.memory_pass.restype = None
        print(f"{'case':<58} {'median':>14}  notes")
        if args.quick:
            bench_full(table, 316, 5)
            bench_many(table, 316, 64, 0.005, 60)
            bench_moving(table, 316, 256, 0.005, [256, 64], 5, c_loop, floor_pass)
        elif args.moving:
            bench_moving(table, 707, 256, 0.005, [256, 64], 9, c_loop, floor_pass)
            bench_moving(table, 707, 4096, 0.0005, [4096], 5, c_loop, floor_pass)
        else:
            bench_full(table, 316, 15)
            bench_full(table, 1000, 9)
            bench_many(table, 707, 256, 0.005, 300)
            bench_many(table, 1000, 256, 0.005, 300)
            bench_moving(table, 707, 256, 0.005, [256, 64], 9, c_loop, floor_pass)
            bench_moving(table, 707, 4096, 0.0005, [4096], 5, c_loop, floor_pass)


if __name__ == "__main__":
    main()
