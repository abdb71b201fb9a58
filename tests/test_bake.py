"""`vertexlight bake`: the mesh as drawn written with its displayed colors, PLY, OBJ, glTF and GLB,
read back by trimesh with the same triangles and colors within 1/255; atomic; refusals are one line."""

from __future__ import annotations

import json
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh
from PIL import Image
from plyfile import PlyData

import lighting
from app.bake import main as bake_main
from app.model.bake import bake_into_folder, displayed_colors
from app.model.scene import DEFAULT_SCENE, Edit, load_scene
from lighting.io.export import save_mesh

FORMATS = (".ply", ".obj", ".glb", ".gltf")
with Image.open(DEFAULT_SCENE.with_name("scene_texture.png")) as _image:
    TEXTURE_SIZE = _image.size


@pytest.fixture
def plain_scene(tmp_path: Path) -> Path:
    """The bundled room without its texture and uvs: trimesh then reads vertex colors as its visual."""
    text = re.sub(r"(\d+)/\d+/(\d+)", r"\1//\2", DEFAULT_SCENE.read_text())
    plain = "\n".join(line for line in text.splitlines() if not line.startswith(("mtllib", "usemtl", "vt ")))
    path = tmp_path / "room.obj"
    path.write_text(plain + "\n")
    shutil.copy(DEFAULT_SCENE.with_name("scene_rig.json"), tmp_path / "room_rig.json")
    return path


#: A baked file read back holds vertex colors, which loading says are not read (the lights color a mesh).
pytestmark = pytest.mark.filterwarnings("ignore:.*its vertex colors are not read")


def _read_back(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray, trimesh.Trimesh]:
    """(vertices, faces, colors in [0, 1], the mesh) as trimesh reads them: vertex colors as its color
    visual, or beside a texture or glTF material as the vertex attribute "color" (glTF: in the node's frame)."""
    loaded = trimesh.load(path, process=False)
    offset = np.zeros(3)
    if isinstance(loaded, trimesh.Scene):
        (node,) = loaded.graph.nodes_geometry
        transform, name = loaded.graph[node]
        loaded, offset = loaded.geometry[name], transform[:3, 3]
    visual = loaded.visual
    if isinstance(visual, trimesh.visual.ColorVisuals):
        colors = np.asarray(visual.vertex_colors)[:, :3] / 255.0
    else:
        colors = np.asarray(visual.vertex_attributes["color"], dtype=float)[:, :3]
    return np.asarray(loaded.vertices) + offset, np.asarray(loaded.faces), colors, loaded


@pytest.mark.parametrize("suffix", FORMATS)
def test_a_baked_file_reads_back_in_trimesh_with_the_same_triangles_and_the_displayed_colors(
    plain_scene: Path, tmp_path: Path, suffix: str, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / f"lit{suffix}"
    assert bake_main([str(plain_scene), "--out", str(out)]) == 0
    assert f"into {out}" in capsys.readouterr().out
    scene = load_scene(plain_scene)
    expected = displayed_colors(scene)
    assert expected.max() > 0.5 and expected.min() < 0.3  # lit, with shadows: colors that differ
    vertices, faces, colors, _ = _read_back(out)
    np.testing.assert_array_equal(faces, scene.mesh.triangles)
    np.testing.assert_allclose(vertices, scene.mesh.positions, atol=1e-5)
    assert np.abs(colors - expected).max() <= 1 / 255 + 1e-9


def test_a_textured_scene_keeps_its_texture_and_colors_in_every_format(tmp_path: Path) -> None:
    scene = load_scene(DEFAULT_SCENE)
    expected = displayed_colors(scene)
    for suffix in FORMATS:
        assert bake_main([str(DEFAULT_SCENE), "--out", str(tmp_path / f"lit{suffix}")]) == 0
    # glTF: COLOR_0 beside the texture, the image embedded
    for suffix in (".glb", ".gltf"):
        _, faces, colors, peer = _read_back(tmp_path / f"lit{suffix}")
        assert np.abs(colors - expected).max() <= 1 / 255
        assert peer.visual.material.baseColorTexture.size == TEXTURE_SIZE
        np.testing.assert_array_equal(faces, scene.mesh.triangles)
    # PLY: uchar colors and the texture named; OBJ: v x y z r g b and an MTL naming it
    ply = PlyData.read(tmp_path / "lit.ply")
    rgb = np.stack([ply["vertex"][c] for c in ("red", "green", "blue")], axis=1) / 255.0
    assert np.abs(rgb - expected).max() <= 1 / 255 + 1e-9
    again = lighting.load_mesh(tmp_path / "lit.ply")
    copy = tmp_path / "scene_texture.png"  # the bundled texture copied beside the baked files
    assert Path(again.texture).resolve() == copy.resolve()
    assert copy.read_bytes() == DEFAULT_SCENE.with_name("scene_texture.png").read_bytes()
    rows = [line.split()[1:] for line in (tmp_path / "lit.obj").read_text().splitlines() if line.startswith("v ")]
    assert np.abs(np.array(rows, float)[:, 3:] - expected).max() <= 1e-6
    obj = lighting.load_mesh(tmp_path / "lit.obj")
    assert Path(obj.texture).resolve() == copy.resolve()
    for suffix in FORMATS:  # and our own loader reads each back as the same mesh
        mesh = lighting.load_mesh(tmp_path / f"lit{suffix}")
        assert mesh.triangle_count == scene.mesh.triangle_count
        np.testing.assert_allclose(np.sort(mesh.positions, axis=0), np.sort(scene.mesh.positions, axis=0), atol=1e-5)


def test_bake_writes_the_tessellation_asked_for_lit_as_the_viewer_lights_it(plain_scene: Path, tmp_path: Path) -> None:
    out = tmp_path / "fine.ply"
    assert bake_main([str(plain_scene), "--out", str(out), "--max-edge", "1.5"]) == 0
    scene = load_scene(plain_scene)
    assert scene.show_level(1.5)
    _, faces, colors, _ = _read_back(out)
    assert len(faces) == scene.mesh.triangle_count > load_scene(plain_scene).mesh.triangle_count
    assert np.abs(colors - displayed_colors(scene)).max() <= 1 / 255 + 1e-9


def test_a_bake_that_fails_while_writing_leaves_the_old_file_whole(
    plain_scene: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture
) -> None:
    out = tmp_path / "lit.glb"
    out.write_bytes(b"the previous bake")

    def full_disk(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", full_disk)
    assert bake_main([str(plain_scene), "--out", str(out)]) == 2
    assert out.read_bytes() == b"the previous bake"
    assert list(tmp_path.glob(".lit.glb.*")) == []  # no temporary file left
    assert "No space left on device" in capsys.readouterr().err


def test_bake_refuses_an_unknown_extension_a_missing_folder_and_a_bad_scene_with_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    with pytest.raises(SystemExit) as exit_:
        bake_main(["--out", str(tmp_path / "lit.fbx")])
    assert exit_.value.code == 2
    assert "expected a file ending in .ply, .obj, .gltf, .glb, got" in capsys.readouterr().err
    assert bake_main(["--out", str(tmp_path / "missing" / "lit.ply")]) == 2
    assert f"no directory {tmp_path / 'missing'}" in capsys.readouterr().err
    bad = tmp_path / "bad.stl"
    bad.write_text("solid x\nendsolid x\n")
    assert bake_main([str(bad), "--out", str(tmp_path / "lit.ply")]) == 2
    assert (
        capsys.readouterr().err == f"vertexlight bake: error: cannot load {bad}: no faces: nothing to draw (no facet)\n"
    )
    assert not (tmp_path / "lit.ply").exists()


def test_save_mesh_clamps_colors_to_what_is_displayed_and_refuses_colors_that_are_not_finite(tmp_path: Path) -> None:
    mesh = lighting.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    save_mesh(tmp_path / "c.ply", mesh, [[2.0, -1.0, 0.5], [1.0, 0.0, 0.25], [0.0, 0.0, 0.0]])
    vertex = PlyData.read(tmp_path / "c.ply")["vertex"]
    assert (vertex["red"].tolist(), vertex["green"].tolist(), vertex["blue"].tolist()) == (
        [255, 255, 0],
        [0, 0, 0],
        [128, 64, 0],
    )
    with pytest.raises(ValueError, match="colors: every component must be finite"):
        save_mesh(tmp_path / "n.ply", mesh, [[np.nan, 0, 0]] * 3)
    with pytest.raises(ValueError, match=r"colors: expected shape \(3, 3\)"):
        save_mesh(tmp_path / "n.ply", mesh, [[0, 0, 0]])


def test_a_baked_gltf_keeps_a_far_mesh_exact_by_holding_its_centre_in_the_node(tmp_path: Path) -> None:
    far = np.array([[1e6, 0, 0], [1e6 + 0.01, 0, 0], [1e6, 0.01, 0]])
    mesh = lighting.Mesh(far, [[0, 0, 1]] * 3, [[0, 1, 2]])
    save_mesh(tmp_path / "far.gltf", mesh, np.ones((3, 3)))
    doc = json.loads((tmp_path / "far.gltf").read_text())
    assert doc["nodes"][0]["translation"][0] == pytest.approx(1e6 + 0.005)
    back = lighting.load_mesh(tmp_path / "far.gltf")
    np.testing.assert_allclose(np.sort(back.positions, axis=0), np.sort(far, axis=0), rtol=0, atol=1e-9)


def test_the_panels_bake_edit_writes_a_timestamped_ply_in_the_folder_or_says_why_not(tmp_path: Path) -> None:
    scene = load_scene(DEFAULT_SCENE)
    scene.screenshot_folder = tmp_path
    scene.apply([Edit(bake_into_folder), Edit(bake_into_folder)])
    written = sorted(tmp_path.glob("scene_lit-*.ply"))
    assert len(written) == 2  # the second in the same second gets its own name
    newest = max(written, key=lambda p: p.stat().st_mtime_ns)
    assert scene.notice.text.startswith(f"lighting baked into {newest} ") and not scene.notice.error
    assert all(PlyData.read(p)["vertex"].count == scene.mesh.vertex_count for p in written)
    scene.screenshot_folder = tmp_path / "gone"
    scene.apply([Edit(bake_into_folder)])
    assert scene.notice.error and scene.notice.text.startswith("bake not saved:")


@pytest.mark.parametrize("suffix", [".ply", ".obj"])
def test_bake_refuses_to_write_over_the_model_it_bakes_leaving_the_file_as_it_was(
    tmp_path: Path, suffix: str, capsys: pytest.CaptureFixture
) -> None:
    model = tmp_path / f"cube{suffix}"
    save_mesh(model, lighting.load_mesh(DEFAULT_SCENE), np.zeros((lighting.load_mesh(DEFAULT_SCENE).vertex_count, 3)))
    before = model.read_bytes()
    for out in (model, tmp_path / "." / model.name):
        assert bake_main([str(model), "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err == (
            f"vertexlight bake: error: cannot write {out}: it would replace {model}, which the bake reads; "
            "choose another --out\n"
        )
    assert model.read_bytes() == before


def test_bake_refuses_an_obj_whose_mtl_beside_it_would_replace_the_scenes_texture(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    mesh = lighting.load_mesh(DEFAULT_SCENE)
    texture = tmp_path / "lit.mtl"  # a texture file that happens to share the baked OBJ's MTL name
    shutil.copy(mesh.texture, texture)
    model = tmp_path / "room.ply"
    save_mesh(
        model,
        lighting.Mesh(mesh.positions, mesh.normals, mesh.triangles, mesh.uvs, texture),
        np.zeros((mesh.vertex_count, 3)),
    )
    before = texture.read_bytes()
    assert bake_main([str(model), "--out", str(tmp_path / "lit.obj")]) == 2
    assert f"it would replace {texture}" in capsys.readouterr().err
    assert texture.read_bytes() == before
    assert bake_main([str(model), "--out", str(tmp_path / "other.obj")]) == 0  # another name is written


def test_bake_keeps_a_material_file_it_did_not_write_and_replaces_its_own(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """`--out scene.obj` beside a model whose `mtllib` is scene.mtl: the model's material file is kept,
    byte for byte, and nothing is written; a bake's own MTL (an earlier bake to that name) is replaced."""
    folder = tmp_path / "room"
    shutil.copytree(DEFAULT_SCENE.parent, folder)
    model = folder / "room2.obj"
    shutil.copy(folder / DEFAULT_SCENE.name, model)  # its mtllib names scene.mtl
    library = folder / "scene.mtl"
    before = library.read_bytes()
    out = folder / "scene.obj"
    out.unlink()
    assert bake_main([str(model), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"its material file {library} exists and was not written by a bake" in err, err
    assert library.read_bytes() == before and not out.exists()
    other = folder / "lit.obj"
    for _ in range(2):  # the second bake replaces the first one's MTL
        assert bake_main([str(model), "--out", str(other)]) == 0
    assert "map_Kd" in (folder / "lit.mtl").read_text()


@pytest.mark.parametrize("suffix", [".obj", ".ply"])
def test_a_bake_of_the_bundled_room_copies_its_texture_beside_the_file_instead_of_naming_the_package(
    tmp_path: Path, suffix: str
) -> None:
    """An OBJ's or PLY's texture is a path: the bundled one (inside the installed package) is copied
    beside the baked file and named there; a user's different file of that name is kept."""
    texture = DEFAULT_SCENE.with_name("scene_texture.png")
    out = tmp_path / f"lit{suffix}"
    assert bake_main([str(DEFAULT_SCENE), "--out", str(out)]) == 0
    copy = tmp_path / "scene_texture.png"
    assert copy.read_bytes() == texture.read_bytes()
    named = (tmp_path / "lit.mtl").read_text() if suffix == ".obj" else out.read_bytes()[:2000].decode("latin-1")
    assert ("map_Kd scene_texture.png" if suffix == ".obj" else "comment TextureFile scene_texture.png") in named
    assert ".." not in named
    assert bake_main([str(DEFAULT_SCENE), "--out", str(out)]) == 0  # again: the identical copy is used
    copy.write_bytes(b"the user's own image")
    assert bake_main([str(DEFAULT_SCENE), "--out", str(out)]) == 0
    assert copy.read_bytes() == b"the user's own image"
    assert (tmp_path / "lit_scene_texture.png").read_bytes() == texture.read_bytes()


def test_a_refused_bake_of_the_bundled_room_leaves_no_copy_of_its_texture(tmp_path: Path, capsys) -> None:
    """The MTL beside --out is another's: the bake is refused, and neither the texture's copy nor the OBJ is left."""
    (tmp_path / "lit.mtl").write_text("newmtl theirs\n")
    assert bake_main([str(DEFAULT_SCENE), "--out", str(tmp_path / "lit.obj")]) == 2
    assert "was not written by a bake" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lit.mtl"]
