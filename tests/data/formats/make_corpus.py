"""Writes the format corpus in this folder: small files of each format in the encodings and
layouts real exporters use (ASCII, binary of both byte orders, polygons, per-corner uvs, external
and embedded buffers and images, node transforms, strips, unpadded GLB chunks), written here by
hand, byte by byte, independently of lighting.io.export. `python tests/data/formats/make_corpus.py`
rewrites them; tests/test_formats_corpus.py checks they are what this script writes.
"""

from __future__ import annotations

import base64
import json
import math
import struct
import sys
import zlib
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent


def cube() -> tuple[np.ndarray, list[list[int]]]:
    """8 corners and 6 outward quads of the cube [-1, 1]^3."""
    p = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    return p, quads


def sphere(rings: int = 8, segments: int = 12) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere of radius 1: positions and outward triangles (poles shared)."""
    points = [[0.0, 0.0, 1.0]]
    for i in range(1, rings):
        theta = math.pi * i / rings
        for j in range(segments):
            phi = 2 * math.pi * j / segments
            points.append([math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)])
    points.append([0.0, 0.0, -1.0])
    tris, last = [], len(points) - 1
    for j in range(segments):
        tris.append([0, 1 + j, 1 + (j + 1) % segments])
        a, b = 1 + (rings - 2) * segments + j, 1 + (rings - 2) * segments + (j + 1) % segments
        tris.append([last, b, a])
    for i in range(rings - 2):
        for j in range(segments):
            a, b = 1 + i * segments + j, 1 + i * segments + (j + 1) % segments
            c, d = a + segments, b + segments
            tris += [[a, c, d], [a, d, b]]
    return np.array(points), np.array(tris)


def grid(n: int = 4) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """An n x n grid in z = 0 with normals +z and uvs spanning [0, 1]: positions, normals, uvs, triangles."""
    s = np.linspace(0.0, 1.0, n + 1)
    x, y = np.meshgrid(s, s, indexing="ij")
    p = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
    tris = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return p, np.tile([0.0, 0.0, 1.0], (len(p), 1)), p[:, :2].copy(), tris


def prism() -> tuple[np.ndarray, list[list[int]]]:
    """A pentagonal prism: two pentagon caps and five quads (faces of 5 and 4 corners)."""
    ring = [[math.cos(2 * math.pi * k / 5), math.sin(2 * math.pi * k / 5)] for k in range(5)]
    p = np.array([[x, y, 0.0] for x, y in ring] + [[x, y, 1.0] for x, y in ring])
    faces = [[4, 3, 2, 1, 0], [5, 6, 7, 8, 9]] + [[k, (k + 1) % 5, 5 + (k + 1) % 5, 5 + k] for k in range(5)]
    return p, faces


def png(width: int = 4, height: int = 4) -> bytes:
    """A small RGB checker PNG (written with zlib: no imaging library needed)."""
    rows = b"".join(
        b"\0" + b"".join(bytes((200, 80, 40) if (x + y) % 2 else (240, 240, 240)) for x in range(width))
        for y in range(height)
    )

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b"")


def ply_header(fmt: str, vertex_props: list[str], count_v: int, face_props: list[str], count_f: int, comments=()):
    lines = ["ply", f"format {fmt} 1.0", *[f"comment {c}" for c in comments], f"element vertex {count_v}"]
    lines += [f"property {p}" for p in vertex_props] + [f"element face {count_f}"]
    lines += [f"property {p}" for p in face_props] + ["end_header", ""]
    return "\n".join(lines).encode()


def write_ply(out: Path) -> None:
    p, quads = cube()
    body = "".join(f"{x:g} {y:g} {z:g}\n" for x, y, z in p) + "".join(f"4 {' '.join(map(str, q))}\n" for q in quads)
    head = ply_header("ascii", ["float x", "float y", "float z"], 8, ["list uchar int vertex_indices"], 6)
    (out / "cube_ascii_quads.ply").write_bytes(head + body.encode())

    gp, gn, guv, gt = grid()
    props = ["float x", "float y", "float z", "float nx", "float ny", "float nz", "float s", "float t"]
    head = ply_header("binary_little_endian", props, len(gp), ["list uchar int vertex_indices"], len(gt))
    vertices = np.hstack([gp, gn, guv]).astype("<f4").tobytes()
    faces = b"".join(struct.pack("<B3i", 3, *t) for t in gt)
    (out / "grid_binary_le_normals_uvs.ply").write_bytes(head + vertices + faces)

    pp, faces_ = prism()
    uv = pp[:, :2] * 0.5 + 0.5
    props = ["double x", "double y", "double z", "float texture_u", "float texture_v", "uchar red"]
    head = ply_header("binary_big_endian", props, len(pp), ["list uchar ushort vertex_index"], len(faces_))
    rows = b"".join(struct.pack(">dddffB", *v, *t, 7) for v, t in zip(pp, uv, strict=True))
    rows += b"".join(struct.pack(f">B{len(f)}H", len(f), *f) for f in faces_)
    (out / "prism_binary_be_polygons.ply").write_bytes(head + rows)

    sp, st = sphere(4, 6)
    corner_uv = [(0.1 * (k % 7), 0.1 * (k % 5)) for k in range(3 * len(st))]
    head = ply_header(
        "ascii",
        ["float x", "float y", "float z"],
        len(sp),
        ["list uchar int vertex_indices", "list uchar float texcoord"],
        len(st),
        comments=["TextureFile checker.png"],
    )
    body = "".join(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in sp)
    for f, tri in enumerate(st):
        uvs = " ".join(f"{u:g} {v:g}" for u, v in corner_uv[3 * f : 3 * f + 3])
        body += f"3 {tri[0]} {tri[1]} {tri[2]} 6 {uvs}\n"
    (out / "sphere_ascii_corner_uvs.ply").write_bytes(head + body.encode())
    (out / "checker.png").write_bytes(png())


def write_stl(out: Path) -> None:
    p, quads = cube()
    tris = [[q[0], q[1], q[2]] for q in quads] + [[q[0], q[2], q[3]] for q in quads]
    text = ["solid cube"]
    for t in tris:
        text += ["  facet normal 0 0 0", "    outer loop"]
        text += [f"      vertex {p[i][0]:g} {p[i][1]:g} {p[i][2]:g}" for i in t]
        text += ["    endloop", "  endfacet"]
    (out / "cube_ascii.stl").write_bytes("\n".join([*text, "endsolid cube", ""]).encode())

    sp, st = sphere()
    header = b"solid binary STL whose header starts like an ASCII one".ljust(80, b" ")
    facets = b"".join(struct.pack("<12fH", 0, 0, 0, *sp[t].ravel(), 0) for t in st)
    (out / "sphere_binary_solid_header.stl").write_bytes(header + struct.pack("<I", len(st)) + facets)


def write_off(out: Path) -> None:
    p, quads = cube()
    text = ["OFF # a cube of quads, each with a color", "# vertices faces edges", "8 6 12"]
    text += [f"{x:g} {y:g} {z:g}" for x, y, z in p]
    text += [f"4 {' '.join(map(str, q))} 255 0 0" for q in quads]
    (out / "cube_quads_colors.off").write_bytes(("\n".join(text) + "\n").encode())

    pp, faces_ = prism()
    text = ["NOFF", f"{len(pp)} {len(faces_)} 0"]
    text += [f"{x:g} {y:g} {z:g} {x:g} {y:g} 0" for x, y, z in pp]
    text += [f"{len(f)} {' '.join(map(str, f))}" for f in faces_]
    (out / "prism_noff_normals.off").write_bytes(("\r\n".join(text) + "\r\n").encode())


def _accessor(doc: dict, blob: bytearray, values: np.ndarray, component: int, kind: str, target=None) -> int:
    doc.setdefault("bufferViews", []).append({"buffer": 0, "byteOffset": len(blob), "byteLength": values.nbytes})
    if target:
        doc["bufferViews"][-1]["target"] = target
    blob += values.tobytes() + b"\0" * (-values.nbytes % 4)
    accessor = {"bufferView": len(doc["bufferViews"]) - 1, "componentType": component, "count": len(values)}
    accessor["type"] = kind
    if kind == "VEC3" and component == 5126:
        accessor |= {"min": values.min(axis=0).tolist(), "max": values.max(axis=0).tolist()}
    doc.setdefault("accessors", []).append(accessor)
    return len(doc["accessors"]) - 1


def write_gltf(out: Path) -> None:
    # an indexed, textured box: external .bin and external image
    p, quads = cube()
    corners = np.array([p[i] for q in quads for i in q], dtype="<f4")
    normals = np.repeat(np.array([[-1, 0, 0], [1, 0, 0], [0, -1, 0], [0, 1, 0], [0, 0, -1], [0, 0, 1]], "<f4"), 4, 0)
    uv = np.tile(np.array([[0, 0], [1, 0], [1, 1], [0, 1]], "<f4"), (6, 1))
    index = np.array([[4 * f, 4 * f + 1, 4 * f + 2, 4 * f, 4 * f + 2, 4 * f + 3] for f in range(6)], "<u2").ravel()
    doc: dict = {"asset": {"version": "2.0", "generator": "make_corpus.py"}}
    blob = bytearray()
    attributes = {
        "POSITION": _accessor(doc, blob, corners, 5126, "VEC3", 34962),
        "NORMAL": _accessor(doc, blob, normals, 5126, "VEC3", 34962),
        "TEXCOORD_0": _accessor(doc, blob, uv, 5126, "VEC2", 34962),
    }
    indices = _accessor(doc, blob, index, 5123, "SCALAR", 34963)
    doc |= {
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"primitives": [{"attributes": attributes, "indices": indices, "material": 0}]}],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"uri": "box%20texture.png"}],
        "buffers": [{"uri": "box.bin", "byteLength": len(blob)}],
    }
    folder = out / "box_external"
    folder.mkdir(exist_ok=True)
    (folder / "box.gltf").write_text(json.dumps(doc, indent=1) + "\n")
    (folder / "box.bin").write_bytes(bytes(blob))
    (folder / "box texture.png").write_bytes(png())

    # a node tree with TRS, a mesh used twice, a mirrored instance, an unindexed primitive and a strip
    gp, _, _, gt = grid(2)
    doc = {"asset": {"version": "2.0"}}
    blob = bytearray()
    soup = _accessor(doc, blob, gp[gt.ravel()].astype("<f4"), 5126, "VEC3")
    strip_positions = _accessor(
        doc, blob, np.array([[0, 0, 1], [1, 0, 1], [0, 1, 1], [1, 1, 1], [0, 2, 1]], "<f4"), 5126, "VEC3"
    )
    strip_index = _accessor(doc, blob, np.array([0, 1, 2, 3, 4], "u1"), 5121, "SCALAR")
    half = math.sqrt(0.5)
    doc |= {
        "scenes": [{"nodes": [3]}, {"nodes": [0]}],
        "scene": 1,
        "nodes": [
            {"children": [1, 2], "translation": [10, 0, 0]},
            {"mesh": 0, "rotation": [0, 0, half, half]},
            {"mesh": 0, "scale": [-1, 1, 1], "translation": [0, 5, 0]},
            {"mesh": 1},
        ],
        "meshes": [
            {
                "primitives": [
                    {"attributes": {"POSITION": soup}},
                    {"attributes": {"POSITION": strip_positions}, "indices": strip_index, "mode": 5},
                ]
            },
            {"primitives": [{"attributes": {"POSITION": soup}}]},
        ],
        "buffers": [
            {
                "uri": "data:application/octet-stream;base64," + base64.b64encode(bytes(blob)).decode(),
                "byteLength": len(blob),
            }
        ],
    }
    (out / "nodes_embedded_buffer.gltf").write_text(json.dumps(doc, indent=1) + "\n")

    # GLB: interleaved POSITION/NORMAL/TEXCOORD_0 (byteStride 32), uint8 indices, the image in the
    # binary chunk, and a JSON chunk left unpadded as some writers do
    sp, st = sphere(4, 6)
    uv = np.stack([np.arctan2(sp[:, 1], sp[:, 0]) / (2 * math.pi) + 0.5, sp[:, 2] * 0.5 + 0.5], 1)
    interleaved = np.hstack([sp, sp, uv]).astype("<f4")
    doc = {"asset": {"version": "2.0"}}
    blob = bytearray(interleaved.tobytes())
    doc["bufferViews"] = [{"buffer": 0, "byteOffset": 0, "byteLength": len(blob), "byteStride": 32, "target": 34962}]
    doc["accessors"] = [
        {"bufferView": 0, "byteOffset": 0, "componentType": 5126, "count": len(sp), "type": "VEC3",
         "min": sp.min(0).tolist(), "max": sp.max(0).tolist()},
        {"bufferView": 0, "byteOffset": 12, "componentType": 5126, "count": len(sp), "type": "VEC3"},
        {"bufferView": 0, "byteOffset": 24, "componentType": 5126, "count": len(sp), "type": "VEC2"},
    ]  # fmt: skip
    indices = _accessor(doc, blob, st.astype("u1").ravel(), 5121, "SCALAR", 34963)
    image = png(8, 8)
    doc["bufferViews"].append({"buffer": 0, "byteOffset": len(blob), "byteLength": len(image)})
    blob += image + b"\0" * (-len(image) % 4)
    doc |= {
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "matrix": [2, 0, 0, 0, 0, 2, 0, 0, 0, 0, 2, 0, 1, 2, 3, 1]}],
        "meshes": [
            {
                "primitives": [
                    {"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}, "indices": indices, "material": 0}
                ]
            }
        ],
        "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
        "textures": [{"source": 0}],
        "images": [{"bufferView": len(doc["bufferViews"]) - 1, "mimeType": "image/png"}],
        "buffers": [{"byteLength": len(blob)}],
    }
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * ((3 - len(text)) % 4)  # 3 bytes short of a multiple of 4: not padded
    chunks = struct.pack("<I", len(text)) + b"JSON" + text + struct.pack("<I", len(blob)) + b"BIN\0" + bytes(blob)
    (out / "sphere_interleaved_image.glb").write_bytes(b"glTF" + struct.pack("<II", 2, 12 + len(chunks)) + chunks)


def main(out: Path) -> None:
    for name, write in (("ply", write_ply), ("stl", write_stl), ("off", write_off), ("gltf", write_gltf)):
        (out / name).mkdir(parents=True, exist_ok=True)
        write(out / name)


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else HERE)
