"""The bundled assets (the room, its rig and texture), read through one accessor.

In an installed copy they are the package data of `app.assets` (the repository's `assets/`
folder, mapped into the wheel by pyproject.toml's package-dir), found with importlib.resources;
in a checkout that is not installed they are that folder itself.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

#: The package the wheel maps the repository's assets/ folder to.
ASSETS_PACKAGE = "app.assets"
#: The repository's own folder, for a checkout run without installing.
_CHECKOUT_ASSETS = Path(__file__).resolve().parents[2] / "assets"


def assets_folder() -> Path:
    """The folder holding the bundled scene.obj, scene.mtl, scene_rig.json and scene_texture.png."""
    try:  # a folder without __init__.py: a namespace package, whose files() joins to a plain path
        scene = Path(str(resources.files(ASSETS_PACKAGE).joinpath("scene.obj")))
    except ModuleNotFoundError:
        return _CHECKOUT_ASSETS
    return scene.parent if scene.is_file() else _CHECKOUT_ASSETS


def bundled(name: str) -> Path:
    """The path of one bundled file, such as "scene.obj"."""
    return assets_folder() / name
