"""Headless tests of the viewer's small parts: frame statistics, PNG files, texture images, markers, CLI."""

from __future__ import annotations

import os
import sys
import types

import numpy as np
import pytest
from PIL import Image

from app import main as cli
from app.gl.markers import display_color
from app.gl.texture import mip_levels, read_image
from app.model.png import save_png, timestamped_path
from app.model.stats import PHASES, FrameStats


def test_frame_stats_medians_fps_history_and_ring_buffer():
    stats = FrameStats(history=4)
    assert stats.fps() == 0 and stats.medians()["frame"] == 0
    for k in range(6):  # the first two fall out of the ring
        stats.record({name: (k + 1) * 0.001 * (i + 1) for i, name in enumerate(PHASES)})
    frames = stats.frame_times()
    assert frames == pytest.approx([k * 0.01 for k in (3, 4, 5, 6)])  # (1+2+3+4) ms per k, oldest first
    medians = stats.medians()
    assert medians["shading"] == pytest.approx(0.0045) and medians["frame"] == pytest.approx(0.045)
    assert stats.fps() == pytest.approx(1 / 0.045)
    summary = stats.summary("arrays")
    assert "arrays" in summary and all(name in summary for name in (*PHASES, "frame"))
    assert summary.startswith("6 frames (times: the last 4), arrays path")  # said "4 frames" after 6
    assert "panel built" not in summary  # no frame showed it
    stats.panel_shown, stats.panel_built = 6, 2
    assert "\npanel built on 2 of 6 frames shown (its image on the rest)\n" in stats.summary("arrays")


def test_the_frame_time_plot_is_scaled_to_ordinary_frames_not_to_the_slow_first_one():
    stats = FrameStats(history=240)
    assert stats.plot_top() == (1.0, False)  # no frame yet
    stats.record(dict.fromkeys(PHASES, 0.150))  # the first frame: 600 ms in all
    for _ in range(60):
        stats.record(dict.fromkeys(PHASES, 0.004))  # 16 ms frames
    top, clipped = stats.plot_top()
    assert top == pytest.approx(24.0) and clipped  # 1.5 x the 95th percentile; the first frame drawn clipped
    for _ in range(240):
        stats.record(dict.fromkeys(PHASES, 0.004))  # the first frame out of the ring
    assert stats.plot_top() == (pytest.approx(24.0), False)


def test_save_png_replaces_a_file_whole_and_leaves_no_temporary(tmp_path):
    path = tmp_path / "shot.png"
    path.write_bytes(b"old")
    pixels = np.zeros((3, 5, 3), dtype=np.uint8)
    pixels[0, 0] = (255, 0, 0)
    save_png(pixels, path)
    with Image.open(path) as image:
        assert image.size == (5, 3) and image.getpixel((0, 0)) == (255, 0, 0)
    assert [p.name for p in tmp_path.iterdir()] == ["shot.png"]
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask


def test_save_png_into_a_missing_directory_raises_oserror(tmp_path):
    with pytest.raises(OSError):
        save_png(np.zeros((2, 2, 3), np.uint8), tmp_path / "missing" / "shot.png")


def test_timestamped_names_go_to_the_folder_given_or_the_current_one_and_never_overwrite(tmp_path, monkeypatch):
    first = timestamped_path("room", tmp_path, now=0)
    assert first.parent == tmp_path and first.name.startswith("room-") and first.suffix == ".png"
    first.write_bytes(b"")
    second = timestamped_path("room", tmp_path, now=0)
    assert second != first and second.name.endswith("-2.png")
    monkeypatch.chdir(tmp_path)
    here = timestamped_path("room", now=0)
    assert here.is_absolute() and here.parent == tmp_path and here.name.endswith("-2.png")


def test_texture_images_are_read_bottom_row_first_and_shrunk_to_the_limit(tmp_path):
    pixels = np.zeros((4, 8, 3), dtype=np.uint8)
    pixels[0] = (255, 0, 0)  # top row red
    path = tmp_path / "t.png"
    Image.fromarray(pixels).save(path)
    image = read_image(path, max_size=1024)
    assert image.shape == (4, 8, 4) and tuple(image[-1, 0]) == (255, 0, 0, 255) and tuple(image[0, 0, :3]) == (0, 0, 0)
    assert max(read_image(path, max_size=4).shape[:2]) == 4


@pytest.mark.parametrize("content", [None, b"not a png at all"])
def test_a_missing_or_unreadable_texture_raises_oserror_or_valueerror(tmp_path, content):
    path = tmp_path / "t.png"
    if content is not None:
        path.write_bytes(content)
    with pytest.raises((OSError, ValueError)):
        read_image(path, max_size=1024)


def test_marker_colors_keep_the_hue_of_lights_brighter_than_one():
    assert display_color((0.2, 0.4, 1.0)) == (0.2, 0.4, 1.0)
    assert display_color((4.0, 2.0, 0.0)) == (1.0, 0.5, 0.0)


def test_cli_parses_sizes_and_refuses_bad_ones(capsys):
    args = cli.parser().parse_args(["--size", "640x360", "--render", "arrays", "--frames", "3"])
    assert args.size == (640, 360) and args.render == "arrays" and args.frames == 3
    assert args.scene == cli.DEFAULT_SCENE
    for bad in (["--size", "0x10"], ["--size", "big"], ["--frames", "0"], ["--render", "gpu"]):
        with pytest.raises(SystemExit) as e:
            cli.parser().parse_args(bad)
        assert e.value.code == 2
    assert "WIDTHxHEIGHT" in capsys.readouterr().err


def test_cli_dispatches_report_to_app_report(monkeypatch):
    seen = []
    module = types.ModuleType("app.report.command")
    module.main = lambda argv: seen.append(argv) or 7
    monkeypatch.setitem(sys.modules, "app.report.command", module)
    assert cli.main(["report", "--table", "x"]) == 7
    assert seen == [["--table", "x"]]


def test_cli_refuses_a_malformed_obj_with_a_message_and_status_2(tmp_path, capsys):
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    assert cli.main([str(bad)]) == 2
    err = capsys.readouterr().err
    assert "cannot load" in err and "bad.obj" in err


def test_every_render_path_has_a_renderer_of_that_name_with_the_renderer_protocols_methods():
    from app.gl.renderers import RENDERERS, Renderer
    from app.model.scene import RENDER_PATHS

    assert tuple(RENDERERS) == RENDER_PATHS
    protocol = [name for name in vars(Renderer) if not name.startswith("_")]
    assert set(protocol) >= {"draw", "draw_flat", "delete"}
    for path, factory in RENDERERS.items():
        assert factory.name == path
        assert all(callable(getattr(factory, method)) for method in ("draw", "draw_flat", "delete"))


def test_mip_levels_halve_each_side_down_to_one_texel_and_average_the_texels_they_cover():
    checker = np.zeros((4, 6, 4), dtype=np.uint8)
    checker[::2, ::2] = checker[1::2, 1::2] = 255  # a one-texel checkerboard, opaque white and clear black
    levels = mip_levels(checker)
    assert [level.shape[:2] for level in levels] == [(4, 6), (2, 3), (1, 1)]
    assert levels[0] is checker
    assert np.abs(levels[1].astype(int) - 128).max() <= 1  # each 2x2 block: half white, half black
    assert all(level.dtype == np.uint8 and level.shape[2] == 4 for level in levels)


def test_mip_levels_of_a_single_texel_is_the_texel_alone():
    texel = np.array([[[10, 20, 30, 255]]], dtype=np.uint8)
    assert [level.tolist() for level in mip_levels(texel)] == [texel.tolist()]
