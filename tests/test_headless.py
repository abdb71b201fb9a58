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


#: The core's layers, lowest first: a module may import its own layer's modules and those below.
CORE_LAYERS = ("model", "geometry", "io", "shading", "measuring", "adaptive")
#: Reaching up, on purpose: the warm-up runs every kernel the viewer uses, the error readout's too.
CORE_TOOLS = {"lighting.shading.warm"}


def _core_layer(module: str) -> str:
    """The layer of a module of lighting/: its subpackage, or the data model for lighting.mesh and the like."""
    parts = module.split(".")
    return parts[1] if len(parts) > 2 and parts[1] in CORE_LAYERS else "model"


def _core_imports(path, module: str) -> list[str]:
    """The lighting modules a source file imports (relative imports resolved)."""
    import ast

    package = module.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [a.name for a in node.names if a.name.startswith("lighting.")]
        elif isinstance(node, ast.ImportFrom):
            base = package[: len(package) - node.level + 1]
            target = node.module if node.level == 0 else ".".join([*base, *filter(None, [node.module])])
            if target.startswith("lighting."):
                found += [target]
    return found


def test_each_layer_of_the_core_imports_only_its_own_and_the_layers_below():
    from tests.builders import ROOT

    rank = {layer: i for i, layer in enumerate(CORE_LAYERS)}
    upward = []
    sources = [p for p in sorted((ROOT / "lighting").rglob("*.py")) if p.name != "__init__.py"]
    for path in sources:
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        if module in CORE_TOOLS:
            continue
        for target in _core_imports(path, module):
            if rank[_core_layer(target)] > rank[_core_layer(module)]:
                upward.append(f"{module} imports {target}")
    assert len(sources) >= 15
    assert {_core_layer(".".join(p.relative_to(ROOT).with_suffix("").parts)) for p in sources} == set(CORE_LAYERS)
    assert upward == []


def test_the_core_layer_check_sees_a_relative_import_from_the_data_model_into_shading(tmp_path):
    source = tmp_path / "mesh.py"
    source.write_text("from .shading.compiled import kernels\nfrom ..light import PointLight\nimport lighting.io.obj\n")
    assert _core_imports(source, "lighting.geometry.tiles") == [
        "lighting.geometry.shading.compiled",
        "lighting.light",
        "lighting.io.obj",
    ]
    assert _core_imports(source, "lighting.mesh") == ["lighting.shading.compiled", "lighting.io.obj"]
    assert _core_layer("lighting.shading.compiled") == "shading" and _core_layer("lighting.mesh") == "model"
