"""Polygons read from any mesh file into a Mesh, with the checks every loader shares.

A loader hands over positions, polygons (corner counts and position indices) and, where the
file has them, per-vertex normals and uvs; this module refuses what cannot be drawn (no faces,
an index out of range, a number that is not finite) with a MeshError naming the file and the
element, merges corners at the same position (so that computed normals are smooth across
seams and unindexed files such as STL get shared vertices), and makes the normals as OBJ's
loader does (`lighting.io.obj.assemble`: the file's where given and usable, else smooth split at
the crease angle, or every face smooth or flat when asked).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshError, MeshWarning, read_file
from .obj import OBJ_MAX_TRIANGLES, assemble, check_normals_choice

#: Most triangles a loaded mesh may have, whatever its format (OBJ's limit).
MAX_TRIANGLES = OBJ_MAX_TRIANGLES


def read_mesh_file(path: str | Path, normals: str, limit: int, what: str) -> tuple[Path, bytes]:
    """The path and bytes of a mesh file of at most `limit` bytes, after checking the `normals`
    choice; MeshError naming the file when it cannot be read (`what`: "an STL file")."""
    check_normals_choice(normals)
    path = Path(path)
    try:
        return path, read_file(path, limit, what)
    except ValueError as e:
        raise MeshError(f"{path}: {e}") from None


def build_mesh(
    name: str,
    positions: np.ndarray,
    counts: np.ndarray,
    corners: np.ndarray,
    normals: np.ndarray | None = None,
    uvs: np.ndarray | None = None,
    corner_uvs: np.ndarray | None = None,
    mode: str = "auto",
    texture: str | None = None,
    element: str = "vertex",
    normal_given: np.ndarray | None = None,
) -> Mesh:
    """The Mesh of polygons with `counts` corners each, `corners` naming rows of `positions` (V, 3).

    `normals` (V, 3) and `uvs` (V, 2) are per position row, or None; `corner_uvs` (C, 2) are per
    corner instead (PLY's per-face texcoord lists). `element` names a position row in messages;
    `normal_given` (V,) bool marks the rows whose normal the file gives (others are computed).
    Raises MeshError naming `name` for anything that cannot be drawn; warns (MeshWarning) for
    normals that are zero or not finite (computed from the geometry instead)."""
    check_normals_choice(mode)
    positions = np.asarray(positions, dtype=np.float64).reshape(-1, 3)
    counts = np.asarray(counts, dtype=np.int64).ravel()
    corners = np.asarray(corners, dtype=np.int64).ravel()
    if len(counts) == 0:
        raise MeshError(f"{name}: no faces: nothing to draw")
    short = np.flatnonzero(counts < 3)
    if len(short):
        raise MeshError(f"{name}: face {short[0]} has {counts[short[0]]} corners: a face needs at least 3")
    if int(counts.sum()) != len(corners):
        raise MeshError(f"{name}: the faces name {len(corners)} corners, their counts say {int(counts.sum())}")
    triangles = int((counts - 2).sum())
    if triangles > MAX_TRIANGLES:
        raise MeshError(f"{name}: {triangles:,} triangles, over the limit of {MAX_TRIANGLES:,}")
    outside = np.flatnonzero((corners < 0) | (corners >= len(positions)))
    if len(outside):
        face = int(np.searchsorted(np.cumsum(counts), outside[0], side="right"))
        raise MeshError(
            f"{name}: face {face} names {element} {corners[outside[0]]}, but the file has {len(positions)} "
            f"{PLURALS.get(element, element + 's')} (0..{len(positions) - 1})"
        )
    _check_finite(name, positions, element, "position")
    # only what the faces use must be drawable: an unused vertex with nan is left out, not refused
    named = np.zeros(len(positions), bool)
    named[corners] = True
    used = np.flatnonzero(named)
    original = (np.cumsum(named) - 1)[corners]  # each corner's row among the used ones
    merged, at = _distinct_rows(positions[used])
    cv = at[original]

    ct, texcoords = None, np.zeros((0, 2))
    if corner_uvs is not None:
        texcoords = np.asarray(corner_uvs, dtype=np.float64).reshape(-1, 2)
        _check_finite(name, texcoords, "face corner", "texture coordinate")
        ct = np.arange(len(corners))
    elif uvs is not None:
        texcoords = np.asarray(uvs, dtype=np.float64).reshape(-1, 2)[used]
        _check_finite(name, texcoords, element, "texture coordinate", rows=used)
        ct = original

    cn, file_normals = None, np.zeros((0, 3))
    if normals is not None and mode == "auto":
        file_normals = np.asarray(normals, dtype=np.float64).reshape(-1, 3)[used]
        given = np.ones(len(used), bool) if normal_given is None else np.asarray(normal_given, bool)[used]
        broken = given & (~np.isfinite(file_normals).all(axis=1) | ~(file_normals != 0).any(axis=1))
        cn = np.where(broken[original] | ~given[original], -1, original)
        if broken.any():
            warnings.warn(
                f"{name}: {int(broken.sum())} normal(s) zero or not finite, the first of {element} "
                f"{used[np.argmax(broken)]}: computed from the geometry there",
                MeshWarning,
                stacklevel=3,
            )
        file_normals = np.where((broken | ~given)[:, None], 1.0, file_normals)
    smoothing = np.zeros(len(counts), np.int64) if mode == "flat" else None
    mesh_v, mesh_n, tris, mesh_uv = assemble(merged, texcoords, file_normals, counts, cv, ct, cn, smoothing)
    try:
        return Mesh(mesh_v, mesh_n, tris, uvs=mesh_uv, texture=texture)
    except ValueError as e:  # numbers finite in the file but not in the mesh (a normal overflowing): name the file
        raise MeshError(f"{name}: {e}") from None


def _distinct_rows(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(distinct rows, each row's index among them) of a float64 (N, 3) array, equal by value (-0.0 is
    0.0): one lexsort of the rows' bit patterns, several times faster than np.unique(axis=0)."""
    bits = np.ascontiguousarray(rows + 0.0).view(np.int64)
    order = np.lexsort(bits.T[::-1])
    ordered = bits[order]
    new = np.r_[True, (ordered[1:] != ordered[:-1]).any(axis=1)]
    at = np.empty(len(rows), np.int64)
    at[order] = np.cumsum(new) - 1
    return rows[order[new]] + 0.0, at


#: Plurals of the row names `element` takes that do not just add an s ("3 vertexs" read as a typo).
PLURALS = {"vertex": "vertices"}


def _check_finite(name: str, values: np.ndarray, element: str, what: str, rows: np.ndarray | None = None) -> None:
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        row = int(np.argmax(bad)) if rows is None else int(rows[np.argmax(bad)])
        raise MeshError(f"{name}: {element} {row}: {what} is not finite")


def fan_strip(indices: np.ndarray, mode: str) -> np.ndarray:
    """(T, 3) triangles of a triangle strip or fan given as its index sequence (glTF modes 5, 6)."""
    n = len(indices) - 2
    if n <= 0:
        return np.zeros((0, 3), np.int64)
    k = np.arange(n)
    if mode == "fan":
        return np.stack([np.full(n, indices[0]), indices[k + 1], indices[k + 2]], axis=1)
    odd = k % 2 == 1  # every other strip triangle is wound the other way round
    a = np.where(odd, indices[k + 1], indices[k])
    b = np.where(odd, indices[k], indices[k + 1])
    return np.stack([a, b, indices[k + 2]], axis=1)
