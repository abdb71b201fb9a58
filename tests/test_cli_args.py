"""The argument types the viewer's and the report's command lines share (app.cli_args)."""

import argparse
import shutil
from pathlib import Path

import pytest

from app.cli_args import positive_float, positive_floats, positive_int, window_size


def test_positive_float_takes_finite_numbers_above_zero_and_refuses_the_rest_with_the_text():
    assert positive_float("0.25") == 0.25
    for bad in ("0", "-1", "nan", "inf", "x"):
        with pytest.raises(argparse.ArgumentTypeError, match=f"finite number > 0, got {bad!r}"):
            positive_float(bad)


def test_positive_floats_splits_on_commas_and_refuses_the_list_when_one_item_is_bad():
    assert positive_floats("2,1,0.5") == [2.0, 1.0, 0.5]
    with pytest.raises(argparse.ArgumentTypeError, match="separated by commas"):
        positive_floats("2,,1")


def test_positive_int_and_window_size_refuse_zero():
    assert positive_int("3") == 3 and window_size("640x480") == (640, 480)
    with pytest.raises(argparse.ArgumentTypeError):
        positive_int("0")
    with pytest.raises(argparse.ArgumentTypeError):
        window_size("0x480")


def test_help_ends_with_every_row_of_the_controls_table_and_version_prints_the_installed_version(capsys):
    from importlib import metadata

    from app.main import main
    from app.model.keys import KEYS

    with pytest.raises(SystemExit):
        main(["--help"])
    out = capsys.readouterr().out
    controls = out.split("mouse and key controls in the window", 1)[1]
    assert all(binding.inputs in controls for binding in KEYS)
    assert out.rstrip().endswith(KEYS[-1].action.split()[-1])  # the table is the end of the help
    assert "Ctrl+Z" in controls and "F1" in controls
    with pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0
    assert capsys.readouterr().out.strip() == f"vertexlight {metadata.version('vertexlight')}"


def test_the_help_says_render_is_measured_and_that_smooth_normals_split_at_the_crease_angle(capsys):
    from app.main import main
    from lighting.geometry.normals import CREASE_DEGREES

    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    render = out.split("force a render path", 1)[1].split("--size WxH", 1)[0]
    assert "timed" in render and "faster" in render
    smooth = out.split("smooth: computed", 1)[1].split("flat:", 1)[0]
    assert f"more than {CREASE_DEGREES:g} degrees" in smooth


def test_a_screenshot_over_the_models_texture_or_not_named_png_is_refused_before_a_window(tmp_path, capsys):
    from app.main import main

    corpus = Path(__file__).parent / "data" / "formats" / "ply"
    for name in ("sphere_ascii_corner_uvs.ply", "checker.png"):  # the PLY names checker.png as its texture
        shutil.copy(corpus / name, tmp_path / name)
    model, texture = tmp_path / "sphere_ascii_corner_uvs.ply", tmp_path / "checker.png"
    before = model.read_bytes(), texture.read_bytes()
    out = tmp_path / "." / "checker.png"
    assert main([str(model), "--screenshot", str(out)]) == 2
    assert capsys.readouterr().err == f"vertexlight: cannot write the screenshot {out}: it would replace {texture}\n"
    for out in (model, tmp_path / "shot.jpg"):
        assert main([str(model), "--screenshot", str(out)]) == 2
        assert capsys.readouterr().err == (
            f"vertexlight: cannot write the screenshot {out}: a screenshot is a PNG file: name it .png\n"
        )
    assert (model.read_bytes(), texture.read_bytes()) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checker.png", "sphere_ascii_corner_uvs.ply"]
