"""What the compiled kernels cost at start-up: numba's import, the first compile, loading the cache.

Each case runs in a fresh interpreter (the median of --repeat runs) and times, from before
`import lighting`, what the viewer's first frame needs (`lighting.shading.warm.first_frame`: the first
shade and engine update of a small scene) and then the first edits of its lights and the first
gouraud_error (the viewer runs them later: at the first drag, and in a background thread), with
the kernel cache in an empty temporary folder (first run after install: everything compiles) and
then in the filled one (every later start). Wall and process CPU time (on a shared machine the
CPU time is the steadier one). The yardstick is the same script without lighting (numpy only).
Python keeps the bytecode of lighting's sources (`machine.user_environment`), as it does on a user's
machine from the first start on: with PYTHONDONTWRITEBYTECODE set, as in some sandboxes, every start
would compile them again (about 0.05 s on the AMD EPYC machine).
With --baseline DIR, a folder holding another version's `lighting` (`git archive REV lighting |
tar -x -C DIR`), later starts to the first frame are then timed in rounds: this checkout's, that
version's and the yardstick's in turn, each version with its own filled cache. A change's gain is a
few hundredths of a second, under the spread of single runs on a shared machine, whose speed also
drifts from minute to minute: taken in turn, the three see the same machine.
Run: .venv/bin/python bench/bench_startup.py [--repeat 5] [--baseline DIR --rounds 25]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from machine import machine_name, user_environment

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
import lighting.shading.warm
mesh, lights = lighting.shading.warm.first_frame()
"""
FIRST_ERROR = "lighting.shading.warm.first_edits(mesh, lights); lighting.shading.warm.first_error(mesh, lights)"
#: Columns of the script's output.
TIMES = ("frame wall", "frame CPU", "+ edits, error wall", "+ edits, error CPU")


def run(frame: str, error: str, cache: str, root: Path | None = None) -> list[float]:
    """The script's four times, with the kernel cache in `cache` and, given a `root`, its `lighting`."""
    env = user_environment() | {"NUMBA_CACHE_DIR": cache}
    if root is not None:
        env["PYTHONPATH"] = str(root)
    script = SCRIPT.format(frame=frame, error=error)
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, cwd=root, check=True)
    return [float(v) for v in done.stdout.split()[-4:]]


def against(baseline: Path, rounds: int) -> None:
    """Later starts to the first frame, this checkout's, the baseline's and the yardstick's in turn (the
    order rotates each round), each version's kernels cached once beforehand in a folder of its own."""
    with tempfile.TemporaryDirectory() as ours, tempfile.TemporaryDirectory() as theirs:
        versions = {"this checkout": (ours, None), f"baseline {baseline}": (theirs, baseline)}
        for cache, root in versions.values():
            run(FIRST_FRAME, FIRST_ERROR, cache, root)
        versions["numpy only (yardstick)"] = (ours, None)
        scripts = dict.fromkeys(versions, FIRST_FRAME) | {"numpy only (yardstick)": ""}
        names = list(versions)
        times: dict[str, list[float]] = {name: [] for name in names}
        for i in range(rounds):
            for name in names[i % 3 :] + names[: i % 3]:
                times[name].append(run(scripts[name], "", *versions[name])[0])
    bare = statistics.median(times.pop("numpy only (yardstick)"))
    print(f"later starts to the first frame, {rounds} rounds, in turn with the yardstick ({bare:.3f} s): wall s")
    for name, walls in times.items():
        median = statistics.median(walls)
        print(f"  {name:<40} median {median:.3f} (+{median - bare:.3f}), min {min(walls):.3f}")
    ours_runs, theirs_runs = times.values()
    step = statistics.median(a - b for a, b in zip(ours_runs, theirs_runs, strict=True))
    print(f"  median of the rounds' differences (this checkout - baseline): {step:+.3f} s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--baseline", type=Path, help="a folder holding another version's lighting package")
    parser.add_argument("--rounds", type=int, default=25, help="later starts against the baseline, in turn")
    args = parser.parse_args()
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
    if args.baseline is not None:
        against(args.baseline.resolve(), args.rounds)


if __name__ == "__main__":
    main()
