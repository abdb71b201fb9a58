"""Which GLFW library pyGLFW loads: the one imgui-bundle's native module already uses.

Left to itself, `import glfw` globs the library folders for every libglfw and starts a
Python subprocess per candidate to read its version (to survive a library that crashes
on load), then loads the newest: about 70 ms of every start, more when the system has its
own GLFW. It would also be a second GLFW in the process beside the one imgui-bundle's
native module links (imgui-bundle points pyGLFW at its own for that reason, but only when
it is imported before glfw). Naming that library up front skips the search and keeps one
GLFW; without it, pyGLFW's own bundled library for the session (X11 unless Wayland). A
PYGLFW_LIBRARY the user set is kept.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path


def _package_folder(name: str) -> Path | None:
    spec = importlib.util.find_spec(name)
    return None if spec is None or spec.origin is None else Path(spec.origin).parent


def bundled_library() -> Path | None:
    """imgui-bundle's libglfw, else pyGLFW's bundled one for this session; None when neither exists."""
    candidates = []
    imgui = _package_folder("imgui_bundle")
    if imgui is not None:
        candidates.append(imgui / "libglfw.so.3")
    pyglfw = _package_folder("glfw")
    if pyglfw is not None:
        variant = os.environ.get("PYGLFW_LIBRARY_VARIANT", "").lower()
        if variant not in ("x11", "wayland"):
            variant = "wayland" if os.environ.get("XDG_SESSION_TYPE") == "wayland" else "x11"
        candidates.append(pyglfw / variant / "libglfw.so")
    return next((path for path in candidates if path.is_file()), None)


def name_bundled_library() -> None:
    """Set PYGLFW_LIBRARY before glfw is imported (Linux; unless the user set one)."""
    if os.environ.get("PYGLFW_LIBRARY") or not sys.platform.startswith("linux"):
        return
    path = bundled_library()
    if path is not None:
        os.environ["PYGLFW_LIBRARY"] = str(path)
