"""What the tests build their inputs from: the repository's paths, small meshes, the input tests' lights: each once."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

import lighting

#: The repository root, and the scene `vertexlight` opens by default.
ROOT = Path(__file__).resolve().parent.parent
DEFAULT_SCENE = ROOT / "assets" / "scene.obj"

#: The window the headless input tests give `Controls` (tests/conftest.py's `controls` fixture).
SIZE = (800, 600)
#: The two lights of that fixture's scene: distinct colors and radii, so a test sees which one an edit reached.
LIGHTS = [
    lighting.PointLight(position=(0.5, 1.0, 0.5), color=(1.0, 0.0, 0.0), radius=2.0, name="red"),
    lighting.PointLight(position=(-1.0, 0.5, -0.5), color=(0.0, 0.0, 1.0), radius=3.0, name="blue"),
]


def floor_mesh(cells: int = 8, size: float = 4.0, uvs: bool = False, texture: str | Path | None = None):
    """A flat square floor (y = 0, normals up, centred on the origin) of cells x cells quads,
    wound counter-clockwise seen from above; uvs span [0, 1] over it."""
    s = np.linspace(-size / 2, size / 2, cells + 1)
    x, z = np.meshgrid(s, s, indexing="ij")
    positions = np.stack([x.ravel(), np.zeros(x.size), z.ravel()], axis=1)
    normals = np.tile([0.0, 1.0, 0.0], (len(positions), 1))
    i, j = (a.ravel() for a in np.meshgrid(np.arange(cells), np.arange(cells), indexing="ij"))
    a, b, c, d = i * (cells + 1) + j, (i + 1) * (cells + 1) + j, (i + 1) * (cells + 1) + j + 1, i * (cells + 1) + j + 1
    triangles = np.concatenate([np.stack([a, d, c], 1), np.stack([a, c, b], 1)])
    uv = positions[:, [0, 2]] / size + 0.5 if uvs else None
    return lighting.Mesh(positions, normals, triangles, uvs=uv, texture=texture)


def square_facing_z(a: float = 1.0, offset=(0.0, 0.0, 0.0)) -> lighting.Mesh:
    """The square [-a, a]² in the plane z = 0 as two triangles, normal +z."""
    corners = np.array([[-a, -a, 0], [a, -a, 0], [a, a, 0], [-a, a, 0]]) + offset
    return lighting.Mesh(corners, [[0, 0, 1]] * 4, [[0, 1, 2], [0, 2, 3]])


def square_facing_y(size=1.0, offset=(0.0, 0.0, 0.0)) -> lighting.Mesh:
    """A square in the y=0 plane facing +y, centred on offset."""
    s = size / 2
    p = np.array([[-s, 0, -s], [s, 0, -s], [s, 0, s], [-s, 0, s]]) + offset
    return lighting.Mesh(p, np.tile([0.0, 1.0, 0.0], (4, 1)), [[0, 2, 1], [0, 3, 2]])


def point_mesh(positions, normals) -> lighting.Mesh:
    """A mesh of loose vertices: shading needs no triangles."""
    return lighting.Mesh(np.asarray(positions, float), np.asarray(normals, float), np.zeros((0, 3), int))


def point_grid(n=8, size=1.0, offset=(0.0, 0.0, 0.0)) -> lighting.Mesh:
    """An n x n grid of vertices in the y=0 plane, normals up, plus a few tilted normals."""
    t = np.linspace(-size / 2, size / 2, n)
    x, z = np.meshgrid(t, t)
    p = np.stack([x.ravel(), np.zeros(n * n), z.ravel()], axis=1) + offset
    normals = np.tile([0.0, 1.0, 0.0], (n * n, 1))
    normals[::3] = [0.3, 1.0, -0.2]
    return point_mesh(p, normals)


def triangle_grid(n: int, h: float = 1.0, z: float = 0.0) -> lighting.Mesh:
    """An n x n grid of squares of side h in the plane z, two triangles per square, shared vertices.

    uv = (0.25 x - 0.5 y + 1, 0.75 y + 0.1 x): an affine function of position.
    """
    u = np.arange(n + 1) * h
    x, y = (c.ravel() for c in np.meshgrid(u, u, indexing="ij"))
    positions = np.stack([x, y, np.full_like(x, z)], axis=1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = (idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel())
    triangles = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    normals = np.tile([0.0, 0.0, 1.0], (len(positions), 1))
    return lighting.Mesh(positions, normals, triangles, affine_uv(positions), texture="checker.png")


def affine_uv(positions: np.ndarray) -> np.ndarray:
    x, y = positions[:, 0], positions[:, 1]
    return np.stack([0.25 * x - 0.5 * y + 1, 0.75 * y + 0.1 * x], axis=1)


def icosahedron(jitter: float = 0.0, seed: int = 0) -> lighting.Mesh:
    """A closed icosahedron with shared vertices and smooth normals; `jitter` moves its vertices randomly."""
    t = (1 + math.sqrt(5)) / 2
    p = np.array(
        [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
         [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]], dtype=float,
    )  # fmt: skip
    faces = [
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2],
        [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5],
        [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ]  # fmt: skip
    p = p / np.linalg.norm(p, axis=1, keepdims=True)
    p = p * (1 + jitter * np.random.default_rng(seed).uniform(-1, 1, (12, 1)))
    uvs = np.stack([np.arctan2(p[:, 1], p[:, 0]), p[:, 2]], axis=1)
    return lighting.Mesh(p, p, faces, uvs)


def cube_with_seams() -> lighting.Mesh:
    """A closed cube of side 2 with one normal per face: 24 vertices, positions shared across faces only."""
    positions, normals, uvs, triangles = [], [], [], []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = np.eye(3)[(axis + 1) % 3], np.eye(3)[(axis + 2) % 3]
            if sign < 0:
                u, v = v, u  # keep the winding outward
            base = len(positions)
            for du, dv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                positions.append(n + du * u + dv * v)
                normals.append(n)
                uvs.append(((du + 1) / 2, (dv + 1) / 2))
            triangles += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return lighting.Mesh(positions, normals, triangles, uvs)
