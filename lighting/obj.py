"""OBJ/MTL loading (placeholder: being written)."""

from __future__ import annotations

from pathlib import Path

from .mesh import Mesh


class ObjError(ValueError):
    """A malformed OBJ or MTL file; the message names the file and line."""


def load_obj(path: str | Path) -> Mesh:
    raise NotImplementedError
