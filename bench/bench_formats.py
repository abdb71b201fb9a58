"""Loading PLY, STL and glTF: lighting.load_mesh against trimesh.load(path, process=False), and
plyfile's two ways of reading binary faces (memory-mapped with `known_list_len`, row by row).

Writes a 2M-triangle binary PLY (plyfile's read alone), then 200k-triangle files of each format
(binary and ASCII PLY, binary STL, GLB written by lighting.io.export) into a temporary directory,
times each loader (median of several runs) and prints a table with trimesh as the yardstick.
Model files given on the command line get a row each (triangle counts beside trimesh's).

Run: .venv/bin/python bench/bench_formats.py [--runs N] [MODEL ...]
"""

from __future__ import annotations

import argparse
import io
import tempfile
import warnings
from pathlib import Path

import numpy as np
import trimesh
from machine import machine_name, median_seconds
from plyfile import PlyData

import lighting
from lighting.io.export import ply_bytes, save_mesh


def grid(cells_u: int, cells_v: int) -> lighting.Mesh:
    """A wavy height field of cells_u x cells_v squares, two triangles each."""
    u, v = np.meshgrid(np.linspace(0, 4, cells_u + 1), np.linspace(0, 3, cells_v + 1), indexing="ij")
    p = np.stack([u.ravel(), v.ravel(), 0.1 * np.sin(3 * u.ravel()) * np.cos(2 * v.ravel())], axis=1)
    i, j = (a.ravel() for a in np.meshgrid(np.arange(cells_u), np.arange(cells_v), indexing="ij"))
    a, b = i * (cells_v + 1) + j, (i + 1) * (cells_v + 1) + j
    tris = np.concatenate([np.stack([a, b, b + 1], 1), np.stack([a, b + 1, a + 1], 1)])
    return lighting.Mesh(p, np.tile([0.0, 0.0, 1.0], (len(p), 1)), tris)


def ascii_ply(mesh: lighting.Mesh) -> bytes:
    head = (
        f"ply\nformat ascii 1.0\nelement vertex {mesh.vertex_count}\nproperty float x\nproperty float y\n"
        f"property float z\nelement face {mesh.triangle_count}\nproperty list uchar int vertex_indices\nend_header\n"
    )
    rows = "".join("%.6f %.6f %.6f\n" % tuple(p) for p in mesh.positions)  # noqa: UP031
    rows += "".join("3 %d %d %d\n" % tuple(t) for t in mesh.triangles)  # noqa: UP031
    return head.encode() + rows.encode()


def binary_stl(mesh: lighting.Mesh) -> bytes:
    facets = np.zeros(mesh.triangle_count, np.dtype([("n", "<f4", 3), ("c", "<f4", (3, 3)), ("a", "<u2")]))
    facets["c"] = mesh.positions[mesh.triangles]
    return b"\0" * 80 + np.uint32(mesh.triangle_count).tobytes() + facets.tobytes()


def main() -> None:
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("--runs", type=int, default=5)
    args.add_argument("models", nargs="*", type=Path)
    opts = args.parse_args()
    print(f"machine: {machine_name()} (shared with other work: absolute times vary, ratios less)\n")
    with tempfile.TemporaryDirectory() as folder:
        work = Path(folder)
        big = grid(1000, 1000)  # 2M triangles
        (work / "big.ply").write_bytes(ply_bytes(big, np.zeros((big.vertex_count, 3))))
        with open(work / "big.ply", "rb") as f:
            known = median_seconds(
                lambda: (f.seek(0), PlyData.read(f, known_list_len={"face": {"vertex_indices": 3}})), opts.runs
            )
        small_faces = 200_000
        data = (work / "big.ply").read_bytes()
        cut = grid(400, 250)
        (work / "cut.ply").write_bytes(ply_bytes(cut, np.zeros((cut.vertex_count, 3))))
        row_by_row = median_seconds(lambda: PlyData.read(io.BytesIO((work / "cut.ply").read_bytes()), mmap=False), 1)
        print(f"plyfile, binary faces of a {big.triangle_count:,}-triangle PLY ({len(data) / 2**20:.0f} MB):")
        print(f"  known_list_len (memory map): {known:.3f} s")
        per_face = row_by_row / small_faces * 1e6
        print(f"  row by row, {small_faces:,} faces:  {row_by_row:.3f} s ({per_face:.1f} us a face)\n")

        mesh = cut
        files = {
            "PLY binary": ("grid.ply", ply_bytes(mesh, np.zeros((mesh.vertex_count, 3)))),
            "PLY ASCII": ("grid_ascii.ply", ascii_ply(mesh)),
            "STL binary": ("grid.stl", binary_stl(mesh)),
        }
        for _, (name, blob) in files.items():
            (work / name).write_bytes(blob)
        save_mesh(work / "grid.glb", mesh, np.full((mesh.vertex_count, 3), 0.5))
        files["GLB"] = ("grid.glb", None)
        rows = [(label, work / name) for label, (name, _) in files.items()]
        rows += [(model.name, model) for model in opts.models]
        print(f"{'file':<24} {'triangles':>10} {'load_mesh s':>12} {'trimesh s':>10} {'trimesh tris':>13}")
        for label, path in rows:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ours = median_seconds(lambda p=path: lighting.load_mesh(p), opts.runs)
                theirs = median_seconds(lambda p=path: trimesh.load(p, process=False, force="mesh"), opts.runs)
                count = lighting.load_mesh(path).triangle_count
                peer = len(trimesh.load(path, process=False, force="mesh").faces)
            print(f"{label:<24} {count:>10,} {ours:>12.3f} {theirs:>10.3f} {peer:>13,}")


if __name__ == "__main__":
    main()
