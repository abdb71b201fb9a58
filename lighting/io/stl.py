"""STL (binary and ASCII) into a Mesh: triangles of positions, their corners merged by position.

STL stores every triangle's three corners on their own, and a facet normal that exporters often
leave zero or wrong; the corners are merged by exact position (lighting.io.polygons) so that
normals made from the geometry are smooth across shared vertices and sharp at creases (the
crease angle of lighting.geometry.normals): a printed part keeps its edges, a scan is smooth.
The file's facet normals are not used. Binary or ASCII is told by the size a binary file of its
triangle count has, not by the word `solid` (binary headers often start with it).
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshError
from .polygons import build_mesh, read_mesh_file

#: Largest STL file read (bytes): 5M binary triangles.
MAX_STL_BYTES = 256 * 2**20
#: One binary triangle: normal, three corners (float32 x 12), an attribute word.
_BINARY = np.dtype([("normal", "<f4", 3), ("corners", "<f4", (3, 3)), ("attribute", "<u2")])
_VERTEX = re.compile(rb"\bvertex\s+(\S+)\s+(\S+)\s+(\S+)", re.IGNORECASE)
_FACET = re.compile(rb"\bendfacet\b", re.IGNORECASE)


def load_stl(path: str | Path, normals: str = "auto") -> Mesh:
    """The mesh in an STL file; MeshError naming the file for what cannot be drawn."""
    path, data = read_mesh_file(path, normals, MAX_STL_BYTES, "an STL file")
    corners = _binary(data)
    if corners is None:
        corners = _ascii(str(path), data) if _looks_ascii(data) else _binary(data, padded=True)
    if corners is None and len(data) >= 84:
        count = int(np.frombuffer(data, "<u4", 1, 80)[0])
        held = (len(data) - 84) // _BINARY.itemsize
        raise MeshError(
            f"{path}: not an STL file: not ASCII (starting with 'solid'), and as binary its header says "
            f"{count:,} triangles where the file holds {held:,} (truncated, or not an STL)"
        )
    if corners is None:
        raise MeshError(f"{path}: not an STL file: not ASCII (starting with 'solid') and under 84 bytes")
    if len(corners) == 0:
        raise MeshError(f"{path}: no faces: nothing to draw (no facet)")
    triangles = len(corners) // 3
    return build_mesh(
        str(path), corners, np.full(triangles, 3), np.arange(3 * triangles), mode=normals, element="corner"
    )


def _looks_ascii(data: bytes) -> bool:
    """An ASCII STL starts with `solid` and names a facet soon after (or is an empty solid)."""
    head = data[:1024].lower()
    return head.lstrip()[:5] == b"solid" and (b"facet" in head or b"endsolid" in head)


def _binary(data: bytes, padded: bool = False) -> np.ndarray | None:
    """The (3T, 3) corners of a binary STL, or None when the size says it is not one; `padded`: bytes
    after the last triangle (some writers leave them) are allowed."""
    if len(data) < 84:
        return None
    count = int(np.frombuffer(data, "<u4", 1, 80)[0])
    size = 84 + count * _BINARY.itemsize
    if len(data) < size or (len(data) != size and not padded):
        return None
    facets = np.frombuffer(data, _BINARY, count, 84)
    return facets["corners"].reshape(-1, 3).astype(np.float64)


def _ascii(name: str, data: bytes) -> np.ndarray:
    """The (3T, 3) corners of an ASCII STL (`vertex x y z` lines, three per facet)."""
    found = _VERTEX.findall(data)
    if len(found) % 3:
        raise MeshError(f"{name}: {len(found)} vertex lines, not three per facet")
    facets = len(_FACET.findall(data))
    if facets * 3 != len(found):
        raise MeshError(f"{name}: {facets} facets but {len(found)} vertex lines: a facet needs three")
    try:
        values = np.array(found, dtype=object).astype(np.float64) if found else np.zeros((0, 3))
    except ValueError:
        bad = next(i for i, row in enumerate(found) if not all(_is_number(v) for v in row))
        raise MeshError(
            f"{name}: vertex {bad}: bad number in {b' '.join(found[bad]).decode(errors='replace')!r}"
        ) from None
    return values.reshape(-1, 3)


def _is_number(token: bytes) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True
