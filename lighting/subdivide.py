"""Tessellation (placeholder: being written)."""

from __future__ import annotations

from .mesh import Mesh


def subdivide(mesh: Mesh, max_edge: float) -> Mesh:
    raise NotImplementedError
