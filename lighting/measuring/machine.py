"""The machine a measurement ran on, for the record next to its numbers."""

from __future__ import annotations

import os
import platform


def machine_name() -> str:
    """CPU model, core count, OS and Python/numpy versions, for BENCHMARKS.md and the report."""
    import numpy as np

    try:
        with open("/proc/cpuinfo") as f:
            model = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        model = platform.processor() or platform.machine()
    return (
        f"{model}, {os.cpu_count()} cores, {platform.system()} {platform.machine()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}"
    )
