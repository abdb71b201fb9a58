"""Writing a mesh with per-vertex colors: the lighting baked out, as asset pipelines do for targets
without dynamic lights.

`save_mesh(path, mesh, colors)`, by the extension of `path`:
- `.ply`: binary little-endian; x, y, z as double (a mesh far from the origin keeps its detail),
  normals and uvs (s, t) as float, `red green blue` as uchar, and MeshLab's `comment TextureFile`;
- `.obj`: `v x y z r g b` (colors in [0, 1], the extension most tools read), `vt`, `vn`, faces
  `f a/a/a`, and an MTL beside it naming the texture when there is one;
- `.gltf` / `.glb`: glTF 2.0, COLOR_0 (float RGB) with the base color texture kept (glTF multiplies
  the two, as the viewer's GL_MODULATE does) and KHR_materials_unlit, since the lighting is in the
  colors; positions as float32 offsets from the mesh's centre, which the node's translation holds
  in float64. A .gltf embeds its buffer and image as data: URIs (one file).
Colors are clamped to [0, 1] (what is displayed) and rounded to 8 bits where the format stores
bytes. Every file is written atomically (lighting.io.files.write_atomic): a reader sees the old
file or the new one.
"""

from __future__ import annotations

import base64
import json
import os
import warnings
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshWarning, read_file, write_atomic

#: Extensions save_mesh writes.
EXPORT_EXTENSIONS = (".ply", ".obj", ".gltf", ".glb")
#: Largest texture embedded in a glTF (bytes), as the viewer reads.
MAX_TEXTURE_BYTES = 256 * 2**20


def save_mesh(path: str | Path, mesh: Mesh, colors: np.ndarray) -> Path:
    """Write `mesh` with `colors` (V, 3), clamped to [0, 1], in the format of `path`'s extension;
    the path written. ValueError for an unknown extension or colors of the wrong shape or not finite;
    OSError (naming `path`) when it cannot be written."""
    path = Path(path)
    colors = np.asarray(colors, dtype=np.float64)
    if colors.shape != (mesh.vertex_count, 3):
        raise ValueError(f"colors: expected shape ({mesh.vertex_count}, 3), got {colors.shape}")
    if not np.isfinite(colors).all():
        raise ValueError("colors: every component must be finite")
    colors = np.clip(colors, 0.0, 1.0)
    suffix = path.suffix.lower()
    if suffix == ".ply":
        write_atomic(path, ply_bytes(mesh, colors, texture_name(mesh, path)))
    elif suffix == ".obj":
        write_obj(path, mesh, colors)
    elif suffix in (".gltf", ".glb"):
        write_atomic(path, gltf_bytes(mesh, colors, binary=suffix == ".glb"))
    else:
        raise ValueError(f"{path}: cannot write {suffix or 'a file without extension'}: use one of "
                         f"{', '.join(EXPORT_EXTENSIONS)}")  # fmt: skip
    return path


def to_bytes(colors: np.ndarray) -> np.ndarray:
    """Colors in [0, 1] as uchar, rounded to the nearest of the 256 steps."""
    return np.rint(np.clip(colors, 0.0, 1.0) * 255.0).astype(np.uint8)


def texture_name(mesh: Mesh, out: Path) -> str | None:
    """The mesh's texture as a path relative to the folder of `out` (absolute when on another drive)."""
    if mesh.texture is None:
        return None
    try:
        return os.path.relpath(os.path.abspath(mesh.texture), os.path.abspath(out.parent))
    except ValueError:  # Windows: another drive
        return os.path.abspath(mesh.texture)


def ply_bytes(mesh: Mesh, colors: np.ndarray, texture: str | None = None) -> bytes:
    """A binary little-endian PLY of the mesh with uchar vertex colors."""
    fields = [("x", "<f8"), ("y", "<f8"), ("z", "<f8"), ("nx", "<f4"), ("ny", "<f4"), ("nz", "<f4")]
    if mesh.uvs is not None:
        fields += [("s", "<f4"), ("t", "<f4")]
    fields += [("red", "u1"), ("green", "u1"), ("blue", "u1")]
    vertices = np.empty(mesh.vertex_count, np.dtype(fields))
    for k, axis in enumerate("xyz"):
        vertices[axis] = mesh.positions[:, k]
        vertices[f"n{axis}"] = mesh.normals[:, k]
    if mesh.uvs is not None:
        vertices["s"], vertices["t"] = mesh.uvs[:, 0], mesh.uvs[:, 1]
    rgb = to_bytes(colors)
    vertices["red"], vertices["green"], vertices["blue"] = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    faces = np.empty(mesh.triangle_count, np.dtype([("n", "u1"), ("v", "<i4", 3)]))
    faces["n"], faces["v"] = 3, mesh.triangles
    names = {"<f8": "double", "<f4": "float", "u1": "uchar"}
    header = ["ply", "format binary_little_endian 1.0", "comment vertexlight: lighting baked into the vertex colors"]
    if texture is not None:
        header.append(f"comment TextureFile {texture}")
    header.append(f"element vertex {mesh.vertex_count}")
    header += [f"property {names[kind]} {name}" for name, kind in fields]
    header += [f"element face {mesh.triangle_count}", "property list uchar int vertex_indices", "end_header", ""]
    return "\n".join(header).encode() + vertices.tobytes() + faces.tobytes()


def write_obj(path: Path, mesh: Mesh, colors: np.ndarray) -> None:
    """An OBJ with `v x y z r g b`, uvs and normals, and an MTL beside it naming the texture."""
    lines = ["# vertexlight: lighting baked into the vertex colors (v x y z r g b)"]
    texture = texture_name(mesh, path)
    if texture is not None:
        lines += [f"mtllib {_escaped(path.with_suffix('.mtl').name)}", "usemtl baked"]
    body = [_rows("v", np.hstack([mesh.positions, colors]), "%.17g %.17g %.17g %.6f %.6f %.6f")]
    if mesh.uvs is not None:
        body.append(_rows("vt", mesh.uvs, "%.9g %.9g"))
    body.append(_rows("vn", mesh.normals, "%.9g %.9g %.9g"))
    one = mesh.triangles + 1
    corner = "%d/%d/%d" if mesh.uvs is not None else "%d//%d"
    per = 3 if mesh.uvs is not None else 2
    faces = np.repeat(one, per, axis=1).reshape(-1, 3 * per)
    body.append(_rows("f", faces, " ".join([corner] * 3)))
    data = ("\n".join(lines) + "\n" + "".join(body)).encode()
    if texture is not None:
        library = path.with_suffix(".mtl")
        if library.exists() and not _written_here(library):
            raise ValueError(
                f"{path}: its material file {library} exists and was not written by a bake (the model's own?):"
                " it is kept; choose another name"
            )
        write_atomic(library, f"{_MTL_MARK}\nnewmtl baked\nKd 1 1 1\nmap_Kd {_escaped(texture)}\n".encode())
    write_atomic(path, data)


#: The first line of a baked OBJ's material file: a bake replaces only a file that begins with it.
_MTL_MARK = "# vertexlight: the material of a baked OBJ"


def _written_here(library: Path) -> bool:
    """Whether an existing MTL file is one a bake wrote (its first line `_MTL_MARK`)."""
    try:
        with open(library, "rb") as f:
            return f.readline().rstrip(b"\r\n") == _MTL_MARK.encode()
    except OSError:
        return False


def _escaped(name: str) -> str:
    """A file name as OBJ and MTL read it: spaces escaped with a backslash."""
    return name.replace("\\", "/").replace(" ", "\\ ")


def _rows(keyword: str, values: np.ndarray, form: str) -> str:
    if len(values) == 0:
        return ""
    fmt = f"{keyword} {form}\n"
    return (fmt * len(values)) % tuple(values.ravel().tolist())


def gltf_bytes(mesh: Mesh, colors: np.ndarray, binary: bool) -> bytes:
    """glTF 2.0 (JSON with a data: URI buffer, or GLB) of the mesh with COLOR_0 and its texture."""
    centre = mesh.bounds.mean(axis=0)
    arrays = [
        ("POSITION", (mesh.positions - centre).astype("<f4"), "VEC3", 5126),
        ("NORMAL", mesh.normals.astype("<f4"), "VEC3", 5126),
    ]
    if mesh.uvs is not None:  # glTF's v runs down the image
        arrays.append(("TEXCOORD_0", np.stack([mesh.uvs[:, 0], 1.0 - mesh.uvs[:, 1]], 1).astype("<f4"), "VEC2", 5126))
    arrays.append(("COLOR_0", colors.astype("<f4"), "VEC3", 5126))
    arrays.append(("indices", mesh.triangles.astype("<u4").ravel(), "SCALAR", 5125))
    blob, views, accessors, attributes = bytearray(), [], [], {}
    for name, values, kind, component in arrays:
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": values.nbytes})
        if name != "indices":
            views[-1]["target"] = 34962
        accessor = {"bufferView": len(views) - 1, "componentType": component, "count": len(values), "type": kind}
        if name == "POSITION":
            accessor |= {"min": values.min(axis=0).tolist(), "max": values.max(axis=0).tolist()}
        accessors.append(accessor)
        blob += values.tobytes()
        blob += b"\0" * (-len(blob) % 4)
        if name != "indices":
            attributes[name] = len(accessors) - 1
    material: dict = {
        "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 1], "metallicFactor": 0.0, "roughnessFactor": 1.0},
        "extensions": {"KHR_materials_unlit": {}},
    }
    doc: dict = {
        "asset": {"version": "2.0", "generator": "vertexlight bake"},
        "extensionsUsed": ["KHR_materials_unlit"],
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": centre.tolist()}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": len(accessors) - 1, "material": 0}]}],
        "materials": [material],
        "accessors": accessors,
        "bufferViews": views,
    }
    image = _texture_bytes(mesh) if mesh.uvs is not None else None
    if image is not None:
        data, mime = image
        views.append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(data)})
        blob += data
        blob += b"\0" * (-len(blob) % 4)
        doc["images"] = [{"bufferView": len(views) - 1, "mimeType": mime}]
        doc["samplers"] = [{"magFilter": 9729, "minFilter": 9987}]
        doc["textures"] = [{"source": 0, "sampler": 0}]
        material["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    doc["buffers"] = [{"byteLength": len(blob)}]
    if not binary:
        doc["buffers"][0]["uri"] = "data:application/octet-stream;base64," + base64.b64encode(blob).decode()
        return json.dumps(doc, indent=1).encode()
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    chunks = len(text).to_bytes(4, "little") + b"JSON" + text + len(blob).to_bytes(4, "little") + b"BIN\0" + blob
    return b"glTF" + (2).to_bytes(4, "little") + (12 + len(chunks)).to_bytes(4, "little") + chunks


def _texture_bytes(mesh: Mesh) -> tuple[bytes, str] | None:
    """The texture file's bytes and MIME type for embedding (PNG and JPEG, as glTF allows), or None
    with a warning when it cannot be read or is of another kind."""
    try:
        data = read_file(Path(mesh.texture), MAX_TEXTURE_BYTES, "a texture") if mesh.texture else None
    except ValueError as e:
        warnings.warn(f"texture {mesh.texture} not embedded ({e})", MeshWarning, stacklevel=3)
        return None
    if data is None:
        return None
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        return data, "image/png"
    if data[:3] == b"\xff\xd8\xff":
        return data, "image/jpeg"
    warnings.warn(f"texture {mesh.texture} not embedded (glTF holds PNG or JPEG images)", MeshWarning, stacklevel=3)
    return None
