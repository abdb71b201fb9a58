"""Shared by the benchmarks: the machine's name for the record, and robust timing."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable

from lighting.machine import machine_name

__all__ = ["machine_name", "median_ms", "median_seconds"]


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
