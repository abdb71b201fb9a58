"""The lighting baked out: the mesh as drawn with its displayed colors, written to a mesh file.

Shared by `vertexlight bake` and the viewer's panel: the colors are the viewer's own, the engine's
update clamped to [0, 1], for the mesh the scene draws (its current tessellation level).
"""

from __future__ import annotations

import filecmp
import shutil
from pathlib import Path

import numpy as np

import lighting
from app.model.png import timestamped_path
from app.model.resources import assets_folder
from app.model.scene import Scene
from lighting.io.export import save_mesh

#: Formats that name their texture by a path (glTF embeds it).
_TEXTURE_BY_PATH = (".obj", ".ply")


def displayed_colors(scene: Scene) -> np.ndarray:
    """(V, 3) float32 colors of the scene's mesh as drawn: its lights and ambient, clamped to [0, 1]."""
    colors = lighting.Lighting(scene.mesh).update(scene.lights, scene.ambient)
    return np.clip(colors, 0.0, 1.0)


def bake(scene: Scene, out: Path) -> Path:
    """Write the scene's mesh with its displayed colors to `out` (PLY, OBJ, glTF or GLB by extension).
    An OBJ or PLY names its texture by a path: a bundled texture (inside the installed package, which
    an upgrade moves or removes) is copied beside `out`, once the file is written, and named there."""
    mesh, texture = scene.mesh, scene.mesh.texture
    if texture is None or out.suffix.lower() not in _TEXTURE_BY_PATH or not _bundled(Path(texture)):
        return save_mesh(out, mesh, displayed_colors(scene))
    copy = _copy_beside(Path(texture), Path(out))
    beside = lighting.Mesh(mesh.positions, mesh.normals, mesh.triangles, mesh.uvs, copy)
    written = save_mesh(out, beside, displayed_colors(scene))
    if not copy.exists():  # after the file naming it: a refused bake (an MTL of another's) leaves nothing
        shutil.copyfile(texture, copy)
    return written


def _bundled(texture: Path) -> bool:
    """Whether `texture` is one of the bundled assets (the room's)."""
    return texture.resolve().parent == assets_folder().resolve()


def _copy_beside(texture: Path, out: Path) -> Path:
    """Where `texture`'s copy goes in `out`'s folder: its own name, or OUT-STEM_NAME where a different
    file has that name (an identical one is used as it is); ValueError rather than replace a file that differs."""
    for target in (out.parent / texture.name, out.parent / f"{out.stem}_{texture.name}"):
        if not target.exists() or (target.is_file() and filecmp.cmp(texture, target, shallow=False)):
            return target
    raise ValueError(f"{out}: its texture's copy would replace {target}, another file: choose another folder")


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
