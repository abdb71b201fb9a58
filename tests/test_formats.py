"""lighting.load_mesh on PLY, STL, OFF and glTF: what each reads, the normals and uvs it makes, the
transforms it applies, and a clear ValueError naming the file for whatever cannot be drawn."""

from __future__ import annotations

import base64
import json
import shutil
import struct
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lighting
from lighting.io.export import save_mesh
from lighting.io.load import format_of
from tests.test_properties import assert_valid_mesh

CORPUS = Path(__file__).parent / "data" / "formats"


def _ply(fmt: str, vertices: str, faces: str, body: bytes) -> bytes:
    head = f"ply\nformat {fmt} 1.0\nelement vertex {vertices}\nelement face {faces}\nend_header\n"
    return head.encode() + body


def _write(tmp_path: Path, name: str, data: bytes | str) -> Path:
    path = tmp_path / name
    path.write_bytes(data.encode() if isinstance(data, str) else data)
    return path


def _ascii_ply(positions, faces, extra_vertex: str = "", extra_face_props: str = "") -> str:
    head = ["ply", "format ascii 1.0", f"element vertex {len(positions)}", "property float x", "property float y"]
    head += ["property float z", *extra_vertex.splitlines(), f"element face {len(faces)}"]
    head += ["property list uchar int vertex_indices", *extra_face_props.splitlines(), "end_header"]
    rows = [" ".join(map(str, p)) for p in positions] + [f"{len(f)} {' '.join(map(str, f))}" for f in faces]
    return "\n".join(head + rows) + "\n"


SQUARE = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]


def test_ascii_and_binary_ply_of_both_byte_orders_give_the_same_mesh(tmp_path: Path) -> None:
    positions = np.array([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1)], dtype=float)
    faces = [[0, 1, 2, 3], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    meshes = [lighting.load_mesh(_write(tmp_path, "a.ply", _ascii_ply(positions, faces)))]
    for order, fmt in (("<", "binary_little_endian"), (">", "binary_big_endian")):
        body = positions.astype(f"{order}f4").tobytes()
        body += b"".join(struct.pack(f"{order}B{len(f)}i", len(f), *f) for f in faces)
        head = (
            f"ply\nformat {fmt} 1.0\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
            "element face 5\nproperty list uchar int vertex_indices\nend_header\n"
        )
        meshes.append(lighting.load_mesh(_write(tmp_path, f"{fmt}.ply", head.encode() + body)))
    for mesh in meshes:
        assert_valid_mesh(mesh)
        assert mesh.triangle_count == 6  # the quad fanned into two
        np.testing.assert_array_equal(mesh.triangles, meshes[0].triangles)
        np.testing.assert_array_equal(mesh.positions, meshes[0].positions)
        np.testing.assert_allclose(mesh.normals, meshes[0].normals, atol=1e-7)


def test_ply_normals_and_each_spelling_of_uvs_are_taken_from_the_file(tmp_path: Path) -> None:
    for u, v in (("s", "t"), ("u", "v"), ("texture_u", "texture_v")):
        extra = f"property float nx\nproperty float ny\nproperty float nz\nproperty float {u}\nproperty float {v}"
        rows = [(*p, 0, 0.6, 0.8, p[0] / 2, p[1] / 4) for p in SQUARE]
        mesh = lighting.load_mesh(_write(tmp_path, f"{u}.ply", _ascii_ply(rows, [[0, 1, 2, 3]], extra)))
        np.testing.assert_allclose(mesh.normals, np.tile([0, 0.6, 0.8], (4, 1)), atol=1e-7)
        order = np.argsort(mesh.positions[:, 0] * 2 + mesh.positions[:, 1])
        np.testing.assert_allclose(mesh.uvs[order], [[0, 0], [0, 0.25], [0.5, 0], [0.5, 0.25]], atol=1e-7)


def test_a_ply_normal_that_is_zero_is_computed_from_the_geometry_with_a_warning_naming_the_vertex(
    tmp_path: Path,
) -> None:
    extra = "property float nx\nproperty float ny\nproperty float nz"
    rows = [(*p, 0, 0, 1) for p in SQUARE]
    rows[2] = (*SQUARE[2], 0, 0, 0)
    with pytest.warns(lighting.MeshWarning, match=r"n\.ply: 1 normal\(s\) zero or not finite, the first of vertex 2"):
        mesh = lighting.load_mesh(_write(tmp_path, "n.ply", _ascii_ply(rows, [[0, 1, 2, 3]], extra)))
    np.testing.assert_allclose(mesh.normals, np.tile([0, 0, 1], (mesh.vertex_count, 1)), atol=1e-12)


def test_stl_corners_are_merged_so_a_sphere_is_smooth_and_a_cube_keeps_its_edges() -> None:
    sphere = lighting.load_mesh(CORPUS / "stl" / "sphere_binary_solid_header.stl")
    assert sphere.vertex_count == 86  # 8 rings of 12 around two poles: every corner shared
    radial = sphere.positions / np.linalg.norm(sphere.positions, axis=1, keepdims=True)
    assert (np.einsum("ij,ij->i", radial, sphere.normals) > 0.95).all()
    cube = lighting.load_mesh(CORPUS / "stl" / "cube_ascii.stl")
    assert cube.vertex_count == 24  # 8 corners x 3 faces: sharp at the 90-degree edges
    assert set(map(tuple, np.abs(cube.normals).round(12))) == {(1, 0, 0), (0, 1, 0), (0, 0, 1)}
    flat = lighting.load_mesh(CORPUS / "stl" / "sphere_binary_solid_header.stl", normals="flat")
    assert flat.vertex_count == 3 * flat.triangle_count


def test_an_off_file_with_normals_uses_them_and_one_without_computes_them() -> None:
    prism = lighting.load_mesh(CORPUS / "off" / "prism_noff_normals.off")
    assert prism.vertex_count == 10
    expected = prism.positions * [1, 1, 0]
    np.testing.assert_allclose(prism.normals, expected / np.linalg.norm(expected, axis=1, keepdims=True), atol=1e-7)
    cube = lighting.load_mesh(CORPUS / "off" / "cube_quads_colors.off")
    assert (cube.triangle_count, cube.vertex_count) == (12, 24)


def test_gltf_node_transforms_are_applied_down_the_tree_and_a_mirror_keeps_faces_outward() -> None:
    mesh = lighting.load_mesh(CORPUS / "gltf" / "nodes_embedded_buffer.gltf")
    # the default scene (the second) holds node 0 at x = 10 and its two children, each with mesh 0
    # ([0,1] x [0,2] x [0,1]): one turned 90 degrees about z ((x, y) -> (-y, x): x in [8, 10], y in
    # [0, 1]), one mirrored in x and moved 5 along y (x in [9, 10], y in [5, 7])
    lo, hi = mesh.bounds
    np.testing.assert_allclose(lo, [8, 0, 0], atol=1e-6)
    np.testing.assert_allclose(hi, [10, 7, 1], atol=1e-6)
    turned = mesh.positions[mesh.positions[:, 1] <= 1 + 1e-9]
    assert turned[:, 0].min() == pytest.approx(8) and turned[:, 0].max() == pytest.approx(10)
    mirrored = mesh.positions[mesh.positions[:, 1] >= 5 - 1e-9]
    assert mirrored[:, 0].min() == pytest.approx(9) and mirrored[:, 0].max() == pytest.approx(10)
    # every face of mesh 0 faces +z; the mirror would turn the copy's to -z unless its winding is flipped
    assert (mesh.normals[:, 2] > 1 - 1e-9).all()


def test_gltf_texcoords_are_flipped_to_opengl_and_the_embedded_image_is_given_as_a_file(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    glb = lighting.load_mesh(CORPUS / "gltf" / "sphere_interleaved_image.glb")
    assert Path(glb.texture).parent == tmp_path / "vertexlight" / "textures"
    assert Path(glb.texture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    np.testing.assert_allclose(np.linalg.norm(glb.positions - [1, 2, 3], axis=1), 2.0, atol=1e-6)  # matrix: x2, +1,2,3
    box = lighting.load_mesh(CORPUS / "gltf" / "box_external" / "box.gltf")
    assert box.texture == str(CORPUS / "gltf" / "box_external" / "box texture.png")
    assert sorted(set(map(tuple, box.uvs))) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    doc = json.loads((CORPUS / "gltf" / "box_external" / "box.gltf").read_text())
    view = doc["bufferViews"][doc["accessors"][2]["bufferView"]]
    raw = np.frombuffer((CORPUS / "gltf" / "box_external" / "box.bin").read_bytes(), "<f4", 48, view["byteOffset"])
    file_v = raw.reshape(-1, 2)[:, 1]
    positions = np.frombuffer((CORPUS / "gltf" / "box_external" / "box.bin").read_bytes(), "<f4", 72).reshape(-1, 3)
    for corner, v in zip(positions, file_v, strict=True):  # the loader's v is 1 - the file's
        at = np.flatnonzero((box.positions == corner).all(axis=1))
        assert (np.abs(box.uvs[at, 1] - (1 - v)) < 1e-7).any()


def test_a_binary_stl_with_bytes_after_its_last_triangle_loads_its_triangles(tmp_path: Path) -> None:
    data = (CORPUS / "stl" / "sphere_binary_solid_header.stl").read_bytes()
    padded = lighting.load_mesh(_write(tmp_path, "padded.stl", data + b"\0" * 7))
    assert padded.triangle_count == 168


def test_a_file_is_read_by_its_content_when_its_extension_says_otherwise(tmp_path: Path) -> None:
    ply = _write(tmp_path, "scan.obj", _ascii_ply(SQUARE, [[0, 1, 2, 3]]))
    glb = tmp_path / "model.dat"
    shutil.copy(CORPUS / "gltf" / "sphere_interleaved_image.glb", glb)
    assert (format_of(ply), format_of(glb)) == ("PLY", "glTF")
    assert lighting.load_mesh(ply).triangle_count == 2
    assert lighting.load_mesh(glb).triangle_count == 36


def _gltf(accessors: list, views: list, data: bytes, primitive: dict | None = None) -> str:
    """A glTF of one node and one primitive over one data: URI buffer."""
    primitive = primitive or {"attributes": {"POSITION": 0}}
    uri = "data:application/octet-stream;base64," + base64.b64encode(data).decode()
    doc = {"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}]}
    doc |= {"meshes": [{"primitives": [primitive]}], "accessors": accessors, "bufferViews": views}
    return json.dumps(doc | {"buffers": [{"uri": uri, "byteLength": len(data)}]})


VEC3 = {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"}
MISSING_BUFFER = json.loads(_gltf([VEC3], [{"buffer": 0, "byteLength": 36}], bytes(36)))
MISSING_BUFFER["buffers"] = [{"uri": "gone.bin", "byteLength": 36}]
STL_FACET = "solid x\nfacet normal 0 0 1\nouter loop\n{}endloop\nendfacet\nendsolid\n"
BINARY_PLY = _ply("binary_little_endian", "3\nproperty float x\nproperty float y\nproperty float z", "0", b"\0" * 10)
BROKEN = {
    "no faces (a point cloud)": ("p.ply", _ascii_ply(SQUARE, []), r"p\.ply: no faces"),
    "an index out of range": (
        "i.ply",
        _ascii_ply(SQUARE, [[0, 1, 9]]),
        r"i\.ply: face 0 names vertex 9, but the file has 4 vertices \(0\.\.3\)$",
    ),
    "a position that is not finite": (
        "n.ply",
        _ascii_ply([(0, 0, 0), (1, 0, "nan"), (0, 1, 0)], [[0, 1, 2]]),
        r"n\.ply: vertex 1: position is not finite",
    ),
    "a face of two corners": ("f.ply", _ascii_ply(SQUARE, [[0, 1]]), r"f\.ply: face 0 has 2 corners"),
    "a truncated binary body": ("t.ply", BINARY_PLY, r"t\.ply: not a readable PLY file"),
    "an STL facet with two vertices": (
        "s.stl",
        STL_FACET.format("vertex 0 0 0\nvertex 1 0 0\n"),
        r"s\.stl: 2 vertex lines, not three per facet",
    ),
    "an STL of no facets": ("e.stl", "solid empty\nendsolid empty\n", r"e\.stl: no faces"),
    "an STL that is neither ASCII nor binary": (
        "b.stl",
        b"\x01" * 100,
        r"b\.stl: not an STL file: not ASCII .* says 16,843,009 triangles where the file holds 0",
    ),
    "a binary STL cut short": (
        "c.stl",
        b"\0" * 80 + struct.pack("<I", 2) + bytes(60),
        r"c\.stl: not an STL file: .* says 2 triangles where the file holds 1",
    ),
    "a glTF compressed with Draco": (
        "d.gltf",
        '{"asset": {"version": "2.0"}, "extensionsRequired": ["KHR_draco_mesh_compression"]}',
        r"d\.gltf: its geometry is compressed with KHR_draco_mesh_compression \(Draco\)",
    ),
    "an STL vertex with inf": (
        "v.stl",
        STL_FACET.format("vertex 0 0 0\nvertex 1 0 inf\nvertex 0 1 0\n"),
        r"v\.stl: corner 1: position is not finite",
    ),
    "OFF counts larger than the file": (
        "c.off",
        "OFF\n3 1 0\n0 0 0\n1 0 0\n",
        r"c\.off: 3 vertices and 1 faces announced, 2 lines follow",
    ),
    "an OFF face naming a missing vertex": (
        "m.off",
        "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
        r"m\.off: face 0 names vertex 3",
    ),
    "an OFF bad number": ("x.off", "OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", r"x\.off:4: bad number 'zero'"),
    "a glTF of another version": ("o.gltf", '{"asset": {"version": "1.0"}}', r"o\.gltf: glTF version 1\.0"),
    "a glTF whose buffer is missing": (
        "g.gltf",
        json.dumps(MISSING_BUFFER),
        r"g\.gltf: buffer 0 'gone\.bin': no such file",
    ),
    "a glTF accessor past its view": (
        "a.gltf",
        _gltf([VEC3 | {"count": 30}], [{"buffer": 0, "byteLength": 36}], bytes(36)),
        r"a\.gltf: accessor 0: 30 elements run past the end of bufferView 0",
    ),
    "a glTF index out of range": (
        "x.gltf",
        _gltf(
            [VEC3, {"bufferView": 1, "componentType": 5121, "count": 3, "type": "SCALAR"}],
            [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 3}],
            bytes(36) + bytes([0, 1, 7]),
            {"attributes": {"POSITION": 0}, "indices": 1},
        ),
        r"x\.gltf: mesh 0 primitive 0: an index names vertex 7 of 3",
    ),
    "a glTF with only points": (
        "q.gltf",
        _gltf([VEC3], [{"buffer": 0, "byteLength": 36}], bytes(36), {"attributes": {"POSITION": 0}, "mode": 0}),
        r"q\.gltf: no faces",
    ),
    "a glTF field of the wrong kind": (
        "w.gltf",
        '{"asset": {"version": "2.0"}, "scenes": [{"nodes": "zero"}]}',
        r"w\.gltf: malformed",
    ),
    "a GLB cut short": ("c.glb", b"glTF" + struct.pack("<II", 2, 400) + b"\0" * 8, r"c\.glb: GLB truncated"),
    "a GLB cut in its magic": ("m.glb", b"glT", r"m\.glb: GLB truncated: 3 bytes"),
    "a missing file": ("gone.ply", None, r"gone\.ply: no such file"),
}


@pytest.mark.parametrize("case", BROKEN, ids=list(BROKEN))
def test_a_file_that_cannot_be_drawn_is_a_value_error_naming_the_file_and_what_is_wrong(
    tmp_path: Path, case: str
) -> None:
    name, data, message = BROKEN[case]
    path = tmp_path / name if data is None else _write(tmp_path, name, data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", lighting.MeshWarning)  # points left out
        with pytest.raises(ValueError, match=str(tmp_path).replace(".", r"\.") + "/" + message):
            lighting.load_mesh(path)


def test_a_gltf_image_that_cannot_be_had_draws_white_with_a_warning(tmp_path: Path) -> None:
    source = CORPUS / "gltf" / "sphere_interleaved_image.glb"
    data = bytearray(source.read_bytes())
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20 : 20 + length])
    doc["bufferViews"][-1]["byteLength"] = 10**6  # the image's view runs past the buffer
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    rest = data[20 + length :]
    glb = b"glTF" + struct.pack("<II", 2, 20 + len(text) + len(rest)) + struct.pack("<I", len(text)) + b"JSON"
    path = _write(tmp_path, "noimage.glb", glb + text + rest)
    with pytest.warns(lighting.MeshWarning, match=r"noimage\.glb: image 0 cannot be had .*: drawn white"):
        mesh = lighting.load_mesh(path)
    assert mesh.texture is None and mesh.triangle_count == 36


FUZZ_SOURCES = [p for p in sorted(CORPUS.rglob("*")) if p.suffix.lower() in (".ply", ".stl", ".off", ".gltf", ".glb")]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    source=st.sampled_from(FUZZ_SOURCES),
    edits=st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.integers(0, 255)), min_size=1, max_size=8),
    cut=st.one_of(st.none(), st.floats(0, 1)),
)
def test_corrupted_files_load_or_fail_with_a_value_error_never_another_exception(
    tmp_path_factory: pytest.TempPathFactory, source: Path, edits: list, cut: float | None
) -> None:
    data = bytearray(source.read_bytes())
    for where, value in edits:
        data[int(where * len(data))] = value
    if cut is not None:
        data = data[: int(cut * len(data))]
    folder = tmp_path_factory.mktemp("fuzz")
    for sibling in source.parent.iterdir():  # external buffers and images beside it
        if sibling.is_file() and sibling != source:
            shutil.copy(sibling, folder / sibling.name)
    path = _write(folder, source.name, bytes(data))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            mesh = lighting.load_mesh(path, normals="auto")
        except ValueError as e:
            assert str(path) in str(e)
            return
    assert_valid_mesh(mesh)


def test_a_rig_or_an_image_given_as_a_model_says_what_it_is_not_that_it_has_no_f_statement(tmp_path: Path) -> None:
    rig = tmp_path / "room_rig.json"
    rig.write_text(json.dumps({"ambient": [0.1, 0.1, 0.1], "lights": [{"position": [0, 1, 0], "radius": 2.0}]}))
    with pytest.raises(ValueError) as caught:
        lighting.load_mesh(rig)
    assert str(caught.value) == (
        f"{rig}: a light rig, not a model: give it with --lights, or in the panel's rig field and Load rig"
    )
    image = tmp_path / "checker.png"
    shutil.copy(CORPUS / "ply" / "checker.png", image)
    with pytest.raises(ValueError) as caught:
        lighting.load_mesh(image)
    assert str(caught.value).startswith(
        f"{image}: not a model file (its extension .png; models are .obj, .ply, .stl, .off, .gltf, .glb); read as OBJ: "
    )
    plain = tmp_path / "model"  # an OBJ without extension still loads as one
    plain.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    assert lighting.load_mesh(plain).triangle_count == 1


@pytest.mark.parametrize("suffix", [".ply", ".glb", ".gltf"])
def test_a_file_with_vertex_colors_loads_with_a_warning_that_they_are_not_read(tmp_path: Path, suffix: str) -> None:
    """A baked file opened again: its colors are not what is drawn (the lights are), and the user is told."""
    mesh = lighting.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    path = save_mesh(tmp_path / f"lit{suffix}", mesh, np.full((3, 3), 0.5))
    with pytest.warns(lighting.MeshWarning, match=r"its vertex colors are not read"):
        lighting.load_mesh(path)


def test_a_ply_without_vertex_colors_loads_without_that_warning(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        "plain.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", lighting.MeshWarning)
        assert lighting.load_mesh(path).triangle_count == 1
