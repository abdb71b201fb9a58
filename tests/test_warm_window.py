"""app.warm: what the setup scripts compile ahead covers everything the viewer's start uses."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from tests.test_faults_window import run_vertexlight

pytestmark = pytest.mark.window


def cached_files(folder) -> set[str]:
    return {str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file()}


def test_after_the_warm_up_the_viewer_starts_and_reads_its_error_without_compiling_anything(tmp_path):
    cache = tmp_path / "numba"
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run(
        [sys.executable, "-m", "app.warm"], capture_output=True, text=True, env=env, timeout=300, check=False
    )
    assert done.returncode == 0, done.stderr
    assert "lighting kernels and the immediate-mode loop compiled and cached" in done.stderr
    warmed = cached_files(cache)
    assert any(name.endswith(".nbi") for name in warmed), warmed  # numba's cache index files
    # the bundled scene, its first frames and the background error readout (it settles 0.3 s after start)
    shot = run_vertexlight("--screenshot", str(tmp_path / "shot.png"), "--frames", "40", env=env, cwd=tmp_path)
    assert shot.returncode == 0, shot.stderr
    # immediate mode's default stream, the compiled per-corner loop
    immediate = run_vertexlight("--render", "immediate", "--screenshot", str(tmp_path / "immediate.png"), env=env)
    assert immediate.returncode == 0, immediate.stderr
    assert cached_files(cache) == warmed  # nothing new compiled: the warm-up covered it all
