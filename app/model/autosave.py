"""Light edits kept across quitting: the rig of a scene as the user left it, in the user's folder.

Quitting (Ctrl+Q or the window's close button) with lights or ambient that differ from the rig
last loaded or saved writes them to `autosave_path` (the user's state folder, one file per scene
path): never over the scene's own rig, which may be the one shipped with the program. The next
open of the same scene restores them and the status line says so; quitting with nothing unsaved
removes the file. No GL.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from app.model.scene import Scene
from lighting.io.rig import save_rig

#: The folder under the user's state folder ($XDG_STATE_HOME, else ~/.local/state) holding them.
FOLDER = Path("vertexlight") / "unsaved"


def user_folder() -> Path:
    """Where unsaved light edits are kept: $XDG_STATE_HOME/vertexlight/unsaved (XDG base directories)."""
    state = os.environ.get("XDG_STATE_HOME")
    base = Path(state) if state and Path(state).is_absolute() else Path.home() / ".local" / "state"
    return base / FOLDER


def autosave_path(scene_path: Path, folder: Path) -> Path:
    """The file of `scene_path`'s unsaved lights in `folder`: its name and a digest of its full path
    (two scene.obj in different folders do not share one)."""
    resolved = str(Path(scene_path).resolve())
    digest = hashlib.sha256(resolved.encode("utf-8", "surrogateescape")).hexdigest()[:12]
    return folder / f"{Path(scene_path).stem}-{digest}_rig.json"


def keep_unsaved(scene: Scene, folder: Path) -> Path | None:
    """On quitting: the scene's lights into its autosave file when they are not saved (the path
    written), else that file removed (None). An error is said on the returned path's absence only:
    quitting must not fail for it."""
    if scene.path is None:
        return None
    path = autosave_path(scene.path, folder)
    if not scene.unsaved:
        path.unlink(missing_ok=True)
        return None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_rig(path, scene.rig())
    except (OSError, ValueError):
        return None
    return path


def restore_unsaved(scene: Scene, folder: Path) -> bool:
    """On opening: the lights the user left unsaved in this scene, if any, put back (undoable: one
    Ctrl+Z returns to the scene's own rig) and said in the status line; True when restored."""
    if scene.path is None:
        return False
    path = autosave_path(scene.path, folder)
    if not path.is_file():
        return False
    rig = scene.read_rig_file(path, "unsaved lights of the last session not restored")
    if rig is None:
        return False
    scene.apply_rig(rig)
    scene.notify(f"restored the unsaved lights of the last session ({path}); Ctrl+Z returns to the scene's rig")
    return True
