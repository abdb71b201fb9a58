"""Light markers: a disc in each light's color where it projects, and the selected light's radius.

Markers are round GL points centred where the camera projects each light, the
centres `app.model.picking.pick_marker` tests, so what is drawn is what can be
clicked; they stay on top of the geometry so a light inside or behind a wall
can still be grabbed. The radius is a wire circle of that radius around the
light, facing the camera: the outline of the sphere it reaches. A drop line
runs from each light straight down to the surface below it, ending in a foot
point: how high the light stands and over which spot (`app.model.picking.FootPoints`).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from OpenGL import GL

from app.model.picking import project_points
from app.model.scene import Scene
from lighting.light import COLOR, ENABLED, POSITION, light_numbers, other_lights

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


#: Foot point of a drop line, window pixels across.
FOOT_PIXELS = 6.0
#: Up to this many lights each has its drop line; beyond, only the selected light: thousands of
#: lines hide the floor they stand on, and four layers of wide lines and round points per light
#: cost llvmpipe more than the scene (4,096 lights: ~35 ms a frame, `bench/bench_many_lights.py`).
DROP_LINE_LIGHTS = 64


class LightArrays:
    """The lights as arrays for the marker and drop-line draws: world positions (N, 3) float64,
    display colors (N, 3) float32, enabled (N,) bool; only the rows of lights replaced since the
    last call are made again (lights are immutable: an edit is a new object), so 4,096 resting
    lights cost a comparison of references a frame, not 4,096 conversions."""

    def __init__(self) -> None:
        self._lights: list = []
        self.positions = np.zeros((0, 3))
        self.colors = np.zeros((0, 3), dtype=np.float32)
        self.enabled = np.zeros(0, dtype=bool)

    def update(self, lights: list) -> LightArrays:
        """Bring the arrays up to `lights` (a scene's list of PointLight); returns self."""
        if len(lights) != len(self._lights):
            self._lights = list(lights)
            numbers = light_numbers(lights)
            self.positions = numbers[:, POSITION].copy()
            self.colors = display_colors(numbers[:, COLOR])
            self.enabled = numbers[:, ENABLED] != 0
            return self
        changed = other_lights(self._lights, lights)  # in C, a slice at a time
        if changed:
            numbers = light_numbers([lights[k] for k in changed])
            self.positions[changed] = numbers[:, POSITION]
            self.colors[changed] = display_colors(numbers[:, COLOR])
            self.enabled[changed] = numbers[:, ENABLED] != 0
            self._lights = list(lights)
        return self


def display_colors(colors: np.ndarray) -> np.ndarray:
    """`display_color` of every row of (N, 3) `colors`, as float32."""
    peak = colors.max(axis=1, keepdims=True) if len(colors) else np.ones((0, 1))
    return np.where(peak > 1, colors / np.where(peak > 1, peak, 1.0), colors).astype(np.float32)


#: The arrays of the lights last drawn: kept across frames (see LightArrays).
_ARRAYS = LightArrays()


def drop_line_lights(scene: Scene) -> list[int]:
    """The lights that get a drop line: all of them up to DROP_LINE_LIGHTS, else the selected one."""
    if len(scene.lights) <= DROP_LINE_LIGHTS:
        return list(range(len(scene.lights)))
    return [] if scene.selected is None else [scene.selected]


def draw_drop_lines(
    scene: Scene,
    indices: list[int],
    feet: list[np.ndarray | None],
    pixel_scale: float = 1.0,
    depth_clamp: bool = True,
) -> None:
    """A line from each light of `indices` (`drop_line_lights`) down to its foot on the surface
    (`feet`, world points or None, one per index), in the light's display color over a dark
    outline, and a dot at the foot; over the geometry, like the markers, in one draw call per
    layer (`depth_clamp` as there)."""
    pairs = [(k, foot) for k, foot in zip(indices, feet, strict=True) if foot is not None]
    if not pairs:
        return
    arrays = _ARRAYS.update(scene.lights)
    rows = [k for k, _ in pairs]
    frame = scene.mesh.frame
    world = np.empty((len(pairs), 2, 3))
    world[:, 0] = arrays.positions[rows]
    world[:, 1] = [foot for _, foot in pairs]
    ends = frame.to_local(world.reshape(-1, 3))
    if not (np.abs(ends) < 1e30).all():
        return
    ends = np.ascontiguousarray(ends, dtype=np.float32)
    colors = np.repeat(arrays.colors[rows], 2, axis=0)
    outline = np.tile(np.float32(_OUTLINE), (len(ends), 1))
    GL.glDisable(GL.GL_DEPTH_TEST)
    if depth_clamp:
        GL.glEnable(GL.GL_DEPTH_CLAMP)
    GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
    GL.glEnableClientState(GL.GL_COLOR_ARRAY)
    GL.glVertexPointer(3, GL.GL_FLOAT, 0, ends)
    for width, fill in ((3.0, outline), (1.0, colors)):
        GL.glLineWidth(width * pixel_scale)
        GL.glColorPointer(3, GL.GL_FLOAT, 0, fill)
        GL.glDrawArrays(GL.GL_LINES, 0, len(ends))
    GL.glDisableClientState(GL.GL_COLOR_ARRAY)
    GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
    GL.glLineWidth(1.0)
    feet_local = np.ascontiguousarray(ends[1::2])
    GL.glEnable(GL.GL_POINT_SMOOTH)
    GL.glEnable(GL.GL_BLEND)
    GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
    _points(feet_local, np.ascontiguousarray(outline[1::2]), (FOOT_PIXELS + 2.0) * pixel_scale)
    _points(feet_local, np.ascontiguousarray(colors[1::2]), FOOT_PIXELS * pixel_scale)
    GL.glDisable(GL.GL_BLEND)
    GL.glDisable(GL.GL_POINT_SMOOTH)
    if depth_clamp:
        GL.glDisable(GL.GL_DEPTH_CLAMP)
    GL.glPointSize(1.0)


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


#: Side of each of the two sprites of the marker atlas (texels, a power of two for OpenGL 1.x):
#: markers are 17-34 framebuffer pixels across, drawn from it with linear filtering.
SPRITE_TEXELS = 64


@functools.lru_cache(maxsize=4)
def _sprite_atlas(rim: float) -> np.ndarray:
    """Two discs side by side, RGBA (SPRITE_TEXELS, 2 * SPRITE_TEXELS, 4) uint8, edges
    antialiased: left a plain white disc (tinted by the vertex color: the selected ring, the
    disabled light's grey centre), right a white disc in a black rim `rim` of its radius thick (the
    marker: its fill tinted by the light's color, the rim staying black). Kept per `rim` (it only
    changes with the pixel scale), not made again each frame; read only."""
    n = SPRITE_TEXELS
    centre = (np.arange(n) + 0.5 - n / 2) / (n / 2)  # texel centres, -1..1 across
    distance = np.hypot(centre[None, :], centre[:, None])
    texel = 2.0 / n
    alpha = np.clip((1.0 - distance) / texel + 0.5, 0.0, 1.0)
    white = np.clip((1.0 - rim - distance) / texel + 0.5, 0.0, 1.0)
    atlas = np.empty((n, 2 * n, 4), dtype=np.uint8)
    atlas[:, :n, :3] = 255
    atlas[:, n:, :3] = np.round(255 * white)[..., None]
    atlas[..., 3] = np.round(255 * np.concatenate([alpha, alpha], axis=1))
    return atlas


def _quads(centres: np.ndarray, size: float, left: bool) -> tuple[np.ndarray, np.ndarray]:
    """Corners (4N, 2) and texture coordinates (4N, 2) of squares `size` pixels across at
    `centres` (N, 2), textured with the atlas's left or right sprite."""
    corners = np.array([(-1, -1), (1, -1), (1, 1), (-1, 1)], dtype=np.float64) * (size / 2)
    where = (centres[:, None, :] + corners[None]).reshape(-1, 2)
    u0 = 0.0 if left else 0.5
    uv = np.array([(u0, 0.0), (u0 + 0.5, 0.0), (u0 + 0.5, 1.0), (u0, 1.0)])
    return where, np.tile(uv, (len(centres), 1))


def on_top(xy: np.ndarray, shown: np.ndarray, cell: float) -> np.ndarray:
    """Of the `shown` markers at `xy` (N, 2 pixels), the ones left to draw where they pile up: in
    each square of the screen `cell` pixels across (a marker's size), only the last drawn, the
    one on top of the others there. A thousand markers a frame cost llvmpipe ~7 us each whatever
    their size; a marker-sized square shows at most one of them whole anyway."""
    index = np.flatnonzero(shown)
    if len(index) < 2:
        return shown
    cells = np.floor(xy[index] / cell).astype(np.int64)
    keys = cells[:, 0] * (1 << 32) + cells[:, 1]
    _, last = np.unique(keys[::-1], return_index=True)  # first of the reversed: the last drawn
    kept = np.zeros_like(shown)
    kept[index[len(index) - 1 - last]] = True
    return kept


def draw_markers(scene: Scene, pixel_scale: float = 1.0) -> None:
    """A disc per light where it projects, all in one draw call (textured squares over the
    scene: thousands of lights stay cheap; where they pile up on the screen, those on top, see
    `on_top`): filled with its color in a dark rim, grey inside when disabled, ringed when
    selected. `pixel_scale` is framebuffer pixels per window pixel (HiDPI). Placed by the
    projection picking uses (`app.model.picking.project_points`), so a marker is drawn for every
    light that can be clicked (beyond the near plane: also beyond the far plane, whatever the
    context: no depth clamp is needed)."""
    if not scene.lights:
        return
    arrays = _ARRAYS.update(scene.lights)
    _, _, width, height = (int(v) for v in GL.glGetIntegerv(GL.GL_VIEWPORT))
    if width <= 0 or height <= 0:
        return
    camera = scene.camera
    xy, depth, ok = project_points(camera, arrays.positions, width, height)
    d = 2.0 * MARKER_PIXELS * pixel_scale
    outer = d + 3.0 * pixel_scale
    on_screen = (xy > -outer).all(axis=1) & (xy[:, 0] < width + outer) & (xy[:, 1] < height + outer)
    shown = ok & (depth >= camera.near_far()[0]) & on_screen
    selected = np.zeros(len(scene.lights), dtype=bool)
    if scene.selected is not None:
        selected[scene.selected] = True
    shown = on_top(xy, shown, d) | (shown & selected)
    layers = (  # (lights, size, atlas side, colors): drawn in this order, each over the last
        (shown & selected, d + 8.0 * pixel_scale, True, np.float32(_SELECTED)),
        (shown, outer, False, arrays.colors),
        (shown & ~arrays.enabled, 0.55 * d, True, np.float32(_DISABLED_FILL)),
    )
    corners, uvs, colors = [], [], []
    for mask, size, left, color in layers:
        where, uv = _quads(xy[mask], size, left)
        corners.append(where)
        uvs.append(uv)
        fill = color[mask] if color.ndim == 2 else np.broadcast_to(color, (int(mask.sum()), 3))
        colors.append(np.repeat(fill, 4, axis=0))
    corners = np.ascontiguousarray(np.concatenate(corners), dtype=np.float32)
    if not len(corners):
        return
    uvs = np.ascontiguousarray(np.concatenate(uvs), dtype=np.float32)
    colors = np.ascontiguousarray(np.concatenate(colors), dtype=np.float32)
    _draw_sprites(corners, uvs, colors, _sprite_atlas(1.5 / (outer / 2)), width, height)


def _draw_sprites(
    corners: np.ndarray, uvs: np.ndarray, colors: np.ndarray, atlas: np.ndarray, width: int, height: int
) -> None:
    """Textured squares (`corners` in framebuffer pixels from the top left, `uvs` into `atlas`,
    modulated by `colors`) over the scene in one draw call. The atlas is a texture for this draw
    only (made and deleted here, a few microseconds: no texture outlives the frame's context)."""
    texture = GL.glGenTextures(1)
    GL.glBindTexture(GL.GL_TEXTURE_2D, texture)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MIN_FILTER, GL.GL_LINEAR)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_MAG_FILTER, GL.GL_LINEAR)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_S, GL.GL_CLAMP_TO_EDGE)
    GL.glTexParameteri(GL.GL_TEXTURE_2D, GL.GL_TEXTURE_WRAP_T, GL.GL_CLAMP_TO_EDGE)
    GL.glPixelStorei(GL.GL_UNPACK_ALIGNMENT, 4)
    rows, columns = atlas.shape[:2]
    GL.glTexImage2D(GL.GL_TEXTURE_2D, 0, GL.GL_RGBA, columns, rows, 0, GL.GL_RGBA, GL.GL_UNSIGNED_BYTE, atlas)
    GL.glTexEnvi(GL.GL_TEXTURE_ENV, GL.GL_TEXTURE_ENV_MODE, GL.GL_MODULATE)
    GL.glEnable(GL.GL_TEXTURE_2D)
    GL.glDisable(GL.GL_DEPTH_TEST)
    GL.glEnable(GL.GL_BLEND)
    GL.glBlendFunc(GL.GL_SRC_ALPHA, GL.GL_ONE_MINUS_SRC_ALPHA)
    GL.glMatrixMode(GL.GL_PROJECTION)
    GL.glPushMatrix()
    GL.glLoadIdentity()
    GL.glOrtho(0.0, width, height, 0.0, -1.0, 1.0)
    GL.glMatrixMode(GL.GL_MODELVIEW)
    GL.glPushMatrix()
    GL.glLoadIdentity()
    GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
    GL.glEnableClientState(GL.GL_TEXTURE_COORD_ARRAY)
    GL.glEnableClientState(GL.GL_COLOR_ARRAY)
    GL.glVertexPointer(2, GL.GL_FLOAT, 0, corners)
    GL.glTexCoordPointer(2, GL.GL_FLOAT, 0, uvs)
    GL.glColorPointer(3, GL.GL_FLOAT, 0, colors)
    GL.glDrawArrays(GL.GL_QUADS, 0, len(corners))
    GL.glDisableClientState(GL.GL_COLOR_ARRAY)
    GL.glDisableClientState(GL.GL_TEXTURE_COORD_ARRAY)
    GL.glDisableClientState(GL.GL_VERTEX_ARRAY)
    GL.glPopMatrix()
    GL.glMatrixMode(GL.GL_PROJECTION)
    GL.glPopMatrix()
    GL.glMatrixMode(GL.GL_MODELVIEW)
    GL.glDisable(GL.GL_BLEND)
    GL.glDisable(GL.GL_TEXTURE_2D)
    GL.glBindTexture(GL.GL_TEXTURE_2D, 0)
    GL.glDeleteTextures([texture])
