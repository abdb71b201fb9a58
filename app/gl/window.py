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

from app.gl.imgui_fixed import MINIMUM_VERSION, context_version, gl_string, missing_entry_points

T = TypeVar("T")

#: The oldest context the viewer runs on: the fixed-function imgui renderer's minimum.
NEEDED_VERSION = MINIMUM_VERSION
_ADVICE = "use a driver with OpenGL 1.2 or newer, e.g. Mesa (llvmpipe works)"


#: Bytes per pixel a window costs: front and back color, depth and stencil, a screenshot read-back.
BYTES_PER_PIXEL = 15
#: The largest framebuffer a window may take (8K, 7680x4320, takes 0.5 GB): beyond it a software
#: rasteriser needs tens of seconds and gigabytes per frame (16384x16384: 37 s, 4.2 GB).
MAX_FRAMEBUFFER_BYTES = 1 << 30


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


def context_problem() -> str | None:
    """Why the current context cannot run the viewer (too old, or an entry point missing), None if it can."""
    version, renderer = gl_string(GL.GL_VERSION) or "?", gl_string(GL.GL_RENDERER) or "?"
    offered = f"the driver offers OpenGL {version} on {renderer}"
    needed = f"OpenGL {NEEDED_VERSION[0]}.{NEEDED_VERSION[1]}"
    version = context_version()
    if version is None or version < NEEDED_VERSION:
        return f"the viewer needs {needed} or newer: {offered}; {_ADVICE}"
    missing = missing_entry_points()
    if missing:
        return f"the viewer needs {needed} with {', '.join(missing)}: {offered} without them; {_ADVICE}"
    return None


def open_window(width: int, height: int, title: str, visible: bool = True) -> object:
    """A window of width x height with a current OpenGL context of version NEEDED_VERSION or newer.

    Initialises glfw (call `close_window` to terminate it). Raises WindowError when
    there is no display or no such context, or the size is more than the GL draws
    (GL_MAX_VIEWPORT_DIMS) or than MAX_FRAMEBUFFER_BYTES of framebuffer; glfw is then terminated.
    """
    need = width * height * BYTES_PER_PIXEL
    if need > MAX_FRAMEBUFFER_BYTES:
        raise WindowError(
            f"a {width}x{height} window needs about {need / 2**30:.1f} GiB of framebuffer memory, over the "
            f"limit of {MAX_FRAMEBUFFER_BYTES / 2**30:g} GiB: use a smaller size (up to about 8K, 7680x4320)"
        )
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
    most = [int(v) for v in GL.glGetIntegerv(GL.GL_MAX_VIEWPORT_DIMS)]
    if width > most[0] or height > most[1]:
        close_window(window)
        raise WindowError(f"a {width}x{height} window is larger than this OpenGL draws ({most[0]}x{most[1]} at most)")
    return window


def close_window(window: object) -> None:
    """Destroy the window and terminate glfw."""
    glfw.destroy_window(window)
    glfw.terminate()
