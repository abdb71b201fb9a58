"""glTF 2.0 (`.gltf` JSON with external or embedded buffers, `.glb` binary) into one Mesh.

Every mesh primitive of the default scene (`scene`, else the first; with no scenes, every root
node) is read with its node's transform (matrix, or translation, rotation and scale, composed
down the node tree; normals by the inverse transpose, winding flipped where the transform
mirrors), indexed or not, as triangles, strips or fans (points and lines are left out, with a
warning). Per vertex: POSITION, NORMAL and TEXCOORD_0 (v flipped: glTF's origin is the image's
top left, OpenGL's its bottom left), all accessor component types, normalized or not, strided
buffer views, sparse accessors. The texture is the first primitive's material's base color
texture; an image inside the file (a bufferView, or a data: URI) is written once to the user's
cache folder so that the viewer can open it by path. glTF's JSON parsing is json's; the rest is
numpy: no library reads accessors more plainly, and each check here names the file and element.
"""

from __future__ import annotations

import base64
import binascii
import hashlib
import json
import os
import struct
import urllib.parse
import warnings
from pathlib import Path

import numpy as np

from ..mesh import Mesh
from .files import MeshError, MeshWarning, colors_not_read, read_file, write_atomic
from .polygons import build_mesh, fan_strip, read_mesh_file

#: Largest .gltf/.glb or external buffer read (bytes).
MAX_GLTF_BYTES = 512 * 2**20
#: Most nodes visited (a cycle in `children` would never end otherwise).
MAX_NODES = 100_000
_COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
#: normalized integers map to [-1, 1] or [0, 1] by these divisors (glTF 2.0, 3.11)
_NORMALIZE = {5120: 127.0, 5121: 255.0, 5122: 32767.0, 5123: 65535.0, 5125: None, 5126: None}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
_MODES = {4: "triangles", 5: "strip", 6: "fan"}
#: Required extensions that compress the geometry: without their decoder the accessors hold nothing
#: (a silently wrong mesh), so such a file is refused, naming the extension.
_COMPRESSIONS = {"KHR_draco_mesh_compression": "Draco", "EXT_meshopt_compression": "meshoptimizer"}
#: GLB chunk types: JSON and BIN.
_CHUNKS = (0x4E4F534A, 0x004E4942)
_MIME = {"image/png": ".png", "image/jpeg": ".jpg"}


def load_gltf(path: str | Path, normals: str = "auto") -> Mesh:
    """The default scene of a glTF 2.0 file as one mesh; MeshError naming the file and element."""
    path, data = read_mesh_file(path, normals, MAX_GLTF_BYTES, "a glTF file")
    reader = _Gltf(path, data)
    try:
        return reader.mesh(normals)
    except MeshError:
        raise
    except (KeyError, IndexError, TypeError, ValueError, AttributeError) as e:  # a field of the wrong kind
        raise MeshError(f"{path}: malformed glTF ({type(e).__name__}: {e})") from None


class _Gltf:
    def __init__(self, path: Path, data: bytes) -> None:
        self.path, self.name = path, str(path)
        self.binary: bytes | None = None
        glb = data[:4] == b"glTF" or (0 < len(data) < 4 and b"glTF".startswith(data))  # a GLB cut in its magic
        document = self._glb(data) if glb else data
        try:
            self.doc = json.loads(document.decode("utf-8-sig"))
        except (UnicodeDecodeError, json.JSONDecodeError) as e:
            raise MeshError(f"{path}: not glTF: the JSON does not parse ({e})") from None
        if not isinstance(self.doc, dict):
            raise MeshError(f"{path}: not glTF: the JSON is not an object")
        version = str(self.doc.get("asset", {}).get("version", ""))
        if not version.startswith("2"):
            raise MeshError(f"{path}: glTF version {version or '(none)'}: only glTF 2.0 is read")
        compressed = sorted(set(self.doc.get("extensionsRequired", [])) & set(_COMPRESSIONS))
        if compressed:
            raise MeshError(
                f"{path}: its geometry is compressed with {', '.join(compressed)} ({_COMPRESSIONS[compressed[0]]}), "
                "which this loader does not decode"
            )
        self.buffers: dict[int, bytes] = {}
        self.notes: list[str] = []
        self.colored = False  # a primitive has COLOR_0, which is not read

    def _glb(self, data: bytes) -> bytes:
        if len(data) < 20:
            raise MeshError(f"{self.name}: GLB truncated: {len(data)} bytes")
        _, version, length = struct.unpack_from("<4sII", data)
        if version != 2:
            raise MeshError(f"{self.name}: GLB version {version}: only glTF 2.0 is read")
        if length > len(data):
            raise MeshError(f"{self.name}: GLB truncated: the header says {length} bytes, the file has {len(data)}")
        offset, document = 12, None
        while offset + 8 <= length:
            size, kind = struct.unpack_from("<II", data, offset)
            chunk = data[offset + 8 : offset + 8 + size]
            if len(chunk) < size:
                raise MeshError(f"{self.name}: GLB chunk at byte {offset} truncated")
            if kind == 0x4E4F534A and document is None:
                document = chunk
            elif kind == 0x004E4942 and self.binary is None:
                self.binary = chunk
            offset += 8 + size
            padded = offset + (-size % 4)
            # the next chunk after the padding, unless the writer did not pad (some do not)
            if (padded + 8 <= length and struct.unpack_from("<I", data, padded + 4)[0] in _CHUNKS) or not (
                offset + 8 <= length and struct.unpack_from("<I", data, offset + 4)[0] in _CHUNKS
            ):
                offset = padded
        if document is None:
            raise MeshError(f"{self.name}: GLB without a JSON chunk")
        return document

    @staticmethod
    def _chunk_at(data: bytes, offset: int, length: int) -> bool:
        return offset + 8 <= length and struct.unpack_from("<I", data, offset + 4)[0] in _CHUNKS

    # --- buffers and accessors ---
    def _uri_bytes(self, uri: str, what: str) -> bytes:
        if uri.startswith("data:"):
            head, _, payload = uri.partition(",")
            try:
                return base64.b64decode(payload, validate=False) if head.endswith(";base64") else payload.encode()
            except (binascii.Error, ValueError) as e:
                raise MeshError(f"{self.name}: {what}: bad data URI ({e})") from None
        file = self.path.parent / urllib.parse.unquote(uri)
        try:
            return read_file(file, MAX_GLTF_BYTES, what)
        except ValueError as e:
            raise MeshError(f"{self.name}: {what} {uri!r}: {e}") from None

    def buffer(self, index: int) -> bytes:
        if index not in self.buffers:
            spec = self.doc["buffers"][index]
            if "uri" in spec:
                data = self._uri_bytes(spec["uri"], f"buffer {index}")
            elif index == 0 and self.binary is not None:
                data = self.binary
            else:
                raise MeshError(f"{self.name}: buffer {index} has no uri and there is no GLB binary chunk")
            if len(data) < spec.get("byteLength", 0):
                raise MeshError(f"{self.name}: buffer {index}: {len(data)} bytes, byteLength says {spec['byteLength']}")
            self.buffers[index] = data
        return self.buffers[index]

    def view_bytes(self, index: int) -> tuple[bytes, int, int, int | None]:
        """(buffer, start, length, stride) of a bufferView, checked to lie inside its buffer."""
        view = self.doc["bufferViews"][index]
        data = self.buffer(view["buffer"])
        start, length = int(view.get("byteOffset", 0)), int(view["byteLength"])
        if start < 0 or length < 0 or start + length > len(data):
            raise MeshError(f"{self.name}: bufferView {index} runs past the end of buffer {view['buffer']}")
        return data, start, length, view.get("byteStride")

    def accessor(self, index: int) -> np.ndarray:
        """The accessor's values as float64 (count, width), normalized where it says so."""
        spec = self.doc["accessors"][index]
        component, kind = spec["componentType"], spec["type"]
        if component not in _COMPONENTS or kind not in _WIDTH:
            raise MeshError(f"{self.name}: accessor {index}: component type {component} / type {kind} unknown")
        dtype, width, count = np.dtype(_COMPONENTS[component]), _WIDTH[kind], int(spec["count"])
        if count < 0:
            raise MeshError(f"{self.name}: accessor {index}: negative count")
        if "bufferView" in spec:
            data, start, length, stride = self.view_bytes(spec["bufferView"])
            offset = int(spec.get("byteOffset", 0))
            element = dtype.itemsize * width
            stride = int(stride or element)
            end = offset + (count - 1) * stride + element if count else offset
            if offset < 0 or stride < element or end > length:
                view = spec["bufferView"]
                raise MeshError(
                    f"{self.name}: accessor {index}: {count} elements run past the end of bufferView {view}"
                )
            raw = np.ndarray((count, width), dtype, data, start + offset, (stride, dtype.itemsize))
            values = raw.astype(np.float64)
        else:
            values = np.zeros((count, width))
        if "sparse" in spec:
            values = self._sparse(index, spec["sparse"], values, dtype, width)
        divisor = _NORMALIZE[component] if spec.get("normalized") else None
        if divisor:
            values = np.maximum(values / divisor, -1.0)
        return values

    def _sparse(self, index: int, sparse: dict, values: np.ndarray, dtype: np.dtype, width: int) -> np.ndarray:
        count = int(sparse["count"])
        at = self._plain(sparse["indices"], count, 1, np.dtype(_COMPONENTS[sparse["indices"]["componentType"]]))
        new = self._plain(sparse["values"], count, width, dtype)
        at = at.ravel().astype(np.int64)
        if at.size and (at.min() < 0 or at.max() >= len(values)):
            raise MeshError(f"{self.name}: accessor {index}: a sparse index is out of range")
        values = values.copy()
        values[at] = new
        return values

    def _plain(self, spec: dict, count: int, width: int, dtype: np.dtype) -> np.ndarray:
        data, start, length, _ = self.view_bytes(spec["bufferView"])
        offset = int(spec.get("byteOffset", 0))
        if offset < 0 or offset + count * width * dtype.itemsize > length:
            raise MeshError(f"{self.name}: sparse data runs past the end of bufferView {spec['bufferView']}")
        return np.frombuffer(data, dtype, count * width, start + offset).reshape(count, width).astype(np.float64)

    # --- the scene ---
    def nodes(self) -> list[tuple[int, np.ndarray]]:
        """(mesh index, 4x4 world transform) of every node with a mesh in the default scene."""
        scenes = self.doc.get("scenes") or []
        if scenes:
            roots = scenes[int(self.doc.get("scene", 0))].get("nodes", [])
        else:  # no scene: every node that is no other's child
            children = {c for node in self.doc.get("nodes", []) for c in node.get("children", [])}
            roots = [i for i in range(len(self.doc.get("nodes", []))) if i not in children]
        found, stack, visited = [], [(int(r), np.eye(4)) for r in roots], 0
        while stack:
            index, parent = stack.pop()
            visited += 1
            if visited > MAX_NODES:
                raise MeshError(f"{self.name}: over {MAX_NODES} nodes visited: a cycle in the node tree?")
            node = self.doc["nodes"][index]
            world = parent @ _local_matrix(node)
            if "mesh" in node:
                found.append((int(node["mesh"]), world))
            stack.extend((int(child), world) for child in reversed(node.get("children", [])))
        return found

    def mesh(self, normals: str) -> Mesh:
        positions, vertex_normals, uvs, triangles, textures = [], [], [], [], []
        base = 0
        for mesh_index, world in self.nodes():
            for p, primitive in enumerate(self.doc["meshes"][mesh_index]["primitives"]):
                where = f"mesh {mesh_index} primitive {p}"
                mode = _MODES.get(primitive.get("mode", 4))
                if mode is None:
                    self.notes.append(f"{self.name}: {where}: points or lines (mode {primitive['mode']}), left out")
                    continue
                attributes = primitive["attributes"]
                self.colored = self.colored or "COLOR_0" in attributes
                if "POSITION" not in attributes:
                    raise MeshError(f"{self.name}: {where}: no POSITION attribute")
                local = self.accessor(attributes["POSITION"])[:, :3]
                n = len(local)
                if "indices" in primitive:
                    order = self.accessor(primitive["indices"]).ravel()
                    if order.size and (order.min() < 0 or order.max() >= n):
                        raise MeshError(
                            f"{self.name}: {where}: an index names vertex {int(order.max())} of {n} (0..{n - 1})"
                        )
                    order = order.astype(np.int64)
                else:
                    order = np.arange(n)
                if mode == "triangles":
                    if len(order) % 3:
                        raise MeshError(f"{self.name}: {where}: {len(order)} indices, not three per triangle")
                    tri = order.reshape(-1, 3)
                else:
                    tri = fan_strip(order, mode)
                linear = world[:3, :3]
                if np.linalg.det(linear) < 0:  # a mirroring transform turns the faces inside out
                    tri = tri[:, ::-1]
                with np.errstate(all="ignore"):
                    positions.append(local @ linear.T + world[:3, 3])
                    if "NORMAL" in attributes:
                        given = self.accessor(attributes["NORMAL"])[:, :3]
                        _check_count(self.name, where, "NORMAL", len(given), n)
                        inverse_t = np.linalg.inv(linear).T if np.linalg.det(linear) != 0 else linear
                        vertex_normals.append((given @ inverse_t.T, True))
                    else:
                        vertex_normals.append((np.zeros((n, 3)), False))  # computed from the geometry
                if "TEXCOORD_0" in attributes:
                    uv = self.accessor(attributes["TEXCOORD_0"])[:, :2]
                    _check_count(self.name, where, "TEXCOORD_0", len(uv), n)
                    uvs.append(np.stack([uv[:, 0], 1.0 - uv[:, 1]], axis=1))
                else:
                    uvs.append(None)
                textures.append(self.texture(primitive) if "TEXCOORD_0" in attributes else None)
                triangles.append(tri + base)
                base += n
        if base == 0 or not sum(len(t) for t in triangles):
            raise MeshError(f"{self.name}: no faces: nothing to draw (no triangle primitive in the default scene)")
        all_uvs = None
        if any(uv is not None for uv in uvs):
            all_uvs = np.concatenate(
                [uv if uv is not None else np.zeros((len(p), 2)) for uv, p in zip(uvs, positions, strict=True)]
            )
        given = np.concatenate([np.full(len(n), has) for n, has in vertex_normals])
        file_normals = np.concatenate([n for n, _ in vertex_normals]) if given.any() else None
        texture = next((t for t in textures if t is not None), None)
        if self.colored:
            self.notes.append(colors_not_read(self.name))
        if len({t for t in textures if t is not None}) > 1:
            self.notes.append(f"{self.name}: several base color textures; only the first is drawn (one per mesh)")
        tri = np.concatenate(triangles)
        mesh = build_mesh(
            self.name,
            np.concatenate(positions),
            np.full(len(tri), 3),
            tri.ravel(),
            normals=file_normals,
            uvs=all_uvs,
            mode=normals,
            texture=texture,
            normal_given=given,
        )
        for note in self.notes:
            warnings.warn(note, MeshWarning, stacklevel=3)
        return mesh

    def texture(self, primitive: dict) -> str | None:
        """The path of the primitive's base color image, or None (and a note when it cannot be had)."""
        if "material" not in primitive:
            return None
        material = self.doc["materials"][primitive["material"]]
        info = material.get("pbrMetallicRoughness", {}).get("baseColorTexture")
        if info is None:
            return None
        if info.get("texCoord", 0) != 0:
            self.notes.append(f"{self.name}: the base color texture uses TEXCOORD_{info['texCoord']}: not drawn")
            return None
        source = self.doc["textures"][info["index"]].get("source")
        if source is None:
            return None
        image = self.doc["images"][source]
        if "uri" in image and not image["uri"].startswith("data:"):
            return str(self.path.parent / urllib.parse.unquote(image["uri"]))  # checked by the viewer, as OBJ's
        try:
            if "uri" in image:
                data = self._uri_bytes(image["uri"], f"image {source}")
                mime = image["uri"][5:].split(";")[0].split(",")[0]
            else:
                buffer, start, length, _ = self.view_bytes(image["bufferView"])
                data, mime = buffer[start : start + length], image.get("mimeType", "")
            return str(_cached_image(data, f"{self.path.stem}_image{source}", _MIME.get(mime, ".png")))
        except (MeshError, OSError) as e:
            self.notes.append(f"{self.name}: image {source} cannot be had ({e}): drawn white")
            return None


def _check_count(name: str, where: str, attribute: str, got: int, expected: int) -> None:
    if got != expected:
        raise MeshError(f"{name}: {where}: {attribute} has {got} elements, POSITION {expected}")


def _local_matrix(node: dict) -> np.ndarray:
    """A node's 4x4 transform: its matrix (column-major), or T * R * S."""
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T  # reshape refuses any other count
    t = np.array(node.get("translation", (0, 0, 0)), dtype=np.float64)
    x, y, z, w = np.array(node.get("rotation", (0, 0, 0, 1)), dtype=np.float64)
    s = np.array(node.get("scale", (1, 1, 1)), dtype=np.float64)
    rotation = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    matrix = np.eye(4)
    matrix[:3, :3] = rotation * s
    matrix[:3, 3] = t
    return matrix


def texture_cache() -> Path:
    """Where images embedded in glTF files are written for the viewer: the user's cache folder."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "vertexlight" / "textures"


def _cached_image(data: bytes, stem: str, suffix: str) -> Path:
    """The image bytes as a file named by the model and their hash (written once, atomically)."""
    path = texture_cache() / f"{stem}_{hashlib.sha256(data).hexdigest()[:16]}{suffix}"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, data)
    return path
