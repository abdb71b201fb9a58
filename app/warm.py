"""Compile everything the viewer runs through numba, ahead of use: `python -m app.warm`.

The setup scripts run it right after installing: the lighting kernels (`lighting.shading.warm`) and
immediate mode's compiled per-corner loop (`app.gl.element_loop`), so that a user's first
viewer start does not wait for the compiler (a test checks that it then compiles nothing).
An installed copy (a wheel, pipx) has had no such step: its first start finds no cache, says so
(`warm_if_first_run`) and compiles once, into the package's `__pycache__` or, when site-packages
is read-only, the user's cache folder, where numba looks next.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import sys
import time
from pathlib import Path

#: The files whose numba functions are cached (`cache=True`), by package and path in it.
CACHED_SOURCES = (("lighting", "shading/kernels.py"), ("app", "gl/element_loop.py"))
#: What the first start of an installed copy says it waits for: measured 12-32 s on a loaded
#: 2-core machine (11-14 s idle), so the middle of that.
FIRST_COMPILE_SECONDS = 20


def main() -> int:
    from app.gl.element_loop import compile_ahead
    from lighting.shading import warm

    start = time.perf_counter()
    warm.compile_all()
    compile_ahead()
    print(f"lighting kernels and the immediate-mode loop compiled and cached ({time.perf_counter() - start:.1f} s)",
          file=sys.stderr)  # fmt: skip
    return 0


def cache_folders(source: Path) -> list[Path]:
    """Where numba keeps the cache of the functions of `source`, in the order it looks: NUMBA_CACHE_DIR
    when set, `__pycache__` beside the file, the user's cache folder (XDG_CACHE_HOME or ~/.cache, then
    numba/). Computed without importing numba (0.4 s), as numba 0.68 names them (a test compares)."""
    folder = source.resolve().parent
    subpath = f"{folder.name}_{hashlib.sha1(str(folder).encode()).hexdigest()}"
    folders = [Path(os.environ["NUMBA_CACHE_DIR"]) / subpath] if os.environ.get("NUMBA_CACHE_DIR") else []
    folders.append(folder / "__pycache__")
    if sys.platform == "darwin":
        user = Path.home() / "Library" / "Caches"
    else:
        user = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folders.append(user / "numba" / subpath)
    return folders


def is_cached() -> bool:
    """Whether numba has an index of compiled functions for every file in CACHED_SOURCES (found from
    the packages' folders: importing the modules would import numba, OpenGL)."""
    for package, path in CACHED_SOURCES:
        source = Path(importlib.util.find_spec(package).origin).parent / path
        if not any(any(folder.glob(f"{source.stem}.*.nbi")) for folder in cache_folders(source) if folder.is_dir()):
            return False
    return True


def warm_if_first_run() -> None:
    """On a first start without a cache (an installed copy), say what the wait is and compile once."""
    if os.environ.get("NUMBA_DISABLE_JIT") == "1" or is_cached():
        return
    print(
        f"vertexlight: compiling the lighting kernels once, about {FIRST_COMPILE_SECONDS} s "
        "(later starts load them from the cache)...",
        file=sys.stderr,
        flush=True,
    )
    main()


if __name__ == "__main__":
    sys.exit(main())
