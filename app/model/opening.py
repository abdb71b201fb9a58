"""Opening another model in the same window (a file dropped on it, the panel's Open field).

The new scene is loaded as at start (`load_scene`: any format, its rig beside it or the default
rig); the viewer's preferences carry over (panel shown, culling, view mode, screenshot folder,
target error) and so does the list of recent files. A file that cannot be opened leaves the
current scene as it was, with a red status line saying why.
"""

from __future__ import annotations

from pathlib import Path

from app.model.scene import Scene, load_scene
from lighting.io.files import named
from lighting.io.rig import RigError

#: How many recently opened files the panel offers.
RECENT_FILES = 8


def open_scene(current: Scene, path: Path, aspect: float) -> Scene | None:
    """The scene of `path`, carrying `current`'s preferences and recent files; None (and a red
    notice on `current`) when it cannot be opened."""
    path = Path(path)
    try:
        scene = load_scene(path, aspect=aspect)
    except (RigError, OSError, ValueError) as e:
        kept = current.path.name if current.path else "the current scene"
        current.notify(f"cannot open {named(path, e)}; {kept} kept", error=True)
        return None
    scene.show_panel, scene.cull_back_faces = current.show_panel, current.cull_back_faces
    scene.screenshot_folder, scene.target_error = current.screenshot_folder, current.target_error
    scene.set_view_mode(current.view_mode)
    scene.recent_files = recent_files(current, path)
    if scene.notice is None:
        scene.notify(f"opened {path}")
    return scene


def recent_files(current: Scene, opened: Path) -> list[Path]:
    """The recent files after opening `opened`: it first, then the current scene's file and the rest."""
    seen: list[Path] = [opened]
    for path in [current.path, *current.recent_files]:
        if path is not None and path not in seen:
            seen.append(path)
    return seen[:RECENT_FILES]
