"""What a fresh process imports before it needs it: numba only at the first shade, matplotlib never for the viewer,
the window's libraries (glfw, OpenGL, imgui) not for `--help` or `report`."""

from __future__ import annotations

import ast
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


def dependency_patches(source: str) -> list[str]:
    """The assignments in `source` into a dependency's internals: a target rooted at a name imported from
    outside the project that reaches a private name (`numba.core.environment._rebuild_env`) or goes
    through more than one attribute (`caching.Cache.load_overload`: into a class). Public settings a
    dependency documents (`glfw.ERROR_REPORTING = ...`, `os.environ[...] = ...`) pass."""
    tree = ast.parse(source)
    foreign = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            foreign |= {(a.asname or a.name).split(".")[0] for a in node.names if a.name.split(".")[0] not in OURS}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module.split(".")[0] not in OURS:
            foreign |= {a.asname or a.name for a in node.names}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "setattr":
            targets = [ast.Attribute(node.args[0], getattr(node.args[1], "value", "?"))] if len(node.args) > 1 else []
        else:
            continue
        for target in targets:
            chain, root = [], target
            while isinstance(root, (ast.Attribute, ast.Subscript)):
                if isinstance(root, ast.Attribute):
                    chain.append(str(root.attr))
                root = root.value
            inside = len(chain) > 1 or any(name.startswith("_") for name in chain)
            if isinstance(root, ast.Name) and root.id in foreign and inside:
                found.append(ast.unparse(target))
    return found


#: Top-level packages of the project itself.
OURS = {"lighting", "app", "tests", "bench"}


def test_no_module_of_the_project_assigns_into_a_dependencys_internals():
    sources = sorted((ROOT / "lighting").rglob("*.py")) + sorted((ROOT / "app").rglob("*.py"))
    assert len(sources) > 30
    assert {str(path.relative_to(ROOT)): dependency_patches(path.read_text()) for path in sources} == {
        str(path.relative_to(ROOT)): [] for path in sources
    }


def test_the_dependency_patch_check_finds_a_replaced_method_a_private_function_and_a_private_table():
    patch = """
import sys
from numba.core import caching, environment
import numba.core.environment as env
caching.Cache.load_overload = lambda *a: None
environment._rebuild_env = print
env.Environment._memo["x"] = 1
setattr(caching.Cache, "load_overload", None)
sys.modules["x"] = None
"""
    assert dependency_patches(patch) == [
        "caching.Cache.load_overload",
        "environment._rebuild_env",
        "env.Environment._memo['x']",
        "caching.Cache.load_overload",
    ]
    assert dependency_patches("import glfw\nimport os\nglfw.ERROR_REPORTING = 'log'\nos.environ['A'] = '1'\n") == []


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
