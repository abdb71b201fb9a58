"""The glfw window and its OpenGL context: whatever version the driver gives, OpenGL 1.2 or newer.

No version or profile is asked for: glfw's defaults give the driver's highest context that
keeps the legacy calls (a compatibility profile with Mesa, NVIDIA and AMD; the 2.1 legacy
context on macOS; 1.4 over indirect GLX). The scene is drawn with OpenGL 1.x calls and the
panel with `app.gl.imgui_fixed` (1.2), so 1.2 is the minimum. Where the context is older or
lacks one of the entry points the panel calls, `open_window` raises WindowError naming what
is needed and what the driver offers (GL_VERSION, GL_RENDERER). What more the context can do
(buffers, shaders, ...) is `app.gl.capabilities`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import glfw
from OpenGL import GL

from app.gl.imgui_fixed import MINIMUM_VERSION, context_version, missing_entry_points

T = TypeVar("T")

#: The oldest context the viewer runs on: the fixed-function imgui renderer's minimum.
NEEDED_VERSION = MINIMUM_VERSION
_ADVICE = "use a driver with OpenGL 1.2 or newer, e.g. Mesa (llvmpipe works)"


class WindowError(RuntimeError):
    """No window or no suitable OpenGL context; the message names what is missing."""


def _glfw_call(call: Callable[..., T], *args: object) -> tuple[T, str | None]:
    """Run a glfw call; its result and glfw's description of what failed (None if nothing did).
    glfw's own report (a Python warning) is silenced: the caller says it better."""
    previous = glfw.ERROR_REPORTING
    glfw.ERROR_REPORTING = "ignore"
    try:
        glfw.get_error()  # forget older errors
        result = call(*args)
        code, description = glfw.get_error()
    finally:
        glfw.ERROR_REPORTING = previous
    if not code:
        return result, None
    text = description.decode(errors="replace") if isinstance(description, bytes) else str(description)
    return result, text


def _gl_string(name: int) -> str:
    value = GL.glGetString(name)
    return value.decode(errors="replace") if value else "?"


def context_problem() -> str | None:
    """Why the current context cannot run the viewer (too old, or an entry point missing), None if it can."""
    offered = f"the driver offers OpenGL {_gl_string(GL.GL_VERSION)} on {_gl_string(GL.GL_RENDERER)}"
    needed = f"OpenGL {NEEDED_VERSION[0]}.{NEEDED_VERSION[1]}"
    version = context_version()
    if version is None or version < NEEDED_VERSION:
        return f"vertexlight needs {needed} or newer: {offered}; {_ADVICE}"
    missing = missing_entry_points()
    if missing:
        return f"vertexlight needs {needed} with {', '.join(missing)}: {offered} without them; {_ADVICE}"
    return None


def open_window(width: int, height: int, title: str, visible: bool = True) -> object:
    """A window of width x height with a current OpenGL context of version NEEDED_VERSION or newer.

    Initialises glfw (call `close_window` to terminate it). Raises WindowError when
    there is no display or no such context; glfw is then terminated.
    """
    ok, problem = _glfw_call(glfw.init)
    if not ok:
        raise WindowError(
            f"cannot open a window: glfw found no display ({problem or 'glfw.init failed'}). "
            "Run vertexlight in a desktop session, or under a virtual X server: xvfb-run -a vertexlight ..."
        )
    glfw.default_window_hints()
    glfw.window_hint(glfw.VISIBLE, visible)
    glfw.window_hint(glfw.DEPTH_BITS, 24)
    window, problem = _glfw_call(glfw.create_window, width, height, title, None, None)
    if not window:
        glfw.terminate()
        raise WindowError(f"no OpenGL context at all (glfw: {problem or 'glfw.create_window failed'}); {_ADVICE}")
    glfw.make_context_current(window)
    problem = context_problem()
    if problem is not None:
        close_window(window)
        raise WindowError(problem)
    return window


def close_window(window: object) -> None:
    """Destroy the window and terminate glfw."""
    glfw.destroy_window(window)
    glfw.terminate()
