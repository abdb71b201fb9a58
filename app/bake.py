"""`vertexlight bake SCENE --lights RIG.json --out lit.ply`: the lighting written into vertex colors.

The scene is loaded as the viewer loads it (any format, its rig or the default one), optionally
tessellated (`--max-edge`, as the viewer's levels), lit as the viewer lights it and written with
its displayed colors: PLY with uchar colors, glTF/GLB with COLOR_0 and the texture kept, OBJ with
`v x y z r g b` (lighting.io.export). No window or OpenGL is needed.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path

from app.cli_args import (
    FORMATS_EPILOG,
    SCENE_HELP,
    add_normals_option,
    fail,
    load_failure,
    positive_float,
    replaced_input,
)
from app.model.bake import bake
from app.model.png import unwritable_reason
from app.model.scene import DEFAULT_SCENE, load_scene
from app.warm import warm_if_first_run
from lighting.io.export import EXPORT_EXTENSIONS
from lighting.io.files import MeshWarning
from lighting.io.rig import RigError

PROG = "vertexlight bake"


def out_path(text: str) -> Path:
    """A file name ending in one of the extensions bake writes."""
    path = Path(text)
    if path.suffix.lower() not in EXPORT_EXTENSIONS:
        raise argparse.ArgumentTypeError(f"expected a file ending in {', '.join(EXPORT_EXTENSIONS)}, got {text!r}")
    return path


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=PROG,
        description="Write the scene with its lighting baked into per-vertex colors (no window needed).",
        epilog=f"{FORMATS_EPILOG} Written: {', '.join(EXPORT_EXTENSIONS)}.",
    )
    p.add_argument("scene", nargs="?", type=Path, default=DEFAULT_SCENE, help=SCENE_HELP)
    p.add_argument(
        "--lights", type=Path, metavar="RIG.json", help="light rig (default: SCENE_rig.json, else the default rig)"
    )
    add_normals_option(p)
    p.add_argument(
        "--out", type=out_path, required=True, metavar="LIT.ply", help="the file to write: .ply, .obj, .gltf or .glb"
    )
    p.add_argument(
        "--max-edge",
        type=positive_float,
        metavar="E",
        help="tessellate to edges of at most E first (default: as authored)",
    )
    return p


def main(argv: list[str] | None = None) -> int:
    """Bake; the exit status (2: bad arguments, input or output)."""
    args = parser().parse_args(sys.argv[1:] if argv is None else argv)
    problem = unwritable_reason(args.out)
    if problem:
        return fail(PROG, f"cannot write {args.out}: {problem}")
    try:
        scene = load_scene(args.scene, args.lights, normals=args.normals)
    except RigError as e:
        return fail(PROG, f"cannot use the rig {e}")
    except (OSError, ValueError) as e:
        return fail(PROG, load_failure(args.scene, e))
    targets = [args.out, args.out.with_suffix(".mtl")] if args.out.suffix.lower() == ".obj" else [args.out]
    replaced = replaced_input(targets, [args.scene, scene.mesh.texture])  # an OBJ writes its MTL beside it
    if replaced is not None:
        return fail(
            PROG, f"cannot write {args.out}: it would replace {replaced}, which the bake reads; choose another --out"
        )
    if scene.notice is not None:
        print(f"{PROG}: warning: {scene.notice.text}", file=sys.stderr)
    if args.max_edge is not None and not scene.show_level(args.max_edge):
        return fail(PROG, scene.notice.text if scene.notice else "tessellation refused")
    warm_if_first_run()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MeshWarning)
        try:
            written = bake(scene, args.out)
        except (OSError, ValueError) as e:
            return fail(PROG, f"cannot write {args.out}: {e}")
    for w in caught:
        print(f"{PROG}: warning: {w.message}", file=sys.stderr)
    mesh = scene.mesh
    lit = f"{mesh.triangle_count:,} triangles, {mesh.vertex_count:,} vertices, {len(scene.lights)} lights"
    print(f"baked {lit} into {written}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
