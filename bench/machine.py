"""Shared by the benchmarks: the machine's name for the record, robust timing, child processes as users run them."""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Callable
from pathlib import Path

from lighting.measuring.machine import machine_name

__all__ = ["PeakMemory", "machine_name", "median_ms", "median_seconds", "user_environment"]


def user_environment() -> dict[str, str]:
    """The environment for a timed child process, as on a user's machine: Python keeps the bytecode of
    what it imports (in the sources' `__pycache__`) even where PYTHONDONTWRITEBYTECODE is set, as in
    some sandboxes, where every start would compile the project's sources again."""
    return {name: value for name, value in os.environ.items() if name != "PYTHONDONTWRITEBYTECODE"}


def median_seconds(fn: Callable[[], object], repeat: int, warmup: bool = True) -> float:
    """Median wall time of `repeat` calls (after one untimed warm-up call unless told not to)."""
    if warmup:
        fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def median_ms(fn: Callable[[], object], repeat: int) -> float:
    """Median milliseconds of `repeat` calls, no warm-up: for interleaved single calls."""
    return 1e3 * median_seconds(fn, repeat, warmup=False)


class PeakMemory:
    """Peak resident memory of the process within a `with` block, above what it held on entry (MiB).

    Resets the kernel's high-water mark (/proc/self/clear_refs, Linux); reads VmHWM and VmRSS.
    Counts every allocation: numpy's, numba's and the C library's alike.
    """

    def __enter__(self) -> PeakMemory:
        Path("/proc/self/clear_refs").write_text("5")
        self.before = _status_mib("VmRSS")
        return self

    def __exit__(self, *exc: object) -> None:
        self.peak = _status_mib("VmHWM")
        self.extra = self.peak - self.before


def _status_mib(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1]) / 1024
    raise RuntimeError(f"/proc/self/status has no {field}")
