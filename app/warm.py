"""Compile everything the viewer runs through numba, ahead of use: `python -m app.warm`.

The setup scripts run it right after installing: the lighting kernels (`lighting.shading.warm`) and
immediate mode's compiled per-corner loop (`app.gl.element_loop`), so that a user's first
viewer start does not wait for the compiler (a test checks that it then compiles nothing).
"""

from __future__ import annotations

import sys
import time

from app.gl.element_loop import compile_ahead
from lighting.shading import warm


def main() -> int:
    start = time.perf_counter()
    warm.compile_all()
    compile_ahead()
    print(f"lighting kernels and the immediate-mode loop compiled and cached ({time.perf_counter() - start:.1f} s)",
          file=sys.stderr)  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
