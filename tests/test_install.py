"""A normal install: the wheel built, installed into a fresh virtual environment, and run as a user
would, from an unrelated folder with an empty HOME and a read-only site-packages (a system or
pipx install): the bundled room opens lit and the report runs, the kernels compiled once into the
user's cache with a word on screen. Builds and installs for real (pip's local cache makes the
dependencies quick): about a minute on a loaded 2-core machine."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tests.builders import ROOT

pytestmark = pytest.mark.window  # the screenshot needs the display the test command provides


def _run(command: list[str], **kwargs) -> subprocess.CompletedProcess:
    return subprocess.run(command, capture_output=True, text=True, timeout=600, **kwargs)


def _read_only(site_packages: Path, command: list[str]) -> list[str]:
    """`command` run with site-packages read-only: for root (whom permission bits do not stop) in a
    mount namespace of its own with the folder bound read-only; for others, the bits are cleared."""
    if os.geteuid() != 0:
        subprocess.run(["chmod", "-R", "a-w", str(site_packages)], check=True)
        return command
    script = 'mount --bind -o ro "$0" "$0" && exec "$@"'
    return ["unshare", "--mount", "sh", "-c", script, str(site_packages), *command]


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A fresh virtual environment with the wheel of this checkout installed (not editable)."""
    work = tmp_path_factory.mktemp("install")
    built = _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(work / "wheel"), str(ROOT)])
    assert built.returncode == 0, built.stderr
    (wheel,) = (work / "wheel").glob("vertexlight-*.whl")
    subprocess.run([sys.executable, "-m", "venv", str(work / "venv")], check=True)
    python = work / "venv" / "bin" / "python"
    done = _run([str(python), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(wheel)])
    assert done.returncode == 0, done.stderr
    return work / "venv"


def _user_env(home: Path, venv: Path) -> dict[str, str]:
    """A user's environment: the venv's commands on PATH, an empty HOME, the display; nothing of ours."""
    env = {"PATH": f"{venv / 'bin'}:/usr/bin:/bin", "HOME": str(home), "LANG": "C.UTF-8"}
    env |= {k: os.environ[k] for k in ("DISPLAY", "XAUTHORITY") if k in os.environ}
    return env


def _site_packages(venv: Path) -> Path:
    paths = sysconfig.get_paths(vars={"base": str(venv), "platbase": str(venv)})
    return Path(paths["purelib"])


def test_the_wheel_holds_only_our_packages_and_the_bundled_room(installed: Path) -> None:
    site = _site_packages(installed)
    record = next(site.glob("vertexlight-*.dist-info")) / "RECORD"
    roots = {line.split(",")[0].split("/")[0] for line in record.read_text().splitlines()}
    assert roots - {".."} == {"app", "lighting", record.parent.name}  # "..": the vertexlight command in bin/
    assets = site / "app" / "assets"
    for name in ("scene.obj", "scene.mtl", "scene_rig.json", "scene_texture.png"):
        assert (assets / name).read_bytes() == (ROOT / "assets" / name).read_bytes()


def test_an_installed_copy_opens_the_lit_room_and_reports_from_any_folder_with_a_read_only_site_packages(
    installed: Path, tmp_path: Path
) -> None:
    home, elsewhere = tmp_path / "home", tmp_path / "elsewhere"
    home.mkdir()
    elsewhere.mkdir()
    env = _user_env(home, installed)
    site = _site_packages(installed)
    shot = elsewhere / "room.png"
    command = _read_only(site, ["vertexlight", "--screenshot", str(shot), "--size", "640x360"])
    first = _run(command, cwd=elsewhere, env=env)
    assert first.returncode == 0, first.stderr
    assert "compiling the lighting kernels once" in first.stderr
    # compiled into the user's cache, nothing into the read-only package
    assert list((home / ".cache" / "numba").rglob("kernels.*.nbi"))
    assert not list(site.rglob("*.nbi"))
    pixels = np.asarray(Image.open(shot).convert("RGB"), dtype=np.float64)
    assert pixels.shape == (360, 640, 3)
    lit = pixels.max(axis=2) > 40
    assert lit.mean() > 0.5, f"only {lit.mean():.0%} of the room is lit"
    assert (pixels[..., 0] - pixels[..., 2] > 60).any() and (pixels[..., 2] - pixels[..., 0] > 60).any()  # red, blue

    again = _run(command, cwd=elsewhere, env=env)
    assert again.returncode == 0, again.stderr
    assert "compiling" not in again.stderr  # the cache is loaded

    report = _run(_read_only(site, ["vertexlight", "report", "--json"]), cwd=elsewhere, env=env)
    assert report.returncode == 0, report.stderr
    result = json.loads(report.stdout)
    assert Path(result["scene"]).resolve().is_relative_to(site.resolve())
    assert len(result["levels"]) >= 2
