"""The viewer's frame against the tutorial's program in C, on the same scene, machine and run.

The yardstick is bench/tutorial_frame.c: the tutorial written in C (per-corner lighting with
vertexlight's formula, then glBegin(GL_TRIANGLES) / glColor3f / glTexCoord2f / glVertex3f /
glEnd, GL_MODULATE, back faces culled), built here with gcc against glfw. When Debian's
libglfw3-dev is missing, this script installs it with apt-get if it runs as root (otherwise it
says what to install and stops).

For the bundled scene (~2k triangles) and the same scene subdivided to ~10k triangles
(`lighting.subdivide`, written as an OBJ for the viewer), it runs in interleaved rounds, so
that all see the same load: the C program, then `vertexlight --screenshot ... --frames N
--stats --animate --render immediate` (panel shown, the default stream), then the same with
`--render arrays`, then immediate mode with the panel hidden (H; driven in a child process, as
no option hides it), then immediate mode on `--stream elements` (panel shown: one ctypes call a
corner from Python instead of the default compiled loop); each a fresh
process, N frames, the selected light circling. It prints the
median frame of each and its ratio to C, then the submission (glBegin to glEnd) of each
immediate-mode stream in this process.

Run: .venv/bin/python bench/bench_frame.py [--frames 120] [--rounds 3] [--shots DIR]
(under a display: xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX -noreset" ...)
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import machine_name

import lighting
from app.gl.gl_view import BACKGROUND
from app.gl.render_immediate import STREAMS
from app.gl.texture import read_image
from app.model.camera import gl_matrix
from app.model.scene import DEFAULT_SCENE, Scene, load_scene
from app.ui.controls import Controls
from app.ui.panel import PANEL_WIDTH

BENCH = Path(__file__).resolve().parent
SOURCE = BENCH / "tutorial_frame.c"
SIZE = (1280, 720)
#: The ~10k-triangle scene: the bundled one with no edge over 0.45 m (10,880 triangles).
MAX_EDGE_10K = 0.45
#: The C program's scene file format (see write_scene_file).
MAGIC = b"VLFRAME1"
GLFW_HEADER = Path("/usr/include/GLFW/glfw3.h")


def ensure_glfw_dev() -> None:
    """Debian's libglfw3-dev (glfw's header and library), installed with apt-get when missing and root."""
    if GLFW_HEADER.exists():
        return
    if shutil.which("apt-get") is None or os.geteuid() != 0:
        sys.exit("bench_frame: glfw's development files are missing: sudo apt-get install -y libglfw3-dev")
    print("bench_frame: installing libglfw3-dev with apt-get (needed to build the C yardstick)", flush=True)
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    install = ["apt-get", "install", "-y", "-qq", "--no-install-recommends", "libglfw3-dev"]
    if subprocess.run(install, env=env).returncode != 0:  # stale package lists: refresh them once
        subprocess.run(["apt-get", "update", "-qq"], check=True, env=env)
        subprocess.run(install, check=True, env=env)


def build(out_dir: Path) -> Path:
    """The C program, compiled with gcc -O2 into out_dir."""
    ensure_glfw_dev()
    program = out_dir / "tutorial_frame"
    subprocess.run(["gcc", "-O2", "-o", str(program), str(SOURCE), "-lglfw", "-lGL", "-lm"], check=True)
    return program


def first_camera(scene: Scene) -> None:
    """Frame the scene's camera as the viewer's first frame does (the panel's margin kept free)."""
    controls = Controls(scene)
    controls.panel_margin = PANEL_WIDTH + 10
    controls.window_size = SIZE
    controls.frame_scene()


def write_scene_file(path: Path, scene: Scene) -> None:
    """The scene as the C program reads it, all little-endian: MAGIC; int32 vertices, triangles,
    textured, texture width, height, lights, window width, height, animated light (-1: none);
    float32 ambient[3], animation radius, background[3]; float32 projection and view matrices
    (column-major, for glLoadMatrixf); float32 positions (V, 3) in the mesh's local frame,
    normals (V, 3), uvs (V, 2) if textured; int32 corners (F, 3); per light float32 position[3]
    (local), color[3], radius (local), enabled; RGBA texture bytes, bottom row first."""
    mesh, frame, camera = scene.mesh, scene.mesh.frame, scene.camera
    textured = mesh.texture is not None and mesh.uvs is not None
    pixels = read_image(mesh.texture, 1 << 16) if textured else np.zeros((0, 0, 4), np.uint8)
    animated = -1 if scene.selected is None else scene.selected
    ints = [mesh.vertex_count, mesh.triangle_count, int(textured), pixels.shape[1], pixels.shape[0]]
    ints += [len(scene.lights), *SIZE, animated]
    amplitude = 0.1 * scene.size / frame.scale  # the viewer's --animate circle, in local units
    lights = [
        [*frame.to_local(light.position), *light.color, light.radius / frame.scale, float(light.enabled)]
        for light in scene.lights
    ]
    parts = [
        MAGIC,
        np.array(ints, "<i4"),
        np.array([*scene.ambient, amplitude, *BACKGROUND], "<f4"),
        gl_matrix(camera.projection_matrix(*SIZE)),
        gl_matrix(camera.view_matrix(frame.origin, frame.scale)),
        np.stack([frame.x, frame.y, frame.z], axis=1),
        np.stack([frame.nx, frame.ny, frame.nz], axis=1),
        mesh.uvs if textured else np.zeros((0, 2)),
        mesh.triangles,
        np.array(lights, dtype=np.float64).reshape(-1, 8),
        pixels,
    ]
    dtypes = [None, None, None, "<f4", "<f4", "<f4", "<f4", "<f4", "<i4", "<f4", np.uint8]
    with open(path, "wb") as f:
        for part, dtype in zip(parts, dtypes, strict=True):
            f.write(
                part if isinstance(part, bytes) else np.ascontiguousarray(part, dtype=dtype or part.dtype).tobytes()
            )


def write_obj(mesh: lighting.Mesh, path: Path) -> None:
    """`mesh` as an OBJ (one v/vt/vn per vertex) with an MTL naming its texture by absolute path."""
    mtl = path.with_suffix(".mtl")
    mtl.write_text(f"newmtl stone\nKd 1 1 1\nillum 1\nmap_Kd {Path(mesh.texture).resolve()}\n")
    rows = [f"mtllib {mtl.name}", "usemtl stone"]
    rows += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.positions]
    rows += [f"vt {u:.9g} {v:.9g}" for u, v in mesh.uvs]
    rows += [f"vn {x:.9g} {y:.9g} {z:.9g}" for x, y, z in mesh.normals]
    rows += ["f " + " ".join(f"{i}/{i}/{i}" for i in corners) for corners in (mesh.triangles + 1).tolist()]
    path.write_text("\n".join(rows) + "\n")


def run(command: list[str]) -> str:
    """The command's standard output; its standard error on failure."""
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f"bench_frame: {' '.join(command)} failed ({done.returncode}):\n{done.stderr}")
    return done.stdout


def run_c(program: Path, scene_file: Path, frames: int, shot: Path | None) -> dict[str, float]:
    """The C program's medians (ms) for one run, named as the viewer's phases: shading (its
    per-corner lighting), drawing (glBegin..glEnd), swap (the rest of the frame)."""
    command = [str(program), str(scene_file), str(frames)] + ([str(shot)] if shot else [])
    out = run(command).split()
    values = dict(zip(out[::2], map(float, out[1::2]), strict=True))
    names = {"frame": "frame", "shading": "lighting", "drawing": "submit", "swap": "rest"}
    return {ours: values[f"{theirs}_median"] for ours, theirs in names.items()}


#: The viewer with its panel hidden (H) after the first frame's layout, as --stats would print it:
#: no command-line option hides the panel, so a child process drives the viewer itself.
HIDDEN_PANEL = """
import sys
from pathlib import Path
from app.model.scene import load_scene
from app.ui.viewer import Viewer, ViewerOptions
obj, rig, path, frames = Path(sys.argv[1]), Path(sys.argv[2]), sys.argv[3], int(sys.argv[4])
scene = load_scene(obj, rig, path, aspect={aspect})
with Viewer(scene, ViewerOptions(size={size}, vsync=False, animate=True)) as viewer:
    scene.show_panel = False
    for _ in range(frames):
        viewer.step()
    print(viewer.stats.summary(path))
"""


def run_viewer(
    obj: Path, rig: Path, path: str, frames: int, shot: Path, panel: bool = True, stream: str | None = None
) -> dict[str, float]:
    """The viewer's median phases (ms) for one run, from its --stats table (immediate mode on `stream`,
    its default when None); with `panel` False, the same frames with the panel hidden (no screenshot)."""
    if panel:
        command = [sys.executable, "-m", "app.main", str(obj), "--lights", str(rig), "--render", path]
        command += ["--screenshot", str(shot), "--frames", str(frames), "--stats", "--animate"]
        command += ["--stream", stream] if stream else []
    else:
        code = HIDDEN_PANEL.format(aspect=SIZE[0] / SIZE[1], size=SIZE)
        command = [sys.executable, "-c", code, str(obj), str(rig), path, str(frames)]
    out = run(command)
    phases = re.findall(r"^(shading|drawing|panel|swap|frame)\s+([\d.]+)", out, re.MULTILINE)
    return {name: float(median) for name, median in phases}


def save_ppm_as_png(ppm: Path, png: Path) -> None:
    """The C program's last frame (binary PPM) as a PNG."""
    from app.model.png import save_png

    header, data = ppm.read_bytes().split(b"\n255\n", 1)
    width, height = map(int, header.split()[1:3])
    save_png(np.frombuffer(data, np.uint8).reshape(height, width, 3), png)


def stream_submissions(mesh: lighting.Mesh, scene: Scene) -> dict[str, float]:
    """Median ms of each immediate-mode stream's glBegin..glEnd (colors taken in again) in this
    process, hidden window, nothing else running in it."""
    from OpenGL import GL

    from app.gl.frame_timing import FrameTimer
    from app.gl.render_immediate import ImmediateRenderer

    colors = np.clip(lighting.Lighting(mesh).update(scene.lights, scene.ambient), 0.0, 1.0).astype(np.float32)
    result = {}
    with FrameTimer(mesh, SIZE) as timer:
        for stream in STREAMS:
            renderer = ImmediateRenderer(mesh, textured=timer.texture is not None, stream=stream)
            timer.draw(renderer, mesh, colors, scene.camera)
            times = []
            for _ in range(15):
                GL.glFinish()
                start = time.perf_counter()
                renderer.draw(colors, changed=True)
                times.append(time.perf_counter() - start)
            result[stream] = 1e3 * statistics.median(times)
    return result


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--frames", type=int, default=120, help="frames per run (default 120: one circle of the light)")
    p.add_argument("--rounds", type=int, default=3, help="interleaved rounds (default 3)")
    p.add_argument("--shots", type=Path, help="directory for the last frame of each program, as PNGs")
    args = p.parse_args(argv)
    print(machine_name())
    load = f"{os.getloadavg()[0]:.1f}"  # other processes sharing the cores stretch every time below
    if args.shots:
        args.shots.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="vertexlight-bench-") as tmp_name:
        tmp = Path(tmp_name)
        program = build(tmp)
        rig = DEFAULT_SCENE.with_name(DEFAULT_SCENE.stem + "_rig.json")
        authored = load_scene(DEFAULT_SCENE, rig)
        dense_obj = tmp / "scene_10k.obj"
        write_obj(lighting.subdivide(authored.mesh, MAX_EDGE_10K), dense_obj)
        cases = []
        for obj in (DEFAULT_SCENE, dense_obj):
            scene = load_scene(obj, rig, aspect=SIZE[0] / SIZE[1])
            first_camera(scene)
            scene_file = tmp / f"{obj.stem}.bin"
            write_scene_file(scene_file, scene)
            cases.append((obj, scene, scene_file))
        runs: dict[tuple[str, str], list[dict[str, float]]] = {}
        for round_ in range(args.rounds):
            for obj, _, scene_file in cases:
                shot = args.shots if args.shots and round_ == args.rounds - 1 else None
                c_ppm = tmp / f"{obj.stem}_c.ppm" if shot else None
                runs.setdefault((obj.stem, "C"), []).append(run_c(program, scene_file, args.frames, c_ppm))
                for path in ("immediate", "arrays"):
                    png = (shot or tmp) / f"{obj.stem}_{path}.png"
                    runs.setdefault((obj.stem, path), []).append(run_viewer(obj, rig, path, args.frames, png))
                hidden = run_viewer(obj, rig, "immediate", args.frames, tmp / "unused.png", panel=False)
                runs.setdefault((obj.stem, "hidden"), []).append(hidden)
                elements = run_viewer(obj, rig, "immediate", args.frames, tmp / "unused.png", stream="elements")
                runs.setdefault((obj.stem, "elements"), []).append(elements)
                if c_ppm:
                    save_ppm_as_png(c_ppm, args.shots / f"{obj.stem}_c.png")
            print(f"round {round_ + 1}/{args.rounds} done", file=sys.stderr, flush=True)
        print(
            f"\n{args.frames} frames a run, {args.rounds} rounds, {SIZE[0]}x{SIZE[1]}, medians of run medians (ms); "
            f"load average {load} before, {os.getloadavg()[0]:.1f} after"
        )
        print("| scene | triangles | program | frame | ratio to C | shading | drawing | panel | swap (rest) |")
        print("|---|---:|---|---:|---:|---:|---:|---:|---:|")
        for obj, scene, _ in cases:
            c_frame = statistics.median(r["frame"] for r in runs[(obj.stem, "C")])
            for program_name, label in (
                ("C", "C, tutorial"),
                ("immediate", "viewer immediate"),
                ("hidden", "viewer immediate, panel hidden"),
                ("elements", "viewer immediate, `--stream elements`"),
                ("arrays", "viewer arrays"),
            ):
                rs = runs[(obj.stem, program_name)]
                frame = statistics.median(r["frame"] for r in rs)
                cells = [
                    f"{statistics.median(r[k] for r in rs):.2f}" if k in rs[0] else "-"
                    for k in ("shading", "drawing", "panel", "swap")
                ]
                print(
                    f"| {obj.stem} | {scene.mesh.triangle_count:,} | {label} | {frame:.2f} | "
                    f"{frame / c_frame:.2f}x | " + " | ".join(cells) + " |"
                )
        print("\nimmediate-mode streams, glBegin..glEnd with the colors taken in again (ms, this process)")
        print("| scene | " + " | ".join(STREAMS) + " |")
        print("|---|" + "---:|" * len(STREAMS))
        for obj, scene, _ in cases:
            times = stream_submissions(scene.mesh, scene)
            print(f"| {obj.stem} | " + " | ".join(f"{t:.2f}" for t in times.values()) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
