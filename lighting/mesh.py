"""The mesh: immutable numpy arrays, one vertex per distinct (position, normal, uv) corner."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import numpy as np

from .frame import ShadingFrame, readonly

T = TypeVar("T")


class Mesh:
    """Triangle mesh with per-vertex positions, unit normals and optional uvs.

    Arrays are copied, validated and frozen (read-only): a mesh never changes,
    so derived data (bounds, areas, the float32 shading frame; its tiles and vertex grid, by the
    modules that make them) is computed once, by `derived`.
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
        self.positions = readonly(positions)
        self.normals = readonly(normals)
        self.triangles = readonly(triangles)
        self.uvs = None if uvs is None else readonly(uvs)
        self.texture = None if texture is None else str(texture)
        self._derived: dict[Callable, object] = {}

    def __repr__(self) -> str:
        return f"Mesh({self.vertex_count} vertices, {self.triangle_count} triangles, texture={self.texture!r})"

    @property
    def vertex_count(self) -> int:
        return len(self.positions)

    @property
    def triangle_count(self) -> int:
        return len(self.triangles)

    def derived(self, make: Callable[[Mesh], T]) -> T:
        """make(self), computed on first need and kept with the mesh: the one cache of derived data (bounds,
        areas, the shading frame here; tiles, the vertex grid in the modules that make them), right
        because a mesh never changes, and freed with it. Two threads may both compute a value; one is kept."""
        try:
            return self._derived[make]  # type: ignore[return-value]
        except KeyError:
            return self._derived.setdefault(make, make(self))  # type: ignore[return-value]

    @property
    def bounds(self) -> np.ndarray:
        """(2, 3) float64: the axis-aligned box [min, max] of the positions."""
        return self.derived(_bounds)

    @property
    def triangle_areas(self) -> np.ndarray:
        """(F,) float64 triangle areas in world units (inf only where float64 itself overflows)."""
        return self.derived(_triangle_areas)

    @property
    def area_parts(self) -> tuple[np.ndarray, np.ndarray]:
        """Each triangle's area as mantissa * 2**exponent (see `_area_parts`): finite at any scale."""
        return self.derived(_area_parts)

    @property
    def frame(self) -> ShadingFrame:
        """The float32 shading frame of the positions (see `ShadingFrame`)."""
        return self.derived(ShadingFrame)

    def vertex_subset(self, vertices: np.ndarray) -> Mesh:
        """The mesh of these vertices alone (ids into this mesh), without triangles, uvs or texture:
        a shading tile. Its values are this mesh's, not validated or normalised again (normalising
        a unit normal again can move its last bit)."""
        return Mesh.trusted(self.positions[vertices], self.normals[vertices], np.zeros((0, 3), dtype=np.int64))

    @classmethod
    def trusted(cls, positions: np.ndarray, normals: np.ndarray, triangles: np.ndarray) -> Mesh:
        """A mesh of these rows as they are, without uvs or texture: not validated or normalised again,
        for arrays already checked (a mesh's own rows, a tessellation's unit normals)."""
        part = cls.__new__(cls)
        part.positions, part.normals, part.triangles = (
            readonly(np.ascontiguousarray(a)) for a in (positions, normals, triangles)
        )
        part.uvs, part.texture = None, None
        part._derived = {}
        return part


def _bounds(mesh: Mesh) -> np.ndarray:
    return readonly(np.stack([mesh.positions.min(axis=0), mesh.positions.max(axis=0)]))


def _triangle_areas(mesh: Mesh) -> np.ndarray:
    mantissa, exponent = mesh.area_parts
    with np.errstate(over="ignore"):
        return readonly(np.ldexp(mantissa, exponent))


def _area_parts(mesh: Mesh) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle's area as mantissa * 2**exponent, from its own float64 edges.

    Not from frame offsets: beside a triangle at 1e160, a unit triangle's
    offsets from the frame's origin have lost its shape. The edges are
    scaled exactly by a power of two of their largest component, so the
    cross product neither overflows nor underflows at any scale.
    """
    corners = mesh.positions[mesh.triangles]  # (F, 3 corners, 3)
    #: corners are halved (exactly) until under 2**1021, so that an edge never overflows
    shift = np.maximum(np.frexp(np.abs(corners).max(axis=(1, 2), initial=0.0))[1] - 1021, 0)
    corners = np.ldexp(corners, -shift[:, None, None])
    edges = corners[:, 1:] - corners[:, :1]  # (F, 2, 3)
    exponent = np.frexp(np.abs(edges).max(axis=(1, 2), initial=0.0))[1]
    edges = np.ldexp(edges, -exponent[:, None, None])
    return safe_norm(np.cross(edges[:, 0], edges[:, 1])), 2 * (exponent + shift) - 1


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
