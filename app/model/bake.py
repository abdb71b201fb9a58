"""The lighting baked out: the mesh as drawn with its displayed colors, written to a mesh file.

Shared by `vertexlight bake` and the viewer's panel: the colors are the viewer's own, the engine's
update clamped to [0, 1], for the mesh the scene draws (its current tessellation level).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

import lighting
from app.model.png import timestamped_path
from app.model.scene import Scene
from lighting.io.export import save_mesh


def displayed_colors(scene: Scene) -> np.ndarray:
    """(V, 3) float32 colors of the scene's mesh as drawn: its lights and ambient, clamped to [0, 1]."""
    colors = lighting.Lighting(scene.mesh).update(scene.lights, scene.ambient)
    return np.clip(colors, 0.0, 1.0)


def bake(scene: Scene, out: Path) -> Path:
    """Write the scene's mesh with its displayed colors to `out` (PLY, OBJ, glTF or GLB by extension)."""
    return save_mesh(out, scene.mesh, displayed_colors(scene))


def bake_into_folder(scene: Scene, suffix: str = ".ply") -> Path | None:
    """The panel's Bake button: the scene baked as STEM_lit-TIME.ply in the screenshot folder (the
    current directory by default); the outcome, or why it failed, goes to the status line."""
    stem = f"{scene.path.stem if scene.path else 'vertexlight'}_lit"
    path = timestamped_path(stem, scene.screenshot_folder, suffix=suffix)
    try:
        bake(scene, path)
    except (OSError, ValueError) as e:
        scene.notify(f"bake not saved: {e}", error=True)
        return None
    scene.notify(f"lighting baked into {path} ({scene.mesh.triangle_count:,} triangles, vertex colors)")
    return path
