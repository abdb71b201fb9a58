"""Generate the default scene: a textured stone room with boxes, a sphere and a red, blue and white light rig.

    python scripts/make_scene.py [OUT_DIR]      (default: the repository's assets/)

Writes scene.obj, scene.mtl, scene_texture.png and scene_rig.json. Deterministic:
no clock, a seeded generator, fixed float formats, so a rerun gives the same bytes.

The room is 10 x 4 x 10 m, y up, floor at y = 0, centred on x = z = 0, open on
the +z side (where the camera starts). Its surfaces face inward and every face
winds counter-clockwise seen from the side its normals point to, so back-face
culling shows the inside of the room from any viewpoint. What each part is for:
- floor, left and right walls: grids of 0.5 m cells, fine enough for the lights
  to draw visible pools;
- back wall and ceiling: one big quad each, the vertex-lighting weakness (a light
  near the middle of a quad lights nothing, only its four corners count);
- boxes: flat faces sharing corner positions, so each corner carries several
  normals (one vertex per face in the mesh); no bottom face (it is never seen);
- sphere: smooth per-vertex normals.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image

from lighting import PointLight
from lighting.io.rig import Rig, save_rig

OBJ_NAME = "scene.obj"
MTL_NAME = "scene.mtl"
TEXTURE_NAME = "scene_texture.png"
RIG_NAME = "scene_rig.json"
MATERIAL = "stone"

ROOM = (10.0, 4.0, 10.0)  # width x, height y, depth z (metres)
FLOOR_CELLS = 20  # per side
WALL_CELLS = (20, 8)  # along the wall, up the wall (left and right walls)
UV_PER_METRE = 0.4  # the texture (4 x 4 stones) repeats every 2.5 m

SPHERE_CENTER = (0.6, 0.9, 0.2)
SPHERE_RADIUS = 0.9
SPHERE_SLICES = 24  # around the y axis
SPHERE_STACKS = 16  # pole to pole


@dataclass(frozen=True)
class Box:
    """An upright box standing at (x, base, z), turned by `yaw` degrees about y."""

    x: float
    z: float
    size: tuple[float, float, float]  # width, height, depth
    base: float = 0.0
    yaw: float = 0.0


BOXES = (
    Box(-2.8, -2.2, (1.4, 1.4, 1.4), yaw=20.0),
    Box(-2.8, -2.2, (0.8, 0.8, 0.8), base=1.4, yaw=-15.0),  # stacked on the first
    Box(2.6, -2.8, (1.0, 2.2, 1.0)),  # a pillar in the back right corner
)
BOX_FACES = 5  # all but the bottom

TEXTURE_SIZE = 256
TEXTURE_STONES = 4  # per side
TEXTURE_MORTAR = 3  # pixels
TEXTURE_SEED = 20240607

AMBIENT = (0.15, 0.15, 0.15)
LIGHTS = (
    PointLight(position=(-3.2, 0.5, 0.8), color=(1.0, 0.2, 0.15), radius=4.0, name="red"),  # left, near the floor
    PointLight(position=(3.6, 1.6, -3.6), color=(0.25, 0.4, 1.0), radius=4.5, name="blue"),  # back right, by the wall
    PointLight(position=(1.9, 1.8, 1.4), color=(1.0, 1.0, 1.0), radius=5.0, name="white"),  # by the sphere
)


@dataclass
class Part:
    """One OBJ object: its own v, vt, vn lists and polygons of (v, vt, vn) 0-based local indices."""

    name: str
    v: np.ndarray  # (P, 3)
    vt: np.ndarray  # (T, 2)
    vn: np.ndarray  # (N, 3)
    faces: list[np.ndarray]  # arrays of shape (F, corners, 3)


def grid(
    name: str, corner: tuple[float, ...], edge_u: tuple[float, ...], edge_v: tuple[float, ...], cells: tuple[int, int]
) -> Part:
    """A flat rectangle corner + s*edge_u + t*edge_v split into cells; it faces edge_u x edge_v."""
    nu, nv = cells
    corner, edge_u, edge_v = (np.array(a, dtype=np.float64) for a in (corner, edge_u, edge_v))
    s, t = np.meshgrid(np.arange(nu + 1) / nu, np.arange(nv + 1) / nv, indexing="ij")
    v = corner + s.reshape(-1, 1) * edge_u + t.reshape(-1, 1) * edge_v
    vt = np.stack([s.ravel() * np.linalg.norm(edge_u), t.ravel() * np.linalg.norm(edge_v)], axis=1) * UV_PER_METRE
    normal = np.cross(edge_u, edge_v)
    vn = (normal / np.linalg.norm(normal))[None]
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    i, j = i.ravel(), j.ravel()
    quad = np.stack(
        [i * (nv + 1) + j, (i + 1) * (nv + 1) + j, (i + 1) * (nv + 1) + j + 1, i * (nv + 1) + j + 1], axis=1
    )
    return Part(name, v, vt, vn, [_corners(quad, quad, np.zeros_like(quad))])


def room() -> list[Part]:
    """Floor, left, right and back walls and ceiling, all facing the inside."""
    w, h, d = ROOM
    x0, x1, z0, z1 = -w / 2, w / 2, -d / 2, d / 2
    return [
        grid("floor", (x0, 0, z1), (w, 0, 0), (0, 0, -d), (FLOOR_CELLS, FLOOR_CELLS)),
        grid("left_wall", (x0, 0, z1), (0, 0, -d), (0, h, 0), WALL_CELLS),
        grid("right_wall", (x1, 0, z0), (0, 0, d), (0, h, 0), WALL_CELLS),
        grid("back_wall", (x0, 0, z0), (w, 0, 0), (0, h, 0), (1, 1)),
        grid("ceiling", (x0, h, z0), (w, 0, 0), (0, 0, d), (1, 1)),
    ]


def box(name: str, b: Box) -> Part:
    """A box's 8 corners shared by its faces, one normal per face: corners with several normals."""
    bits = np.array([[(k >> a) & 1 for a in range(3)] for k in range(8)])  # corner k: (ix, iy, iz)
    size = np.array(b.size)
    local = (bits - [0.5, 0.0, 0.5]) * size
    yaw = math.radians(b.yaw)
    c, s = math.cos(yaw), math.sin(yaw)
    rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    v = local @ rotation.T + [b.x, b.base, b.z]
    vn, vt, quads = [], [], []
    for axis, sign in ((0, 1), (0, -1), (1, 1), (2, 1), (2, -1)):  # +x, -x, top, +z, -z
        a, t = (axis + 1) % 3, (axis + 2) % 3  # e_a x e_t = e_axis
        ring = [(0, 0), (1, 0), (1, 1), (0, 1)][::sign]  # counter-clockwise seen from outside
        corners = []
        for ua, ut in ring:
            bit = np.zeros(3, dtype=int)
            bit[axis], bit[a], bit[t] = (sign + 1) // 2, ua, ut
            corners.append(int(bit @ [1, 2, 4]))
            vt.append((ua * size[a] * UV_PER_METRE, ut * size[t] * UV_PER_METRE))
        quads.append(corners)
        vn.append(rotation[:, axis] * sign)
    quads = np.array(quads)
    face = np.arange(len(quads))
    uv = (face * 4)[:, None] + np.arange(4)
    return Part(name, v, np.array(vt), np.array(vn), [_corners(quads, uv, np.repeat(face[:, None], 4, axis=1))])


def sphere() -> Part:
    """A UV sphere with smooth normals; the seam and the poles repeat uvs, never positions."""
    n, m = SPHERE_SLICES, SPHERE_STACKS
    theta = np.pi * np.arange(1, m) / m  # ring latitudes from the top
    phi = 2 * np.pi * np.arange(n) / n
    ring = np.stack(
        [
            np.outer(np.sin(theta), np.cos(phi)),
            np.repeat(np.cos(theta)[:, None], n, 1),
            np.outer(np.sin(theta), np.sin(phi)),
        ],
        axis=-1,
    ).reshape(-1, 3)
    vn = np.concatenate([[[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]], ring])  # top pole 0, bottom pole 1, then rings
    v = np.array(SPHERE_CENTER) + SPHERE_RADIUS * vn
    # uvs: rings x (n + 1) columns (the seam twice), then one pole uv per slice at each pole
    ring_uv = np.stack(np.meshgrid(2 * np.arange(n + 1) / n, 1 - np.arange(1, m) / m, indexing="xy"), -1).reshape(-1, 2)
    mid = 2 * (np.arange(n) + 0.5) / n
    vt = np.concatenate([ring_uv, np.stack([mid, np.ones(n)], 1), np.stack([mid, np.zeros(n)], 1)])
    top_uv, bottom_uv = (m - 1) * (n + 1), (m - 1) * (n + 1) + n

    def vertex(i: np.ndarray, j: np.ndarray) -> np.ndarray:  # ring i (0-based), column j
        return 2 + i * n + j % n

    def uv(i: np.ndarray, j: np.ndarray) -> np.ndarray:
        return i * (n + 1) + j

    j = np.arange(n)
    i, jj = (a.ravel() for a in np.meshgrid(np.arange(m - 2), j, indexing="ij"))
    band = [(i, jj), (i, jj + 1), (i + 1, jj + 1), (i + 1, jj)]  # +phi then down: faces outward
    quads_v = np.stack([vertex(a, b) for a, b in band], 1)
    quads = _corners(quads_v, np.stack([uv(a, b) for a, b in band], 1), quads_v)
    first, last = np.zeros(n, dtype=int), np.full(n, m - 2)
    top_v = np.stack([first, vertex(first, j + 1), vertex(first, j)], 1)  # pole index 0
    top_t = np.stack([top_uv + j, uv(first, j + 1), uv(first, j)], 1)
    bottom_v = np.stack([vertex(last, j), vertex(last, j + 1), first + 1], 1)  # pole index 1
    bottom_t = np.stack([uv(last, j), uv(last, j + 1), bottom_uv + j], 1)
    caps = _corners(
        np.concatenate([top_v, bottom_v]), np.concatenate([top_t, bottom_t]), np.concatenate([top_v, bottom_v])
    )
    return Part("sphere", v, vt, vn, [quads, caps])


def scene_parts() -> list[Part]:
    """Every object of the scene, in file order."""
    return [*room(), *(box(f"box{k + 1}", b) for k, b in enumerate(BOXES)), sphere()]


def _corners(v: np.ndarray, vt: np.ndarray, vn: np.ndarray) -> np.ndarray:
    """(F, k) index arrays of v, vt, vn -> (F, k, 3) polygon corners."""
    return np.stack([v, vt, vn], axis=-1)


def _floats(rows: np.ndarray) -> list[str]:
    """Rows of numbers with 6 decimals; rounding first so no '-0.000000' appears."""
    rows = np.round(rows, 6) + 0.0
    return [" ".join(f"{x:.6f}" for x in row) for row in rows]


def obj_text(parts: list[Part]) -> str:
    triangles = sum(int(f.shape[0]) * (f.shape[1] - 2) for p in parts for f in p.faces)
    lines = [
        "# vertexlight default scene, generated by scripts/make_scene.py: edit the script, not this file",
        f"# {len(parts)} objects, {triangles} triangles; y up, metres",
        f"mtllib {MTL_NAME}",
    ]
    base = np.zeros(3, dtype=int)  # 1-based offsets of v, vt, vn
    for p in parts:
        lines.append(f"o {p.name}")
        lines += [f"v {s}" for s in _floats(p.v)]
        lines += [f"vt {s}" for s in _floats(p.vt)]
        lines += [f"vn {s}" for s in _floats(p.vn)]
        lines.append(f"usemtl {MATERIAL}")
        for faces in p.faces:
            for polygon in faces + base + 1:
                lines.append("f " + " ".join("/".join(str(k) for k in corner) for corner in polygon))
        base += [len(p.v), len(p.vt), len(p.vn)]
    return "\n".join(lines) + "\n"


def mtl_text() -> str:
    return (
        "\n".join(
            [
                "# vertexlight default scene material, generated by scripts/make_scene.py",
                f"newmtl {MATERIAL}",
                "Kd 1.000000 1.000000 1.000000",
                "Ks 0.000000 0.000000 0.000000",
                "illum 1",
                f"map_Kd {TEXTURE_NAME}",
            ]
        )
        + "\n"
    )


def stone_texture() -> np.ndarray:
    """(S, S, 3) uint8 light grey stones in running bond with darker mortar; tiles seamlessly."""
    size, stones, mortar = TEXTURE_SIZE, TEXTURE_STONES, TEXTURE_MORTAR
    rng = np.random.default_rng(TEXTURE_SEED)
    cell = size // stones
    y, x = np.mgrid[0:size, 0:size]
    row = y // cell
    x = (x + (row % 2) * (cell // 2)) % size  # every other row shifted by half a stone
    col = x // cell
    stone = rng.uniform(0.80, 0.95, (stones, stones))[row, col]
    tint = rng.uniform(-0.008, 0.008, (stones, stones, 3))[row, col]
    grain = _soft_noise(rng, size, 1, 0.02) + _soft_noise(rng, size, 4, 0.035)  # fine grain and mottling
    edge = np.minimum(np.minimum(y % cell, cell - 1 - y % cell), np.minimum(x % cell, cell - 1 - x % cell))
    bevel = np.clip((edge - mortar) / 3.0, 0.0, 1.0) * 0.06 - 0.06  # stones darken slightly at their rims
    rgb = (stone + grain + bevel)[..., None] + tint
    mortar_mask = (y % cell < mortar) | (x % cell < mortar)
    rgb[mortar_mask] = 0.6 + grain[mortar_mask][:, None]
    return np.round(np.clip(rgb, 0.0, 1.0) * 255).astype(np.uint8)


def _soft_noise(rng: np.random.Generator, size: int, radius: int, std: float) -> np.ndarray:
    """(size, size) seamless noise: white noise blurred (three wrapping box passes, about a Gaussian), scaled to std."""
    noise = rng.normal(0.0, 1.0, (size, size))
    for axis in (0, 1, 0, 1, 0, 1):
        noise = sum(np.roll(noise, k, axis) for k in range(-radius, radius + 1))
    return noise * (std / noise.std())


def write_scene(out_dir: Path) -> list[Path]:
    """Write the four scene files into out_dir; returns their paths."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / name for name in (OBJ_NAME, MTL_NAME, TEXTURE_NAME, RIG_NAME)]
    paths[0].write_bytes(obj_text(scene_parts()).encode("ascii"))
    paths[1].write_bytes(mtl_text().encode("ascii"))
    Image.fromarray(stone_texture(), "RGB").save(paths[2], format="PNG", compress_level=9)
    save_rig(paths[3], Rig(LIGHTS, AMBIENT))
    return paths


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default = Path(__file__).resolve().parent.parent / "assets"
    parser.add_argument("out_dir", nargs="?", type=Path, default=default, help=f"output directory (default {default})")
    args = parser.parse_args(argv)
    for path in write_scene(args.out_dir):
        print(f"{path}  {path.stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
