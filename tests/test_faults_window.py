"""The viewer's faults, each provoked for real where the system allows it: what the user sees
(exit status, the one line on stderr, the panel notice, the picture) and what is left on disk.

Windowed tests run the real viewer on the display (Xvfb in CI) and fail without one. Where a
fault cannot be produced for real (a full disk, a read-only directory when the tests run as
root, a 0-pixel window, which X refuses), the failing system call is replaced by one raising
the error the system would.
"""

from __future__ import annotations

import copy
import errno
import io
import os
import shutil
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import glfw
import numpy as np
import pytest
from OpenGL import GL
from PIL import Image

import lighting
from app import main as cli
from app.gl import window
from app.gl.texture import read_image
from app.gl.window import WindowError
from app.model.png import save_png, timestamped_path
from app.model.scene import Scene, load_scene
from tests.builders import DEFAULT_SCENE
from tests.test_files import assert_a_full_disk_keeps_the_old_file
from tests.test_viewer_window import render

VERTEXLIGHT = Path(sys.executable).with_name("vertexlight")  # the installed command
SIZE = (640, 360)


def run_vertexlight(*args: str, env: dict[str, str] | None = None, cwd: Path | None = None):
    return subprocess.run(
        [str(VERTEXLIGHT), *args],
        capture_output=True,
        text=True,
        timeout=300,
        env=env if env is not None else dict(os.environ),
        cwd=cwd,
    )


def one_line(text: str) -> str:
    """`text` if it is exactly one line (a trailing newline allowed); fails otherwise."""
    lines = text.splitlines()
    assert len(lines) == 1, text
    return lines[0]


def without_display() -> dict[str, str]:
    return {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}


def copy_default_scene(folder: Path) -> Path:
    folder.mkdir()
    for name in ("scene.obj", "scene.mtl", "scene_texture.png", "scene_rig.json"):
        shutil.copy(DEFAULT_SCENE.parent / name, folder / name)
    return folder / "scene.obj"


@pytest.fixture
def default_scene() -> Scene:
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    return scene


# ----- no display, no suitable OpenGL context -------------------------------------------------


@pytest.mark.parametrize("display", [None, ":4321"], ids=["DISPLAY unset", "DISPLAY with no server"])
def test_without_a_display_the_command_exits_2_with_one_line_naming_the_display(tmp_path, display):
    env = without_display()
    if display is not None:
        env["DISPLAY"] = display
    out = tmp_path / "x.png"
    done = run_vertexlight("--screenshot", str(out), "--frames", "1", env=env)
    assert done.returncode == 2
    line = one_line(done.stderr)
    assert line.startswith("vertexlight: ") and "display" in line and "xvfb-run" in line
    assert "Traceback" not in done.stderr and done.stdout == "" and not out.exists()


def test_a_driver_below_opengl_1_2_is_refused_naming_the_minimum_and_what_it_offers(tmp_path):
    """Mesa told to offer OpenGL 1.1: the context glfw gives is checked after it is made current."""
    out = tmp_path / "x.png"
    done = run_vertexlight(
        "--screenshot", str(out), "--frames", "1", env=dict(os.environ, MESA_GL_VERSION_OVERRIDE="1.1")
    )
    assert done.returncode == 2, done.stderr
    line = one_line(done.stderr)
    assert line.startswith("vertexlight: the viewer needs OpenGL 1.2 or newer: the driver offers OpenGL 1.1"), line
    assert "llvmpipe" in line  # GL_RENDERER
    assert "Traceback" not in done.stderr and not out.exists()


@pytest.mark.parametrize("override", ["3.2", "2.1", "1.2"])
def test_drivers_below_the_old_opengl_3_3_minimum_now_run_the_viewer(tmp_path, override):
    """Each of these was refused while the viewer asked for a 3.3 compatibility context."""
    out = tmp_path / "x.png"
    env = dict(os.environ, MESA_GL_VERSION_OVERRIDE=override)
    done = run_vertexlight("--screenshot", str(out), "--frames", "2", "--size", "960x540", env=env)
    assert done.returncode == 0, done.stderr
    with Image.open(out) as image:
        pixels = np.asarray(image).astype(int)
    assert pixels.shape == (540, 960, 3) and (pixels[..., 0] - pixels[..., 2]).max() > 80  # the red pool


def test_a_missing_entry_point_is_named_with_what_the_driver_offers(monkeypatch, floor):
    from app.ui.viewer import Viewer

    monkeypatch.setattr(GL, "glPushClientAttrib", None)  # what a GL library without it would give
    with pytest.raises(WindowError, match=r"needs OpenGL 1\.2 with glPushClientAttrib: the driver offers OpenGL \d"):
        Viewer(Scene(floor()))


def test_an_impossible_context_version_makes_main_return_2_and_leaves_glfw_clean(monkeypatch, capsys, floor):
    from app.ui.viewer import Viewer

    monkeypatch.setattr(window, "NEEDED_VERSION", (9, 9))  # no driver offers it
    assert cli.main(["--frames", "1"]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith("vertexlight: the viewer needs OpenGL 9.9 or newer: the driver offers OpenGL "), line
    with pytest.raises(WindowError, match=r"needs OpenGL 9\.9 or newer: the driver offers OpenGL \d+\.\d+"):
        Viewer(Scene(floor()))
    monkeypatch.undo()
    with Viewer(Scene(floor())) as viewer:  # every failed attempt terminated glfw
        assert viewer.screenshot().shape == (720, 1280, 3)


# ----- minimised, tiny and storm-resized windows ------------------------------------------------


def test_a_hidden_window_and_a_1x1_window_render_without_error_and_recover(open_viewer, default_scene):
    """X11 has no 0x0 window: minimising unmaps it (hide), and the smallest size is 1x1.
    The 0x0 framebuffer other systems report is test_viewer_window's zero-size test."""
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    normal = render(viewer)
    glfw.hide_window(viewer.window)
    for _ in range(3):
        viewer.step()
    glfw.show_window(viewer.window)
    assert np.array_equal(render(viewer), normal)

    glfw.set_window_size(viewer.window, 1, 1)
    tiny = render(viewer)
    assert tiny.shape == (1, 1, 3) and GL.glGetError() == GL.GL_NO_ERROR
    viewer.on_scroll(0.0, 1.0)
    viewer.on_scroll(0.0, -1.0)
    assert np.isfinite(scene.camera.target).all() and np.isfinite(scene.camera.distance)
    glfw.set_window_size(viewer.window, *SIZE)
    assert np.abs(render(viewer) - normal).max() <= 1


class ReportedSize:
    """glfw's size queries, except that `zero` (a size with a 0) is reported instead while set:
    what glfw says of a minimised window on systems that shrink it to 0x0."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.zero: tuple[int, int] | None = None
        real_framebuffer, real_window = glfw.get_framebuffer_size, glfw.get_window_size
        monkeypatch.setattr(glfw, "get_framebuffer_size", lambda w: self.zero or real_framebuffer(w))
        monkeypatch.setattr(glfw, "get_window_size", lambda w: self.zero or real_window(w))


def test_a_resize_storm_renders_every_size_and_ends_on_the_right_picture(open_viewer, default_scene, monkeypatch):
    scene = default_scene
    viewer = open_viewer(scene, SIZE)
    reported = ReportedSize(monkeypatch)
    rng = np.random.default_rng(6)
    sizes = [tuple(int(v) for v in rng.integers(1, 1921, size=2)) for _ in range(200)]
    special = [(0, 0), (0, 500), (700, 0), (1, 1), (1, 800), (900, 1), (4096, 4096), (4096, 1), (1, 4096), (2, 2)]
    for k, size in enumerate(special):
        sizes[17 * k + 3] = size
    sizes[-1] = (777, 555)  # odd: rows not a multiple of 4 bytes
    rendered = 0
    for k, (w, h) in enumerate(sizes):
        if min(w, h) == 0:  # X refuses a 0-pixel window (a fatal BadValue): report it instead
            reported.zero = (w, h)
        else:
            reported.zero = None
            glfw.set_window_size(viewer.window, w, h)
        if k % 3 == 0 or min(w, h) <= 1 or max(w, h) >= 4096:
            shot = viewer.screenshot()
            fw, fh = glfw.get_framebuffer_size(viewer.window)
            assert shot.shape == (fh, fw, 3) and (fw, fh) == (w, h)
            assert GL.glGetError() == GL.GL_NO_ERROR
            rendered += 1
    assert rendered > 70
    last = render(viewer)
    assert last.shape == (555, 777, 3) and GL.glGetError() == GL.GL_NO_ERROR

    camera = copy.deepcopy(scene.camera)
    viewer.close()
    fresh = open_viewer(scene, (777, 555))
    scene.camera = camera  # the fresh window framed the scene for its own size: compare the same view
    expected = render(fresh)
    diff = np.abs(last - expected)
    assert expected.std() > 10 and diff.max() <= 2 and diff.mean() < 0.01


def test_p_on_a_0x0_window_says_the_frame_is_empty_and_keeps_running(open_viewer, tmp_path, monkeypatch):
    scene = load_scene(copy_default_scene(tmp_path / "room"), aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, SIZE)
    viewer.step()
    reported = ReportedSize(monkeypatch)
    reported.zero = (0, 0)
    viewer.on_char(ord("p"))
    viewer.step()
    assert not viewer.should_close
    assert scene.notice.error and scene.notice.text.startswith("screenshot not saved: ")
    assert "empty" in scene.notice.text
    left = sorted(p.name for p in (tmp_path / "room").iterdir())
    assert left == ["scene.mtl", "scene.obj", "scene_rig.json", "scene_texture.png"]  # no PNG, no temporary
    reported.zero = None
    assert viewer.screenshot().shape == (SIZE[1], SIZE[0], 3)  # still drawing once restored


# ----- textures that cannot be decoded, and odd modes that can ------------------------------


def png_bytes(width: int, height: int, depth: int, color_type: int, rows: bytes) -> bytes:
    """A PNG written chunk by chunk, so that its header can claim anything."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, depth, color_type, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


def valid_png() -> bytes:
    pixels = (np.random.default_rng(1).random((64, 64, 3)) * 255).astype(np.uint8)
    data = io.BytesIO()
    Image.fromarray(pixels).save(data, format="PNG")
    return data.getvalue()


BROKEN_TEXTURES = {
    "truncated PNG": (valid_png()[:400], "truncated"),
    "text named .png": (b"this is not an image\n", "not an image file"),
    "0-byte file": (b"", "the file is empty"),
    "bomb 100000x100000": (png_bytes(100_000, 100_000, 8, 2, b"\0" * 64), "too large to decode safely"),
    "bomb 10000x10000 (Pillow warns)": (png_bytes(10_000, 10_000, 8, 2, b"\0" * 64), "too large to decode safely"),
    "a directory": ("dir", "is a directory, not a texture image"),
    "a named pipe": ("fifo", "not a regular file"),  # opening it for reading would wait for a writer
}


def write_texture(path: Path, content: bytes | str) -> Path:
    if content == "dir":
        path.mkdir()
    elif content == "fifo":
        os.mkfifo(path)
    else:
        path.write_bytes(content)
    return path


@pytest.mark.parametrize("case", BROKEN_TEXTURES)
def test_an_undecodable_texture_raises_valueerror_saying_why(tmp_path, case):
    content, reason = BROKEN_TEXTURES[case]
    path = write_texture(tmp_path / "stone.png", content)
    with pytest.raises(ValueError, match=reason):
        read_image(path, max_size=4096)


def textured_quad_scene(folder: Path, texture: str) -> Scene:
    (folder / "room.mtl").write_text(f"newmtl m\nmap_Kd {texture}\n")
    obj = "mtllib room.mtl\nusemtl m\nv -2 0 2\nv 2 0 2\nv 2 0 -2\nv -2 0 -2\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
    (folder / "room.obj").write_text(obj + "vn 0 1 0\nf 1/1/1 2/2/1 3/3/1 4/4/1\n")
    scene = load_scene(folder / "room.obj", aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    return scene


def untextured(scene: Scene) -> Scene:
    m = scene.mesh
    plain = Scene(lighting.Mesh(m.positions, m.normals, m.triangles), scene.lights, scene.ambient)
    plain.show_panel = False
    return plain


@pytest.mark.parametrize("case", BROKEN_TEXTURES)
def test_an_undecodable_texture_warns_and_draws_as_if_untextured(open_viewer, tmp_path, capsys, case):
    content, reason = BROKEN_TEXTURES[case]
    write_texture(tmp_path / "stone.png", content)
    scene = textured_quad_scene(tmp_path, "stone.png")
    viewer = open_viewer(scene, SIZE)
    warning = one_line(capsys.readouterr().err)
    assert warning.startswith("vertexlight: warning: texture ") and "stone.png" in warning
    assert reason in warning and "drawing it white" in warning
    assert scene.notice.error and reason in scene.notice.text
    white = render(viewer)
    viewer.close()
    expected = render(open_viewer(untextured(scene), SIZE))
    assert expected.std() > 5 and np.abs(white - expected).max() <= 1


def grey_levels() -> np.ndarray:
    """An 8x8 8-bit grey pattern using the whole range."""
    return (np.arange(64, dtype=np.uint8).reshape(8, 8) * 4 + 3).astype(np.uint8)


def odd_mode_files(folder: Path) -> dict[str, tuple[Path, np.ndarray]]:
    """Files in modes other than 8-bit RGB, each with the RGBA (top row first) it must read as."""
    grey = grey_levels()
    rgb = np.stack([grey, grey[::-1], 255 - grey], axis=2)
    opaque = np.full_like(grey, 255)

    def rgba(channels: np.ndarray, alpha: np.ndarray = opaque) -> np.ndarray:
        channels = channels if channels.ndim == 3 else np.stack([channels] * 3, axis=2)
        return np.concatenate([channels, alpha[..., None]], axis=2)

    def sixteen_bit(levels: np.ndarray) -> bytes:  # PNG rows: filter byte 0, then big-endian samples
        return b"".join(b"\0" + (row.astype(">u2") * 257).tobytes() for row in levels.reshape(len(levels), -1))

    bits = grey >= 128
    colors = np.random.default_rng(3).integers(0, 256, size=(16, 3), dtype=np.uint8)
    palette = Image.fromarray(grey // 16, "P")
    palette.putpalette(colors.ravel().tolist())
    images = {
        "palette.png": palette,
        "grey.png": Image.fromarray(grey, "L"),
        "grey-alpha.png": Image.fromarray(np.stack([grey, 255 - grey], axis=2), "LA"),
        "grey16.png": Image.fromarray(grey.astype(np.uint16) * 257),
        "bilevel.png": Image.fromarray(bits).convert("1"),
        "cmyk.tif": Image.fromarray(np.concatenate([255 - rgb, np.zeros_like(grey)[..., None]], axis=2), "CMYK"),
    }
    for name, image in images.items():
        image.save(folder / name)
    (folder / "grey16-raw.png").write_bytes(png_bytes(8, 8, 16, 0, sixteen_bit(grey)))
    (folder / "rgb16.png").write_bytes(png_bytes(8, 8, 16, 2, sixteen_bit(rgb)))
    expected = {
        "palette.png": rgba(colors[grey // 16]),
        "grey.png": rgba(grey),
        "grey-alpha.png": rgba(grey, 255 - grey),
        "grey16.png": rgba(grey),
        "bilevel.png": rgba(np.where(bits, 255, 0).astype(np.uint8)),
        "cmyk.tif": rgba(rgb),
        "grey16-raw.png": rgba(grey),
        "rgb16.png": rgba(rgb),
    }
    return {name: (folder / name, value) for name, value in expected.items()}


ODD_MODES = {
    "palette.png": "P",
    "grey.png": "L",
    "grey-alpha.png": "LA",
    "grey16.png": "I;16",
    "bilevel.png": "1",
    "cmyk.tif": "CMYK",
    "grey16-raw.png": "I;16",
    "rgb16.png": "RGB",  # Pillow keeps the high byte of each 16-bit sample
}


def test_textures_in_odd_modes_read_as_their_rgba_colors(tmp_path):
    files = odd_mode_files(tmp_path)
    assert set(files) == set(ODD_MODES)
    for name, (path, rgba) in files.items():
        with Image.open(path) as image:
            assert image.mode == ODD_MODES[name], name
        assert np.array_equal(read_image(path, max_size=4096), rgba[::-1]), name


def test_16_bit_grey_is_scaled_to_8_bits_not_clipped(tmp_path):
    levels = np.array([[0, 1000, 32768, 65535]], dtype=np.uint16)
    Image.fromarray(levels).save(tmp_path / "g.png")
    assert read_image(tmp_path / "g.png", max_size=16)[0, :, 0].tolist() == [0, 4, 128, 255]


def test_a_cielab_texture_is_refused_rather_than_read_as_rgb(tmp_path):
    Image.new("LAB", (4, 4), (50, 20, 20)).save(tmp_path / "lab.tif")
    with pytest.raises(ValueError, match="CIELAB"):
        read_image(tmp_path / "lab.tif", max_size=16)


@pytest.mark.parametrize("name", ["palette.png", "grey16-raw.png", "rgb16.png"])
def test_an_odd_mode_texture_draws_as_its_8_bit_rgb_twin(open_viewer, tmp_path, capsys, name):
    odd = tmp_path / "odd"
    odd.mkdir()
    path, rgba = odd_mode_files(odd)[name]
    twin = tmp_path / "twin"
    twin.mkdir()
    Image.fromarray(np.ascontiguousarray(rgba[..., :3])).save(twin / "t.png")
    shutil.copy(path, odd / "t.png")
    images = []
    for folder in (odd, twin):
        viewer = open_viewer(textured_quad_scene(folder, "t.png"), SIZE)
        images.append(render(viewer))
        viewer.close()
    assert capsys.readouterr().err == ""
    assert images[0].std() > 10 and np.array_equal(images[0], images[1])


# ----- rigs saved where they cannot be written ------------------------------------------------


def failing(exc: OSError, original, only: Path | None = None):
    """`original` (an os function) raising `exc`, for every call or only for paths inside `only`."""

    def call(*args, **kwargs):
        if only is None or Path(args[0]).parent == only:
            raise exc
        return original(*args, **kwargs)

    return call


RIG_FAULTS = {
    "disk full at fsync": ("fsync", errno.ENOSPC, "No space left on device"),
    "disk full at rename": ("replace", errno.ENOSPC, "No space left on device"),
    "read-only directory": ("open", errno.EROFS, "Read-only file system"),
}


@pytest.mark.parametrize("case", RIG_FAULTS)
def test_a_rig_saved_on_a_full_disk_or_read_only_directory_keeps_the_old_one_and_says_so(
    floor, tmp_path, monkeypatch, case
):
    name, code, text = RIG_FAULTS[case]
    path = tmp_path / "rig.json"
    scene = Scene(floor(), [lighting.PointLight((0.0, 1.0, 0.0), radius=2.0, name="old")])
    assert scene.save_rig_file(path)
    before = path.read_bytes()
    scene.update_light(0, name="new", color=(0.5, 0.0, 0.0))
    only = tmp_path if name == "open" else None
    monkeypatch.setattr(os, name, failing(OSError(code, os.strerror(code)), getattr(os, name), only))
    assert not scene.save_rig_file(path)
    monkeypatch.undo()
    assert scene.notice.error and scene.notice.text.startswith("rig not saved: ")
    assert str(path) in scene.notice.text and text in scene.notice.text
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["rig.json"]


def test_a_rig_saved_where_a_file_stands_for_the_directory_says_so(floor, tmp_path):
    (tmp_path / "rigs").write_text("a file, not a directory")
    scene = Scene(floor())
    assert not scene.save_rig_file(tmp_path / "rigs" / "rig.json")
    assert scene.notice.error and "Not a directory" in scene.notice.text
    assert (tmp_path / "rigs").read_text() == "a file, not a directory"


# ----- the scene's directory deleted while the viewer runs -------------------------------------


def test_the_viewer_keeps_drawing_a_scene_whose_files_were_deleted(open_viewer, tmp_path):
    scene = load_scene(copy_default_scene(tmp_path / "room"), aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    viewer = open_viewer(scene, SIZE)
    before = render(viewer)
    shutil.rmtree(tmp_path / "room")
    assert viewer.texture is not None and np.array_equal(render(viewer), before)


def test_p_with_the_scene_directory_gone_saves_in_the_current_directory_and_says_where(
    open_viewer, tmp_path, monkeypatch
):
    scene = load_scene(copy_default_scene(tmp_path / "room"), aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, SIZE)
    viewer.step()
    shutil.rmtree(tmp_path / "room")
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    viewer.on_char(ord("p"))
    frame = viewer.screenshot()
    (saved,) = (tmp_path / "work").iterdir()
    assert saved.name.startswith("scene-") and saved.suffix == ".png"
    assert not scene.notice.error and str(saved) in scene.notice.text
    with Image.open(saved) as image:
        assert np.array_equal(np.asarray(image), frame)


def test_p_with_the_current_directory_gone_reports_the_failure_and_where(open_viewer, tmp_path, monkeypatch):
    scene = load_scene(copy_default_scene(tmp_path / "room"), aspect=SIZE[0] / SIZE[1])
    viewer = open_viewer(scene, SIZE)
    viewer.step()
    (tmp_path / "work").mkdir()
    monkeypatch.chdir(tmp_path / "work")
    shutil.rmtree(tmp_path / "room")
    (tmp_path / "work").rmdir()
    viewer.on_char(ord("p"))
    viewer.step()
    assert scene.notice.error and scene.notice.text.startswith("screenshot not saved: ")
    assert "No such file or directory" in scene.notice.text and "in the current directory" in scene.notice.text
    assert ".tmp" not in scene.notice.text  # the user's file is named, not the temporary one
    assert viewer.screenshot().shape == (SIZE[1], SIZE[0], 3)  # still running


def test_a_rig_saved_or_loaded_in_the_deleted_scene_directory_fails_with_a_notice(tmp_path):
    scene = load_scene(copy_default_scene(tmp_path / "room"))
    lights = list(scene.lights)
    shutil.rmtree(tmp_path / "room")
    assert not scene.save_rig_file(scene.rig_path)
    assert scene.notice.error and str(scene.rig_path) in scene.notice.text
    assert "No such file or directory" in scene.notice.text
    assert not scene.load_rig_file(scene.rig_path)
    assert scene.notice.error and "current lights kept" in scene.notice.text and scene.lights == lights
    assert not (tmp_path / "room").exists()


def test_a_screenshot_name_in_a_deleted_current_directory_is_still_a_path_the_save_reports(tmp_path, monkeypatch):
    gone = tmp_path / "gone"
    gone.mkdir()
    monkeypatch.chdir(gone)
    gone.rmdir()
    path = timestamped_path("room", now=0)
    with pytest.raises(OSError):
        save_png(frame_pixels(), path)


# ----- screenshot files ---------------------------------------------------------------------


def frame_pixels() -> np.ndarray:
    return (np.random.default_rng(2).random((30, 40, 3)) * 255).astype(np.uint8)


@pytest.mark.parametrize("name", ["fsync", "replace"])
def test_a_screenshot_on_a_full_disk_leaves_the_old_file_whole_and_names_the_target(tmp_path, monkeypatch, name):
    path = tmp_path / "shot.png"
    path.write_bytes(b"the previous screenshot")
    assert_a_full_disk_keeps_the_old_file(monkeypatch, name, path, lambda: save_png(frame_pixels(), path))


def test_a_screenshot_interrupted_while_writing_leaves_no_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "shot.png"

    def interrupted(fd: int) -> None:
        raise KeyboardInterrupt  # Ctrl+C after the bytes were written, before the rename

    monkeypatch.setattr(os, "fsync", interrupted)
    with pytest.raises(KeyboardInterrupt):
        save_png(frame_pixels(), path)
    assert list(tmp_path.iterdir()) == []


def test_a_screenshot_saved_completes_the_file_and_through_a_symlink_replaces_its_target(tmp_path):
    pixels = frame_pixels()
    real = tmp_path / "real.png"
    real.write_bytes(b"old")
    link = tmp_path / "link.png"
    link.symlink_to(real)
    save_png(pixels, link)
    assert link.is_symlink() and sorted(p.name for p in tmp_path.iterdir()) == ["link.png", "real.png"]
    with Image.open(real) as image:
        assert np.array_equal(np.asarray(image), pixels)


def test_a_screenshot_onto_a_directory_or_of_an_empty_frame_is_refused(tmp_path):
    (tmp_path / "shot.png").mkdir()
    with pytest.raises(IsADirectoryError, match=r"shot\.png"):
        save_png(frame_pixels(), tmp_path / "shot.png")
    with pytest.raises(ValueError, match="empty"):
        save_png(np.zeros((0, 0, 3), np.uint8), tmp_path / "empty.png")
    assert [p.name for p in tmp_path.iterdir()] == ["shot.png"] and not any((tmp_path / "shot.png").iterdir())


@pytest.mark.parametrize("target", ["missing/x.png", "folder"])
def test_the_command_refuses_an_unwritable_screenshot_path_before_opening_a_window(tmp_path, target):
    (tmp_path / "folder").mkdir()
    done = run_vertexlight("--screenshot", str(tmp_path / target), "--frames", "1", env=without_display())
    assert done.returncode == 2
    line = one_line(done.stderr)
    assert line.startswith(f"vertexlight: cannot write the screenshot {tmp_path / target}: ")
    assert ("no directory" if target.startswith("missing") else "is a directory") in line
    assert "Traceback" not in done.stderr and sorted(p.name for p in tmp_path.iterdir()) == ["folder"]


def test_the_command_reports_a_screenshot_that_fails_after_rendering_and_keeps_the_old_file(
    tmp_path, monkeypatch, capsys
):
    out = tmp_path / "out.png"
    out.write_bytes(b"previous")
    monkeypatch.setattr(os, "fsync", failing(OSError(errno.ENOSPC, os.strerror(errno.ENOSPC)), os.fsync))
    assert cli.main(["--screenshot", str(out), "--frames", "2", "--size", "320x180"]) == 2
    line = one_line(capsys.readouterr().err)
    assert line.startswith("vertexlight: screenshot not saved: ") and "No space left on device" in line
    assert str(out) in line and out.read_bytes() == b"previous" and [p.name for p in tmp_path.iterdir()] == ["out.png"]
