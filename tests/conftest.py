"""Fixtures for the windowed viewer tests: real glfw windows on the display (Xvfb in CI); the headless `Controls`.

A windowed test opens its viewer in-process with a fresh glfw init and terminate,
and fails with the viewer's own message (WindowError) when there is no display:
it never skips.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import shutil
import subprocess
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import pytest

from tests.builders import LIGHTS, SIZE, floor_mesh

if TYPE_CHECKING:
    from app.ui.controls import Controls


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
    park_pointer()

    def open_(scene, size=(1280, 720)):
        viewer = Viewer(scene, ViewerOptions(size=size, vsync=False))
        opened.append(viewer)
        return viewer

    yield open_
    for viewer in opened:
        viewer.close()


def park_pointer() -> None:
    """Move the X pointer to the screen's far corner, off any viewer's window: a test that drove the
    real pointer (xdotool) may have left it over where the next test's panel opens, and a pointer
    over the panel makes imgui build the panel on every frame."""
    if os.environ.get("DISPLAY") and shutil.which("xdotool"):
        subprocess.run(["xdotool", "mousemove", "100000", "100000"], check=False, timeout=20)  # clamped to the corner


@pytest.fixture
def floor() -> Callable:
    """The `floor_mesh` factory."""
    return floor_mesh


@pytest.fixture
def controls() -> Controls:
    """Headless `Controls` over a floor lit by `LIGHTS`, its window `SIZE`."""
    from app.model.scene import Scene
    from app.ui.controls import Controls

    c = Controls(Scene(floor_mesh(), list(LIGHTS), (0.1, 0.1, 0.1)))
    c.window_size = SIZE
    return c


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Every test that opens a viewer (the `open_viewer` fixture) is a `window` test, marked or not."""
    for item in items:
        if "open_viewer" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.window)
