"""Stanford PLY into a Mesh, read with plyfile (ASCII, binary little- and big-endian).

plyfile parses the header and the elements; this module picks the `vertex` element's x, y, z,
its normals (nx, ny, nz) and uvs (s, t / u, v / texture_u, texture_v) where present, the `face`
element's `vertex_indices` (or `vertex_index`) lists of any length, fan-triangulated, and MeshLab's
per-corner `texcoord` lists and `comment TextureFile NAME`. Binary faces are read first as
triangles by memory map (`known_list_len`: one numpy view, 2M faces in about 0.02 s), and when a
face is not a triangle, row by row.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshError
from .polygons import build_mesh, check_normals_choice

#: Largest PLY file read (bytes), as for OBJ: a few million triangles.
MAX_PLY_BYTES = 512 * 2**20
#: Names of the uv properties, in the order they are looked for.
UV_NAMES = (("s", "t"), ("u", "v"), ("texture_u", "texture_v"), ("texture_s", "texture_t"))
FACE_LISTS = ("vertex_indices", "vertex_index")


def load_ply(path: str | Path, normals: str = "auto") -> Mesh:
    """The mesh in a PLY file; MeshError naming the file (and element) for what cannot be drawn."""
    from plyfile import PlyData  # imported on use: only PLY files need it

    check_normals_choice(normals)
    path = Path(path)
    _check_regular(path, MAX_PLY_BYTES, "a PLY file")
    try:
        with open(path, "rb") as f:
            try:
                ply = PlyData.read(f, known_list_len={"face": {name: 3 for name in FACE_LISTS}})
            except Exception as e:
                if "list length" not in str(e):
                    raise
                f.seek(0)
                ply = PlyData.read(f, mmap=False)
    except OSError as e:
        raise MeshError(f"{path}: cannot be read: {e.strerror or e}") from None
    except Exception as e:
        raise MeshError(f"{path}: not a readable PLY file: {e}") from None
    names = [element.name for element in ply.elements]
    if "vertex" not in names:
        raise MeshError(f"{path}: no 'vertex' element")
    vertex = ply["vertex"].data
    fields = vertex.dtype.names or ()
    if not {"x", "y", "z"} <= set(fields):
        raise MeshError(f"{path}: the vertex element has no x, y, z properties")
    positions = np.stack([vertex[k].astype(np.float64) for k in "xyz"], axis=1)
    if "face" not in names or ply["face"].count == 0:
        raise MeshError(f"{path}: no faces: nothing to draw (a point cloud)")
    face = ply["face"].data
    key = next((name for name in FACE_LISTS if name in (face.dtype.names or ())), None)
    if key is None:
        raise MeshError(f"{path}: the face element has no vertex_indices list")
    counts, corners = _lists(face[key])
    file_normals = None
    if {"nx", "ny", "nz"} <= set(fields):
        file_normals = np.stack([vertex[k].astype(np.float64) for k in ("nx", "ny", "nz")], axis=1)
    uvs = corner_uvs = None
    for u, v in UV_NAMES:
        if {u, v} <= set(fields):
            uvs = np.stack([vertex[u].astype(np.float64), vertex[v].astype(np.float64)], axis=1)
            break
    if uvs is None and "texcoord" in (face.dtype.names or ()):
        uv_counts, flat = _lists(face["texcoord"], float)
        if np.array_equal(uv_counts, 2 * counts):
            corner_uvs = flat.reshape(-1, 2)
    texture = _texture(path, ply.comments) if (uvs is not None or corner_uvs is not None) else None
    return build_mesh(
        str(path), positions, counts, corners, file_normals, uvs, corner_uvs, normals, texture, element="vertex"
    )


def _lists(column: np.ndarray, dtype: type = np.int64) -> tuple[np.ndarray, np.ndarray]:
    """(counts, values) of a PLY list property: a 2-D array (memory-mapped, fixed length) or an
    object array of 1-D arrays (rows of any length)."""
    if column.dtype != object:
        return np.full(len(column), column.shape[1], np.int64), column.astype(dtype).ravel()
    counts = np.fromiter((len(row) for row in column), np.int64, len(column))
    values = np.concatenate(column).astype(dtype) if counts.sum() else np.zeros(0, dtype)
    return counts, values


def _texture(path: Path, comments: list[str]) -> str | None:
    """The file MeshLab names in `comment TextureFile NAME`, relative to the PLY's folder."""
    for comment in comments:
        words = comment.split(None, 1)
        if len(words) == 2 and words[0].lower() == "texturefile":
            return str(path.parent / words[1].strip())
    return None


def _check_regular(path: Path, limit: int, what: str) -> None:
    """MeshError unless `path` is a regular file of at most `limit` bytes (read by a library that
    opens it itself: a pipe or device must not be waited on)."""
    try:
        info = os.stat(path)
    except FileNotFoundError:
        raise MeshError(f"{path}: no such file") from None
    except (OSError, ValueError) as e:
        raise MeshError(f"{path}: cannot be read: {getattr(e, 'strerror', None) or e}") from None
    if stat.S_ISDIR(info.st_mode):
        raise MeshError(f"{path}: is a directory, not {what}")
    if not stat.S_ISREG(info.st_mode):
        raise MeshError(f"{path}: is not a regular file (a device, pipe or socket), not {what}")
    if info.st_size > limit:
        raise MeshError(f"{path}: is {info.st_size / 2**20:.1f} MB, over the {limit / 2**20:g} MB limit for {what}")
