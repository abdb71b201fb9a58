"""The viewer's launch and idle cost: time from process start to the first frame, and CPU while nothing moves.

Startup: `vertexlight` on the bundled scene as a fresh process, several runs; the
time is wall clock from just before the process is spawned to the return of its
first glfw.swap_buffers (the process then exits at once). Yardsticks from the same
runs: a bare `python -c pass`, and the same process importing the modules the
viewer needs (numpy, glfw, PyOpenGL, imgui-bundle) and nothing else. Python's
bytecode is kept between the runs, as on a user's machine (`machine.user_environment`).

Idle: `vertexlight` left open (vsync on, as a user starts it), given SETTLE_S to
draw its first frames and compute its error readout, then its CPU time
(utime + stime of /proc/PID/stat, all threads) over IDLE_S seconds of nothing
happening, as a share of one core. Yardstick: the same with `--animate` (a frame
drawn all the time).

Run: xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" .venv/bin/python bench/bench_launch.py
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time

from machine import machine_name, user_environment

#: Run in the child: the first swapped frame prints the wall time and ends the process.
FIRST_FRAME = """
import os, sys, time
import app.gl  # as `vertexlight` does before glfw: names the GLFW library
import glfw
swap = glfw.swap_buffers
def first(window):
    swap(window)
    print(repr(time.time()), flush=True)
    os._exit(0)
glfw.swap_buffers = first
from app.main import main
main(sys.argv[1:])
"""
#: imgui_bundle before glfw: it names its GLFW library for pyGLFW, as the viewer does (see app/gl/glfw_library.py)
IMPORTS = "import numpy, imgui_bundle, glfw, OpenGL.GL; from imgui_bundle import imgui, implot"
#: Seconds an idle viewer gets before measuring: its first frames, the render-path probe, the error readout.
SETTLE_S = 6.0
IDLE_S = 10.0
TICKS = os.sysconf("SC_CLK_TCK")


def wall_seconds(args: list[str], until_printed: bool) -> float:
    """Seconds from spawning `python args` to its printed time (until_printed) or to its exit."""
    start = time.time()
    done = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=user_environment(), check=True)
    if until_printed:
        return float(done.stdout.strip().splitlines()[-1]) - start
    return time.time() - start


def cpu_seconds(pid: int) -> float:
    """utime + stime of process `pid` (all its threads) in seconds."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / TICKS


def idle_share(extra: list[str]) -> float:
    """Share of one core an open viewer uses over IDLE_S seconds after SETTLE_S seconds."""
    viewer = subprocess.Popen(
        [sys.executable, "-m", "app.main", *extra], stdout=subprocess.DEVNULL, env=user_environment()
    )
    try:
        time.sleep(SETTLE_S)
        if viewer.poll() is not None:
            sys.exit(f"bench_launch: the viewer exited with status {viewer.returncode}")
        before, start = cpu_seconds(viewer.pid), time.monotonic()
        time.sleep(IDLE_S)
        return (cpu_seconds(viewer.pid) - before) / (time.monotonic() - start)
    finally:
        viewer.terminate()
        viewer.wait()


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=7, help="startup runs of each (default 7)")
    args = p.parse_args()
    print(machine_name())
    load = os.getloadavg()[0]
    times: dict[str, list[float]] = {"python -c pass": [], "imports only": [], "vertexlight, first frame": []}
    for _ in range(args.runs):  # interleaved: all see the same load
        times["python -c pass"].append(wall_seconds(["-c", "pass"], until_printed=False))
        times["imports only"].append(wall_seconds(["-c", IMPORTS], until_printed=False))
        times["vertexlight, first frame"].append(wall_seconds(["-c", FIRST_FRAME], until_printed=True))
    print(f"\nstartup, median of {args.runs} runs (load average {load:.1f} at the start)")
    for name, values in times.items():
        print(f"  {name:<26} {statistics.median(values):6.3f} s   (min {min(values):.3f}, max {max(values):.3f})")
    print(f"\nCPU over {IDLE_S:.0f} s after {SETTLE_S:.0f} s open (load average {os.getloadavg()[0]:.1f})")
    print(f"  idle viewer                {idle_share([]) * 100:6.2f} % of a core")
    print(f"  --animate (yardstick)      {idle_share(['--animate']) * 100:6.2f} % of a core")


if __name__ == "__main__":
    main()
