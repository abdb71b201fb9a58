"""The glfw window and its OpenGL context: compatibility profile, version 3.3 or newer.

glBegin/glEnd and the fixed-function pipeline need the compatibility profile;
imgui-bundle's Python renderer needs GLSL 330, i.e. OpenGL 3.3. Where either is
missing, `open_window` raises WindowError saying what is missing and what to do.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

import glfw

T = TypeVar("T")

GL_VERSION = (3, 3)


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


def open_window(width: int, height: int, title: str, visible: bool = True) -> object:
    """A window of width x height with a current OpenGL >= 3.3 compatibility context.

    Initialises glfw (call `close_window` to terminate it). Raises WindowError when
    there is no display or no such context.
    """
    ok, problem = _glfw_call(glfw.init)
    if not ok:
        raise WindowError(
            f"cannot open a window: glfw found no display ({problem or 'glfw.init failed'}). "
            "Run vertexlight in a desktop session, or under a virtual X server: xvfb-run -a vertexlight ..."
        )
    glfw.default_window_hints()
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, GL_VERSION[0])
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, GL_VERSION[1])
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_COMPAT_PROFILE)
    glfw.window_hint(glfw.VISIBLE, visible)
    glfw.window_hint(glfw.DEPTH_BITS, 24)
    window, problem = _glfw_call(glfw.create_window, width, height, title, None, None)
    if not window:
        glfw.terminate()
        raise WindowError(
            f"no OpenGL {GL_VERSION[0]}.{GL_VERSION[1]} compatibility-profile context "
            f"({problem or 'glfw.create_window failed'}). vertexlight draws with legacy OpenGL "
            "(glBegin) and its panel needs GLSL 330: use a driver offering both, e.g. Mesa "
            "(llvmpipe works; macOS offers no compatibility profile above 2.1)."
        )
    glfw.make_context_current(window)
    return window


def close_window(window: object) -> None:
    """Destroy the window and terminate glfw."""
    glfw.destroy_window(window)
    glfw.terminate()
