"""OBJ loading speed: lighting.load_obj against trimesh.load(path, process=False).

Writes 200k-triangle OBJ files into a temporary directory (a wavy grid, as triangles with
v/vt/vn, as quads with v/vt/vn, and as triangles with positions only, in smoothing group 1 and
without `s`, so normals are computed), times each loader (median of several runs) and prints a
table; then cross-checks vertex and triangle counts against trimesh on a cube and on the grid.
Real models given on the command line (scanned ones: bunny, ogre, ...) get a table of their own,
with trimesh's vertex count beside ours (ours splits vertices at creases and uv seams).

Run: .venv/bin/python bench/bench_load.py [--runs N] [MODEL.obj ...]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import warnings
from pathlib import Path

import numpy as np
import trimesh
from machine import machine_name, median_seconds

import lighting
from lighting.io.obj import ObjWarning

# 400 x 250 grid cells: 100k quads, 200k triangles.
CELLS_U, CELLS_V = 400, 250

CUBE = """\
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 -1
vn 0 0 1
vn 0 -1 0
vn 0 1 0
vn -1 0 0
vn 1 0 0
f 1/1/1 4/4/1 3/3/1 2/2/1
f 5/1/2 6/2/2 7/3/2 8/4/2
f 1/1/3 2/2/3 6/3/3 5/4/3
f 4/1/4 8/2/4 7/3/4 3/4/4
f 1/1/5 5/2/5 8/3/5 4/4/5
f 2/1/6 3/2/6 7/3/6 6/4/6
"""


def grid_obj(path: Path, form: str) -> None:
    """A wavy height field; form is 'tri' or 'quad' (v/vt/vn), 'smooth' (v only, s 1) or 'plain' (v only)."""
    u, v = np.meshgrid(np.linspace(0, 1, CELLS_U + 1), np.linspace(0, 1, CELLS_V + 1), indexing="ij")
    z = 0.05 * np.sin(12 * u) * np.cos(9 * v)
    positions = np.stack([u * 4, v * 2.5, z], axis=-1).reshape(-1, 3)
    dz_du = 0.05 * 12 * np.cos(12 * u) * np.cos(9 * v) / 4
    dz_dv = -0.05 * 9 * np.sin(12 * u) * np.sin(9 * v) / 2.5
    normals = np.stack([-dz_du, -dz_dv, np.ones_like(z)], axis=-1).reshape(-1, 3)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    uvs = np.stack([u, v], axis=-1).reshape(-1, 2)
    idx = np.arange((CELLS_U + 1) * (CELLS_V + 1)).reshape(CELLS_U + 1, CELLS_V + 1) + 1
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    lines = ["# bench grid", "o grid"]
    lines += [f"v {x:.6f} {y:.6f} {w:.6f}" for x, y, w in positions.tolist()]
    if form in ("smooth", "plain"):
        lines += ["s 1"] if form == "smooth" else []
        faces = np.stack([a, b, c, a, c, d], axis=1).reshape(-1, 3)
        lines += [f"f {i} {j} {k}" for i, j, k in faces.tolist()]
    else:
        lines += [f"vt {s:.6f} {t:.6f}" for s, t in uvs.tolist()]
        lines += [f"vn {x:.6f} {y:.6f} {w:.6f}" for x, y, w in normals.tolist()]
        if form == "tri":
            faces = np.stack([a, b, c, a, c, d], axis=1).reshape(-1, 3)
            lines += [f"f {i}/{i}/{i} {j}/{j}/{j} {k}/{k}/{k}" for i, j, k in faces.tolist()]
        else:
            quads = np.stack([a, b, c, d], axis=1)
            lines += [f"f {i}/{i}/{i} {j}/{j}/{j} {k}/{k}/{k} {m}/{m}/{m}" for i, j, k, m in quads.tolist()]
    path.write_text("\n".join(lines) + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs per loader and file, taken in turn")
    parser.add_argument("models", nargs="*", type=Path, help="real OBJ files to time as well")
    args = parser.parse_args()
    print(f"machine: {machine_name()}")
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'file':<30} {'MB':>6} {'tris':>8} {'verts':>8} {'load_obj ms':>12} {'trimesh ms':>11} {'speedup':>8}")
        forms = [("tri", "triangles v/vt/vn"), ("quad", "quads v/vt/vn"), ("smooth", "triangles v, s 1")]
        for form, label in [*forms, ("plain", "triangles v, no s (crease)")]:
            path = Path(tmp) / f"grid_{form}.obj"
            grid_obj(path, form)
            mesh = lighting.load_obj(path)
            ours, theirs, speedup = race(path, args.runs)
            size = path.stat().st_size / 1e6
            print(
                f"{label:<30} {size:6.1f} {mesh.triangle_count:8d} {mesh.vertex_count:8d} "
                f"{ours * 1e3:12.0f} {theirs * 1e3:11.0f} {speedup:7.2f}x"
            )
        print("\ncross-check against trimesh.load(process=False): vertices / triangles")
        cube = Path(tmp) / "cube.obj"
        cube.write_text(CUBE)
        for label, path in (
            ("cube (8 v, 6 vn, 6 quads)", cube),
            ("grid triangles v/vt/vn", Path(tmp) / "grid_tri.obj"),
        ):
            mesh = lighting.load_obj(path)
            other = trimesh.load(path, process=False)
            same = (mesh.vertex_count, mesh.triangle_count) == (len(other.vertices), len(other.faces))
            print(
                f"{label:<30} load_obj {mesh.vertex_count}/{mesh.triangle_count}  "
                f"trimesh {len(other.vertices)}/{len(other.faces)}  {'same' if same else 'DIFFERENT'}"
            )
    if args.models:
        time_models(args.models, args.runs)


def race(path: Path, runs: int) -> tuple[float, float, float]:
    """Median seconds of load_obj and of trimesh.load on one file, and the median of their ratios.

    The two run in turn, so that a busy machine slows both alike and the ratio stays fair.
    """
    pairs = [
        (
            median_seconds(lambda: lighting.load_obj(path), 1, warmup=False),
            median_seconds(lambda: trimesh.load(path, process=False, force="mesh"), 1, warmup=False),
        )
        for _ in range(runs)
    ]
    ours, theirs = (statistics.median(times) for times in zip(*pairs, strict=True))
    return ours, theirs, statistics.median(t / o for o, t in pairs)


def time_models(paths: list[Path], runs: int) -> None:
    """A table of real models: sizes, counts by both loaders, median load times.

    ObjWarnings (scanned models often name an MTL file that was not shipped) are not shown.
    """
    warnings.simplefilter("ignore", ObjWarning)
    print(f"\n{'model':<22} {'MB':>6} {'tris':>8} {'verts':>8} {'tm verts':>8}", end=" ")
    print(f"{'load_obj ms':>12} {'trimesh ms':>11} {'speedup':>8}")
    for path in paths:
        mesh = lighting.load_obj(path)
        other = trimesh.load(path, process=False, force="mesh")
        ours, theirs, speedup = race(path, runs)
        same = "" if mesh.triangle_count == len(other.faces) else f"  (trimesh: {len(other.faces)} triangles)"
        print(
            f"{path.name:<22} {path.stat().st_size / 1e6:6.1f} {mesh.triangle_count:8d} {mesh.vertex_count:8d} "
            f"{len(other.vertices):8d} {ours * 1e3:12.0f} {theirs * 1e3:11.0f} {speedup:7.2f}x{same}"
        )


if __name__ == "__main__":
    main()
