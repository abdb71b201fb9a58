"""Wavefront OBJ (with its MTL texture) into a Mesh: the subset real files use, parsed with numpy.

Read: `v x y z` (a w or an r g b after them is ignored, even nan), `vt u [v [w]]` (v defaults
to 0), `vn x y z`, `f` with corners `v`, `v/vt`, `v//vn` or `v/vt/vn` (empty trailing fields such as
`v/vt/` allowed), positive or negative (relative) indices, polygons fan-triangulated from their
first corner (right for convex ones), `s`, `usemtl`, `mtllib` (a nameless `usemtl`/`newmtl`, as
Blender 2.61 and Rhino write, names the material ""); `o`, `g` and every other statement are
ignored. UTF-8 with or without a byte order mark, and UTF-16 with one, are read. Blank lines,
LF/CRLF/CR endings, tabs, indentation, comments (`#` at the start of a line or after a space, to
the end of the line) and `\\` line continuation are accepted; a statement continued over several
lines is reported at its first line.

How it is fast: the file is normalised once (as bytes), its lines classified by their first
bytes with numpy, and each kind (`v`, `vt`, `vn`, `f`) parsed as one block: numbers with one
`np.fromstring`, face corners and their `/` fields found from the positions of the separator
bytes, vertices deduplicated with one sort of an integer key per corner. Only the rare
statements (`s`, `usemtl`, ...) go through a Python loop; a block that does not parse in one
go is re-read line by line, to name the bad line.

Decisions:
- A positive index may name a vertex defined later in the file (the file's `v` are one list, as
  most loaders read them); a negative one counts back from the last `v` before its face.
- One mesh vertex per distinct (v, vt, normal) corner, by index. A normal computed from the
  geometry counts as its face's (flat) or as its smoothing group's (smooth).
- Corners with no `vn` get a normal from the geometry: flat faces (`s off`, `s 0`, or no `s` in a
  file that has `vn`) their polygon's normal; smooth faces (`s 1`, ...) the area-weighted sum of
  the normals of the faces of the same group around that position. A file with neither `vn` nor
  `s` (scans, most exports of positions only) is smooth, split where neighbouring polygons meet
  at more than the crease angle (lighting.geometry.normals): a cube stays sharp, a bunny is smooth.
  `load_obj(normals="smooth" | "flat")` applies one rule to every face instead.
- A face corner naming a `vt` or `vn` in a file that has none loads without it, with a warning
  (both peers, trimesh and tinyobjloader, do so); an index past the ones a file has is refused.
- A zero-area face has no normal of its own: smooth, it takes its group's normal at that position;
  failing that, (0, 0, 1). It covers no pixel, so any unit normal draws the same picture; this
  one is simply finite and defined.
- A `vn` of zero length or with nan/inf (exporters write them for degenerate faces) is repaired:
  its corners are treated as having no `vn`, with a warning. A `v` or `vt` that is not finite
  cannot be repaired and is refused.
- In a file where some corners have a `vt` and others not, the others get uv (0, 0): one texel
  of the texture rather than a refused file (exporters write this for unmapped parts).
  `Mesh.uvs` is None when no corner has a `vt`.
- Texture: the `map_Kd` of the first material, in the order faces use them, that has one; its
  options (-blendu -blendv -bm -boost -cc -clamp -colorspace -imfchan -mm -o -s -t -texres -type)
  skipped with their arguments, the rest the file name; resolved relative to its MTL file,
  `\\ ` read as an escaped space and any other `\\` as `/` (in `mtllib` names too). The
  path is not checked (the viewer warns when it is missing). A material library that cannot be
  read, several textured materials (only one texture is drawn) or a texture with no uvs to map
  it: a warning (`ObjWarning`), not an error. Each library is read once however often it is
  named; an MTL says nothing of other files, so there is nothing to recurse into.

Limits (module constants), so that any input ends quickly in a Mesh or one ObjError:
- files: only regular files are read (a pipe, a device such as /dev/zero or a socket is refused
  before reading, never waited on), an OBJ of at most MAX_OBJ_BYTES, an MTL of at most
  MAX_MTL_BYTES, at most MAX_LIBRARIES distinct material libraries per OBJ;
- faces: at most OBJ_MAX_TRIANGLES triangles in all, counted before the corners are parsed (a
  polygon of any size is fine within that). Peak memory is then bounded by a small multiple of
  the file size plus about 0.7 KB per triangle (the loader's index arrays and the Mesh).
"""

from __future__ import annotations

import itertools
import os
import re
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..geometry.normals import CREASE_DEGREES, crease_clusters
from ..mesh import Mesh
from .files import MeshWarning, read_file


class ObjError(ValueError):
    """A malformed OBJ or MTL file; the message names the file and line ("scene.obj:12: ...")."""

    def __init__(self, message: str, line: int | None = None) -> None:
        super().__init__(message)
        self.line = line


class ObjWarning(MeshWarning):
    """Something in an OBJ/MTL file that was left out or repaired; the mesh still loads."""


#: Largest OBJ file read (bytes): a few million triangles with v/vt/vn.
MAX_OBJ_BYTES = 256 * 2**20
#: Largest MTL file read (bytes): real ones hold kilobytes.
MAX_MTL_BYTES = 16 * 2**20
#: Most distinct material libraries read for one OBJ.
MAX_LIBRARIES = 100
#: Most triangles a loaded mesh may have (after fan triangulation).
OBJ_MAX_TRIANGLES = 10_000_000


_SP, _NL, _HASH, _SLASH, _PLUS, _MINUS, _ZERO = (ord(c) for c in " \n#/+-0")
# Line kinds: the five parsed as blocks, the rest one by one, blanks and comments skipped.
_OTHER, _SKIP, _V, _VT, _VN, _F, _S = range(7)
_BLANKS = bytes.maketrans(b"\t\v\f", b"   ")
_INDENT = re.compile(rb"^ +", re.MULTILINE)
_CONTINUATION = re.compile(rb"\\ *\n")
_NAMES = {0: "vertex", 1: "texture coordinate", 2: "normal"}
#: A face corner: v, v/vt, v//vn or v/vt/vn (empty trailing fields allowed), integer indices.
_CORNER = re.compile(rb"[+-]?[0-9]+(?:/(?:[+-]?[0-9]+)?){0,2}")
_CORNER_BYTES = b"0123456789/+- \n"
_TOKEN = re.compile(rb"[^ \n]+")
_SLASH_TO_SPACE = bytes.maketrans(b"/", b" ")
_LOWER = np.frombuffer(bytes(range(256)).lower(), np.uint8)
_GROUP = re.compile(rb"[+-]?[0-9]+")


#: The `normals` choices of load_obj.
NORMALS = ("auto", "smooth", "flat")


def check_normals_choice(normals: str) -> None:
    """ValueError unless `normals` is one of NORMALS (every loader's `normals` argument)."""
    if normals not in NORMALS:
        raise ValueError(f"normals: expected one of {', '.join(map(repr, NORMALS))}, got {normals!r}")


def load_obj(path: str | Path, normals: str = "auto") -> Mesh:
    """The mesh in an OBJ file, its texture from the first `map_Kd` its materials name.

    `normals`: "auto" takes the file's `vn` and `s` groups, and for a file with neither
    computes smooth normals split at the crease angle (lighting.geometry.normals.CREASE_DEGREES);
    "smooth" and "flat" compute them from the geometry for every face, whatever the file says.
    Raises ObjError ("file:line: what") for a malformed file, a missing file or one without
    faces; repairs and omissions are reported as ObjWarning (see the module notes).
    """
    check_normals_choice(normals)
    path = Path(path)
    try:
        data = read_file(path, MAX_OBJ_BYTES, "an OBJ file")
    except ValueError as e:
        raise ObjError(f"{path}: {e}") from None
    src = _Source(str(path), data)
    notes: list[str] = []
    errors: list[ObjError] = []

    def attempt(parse, *args):
        try:
            return parse(*args)
        except ObjError as e:
            errors.append(e)
            return None

    state = attempt(_State, src)
    positions = attempt(_numbers, src, _V, True)
    texcoords = attempt(_numbers, src, _VT, True)
    file_normals = attempt(_numbers, src, _VN, False)
    faces = attempt(_Faces, src)
    if faces is not None:
        notes += filter(None, (faces.drop_missing(column, kind) for column, kind in ((1, _VT), (2, _VN))))
        corners = [attempt(faces.indices, column, kind) for column, kind in enumerate((_V, _VT, _VN))]
    if errors:
        raise min(errors, key=lambda e: e.line or 0)
    if faces.count == 0:
        raise ObjError(f"{src.name}: no faces: nothing to draw (a mesh needs at least one 'f' statement)")
    cv, ct, cn = corners
    if normals != "auto":
        cn = None  # computed from the geometry, whatever the file says
    elif cn is not None:
        cn = _repair_normals(src, file_normals, cn, notes)
    if normals == "flat":
        smoothing = np.zeros(faces.count, np.int64)
    elif normals == "smooth" or not ((src.kind == _VN).any() or state.has_smoothing):
        smoothing = None
    else:
        smoothing = state.smoothing(faces.lines)
    mesh_v, mesh_n, triangles, mesh_uv = assemble(
        positions, texcoords, file_normals, faces.counts, cv, ct, cn, smoothing
    )
    texture = _texture(src, state, faces, has_uvs=mesh_uv is not None, notes=notes)
    for note in notes:
        warnings.warn(note, ObjWarning, stacklevel=2)
    return Mesh(mesh_v, mesh_n, triangles, uvs=mesh_uv, texture=texture)


class _Source:
    """A text file's bytes normalised (LF endings, spaces only, no indentation, continuations
    joined) with its lines classified, and the file line number of each statement."""

    def __init__(self, name: str, data: bytes) -> None:
        self.name = name
        data = _without_bom(data)
        if b"\r" in data:
            data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
        if b"\t" in data or b"\v" in data or b"\f" in data:
            data = data.translate(_BLANKS)
        if not data.endswith(b"\n"):
            data += b"\n"
        buf = np.frombuffer(data, np.uint8)
        newlines = np.flatnonzero(buf == _NL)
        if buf[0] == _SP or (buf[newlines[:-1] + 1] == _SP).any():
            data = _INDENT.sub(b"", data)
            buf = np.frombuffer(data, np.uint8)
            newlines = np.flatnonzero(buf == _NL)
        self.ends = newlines
        if b"\\" in data:  # continuations blanked in place: byte offsets, hence file lines, survive
            data = _CONTINUATION.sub(lambda m: b" " * len(m[0]), data)[:-1] + b"\n"  # the last line keeps its end
            buf = np.frombuffer(data, np.uint8)
            self.ends = np.flatnonzero(buf == _NL)
        self.data = data
        self.starts = np.r_[0, self.ends[:-1] + 1]
        joined = len(self.ends) != len(newlines)
        self._file_lines = 1 + np.searchsorted(newlines, self.starts) if joined else None
        last = len(buf) - 1
        b0, b1, b2 = (buf[np.minimum(self.starts + k, last)] for k in range(3))
        v = b0 == ord("v")
        kind = np.full(len(self.starts), _OTHER, np.int8)
        kind[(b0 == _NL) | (b0 == _HASH)] = _SKIP
        kind[v & (b1 == _SP)] = _V
        kind[v & (b1 == ord("t")) & (b2 == _SP)] = _VT
        kind[v & (b1 == ord("n")) & (b2 == _SP)] = _VN
        kind[(b0 == ord("f")) & (b1 == _SP)] = _F
        kind[(b0 == ord("s")) & (b1 == _SP)] = _S
        self.kind = kind
        self._buf = buf

    def lineno(self, index: int) -> int:
        return index + 1 if self._file_lines is None else int(self._file_lines[index])

    def error(self, index: int, message: str) -> ObjError:
        line = self.lineno(index)
        return ObjError(f"{self.name}:{line}: {message}", line)

    def statements(self, keywords: tuple[bytes, ...], fold_case: bool = False) -> Iterator[tuple[int, bytes, bytes]]:
        """(line index, keyword, rest without comment) of each line not parsed as a block whose
        keyword is one of `keywords` (lower case when `fold_case`, which ignores the line's case).

        The keywords are matched with numpy first: only the lines that matter reach Python,
        however many `g` or `Kd` lines a file holds.
        """
        buf, last = self._buf, len(self._buf) - 1
        lines = np.flatnonzero(self.kind == _OTHER)
        first = buf[self.starts[lines]]
        lines = lines[np.isin(_LOWER[first] if fold_case else first, [k[0] for k in keywords])]
        starts = self.starts[lines]
        wanted = np.zeros(len(lines), bool)
        for keyword in keywords:
            match = np.ones(len(lines), bool)
            for k, byte in enumerate(keyword):
                at = buf[np.minimum(starts + k, last)]
                match &= (_LOWER[at] if fold_case else at) == byte
            after = buf[np.minimum(starts + len(keyword), last)]  # the keyword ends the word
            wanted |= match & ((after == _SP) | (after == _NL))
        lines = lines[wanted]
        data = self.data
        for i, start, end in zip(lines.tolist(), self.starts[lines].tolist(), self.ends[lines].tolist(), strict=True):
            keyword, _, rest = data[start:end].split(b" #", 1)[0].partition(b" ")
            yield i, keyword.lower() if fold_case else keyword, rest.strip()

    def block(self, kind: int) -> _Block:
        """The lines of one kind as one writable byte array, keyword and comments blanked."""
        lines = np.flatnonzero(self.kind == kind)
        if len(lines) == 0:
            return _Block(bytearray(), np.zeros(0, np.int64), lines)
        s, e = self.starts[lines], self.ends[lines] + 1
        cut = np.flatnonzero(s[1:] != e[:-1]) + 1  # consecutive lines are contiguous bytes: join runs
        runs = zip(s[np.r_[0, cut]].tolist(), e[np.r_[cut - 1, len(lines) - 1]].tolist(), strict=True)
        block = _Block(bytearray(b"".join(self.data[a:b] for a, b in runs)), np.r_[0, np.cumsum(e - s)[:-1]], lines)
        arr, offsets = block.arr, block.offsets
        for k in range(1 if kind in (_V, _F, _S) else 2):
            arr[offsets + k] = _SP
        hashes = np.flatnonzero(arr == _HASH) if b"#" in block.data else np.zeros(0, np.int64)
        hashes = hashes[arr[hashes - 1] == _SP]
        if hashes.size:  # blank from the first comment mark of a line to its end
            line = block.line_of(hashes)
            first = np.r_[True, line[1:] != line[:-1]]
            mark = np.zeros(len(arr) + 1, np.int8)
            mark[hashes[first]] = 1
            mark[np.r_[offsets[1:], len(arr)][line[first]] - 1] = -1
            arr[np.cumsum(mark[:-1], dtype=np.int8) > 0] = _SP
        return block


#: Byte order marks and their encodings; UTF-8's is dropped, UTF-16 text is re-encoded as UTF-8.
_BOMS = ((b"\xef\xbb\xbf", None), (b"\xff\xfe", "utf-16-le"), (b"\xfe\xff", "utf-16-be"))


def _without_bom(data: bytes) -> bytes:
    """A file's bytes as UTF-8 without a byte order mark (editors on Windows write one)."""
    for bom, encoding in _BOMS:
        if data.startswith(bom):
            data = data[len(bom) :]
            return data if encoding is None else data.decode(encoding, "replace").encode()
    return data


@dataclass
class _Block:
    data: bytearray  # the lines, each ending in "\n"
    offsets: np.ndarray  # start of each line in data
    lines: np.ndarray  # line index (in _Source) of each line

    @property
    def arr(self) -> np.ndarray:
        """The bytes as a writable uint8 array sharing memory with data."""
        return np.frombuffer(self.data, np.uint8)

    def line_of(self, positions: np.ndarray) -> np.ndarray:
        """The line (index into lines) holding each byte position."""
        return np.searchsorted(self.offsets, positions, "right") - 1

    def text(self, j: int) -> bytes:
        end = self.offsets[j + 1] if j + 1 < len(self.offsets) else len(self.data)
        return bytes(self.data[self.offsets[j] : end]).strip()


_KEYWORDS = {_V: "v", _VT: "vt", _VN: "vn", _F: "f"}
#: How many numbers each kind takes (least, most or None); the first three are kept.
_ARITY = {_V: (3, None), _VT: (1, 3), _VN: (3, 3)}


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Starts and ends of the runs of True in a mask that is False at both ends (blanked keyword, last newline)."""
    edges = np.flatnonzero(np.diff(mask.view(np.int8)))
    return edges[0::2] + 1, edges[1::2] + 1


def _arity_error(src: _Source, line: int, kind: int, got: int) -> ObjError:
    least, most = _ARITY[kind]
    wanted = f"at least {least}" if most is None else f"{least}" if least == most else f"{least} to {most}"
    return src.error(line, f"{_KEYWORDS[kind]}: expected {wanted} numbers, got {got}")


#: Lines parsed per np.fromstring call: a bad line is looked for among this many only.
_CHUNK_LINES = 1 << 16


def _numbers(src: _Source, kind: int, finite: bool) -> np.ndarray:
    """The (n, 3) float64 values of the `v`, `vt` or `vn` lines (missing trailing ones 0).

    Chunks of lines at once with np.fromstring; a chunk that fails is read line by line to name
    its bad line, so an error on the last of ten million lines costs one chunk, not the file.
    """
    block = src.block(kind)
    n, a = len(block.lines), block.arr
    out = np.zeros((n, 3))
    if n == 0:
        return out
    least, most = _ARITY[kind]
    most = len(a) if most is None else most
    starts = _runs((a != _SP) & (a != _NL))[0]
    counts = np.diff(np.r_[np.searchsorted(starts, block.offsets), len(starts)])
    first = np.cumsum(counts) - counts
    ends = np.r_[block.offsets[1:], len(a)]
    for j0 in range(0, n, _CHUNK_LINES):
        j1 = min(j0 + _CHUNK_LINES, n)
        count, chunk = counts[j0:j1], out[j0:j1]
        try:
            values = _fromstring(a[block.offsets[j0] : ends[j1 - 1]], np.float64)
        except ValueError:
            values = None
        if values is None or len(values) != count.sum() or count.min() < least or count.max() > most:
            chunk[:] = _numbers_by_line(src, block, kind, range(j0, j1), finite)
            continue
        offset = first[j0:j1] - first[j0]
        for k in range(min(3, most)):
            has = count > k
            chunk[has, k] = values[offset[has] + k]
        if finite and not np.isfinite(chunk).all():  # only the kept numbers: a `v`'s colors may be nan
            chunk[:] = _numbers_by_line(src, block, kind, range(j0, j1), finite)
    return out


def _numbers_by_line(src: _Source, block: _Block, kind: int, lines: range, finite: bool) -> np.ndarray:
    """The values of some lines of a block, read one by one; ObjError at the first bad one."""
    keyword = _KEYWORDS[kind]
    least, most = _ARITY[kind]
    out = np.zeros((len(lines), 3))
    for row, j in enumerate(lines):
        line = int(block.lines[j])
        tokens = block.text(j).split()
        if not least <= len(tokens) <= (most or len(tokens)):
            raise _arity_error(src, line, kind, len(tokens))
        values = _parse(tokens)
        if values is None:
            raise src.error(line, f"{keyword}: bad number {_show(_first_bad(tokens))}")
        if finite and not np.isfinite(values[:3]).all():  # the numbers after the third are ignored
            bad = tokens[int(np.argmin(np.isfinite(values[:3])))]
            raise src.error(line, f"{keyword}: {_show(bad)} is not a finite number")
        out[row, : min(3, len(values))] = values[:3]
    return out


def _parse(tokens: list[bytes]) -> np.ndarray | None:
    """The numbers the tokens hold, one each, or None."""
    try:
        values = _fromstring(b" ".join(tokens), np.float64)
    except ValueError:
        return None
    return values if len(values) == len(tokens) else None


def _first_bad(tokens: list[bytes]) -> bytes:
    """The first token `_parse` refuses, by bisection: a line of millions of numbers costs a few passes."""
    lo, hi = 0, len(tokens)  # the first bad token lies in tokens[lo:hi]
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if _parse(tokens[lo:mid]) is None:
            hi = mid
        else:
            lo = mid
    return tokens[lo]


def _number(token: bytes) -> float | None:
    """The float a token holds, by the same rules as the block parser; None if it is not one."""
    try:
        values = _fromstring(token, np.float64)
    except ValueError:
        return None
    return float(values[0]) if len(values) == 1 else None


def _fromstring(text: bytes | np.ndarray, dtype: type) -> np.ndarray:
    """np.fromstring(sep=" "), raising ValueError on what is not a number on every numpy (older ones warn)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        try:
            return np.fromstring(text, dtype, sep=" ")
        except DeprecationWarning as e:
            raise ValueError(str(e)) from None


def _cut(token: bytes | str, limit: int = 40) -> str:
    """A file's word for a message, cut short: a 50 MB word must not make a 50 MB message."""
    text = token.decode("utf-8", "replace") if isinstance(token, bytes) else token
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _show(token: bytes | str) -> str:
    return repr(_cut(token))


def _short_face_error(src: _Source, line: int, got: int) -> ObjError:
    return src.error(line, f"f: a face needs at least 3 corners, got {got}")


class _Faces:
    """The `f` lines as corners: (C, 3) raw OBJ indices (v, vt, vn) with a presence mask.

    Works on the separators (blanks and `/`) only, a few per corner: the bytes between two are
    a field, a field after a blank opens a corner, its slot (v, vt, vn) is the number of `/`
    since. Every byte is checked against the corner grammar (`_CORNER`), so np.fromstring
    reads exactly one integer per field; a bad line is re-read to name its bad corner.
    """

    def __init__(self, src: _Source) -> None:
        block = src.block(_F)
        self.src, self.block, self.lines = src, block, block.lines
        self.count = len(block.lines)
        if self.count == 0:
            return
        a = block.arr
        words = np.count_nonzero((a[:-1] == _SP) & (a[1:] != _SP) & (a[1:] != _NL))  # corners, if well formed
        if words - 2 * self.count > OBJ_MAX_TRIANGLES:
            raise ObjError(
                f"{src.name}: the faces make {words - 2 * self.count} triangles, "
                f"over the limit of {OBJ_MAX_TRIANGLES} for a mesh"
            )
        suspects = []  # face lines (indices into lines) that break the grammar
        if block.data.translate(None, _CORNER_BYTES):
            suspects.append(block.line_of(np.flatnonzero(~np.isin(a, np.frombuffer(_CORNER_BYTES, np.uint8)))))
        if b"+" in block.data or b"-" in block.data:  # a sign opens a field and precedes a digit
            signs = np.flatnonzero((a == _PLUS) | (a == _MINUS))
            opens = (a[signs - 1] == _SP) | (a[signs - 1] == _SLASH)
            suspects.append(block.line_of(signs[~(opens & ((a[signs + 1] - _ZERO) < 10))]))
        sep = np.flatnonzero((a == _SP) | (a == _NL) | (a == _SLASH))  # a[0] blank, a[-1] newline
        slash = a[sep] == _SLASH
        field = np.flatnonzero(np.diff(sep) > 1)  # field k: bytes sep[field[k]] + 1 .. sep[field[k] + 1]
        slashes = np.cumsum(slash)
        since = slashes - np.maximum.accumulate(np.where(slash, 0, slashes))  # `/` since the last blank
        slot = since[field]
        opening = slot == 0
        self.cstart = sep[field[opening]] + 1
        self.counts = np.bincount(block.line_of(self.cstart), minlength=self.count)
        suspects.append(np.flatnonzero(self.counts < 3))
        no_vertex = slash[1:] & ~slash[:-1] & (np.diff(sep) == 1)  # a blank then a `/`
        suspects.append(block.line_of(sep[np.flatnonzero(no_vertex | (since[1:] > 2))]))  # v/vt/vn at most
        self._raise_first(suspects)
        flat = (np.cumsum(opening) - 1) * 3 + slot
        self.raw = np.zeros(3 * len(self.cstart), np.int64)
        self.raw[flat] = _fromstring(bytes(block.data).translate(_SLASH_TO_SPACE), np.int64)
        self.present = np.zeros(3 * len(self.cstart), bool)
        self.present[flat] = True
        self.raw, self.present = self.raw.reshape(-1, 3), self.present.reshape(-1, 3)

    def _raise_first(self, suspects: list[np.ndarray]) -> None:
        """ObjError for the first of the suspect face lines, if any: too few corners or a bad corner."""
        first = min((int(s.min()) for s in suspects if len(s)), default=None)
        if first is None:
            return
        line, corners = int(self.lines[first]), self.block.text(first).split()
        if len(corners) < 3:
            raise _short_face_error(self.src, line, len(corners))
        bad = next(c for c in corners if not _CORNER.fullmatch(c))
        raise self.src.error(line, f"f: bad corner {_show(bad)} (expected v, v/vt, v//vn or v/vt/vn, integer indices)")

    def drop_missing(self, column: int, kind: int) -> str | None:
        """Forget the corners' vt or vn fields (column 1 or 2) when the file has no `vt` or `vn` at all,
        as the peers do; a note saying so, or None when there was nothing to forget."""
        if self.count == 0 or not self.present[:, column].any() or (self.src.kind == kind).any():
            return None
        line = int(self.lines[self.block.line_of(self.cstart[np.argmax(self.present[:, column])])])
        self.present[:, column] = False
        return (
            f"{self.src.name}:{self.src.lineno(line)}: f: corners name {_NAMES[column]}s but the file has no "
            f"'{_KEYWORDS[kind]}': loaded without them"
        )

    def _corner_text(self, c: int) -> bytes:
        return _TOKEN.match(self.block.data, self.cstart[c])[0]

    def indices(self, column: int, kind: int) -> np.ndarray | None:
        """Zero-based indices of one field (v, vt, vn) per corner, -1 where absent; None if never present.

        Raises ObjError at the first corner whose index is 0 or out of range.
        """
        if self.count == 0 or not self.present[:, column].any():
            return None
        raw, present = self.raw[:, column], self.present[:, column]
        defined = np.flatnonzero(self.src.kind == kind)
        total = len(defined)
        before = np.zeros(len(raw), np.int64)
        if (raw < 0).any():
            before = np.repeat(np.searchsorted(defined, self.lines), self.counts)
        index = np.where(raw > 0, raw - 1, before + raw)
        bad = present & ((raw == 0) | (index < 0) | (index >= total))
        if bad.any():
            self._raise_range(int(np.argmax(bad)), column, kind, defined)
        return np.where(present, index, -1)

    def _raise_range(self, c: int, column: int, kind: int, defined: np.ndarray) -> None:
        """ObjError for corner c's index out of range; from its text, as numbers past int64 saturate."""
        corner = self._corner_text(c)
        value = corner.split(b"/")[column]
        keyword = _KEYWORDS[kind]
        line = int(self.lines[self.block.line_of(self.cstart[c])])
        if not value.strip(b"+-0"):
            reason = "OBJ indices start at 1"
        elif value.startswith(b"-"):
            reason = f"only {int(np.searchsorted(defined, line))} '{keyword}' precede this line"
        else:
            reason = f"the file has {len(defined)} '{keyword}'"
        raise self.src.error(
            line, f"f: {_NAMES[column]} index {_cut(value)} in corner {_show(corner)} is out of range: {reason}"
        )


class _State:
    """What the rare statements set for the faces after them: smoothing group, material; and the libraries."""

    def __init__(self, src: _Source) -> None:
        errors = []
        for read in (self._read_smoothing, self._read_statements):
            try:
                read(src)
            except ObjError as e:
                errors.append(e)
        if errors:
            raise min(errors, key=lambda e: e.line)

    def _read_smoothing(self, src: _Source) -> None:
        self._smooth_lines, self._group = _smoothing(src)

    def _read_statements(self, src: _Source) -> None:
        material_lines: list[int] = []
        self.materials: list[bytes] = []
        self.libraries: dict[bytes, int] = {}  # each `mtllib` text once, with its first line
        for i, keyword, rest in src.statements(_STATE_KEYWORDS):
            if keyword == b"s":  # `s` alone: those with a word are parsed by _smoothing
                raise _smoothing_error(src, i, rest)
            if keyword == b"usemtl":  # a nameless one (Blender 2.61, Rhino) names the material ""
                material_lines.append(i)
                self.materials.append(rest)
            elif keyword == b"mtllib":
                if not rest:
                    raise src.error(i, "mtllib: no file name")
                self.libraries.setdefault(rest, i)
            elif keyword in (b"v", b"vt", b"vn"):
                raise _arity_error(src, i, {b"v": _V, b"vt": _VT, b"vn": _VN}[keyword], 0)
            elif keyword == b"f":
                raise _short_face_error(src, i, 0)
        self._material_lines = np.array(material_lines, np.int64)

    @property
    def has_smoothing(self) -> bool:
        """Whether the file has any `s` statement."""
        return len(self._smooth_lines) > 0

    def smoothing(self, face_lines: np.ndarray) -> np.ndarray:
        """Per face, a dense smoothing group id: 0 flat, 1.. smooth."""
        last = np.searchsorted(self._smooth_lines, face_lines, "right") - 1
        return np.r_[0, self._group][last + 1]

    def used_materials(self, face_lines: np.ndarray) -> list[bytes]:
        """The material names faces use, in the order of their first face."""
        last = np.searchsorted(self._material_lines, face_lines, "right") - 1
        used, first = np.unique(last[last >= 0], return_index=True)
        names = [self.materials[u] for u in used[np.argsort(first)].tolist()]
        return list(dict.fromkeys(names))


#: The statements `_State` reads; `v`, `vt`, `vn` and `f` here are those without numbers or corners.
_STATE_KEYWORDS = (b"s", b"usemtl", b"mtllib", b"v", b"vt", b"vn", b"f")


def _smoothing(src: _Source) -> tuple[np.ndarray, np.ndarray]:
    """Line index and dense group id (0 flat, 1.. one per group number) of each `s` statement.

    Read as a block, as exporters may switch smoothing at every face: the words are split in
    one call and each distinct one parsed once. Any integer is a group, however large.
    """
    block = src.block(_S)
    a = block.arr
    starts = _runs((a != _SP) & (a != _NL))[0]
    words = np.diff(np.r_[np.searchsorted(starts, block.offsets), len(starts)])
    if (words != 1).any():  # no word or several: not a group
        j = int(np.argmax(words != 1))
        raise _smoothing_error(src, int(block.lines[j]), block.text(j))
    texts = bytes(block.data).split()
    groups: dict[int, int] = {}  # group number -> dense id
    ids: dict[bytes, int] = {}  # word -> dense id
    for text in dict.fromkeys(texts):
        try:
            if text != b"off" and not _GROUP.fullmatch(text):  # int() alone would take "1_0"
                raise ValueError
            number = 0 if text == b"off" else int(text)  # ValueError past 4300 digits
        except ValueError:
            raise _smoothing_error(src, int(block.lines[texts.index(text)]), text) from None
        ids[text] = groups.setdefault(number, len(groups) + 1) if number else 0
    return block.lines, np.fromiter(map(ids.__getitem__, texts), np.int64, len(texts))


def _smoothing_error(src: _Source, line: int, rest: bytes) -> ObjError:
    return src.error(line, f"s: expected a group number or 'off', got {_show(rest)}")


def _repair_normals(src: _Source, normals: np.ndarray, cn: np.ndarray, notes: list[str]) -> np.ndarray:
    """Corner normal indices with those naming a zero or non-finite `vn` dropped (-1)."""
    broken = ~np.isfinite(normals).all(axis=1) | ~(normals != 0).any(axis=1)
    hit = cn >= 0
    hit[hit] = broken[cn[hit]]
    if hit.any():
        line = src.lineno(int(np.flatnonzero(src.kind == _VN)[cn[np.argmax(hit)]]))
        notes.append(
            f"{src.name}:{line}: vn is zero or not finite: {int(hit.sum())} corner(s) naming such "
            "normals get one computed from the geometry"
        )
        cn = np.where(hit, -1, cn)
    return cn


def assemble(positions, texcoords, normals, counts: np.ndarray, cv, ct, cn, smoothing: np.ndarray | None):
    """Mesh arrays: one vertex per distinct (v, vt, normal source) corner, fan triangles; shared by
    every loader (lighting.io.polygons).

    Polygons of `counts` corners each; per corner, `cv` its position, `ct` its uv (-1 none, or `ct`
    None) and `cn` its normal (-1: computed; or `cn` None) in `positions`, `texcoords`, `normals`.
    `smoothing` is each face's group for corners without `vn` (0 flat, 1.. smooth around each
    position), or None for smooth split at the crease angle.
    """
    corners, n_faces, n_vn = len(cv), len(counts), len(normals)
    face = np.repeat(np.arange(n_faces), counts)
    ct = np.full(corners, -1) if ct is None else ct
    cn = np.full(corners, -1) if cn is None else cn
    tri, tri_face = _fan(counts)
    face_normals = None if (cn >= 0).all() else _face_normals(positions, cv, tri, tri_face, n_faces)
    # a corner's normal comes from its vn, else from its face (group 0, flat) or from the corners
    # of its smooth vertex (group 1..): its (smoothing group, position) or its crease-angle cluster
    if face_normals is None:
        group = np.zeros(corners, np.int64)
    elif smoothing is None:
        group = 1 + crease_clusters(cv, counts, face_normals, CREASE_DEGREES)
    else:
        group = smoothing[face]
        grouped = group > 0
        if grouped.any():
            around = group[grouped] * len(positions) + cv[grouped]
            around -= around.min()
            if around.max() >= len(around):  # sparse ids (many groups): rank them
                around = _dedupe(around)[1]
            group[grouped] = 1 + around
    source = np.where(cn >= 0, cn, np.where(group == 0, n_vn + face, n_vn + n_faces + group))
    sizes = [len(positions), len(texcoords) + 1, n_vn + n_faces + int(group.max()) + 1]
    first, inverse = _dedupe(_combine([cv, ct + 1, source], sizes))

    vertex_normals = np.zeros((len(first), 3))
    given = cn[first] >= 0
    vertex_normals[given] = normals[cn[first[given]]]
    if not given.all():
        flat = ~given & (group[first] == 0)
        vertex_normals[flat] = face_normals[:, face[first[flat]]].T
        smooth = ~given & (group[first] > 0)
        if smooth.any():  # sum the face normals of the corners of each smooth vertex
            grouped = np.flatnonzero(group > 0)
            weights = face_normals[:, face[grouped]]
            around = np.stack([np.bincount(group[grouped], weights=weights[k]) for k in range(3)], axis=1)
            vertex_normals[smooth] = around[group[first[smooth]]]
        vertex_normals[~given & ~(vertex_normals != 0).any(axis=1)] = (0.0, 0.0, 1.0)

    uvs = None
    if (ct >= 0).any():
        uvs = np.where((ct[first] >= 0)[:, None], texcoords[ct[first], :2], 0.0)
    return positions[cv[first]], vertex_normals, inverse[tri], uvs


def _fan(counts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(T, 3) corner indices fanning each polygon from its first corner, and each triangle's face."""
    n = counts - 2
    tri_face = np.repeat(np.arange(len(counts)), n)
    j = np.arange(len(tri_face)) - np.repeat(np.cumsum(n) - n, n) + 1
    base = (np.cumsum(counts) - counts)[tri_face]
    return np.stack([base, base + j, base + j + 1], axis=1), tri_face


def _face_normals(positions, cv, tri, tri_face, n_faces) -> np.ndarray:
    """(3, F) polygon normals (rows x, y, z), twice the area long in units of a power of two (no overflow)."""
    scale = np.frexp(np.max(np.abs(positions)))[1]
    q = np.ldexp(np.ascontiguousarray(positions.T), -scale)  # exact; every coordinate now under 1
    a, b, c = (cv[tri[:, k]] for k in range(3))
    ux, uy, uz = (q[k, b] - q[k, a] for k in range(3))
    wx, wy, wz = (q[k, c] - q[k, a] for k in range(3))
    cross = np.stack([uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx])
    if len(tri) == n_faces:
        return cross
    return np.stack([np.bincount(tri_face, weights=cross[k], minlength=n_faces) for k in range(3)])


def _dedupe(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, inverse) of the distinct keys, in key order: one row holding each key, each row's rank.

    np.unique's return_index needs a stable sort; any row of a key will do here, and the
    default sort is about three times faster.
    """
    order = np.argsort(key)
    ordered = key[order]
    new = np.r_[True, ordered[1:] != ordered[:-1]]
    inverse = np.empty(len(key), np.int64)
    inverse[order] = np.cumsum(new) - 1
    return order[new], inverse


def _combine(columns: list[np.ndarray], sizes: list[int]) -> np.ndarray:
    """One int64 key per row of non-negative columns (column k below sizes[k]), equal iff rows are equal.

    Mixed radix; when the product would pass int64, the key so far is first replaced by its rank.
    """
    key, size = columns[0].astype(np.int64), sizes[0]
    for column, n in zip(columns[1:], sizes[1:], strict=True):
        if size * n >= 2**63:
            key = _dedupe(key)[1]
            size = int(key.max()) + 1
        key, size = key * n + column, size * n
    return key


def _texture(src: _Source, state: _State, faces: _Faces, has_uvs: bool, notes: list[str]) -> str | None:
    """The texture of the first material faces use that has a `map_Kd`, or None."""
    if not state.libraries:
        return None
    textures: dict[bytes, str] = {}
    for where, name, library in _libraries(src, state, notes):
        try:
            data = read_file(library, MAX_MTL_BYTES, "a material library")
        except ValueError as e:
            notes.append(f"{where}: material library {_show(name)} cannot be read ({e}): no texture from it")
            continue
        for material, texture in _read_mtl(_Source(str(library), data)).items():
            textures.setdefault(material, texture)
    used = [(m, textures[m]) for m in state.used_materials(faces.lines) if m in textures]
    if not used:
        return None
    if len({t for _, t in used}) > 1:
        notes.append(
            f"{src.name}: {len(used)} materials with textures; only the first, "
            f"{_show(used[0][0])}, is drawn (one texture per mesh)"
        )
    if not has_uvs:
        notes.append(f"{src.name}: material {_show(used[0][0])} has a texture but no face has uvs: no texture")
        return None
    return used[0][1]


def _libraries(src: _Source, state: _State, notes: list[str]) -> Iterator[tuple[str, str, Path]]:
    """(file:line, name, path) of each distinct library the `mtllib` lines name, at most MAX_LIBRARIES.

    Distinct by normalised path: a library named again (even as `./m.mtl`) is read once.
    """
    directory = Path(src.name).parent
    seen: set[str] = set()
    for rest, line in state.libraries.items():  # the first line naming each text
        where = f"{src.name}:{src.lineno(line)}"
        names, more = _library_names(directory, rest)
        if more:
            notes.append(f"{where}: mtllib names over {MAX_LIBRARIES} files: the rest are not read")
        for name in names:
            path = directory / name
            if os.path.normpath(path) in seen:
                continue
            if len(seen) == MAX_LIBRARIES:
                notes.append(f"{where}: over {MAX_LIBRARIES} material libraries: the rest are not read")
                return
            seen.add(os.path.normpath(path))
            yield where, name, path


def _library_names(directory: Path, rest: bytes) -> tuple[list[str], bool]:
    """The file names a `mtllib` line gives: the whole rest if such a file exists, else each word;
    at most MAX_LIBRARIES of them, and whether there were more."""
    whole = _file_name(rest)
    if b" " not in rest or os.path.isfile(directory / whole):  # False, not OSError, for a name too long
        return [whole], False
    words = [m[0] for m in itertools.islice(_WORD.finditer(rest), MAX_LIBRARIES + 1)]
    return [_file_name(word) for word in words[:MAX_LIBRARIES]], len(words) > MAX_LIBRARIES


#: A word of a file name list: a backslash before a space escapes it (`my\\ file.mtl` is one name).
_WORD = re.compile(rb"(?:\\ |[^ ])+")
_BACKSLASH = re.compile(rb"\\( ?)")


def _file_name(raw: bytes) -> str:
    """A file name as written in OBJ/MTL: `\\ ` an escaped space, any other `\\` a Windows separator."""
    return os.fsdecode(_BACKSLASH.sub(lambda m: m[1] or b"/", raw))


#: Texture options and how many words each takes with its arguments (-o, -s, -t: one to three numbers);
#: -colorspace is tinyobjloader's and -type that of reflection maps.
_MAP_OPTIONS = {b"-blendu": 2, b"-blendv": 2, b"-boost": 2, b"-cc": 2, b"-clamp": 2, b"-bm": 2, b"-colorspace": 2}
_MAP_OPTIONS |= {b"-imfchan": 2, b"-texres": 2, b"-type": 2, b"-mm": 3, b"-o": 4, b"-s": 4, b"-t": 4}
_MAP_VECTORS = (b"-o", b"-s", b"-t")


def _read_mtl(src: _Source) -> dict[bytes, str]:
    """Material name -> its `map_Kd` path (relative to the MTL file's directory)."""
    textures: dict[bytes, str] = {}
    material = None
    for i, keyword, rest in src.statements((b"newmtl", b"map_kd"), fold_case=True):
        if keyword == b"newmtl":  # nameless: the material "" that a nameless usemtl uses
            material = rest
        elif keyword == b"map_kd":
            if material is None:
                raise src.error(i, "map_Kd before any newmtl")
            words = _WORD.findall(rest)
            start = 0  # the first word after the options
            while start < len(words) and words[start] in _MAP_OPTIONS:
                take = _MAP_OPTIONS[words[start]]
                if words[start] in _MAP_VECTORS:  # one to three numbers
                    take = 2
                    while take < 4 and start + take < len(words) and _number(words[start + take]) is not None:
                        take += 1
                start += take
            if start >= len(words):
                raise src.error(i, "map_Kd: no file name")
            textures.setdefault(material, str(Path(src.name).parent / _file_name(b" ".join(words[start:]))))
    return textures
