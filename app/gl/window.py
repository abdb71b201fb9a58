"""The glfw window and its OpenGL context: compatibility profile, version 3.3 or newer, GLSL 3.30.

glBegin/glEnd and the fixed-function pipeline need the compatibility profile;
imgui-bundle's Python renderer needs GLSL 330, i.e. OpenGL 3.3. Where either is
missing, `open_window` raises WindowError saying what is needed, what the driver
offers instead, and what to do.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from typing import TypeVar

import glfw
from OpenGL import GL

T = TypeVar("T")

GL_VERSION = (3, 3)
#: The panel's shaders are `#version 330`.
GLSL_VERSION = (3, 30)
_ADVICE = (
    "vertexlight draws with legacy OpenGL (glBegin) and its panel needs GLSL 330: use a driver offering "
    "both, e.g. Mesa (llvmpipe works; macOS offers no compatibility profile above 2.1)."
)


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


def _gl_string(name: int) -> str:
    value = GL.glGetString(name)
    return value.decode(errors="replace") if value else "?"


def _offered_context() -> str:
    """What the driver gives when asked for no particular version, e.g. "OpenGL 3.2 (Compatibility
    Profile) Mesa 22.3.6 on llvmpipe": the "found" of the message when the needed context is refused."""
    glfw.default_window_hints()
    glfw.window_hint(glfw.VISIBLE, False)
    window, problem = _glfw_call(glfw.create_window, 16, 16, "vertexlight probe", None, None)
    if not window:
        return f"no OpenGL context at all ({problem or 'glfw.create_window failed'})"
    try:
        glfw.make_context_current(window)
        return f"OpenGL {_gl_string(GL.GL_VERSION)} on {_gl_string(GL.GL_RENDERER)}"
    finally:
        glfw.make_context_current(None)
        glfw.destroy_window(window)


def _glsl_version() -> tuple[int, int] | None:
    """The current context's GLSL version ("4.50 ..." -> (4, 50)); None if it does not say."""
    found = re.match(r"\s*(\d+)\.(\d+)", _gl_string(GL.GL_SHADING_LANGUAGE_VERSION))
    return (int(found[1]), int(found[2])) if found else None


def open_window(width: int, height: int, title: str, visible: bool = True) -> object:
    """A window of width x height with a current OpenGL >= 3.3 compatibility context.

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
    glfw.window_hint(glfw.CONTEXT_VERSION_MAJOR, GL_VERSION[0])
    glfw.window_hint(glfw.CONTEXT_VERSION_MINOR, GL_VERSION[1])
    glfw.window_hint(glfw.OPENGL_PROFILE, glfw.OPENGL_COMPAT_PROFILE)
    glfw.window_hint(glfw.VISIBLE, visible)
    glfw.window_hint(glfw.DEPTH_BITS, 24)
    window, problem = _glfw_call(glfw.create_window, width, height, title, None, None)
    needed = f"OpenGL {GL_VERSION[0]}.{GL_VERSION[1]} compatibility-profile context"
    if not window:
        offered = _offered_context()
        glfw.terminate()
        raise WindowError(
            f"no {needed} (version {GL_VERSION[0]}.{GL_VERSION[1]} or newer needed): the driver offers "
            f"{offered} (glfw: {problem or 'glfw.create_window failed'}). {_ADVICE}"
        )
    glfw.make_context_current(window)
    glsl = _glsl_version()
    if glsl is not None and glsl < GLSL_VERSION:
        found = f"OpenGL {_gl_string(GL.GL_VERSION)} with GLSL {_gl_string(GL.GL_SHADING_LANGUAGE_VERSION)}"
        close_window(window)
        raise WindowError(
            f"no GLSL {GLSL_VERSION[0]}.{GLSL_VERSION[1]} in the {needed}: the driver offers {found}. {_ADVICE}"
        )
    most = [int(v) for v in GL.glGetIntegerv(GL.GL_MAX_VIEWPORT_DIMS)]
    if width > most[0] or height > most[1]:
        close_window(window)
        raise WindowError(f"a {width}x{height} window is larger than this OpenGL draws ({most[0]}x{most[1]} at most)")
    return window


def close_window(window: object) -> None:
    """Destroy the window and terminate glfw."""
    glfw.destroy_window(window)
    glfw.terminate()
