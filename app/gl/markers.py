"""Light markers: a disc in each light's color where it projects, and the selected light's radius.

Markers are round GL points centred where the camera projects each light, the
centres `app.model.picking.pick_marker` tests, so what is drawn is what can be
clicked; they stay on top of the geometry so a light inside or behind a wall
can still be grabbed. The radius is a wire circle of that radius around the
light, facing the camera: the outline of the sphere it reaches.
"""

from __future__ import annotations

import math

import numpy as np
from OpenGL import GL

from app.model.scene import Scene

#: Drawn disc radius (window pixels); `app.ui.controls.PICK_PIXELS` is the click tolerance.
MARKER_PIXELS = 7.0
_ANGLES = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False)
_UNIT_CIRCLE = np.stack([np.cos(_ANGLES), np.sin(_ANGLES)], axis=1)
_OUTLINE = (0.0, 0.0, 0.0)
_SELECTED = (1.0, 0.85, 0.2)
_DISABLED_FILL = (0.25, 0.25, 0.25)


def display_color(color: tuple[float, float, float]) -> tuple[float, float, float]:
    """A light's color shown on screen: its hue, scaled into [0, 1] when brighter than 1."""
    peak = max(color)
    return tuple(c / peak for c in color) if peak > 1 else tuple(color)  # type: ignore[return-value]


def draw_radius(scene: Scene, pixel_scale: float = 1.0) -> None:
    """The selected light's radius: a circle through the light, facing the camera, in the
    mesh's local frame (the modelview that `begin_scene` loaded); its lines `pixel_scale`
    framebuffer pixels per window pixel wide (HiDPI)."""
    light = scene.selected_light
    if light is None:
        return
    frame = scene.mesh.frame
    center = frame.to_local(light.position)
    r = light.radius / frame.scale
    if not (np.isfinite(center).all() and math.isfinite(r)):
        return
    camera = scene.camera
    ring = center + r * (_UNIT_CIRCLE[:, :1] * camera.right() + _UNIT_CIRCLE[:, 1:] * camera.up())
    if not np.isfinite(ring).all():
        return
    GL.glDisable(GL.GL_DEPTH_TEST)
    for width, color in ((3.0, _OUTLINE), (1.0, display_color(light.color))):
        GL.glLineWidth(width * pixel_scale)
        GL.glColor3f(*color)
        GL.glBegin(GL.GL_LINE_LOOP)
        for x, y, z in ring.astype(np.float32).tolist():
            GL.glVertex3f(x, y, z)
        GL.glEnd()
    GL.glLineWidth(1.0)


def _points(local: np.ndarray, colors: np.ndarray, size: float) -> None:
    """Round points of `size` pixels at `local` (N, 3) float32, colored (N, 3) float32."""
    if not len(local):
        return
    GL.glPointSize(size)
    GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
    GL.glEnableClientState(GL.GL_COLOR_ARRAY)
    GL.glVertexPointer(3, GL.GL_FLOAT, 0, local)
    GL.glColorPointer(3, GL.GL_FLOAT, 0, colors)
    GL.glDrawArrays(GL.GL_POINTS, 0, len(local))
    GL.glDisableClientState(GL.GL_COLOR_ARRAY)
    GL.glDisableClientState(GL.GL_VERTEX_ARRAY)


def draw_markers(scene: Scene, pixel_scale: float = 1.0, depth_clamp: bool = True) -> None:
    """A disc per light where it projects, in one draw call per layer (thousands of lights
    stay cheap): filled with its color, grey inside when disabled, ringed when selected.
    `pixel_scale` is framebuffer pixels per window pixel (HiDPI). Drawn in the mesh's
    local frame, over the geometry; with `depth_clamp` (OpenGL 3.2 or ARB_depth_clamp, see
    `app.gl.capabilities`) not clipped by the near and far planes, without it a light
    outside them has no marker."""
    if not scene.lights:
        return
    frame = scene.mesh.frame
    world = np.array([light.position for light in scene.lights])
    local = frame.to_local(world)
    shown = (np.abs(local) < 1e30).all(axis=1)  # float32 can hold them (never NaN or inf)
    local = np.ascontiguousarray(local, dtype=np.float32)
    colors = np.array([display_color(light.color) for light in scene.lights], dtype=np.float32)
    enabled = np.array([light.enabled for light in scene.lights])
    selected = np.zeros(len(scene.lights), dtype=bool)
    if scene.selected is not None:
        selected[scene.selected] = True
    GL.glDisable(GL.GL_DEPTH_TEST)
    if depth_clamp:
        GL.glEnable(GL.GL_DEPTH_CLAMP)
    GL.glEnable(GL.GL_POINT_SMOOTH)
    GL.glEnable(GL.GL_BLEND)
    GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
    d = 2.0 * MARKER_PIXELS * pixel_scale
    layers = (
        (shown & selected, _SELECTED, d + 8.0 * pixel_scale),
        (shown, _OUTLINE, d + 3.0 * pixel_scale),
        (shown, None, d),
        (shown & ~enabled, _DISABLED_FILL, 0.55 * d),
    )
    for mask, color, size in layers:
        fill = colors[mask] if color is None else np.tile(np.float32(color), (int(mask.sum()), 1))
        _points(local[mask], np.ascontiguousarray(fill), size)
    GL.glDisable(GL.GL_BLEND)
    GL.glDisable(GL.GL_POINT_SMOOTH)
    if depth_clamp:
        GL.glDisable(GL.GL_DEPTH_CLAMP)
    GL.glPointSize(1.0)
