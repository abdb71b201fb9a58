"""The compiled kernels' cache: once per machine, in a user cache folder when the package folder is read-only."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import lighting

#: Shades a small mesh with the package found on sys.path[0]; prints where it came from and the cache's counts.
PROBE = """
import json, sys
import numpy as np
import lighting
from lighting import kernels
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
    (package / "__pycache__").write_text("")
    for path in [package, *package.iterdir()]:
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
        for path in [package, *package.iterdir()]:
            path.chmod(path.stat().st_mode | stat.S_IWUSR)
    assert Path(first["file"]).parent == package
    assert first["colors"][0] == [0.75, 0.75, 0.75]  # straight below the light, 1 away: att 0.75, ndotl 1
    assert (first["misses"], second["misses"]) == (1, 0) and second["hits"] == 1
    assert second["colors"] == first["colors"]
    cached = list((cache / "numba").rglob("*.nbi"))
    assert any("shade" in path.name for path in cached)
    assert sorted(p.name for p in package.iterdir() if p.suffix in {".nbi", ".nbc"}) == []
