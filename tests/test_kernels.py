"""The compiled kernels' cache: once per machine, in a user cache folder when the package folder is read-only."""

from __future__ import annotations

import itertools
import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import lighting
from lighting.shading import kernels

#: Shades a small mesh with the package found on sys.path[0]; prints where it came from and the cache's counts.
PROBE = """
import json, sys
import numpy as np
import lighting
from lighting.shading import kernels
mesh = lighting.Mesh([[0, 0, 0], [1, 0, 0]], [[0, 0, 1], [0, 0, 1]], np.zeros((0, 3), int))
colors = lighting.shade(mesh, [lighting.PointLight((0, 0, 1), (1, 1, 1), 4.0)])
stats = kernels.shade_serial.stats
print(json.dumps({"file": lighting.__file__, "colors": colors.tolist(),
                  "hits": sum(stats.cache_hits.values()), "misses": sum(stats.cache_misses.values())}))
"""


def read_only_copy(folder: Path) -> Path:
    """A copy of the lighting package whose folders cannot be written (even by root: no __pycache__ folder
    can be made where a file of that name stands)."""
    package = folder / "site" / "lighting"
    shutil.copytree(Path(lighting.__file__).parent, package, ignore=shutil.ignore_patterns("__pycache__"))
    for sub in [package, *(p for p in package.rglob("*") if p.is_dir())]:
        (sub / "__pycache__").write_text("")
    for path in [package, *package.rglob("*")]:
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    return package


def probe(site: Path, cache: Path) -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env.update(XDG_CACHE_HOME=str(cache), HOME=str(cache), PYTHONDONTWRITEBYTECODE="1")
    done = subprocess.run(
        [sys.executable, "-c", f"import sys; sys.path.insert(0, {str(site)!r})\n{PROBE}"],
        capture_output=True, text=True, env=env, timeout=300, check=False,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    return json.loads(done.stdout.splitlines()[-1])


def test_a_read_only_package_compiles_into_the_user_cache_folder_and_loads_from_it_next_time(tmp_path):
    package = read_only_copy(tmp_path)
    cache = tmp_path / "cache"
    cache.mkdir()
    try:
        first = probe(package.parent, cache)
        second = probe(package.parent, cache)
    finally:
        for path in [package, *package.rglob("*")]:
            path.chmod(path.stat().st_mode | stat.S_IWUSR)
    assert Path(first["file"]).parent == package
    assert first["colors"][0] == [0.75, 0.75, 0.75]  # straight below the light, 1 away: att 0.75, ndotl 1
    assert (first["misses"], second["misses"]) == (1, 0) and second["hits"] == 1
    assert second["colors"] == first["colors"]
    cached = list((cache / "numba").rglob("*.nbi"))
    assert any("shade" in path.name for path in cached)
    assert sorted(p.name for p in package.rglob("*") if p.suffix in {".nbi", ".nbc"}) == []


def test_on_cores_covers_the_range_once_in_block_aligned_pieces():
    pieces = []
    kernels.on_cores(lambda start, stop: pieces.append((start, stop)), 5 * kernels.BLOCK + 7)
    pieces.sort()
    assert pieces[0][0] == 0 and pieces[-1][1] == 5 * kernels.BLOCK + 7
    assert all(a[1] == b[0] for a, b in itertools.pairwise(pieces))
    assert all(start % kernels.BLOCK == 0 for start, _ in pieces)


@pytest.mark.skipif(kernels._cores() < 2, reason="a helper thread: 2+ cores")
def test_an_error_in_a_helper_threads_piece_is_raised_in_the_caller_once_every_piece_ended():
    ended = []

    def task(start: int, stop: int) -> None:
        if start > 0:
            raise ValueError(f"piece {start}")
        ended.append(start)

    with pytest.raises(ValueError, match=r"^piece \d+$"):
        kernels.on_cores(task, 4 * kernels.BLOCK)
    assert ended == [0]
    pieces = []  # the helpers still take pieces after an error
    kernels.on_cores(lambda start, stop: pieces.append(start), 4 * kernels.BLOCK)
    assert sorted(pieces)[0] == 0 and len(pieces) == kernels._cores()


def test_shade_split_over_the_cores_equals_one_serial_kernel_call_bit_for_bit():
    from lighting.shading.shade import PARALLEL_PAIRS, ShadeStats, light_table, reaching_lights
    from tests.builders import point_grid

    mesh = point_grid(400, size=2.0)
    lights = [
        lighting.PointLight((0.1, 0.3, 0.2), (1.0, 0.5, 0.2), 1.5),
        lighting.PointLight((-0.4, 0.1, 0.3), (0.2, 0.4, 1.0), 0.6),
    ]
    assert mesh.vertex_count * len(lights) >= PARALLEL_PAIRS  # shade takes the split path
    frame = mesh.frame
    table = light_table(frame, reaching_lights(frame, lights, *mesh.bounds, ShadeStats()))
    serial = np.empty((mesh.vertex_count, 3), dtype=np.float32)
    columns = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz, frame.local64)
    kernels.shade_serial(*columns, table, np.array([0.05, 0.0, 0.1]), serial)
    np.testing.assert_array_equal(lighting.shade(mesh, lights, (0.05, 0.0, 0.1)), serial)


@pytest.mark.skipif(sys.platform != "linux" or kernels._cores() < 2, reason="per-thread nice: Linux, 2+ cores")
def test_the_helper_threads_run_at_the_priority_of_the_thread_that_calls():
    import threading

    seen: dict[str, dict[str, int]] = {"main": {}, "worker": {}}

    def record(into: dict[str, int]):
        def task(start: int, stop: int) -> None:
            into[threading.current_thread().name] = os.getpriority(os.PRIO_PROCESS, threading.get_native_id())

        return task

    def niced() -> None:
        os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), os.getpriority(os.PRIO_PROCESS, 0) + 5)
        kernels.on_cores(record(seen["worker"]), 4 * kernels.BLOCK)

    kernels.on_cores(record(seen["main"]), 4 * kernels.BLOCK)
    worker = threading.Thread(target=niced, name="niced")
    worker.start()
    worker.join()
    main_nice = os.getpriority(os.PRIO_PROCESS, 0)
    assert len(seen["main"]) == len(seen["worker"]) == 2  # the caller and a helper each ran a piece
    assert set(seen["main"].values()) == {main_nice}
    assert set(seen["worker"].values()) == {min(main_nice + 5, 19)}
