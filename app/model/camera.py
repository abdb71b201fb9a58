"""The orbit camera: a target, a distance and two angles, plus the matrices legacy GL needs.

Conventions (used by `app.model.picking` too):
- world y is up; the eye sits at `target + distance * (cos p sin y, sin p, cos p cos y)`
  for yaw y and pitch p, so yaw 0, pitch 0 looks down -z and pitch > 0 looks down
  onto the target;
- matrices are float64, row-major, acting on column vectors (`m @ [x, y, z, 1]`);
  `gl_matrix` turns one into what `glLoadMatrixf` wants;
- pixel coordinates are glfw's: origin top-left, y down, in the units of the size
  passed along (window size for cursor positions, framebuffer size for glViewport).

Pure numpy: no GL, glfw or imgui here, so every formula is tested headless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from lighting.light import finite_vector, positive_finite

DEFAULT_YAW = math.radians(30.0)
DEFAULT_PITCH = math.radians(25.0)
DEFAULT_FOV_Y = 45.0
#: Pitch stays inside +-89 degrees: at the pole the view's up vector would flip.
MAX_PITCH = math.radians(89.0)
#: Left drag: radians of yaw/pitch per pixel (about 630 pixels per turn).
ORBIT_RADIANS_PER_PIXEL = 0.01
#: One wheel step scales the distance by this factor.
ZOOM_FACTOR_PER_STEP = 1.15
#: Zoom range in multiples of the scene radius.
MIN_DISTANCE_FACTOR = 1e-3
MAX_DISTANCE_FACTOR = 1e4
#: The closest the eye comes to the target, relative to the scene's largest coordinate: float64 still
#: tells the eye from the target there by 4,096 of its steps (2**-52 of a coordinate), so a small model
#: far from the origin (a 2-unit part at 1e9) is framed and zoomed as one at the origin.
FAR_FLOOR = 2.0**-40
#: far / near never exceeds this, so a 24-bit depth buffer keeps its precision.
MAX_DEPTH_RATIO = 1e4
#: near/far also cover this many scene radii around the scene centre (lights dragged out).
DEPTH_MARGIN_RADII = 2.0


def _angle(value: float, name: str) -> float:
    (v,) = finite_vector([value], name, size=1)
    return v


def _check_reach(center: np.ndarray, radius: float, distance: float, name: str) -> None:
    """ValueError unless every eye position, clip distance and pixel size the camera can
    reach (out to its widest zoom, with margins) stays a finite float64."""
    reach = float(np.max(np.abs(center))) + 4.0 * max(distance, MAX_DISTANCE_FACTOR * radius)
    if not math.isfinite(reach):
        raise ValueError(f"{name}: too large to view in float64 (scene radius {radius:g}, distance {distance:g})")


@dataclass(eq=False)
class OrbitCamera:
    """A camera orbiting `target` at `distance`, turned by `yaw` and `pitch` (radians).

    Plain data the GUI edits through `orbit`, `pan` and `zoom`; `shift` moves the picture
    sideways (a lens shift: the target drawn at NDC x = shift, e.g. in the middle of the part of
    the window a panel leaves free) without moving the eye, so orbiting still turns about the target; `scene_center` and
    `scene_radius` describe the scene so near/far planes and the zoom range fit it.
    `reset()` returns to the home state: the state at construction (`framing` included),
    or the last `set_home`; `frame` alone moves the view, not home (R after F returns to
    the startup view). Invalid numbers raise ValueError naming the field.
    """

    target: np.ndarray
    distance: float
    yaw: float = DEFAULT_YAW
    pitch: float = DEFAULT_PITCH
    fov_y: float = DEFAULT_FOV_Y
    scene_center: np.ndarray | None = None
    scene_radius: float = 1.0
    shift: float = 0.0  # where the target is drawn: NDC x (0: the viewport's middle; see `projection_matrix`)
    _home: tuple = field(init=False, repr=False, default=())

    def __post_init__(self) -> None:
        self.target = np.array(finite_vector(self.target, "target"))
        self.distance = positive_finite(self.distance, "distance")
        self.yaw = _angle(self.yaw, "yaw")
        self.pitch = min(MAX_PITCH, max(-MAX_PITCH, _angle(self.pitch, "pitch")))
        self.fov_y = _angle(self.fov_y, "fov_y")
        self.shift = _angle(self.shift, "shift")
        if not 1.0 <= self.fov_y <= 179.0:
            raise ValueError(f"fov_y: must lie in [1, 179] degrees, got {self.fov_y}")
        center = self.target if self.scene_center is None else self.scene_center
        self.scene_center = np.array(finite_vector(center, "scene_center"))
        self.scene_radius = positive_finite(self.scene_radius, "scene_radius")
        _check_reach(self.target, self.scene_radius, self.distance, "distance/scene_radius")
        self.set_home()

    # ----- framing and home -------------------------------------------------------------

    @classmethod
    def framing(
        cls,
        lo: np.ndarray,
        hi: np.ndarray,
        aspect: float = 1.0,
        yaw: float = DEFAULT_YAW,
        pitch: float = DEFAULT_PITCH,
        fov_y: float = DEFAULT_FOV_Y,
    ) -> OrbitCamera:
        """A camera looking at the box [lo, hi] from (yaw, pitch), the whole box in view
        for a viewport of width/height `aspect`; that view is its home."""
        camera = cls(target=np.zeros(3), distance=1.0, yaw=yaw, pitch=pitch, fov_y=fov_y)
        camera.frame(lo, hi, aspect)
        camera.set_home()
        return camera

    def frame(self, lo: np.ndarray, hi: np.ndarray, aspect: float = 1.0) -> None:
        """Aim at the box [lo, hi] keeping the view direction, at the distance where the
        box's bounding sphere fits both the vertical and horizontal field of view (home
        stays where it was). A flat or point box gets a small positive radius."""
        lo = np.array(finite_vector(lo, "lo"))
        hi = np.array(finite_vector(hi, "hi"))
        if not (lo <= hi).all():
            raise ValueError(f"lo/hi: expected lo <= hi on every axis, got {lo} and {hi}")
        aspect = positive_finite(aspect, "aspect")
        center = lo / 2 + hi / 2
        radius = math.hypot(*(hi / 2 - lo / 2))  # halves and hypot: no overflow near 1e308
        if radius == 0.0:  # a point: sized as `scene.scene_size` sizes its lights and steps
            radius = 1.0
        radius = max(radius, FAR_FLOOR * float(np.max(np.abs(center))))  # the eye told from the target
        half_v = math.radians(self.fov_y) / 2
        half_h = math.atan(math.tan(half_v) * aspect)
        distance = min(MAX_DISTANCE_FACTOR * radius, radius / math.sin(min(half_v, half_h)))
        _check_reach(center, radius, distance, "lo/hi")
        self.target = center
        self.scene_center = center.copy()
        self.scene_radius = radius
        self.distance = distance

    def set_home(self) -> None:
        """Remember the current view as the one `reset` returns to."""
        self._home = (self.target.copy(), self.distance, self.yaw, self.pitch, self.fov_y)

    def reset(self) -> None:
        """Return to the home view."""
        target, self.distance, self.yaw, self.pitch, self.fov_y = self._home
        self.target = target.copy()

    # ----- mouse controls ---------------------------------------------------------------

    @property
    def min_distance(self) -> float:
        far = max(float(np.max(np.abs(self.scene_center))), float(np.max(np.abs(self.target))))
        return max(MIN_DISTANCE_FACTOR * self.scene_radius, FAR_FLOOR * far)

    @property
    def max_distance(self) -> float:
        return MAX_DISTANCE_FACTOR * self.scene_radius

    def orbit(self, dx_pixels: float, dy_pixels: float, pivot: np.ndarray | None = None) -> None:
        """Left drag: dragging right turns the scene right, dragging down shows more of
        its top, about the target, or about `pivot` (a world point, which then keeps its place
        on screen: the target turns round it). Pitch is clamped to +-89 degrees; yaw wraps to [-pi, pi]."""
        if not (math.isfinite(dx_pixels) and math.isfinite(dy_pixels)):
            return
        before = self._basis()
        self.yaw = math.remainder(self.yaw - dx_pixels * ORBIT_RADIANS_PER_PIXEL, math.tau)
        self.pitch = min(MAX_PITCH, max(-MAX_PITCH, self.pitch + dy_pixels * ORBIT_RADIANS_PER_PIXEL))
        if pivot is not None:
            pivot = np.asarray(pivot, dtype=np.float64)
            target = pivot + self._basis().T @ (before @ (self.target - pivot))
            if np.isfinite(target).all():
                self.target = target

    def _basis(self) -> np.ndarray:
        """Rows: screen right, screen up, towards the eye (the view's rotation)."""
        return np.stack([self.right(), self.up(), -self.forward()])

    def pan(self, dx_pixels: float, dy_pixels: float, viewport_height: float) -> None:
        """Right/middle drag: slide the target in the view plane so that what lies under
        the cursor at the target's depth follows the cursor. `viewport_height` is in the
        units of the deltas (window pixels for glfw cursor motion); 0 does nothing."""
        scale = self.pixel_size(self.distance, viewport_height)
        if scale is None or not (math.isfinite(dx_pixels) and math.isfinite(dy_pixels)):
            return
        with np.errstate(over="ignore", invalid="ignore"):
            target = self.target + scale * (dy_pixels * self.up() - dx_pixels * self.right())
        if np.isfinite(target).all():
            self.target = target

    def zoom(self, wheel_steps: float, toward: np.ndarray | None = None) -> None:
        """Wheel: each step up (positive, as glfw reports it) brings the eye 1.15x closer;
        the distance stays within [min_distance, max_distance], always > 0. With `toward` (a
        point at the target's depth, the one under the cursor), that point keeps its place on
        screen: the view closes in on it (as MeshLab and Blender zoom to the mouse)."""
        if not math.isfinite(wheel_steps):
            return
        steps = max(-1e3, min(1e3, wheel_steps))  # exp() of the log stays in range
        distance = self.distance * math.exp(-steps * math.log(ZOOM_FACTOR_PER_STEP))
        distance = min(self.max_distance, max(self.min_distance, distance))
        if toward is not None:
            toward = np.asarray(toward, dtype=np.float64)
            target = toward + (distance / self.distance) * (self.target - toward)
            if np.isfinite(target).all():
                self.target = target
        self.distance = distance

    # ----- geometry ---------------------------------------------------------------------

    def forward(self) -> np.ndarray:
        """Unit view direction, from the eye towards the target."""
        cp = math.cos(self.pitch)
        return -np.array([cp * math.sin(self.yaw), math.sin(self.pitch), cp * math.cos(self.yaw)])

    def right(self) -> np.ndarray:
        """Unit screen-right direction; always horizontal."""
        return np.array([math.cos(self.yaw), 0.0, -math.sin(self.yaw)])

    def up(self) -> np.ndarray:
        """Unit screen-up direction, orthogonal to right and forward."""
        return np.cross(self.right(), self.forward())

    def eye(self) -> np.ndarray:
        """The eye position in world coordinates (float64)."""
        return self.target - self.distance * self.forward()

    def pixel_size(self, depth: float, viewport_height: float) -> float | None:
        """World size of one pixel at `depth` in front of the eye, for a viewport
        `viewport_height` pixels tall; None for a zero-height viewport."""
        if not (viewport_height > 0 and math.isfinite(viewport_height)):
            return None
        return 2.0 * depth * math.tan(math.radians(self.fov_y) / 2) / viewport_height

    def near_far(self) -> tuple[float, float]:
        """Clip distances covering the scene sphere (with a margin for dragged lights)
        and the target, with far / near <= 1e4 so depth precision stays sane."""
        reach = DEPTH_MARGIN_RADII * self.scene_radius
        to_center = float(np.dot(self.scene_center - self.eye(), self.forward()))
        far = max(to_center + reach, 2.0 * self.distance)
        near = max(min(to_center - reach, 0.5 * self.distance), far / MAX_DEPTH_RATIO)
        return near, far

    def view_matrix(self, origin: np.ndarray | None = None, scale: float = 1.0) -> np.ndarray:
        """4x4 float64 right-handed look-at (eye to 0, target onto -z, y up).

        With `origin` and `scale`, the matrix takes local points `(p - origin) / scale`
        (e.g. a mesh's float32 `ShadingFrame` offsets) instead of world points; it is
        formed in float64 so geometry at 1e6 keeps its small features."""
        rotation = np.stack([self.right(), self.up(), -self.forward()])
        offset = (np.zeros(3) if origin is None else np.asarray(origin, dtype=np.float64)) - self.eye()
        m = np.eye(4)
        m[:3, :3] = rotation * scale
        m[:3, 3] = rotation @ offset
        return m

    def projection_matrix(self, width: float, height: float, unit: float = 1.0) -> np.ndarray | None:
        """4x4 float64 perspective (gluPerspective) for a viewport of width x height, with
        `near_far()` clip planes (in multiples of `unit`: eye space in those units), shifted by
        `shift` in NDC x; None for a zero-size (minimised) viewport: draw nothing."""
        if not (width > 0 and height > 0 and math.isfinite(width) and math.isfinite(height)):
            return None
        near, far = (distance / unit for distance in self.near_far())
        f = 1.0 / math.tan(math.radians(self.fov_y) / 2)
        m = np.zeros((4, 4))
        m[0, 0] = f * height / width
        m[0, 2] = -self.shift  # after the divide by w = -z: x_ndc + shift
        m[1, 1] = f
        m[2, 2] = (far + near) / (near - far)
        m[2, 3] = 2.0 * far * near / (near - far)
        m[3, 2] = -1.0
        return m

    def local_matrices(
        self, width: float, height: float, origin: np.ndarray, scale: float
    ) -> tuple[np.ndarray, np.ndarray] | None:
        """(projection, view) for local points `(p - origin) / scale` (a mesh's `ShadingFrame` offsets),
        with eye space in those units too: the picture `projection_matrix @ view_matrix(origin, scale)`
        draws, with every entry of the order of one whatever the scale, so float32 holds them for a
        mesh of size 1e-30 or 1e39; None for a zero-size viewport."""
        projection = self.projection_matrix(width, height, scale)
        if projection is None:
            return None
        view = self.view_matrix(origin, scale)
        view[:3] /= scale  # eye space in frame units: the rotation alone, and the eye's offset over the scale
        return projection, view


def gl_matrix(m: np.ndarray) -> np.ndarray:
    """The 16 float32 values of a 4x4 matrix in column-major order, for glLoadMatrixf."""
    return np.asarray(m, dtype=np.float32).flatten(order="F")
