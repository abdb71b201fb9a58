"""The headless layers stay headless: importing them pulls in no GL, windowing or GUI library."""

import subprocess
import sys

import pytest

#: The packages that must run without a display: the numpy core and the viewer's model.
HEADLESS_PACKAGES = ("lighting", "app.model")

#: Top-level names of the libraries a headless package must not load.
GUI_LIBRARIES = "{'OpenGL', 'glfw', 'imgui_bundle', 'imgui'}"


@pytest.mark.parametrize("package", HEADLESS_PACKAGES)
def test_importing_every_module_of_a_headless_package_imports_no_gl_glfw_or_imgui(package):
    code = (
        "import importlib, pkgutil, sys\n"
        f"package = importlib.import_module({package!r})\n"
        "names = [m.name for m in pkgutil.walk_packages(package.__path__, package.__name__ + '.')]\n"
        "for name in names:\n"
        "    importlib.import_module(name)\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {GUI_LIBRARIES})\n"
        "print(len(names))\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    count, bad = out.stdout.split("\n")[:2]
    assert int(count) >= 5, f"{package}: too few modules found to check ({count})"
    assert bad == ""


#: Each layer of app/ and the layers of app/ it must not import (the layers after it).
LATER_LAYERS = {
    "model": ("app.gl", "app.ui", "app.report"),
    "gl": ("app.ui", "app.report"),
    "ui": ("app.report",),
}


@pytest.mark.parametrize("layer", sorted(LATER_LAYERS))
def test_a_layer_of_app_imports_no_layer_after_it(layer):
    import ast

    from tests.builders import ROOT

    found = []
    for path in sorted((ROOT / "app" / layer).glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            found += [f"{path.name}: {n}" for n in names if n.startswith(LATER_LAYERS[layer])]
    assert len(list((ROOT / "app" / layer).glob("*.py"))) >= 3
    assert found == []
