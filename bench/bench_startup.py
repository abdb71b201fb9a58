"""What the compiled kernels cost at start-up: numba's import, the first compile, loading the cache.

Each case runs in a fresh interpreter (the median of --repeat runs) and times, from before
`import lighting`, what the viewer's first frame needs (`lighting.warm.first_frame`: the first
shade and engine update of a small scene) and then the first edits of its lights and the first
gouraud_error (the viewer runs them later: at the first drag, and in a background thread), with
the kernel cache in an empty temporary folder (first run after install: everything compiles) and
then in the filled one (every later start). Wall and process CPU time (on a shared machine the
CPU time is the steadier one). The yardstick is the same script without lighting (numpy only).
Run: .venv/bin/python bench/bench_startup.py [--repeat 5]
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
start, cpu = time.perf_counter(), time.process_time()
import numpy as np
{frame}
frame, frame_cpu = time.perf_counter() - start, time.process_time() - cpu
{error}
print(frame, frame_cpu, time.perf_counter() - start, time.process_time() - cpu)
"""
FIRST_FRAME = """
import lighting.warm
mesh, lights = lighting.warm.first_frame()
"""
FIRST_ERROR = "lighting.warm.first_edits(mesh, lights); lighting.warm.first_error(mesh, lights)"
#: Columns of the script's output.
TIMES = ("frame wall", "frame CPU", "+ edits, error wall", "+ edits, error CPU")


def run(frame: str, error: str, cache: str) -> list[float]:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    script = SCRIPT.format(frame=frame, error=error)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, check=True)
    return [float(v) for v in done.stdout.split()[-4:]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    from machine import machine_name

    print(f"machine: {machine_name()}")
    cold, warm, bare = [], [], []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as cache:
            bare.append(run("", "", cache))
            cold.append(run(FIRST_FRAME, FIRST_ERROR, cache))
            warm.append(run(FIRST_FRAME, FIRST_ERROR, cache))
    base = [statistics.median(column) for column in zip(*bare, strict=True)]
    print(f"{'median s (over the yardstick)':<28} " + " ".join(f"{t:>16}" for t in TIMES))
    for name, times in (("numpy only (yardstick)", bare), ("first run, empty cache", cold), ("later run, cache", warm)):
        medians = [statistics.median(column) for column in zip(*times, strict=True)]
        print(f"{name:<28} " + " ".join(f"{m:7.3f} (+{m - b:5.3f})" for m, b in zip(medians, base, strict=True)))


if __name__ == "__main__":
    main()
