"""From window coordinates to framebuffer pixels, for HiDPI screens where the two differ.

glfw reports cursor positions and window sizes in window coordinates (origin top-left,
y down); GL draws into the framebuffer, which on Retina or scaled Wayland displays has
two (or 1.25, ...) pixels per window unit. glViewport, glScissor and glReadPixels take
framebuffer pixels with the origin at the bottom-left. The imgui renderer, picking,
markers and screenshots convert with these functions. Pure Python: no GL, glfw or imgui.
"""

from __future__ import annotations

import math

Scale = tuple[float, float]


def _size(value: tuple[float, float], name: str) -> tuple[float, float]:
    try:
        width, height = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected (width, height), got {value!r}") from None
    if not (math.isfinite(width) and math.isfinite(height)) or width < 0 or height < 0:
        raise ValueError(f"{name}: expected two finite sizes >= 0, got {value!r}")
    return width, height


def framebuffer_scale(window_size: tuple[float, float], framebuffer_size: tuple[float, float]) -> Scale:
    """Framebuffer pixels per window unit along x and y, e.g. (2.0, 2.0) on a Retina display.

    (1.0, 1.0) for a minimised window (either size zero in some direction), where no
    ratio exists and nothing is drawn anyway. Raises ValueError on a negative or
    non-finite size.
    """
    window_w, window_h = _size(window_size, "window_size")
    frame_w, frame_h = _size(framebuffer_size, "framebuffer_size")
    if min(window_w, window_h, frame_w, frame_h) == 0:
        return 1.0, 1.0
    return frame_w / window_w, frame_h / window_h


def window_to_framebuffer(x: float, y: float, scale: Scale) -> tuple[float, float]:
    """A point in window coordinates as framebuffer pixel coordinates (still origin top-left, y down)."""
    return x * scale[0], y * scale[1]


def scissor_box(
    clip_rect: tuple[float, float, float, float], origin: tuple[float, float], scale: Scale, framebuffer_height: int
) -> tuple[int, int, int, int] | None:
    """glScissor's (x, y, width, height) for a rectangle (x0, y0, x1, y1) in window coordinates.

    `origin` is the window coordinate of the framebuffer's top-left corner (imgui's
    DisplayPos, (0, 0) for one window). The rectangle is scaled into framebuffer pixels
    and flipped to GL's bottom-left origin, each value truncated like imgui's own
    OpenGL backends do; None for an empty rectangle (nothing inside it is drawn).
    """
    x0, y0 = window_to_framebuffer(clip_rect[0] - origin[0], clip_rect[1] - origin[1], scale)
    x1, y1 = window_to_framebuffer(clip_rect[2] - origin[0], clip_rect[3] - origin[1], scale)
    if x1 <= x0 or y1 <= y0:
        return None
    return int(x0), int(framebuffer_height - y1), int(x1 - x0), int(y1 - y0)
