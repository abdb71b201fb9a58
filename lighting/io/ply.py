"""Stanford PLY into a Mesh, read with plyfile (ASCII, binary little- and big-endian).

plyfile parses the header and the elements; this module picks the `vertex` element's x, y, z,
its normals (nx, ny, nz) and uvs (s, t / u, v / texture_u, texture_v) where present, the `face`
element's `vertex_indices` (or `vertex_index`) lists of any length, fan-triangulated, and MeshLab's
per-corner `texcoord` lists and `comment TextureFile NAME`. Binary faces are read first as
triangles by memory map (`known_list_len`: one numpy view, 2M faces in about 0.02 s), and when a
face is not a triangle, row by row. plyfile reads ASCII bodies row by row in Python (35 us a face);
the common ASCII layout (a vertex element of scalars, then a face element of one index list, as
the Stanford scans are) is read here with one numpy parse per element instead, anything else by plyfile.
"""

from __future__ import annotations

import io
import os
import warnings
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshError, MeshWarning, colors_not_read, file_problem
from .obj import _fromstring
from .polygons import build_mesh, check_normals_choice

#: Largest PLY file read (bytes), as for OBJ: a few million triangles.
MAX_PLY_BYTES = 512 * 2**20
#: Names of a vertex color's properties (MeshLab's, and the diffuse ones some scanners write).
COLOR_NAMES = (("red", "green", "blue"), ("r", "g", "b"), ("diffuse_red", "diffuse_green", "diffuse_blue"))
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
            head = f.read(4096)
            if b"format ascii" in head.split(b"end_header")[0]:
                f.seek(0)
                ply = _read_ascii(path, f.read(MAX_PLY_BYTES + 1), normals)
                if isinstance(ply, Mesh):
                    return ply
            else:  # binary: memory-mapped where every face is a triangle
                f.seek(0)
                try:
                    ply = PlyData.read(f, known_list_len={"face": {name: 3 for name in FACE_LISTS}})
                except Exception as e:
                    if "list length" not in str(e):  # "unexpected list length": not all triangles
                        raise
                    f.seek(0)
                    ply = PlyData.read(f, mmap=False)
    except OSError as e:
        raise MeshError(f"{path}: cannot be read: {e.strerror or e}") from None
    except MeshError:
        raise
    except Exception as e:  # plyfile's parse errors, and numpy's on a truncated body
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
    corner_uvs = None
    if "texcoord" in (face.dtype.names or ()):
        uv_counts, flat = _lists(face["texcoord"], float)
        if np.array_equal(uv_counts, 2 * counts):
            corner_uvs = flat.reshape(-1, 2)
    columns = {name: vertex[name] for name in fields}
    return _mesh(path, columns, positions, counts, corners, corner_uvs, ply.comments, normals)


def _mesh(path: Path, columns: dict, positions, counts, corners, corner_uvs, comments: list[str], normals: str) -> Mesh:
    """The Mesh of a PLY's columns (vertex property name -> values) and faces."""
    file_normals = None
    if {"nx", "ny", "nz"} <= columns.keys():
        file_normals = np.stack([np.asarray(columns[k], np.float64) for k in ("nx", "ny", "nz")], axis=1)
    uvs = None
    for u, v in UV_NAMES:
        if {u, v} <= columns.keys() and corner_uvs is None:
            uvs = np.stack([np.asarray(columns[u], np.float64), np.asarray(columns[v], np.float64)], axis=1)
            break
    texture = _texture(path, comments) if (uvs is not None or corner_uvs is not None) else None
    if any(set(names) <= columns.keys() for names in COLOR_NAMES):
        warnings.warn(colors_not_read(path), MeshWarning, stacklevel=3)
    return build_mesh(
        str(path), positions, counts, corners, file_normals, uvs, corner_uvs, normals, texture, element="vertex"
    )


def _read_ascii(path: Path, data: bytes, normals: str):
    """The Mesh of an ASCII PLY of the common layout, else what plyfile reads of it (PlyData)."""
    from plyfile import PlyData

    simple = _simple_ascii(data)
    if simple is not None:
        columns, positions, counts, corners, comments = simple
        return _mesh(path, columns, positions, counts, corners, None, comments, normals)
    return PlyData.read(io.BytesIO(data), mmap=False)  # in memory: plyfile's text wrapper has no file to leave open


def _simple_ascii(data: bytes):
    """(columns, positions, counts, corners, comments) of an ASCII PLY of the common layout (see the
    module notes), parsed with numpy; None for any other file, which plyfile then reads (and
    refuses with its message where it is malformed)."""
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        return None
    header = data[:end].decode("ascii", errors="replace").splitlines()
    words = [line.split() for line in header]
    if ["format", "ascii", "1.0"] not in words:
        return None
    comments = [line.split(None, 1)[1] if " " in line else "" for line in header if line.startswith("comment")]
    elements: list[tuple[str, int, list[list[str]]]] = []
    for word in words:
        if word[:1] == ["element"] and len(word) == 3 and word[2].isdigit():
            elements.append((word[1], int(word[2]), []))
        elif word[:1] == ["property"] and elements:
            elements[-1][2].append(word[1:])
    if [name for name, _, _ in elements] != ["vertex", "face"]:
        return None
    (_, n_vertices, vertex_props), (_, n_faces, face_props) = elements
    names = [p[-1] for p in vertex_props]
    if any(len(p) != 2 for p in vertex_props) or not {"x", "y", "z"} <= set(names):
        return None
    if len(face_props) != 1 or face_props[0][:1] != ["list"] or face_props[0][-1] not in FACE_LISTS or n_faces == 0:
        return None
    lines = data[data.index(b"\n", end) + 1 :].replace(b"\r", b" ").split(b"\n")
    lines = [line for line in lines if line.strip()]
    if len(lines) < n_vertices + n_faces:
        return None
    try:
        values = _fromstring(b" ".join(lines[:n_vertices]), np.float64)
        indices = _fromstring(b" ".join(lines[n_vertices : n_vertices + n_faces]), np.float64)
    except ValueError:
        return None
    if len(values) != n_vertices * len(names):
        return None
    table = values.reshape(n_vertices, len(names))
    columns = {name: table[:, k] for k, name in enumerate(names)}
    if len(indices) == 4 * n_faces and (indices[::4] == 3).all():  # all triangles: no line needs splitting
        counts = np.full(n_faces, 3, np.int64)
        corners = indices.reshape(-1, 4)[:, 1:].ravel()
    else:
        tokens = np.fromiter(
            (len(line.split()) for line in lines[n_vertices : n_vertices + n_faces]), np.int64, n_faces
        )
        starts = np.cumsum(tokens) - tokens
        counts = indices[starts]
        if len(indices) != tokens.sum() or not (counts == tokens - 1).all():
            return None
        keep = np.ones(len(indices), bool)
        keep[starts] = False
        corners = indices[keep]
    if (corners != np.round(corners)).any() or (counts != np.round(counts)).any():
        return None
    positions = np.stack([columns["x"], columns["y"], columns["z"]], axis=1)
    return columns, positions, counts.astype(np.int64), corners.astype(np.int64), comments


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
    problem = file_problem(info, limit, what)
    if problem:
        raise MeshError(f"{path}: {problem}")
