"""Vertex lighting: ambient plus, per light, color * max(0, 1 - d/r) * max(0, n.L/d).

The kernel works on float32 structure-of-arrays offsets from a float64 origin
(see `ShadingFrame`) with in-place ufuncs into reused buffers: about 27 passes
over contiguous float32 arrays per light, no Python loop over vertices.

Edge cases, all finite by construction:
- light exactly on a vertex (d == 0): the vertex gets the light's full color
  (att = 1, n.L/d taken as 1, its limit when approaching along the normal);
  distances under float32 resolution of the mesh (~1e-19 of its size) count as 0;
- light beyond the float32 range of the frame (over 2**24 mesh sizes away):
  its direction and distance are taken once from the mesh centre in float64,
  exact to float32 precision at that distance;
- a light whose sphere does not touch the mesh's box is skipped.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from .light import PointLight, color_vector
from .mesh import Mesh, ShadingFrame, safe_norm

#: Lights farther than this many frame units (mesh half-sizes) from the centre
#: use the far path: the mesh is a point at float32 precision from there.
FAR = 2.0**24
_F32_MAX = float(np.finfo(np.float32).max)


@dataclass(frozen=True)
class LocalLight:
    """A light expressed in a frame: what the kernel needs, all finite."""

    position: np.ndarray  # (3,) float64 frame units (near lights only)
    inv_radius: float  # frame units, clamped to float32 range
    far_direction: np.ndarray | None  # unit (3,) when far, else None
    far_attenuation: float  # att at the mesh centre when far


def reaches_box(light: PointLight, lo: Sequence[float], hi: Sequence[float]) -> bool:
    """True when the light's sphere reaches into the box [lo, hi] (world units, float64).

    Plain floats, not numpy: this runs once per light per update. Gaps are halved
    so nothing overflows at 1e308; a light inside the box always reaches it, even
    when half its radius underflows to 0.
    """
    gap = math.hypot(*((q - min(max(q, a), b)) / 2 for q, a, b in zip(light.position, lo, hi, strict=True)))
    return gap == 0 or gap < light.radius / 2


def localize(frame: ShadingFrame, light: PointLight) -> LocalLight:
    """Express a light in the frame's units, choosing the near or far path."""
    q_local = frame.to_local(light.position)
    if np.all(np.abs(q_local) <= FAR):
        inv_r = min(frame.scale / light.radius, _F32_MAX)
        return LocalLight(q_local, inv_r, None, 0.0)
    half = np.asarray(light.position, dtype=np.float64) / 2 - frame.origin / 2
    dist_half = float(safe_norm(half))
    att = max(0.0, 1.0 - dist_half / (light.radius / 2))
    direction = half / dist_half
    return LocalLight(q_local, 0.0, direction, att)


class Scratch:
    """Reusable float32 work buffers for the kernel, grown on demand."""

    def __init__(self, size: int = 0) -> None:
        self._buffers = np.empty((4, size), dtype=np.float32)

    def get(self, size: int) -> tuple[np.ndarray, ...]:
        if self._buffers.shape[1] < size:
            self._buffers = np.empty((4, size), dtype=np.float32)
        return tuple(self._buffers[:, :size])


def light_factor(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    nx: np.ndarray,
    ny: np.ndarray,
    nz: np.ndarray,
    light: LocalLight,
    out: np.ndarray,
    scratch: Scratch,
) -> np.ndarray:
    """att * ndotl for each vertex (float32 arrays of one length), written into `out`."""
    a, b, c, t = scratch.get(len(x))
    with np.errstate(all="ignore"):
        if light.far_direction is not None:
            fx, fy, fz = (np.float32(v) for v in light.far_direction)
            np.multiply(nx, fx, out=out)
            np.multiply(ny, fy, out=a)
            np.add(out, a, out=out)
            np.multiply(nz, fz, out=a)
            np.add(out, a, out=out)
            np.fmax(out, 0, out=out)
            np.multiply(out, np.float32(light.far_attenuation), out=out)
            return out
        qx, qy, qz = (np.float32(v) for v in light.position)
        np.subtract(qx, x, out=a)
        np.subtract(qy, y, out=b)
        np.subtract(qz, z, out=c)
        # n . L
        np.multiply(nx, a, out=out)
        np.multiply(a, a, out=a)
        np.multiply(ny, b, out=t)
        np.add(out, t, out=out)
        np.multiply(b, b, out=b)
        np.add(a, b, out=a)
        np.multiply(nz, c, out=t)
        np.add(out, t, out=out)
        np.multiply(c, c, out=c)
        np.add(a, c, out=a)
        np.sqrt(a, out=a)  # d
        # ndotl = n.L / d; 0/0 (light on the vertex) is NaN, which fmin maps to 1
        np.divide(out, a, out=out)
        np.fmin(out, 1, out=out)
        np.fmax(out, 0, out=out)
        # att = 1 - d / r, clamped separately so two negatives never make a positive
        np.multiply(a, np.float32(-light.inv_radius), out=a)
        np.add(a, 1, out=a)
        np.fmax(a, 0, out=a)
        np.multiply(out, a, out=out)
    return out


@dataclass
class ShadeStats:
    """What one shading pass did and what it left out."""

    lights: int = 0
    disabled: int = 0
    out_of_reach: int = 0
    evaluations: int = 0  # vertex-light pairs computed

    @property
    def skipped(self) -> int:
        return self.disabled + self.out_of_reach


def add_light(rgb: np.ndarray, color: Sequence[float], factor: np.ndarray, tmp: np.ndarray) -> None:
    """rgb[k] += color[k] * factor for k = r, g, b (rgb is (3, N) float32)."""
    for k in range(3):
        if color[k] != 0:
            np.multiply(factor, np.float32(color[k]), out=tmp)
            np.add(rgb[k], tmp, out=rgb[k])


def shade_points(
    points: Sequence[np.ndarray],
    lights: Iterable[tuple[PointLight, LocalLight]],
    ambient: Sequence[float],
    rgb: np.ndarray,
    factor: np.ndarray,
    scratch: Scratch,
    unlit: np.ndarray | None = None,
) -> None:
    """rgb (3, N) = ambient + the lights at points (x, y, z, nx, ny, nz), float32 arrays of length N.

    `unlit` (indices) receive ambient only: points with no defined normal.
    """
    for k in range(3):
        rgb[k].fill(ambient[k])
    for light, local in lights:
        light_factor(*points, local, factor, scratch)
        if unlit is not None:
            factor[unlit] = 0
        add_light(rgb, light.color, factor, scratch.get(len(factor))[3])


def reaching_lights(
    frame: ShadingFrame, lights: Iterable[PointLight], lo: np.ndarray, hi: np.ndarray, stats: ShadeStats
) -> list[tuple[PointLight, LocalLight]]:
    """The enabled lights whose sphere reaches the box [lo, hi], in the frame; counts the others in stats."""
    kept = []
    for light in lights:
        stats.lights += 1
        if not light.enabled:
            stats.disabled += 1
        elif not reaches_box(light, lo, hi):
            stats.out_of_reach += 1
        else:
            kept.append((light, localize(frame, light)))
    return kept


def shade_into(
    mesh: Mesh,
    lights: Iterable[PointLight],
    ambient: Sequence[float],
    rgb: np.ndarray,
    scratch: Scratch,
) -> ShadeStats:
    """Fill rgb (3, V) float32 with ambient plus every light that reaches the mesh."""
    frame = mesh.frame
    stats = ShadeStats()
    reaching = reaching_lights(frame, lights, *mesh.bounds, stats)
    points = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz)
    factor = np.empty(mesh.vertex_count, dtype=np.float32)
    shade_points(points, reaching, color_vector(ambient, "ambient"), rgb, factor, scratch)
    stats.evaluations = len(reaching) * mesh.vertex_count
    return stats


def shade(mesh: Mesh, lights: Iterable[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """Vertex colors (V, 3) float32, unclamped and always finite."""
    rgb = np.empty((3, mesh.vertex_count), dtype=np.float32)
    shade_into(mesh, lights, ambient, rgb, Scratch(mesh.vertex_count))
    return np.ascontiguousarray(rgb.T)
