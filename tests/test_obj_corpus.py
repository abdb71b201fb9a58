"""Public OBJ test files (tinyobjloader, assimp, trimesh) load as the peers agree, or fail as verified.

tests/data/obj/manifest.json names each file's repository, path, commit and licence, and its
outcome: the triangle count trimesh (and the file's own test suite) agree on, or the error and
line we give, with a note on what the peers do where they differ.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import pytest

from lighting import ObjError, load_obj
from lighting.io.obj import ObjWarning
from tests.test_properties import assert_valid_mesh

CORPUS = Path(__file__).parent / "data" / "obj"
MANIFEST = json.loads((CORPUS / "manifest.json").read_text())
#: Files written for this project's own tests (not from a loader's corpus, so not in the manifest).
OWN = "own"


def test_manifest_lists_every_corpus_file_with_its_source_and_outcome():
    paths = (p.relative_to(CORPUS) for p in CORPUS.rglob("*") if p.suffix.lower() == ".obj")
    files = {str(p) for p in paths if p.parts[0] != OWN}
    assert files == {entry["file"] for entry in MANIFEST}
    assert len(files) >= 40
    for entry in MANIFEST:
        assert {"repository", "path", "commit", "licence"} <= entry.keys(), entry
        assert ("triangles" in entry) != ("error" in entry), entry
        assert ("triangles" in entry and entry["triangles"] == entry["trimesh"]) or entry.get("note"), entry


@pytest.mark.parametrize("entry", MANIFEST, ids=[entry["file"] for entry in MANIFEST])
def test_corpus_file_gives_its_verified_outcome(entry):
    path = CORPUS / entry["file"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ObjWarning)  # missing libraries and textures of the originals
        if "error" in entry:
            with pytest.raises(ObjError) as caught:
                load_obj(path)
            line = entry["error"]["line"]
            assert caught.value.line == line
            assert str(caught.value) == f"{path}{'' if line is None else f':{line}'}: {entry['error']['message']}"
            return
        mesh = load_obj(path)
    assert mesh.triangle_count == entry["triangles"]
    assert_valid_mesh(mesh)
