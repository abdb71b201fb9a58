"""Fuzzed OBJ/MTL loading: every input ends in a valid Mesh or in one ObjError naming its file and line.

Three generators (mutations of the real fixtures, files written from the OBJ/MTL grammar with
hostile numbers and indices, raw bytes), then the limits (file size, devices and pipes, triangle
count, material libraries) and one regression test per crash the fuzzing found.
Hypothesis runs derandomized without a database: CI sees the same examples every time.
"""

from __future__ import annotations

import math
import os
import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lighting import Mesh, ObjError, load_obj
from lighting.io import obj
from lighting.io.obj import ObjWarning
from tests.builders import DEFAULT_SCENE, ROOT
from tests.strategies import FUZZ
from tests.test_properties import assert_valid_mesh

CUBE = ROOT / "tests" / "data" / "obj" / "own" / "cube.obj"
SCENE = DEFAULT_SCENE
TRIANGLE = b"v 0 0 0\nv 1 0 0\nv 0 1 0\n"


def line_count(data: bytes) -> int:
    return data.replace(b"\r\n", b"\n").replace(b"\r", b"\n").rstrip(b"\n").count(b"\n") + 1


def outcome(path: Path, files: dict[Path, bytes] | None = None) -> Mesh | ObjError:
    """load_obj(path), which must give a valid Mesh or one ObjError naming one of `files` (path -> bytes,
    default the OBJ alone) and, when it has a line, a line of that file; any other exception fails.

    Every warning but ObjWarning is an error here: a numpy overflow or invalid-value warning on the
    way means a NaN or inf was made somewhere.
    """
    files = files or {path: path.read_bytes()}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", ObjWarning)
        try:
            mesh = load_obj(path)
        except ObjError as e:
            message = str(e)
            assert "\n" not in message and len(message) < 500, message  # one short line
            named = [p for p in files if message.startswith(f"{p}:")]
            assert named, message
            if e.line is not None:
                assert message.startswith(f"{named[0]}:{e.line}: "), message
                assert 1 <= e.line <= line_count(files[named[0]]), message
            return e
    assert_valid_mesh(mesh)
    return mesh


# --- mutations of the real files -----------------------------------------------------------------

TOKENS = [
    *(b"nan", b"-inf", b"inf", b"1e39", b"-1e39", b"1e309", b"1e-320", b"-0", b"0", b"0x10", b"1.", b".5e-3"),
    *(b"99999999999999999999", b"-9223372036854775809", b"18446744073709551617", b"2147483648"),
    *(b"/", b"//", b"///", b"1/", b"-1/-1/-1", b"+3", b"--1", b"3-", b"1//1"),
    *(b"\\", b"\\\n", b"#", b" #", b"\r", b"\r\n", b"\t", b"\x00", b"\xff\xfe", b"\xc3\xa9", b"\x0b", b"\x0c"),
    *(b"f", b"v", b"vt", b"vn", b"s", b"s off", b"s 0", b"g", b"o", b"usemtl", b"mtllib", b"off"),
    *(b"newmtl", b"map_Kd", b"-s", b"-o 1", b"-blendu", b"mtllib cube.mtl", b"mtllib /dev/zero", b"mtllib ."),
    *(b" ", b"\n", b"\n\n", b"f 1 2 3", b"f -1 -2 -3", b"f 1/1/1 2/2/2 3/3/3"),
]
KINDS = ("flip", "set", "insert", "delete", "truncate", "drop_line", "dup_line", "swap_lines", "cut_line", "token")
mutation = st.tuples(
    st.sampled_from(KINDS), st.integers(0, 2**31), st.one_of(st.sampled_from(TOKENS), st.binary(min_size=1, max_size=8))
)


def mutate(data: bytes, mutations: list[tuple[str, int, bytes]]) -> bytes:
    """Apply byte and line edits; positions are taken modulo the current length."""
    out = bytearray(data)
    for kind, n, payload in mutations:
        lines = out.splitlines(keepends=True) or [b""]
        pos, line = n % (len(out) + 1), n % len(lines)
        if kind == "flip" and out:
            out[pos % len(out)] ^= 1 << (n % 8)
        elif kind == "set" and out:
            out[pos % len(out)] = payload[0]
        elif kind == "insert":
            out[pos:pos] = payload
        elif kind == "delete":
            del out[pos : pos + 1 + n % 16]
        elif kind == "truncate":
            del out[pos:]
        elif kind in ("drop_line", "dup_line", "swap_lines", "cut_line", "token"):
            if kind == "drop_line":
                del lines[line]
            elif kind == "dup_line":
                lines.insert(line, lines[line])
            elif kind == "swap_lines":
                other = (n // 7) % len(lines)
                lines[line], lines[other] = lines[other], lines[line]
            elif kind == "cut_line":
                lines[line] = lines[line][: n % (len(lines[line]) + 1)]
            else:  # a token between two words of a line
                words = lines[line].split(b" ")
                words.insert(n % (len(words) + 1), payload)
                lines[line] = b" ".join(words)
            out = bytearray(b"".join(lines))
    return bytes(out)


@pytest.fixture(scope="module")
def cube_dir(tmp_path_factory) -> Path:
    """A copy of the cube fixture (OBJ + MTL) that tests may overwrite."""
    directory = tmp_path_factory.mktemp("cube")
    for name in ("cube.obj", "cube.mtl"):
        shutil.copy(CUBE.parent / name, directory / name)
    return directory


@settings(FUZZ, max_examples=300)
@given(st.lists(mutation, min_size=1, max_size=6))
def test_mutated_cube_loads_or_fails_cleanly(cube_dir, mutations):
    path = cube_dir / "cube.obj"
    path.write_bytes(mutate(CUBE.read_bytes(), mutations))
    outcome(path, {path: path.read_bytes(), cube_dir / "cube.mtl": (cube_dir / "cube.mtl").read_bytes()})


@settings(FUZZ, max_examples=200)
@given(st.lists(mutation, min_size=1, max_size=6))
def test_mutated_mtl_loads_or_fails_cleanly(cube_dir, mutations):
    path, mtl = cube_dir / "cube.obj", cube_dir / "cube.mtl"
    path.write_bytes(CUBE.read_bytes())
    mtl.write_bytes(mutate((CUBE.parent / "cube.mtl").read_bytes(), mutations))
    result = outcome(path, {path: path.read_bytes(), mtl: mtl.read_bytes()})
    if isinstance(result, Mesh):  # the geometry does not depend on the material library
        assert (result.vertex_count, result.triangle_count) == (24, 12)


@settings(FUZZ, max_examples=60)
@given(st.lists(mutation, min_size=1, max_size=4))
def test_mutated_scene_loads_or_fails_cleanly(tmp_path_factory, mutations):
    path = tmp_path_factory.mktemp("scene") / "scene.obj"
    path.write_bytes(mutate(SCENE.read_bytes(), mutations))
    outcome(path)


# --- files from the grammar ----------------------------------------------------------------------

finite = st.one_of(
    st.integers(-3, 3).map(lambda i: str(i).encode()),
    st.floats(-10, 10).map(lambda x: repr(x).encode()),
    st.floats(allow_nan=False, allow_infinity=False).map(lambda x: repr(x).encode()),  # 1e308, 5e-324, -0.0
    st.sampled_from([b"1e39", b"-1e39", b"1e-320", b"+1", b"1.", b".5", b"-.5E-3", b"1e6", b"1000000.01"]),
)
hostile_number = st.sampled_from([b"nan", b"-inf", b"1e309", b"0x1p3", b"1,5", b"e3", b"1.5.2", b"--1", b""])
index = st.one_of(
    st.integers(-6, 8),
    st.sampled_from([2**31, -(2**31) - 1, 2**63, -(2**63) - 1, 2**64 + 1, 10**30]),
).map(lambda i: str(i).encode())
corner = st.one_of(
    index,
    st.tuples(index, index).map(b"/".join),
    st.tuples(index, index).map(lambda t: t[0] + b"//" + t[1]),
    st.tuples(index, index, index).map(b"/".join),
)
hostile = st.one_of(
    st.tuples(st.sampled_from([b"v ", b"vt ", b"vn "]), st.lists(st.one_of(finite, hostile_number), max_size=5)).map(
        lambda t: t[0] + b" ".join(t[1])
    ),
    st.lists(corner, min_size=0, max_size=7).map(lambda cs: b"f " + b" ".join(cs)),
    st.sampled_from([b"s", b"s x", b"s 1 2", b"s 99999999999999999999", b"s -3", b"usemtl", b"mtllib"]),
    st.sampled_from([b"mtllib none.mtl", b"mtllib m.mtl m.mtl", b"f", b"v", b"vt", b"vn", b"\\", b"\x00", b"\xff"]),
)
harmless = st.sampled_from(
    [b"s off", b"s 0", b"s 1", b"s 2", b"usemtl crate", b"usemtl other", b"mtllib m.mtl", b"o thing", b"g", b"# c", b""]
)
line_end = st.sampled_from([b"\n", b"\n", b"\r\n", b"\r", b" \\\n", b" # note\n", b"\t\n"])
mtl_statement = st.one_of(
    st.sampled_from([b"newmtl crate", b"newmtl other", b"newmtl", b"Kd 1 1 1", b"NEWMTL crate", b"# c", b""]),
    st.lists(st.sampled_from([b"-s", b"-o", b"1", b"2", b"-blendu", b"on", b"-mm", b"t.png", b"-bm"]), max_size=6).map(
        lambda ws: b"map_Kd " + b" ".join(ws)
    ),
)


@st.composite
def obj_lines(draw) -> list[bytes]:
    """A valid OBJ (extreme but finite numbers, every corner form, indices in range, absolute or
    relative), then, most of the time, a few hostile statements put anywhere in it."""
    n = draw(st.integers(3, 7))
    lines = [b"v " + b" ".join(draw(st.lists(finite, min_size=3, max_size=4))) for _ in range(n)]
    lines += [b"vt " + b" ".join(draw(st.lists(finite, min_size=1, max_size=3))) for _ in range(2)]
    lines += [b"vn " + b" ".join(draw(st.lists(finite, min_size=3, max_size=3))) for _ in range(2)]
    form = draw(st.sampled_from([b"%d", b"%d/%d", b"%d//%d", b"%d/%d/%d", b"%d/%d/"]))
    for _ in range(draw(st.integers(1, 4))):
        relative = draw(st.booleans())
        corners = []
        for _ in range(draw(st.integers(3, 6))):
            v, other = draw(st.integers(1, n)), draw(st.integers(1, 2))
            v, other = (v - n - 1, other - 3) if relative else (v, other)
            corners.append(form % (v, other, other)[: form.count(b"%")])
        lines.append(b"f " + b" ".join(corners))
    for statement in draw(st.lists(st.one_of(harmless, hostile), max_size=draw(st.sampled_from([0, 1, 3])))):
        lines.insert(draw(st.integers(0, len(lines))), statement)
    return lines


@settings(FUZZ, max_examples=300)
@given(
    obj_lines(), st.lists(line_end, min_size=1, max_size=3), st.lists(st.tuples(mtl_statement, line_end), max_size=6)
)
def test_grammar_files_load_or_fail_cleanly(tmp_path_factory, lines, ends, mtl_lines):
    directory = tmp_path_factory.mktemp("grammar")
    path, mtl = directory / "m.obj", directory / "m.mtl"
    path.write_bytes(b"".join(line + ends[k % len(ends)] for k, line in enumerate(lines)))
    mtl.write_bytes(b"".join(s + e for s, e in mtl_lines))
    outcome(path, {path: path.read_bytes(), mtl: mtl.read_bytes()})


@settings(FUZZ, max_examples=200)
@given(st.binary(max_size=2000), st.booleans())
def test_random_bytes_load_or_fail_cleanly(tmp_path_factory, junk, framed):
    """Bytes alone, or between a valid triangle and its face (so that the face parser runs)."""
    path = tmp_path_factory.mktemp("bytes") / "m.obj"
    path.write_bytes(TRIANGLE + junk + b"\nf 1 2 3\n" if framed else junk)
    outcome(path)


@settings(FUZZ, max_examples=200)
@given(st.text(alphabet="vtnfsoff0123456789 ./-+#e\n\r\\", max_size=300))
def test_obj_alphabet_soup_loads_or_fails_cleanly(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("soup") / "m.obj"
    path.write_bytes(TRIANGLE + text.encode() + b"\nf 1 2 3\n")
    outcome(path)


# --- limits --------------------------------------------------------------------------------------


def write(tmp_path: Path, data: bytes, name: str = "m.obj") -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


def test_file_over_the_size_limit_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.obj"
    with path.open("wb") as f:  # sparse: nothing is written, the size is what counts
        f.truncate(obj.MAX_OBJ_BYTES + 1)
    with pytest.raises(ObjError, match=r"huge\.obj: is 256\.0 MB, over the 256 MB limit for an OBJ file"):
        load_obj(path)


def test_mtl_over_its_size_limit_is_a_warning(tmp_path, monkeypatch):
    monkeypatch.setattr(obj, "MAX_MTL_BYTES", 20)
    write(tmp_path, b"newmtl a\nmap_Kd a.png\n# padding past twenty bytes\n", "m.mtl")
    path = write(tmp_path, b"mtllib m.mtl\n" + TRIANGLE + b"vt 0 0\nusemtl a\nf 1/1 2/1 3/1\n")
    with pytest.warns(ObjWarning, match=r"'m\.mtl' cannot be read \(is .* MB, over the .* MB limit for a material"):
        assert load_obj(path).texture is None


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX pipes")  # CI runs Linux: never skipped there
def test_devices_and_pipes_are_refused_without_waiting(tmp_path):
    fifo = tmp_path / "pipe.obj"
    os.mkfifo(fifo)  # opening it for reading the usual way would wait for a writer forever
    for path in (fifo, Path("/dev/zero")):
        with pytest.raises(ObjError, match=r": is not a regular file \(a device, pipe or socket\), not an OBJ file"):
            load_obj(path)
    for library in (b"/dev/zero", b"pipe.obj"):  # /dev/zero read to its end would fill the memory
        path = write(tmp_path, b"mtllib " + library + b"\n" + TRIANGLE + b"f 1 2 3\n")
        with pytest.warns(ObjWarning, match="cannot be read \\(is not a regular file"):
            assert load_obj(path).triangle_count == 1


def test_directory_as_material_library_is_a_warning(tmp_path):
    path = write(tmp_path, b"mtllib .\n" + TRIANGLE + b"f 1 2 3\n")
    with pytest.warns(ObjWarning, match=r"material library '\.' cannot be read \(is a directory"):
        assert load_obj(path).triangle_count == 1


def test_triangle_limit_is_checked_before_the_corners(tmp_path, monkeypatch):
    monkeypatch.setattr(obj, "OBJ_MAX_TRIANGLES", 100)
    polygon = b"".join(b"v %d %d 0\n" % (i % 2, i) for i in range(103))
    at_limit = write(tmp_path, polygon + b"f " + b" ".join(b"%d" % (i + 1) for i in range(102)) + b"\n")
    assert load_obj(at_limit).triangle_count == 100
    over = write(tmp_path, polygon + b"f " + b" ".join(b"%d" % (i + 1) for i in range(103)) + b"\n")
    with pytest.raises(ObjError, match=r"m\.obj: the faces make 101 triangles, over the limit of 100 for a mesh"):
        load_obj(over)


def test_face_with_ten_thousand_corners_is_fan_triangulated(tmp_path):
    n = 10_000
    angles = 2 * np.pi * np.arange(n) / n
    rim = "".join(f"v {math.cos(a)!r} {math.sin(a)!r} 0\n" for a in angles)
    path = write(tmp_path, (rim + "f " + " ".join(str(i + 1) for i in range(n)) + "\n").encode())
    mesh = outcome(path)
    assert mesh.triangle_count == n - 2 and mesh.vertex_count == n
    first = mesh.positions[mesh.triangles[:, 0]]
    np.testing.assert_array_equal(first, np.repeat([[1.0, 0.0, 0.0]], n - 2, axis=0))  # fanned from corner 1
    np.testing.assert_allclose(mesh.triangle_areas.sum(), n / 2 * math.sin(2 * math.pi / n), rtol=1e-12)
    np.testing.assert_allclose(mesh.normals, np.repeat([[0.0, 0.0, 1.0]], n, axis=0), atol=1e-12)


FIFTY_MB = 50 * 2**20


@pytest.mark.parametrize(
    ("name", "line", "result"),
    [
        ("comment", b"# " + b"x" * FIFTY_MB, 1),
        ("object name", b"o " + b"x" * FIFTY_MB, 1),
        ("vertex with ten million numbers", b"v " + b"0.25 " * (FIFTY_MB // 5), 1),
        ("library names", b"mtllib " + b"a " * (FIFTY_MB // 2), 1),
        ("face", b"f " + b"1 2 3 " * (FIFTY_MB // 6), f"the faces make {3 * (FIFTY_MB // 6) - 2 + 1} triangles, over"),
    ],
)
def test_a_50_mb_line_loads_or_is_refused(tmp_path, name, line, result):
    path = write(tmp_path, TRIANGLE + line + b"\nf 1 2 3\n")
    got = outcome(path)
    if isinstance(result, int):
        assert isinstance(got, Mesh) and got.triangle_count == result, got
    else:
        assert isinstance(got, ObjError) and result in str(got)


# --- material libraries: each read once, none followed --------------------------------------------


def count_library_reads(monkeypatch) -> list[Path]:
    """Patch obj.read_file to record the material libraries it is asked for."""
    reads: list[Path] = []
    real = obj.read_file

    def recording(path, limit, what):
        if what == "a material library":
            reads.append(Path(path))
        return real(path, limit, what)

    monkeypatch.setattr(obj, "read_file", recording)
    return reads


def test_a_library_named_many_times_is_read_once(tmp_path, monkeypatch):
    write(tmp_path, b"newmtl a\nmap_Kd a.png\nmtllib m.mtl\nmtllib m.obj\n", "m.mtl")  # an MTL names no file
    names = b"mtllib m.mtl\n" * 1000 + b"mtllib ./m.mtl\nmtllib m.mtl m.mtl\nmtllib sub/../m.mtl\n"
    path = write(tmp_path, names + TRIANGLE + b"vt 0 0\nusemtl a\nf 1/1 2/1 3/1\n")
    reads = count_library_reads(monkeypatch)
    assert outcome(path).texture == str(tmp_path / "a.png")
    assert reads == [tmp_path / "m.mtl"]


def test_the_obj_as_its_own_material_library_is_harmless(tmp_path):
    path = write(tmp_path, b"mtllib m.obj\n" + TRIANGLE + b"vt 0 0\nusemtl a\nf 1/1 2/1 3/1\n")
    mesh = outcome(path)
    assert mesh.triangle_count == 1 and mesh.texture is None


def test_at_most_max_libraries_are_read(tmp_path, monkeypatch):
    words = b"mtllib " + b" ".join(b"w%d" % i for i in range(500)) + b"\n"
    lines = b"".join(b"mtllib lib%d.mtl\n" % i for i in range(50))
    path = write(tmp_path, words + lines + TRIANGLE + b"f 1 2 3\n")
    reads = count_library_reads(monkeypatch)
    with pytest.warns(ObjWarning) as caught:
        assert load_obj(path).triangle_count == 1
    assert len(reads) == obj.MAX_LIBRARIES
    assert any(f"over {obj.MAX_LIBRARIES} material libraries: the rest are not read" in str(w.message) for w in caught)
    assert any(f"mtllib names over {obj.MAX_LIBRARIES} files" in str(w.message) for w in caught)


# --- regressions: the smallest input of each crash the fuzzing found ------------------------------


def test_smoothing_groups_past_int64_stay_distinct(tmp_path):
    """Was OverflowError (group numbers kept in an int64 array)."""
    quad = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 1\n"
    same = outcome(write(tmp_path, quad + b"s 99999999999999999999\nf 1 2 3\nf 1 3 4\n"))
    apart = outcome(write(tmp_path, quad + b"s 99999999999999999999\nf 1 2 3\ns 99999999999999999998\nf 1 3 4\n"))
    assert same.vertex_count == 4  # one group: shared positions share a smoothed normal
    assert apart.vertex_count == 6  # two groups: the shared edge keeps each face's normal


def test_index_of_thousands_of_digits_is_out_of_range(tmp_path):
    """Was ValueError from int() (past 4300 digits) while wording the range error."""
    for sign in (b"", b"-"):
        error = outcome(write(tmp_path, TRIANGLE + b"f 1 2 " + sign + b"9" * 5000 + b"\n"))
        assert isinstance(error, ObjError) and "is out of range" in str(error) and len(str(error)) < 300


def test_index_past_int64_never_wraps_onto_a_vertex(tmp_path):
    """np.fromstring saturates past int64; a wrap would make 2**64 + 1 mean vertex 1."""
    for huge, reason in [
        (b"18446744073709551617", "the file has 3 'v'"),
        (b"-18446744073709551615", "only 3 'v' precede this line"),
        (b"-9223372036854775809", "only 3 'v' precede this line"),  # was "only 0"
    ]:
        error = outcome(write(tmp_path, TRIANGLE + b"f 1 2 " + huge + b"\n"))
        assert isinstance(error, ObjError) and str(error).endswith(reason), error


def test_nul_byte_in_a_path(tmp_path):
    """Was ValueError (embedded null byte) from the file system."""
    with pytest.raises(ObjError, match="cannot be read: embedded null byte"):
        load_obj(tmp_path / "a\0b.obj")
    path = write(tmp_path, b"mtllib a\0b.mtl\n" + TRIANGLE + b"f 1 2 3\n")
    with pytest.warns(ObjWarning, match="cannot be read"):
        assert load_obj(path).triangle_count == 1


def test_mtllib_line_longer_than_a_file_name(tmp_path):
    """Was OSError (ENAMETOOLONG) from Path.is_file, which only hides 'not found' errors."""
    path = write(tmp_path, b"mtllib " + b"abcdefgh " * 40 + b"\n" + TRIANGLE + b"f 1 2 3\n")  # 360 bytes
    with pytest.warns(ObjWarning, match="'abcdefgh' cannot be read"):
        assert load_obj(path).triangle_count == 1


def test_map_kd_with_a_hundred_thousand_options(tmp_path):
    """Options were removed from the front of a list one by one: quadratic, minutes for this line."""
    write(tmp_path, b"newmtl a\nmap_Kd " + b"-blendu on " * 100_000 + b"-s 1 2 t.png\n", "m.mtl")
    path = write(tmp_path, b"mtllib m.mtl\n" + TRIANGLE + b"vt 0 0\nusemtl a\nf 1/1 2/1 3/1\n")
    assert outcome(path).texture == str(tmp_path / "t.png")


@pytest.mark.parametrize("bad", [b"x", b"nan", b"1e999"])
@pytest.mark.parametrize("where", [0, 100_000, 199_999])
def test_bad_number_among_many_lines_is_named_exactly(tmp_path, bad, where):
    """The line-by-line search was over the whole block (a minute for 50 MB); it is now one chunk."""
    lines = [b"v %d 0.5 0.25" % i for i in range(200_000)]
    lines[where] = b"v 1 " + bad + b" 2"
    error = outcome(write(tmp_path, b"\n".join(lines) + b"\nf 1 2 3\n"))
    reason = "bad number 'x'" if bad == b"x" else f"{bad.decode()!r} is not a finite number"
    assert str(error).endswith(f"m.obj:{where + 1}: v: {reason}"), error


def test_bad_last_number_of_a_five_million_number_line_is_named(tmp_path):
    """Bisection over the words of the line instead of one parse per word."""
    error = outcome(write(tmp_path, TRIANGLE + b"v " + b"1.5 " * 5_000_000 + b"1.5e\nf 1 2 3\n"))
    assert str(error).endswith("m.obj:4: v: bad number '1.5e'"), error


def test_many_chunks_of_vertices_parse_exactly(tmp_path):
    rng = np.random.default_rng(3)
    values = rng.normal(size=(150_000, 3)) * 10.0 ** rng.integers(-300, 300, (150_000, 1))
    text = "".join(f"v {x!r} {y!r} {z!r}\n" for x, y, z in values.tolist()) + "f 1 2 3\nf -3 -2 -1\n"
    mesh = outcome(write(tmp_path, text.encode()))
    np.testing.assert_array_equal(mesh.positions[mesh.triangles].reshape(-1, 3), values[[0, 1, 2, -3, -2, -1]])


def test_first_bad_statement_is_reported_whichever_parser_finds_it(tmp_path):
    """`s` words are read as a block, the other statements one by one: the earliest line still wins."""
    early_s = outcome(write(tmp_path, TRIANGLE + b"s x\nmtllib\nf 1 2 3\n"))
    early_mtllib = outcome(write(tmp_path, TRIANGLE + b"mtllib\ns x\nf 1 2 3\n"))
    assert str(early_s).endswith("m.obj:4: s: expected a group number or 'off', got 'x'")
    assert str(early_mtllib).endswith("m.obj:4: mtllib: no file name")


def test_long_bad_word_makes_a_short_message(tmp_path):
    error = outcome(write(tmp_path, b"v 1 2 " + b"z" * 1_000_000 + b"\n" + TRIANGLE + b"f 1 2 3\n"))
    assert str(error).endswith("m.obj:1: v: bad number 'zzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzzz...'")


def test_subnormal_normals_load_as_unit_vectors(tmp_path):
    """A `vn` of subnormal numbers, or a tiny face in a huge mesh (its cross product underflows),
    reached Mesh as a subnormal vector, whose length rounds badly: normals of length sqrt(2)."""
    given = outcome(write(tmp_path, TRIANGLE + b"vn 5e-324 5e-324 0\nf 1//1 2//1 3//1\n"))
    np.testing.assert_allclose(given.normals, np.repeat([[math.sqrt(0.5), math.sqrt(0.5), 0]], 3, 0), atol=1e-15)
    tiny = outcome(write(tmp_path, b"v 0 0 0\nv 1 1 0\nv 0 0 1e39\nv 0 0 3e175\nf 3 1 2\n"))
    np.testing.assert_allclose(tiny.normals, np.repeat([[math.sqrt(0.5), -math.sqrt(0.5), 0]], 3, 0), atol=1e-12)
