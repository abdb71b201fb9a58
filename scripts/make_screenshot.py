"""Regenerate the README's screenshot: the viewer on the bundled room in the split view, panel shown.

    xvfb-run -a -s "-screen 0 1920x1080x24 +extension GLX" .venv/bin/python scripts/make_screenshot.py [OUT.png]

(default: docs/screenshot.png). 1280x720; vertex lighting left of the divider,
the exact per-pixel view right of it; the divider crosses the blue light's pool
on the back wall (one big quad, where vertex lighting misses it). Waits for the
panel's error reading, so the screenshot shows it.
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
from app.model.scene import DEFAULT_SCENE, load_scene  # noqa: E402
from app.ui.viewer import Viewer, ViewerOptions  # noqa: E402

SIZE = (1280, 720)
#: Seconds to wait for the background error reading (it takes well under one).
WAIT = 30.0


def main() -> int:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "screenshot.png"
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    with Viewer(scene, ViewerOptions(size=SIZE, vsync=False)) as viewer:
        scene.set_view_mode("split")
        blue = next(light for light in scene.lights if light.color[2] > light.color[0])
        wall = np.array([blue.position[0], blue.position[1], scene.mesh.bounds[0][2]])  # the pool on the back wall
        scene.set_split(project(scene.camera, wall, *SIZE)[0] / SIZE[0])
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
