"""What a fresh process imports before it needs it: numba only at the first shade, matplotlib never for the viewer."""

from __future__ import annotations

import subprocess
import sys

from tests.builders import ROOT

PROBE = """
import sys
import lighting
import app.main, app.ui.viewer
print("numba" in sys.modules, "matplotlib" in sys.modules)
mesh = lighting.load_obj(lighting_path)
lighting.shade(mesh, [lighting.PointLight(position=(0.0, 1.0, 0.0), color=(1.0, 1.0, 1.0), radius=5.0)])
print("numba" in sys.modules, "matplotlib" in sys.modules)
"""


def test_numba_loads_at_the_first_shade_and_the_viewer_never_loads_matplotlib():
    scene = ROOT / "tests" / "fixtures" / "obj" / "cube.obj"
    code = f"lighting_path = {str(scene)!r}\n" + PROBE
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert done.stdout.split("\n")[:2] == ["False False", "True False"]
