"""The mesh: immutable numpy arrays, one vertex per distinct (position, normal, uv) corner."""

from __future__ import annotations

import math
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .shading.compiled import kernels

if TYPE_CHECKING:
    from .geometry.tiles import MeshTiles


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


class Mesh:
    """Triangle mesh with per-vertex positions, unit normals and optional uvs.

    Arrays are copied, validated and frozen (read-only): a mesh never changes,
    so derived data (bounds, areas, the float32 shading frame, its tiles) is computed once.
    Raises ValueError naming the field for wrong shapes, non-finite values,
    zero-length normals or out-of-range triangle indices.
    """

    def __init__(
        self,
        positions: np.ndarray,
        normals: np.ndarray,
        triangles: np.ndarray,
        uvs: np.ndarray | None = None,
        texture: str | Path | None = None,
    ) -> None:
        positions = np.array(positions, dtype=np.float64)
        normals = np.array(normals, dtype=np.float64)
        triangles = np.array(triangles, dtype=np.int64)
        if positions.ndim != 2 or positions.shape[1] != 3 or len(positions) == 0:
            raise ValueError(f"positions: expected shape (V, 3) with V > 0, got {positions.shape}")
        if normals.shape != positions.shape:
            raise ValueError(f"normals: expected shape {positions.shape}, got {normals.shape}")
        if triangles.ndim != 2 or triangles.shape[1] != 3:
            raise ValueError(f"triangles: expected shape (F, 3), got {triangles.shape}")
        if not np.isfinite(positions).all():
            raise ValueError("positions: every coordinate must be finite")
        if not np.isfinite(normals).all():
            raise ValueError("normals: every component must be finite")
        if triangles.size and (triangles.min() < 0 or triangles.max() >= len(positions)):
            raise ValueError(f"triangles: indices must lie in [0, {len(positions) - 1}]")
        bad = ~(normals != 0).any(axis=1)
        if bad.any():
            raise ValueError(f"normals: vertex {int(np.argmax(bad))} has a zero-length normal")
        normals = unit_rows(normals)
        if uvs is not None:
            uvs = np.array(uvs, dtype=np.float64)
            if uvs.shape != (len(positions), 2):
                raise ValueError(f"uvs: expected shape ({len(positions)}, 2), got {uvs.shape}")
            if not np.isfinite(uvs).all():
                raise ValueError("uvs: every coordinate must be finite")
        self.positions = _readonly(positions)
        self.normals = _readonly(normals)
        self.triangles = _readonly(triangles)
        self.uvs = None if uvs is None else _readonly(uvs)
        self.texture = None if texture is None else str(texture)

    def __repr__(self) -> str:
        return f"Mesh({self.vertex_count} vertices, {self.triangle_count} triangles, texture={self.texture!r})"

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def triangle_count(self) -> int:
        return len(self.triangles)

    @cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64: the axis-aligned box [min, max] of the positions."""
        return _readonly(np.stack([self.positions.min(axis=0), self.positions.max(axis=0)]))

    @cached_property
    def triangle_areas(self) -> np.ndarray:
        """(F,) float64 triangle areas in world units (inf only where float64 itself overflows)."""
        mantissa, exponent = self._area_parts
        with np.errstate(over="ignore"):
            return _readonly(np.ldexp(mantissa, exponent))

    @cached_property
    def _area_parts(self) -> tuple[np.ndarray, np.ndarray]:
        """Each triangle's area as mantissa * 2**exponent, from its own float64 edges.

        Not from frame offsets: beside a triangle at 1e160, a unit triangle's
        offsets from the frame's origin have lost its shape. The edges are
        scaled exactly by a power of two of their largest component, so the
        cross product neither overflows nor underflows at any scale.
        """
        corners = self.positions[self.triangles]  # (F, 3 corners, 3)
        #: corners are halved (exactly) until under 2**1021, so that an edge never overflows
        shift = np.maximum(np.frexp(np.abs(corners).max(axis=(1, 2), initial=0.0))[1] - 1021, 0)
        corners = np.ldexp(corners, -shift[:, None, None])
        edges = corners[:, 1:] - corners[:, :1]  # (F, 2, 3)
        exponent = np.frexp(np.abs(edges).max(axis=(1, 2), initial=0.0))[1]
        edges = np.ldexp(edges, -exponent[:, None, None])
        return safe_norm(np.cross(edges[:, 0], edges[:, 1])), 2 * (exponent + shift) - 1

    @cached_property
    def frame(self) -> ShadingFrame:
        return ShadingFrame(self)

    @cached_property
    def tiles(self) -> MeshTiles:
        """The parts shaded each in a frame of its own: one, the mesh itself, for ordinary meshes (see `tiles`)."""
        from .geometry.tiles import MeshTiles  # imported here: tiles builds meshes of this module's Mesh

        return MeshTiles(self)

    def vertex_subset(self, vertices: np.ndarray) -> Mesh:
        """The mesh of these vertices alone (ids into this mesh), without triangles, uvs or texture:
        a shading tile. Its values are this mesh's, not validated or normalised again (normalising
        a unit normal again can move its last bit)."""
        part = Mesh.__new__(Mesh)
        part.positions = _readonly(self.positions[vertices])
        part.normals = _readonly(self.normals[vertices])
        part.triangles = _readonly(np.zeros((0, 3), dtype=np.int64))
        part.uvs, part.texture = None, None
        return part


class ShadingFrame:
    """Positions as small float32 offsets from a float64 origin, in units of `scale`.

    float32 cannot hold a feature of 0.01 at 1e6 (its step there is 0.06), nor
    square a coordinate of 1e20; offsets from the box centre, divided by a power
    of two close to the box size, stay within [-1, 1] and keep full precision
    (within [-2, 2] for half sizes above 2**1023, whose next power of two is
    not a float). Arrays are structure-of-arrays (x, y, z separate) for
    contiguous ufuncs. `areas` are the triangle areas over 2**area_exponent, the
    power of two that puts the largest in [0.5, 1): the ratios of world areas at
    full precision for every triangle down to 2**-1022 of the largest, at any scale
    and spread (scale**2 units would not: a unit triangle beside a stray vertex at
    1e160 would weigh a subnormal).
    """

    def __init__(self, mesh: Mesh) -> None:
        lo, hi = mesh.bounds
        #: the box rescaled exactly by a power of two to coordinates under 1, so that halving is exact
        #: (it is not for subnormals) and no difference overflows
        shift = -math.frexp(float(np.max(np.abs(mesh.bounds))))[1]
        lo_s, hi_s = np.ldexp(lo, shift), np.ldexp(hi, shift)
        self.origin = np.ldexp(lo_s / 2 + hi_s / 2, -shift)
        extent = float(np.max(hi_s / 2 - lo_s / 2))
        #: scale = 2**ceil(log2(extent)) by frexp (extent = f * 2**e, 0.5 <= f < 1), within the powers of two
        #: a float holds, 2**-1074 to 2**1023
        fraction, exponent = math.frexp(extent)
        self.scale_exponent = min(max(exponent - (fraction == 0.5) - shift, -1074), 1023) if extent > 0 else 0
        self.scale = math.ldexp(1.0, self.scale_exponent)
        with np.errstate(over="ignore"):  # the origin in these units, for `to_local` (inf when absurdly far)
            self.origin_local = _readonly(np.ldexp(self.origin, -self.scale_exponent))
        local64 = self.to_local(mesh.positions)
        self.local64 = _readonly(local64)
        self.x, self.y, self.z = (_readonly(np.ascontiguousarray(local64[:, k], dtype=np.float32)) for k in range(3))
        self.nx, self.ny, self.nz = (
            _readonly(np.ascontiguousarray(mesh.normals[:, k], dtype=np.float32)) for k in range(3)
        )
        self.half_extent = _readonly(np.ldexp(hi_s / 2 - lo_s / 2, -shift - self.scale_exponent))
        mantissa, exponent = mesh._area_parts
        largest = (np.frexp(mantissa)[1] + exponent)[mantissa > 0]  # each area is under 2**largest
        #: the largest area's own exponent, not at least 0: a mesh of size 1e-170 has areas of 1e-340
        self.area_exponent = int(largest.max()) if len(largest) else 0
        self.areas = _readonly(np.ldexp(mantissa, exponent - self.area_exponent))

    def to_local(self, point: np.ndarray) -> np.ndarray:
        """World points (..., 3) in this frame's units (float64), by the one formula used for
        vertices and lights alike (`kernels.to_local`), so a light placed exactly on a vertex
        lands on it bit for bit; inf where a point lies absurdly far away."""
        points = np.asarray(point, dtype=np.float64)
        local = np.empty(points.shape)
        rows = points.reshape(-1, 3).view()
        rows.flags.writeable = False  # one compiled version, read-only like the mesh's positions
        kernels.to_local(rows, -self.scale_exponent, self.origin_local, local.reshape(-1, 3))
        return local


def _scaled_rows(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """v's rows (last axis) scaled exactly by a power of two to a largest component in [0.5, 1),
    and the exponents that undo it (0 for a zero row): no square of a scaled row overflows, and
    a subnormal row keeps all its digits."""
    exponent = np.frexp(np.max(np.abs(v), axis=-1))[1]
    return np.ldexp(v, -exponent[..., None]), exponent


def safe_norm(v: np.ndarray) -> np.ndarray:
    """Norms along the last axis of finite vectors, without overflow or underflow in the squares."""
    scaled, exponent = _scaled_rows(v)
    return np.ldexp(np.sqrt(np.sum(scaled**2, axis=-1)), exponent)


def unit_rows(v: np.ndarray) -> np.ndarray:
    """v's non-zero rows divided by their norms: unit to float64 rounding at any scale, subnormal included
    (dividing by `safe_norm` would not be: a subnormal norm is rounded to a few digits)."""
    scaled, _ = _scaled_rows(v)
    return scaled / np.sqrt(np.sum(scaled**2, axis=-1))[..., None]
