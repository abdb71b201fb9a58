"""From the cursor to the scene and back: rays, projection, marker picking and light dragging.

Pixel coordinates are glfw's cursor coordinates: origin at the top-left corner, y
down, continuous (the viewport centre is (width/2, height/2)). Pass the size in the
same units as the coordinates: the window size for cursor positions (on HiDPI
screens the framebuffer is larger; that size is for glViewport only).

Every function returns finite numbers or None / the unchanged start point: a
minimised (0x0) window, a ray parallel to a plane or a point behind the eye never
yields NaN. Pure numpy on top of `app.model.camera`.
"""

from __future__ import annotations

import math

import numpy as np

from app.model.camera import OrbitCamera
from lighting.mesh import Mesh

UP = np.array([0.0, 1.0, 0.0])
#: Below this sine between the cursor ray and a line or plane, they count as parallel.
PARALLEL_SINE = 1e-6
#: drag_vertical follows the cursor along the vertical line while that line is seen
#: at least this far (in radians) from end-on; closer to a top-down view the line
#: shrinks to a dot on screen, so the drag maps pixels of cursor height instead.
MIN_VERTICAL_VIEW_ANGLE = math.radians(10.0)
#: A plain drag moves a light in the horizontal plane through it while the line of sight to
#: it is at least this steep; flatter, that plane is seen edge-on (a pixel would move the light
#: by a large distance near the horizon) and the drag uses the plane facing the camera.
MIN_HORIZONTAL_VIEW_ANGLE = math.radians(10.0)
#: A dragged light stays within this many scene radii (half the box's diagonal) of the scene
#: centre: there its default radius (2 scene radii) still reaches the model, and a drag toward the
#: horizon, where a pixel spans a large distance, ends at that bound instead of throwing the light away.
DRAG_REACH_RADII = 3.0
#: A point counts as in front of the eye beyond this fraction of the camera distance
#: (closer, its projection is rounding noise).
IN_FRONT = 1e-9


def _viewport_ok(width: float, height: float) -> bool:
    return width > 0 and height > 0 and math.isfinite(width) and math.isfinite(height)


def _point(value: np.ndarray, name: str) -> np.ndarray:
    p = np.asarray(value, dtype=np.float64)
    if p.shape != (3,) or not np.isfinite(p).all():
        raise ValueError(f"{name}: expected 3 finite numbers, got {value!r}")
    return p


def ray_from_pixel(
    camera: OrbitCamera, x: float, y: float, width: float, height: float
) -> tuple[np.ndarray, np.ndarray] | None:
    """The ray (origin = eye, unit direction) through pixel (x, y) of a width x height
    viewport; None for a zero-size viewport or non-finite coordinates."""
    if not (_viewport_ok(width, height) and math.isfinite(x) and math.isfinite(y)):
        return None
    tan_half = math.tan(math.radians(camera.fov_y) / 2)
    sx = (2.0 * (x / width) - 1.0 - camera.shift) * tan_half * (width / height)
    sy = (1.0 - 2.0 * (y / height)) * tan_half
    m = max(1.0, abs(sx), abs(sy))  # a cursor far outside the window cannot overflow
    if not math.isfinite(m):
        return None
    direction = camera.forward() / m + (sx / m) * camera.right() + (sy / m) * camera.up()
    return camera.eye(), direction / np.linalg.norm(direction)


def project_points(
    camera: OrbitCamera, points: np.ndarray, width: float, height: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pixel positions (N, 2), eye depths (N,) and a mask of the points in front of the
    eye (see IN_FRONT) with a finite screen position; rows outside the mask hold zeros."""
    rel = np.asarray(points, dtype=np.float64).reshape(-1, 3) - camera.eye()
    depth = rel @ camera.forward()
    tan_half = math.tan(math.radians(camera.fov_y) / 2)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        ndc_x = (rel @ camera.right()) / (depth * tan_half * width / height) + camera.shift
        ndc_y = (rel @ camera.up()) / (depth * tan_half)
        xy = np.stack([(1.0 + ndc_x) * width / 2, (1.0 - ndc_y) * height / 2], axis=1)
    ok = (depth > IN_FRONT * camera.distance) & np.isfinite(xy).all(axis=1)
    xy[~ok] = 0.0
    return xy, depth, ok


def project(camera: OrbitCamera, point: np.ndarray, width: float, height: float) -> tuple[float, float, float] | None:
    """Pixel position (x, y) of a world point and its depth (distance in front of the
    eye along the view direction, world units); None if the point is not in front of
    the eye or the viewport has zero size. Points off screen still get coordinates."""
    if not _viewport_ok(width, height):
        return None
    xy, depth, ok = project_points(camera, _point(point, "point"), width, height)
    if not ok[0]:
        return None
    return float(xy[0, 0]), float(xy[0, 1]), float(depth[0])


def pick_sphere(
    origin: np.ndarray, direction: np.ndarray, centers: np.ndarray, radii: np.ndarray | float
) -> int | None:
    """Index of the sphere the ray meets first (nearest hit at t >= 0; a sphere holding
    the origin counts as hit), or None; None also for a zero direction or no spheres."""
    centers = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    radii = np.broadcast_to(np.asarray(radii, dtype=np.float64), (len(centers),))
    if not (np.isfinite(radii).all() and (radii >= 0).all()):
        raise ValueError("radii: every radius must be finite and >= 0")
    origin = _point(origin, "origin")
    direction = _point(direction, "direction")
    length = np.linalg.norm(direction)
    if len(centers) == 0 or not length > 0:
        return None
    direction = direction / length
    to_center = centers - origin
    along = to_center @ direction
    miss2 = np.sum((to_center - along[:, None] * direction) ** 2, axis=1)  # no cancellation
    half_chord = np.sqrt(np.maximum(radii**2 - miss2, 0.0))
    entry = along - half_chord
    t = np.where(entry >= 0, entry, along + half_chord)  # inside a sphere: its exit point
    hit = (miss2 <= radii**2) & (t >= 0)
    if not hit.any():
        return None
    return int(np.argmin(np.where(hit, t, np.inf)))


def pick_marker(
    camera: OrbitCamera,
    x: float,
    y: float,
    width: float,
    height: float,
    centers: np.ndarray,
    pixel_radius: float = 12.0,
) -> int | None:
    """Index of the light marker clicked at (x, y): among markers beyond the near plane
    whose projected centre lies within `pixel_radius` pixels of the cursor, the
    front-most (then the closest on screen); None if there is none."""
    if not (_viewport_ok(width, height) and math.isfinite(x) and math.isfinite(y)):
        return None
    centers = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    if len(centers) == 0:
        return None
    xy, depth, ok = project_points(camera, centers, width, height)
    off = np.hypot(xy[:, 0] - x, xy[:, 1] - y)
    candidate = ok & (depth >= camera.near_far()[0]) & (off <= pixel_radius)
    if not candidate.any():
        return None
    index = np.flatnonzero(candidate)
    return int(index[np.lexsort((off[index], depth[index]))[0]])


def drag_plane_normal(camera: OrbitCamera, point: np.ndarray) -> np.ndarray:
    """The normal of the plane a plain drag moves a light at `point` in: the vertical, so the
    light slides at its height (across a floor, as editor gizmos do), while the line of sight
    to it is at least 10 degrees from horizontal; in a flatter view that plane is seen edge-on
    and the camera-facing plane (normal: the view direction) is used instead."""
    sight = _point(point, "point") - camera.eye()
    length = np.linalg.norm(sight)
    if length > 0 and abs(sight @ UP) / length >= math.sin(MIN_HORIZONTAL_VIEW_ANGLE):
        return UP.copy()
    return camera.forward()


def drag_in_plane(
    camera: OrbitCamera, start_point: np.ndarray, normal: np.ndarray, x: float, y: float, width: float, height: float
) -> np.ndarray | None:
    """Where the cursor ray meets the plane through `start_point` with `normal` (see
    `drag_plane_normal`): the dragged light stays under the cursor in that plane, within
    `drag_reach` of the scene centre. Beyond it (near or above the horizon, where a pixel spans
    a large distance) the point is on the edge of that reach in the plane, in the direction of
    the cursor. None only when there is no direction: a zero viewport or a ray parallel to the plane."""
    start = _point(start_point, "start_point")
    normal = _point(normal, "normal")
    ray = ray_from_pixel(camera, x, y, width, height)
    length = float(np.linalg.norm(normal))
    if ray is None or not length > 0:
        return None
    normal = normal / length
    origin, direction = ray
    facing = float(direction @ normal)
    if abs(facing) <= PARALLEL_SINE:
        return None
    t = float((start - origin) @ normal) / facing
    point = origin + t * direction
    center = camera.scene_center
    reach = drag_reach(camera, start)
    foot = center - float((center - start) @ normal) * normal  # the reach sphere's centre in the plane
    circle = math.sqrt(max(reach**2 - float((center - foot) @ (center - foot)), 0.0))
    if t > 0 and np.isfinite(point).all() and np.linalg.norm(point - foot) <= circle:
        return point
    along = point - foot if t > 0 and np.isfinite(point).all() else direction - facing * normal
    size = float(np.linalg.norm(along))
    if not (size > 0 and math.isfinite(size)):
        return None
    return foot + circle * along / size


def drag_reach(camera: OrbitCamera, start_point: np.ndarray) -> float:
    """How far from the scene centre a drag may take a light that started at `start_point`:
    DRAG_REACH_RADII scene radii, or where it already was when further (a rig may put it there)."""
    return max(DRAG_REACH_RADII * camera.scene_radius, float(np.linalg.norm(start_point - camera.scene_center)))


def _clamp_lift(camera: OrbitCamera, start: np.ndarray, lift: float) -> float:
    """`lift` kept so that start + lift * UP stays within `drag_reach` of the scene centre."""
    offset = start - camera.scene_center
    up = float(offset @ UP)
    room = math.sqrt(max(up**2 - float(offset @ offset) + drag_reach(camera, start) ** 2, 0.0))
    return max(-up - room, min(-up + room, lift))


def drag_vertical(
    camera: OrbitCamera,
    start_point: np.ndarray,
    start_xy: tuple[float, float],
    x: float,
    y: float,
    width: float,
    height: float,
) -> np.ndarray:
    """Shift-drag: move `start_point` (where the drag began at pixel `start_xy`) along
    the world vertical only; x and z never change.

    Normally the result is the point of the vertical line closest to the cursor ray, so
    the light follows the cursor up and down its line. When the line is seen nearly
    end-on (within 10 degrees, a top-down view) it is a dot on screen: then each pixel
    the cursor moves up raises the light by one pixel's size at its depth. A ray
    parallel to the line, or one whose closest approach lies behind the eye, leaves
    the start point; the light never leaves `drag_reach` of the scene centre.
    """
    start = _point(start_point, "start_point")
    ray = ray_from_pixel(camera, x, y, width, height)
    if ray is None or not all(math.isfinite(v) for v in start_xy):
        return start.copy()
    origin, direction = ray
    to_start = start - origin
    depth = float(to_start @ camera.forward())
    sight = np.linalg.norm(to_start)
    seen_end_on = sight > 0 and abs(to_start @ UP) / sight > math.cos(MIN_VERTICAL_VIEW_ANGLE)
    if seen_end_on or depth <= 0:
        size = camera.pixel_size(depth if depth > 0 else camera.distance, height)
        lift = (start_xy[1] - y) * size
    else:
        cos_ray = float(direction @ UP)
        sin2 = 1.0 - cos_ray**2
        toward = float(direction @ to_start) - cos_ray * float(to_start @ UP)  # ray . horizontal gap
        if sin2 < PARALLEL_SINE**2 or toward <= 0:
            return start.copy()
        lift = (cos_ray * float(direction @ to_start) - float(to_start @ UP)) / sin2
    return start + _clamp_lift(camera, start, lift) * UP


def keyboard_move(camera: OrbitCamera, point: np.ndarray, dx: float, dz: float, step: float) -> np.ndarray:
    """Arrow keys: move `point` by `step` world units per unit of dx (right, +1 = Right
    arrow) and dz (away from the viewer, +1 = Up arrow), in the horizontal plane
    relative to the view, at any pitch. Height (PageUp/PageDown) is the caller's
    `point + step * dy * (0, 1, 0)`."""
    point = _point(point, "point")
    right = camera.right()
    ahead = np.cross(UP, right)  # the view direction projected on the ground, unit
    with np.errstate(over="ignore", invalid="ignore"):
        moved = point + step * (dx * right + dz * ahead)
    return moved if np.isfinite(moved).all() else point.copy()


def surface_below(mesh: Mesh, point: np.ndarray) -> np.ndarray | None:
    """The highest point of the mesh straight below `point` (same x and z): the foot of a
    light's drop line, showing where it stands above the surface. None when no triangle lies
    under it (off the mesh, or below all of it). Vectorised over the triangles whose x-z box
    holds the point; computed in the mesh's local frame (any scale)."""
    frame = mesh.frame
    p = frame.to_local(_point(point, "point"))
    if not np.isfinite(p).all() or mesh.triangle_count == 0:
        return None
    local, triangles = frame.local64, mesh.triangles
    xs, zs = local[:, 0][triangles], local[:, 2][triangles]
    under = (xs.min(1) <= p[0]) & (xs.max(1) >= p[0]) & (zs.min(1) <= p[2]) & (zs.max(1) >= p[2])
    a, b, c = (local[triangles[under, k]] for k in range(3))
    det = (b[:, 2] - c[:, 2]) * (a[:, 0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (a[:, 2] - c[:, 2])
    flat = np.abs(det) <= 1e-300  # a triangle seen edge-on from above covers no area below the point
    det = np.where(flat, 1.0, det)
    u = ((b[:, 2] - c[:, 2]) * (p[0] - c[:, 0]) + (c[:, 0] - b[:, 0]) * (p[2] - c[:, 2])) / det
    v = ((c[:, 2] - a[:, 2]) * (p[0] - c[:, 0]) + (a[:, 0] - c[:, 0]) * (p[2] - c[:, 2])) / det
    w = 1.0 - u - v
    height = u * a[:, 1] + v * b[:, 1] + w * c[:, 1]
    tolerance = 1e-9  # on an edge shared by two triangles, either may hold the point
    hit = ~flat & (u >= -tolerance) & (v >= -tolerance) & (w >= -tolerance) & (height <= p[1] + tolerance)
    if not hit.any():
        return None
    world_y = float(frame.origin[1] + np.max(height[hit]) * frame.scale)
    return np.array([point[0], min(world_y, float(point[1])), point[2]], dtype=np.float64)


def foot_point(mesh: Mesh, point: np.ndarray) -> np.ndarray:
    """Where a light's drop line ends: `surface_below`, or off the mesh the level of the mesh's
    lowest point straight below (so a light dragged beside the model still shows where it stands)."""
    below = surface_below(mesh, point)
    if below is not None:
        return below
    return np.array([point[0], min(float(mesh.bounds[0][1]), float(point[1])), point[2]], dtype=np.float64)


def ray_triangles(
    origin: np.ndarray, direction: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, parallel: float = 1e-300
) -> np.ndarray:
    """(N,) the ray parameter t at which origin + t * direction meets each triangle (corners a, b, c:
    (N, 3) each; either side), NaN where it misses, or is within `parallel` (of the determinant) of
    parallel to it. Moller-Trumbore, vectorised over the triangles; t may be negative (behind)."""
    e1, e2 = b - a, c - a
    p = np.cross(direction, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > parallel
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - a
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ direction) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    return np.where(ok & (u >= 0) & (v >= 0) & (u + v <= 1), t, np.nan)


def surface_hit(mesh: Mesh, origin: np.ndarray, direction: np.ndarray) -> np.ndarray | None:
    """The first point where the ray from `origin` along `direction` meets a triangle of the mesh
    (either side), or None. Vectorised over the triangles, in the mesh's local frame (any scale)."""
    frame = mesh.frame
    o = frame.to_local(_point(origin, "origin"))
    d = _point(direction, "direction")
    if not (np.isfinite(o).all() and np.linalg.norm(d) > 0) or mesh.triangle_count == 0:
        return None
    local, triangles = frame.local64, mesh.triangles
    t = ray_triangles(o, d, *(local[triangles[:, k]] for k in range(3)))
    hit = t > 0
    if not hit.any():
        return None
    return frame.origin + (o + float(np.min(t[hit])) * d) * frame.scale


class FootPoints:
    """`foot_point` for each light, kept per mesh and position: a frame recomputes only
    the lights that moved (a drag moves one), not every light on every frame."""

    def __init__(self) -> None:
        self._mesh: Mesh | None = None
        self._known: dict[tuple[float, ...], np.ndarray] = {}

    def below(self, mesh: Mesh, positions: list[tuple[float, float, float]]) -> list[np.ndarray]:
        """The foot point of each position on `mesh`."""
        if mesh is not self._mesh:
            self._mesh, self._known = mesh, {}
        keys = [tuple(float(v) for v in position) for position in positions]
        known = {key: self._known[key] if key in self._known else foot_point(mesh, np.array(key)) for key in keys}
        self._known = known  # forget positions no light holds any more: a drag passes through many
        return [known[key] for key in keys]
