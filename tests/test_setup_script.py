"""scripts/setup_venv.sh on a project of its layout: a first run prints only its own line."""

from __future__ import annotations

import os
import shutil
import subprocess

from tests.builders import ROOT

#: A project laid out as vertexlight is (its packages at the top, named in pyproject.toml), which is
#: what makes setuptools' editable install print its "Editable installation" banner; no dependencies.
PYPROJECT = """[build-system]
requires = ["setuptools>=77"]
build-backend = "setuptools.build_meta"

[project]
name = "layout-probe"
version = "0.1"

[tool.setuptools]
packages = ["app"]
"""


def test_the_first_setup_prints_no_setuptools_banner_only_the_compiling_line(tmp_path):
    (tmp_path / "scripts").mkdir()
    shutil.copy(ROOT / "scripts" / "setup_venv.sh", tmp_path / "scripts")
    (tmp_path / "pyproject.toml").write_text(PYPROJECT)
    (tmp_path / "app").mkdir()
    (tmp_path / "app" / "__init__.py").write_text("")
    (tmp_path / "app" / "warm.py").write_text("")  # the kernels' compile, which this project has none of
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONWARNINGS", "VIRTUAL_ENV")}
    done = subprocess.run(
        ["bash", "scripts/setup_venv.sh"], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert (tmp_path / ".venv" / "bin" / "python").exists()
    said = [line for line in (done.stdout + done.stderr).splitlines() if not line.startswith("WARNING: Location")]
    assert "Editable installation" not in done.stderr and "!!" not in done.stderr, said
    assert said == ["Compiling the lighting kernels (once per install)..."], said
