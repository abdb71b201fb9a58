"""Object File Format (OFF, with its COFF/NOFF/STOFF variants' extra columns) into a Mesh.

`OFF` (optionally prefixed ST, C, N, 4 as Geomview writes), then the counts `vertices faces edges`
(on the keyword's line or the next), the vertex lines (x y z, then any normal, color or uv
columns, which are ignored except NOFF's normals), and the face lines (`n i0 .. in-1`, then an
optional color). `#` starts a comment. Polygons of any size are fan-triangulated.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshError
from .polygons import build_mesh, read_mesh_file

#: Largest OFF file read (bytes), as for OBJ.
MAX_OFF_BYTES = 256 * 2**20
#: The keyword and its variants' prefixes; a count may follow it without a space ("OFF8 6 12").
_KEYWORD = re.compile(r"^(ST)?(C)?(N)?(4)?(n)?OFF(.*)$")
_COMMENT = re.compile(rb"#[^\n]*")


def load_off(path: str | Path, normals: str = "auto") -> Mesh:
    """The mesh in an OFF file; MeshError naming the file (and line) for what cannot be drawn."""
    path, data = read_mesh_file(path, normals, MAX_OFF_BYTES, "an OFF file")
    name = str(path)
    text = _COMMENT.sub(b"", data.replace(b"\r\n", b"\n").replace(b"\r", b"\n"))
    lines = [(i + 1, line.split()) for i, line in enumerate(text.split(b"\n"))]
    lines = [(number, words) for number, words in lines if words]
    if not lines:
        raise MeshError(f"{name}: empty file, not an OFF file")
    number, words = lines[0]
    keyword = words[0].decode(errors="replace")
    form = _KEYWORD.match(keyword)
    if form is None:
        raise MeshError(f"{name}:{number}: expected the keyword OFF, got {keyword[:20]!r}")
    has_normals = form.group(3) is not None
    after = ([form.group(6).encode()] if form.group(6) else []) + words[1:]
    rest = [(number, after), *lines[1:]] if after else lines[1:]
    if not rest:
        raise MeshError(f"{name}: no vertex and face counts")
    number, counts_line = rest[0]
    try:
        n_vertices, n_faces = int(counts_line[0]), int(counts_line[1])
    except (IndexError, ValueError):
        raise MeshError(f"{name}:{number}: expected the counts 'vertices faces edges'") from None
    if n_vertices < 0 or n_faces < 0:
        raise MeshError(f"{name}:{number}: negative counts")
    body = rest[1:]
    if len(body) < n_vertices + n_faces:
        raise MeshError(f"{name}: {n_vertices} vertices and {n_faces} faces announced, {len(body)} lines follow")
    if n_faces == 0:
        raise MeshError(f"{name}: no faces: nothing to draw")
    vertex_lines, face_lines = body[:n_vertices], body[n_vertices : n_vertices + n_faces]
    width = 6 if has_normals else 3
    columns = [words[:width] for _, words in vertex_lines]
    short = next((i for i, row in enumerate(columns) if len(row) < width), None)
    if short is not None:
        raise MeshError(f"{name}:{vertex_lines[short][0]}: vertex {short}: expected {width} numbers")
    vertices = _numbers(name, vertex_lines, columns, np.float64)
    counts = _numbers(name, face_lines, [words[:1] for _, words in face_lines], np.int64).ravel()
    bad = np.flatnonzero((counts < 3) | (counts > np.array([len(w) - 1 for _, w in face_lines])))
    if len(bad):
        line, words = face_lines[bad[0]]
        raise MeshError(f"{name}:{line}: face {bad[0]}: {counts[bad[0]]} corners, {len(words) - 1} indices follow")
    corners = _numbers(name, face_lines, [w[1 : 1 + c] for (_, w), c in zip(face_lines, counts, strict=True)], np.int64)
    return build_mesh(
        name,
        vertices[:, :3],
        counts,
        corners,
        normals=vertices[:, 3:6] if has_normals else None,
        mode=normals,
    )


def _numbers(name: str, lines: list, rows: list[list[bytes]], dtype: type) -> np.ndarray:
    """The words of `rows` as numbers (a 2-D array for rows of one length, else flat), or a MeshError
    naming the line of the first word that is not one."""
    flat = b" ".join(b" ".join(row) for row in rows)
    try:
        values = np.array(flat.split(), dtype=object).astype(np.float64)
    except ValueError:
        for (line, _), row in zip(lines, rows, strict=True):
            for word in row:
                try:
                    float(word)
                except ValueError:
                    raise MeshError(f"{name}:{line}: bad number {word.decode(errors='replace')[:40]!r}") from None
        raise
    if dtype is np.int64:
        if not np.isfinite(values).all() or (values != np.round(values)).any():
            raise MeshError(f"{name}: a face count or index is not a whole number")
        values = values.astype(np.int64)
    lengths = {len(row) for row in rows}
    return values.reshape(len(rows), -1) if len(lengths) == 1 and rows else values
