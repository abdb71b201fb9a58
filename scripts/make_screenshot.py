"""Regenerate the README's screenshots: the viewer on the bundled room in the split view, panel shown,
and the adaptive mesh's wireframe over three torches' pools.

    xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX" .venv/bin/python scripts/make_screenshot.py [OUT.png]
    xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX" .venv/bin/python scripts/make_screenshot.py --adaptive

(defaults: docs/screenshot.png, docs/adaptive.png). 1280x720. The room: vertex lighting left of
the divider, the exact per-pixel view right of it; the divider crosses the blue light's pool
on the back wall (one big quad, where vertex lighting misses it). The adaptive one: the floor of
8 big triangles of `bench/bench_adaptive.py` in adaptive mode (A) with the wireframe (W). Each
waits for the panel's error reading, so the screenshot shows it.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from app.model.picking import project  # noqa: E402
from app.model.png import save_png  # noqa: E402
from app.model.scene import DEFAULT_SCENE, Scene, load_scene  # noqa: E402
from app.ui.viewer import Viewer, ViewerOptions  # noqa: E402

SIZE = (1280, 720)
#: Seconds to wait for the background error reading (it takes well under one).
WAIT = 30.0


def split_at_blue_pool(scene: Scene) -> None:
    """The split view, the divider across the blue light's pool on the back wall of the room."""
    scene.set_view_mode("split")
    blue = next(light for light in scene.lights if light.color[2] > light.color[0])
    wall = np.array([blue.position[0], blue.position[1], scene.mesh.bounds[0][2]])  # the pool on the back wall
    scene.set_split(project(scene.camera, wall, *SIZE)[0] / SIZE[0])


def adaptive_floor() -> Scene:
    """The benchmark's floor of 8 big triangles under three torches, adaptive, its wireframe shown."""
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_adaptive import AMBIENT, floor

    mesh, lights = floor()
    scene = Scene(mesh, lights, AMBIENT, aspect=SIZE[0] / SIZE[1])
    scene.set_adaptive(True)
    scene.toggle_wireframe()
    return scene


def main() -> int:
    adaptive = "--adaptive" in sys.argv[1:]
    paths = [a for a in sys.argv[1:] if a != "--adaptive"]
    out = Path(paths[0]) if paths else ROOT / "docs" / ("adaptive.png" if adaptive else "screenshot.png")
    scene = adaptive_floor() if adaptive else load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    with Viewer(scene, ViewerOptions(size=SIZE, vsync=False)) as viewer:
        if not adaptive:
            split_at_blue_pool(scene)  # once the viewer has framed the room
        deadline = time.monotonic() + WAIT
        while viewer.watch.reading is None and time.monotonic() < deadline:
            viewer.step()
        for _ in range(30):  # the frame-time plot fills
            viewer.step()
        save_png(viewer.screenshot(), out)
    print(f"screenshot saved to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
