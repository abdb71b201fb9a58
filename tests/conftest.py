"""Fixtures for the windowed viewer tests: real glfw windows on the display (Xvfb in CI).

A windowed test opens its viewer in-process with a fresh glfw init and terminate,
and fails with the viewer's own message (WindowError) when there is no display:
it never skips.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

#: The repository root, and the scene `vertexlight` opens by default.
ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENE = ROOT / "assets" / "scene.obj"


@pytest.fixture(scope="session", autouse=True)
def hold_the_x_server() -> Iterator[None]:
    """Keep one X connection open for the whole session. An X server such as Xvfb resets when
    its last client disconnects and refuses connections meanwhile: without this, the fresh
    glfw init of one windowed test can land in the reset that the previous test's terminate
    caused. Does nothing without a display (the windowed tests then fail on their own)."""
    library = ctypes.util.find_library("X11") if os.environ.get("DISPLAY") else None
    if library is None:
        yield
        return
    xlib = ctypes.CDLL(library)
    xlib.XOpenDisplay.restype = ctypes.c_void_p
    xlib.XOpenDisplay.argtypes = [ctypes.c_char_p]
    xlib.XCloseDisplay.argtypes = [ctypes.c_void_p]
    display = xlib.XOpenDisplay(None)
    yield
    if display:
        xlib.XCloseDisplay(display)


@pytest.fixture
def open_viewer() -> Iterator[Callable]:
    """open_viewer(scene, size=(1280, 720)) -> a Viewer (vsync off), closed after the test."""
    from app.ui.viewer import Viewer, ViewerOptions

    opened = []

    def open_(scene, size=(1280, 720)):
        viewer = Viewer(scene, ViewerOptions(size=size, vsync=False))
        opened.append(viewer)
        return viewer

    yield open_
    for viewer in opened:
        viewer.close()


def floor_mesh(cells: int = 8, size: float = 4.0, uvs: bool = False, texture: str | Path | None = None):
    """A flat square floor (y = 0, normals up, centred on the origin) of cells x cells quads,
    wound counter-clockwise seen from above; uvs span [0, 1] over it."""
    import numpy as np

    import lighting

    s = np.linspace(-size / 2, size / 2, cells + 1)
    x, z = np.meshgrid(s, s, indexing="ij")
    positions = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    i, j = (a.ravel() for a in np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij"))
    a, b, c, d = i * (cells + 1) + j, (i + 1) * (cells + 1) + j, (i + 1) * (cells + 1) + j + 1, i * (cells + 1) + j + 1
    triangles = np.concatenate([np.stack([a, d, c], 1), np.stack([a, c, b], 1)])
    uv = positions[:, [0, 2]] / size + 0.5 if uvs else None
    return lighting.Mesh(positions, normals, triangles, uvs=uv, texture=texture)


@pytest.fixture
def floor() -> Callable:
    """The `floor_mesh` factory."""
    return floor_mesh
