"""What a fresh process imports before it needs it: numba only at the first shade, matplotlib never for the viewer,
the window's libraries (glfw, OpenGL, imgui) not for `--help` or `report`."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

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
    scene = ROOT / "tests" / "data" / "obj" / "own" / "cube.obj"
    code = f"lighting_path = {str(scene)!r}\n" + PROBE
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert done.stdout.split("\n")[:2] == ["False False", "True False"]


HELP_PROBE = """
import sys
import app.main
try:
    app.main.main(sys.argv[1:])
except SystemExit:
    pass
import app.report.command
print(sorted({name.split(".")[0] for name in sys.modules} & {"glfw", "OpenGL", "imgui_bundle", "numba"}))
"""


@pytest.mark.parametrize("argv", [["--help"], ["report", "--help"]])
def test_help_and_the_report_command_load_neither_the_window_libraries_nor_numba(argv):
    done = subprocess.run(
        [sys.executable, "-c", HELP_PROBE, *argv], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert "usage: vertexlight" in done.stdout
    assert done.stdout.strip().splitlines()[-1] == "[]"


CACHE_PROBE = """
import sys
import lighting.shading.cache_load
if sys.argv[1] == "numba's own":
    lighting.shading.cache_load.install = lambda: False
from lighting.shading.warm import first_edits, first_error, first_frame
import lighting
mesh, lights = first_frame()
first_edits(mesh, lights)
first_error(mesh, lights)
registries = ("numba.np.linalg", "numba.typed.typeddict", "numba.np.random.generator_core")
print(any(name in sys.modules for name in registries), "numba.np.arrayobj" in sys.modules)
sys.stdout.write(lighting.shade(mesh, lights).tobytes().hex())
"""


def test_cached_kernels_load_without_numbas_compiler_registries_or_array_module_and_give_the_same_colors():
    runs = {
        loading: subprocess.run(
            [sys.executable, "-c", CACHE_PROBE, loading], capture_output=True, text=True, cwd=ROOT, check=True
        ).stdout.split("\n")
        for loading in ("lighter", "numba's own")
    }
    # neither the registries nor the module of numba's array code were imported: the lighter loading ran
    assert runs["lighter"][0] == "False False"
    assert runs["numba's own"][0] == "True True"
    assert runs["lighter"][1] == runs["numba's own"][1]  # bit-identical colors


GLFW_PROBE = """
import os
import subprocess
def refuse(*args, **kwargs):
    raise AssertionError("a subprocess was started")
subprocess.Popen = refuse
import app.gl
import glfw
print(glfw._glfw._name)
"""


def test_the_gl_layer_names_one_glfw_library_so_importing_glfw_starts_no_version_probe():
    from app.gl.glfw_library import bundled_library

    env = {k: v for k, v in os.environ.items() if k != "PYGLFW_LIBRARY"}
    done = subprocess.run([sys.executable, "-c", GLFW_PROBE], capture_output=True, text=True, cwd=ROOT, env=env)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == str(bundled_library())
    assert "imgui_bundle" in done.stdout  # the library imgui-bundle's native module links: one GLFW per process


def test_a_glfw_library_the_user_named_is_kept():
    env = {**os.environ, "PYGLFW_LIBRARY": "/opt/own/libglfw.so.3"}
    code = "import os, app.gl; print(os.environ['PYGLFW_LIBRARY'])"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, env=env, check=True)
    assert done.stdout.strip() == "/opt/own/libglfw.so.3"
