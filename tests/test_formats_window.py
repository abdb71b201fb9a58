"""The viewer opens every format the loader reads, lit and framed: a screenshot of a corpus file of
each format shows the model's lit surface in the view, beside the panel."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from app.main import main

pytestmark = pytest.mark.window
CORPUS = Path(__file__).parent / "data" / "formats"
FILES = ["ply/grid_binary_le_normals_uvs.ply", "stl/sphere_binary_solid_header.stl", "off/cube_quads_colors.off"]
FILES += ["gltf/sphere_interleaved_image.glb", "gltf/box_external/box.gltf"]


@pytest.mark.parametrize("name", FILES)
def test_the_viewer_opens_a_file_of_each_format_lit_and_framed(
    name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))  # the GLB's image goes to the cache
    shot = tmp_path / "shot.png"
    assert main([str(CORPUS / name), "--screenshot", str(shot), "--size", "640x360"]) == 0
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=float)
    view = pixels[40:-40, 380:-40]  # right of the panel, inside the frame's margins
    background = np.median(pixels[5:15, -15:-5].reshape(-1, 3), axis=0)
    surface = np.abs(view - background).max(axis=2) > 40
    assert 0.05 < surface.mean() < 0.98, f"{surface.mean():.1%} of the view shows the model"
    lit = view[surface].max(axis=1)
    assert lit.max() >= 150 and np.median(lit) > 50  # lit where a light reaches it, not a dark silhouette
