"""OBJ/MTL loading: geometry, normals, uvs, texture paths and every refusal, by value."""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from lighting import Mesh, ObjError, load_obj
from lighting.io.obj import ObjWarning, _combine

FIXTURES = Path(__file__).parent / "data" / "obj" / "own"


def write(tmp_path: Path, content: str | bytes, name: str = "m.obj") -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(content.encode() if isinstance(content, str) else content)
    return path


def load(tmp_path: Path, content: str | bytes, name: str = "m.obj") -> Mesh:
    with warnings.catch_warnings():
        warnings.simplefilter("error", ObjWarning)  # a test that expects a warning says so
        return load_obj(write(tmp_path, content, name))


def corners(mesh: Mesh) -> np.ndarray:
    """(T, 3, 3): the positions of each triangle's corners."""
    return mesh.positions[mesh.triangles]


def geometric_normals(mesh: Mesh) -> np.ndarray:
    p = corners(mesh)
    n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def rows(a: np.ndarray) -> set[tuple[float, ...]]:
    return {tuple(np.round(r, 9).tolist()) for r in a}


TRIANGLE = "v 0 0 0\nv 2 0 0\nv 0 2 0\n"


# --- the cube fixture --------------------------------------------------------------------------


def test_cube_has_24_vertices_12_triangles_and_outward_face_normals():
    mesh = load_obj(FIXTURES / "cube.obj")
    assert (mesh.vertex_count, mesh.triangle_count) == (24, 12)
    # every corner of a triangle carries that triangle's own outward normal (from the file's vn)
    geometric = geometric_normals(mesh)
    np.testing.assert_allclose(mesh.normals[mesh.triangles], np.repeat(geometric[:, None], 3, axis=1), atol=1e-12)
    assert (np.einsum("ij,ij->i", geometric, corners(mesh).mean(axis=1)) > 0).all()
    axes = np.concatenate([np.eye(3), -np.eye(3)])
    for axis in axes:  # four vertices per face direction, at the face's four corners
        on_face = np.flatnonzero((mesh.normals == axis).all(axis=1))
        assert len(on_face) == 4
        np.testing.assert_array_equal(mesh.positions[on_face] @ axis, np.ones(4))
    np.testing.assert_allclose(mesh.triangle_areas, np.full(12, 2.0))


def test_cube_uvs_follow_the_file_and_texture_is_resolved_beside_the_mtl():
    mesh = load_obj(FIXTURES / "cube.obj")
    assert mesh.texture == str(FIXTURES / "textures" / "crate.png")
    # face 2 (+z): corners 5/1 6/2 7/3 8/4 -> (-1,-1,1) at uv (0,0), (1,1,1) at uv (1,1)
    top = np.flatnonzero((mesh.normals == (0, 0, 1)).all(axis=1))
    uv_at = {tuple(mesh.positions[i].tolist()): tuple(mesh.uvs[i].tolist()) for i in top}
    assert uv_at == {(-1, -1, 1): (0, 0), (1, -1, 1): (1, 0), (1, 1, 1): (1, 1), (-1, 1, 1): (0, 1)}


def test_cube_without_normals_is_flat_and_still_24_vertices(tmp_path):
    text = (FIXTURES / "cube.obj").read_text().replace("mtllib cube.mtl\n", "")
    text = re.sub(r"^vn .*\n", "", text, flags=re.MULTILINE)
    text = re.sub(r"(\d+/\d+)/\d+", r"\1", text)  # corners v/vt/vn -> v/vt
    mesh = load(tmp_path, text)
    assert (mesh.vertex_count, mesh.triangle_count) == (24, 12)
    np.testing.assert_allclose(mesh.normals[mesh.triangles], np.repeat(geometric_normals(mesh)[:, None], 3, 1))
    assert (np.abs(mesh.normals).max(axis=1) == 1).all()  # axis-aligned, exactly


# --- corner forms, indices, polygons -----------------------------------------------------------


@pytest.mark.parametrize(
    ("face", "has_uvs", "has_vn"),
    [
        ("f 1 2 3", False, False),
        ("f 1/1 2/2 3/3", True, False),
        ("f 1//1 2//1 3//1", False, True),
        ("f 1/1/1 2/2/1 3/3/1", True, True),
    ],
)
def test_every_index_form(tmp_path, face, has_uvs, has_vn):
    mesh = load(tmp_path, TRIANGLE + "vt 0 0\nvt 1 0\nvt 0 1\nvn 1 0 1\n" + face + "\n")
    assert (mesh.vertex_count, mesh.triangle_count) == (3, 1)
    np.testing.assert_array_equal(corners(mesh)[0], [[0, 0, 0], [2, 0, 0], [0, 2, 0]])
    # a given vn is used (normalised), not the geometry's (0, 0, 1)
    expected = (math.sqrt(0.5), 0, math.sqrt(0.5)) if has_vn else (0, 0, 1)
    np.testing.assert_allclose(mesh.normals[mesh.triangles[0]], [expected] * 3, atol=1e-15)
    if has_uvs:
        np.testing.assert_array_equal(mesh.uvs[mesh.triangles[0]], [[0, 0], [1, 0], [0, 1]])
    else:
        assert mesh.uvs is None


def test_negative_indices_count_back_from_the_face_line(tmp_path):
    text = (
        TRIANGLE
        + "vt 0.5 0.5\nf -3/-1 -2/-1 -1/-1\n"
        + "v 0 0 5\nv 3 0 5\nv 0 3 5\nvt 0.25 0.75\nf -3/-1 -2/-1 -1/-1\n"
    )
    mesh = load(tmp_path, text)
    np.testing.assert_array_equal(corners(mesh), [[[0, 0, 0], [2, 0, 0], [0, 2, 0]], [[0, 0, 5], [3, 0, 5], [0, 3, 5]]])
    np.testing.assert_array_equal(mesh.uvs[mesh.triangles[:, 0]], [[0.5, 0.5], [0.25, 0.75]])


def test_positive_index_may_name_a_later_vertex(tmp_path):
    mesh = load(tmp_path, "v 0 0 0\nv 1 0 0\nf 1 2 3\nv 0 1 0\n")
    np.testing.assert_array_equal(corners(mesh)[0], [[0, 0, 0], [1, 0, 0], [0, 1, 0]])


def test_quad_and_hexagon_are_fan_triangulated_with_their_areas(tmp_path):
    angles = np.arange(6) * np.pi / 3
    hexagon = "".join(f"v {math.cos(a)!r} {math.sin(a)!r} 1\n" for a in angles)
    mesh = load(tmp_path, "v 0 0 0\nv 3 0 0\nv 3 2 0\nv 0 2 0\nf 1 2 3 4\n" + hexagon + "f 5 6 7 8 9 10\n")
    assert mesh.triangle_count == 2 + 4
    np.testing.assert_allclose(mesh.triangle_areas[:2].sum(), 6.0)
    np.testing.assert_allclose(mesh.triangle_areas[2:].sum(), 3 * math.sqrt(3) / 2)
    assert (mesh.triangle_areas > 0).all()
    first = corners(mesh)[2:, 0]  # the fan starts at the polygon's first corner
    np.testing.assert_array_equal(first, np.repeat([[1.0, 0.0, 1.0]], 4, axis=0))
    # one flat polygon: one vertex per corner, all with the polygon's normal
    assert mesh.vertex_count == 4 + 6
    np.testing.assert_allclose(mesh.normals, np.repeat([[0, 0, 1.0]], 10, axis=0), atol=1e-15)


def test_mixed_polygon_sizes_in_one_file(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nf 1 2 3 4\nf 2 5 3\nf 1 2 3 4\n"
    mesh = load(tmp_path, text)
    assert mesh.triangle_count == 5
    np.testing.assert_allclose(mesh.triangle_areas.sum(), 1 + 0.5 + 1)


def test_identical_corners_share_a_vertex_and_different_normals_split_it(tmp_path):
    quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvn 0 1 1\n"
    shared = load(tmp_path, quad + "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n")
    assert shared.vertex_count == 4
    split = load(tmp_path, quad + "f 1//1 2//1 3//1\nf 1//2 3//2 4//2\n")
    assert split.vertex_count == 6
    assert rows(split.positions) == rows(shared.positions)


def test_corners_without_vt_among_others_get_uv_zero(tmp_path):
    mesh = load(tmp_path, TRIANGLE + "vt 0.5 0.25\nf 1/1 2/1 3\n")
    np.testing.assert_array_equal(mesh.uvs[mesh.triangles[0]], [[0.5, 0.25], [0.5, 0.25], [0, 0]])


def test_vt_with_one_or_three_numbers_and_v_with_weight_or_color(tmp_path):
    text = "v 0 0 0 1\nv 2 0 0 0.5 0.5 0.5\nv 0 2 0\nvt 0.5\nvt 0.5 0.25 1\nvt 1 1\nf 1/1 2/2 3/3\n"
    mesh = load(tmp_path, text)
    np.testing.assert_array_equal(corners(mesh)[0], [[0, 0, 0], [2, 0, 0], [0, 2, 0]])
    np.testing.assert_array_equal(mesh.uvs[mesh.triangles[0]], [[0.5, 0], [0.5, 0.25], [1, 1]])


def test_empty_trailing_fields_are_accepted(tmp_path):
    mesh = load(tmp_path, TRIANGLE + "vt 1 1\nf 1/1/ 2/1/ 3//\n")
    np.testing.assert_array_equal(mesh.uvs[mesh.triangles[0]], [[1, 1], [1, 1], [0, 0]])


# --- text conventions --------------------------------------------------------------------------

PLAIN = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 1\nf 1/1 2/2 3/1 4/2\n"


def same_mesh(a: Mesh, b: Mesh) -> None:
    for name in ("positions", "normals", "triangles", "uvs"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_crlf_cr_tabs_indentation_comments_and_unknown_statements(tmp_path):
    reference = load(tmp_path, PLAIN)
    same_mesh(load(tmp_path, PLAIN.replace("\n", "\r\n")), reference)
    same_mesh(load(tmp_path, PLAIN.replace("\n", "\r")), reference)
    noisy = "# header\n\n   \no thing\ng part\nvp 0.5\nl 1 2\ncstype bezier\nvtx 1 2\n" + PLAIN
    noisy = noisy.replace("v 1 0 0", "\tv\t1  0 0   # right\t").replace("vt 1 1", "  vt 1 1 # a comment")
    same_mesh(load(tmp_path, noisy), reference)


def test_line_continuation_joins_lines(tmp_path):
    reference = load(tmp_path, PLAIN)
    continued = PLAIN.replace("f 1/1 2/2 ", "f 1/1 \\\n 2/2 \\  \n").replace("v 1 1 0", "v 1 \\\n1 0")
    same_mesh(load(tmp_path, continued), reference)
    same_mesh(load(tmp_path, continued.replace("\n", "\r\n")), reference)


def test_missing_final_newline_and_final_backslash(tmp_path):
    reference = load(tmp_path, PLAIN)
    same_mesh(load(tmp_path, PLAIN.rstrip("\n")), reference)
    same_mesh(load(tmp_path, PLAIN.rstrip("\n") + " \\"), reference)


def test_non_utf8_bytes_in_comments_and_names_are_harmless(tmp_path):
    mesh = load(tmp_path, b"# caf\xe9 latin-1\no caf\xe9\n" + TRIANGLE.encode() + b"f 1 2 3\n")
    assert mesh.triangle_count == 1


def test_huge_and_tiny_coordinates_keep_exact_normals(tmp_path):
    for scale in ("1e300", "1e-300", "1e39"):
        mesh = load(tmp_path, f"v 0 0 0\nv {scale} 0 0\nv 0 0 {scale}\nf 1 2 3\n")
        np.testing.assert_array_equal(mesh.normals, [[0, -1, 0]] * 3)
        assert mesh.positions.max() == float(scale)


# --- smoothing groups ---------------------------------------------------------------------------

# Two triangles folded along the shared edge 1-2: one flat in z=0 (area 2), one rising (area 2 * sqrt(2)).
ROOF = "v 0 0 0\nv 0 2 0\nv 2 0 0\nv -2 0 2\n"
ROOF_FACES = "f 1 3 2\nf 1 2 4\n"


def test_smooth_group_averages_area_weighted_normals_on_shared_positions(tmp_path):
    mesh = load(tmp_path, ROOF + "s 1\n" + ROOF_FACES)
    assert mesh.vertex_count == 4  # the shared edge's positions are one vertex each
    n1 = 2.0 * np.array([0, 0, 1])  # area times unit normal: (2, 0, 0) x (0, 2, 0) / 2
    n2 = 2 * math.sqrt(2) * np.array([1, 0, 1]) / math.sqrt(2)  # (0, 2, 0) x (-2, 0, 2) / 2
    expected = (n1 + n2) / np.linalg.norm(n1 + n2)  # (1, 0, 2) / sqrt(5), not the plain mean
    for p, n in zip(mesh.positions, mesh.normals, strict=True):
        if p[1] == 2 or (p == 0).all():  # on the shared edge
            np.testing.assert_allclose(n, expected, atol=1e-15)
        elif p[0] == 2:
            np.testing.assert_allclose(n, [0, 0, 1], atol=1e-15)
        else:
            np.testing.assert_allclose(n, [math.sqrt(0.5), 0, math.sqrt(0.5)], atol=1e-15)


@pytest.mark.parametrize("flat", ["", "s off\n", "s 0\n", "s 1\ns off\n"])
def test_without_a_smoothing_group_faces_are_flat(tmp_path, flat):
    mesh = load(tmp_path, ROOF + flat + ROOF_FACES)
    assert mesh.vertex_count == 6
    np.testing.assert_allclose(mesh.normals[mesh.triangles], np.repeat(geometric_normals(mesh)[:, None], 3, 1))


def test_different_smoothing_groups_do_not_share(tmp_path):
    mesh = load(tmp_path, ROOF + "s 1\nf 1 3 2\ns 2\nf 1 2 4\n")
    assert mesh.vertex_count == 6
    np.testing.assert_allclose(mesh.normals[mesh.triangles], np.repeat(geometric_normals(mesh)[:, None], 3, 1))


def test_given_normals_win_over_the_smoothing_group(tmp_path):
    mesh = load(tmp_path, ROOF + "vn 1 0 0\ns 1\nf 1//1 3//1 2//1\nf 1 2 4\n")
    assert mesh.vertex_count == 6  # (v, vn) corners of face 1, (v, group) corners of face 2
    np.testing.assert_array_equal(mesh.normals[mesh.triangles[0]], [[1, 0, 0]] * 3)


# --- materials and textures --------------------------------------------------------------------


def test_first_used_material_with_map_kd_gives_the_texture(tmp_path):
    write(
        tmp_path,
        "newmtl unused\nmap_Kd unused.png\nnewmtl plain\nKd 1 0 0\n"
        "newmtl wood\nmap_Kd -blendu on -s 1 1 1 -o 0.5 -mm 0 1 textures\\wood grain.png\n",
        "materials/scene.mtl",
    )
    text = (
        "mtllib materials/scene.mtl\n" + TRIANGLE + "vt 0 0\nusemtl plain\nf 1/1 2/1 3/1\nusemtl wood\nf 3/1 2/1 1/1\n"
    )
    mesh = load(tmp_path, text)
    assert mesh.texture == str(tmp_path / "materials" / "textures" / "wood grain.png")


def test_mtllib_name_with_spaces_or_several_names(tmp_path):
    write(tmp_path, "newmtl a\nmap_Kd a.png\n", "my lib.mtl")
    write(tmp_path, "newmtl b\nmap_Kd b.png\n", "second.mtl")
    body = TRIANGLE + "vt 0 0\nusemtl {}\nf 1/1 2/1 3/1\n"
    assert load(tmp_path, "mtllib my lib.mtl\n" + body.format("a")).texture == str(tmp_path / "a.png")
    path = write(tmp_path, "mtllib missing.mtl second.mtl\n" + body.format("b"))
    with pytest.warns(ObjWarning, match="'missing.mtl' cannot be read"):
        assert load_obj(path).texture == str(tmp_path / "b.png")


def test_missing_material_library_warns_and_loads_untextured(tmp_path):
    path = write(tmp_path, "mtllib nowhere.mtl\n" + TRIANGLE + "vt 0 0\nusemtl x\nf 1/1 2/1 3/1\n")
    with pytest.warns(ObjWarning, match=r"m\.obj:1: material library 'nowhere\.mtl' cannot be read"):
        mesh = load_obj(path)
    assert mesh.texture is None
    assert mesh.triangle_count == 1


def test_texture_without_uvs_warns_and_is_dropped(tmp_path):
    write(tmp_path, "newmtl m\nmap_Kd m.png\n", "m.mtl")
    path = write(tmp_path, "mtllib m.mtl\nusemtl m\n" + TRIANGLE + "f 1 2 3\n")
    with pytest.warns(ObjWarning, match="has a texture but no face has uvs"):
        assert load_obj(path).texture is None


def test_two_textured_materials_warn_and_keep_the_first(tmp_path):
    write(tmp_path, "newmtl a\nmap_Kd a.png\nnewmtl b\nmap_Kd b.png\n", "m.mtl")
    path = write(tmp_path, "mtllib m.mtl\n" + TRIANGLE + "vt 0 0\nusemtl b\nf 1/1 2/1 3/1\nusemtl a\nf 3/1 2/1 1/1\n")
    with pytest.warns(ObjWarning, match="only the first, 'b'"):
        assert load_obj(path).texture == str(tmp_path / "b.png")


@pytest.mark.parametrize(
    ("mtl", "line", "message"),
    [
        ("newmtl m\nmap_Kd -s 1 1 1\n", 2, "map_Kd: no file name"),
        ("map_Kd a.png\n", 1, "map_Kd before any newmtl"),
    ],
)
def test_malformed_mtl_names_its_file_and_line(tmp_path, mtl, line, message):
    write(tmp_path, mtl, "m.mtl")
    path = write(tmp_path, "mtllib m.mtl\n" + TRIANGLE + "vt 0 0\nusemtl m\nf 1/1 2/1 3/1\n")
    with pytest.raises(ObjError) as caught:
        load_obj(path)
    assert str(caught.value) == f"{tmp_path / 'm.mtl'}:{line}: {message}"


# --- refusals, each at its exact line ------------------------------------------------------------

BAD = [
    ("v 0 0 0\nv 1 0 0\nv 1 x 0\nf 1 2 3\n", 3, "v: bad number 'x'"),
    ("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", 2, "v: expected at least 3 numbers, got 2"),
    ("v 0 0 0\nv\nv 0 1 0\nf 1 2 3\n", 2, "v: expected at least 3 numbers, got 0"),
    (TRIANGLE + "vt 0 0 0 0\nf 1/1 2/1 3/1\n", 4, "vt: expected 1 to 3 numbers, got 4"),
    (TRIANGLE + "vn 0 0\nf 1//1 2//1 3//1\n", 4, "vn: expected 3 numbers, got 2"),
    (TRIANGLE + "vn 0 1e0.5 1\nf 1//1 2//1 3//1\n", 4, "vn: bad number '1e0.5'"),
    ("v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n", 2, "v: 'nan' is not a finite number"),
    ("v 0 0 0\nv 1e400 0 0\nv 0 1 0\nf 1 2 3\n", 2, "v: '1e400' is not a finite number"),
    (TRIANGLE + "vt inf 0\nf 1/1 2/1 3/1\n", 4, "vt: 'inf' is not a finite number"),
    (TRIANGLE + "f 1 2 9\n", 4, "f: vertex index 9 in corner '9' is out of range: the file has 3 'v'"),
    (TRIANGLE + "f 1 0 3\n", 4, "f: vertex index 0 in corner '0' is out of range: OBJ indices start at 1"),
    (TRIANGLE + "f -1 -2 -4\nv 0 0 1\n", 4, "f: vertex index -4 in corner '-4' is out of range: only 3 'v' precede"),
    (TRIANGLE + "vt 0 0\nf 1/1 2/2 3/1\n", 5, "f: texture coordinate index 2 in corner '2/2' is out of range"),
    (
        TRIANGLE + "vn 0 0 1\nf 1//1 2//2 3//1\n",
        5,
        "f: normal index 2 in corner '2//2' is out of range: the file has 1 'vn'",
    ),
    (TRIANGLE + "f 1 99999999999999999999 3\n", 4, "f: vertex index 99999999999999999999 in corner"),
    (TRIANGLE + "f 1 2\n", 4, "f: a face needs at least 3 corners, got 2"),
    (TRIANGLE + "f\n", 4, "f: a face needs at least 3 corners, got 0"),
    (TRIANGLE + "f # nothing\n", 4, "f: a face needs at least 3 corners, got 0"),
    (TRIANGLE + "f 1 2/1/1/1 3\n", 4, "f: bad corner '2/1/1/1'"),
    (TRIANGLE + "f 1 /2 3\n", 4, "f: bad corner '/2'"),
    (TRIANGLE + "f 1 2 3 //\n", 4, "f: bad corner '//'"),
    (TRIANGLE + "f 1 2/x 3\n", 4, "f: bad corner '2/x'"),
    (TRIANGLE + "f 1 2.0 3\n", 4, "f: bad corner '2.0'"),
    (TRIANGLE + "f 1 - 3\n", 4, "f: bad corner '-'"),
    (TRIANGLE + "f 1 2-3 3\n", 4, "f: bad corner '2-3'"),
    (TRIANGLE + "f 1 +-2 3\n", 4, "f: bad corner '+-2'"),
    (TRIANGLE + "s smooth\nf 1 2 3\n", 4, "s: expected a group number or 'off', got 'smooth'"),
    ("mtllib   \n" + TRIANGLE + "f 1 2 3\n", 1, "mtllib: no file name"),
    (b"v 0 0 0\nv 1 0 0\nv 0 1 \xff\nf 1 2 3\n", 3, "v: bad number '\ufffd'"),
    (TRIANGLE.encode() + b"f 1 2 3\xe9\n", 4, "f: bad corner '3\ufffd'"),
    # the first bad line of the file, whichever kind of statement it is
    ("v 0 0 0\nf 1 2\nv x 0 0\nv 0 1 0\n", 2, "f: a face needs at least 3 corners"),
    ("v 0 0 0\nv 0 x 0\nf 1 2\nv 0 1 0\n", 2, "v: bad number 'x'"),
    # continued statements count at their first line; later lines keep their file numbers
    ("v 0 0 \\\n 0\nv 1 \\\n 0 \\\n 0\nv 0 1 0\nf 1 2\n", 7, "f: a face needs at least 3 corners"),
    ("v 0 0 0\nv 1 0 \\\n x\nv 0 1 0\nf 1 2 3\n", 2, "v: bad number 'x'"),
    ("v 0 0 0\r\nv 1 0 0\r\n\r\nv 1 x 0\r\nf 1 2 3\r\n", 4, "v: bad number 'x'"),
]


@pytest.mark.parametrize(("content", "line", "message"), BAD)
def test_malformed_obj_names_file_and_line(tmp_path, content, line, message):
    path = write(tmp_path, content)
    with pytest.raises(ObjError) as caught:
        load_obj(path)
    assert str(caught.value).startswith(f"{path}:{line}: {message}")
    assert caught.value.line == line
    assert isinstance(caught.value, ValueError)


@pytest.mark.parametrize("content", ["", "\n\n# only comments\n", TRIANGLE, TRIANGLE + "vn 0 0 1\ng empty\n"])
def test_file_without_faces_is_refused(tmp_path, content):
    path = write(tmp_path, content)
    with pytest.raises(ObjError, match=r"m\.obj: no faces"):
        load_obj(path)


def test_missing_file_and_directory_are_refused_clearly(tmp_path):
    with pytest.raises(ObjError, match=r"nope\.obj: no such file"):
        load_obj(tmp_path / "nope.obj")
    with pytest.raises(ObjError, match="is a directory, not an OBJ file"):
        load_obj(tmp_path)


# --- never a NaN: broken normals repaired, degenerate faces given a unit normal ------------------


@pytest.mark.parametrize("vn", ["0 0 0", "nan nan nan", "0 inf 0", "1e400 0 0", "-nan 1 0"])
def test_broken_vn_is_recomputed_with_a_warning(tmp_path, vn):
    path = write(tmp_path, TRIANGLE + f"vn 0 1 0\nvn {vn}\nf 1//2 2//2 3//1\n")
    with pytest.warns(ObjWarning, match=r"m\.obj:5: vn is zero or not finite: 2 corner"):
        mesh = load_obj(path)
    assert np.isfinite(mesh.normals).all()
    by_position = {tuple(p.tolist()): tuple(n.tolist()) for p, n in zip(mesh.positions, mesh.normals, strict=True)}
    assert by_position == {(0, 0, 0): (0, 0, 1), (2, 0, 0): (0, 0, 1), (0, 2, 0): (0, 1, 0)}


def test_degenerate_flat_face_gets_z_up(tmp_path):
    mesh = load(tmp_path, "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\nf 1 1 1\n")
    np.testing.assert_array_equal(mesh.normals, [[0, 0, 1]] * mesh.vertex_count)
    np.testing.assert_array_equal(mesh.triangle_areas, [0, 0])


def test_degenerate_face_in_a_smooth_group_takes_its_neighbours_normal(tmp_path):
    # face 2 is a sliver on the edge 1-2 of face 1; its third corner 4 is on that edge too
    mesh = load(tmp_path, "s 1\nv 0 0 0\nv 2 0 0\nv 0 2 0\nv 1 0 0\nf 1 2 3\nf 1 4 2\n")
    by_position = {tuple(p.tolist()): tuple(n.tolist()) for p, n in zip(mesh.positions, mesh.normals, strict=True)}
    assert by_position == {(0, 0, 0): (0, 0, 1), (2, 0, 0): (0, 0, 1), (0, 2, 0): (0, 0, 1), (1, 0, 0): (0, 0, 1)}
    sliver = load(tmp_path, "s 1\nv 0 0 0\nv 0 2 2\nv 0 1 1\nf 1 2 3\n")  # alone: nothing to borrow
    np.testing.assert_array_equal(sliver.normals, [[0, 0, 1]] * 3)


def test_opposite_faces_cancelling_in_a_group_give_a_unit_normal(tmp_path):
    mesh = load(tmp_path, "s 1\n" + TRIANGLE + "f 1 2 3\nf 1 3 2\n")
    assert np.isfinite(mesh.normals).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1)


# --- internals with a contract -------------------------------------------------------------------


def test_combine_keys_equal_exactly_when_rows_are_equal_even_past_int64():
    rng = np.random.default_rng(7)
    big = 2**40
    columns = [rng.integers(0, 3, 500) * (big // 3), rng.integers(0, 3, 500) * (big // 3), rng.integers(0, 4, 500)]
    key = _combine(columns, [big, big, 4])
    stacked = np.stack(columns, axis=1)
    same_rows = (stacked[:, None] == stacked[None]).all(axis=2)
    np.testing.assert_array_equal(key[:, None] == key[None], same_rows)


# --- what real exporters write (issue 11) ---------------------------------------------------------


def test_nameless_usemtl_and_newmtl_load_and_name_the_same_material(tmp_path):
    write(tmp_path, "# Blender MTL File: ''\nnewmtl \nmap_Kd t.png\n", "m.mtl")  # Blender 2.61 writes "newmtl "
    mesh = load(tmp_path, "mtllib m.mtl\n" + TRIANGLE + "vt 0 0\nusemtl\nf 1/1 2/1 3/1\n")
    assert mesh.texture == str(tmp_path / "t.png")
    assert load(tmp_path, TRIANGLE + "usemtl \nf 1 2 3\n").triangle_count == 1  # Rhino, no library


def test_nan_vertex_colors_are_ignored_but_a_nan_position_is_not(tmp_path):
    mesh = load(tmp_path, "v 0 0 0 nan nan nan\nv 2 0 0 1 inf 0\nv 0 2 0 0.5 0.5 0.5\nf 1 2 3\n")
    np.testing.assert_array_equal(corners(mesh)[0], [[0, 0, 0], [2, 0, 0], [0, 2, 0]])
    # a chunk re-read line by line (for the bad line 4) accepts the nan colors too
    path = write(tmp_path, "v 0 0 0 nan nan nan\nv 2 0 0\nv 0 2 0\nv 0 nan 0 1 1 1\nf 1 2 3\n")
    with pytest.raises(ObjError, match=r"m\.obj:4: v: 'nan' is not a finite number"):
        load_obj(path)


@pytest.mark.parametrize(
    "encode",
    [
        lambda text: b"\xef\xbb\xbf" + text.encode(),
        lambda text: b"\xff\xfe" + text.encode("utf-16-le"),
        lambda text: b"\xfe\xff" + text.encode("utf-16-be"),
    ],
    ids=["utf-8 bom", "utf-16-le bom", "utf-16-be bom"],
)
def test_byte_order_marks_are_decoded_in_obj_and_mtl(tmp_path, encode):
    text = PLAIN.replace("v 0 0 0", "v 0 0 0.5") + "f -1/1 -3/2 -2/1\n"  # the first statement counts
    write(tmp_path, encode("newmtl m\nmap_Kd t\u00e9.png\n"), "m.mtl")
    mesh = load(tmp_path, encode("mtllib m.mtl\nusemtl m\n" + text))
    same_mesh(mesh, load(tmp_path, "usemtl m\n" + text, "plain.obj"))
    assert mesh.texture == str(tmp_path / "t\u00e9.png")


@pytest.mark.parametrize(
    "options",
    [
        "-colorspace sRGB -o 0.1",
        "-texres 512",
        "-imfchan r -bm 1.5 -boost 2 -cc on -clamp on -blendv off -blendu on -mm 0 1",
        "-o 1 -s 1 2 -t 1 2 3 -type sphere",
    ],
)
def test_map_kd_options_take_their_arguments_and_leave_the_file_name(tmp_path, options):
    write(tmp_path, f"newmtl m\nmap_Kd {options} diffuse map.jpg\n", "m.mtl")
    mesh = load(tmp_path, "mtllib m.mtl\n" + TRIANGLE + "vt 0 0\nusemtl m\nf 1/1 2/1 3/1\n")
    assert mesh.texture == str(tmp_path / "diffuse map.jpg")


def test_backslash_escaped_spaces_name_files_with_spaces(tmp_path):
    write(tmp_path, "newmtl m\nmap_Kd -s 2 my\\ tex.png\n", "my file.mtl")
    write(tmp_path, "newmtl other\n", "other.mtl")
    path = write(tmp_path, "mtllib my\\ file.mtl other.mtl\n" + TRIANGLE + "vt 0 0\nusemtl m\nf 1/1 2/1 3/1\n")
    assert load_obj(path).texture == str(tmp_path / "my tex.png")
    path = write(tmp_path, "mtllib dir\\my\\ file.mtl\n" + TRIANGLE + "f 1 2 3\n")  # not dir/my/ file.mtl
    with pytest.warns(ObjWarning, match="'dir/my file.mtl' cannot be read"):
        load_obj(path)


@pytest.mark.parametrize(
    ("face", "warning"),
    [
        ("f 1//1 2//2 3//3", "m.obj:4: f: corners name normals but the file has no 'vn'"),
        ("f 1/1 2/2 3/3", "m.obj:4: f: corners name texture coordinates but the file has no 'vt'"),
        ("f -3/-1 -2/-2 -1/-3", "m.obj:4: f: corners name texture coordinates but"),
    ],
)
def test_faces_naming_vn_or_vt_in_a_file_without_any_load_without_them(tmp_path, face, warning):
    path = write(tmp_path, TRIANGLE + face + "\n")
    with pytest.warns(ObjWarning, match=re.escape(warning)):
        mesh = load_obj(path)
    same_mesh(mesh, load(tmp_path, TRIANGLE + "f 1 2 3\n", "plain.obj"))


# --- normals for files without vn: smooth, split at the crease angle ------------------------------


def sphere_obj(rings: int = 12, segments: int = 24) -> str:
    """A UV sphere of radius 1 as quads and pole triangles, positions only, no `s`."""
    lines = ["v 0 0 1"]
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            lines.append(
                f"v {math.sin(theta) * math.cos(phi)!r} {math.sin(theta) * math.sin(phi)!r} {math.cos(theta)!r}"
            )
    lines.append("v 0 0 -1")
    ring = lambda i, j: 2 + (i - 1) * segments + j % segments  # noqa: E731
    for j in range(segments):
        lines.append(f"f 1 {ring(1, j)} {ring(1, j + 1)}")
        lines.append(f"f {ring(rings - 1, j + 1)} {ring(rings - 1, j)} {2 + (rings - 1) * segments}")
        for i in range(1, rings - 1):
            lines.append(f"f {ring(i, j)} {ring(i + 1, j)} {ring(i + 1, j + 1)} {ring(i, j + 1)}")
    return "\n".join(lines) + "\n"


def test_file_without_vn_and_s_is_smooth_with_one_vertex_per_position(tmp_path):
    mesh = load(tmp_path, sphere_obj())
    assert mesh.vertex_count == 2 + 11 * 24  # was one vertex per corner
    # each normal is the area-weighted average of the faces around it: close to the radius
    radial = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", mesh.normals, radial).min() > np.cos(np.radians(5))


@pytest.mark.parametrize("flat", ["s off\n", "s 0\n"])
def test_explicit_s_off_keeps_a_file_without_vn_flat(tmp_path, flat):
    mesh = load(tmp_path, flat + sphere_obj())
    assert mesh.vertex_count == 24 * 2 * 3 + 24 * 10 * 4
    np.testing.assert_allclose(mesh.normals[mesh.triangles], np.repeat(geometric_normals(mesh)[:, None], 3, 1))


def roof(degrees: float) -> str:
    """Two unit right triangles folded along the shared edge (0,0,0)-(0,1,0) by `degrees`."""
    a = math.radians(degrees)
    return f"v 0 0 0\nv 0 1 0\nv 1 0 0\nv {-math.cos(a)!r} 0 {math.sin(a)!r}\nf 1 3 2\nf 1 2 4\n"


@pytest.mark.parametrize(("degrees", "vertices"), [(0, 4), (39, 4), (41, 6), (90, 6), (179, 6)])
def test_neighbours_share_normals_below_the_crease_angle_only(tmp_path, degrees, vertices):
    mesh = load(tmp_path, roof(degrees))
    assert mesh.vertex_count == vertices
    if vertices == 4:  # the shared edge gets the bisector; the other corners their face's normal
        half = math.radians(degrees / 2)
        edge = np.flatnonzero(mesh.positions[:, 0] == 0)
        np.testing.assert_allclose(mesh.normals[edge][:, [0, 2]], [[math.sin(half), math.cos(half)]] * 2, atol=1e-12)


def test_cube_without_vn_stays_sharp_and_a_cylinder_has_smooth_sides_and_flat_caps(tmp_path):
    cube = load(tmp_path, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n")  # fmt: skip
    assert cube.vertex_count == 24
    assert (np.abs(cube.normals).max(axis=1) == 1).all()
    n = 32
    ring = [(math.cos(2 * math.pi * k / n), math.sin(2 * math.pi * k / n)) for k in range(n)]
    text = "".join(f"v {x!r} {y!r} 0\nv {x!r} {y!r} 1\n" for x, y in ring)  # bottom 2k+1, top 2k+2
    text += "".join(
        f"f {2 * k + 1} {(2 * k + 2) % (2 * n) + 1} {(2 * k + 2) % (2 * n) + 2} {2 * k + 2}\n" for k in range(n)
    )
    text += "f " + " ".join(str(2 * k + 2) for k in range(n)) + "\n"
    text += "f " + " ".join(str(2 * k + 1) for k in reversed(range(n))) + "\n"
    mesh = load(tmp_path, text)
    assert mesh.vertex_count == 2 * n + 2 * n  # the side: one per position; each cap: its own
    side = np.abs(mesh.normals[:, 2]) < 0.5
    np.testing.assert_allclose(mesh.normals[side][:, :2], mesh.positions[side][:, :2], atol=1e-12)
    np.testing.assert_allclose(mesh.normals[~side], np.c_[np.zeros((2 * n, 2)), 2 * mesh.positions[~side, 2] - 1])


def test_opposite_winding_neighbours_are_not_smoothed_into_a_zero_normal(tmp_path):
    mesh = load(tmp_path, "v 0 0 0\nv 0 1 0\nv 1 0 0\nv -1 0 0\nf 1 3 2\nf 1 4 2\n")  # coplanar, flipped
    assert mesh.vertex_count == 6
    np.testing.assert_array_equal(np.abs(mesh.normals), [[0, 0, 1]] * 6)


def test_normals_flat_and_smooth_override_the_file(tmp_path):
    path = write(tmp_path, "vn 0 1 0\n" + sphere_obj().replace("\nf ", "\ns 1\nf ", 1))
    assert load_obj(path).vertex_count == 2 + 11 * 24  # auto: the file's s 1
    flat = load_obj(path, normals="flat")
    assert flat.vertex_count == 24 * 2 * 3 + 24 * 10 * 4
    smooth = load_obj(write(tmp_path, "s off\n" + sphere_obj()), normals="smooth")
    assert smooth.vertex_count == 2 + 11 * 24
    given = write(tmp_path, roof(90).replace("f 1 3 2\nf 1 2 4", "vn 0 1 0\nf 1//1 3//1 2//1\nf 1//1 2//1 4//1"))
    np.testing.assert_array_equal(load_obj(given).normals, [[0, 1, 0]] * 4)
    assert load_obj(given, normals="smooth").vertex_count == 6  # computed: the 90-degree fold stays sharp
    with pytest.raises(ValueError, match="normals: expected one of 'auto', 'smooth', 'flat', got 'soft'"):
        load_obj(given, normals="soft")
