"""What the compiled kernels cost at start-up: numba's import, the first compile, loading the cache.

Each case runs in a fresh interpreter (the median of --repeat runs) and times, from before
`import lighting`, the first shade, engine update and gouraud_error of a small scene, with the
kernel cache in an empty temporary folder (first run after install: everything compiles) and
then in the filled one (every later start). The yardstick is the same script without lighting
(numpy only). Run: .venv/bin/python bench/bench_startup.py [--repeat 5]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile

#: The timed script: {body} is the import and the first calls, or nothing for the yardstick.
SCRIPT = """
import time
start = time.perf_counter()
import numpy as np
{body}
print(time.perf_counter() - start)
"""
FIRST_CALLS = """
import lighting
mesh = lighting.subdivide(lighting.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]]), 0.1)
lights = [lighting.PointLight((0.3, 0.3, 0.5), (1, 1, 1), 2.0)]
lighting.shade(mesh, lights)
lighting.Lighting(mesh).update(lights)
lighting.gouraud_error(mesh, lights, samples=4)
"""


def run(body: str, cache: str) -> float:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT.format(body=body)], capture_output=True, text=True, env=env, check=True
    )
    return float(done.stdout.split()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    from machine import machine_name

    print(f"machine: {machine_name()}")
    cold, warm, bare = [], [], []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as cache:
            bare.append(run("", cache))
            cold.append(run(FIRST_CALLS, cache))
            warm.append(run(FIRST_CALLS, cache))
    base = statistics.median(bare)
    for name, times in (("numpy only (yardstick)", bare), ("first run, empty cache", cold), ("later run, cache", warm)):
        median = statistics.median(times)
        spread = f"runs {min(times):.3f}-{max(times):.3f}"
        print(f"{name:<28} {median:7.3f} s  (+{median - base:.3f} s over the yardstick; {spread})")


if __name__ == "__main__":
    main()
