"""`load_mesh(path)`: any mesh file the core reads, chosen by its extension, or its content where
the extension is unknown or says something the first bytes contradict (a PLY named .obj).

Formats: OBJ (with its MTL texture), PLY, STL, OFF, glTF 2.0 (.gltf, .glb). Each loader refuses
what cannot be drawn with a ValueError naming the file (ObjError for OBJ, MeshError for the others)
and reports repairs as MeshWarning (ObjWarning for OBJ, a kind of MeshWarning).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from ..mesh import Mesh
from .files import MeshError
from .gltf import load_gltf
from .obj import ObjError, load_obj
from .off import load_off
from .ply import load_ply
from .polygons import check_normals_choice
from .stl import load_stl

#: Each format's loader and the extensions it is chosen by (lower case).
FORMATS: dict[str, tuple[Callable[..., Mesh], tuple[str, ...]]] = {
    "OBJ": (load_obj, (".obj",)),
    "PLY": (load_ply, (".ply",)),
    "STL": (load_stl, (".stl",)),
    "OFF": (load_off, (".off",)),
    "glTF": (load_gltf, (".gltf", ".glb")),
}
#: Every extension load_mesh knows, for file dialogs and --help.
EXTENSIONS = tuple(e for _, extensions in FORMATS.values() for e in extensions)


def sniff(head: bytes) -> str | None:
    """The format the first bytes of a file prove, or None: PLY, GLB and OFF start with their
    magic words; ASCII STL with `solid` and a `facet` soon after; a glTF document is JSON."""
    stripped = head.lstrip(b"\xef\xbb\xbf \t\r\n")
    if head[:4] == b"glTF" or (stripped[:1] == b"{" and b'"asset"' in head):
        return "glTF"
    if stripped[:3] == b"ply" and stripped[3:4] in (b"\n", b"\r", b" "):
        return "PLY"
    first = stripped.split(None, 1)[0] if stripped else b""
    if first.endswith(b"OFF") and len(first) <= 8:
        return "OFF"
    if stripped[:5].lower() == b"solid" and b"facet" in head.lower():
        return "STL"
    return None


def format_of(path: Path) -> str:
    """The format `path` is read as: what its content proves, else what its extension says, else OBJ."""
    try:
        with open(path, "rb") as f:
            head = f.read(512) if path.is_file() else b""
    except OSError:
        head = b""
    found = sniff(head)
    if found is not None:
        return found
    suffix = path.suffix.lower()
    return next((name for name, (_, extensions) in FORMATS.items() if suffix in extensions), "OBJ")


def load_mesh(path: str | Path, normals: str = "auto") -> Mesh:
    """The mesh in an OBJ, PLY, STL, OFF or glTF 2.0 file (see the module notes).

    `normals`: "auto" takes the file's normals where it has them and makes smooth ones split at
    the crease angle where it has none; "smooth" or "flat" computes them for every face."""
    check_normals_choice(normals)
    path = Path(path)
    loader, _ = FORMATS[format_of(path)]
    try:
        return loader(path, normals=normals)
    except ObjError as e:
        if path.suffix.lower() in EXTENSIONS or not path.is_file():
            raise
        raise MeshError(not_a_model(path, e)) from e


def not_a_model(path: Path, error: ObjError) -> str:
    """Why a file of no mesh extension that OBJ refuses is no model: a light rig (dropped on the
    window or given as SCENE) is named as one, anything else (an image) says which extensions the
    loader reads; not "no faces: nothing to draw (a mesh needs at least one 'f' statement)"."""
    try:
        with open(path, "rb") as f:
            head = f.read(4096)
    except OSError:
        head = b""
    if head.lstrip(b"\xef\xbb\xbf \t\r\n")[:1] == b"{" and b'"lights"' in head:
        return f"{path}: a light rig, not a model: give it with --lights, or in the panel's rig field and Load rig"
    detail = str(error).removeprefix(str(path)).lstrip(":0123456789 ")
    kind = f"its extension {path.suffix}" if path.suffix else "it has no extension"
    return f"{path}: not a model file ({kind}; models are {', '.join(EXTENSIONS)}); read as OBJ: {detail}"
