"""The format corpus (tests/data/formats/): each file loads with the triangle count trimesh reads
from it (or, where trimesh cannot read it, the count its construction gives, noted), and the
files are what their script writes."""

from __future__ import annotations

import importlib.util
import json
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

import lighting
from lighting.io.load import format_of
from tests.test_properties import assert_valid_mesh

CORPUS = Path(__file__).parent / "data" / "formats"
MANIFEST = json.loads((CORPUS / "MANIFEST.json").read_text())
MESH_SUFFIXES = (".ply", ".stl", ".off", ".gltf", ".glb")


def test_the_manifest_lists_every_corpus_file_with_its_source_licence_and_peer_count() -> None:
    files = {str(p.relative_to(CORPUS)) for p in CORPUS.rglob("*") if p.suffix.lower() in MESH_SUFFIXES}
    assert files == {entry["file"] for entry in MANIFEST}
    assert {format_of(CORPUS / f) for f in files} == {"PLY", "STL", "OFF", "glTF"}
    for entry in MANIFEST:
        assert {"source", "licence", "exercises", "triangles", "trimesh"} <= entry.keys(), entry
        assert entry["triangles"] == entry["trimesh"] or entry.get("note"), entry


def test_the_corpus_files_are_what_their_script_writes(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("make_corpus", CORPUS / "make_corpus.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules["make_corpus"] = module
    spec.loader.exec_module(module)
    module.main(tmp_path)
    written = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file())
    committed = sorted(str(p.relative_to(CORPUS)) for p in CORPUS.rglob("*") if p.is_file())
    assert written == [f for f in committed if f not in ("make_corpus.py", "MANIFEST.json", "README.md")]
    for name in written:
        assert (tmp_path / name).read_bytes() == (CORPUS / name).read_bytes(), name


@pytest.mark.parametrize("entry", MANIFEST, ids=[entry["file"] for entry in MANIFEST])
def test_each_corpus_file_loads_with_the_triangle_count_the_peer_loader_reads(entry: dict) -> None:
    path = CORPUS / entry["file"]
    with warnings.catch_warnings():
        warnings.simplefilter("error", lighting.MeshWarning)  # nothing in these files needs repairing
        mesh = lighting.load_mesh(path)
    assert_valid_mesh(mesh)
    assert mesh.triangle_count == entry["triangles"]
    try:
        peer = len(trimesh.load(path, process=False, force="mesh").faces)
    except Exception:
        peer = None
    assert peer == entry["trimesh"]
    if peer is not None:
        # the same surface: equal total area (the triangulations of a polygon may differ)
        theirs = trimesh.load(path, process=False, force="mesh")
        assert np.isclose(mesh.triangle_areas.sum(), theirs.area, rtol=1e-6)
