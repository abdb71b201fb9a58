"""`vertexlight report`: the table, JSON and plot against lighting.measuring.tradeoff on a small scene.

The scene is one big quad with a small light over its middle that reaches none
of its corners: as authored, vertex lighting misses the light entirely. Expected
numbers come from `lighting.measuring.tradeoff.measure` on the same inputs. The last tests
are windowed (a real hidden glfw window, Xvfb in CI): without a display they fail.
"""

from __future__ import annotations

import io
import json
import math
import re
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

import lighting
from app import main as cli
from app.gl.gl_view import BACKGROUND
from app.model.scene import DEFAULT_TARGET_ERROR, RENDER_PATHS, choose_render_path
from app.report.command import main as report_main
from app.report.measure import FRAME_SIZE, FrameTiming, Report, Row
from app.report.table import format_table
from lighting.io.rig import Rig, load_rig, save_rig
from lighting.light import PointLight
from lighting.measuring.tradeoff import Level, coarsest_under, default_max_edges, measure

QUAD_OBJ = """\
v -5 0 -5
v 5 0 -5
v 5 0 5
v -5 0 5
vn 0 1 0
f 1//1 4//1 3//1
f 1//1 3//1 2//1
"""
MAX_EDGES = [4.0, 1.0, 0.5]
SAMPLES = 4
ROW = re.compile(r"^(as authored|max edge \S+)\s+([\d,]+)\s+([\d,]+)\s+(\S+)\s+(\S+)\s+(\S+)")


@pytest.fixture
def quad(tmp_path) -> Path:
    """quad.obj with its rig, quad_rig.json, beside it: found by the report's scene loading."""
    path = tmp_path / "quad.obj"
    path.write_text(QUAD_OBJ)
    light = PointLight(position=(0.0, 0.5, 0.0), color=(1.0, 1.0, 1.0), radius=2.0, name="middle")
    save_rig(tmp_path / "quad_rig.json", Rig(lights=(light,), ambient=(0.1, 0.1, 0.1)))
    return path


def expected_levels(path: Path, max_edges=MAX_EDGES, samples=SAMPLES, target=None) -> list[Level]:
    rig = load_rig(path.with_name(path.stem + "_rig.json"))
    return measure(lighting.load_obj(path), rig.lights, rig.ambient, max_edges, samples, repeat=1, target=target).levels


def run(capsys, *argv: str) -> tuple[int, str, str]:
    status = report_main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def series_args(path: Path, *more: str) -> list[str]:
    return [str(path), "--max-edges", ",".join(map(str, MAX_EDGES)), "--samples", str(SAMPLES), *more]


def middle_target(levels: list[Level]) -> float:
    """A target that some tessellation meets and the authored mesh does not."""
    best = min(lv.rms for lv in levels)
    assert best < levels[0].rms / 4
    return math.sqrt(best * levels[0].rms)


# ----- headless: table, JSON, choice, plot, errors --------------------------------------------


def test_table_rows_match_measure(quad, capsys):
    expected = expected_levels(quad)
    target = middle_target(expected)
    status, out, err = run(capsys, *series_args(quad, "--no-gl", "--target", repr(target)))
    assert status == 0, err
    rows = [m for m in map(ROW.match, out.splitlines()) if m]
    assert [m[1] for m in rows] == [lv.label for lv in expected]
    for m, lv in zip(rows, expected, strict=True):
        assert int(m[2].replace(",", "")) == lv.triangles
        assert int(m[3].replace(",", "")) == lv.vertices
        assert float(m[4]) == pytest.approx(lv.rms, rel=1e-3)  # printed to 4 significant digits
        assert float(m[5]) == pytest.approx(lv.max, rel=1e-3)
        assert float(m[6]) > 0
    header = next(line for line in out.splitlines() if line.startswith("level"))
    assert "shade ms" in header and not any(path in header for path in RENDER_PATHS)
    assert "no GL frame times: --no-gl given" in out
    # the marked row and the verdict name the coarsest level under the target
    chosen = coarsest_under(expected, target)
    assert chosen.max_edge is not None
    marked = [line for line in out.splitlines() if line.endswith("<- coarsest under target")]
    assert len(marked) == 1 and marked[0].startswith(chosen.label + " ")
    verdict = out.strip().splitlines()[-1]
    assert verdict.startswith(f"coarsest under rms {target:g}: {chosen.label} ")
    assert f"{chosen.triangles / expected[0].triangles:.3g}x the authored {expected[0].triangles:,}" in verdict


def test_json_has_the_same_levels_and_choice(quad, capsys):
    expected = expected_levels(quad)
    target = middle_target(expected)
    status, out, _ = run(capsys, *series_args(quad, "--no-gl", "--json", "--target", repr(target)))
    assert status == 0
    data = json.loads(out)
    assert data["scene"] == str(quad) and data["lights"] == 1 and data["target"] == target
    assert data["samples"] == SAMPLES and isinstance(data["machine"], str) and data["machine"]
    assert data["gl"] is None and data["gl_note"] == "--no-gl given"
    assert len(data["levels"]) == len(expected)
    for got, lv in zip(data["levels"], expected, strict=True):
        for key in ("max_edge", "triangles", "vertices", "rms", "max", "label"):
            assert got[key] == getattr(lv, key), key  # exact: the same deterministic measure
        assert got["shade_ms"] > 0
        assert got["render_path"] == choose_render_path(lv.triangles)
        assert got["frame_ms"] == {} and got["run_ms"] is None
    chosen = coarsest_under(expected, target)
    index = expected.index(chosen)
    assert data["chosen"]["index"] == index and data["chosen"]["label"] == chosen.label
    assert data["chosen"]["triangles_ratio"] == pytest.approx(chosen.triangles / expected[0].triangles)
    levels = data["levels"]
    assert data["chosen"]["extra_ms"] == pytest.approx(levels[index]["shade_ms"] - levels[0]["shade_ms"])
    assert data["chosen"]["extra_ms_counts"] == "shade"


def test_verdict_when_no_level_or_the_authored_mesh_meets_the_target(quad, capsys):
    expected = expected_levels(quad)
    lowest = min(expected, key=lambda lv: lv.rms)
    status, out, _ = run(capsys, *series_args(quad, "--no-gl", "--target", repr(lowest.rms / 2)))
    assert status == 0
    assert out.strip().splitlines()[-1].startswith(f"no level has an rms error under {lowest.rms / 2:g}")
    assert f"(lowest: {lowest.label}, rms {lowest.rms:.4g})" in out
    assert "<- coarsest" not in out
    status, out, _ = run(capsys, *series_args(quad, "--no-gl", "--json", "--target", repr(expected[0].rms * 2)))
    assert json.loads(out)["chosen"]["index"] == 0


def test_default_series_and_explicit_rig(quad, capsys, tmp_path):
    """Without --max-edges: default_max_edges(mesh, --levels); --lights replaces the scene's rig."""
    other = tmp_path / "other.json"
    save_rig(other, Rig(lights=(PointLight((5.0, 0.5, 5.0), (1, 0, 0), 3.0), PointLight((9, 9, 9))), ambient=(0, 0, 0)))
    status, out, _ = run(
        capsys, str(quad), "--no-gl", "--json", "--levels", "5", "--samples", "2", "--lights", str(other)
    )
    assert status == 0
    data = json.loads(out)
    mesh = lighting.load_obj(quad)
    rig = load_rig(other)
    expected = measure(
        mesh, rig.lights, rig.ambient, default_max_edges(mesh, 5), 2, 1, target=DEFAULT_TARGET_ERROR
    ).levels
    assert data["lights"] == 2
    assert [lv["max_edge"] for lv in data["levels"]] == [lv.max_edge for lv in expected]
    assert [lv["rms"] for lv in data["levels"]] == [lv.rms for lv in expected]


def test_the_viewer_command_dispatches_to_the_report(quad, capsys):
    assert cli.main(["report", *series_args(quad, "--no-gl", "--json")]) == 0
    assert len(json.loads(capsys.readouterr().out)["levels"]) == len(MAX_EDGES) + 1


def test_plot_is_a_png(quad, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # so that a stray file would show below
    out_png = tmp_path / "plot.png"
    status, out, _ = run(capsys, *series_args(quad, "--no-gl", "--plot", str(out_png)))
    assert status == 0 and f"plot written to {out_png}" in out
    with Image.open(out_png) as image:
        assert image.format == "PNG" and image.width > 0 and image.height > 0
        pixels = np.asarray(image.convert("RGB"))
    assert (pixels < 128).any() and (pixels == 255).any()  # drawn axes and points on a white figure
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plot.png", "quad.obj", "quad_rig.json"]


def test_a_failing_plot_leaves_the_existing_file_whole(quad, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out_png = tmp_path / "plot.png"
    out_png.write_bytes(b"the previous plot")

    def failing_save(image, fp, *args, **kwargs):
        fp.write(b"\x89PNG half a fi")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Image.Image, "save", failing_save)
    status, out, err = run(capsys, *series_args(quad, "--no-gl", "--plot", str(out_png)))
    assert status == 2
    assert err.count("\n") == 1 and "No space left on device" in err
    assert err.startswith(f"vertexlight report: error: cannot write the plot {out_png}: ")
    assert out_png.read_bytes() == b"the previous plot"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plot.png", "quad.obj", "quad_rig.json"]
    assert "<- coarsest" in out or "no level" in out  # the table was printed before the plot failed


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--max-edges", "-1"], "--max-edges: expected finite numbers > 0"),
        (["--max-edges", "2,,1"], "--max-edges: expected finite numbers > 0"),
        (["--max-edges", "0"], "--max-edges: expected finite numbers > 0"),
        (["--target", "0"], "--target: expected a finite number > 0, got '0'"),
        (["--target", "-0.5"], "--target: expected a finite number > 0"),
        (["--target", "nan"], "--target: expected a finite number > 0"),
        (["--levels", "0"], "--levels: expected a whole number >= 1"),
        (["--samples", "0"], "--samples: expected a whole number >= 1"),
        (["--samples", "5000"], "samples: must lie in [1, 1024]"),
        (["--max-edges", "1", "--levels", "3"], "not allowed with argument"),
        (["--bogus"], "unrecognized arguments: --bogus"),
        (["--plot", "/no/such/directory/plot.png"], "--plot: cannot write /no/such/directory/plot.png: no directory"),
        (["--plot", "."], "--plot: cannot write .: it is a directory"),
        (["--lights", "missing.json"], "cannot use the rig missing.json: no such file"),
    ],
)
def test_bad_arguments_exit_2_with_one_line(quad, capsys, args, says):
    status, out, err = run(capsys, str(quad), "--no-gl", *args)
    assert status == 2
    assert out == ""
    assert err.count("\n") == 1 and err.startswith("vertexlight report: error: ") and says in err, err


def test_missing_or_malformed_scene_exits_2(capsys, tmp_path):
    status, out, err = run(capsys, str(tmp_path / "nowhere.obj"), "--no-gl")
    assert status == 2 and out == ""
    assert err.startswith(f"vertexlight report: error: cannot load {tmp_path / 'nowhere.obj'}") and err.count("\n") == 1
    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nf 1 2 3\n")
    status, out, err = run(capsys, str(bad), "--no-gl")
    assert status == 2 and err.startswith("vertexlight report: error: cannot load") and err.count("\n") == 1


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_on_a_terminal_stays_off_stdout(quad, capsys, monkeypatch):
    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    status = report_main(series_args(quad, "--no-gl", "--json"))
    out = capsys.readouterr().out
    assert status == 0 and len(json.loads(out)["levels"]) == len(MAX_EDGES) + 1
    shown = terminal.getvalue()
    for label in ("as authored", *(f"max edge {e:.4g}" for e in MAX_EDGES)):
        assert f"error and shading: {label}" in shown
    assert f"] {len(MAX_EDGES) + 1}/{len(MAX_EDGES) + 1} " in shown
    assert shown.endswith("\r") and "\n" not in shown  # redrawn on one line, cleared at the end


def test_no_progress_bar_when_stderr_is_not_a_terminal(quad, capsys):
    status, _, err = run(capsys, *series_args(quad, "--no-gl"))
    assert status == 0 and err == ""


def test_without_a_display_the_table_has_no_gl_columns_and_says_why(quad, capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    status, out, err = run(capsys, *series_args(quad))
    assert status == 0 and "Traceback" not in err
    notes = [line for line in out.splitlines() if line.startswith("no GL frame times: ")]
    assert len(notes) == 1 and "display" in notes[0]
    header = next(line for line in out.splitlines() if line.startswith("level"))
    assert not any(path in header for path in RENDER_PATHS)


def table_report(frame_ms: dict, not_timed: dict) -> Report:
    level = Level(None, 300_000, 150_000, 0.05, 0.1, 3.0)  # over the 0.02 target: no "<- coarsest" marker
    row = Row(level, choose_render_path(level.triangles), frame_ms, not_timed)
    return Report("big.obj", 1, "a machine", 4, 0.02, [row], FrameTiming("llvmpipe"))


def test_a_path_not_timed_prints_a_dash_and_its_reason():
    from app.gl.frame_timing import TIMED_IMMEDIATE_MAX_TRIANGLES, skip_reason

    assert skip_reason("immediate", TIMED_IMMEDIATE_MAX_TRIANGLES) is None
    assert skip_reason("arrays", 10 * TIMED_IMMEDIATE_MAX_TRIANGLES) is None
    reason = skip_reason("immediate", TIMED_IMMEDIATE_MAX_TRIANGLES + 1)
    assert reason is not None and f"{TIMED_IMMEDIATE_MAX_TRIANGLES:,}" in reason
    text = format_table(table_report({"immediate": None, "arrays": 12.5}, {"immediate": reason}))
    row = next(line for line in text.splitlines() if line.startswith("as authored"))
    assert row.split()[-4:] == ["-*", "12.5", "arrays", "15.5"]  # total = shade 3.0 + arrays 12.5
    assert f"* {reason}" in text.splitlines()


# ----- windowed: real frames in a hidden window (fail without a display) ----------------------


def test_frame_times_are_positive_for_both_render_paths(quad, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out_png = tmp_path / "timed.png"
    status, out, err = run(capsys, *series_args(quad, "--json", "--plot", str(out_png)))
    assert status == 0, err
    assert err == f"plot written to {out_png}\n"  # stdout holds the JSON alone
    with Image.open(out_png) as image:
        assert image.format == "PNG" and image.width > 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["quad.obj", "quad_rig.json", "timed.png"]
    data = json.loads(out)
    assert data["gl"], f"no GL frame times: {data['gl_note']}"
    assert data["frame_size"] == list(FRAME_SIZE)
    for level in data["levels"]:
        for path in RENDER_PATHS:
            ms = level["frame_ms"][path]
            assert isinstance(ms, float) and math.isfinite(ms) and ms > 0, (level["label"], path, ms)
        assert level["run_ms"] == pytest.approx(level["shade_ms"] + level["frame_ms"][level["render_path"]])
    assert data["chosen"] is None or data["chosen"]["extra_ms_counts"] == "shade + frame"
    assert data["exact_note"] is None and math.isfinite(data["exact_ms"]) and data["exact_ms"] > 0


def test_timed_frames_draw_the_mesh_with_its_colors(quad):
    """What is timed is really drawn: after timing, the back buffer shows the quad in the
    colors given to the last path timed, and the background around it."""
    from app.gl.frame_timing import FrameTimer
    from app.gl.screenshot import read_pixels
    from app.model.scene import load_scene

    scene = load_scene(quad, aspect=4 / 3)
    mesh = scene.mesh
    with FrameTimer(mesh, (320, 240)) as timer:
        for path, color in zip(RENDER_PATHS, [(0.8, 0.2, 0.4), (0.1, 0.7, 0.3)], strict=True):
            colors = np.tile(np.float32(color), (mesh.vertex_count, 1))
            (ms,) = timer.frame_ms([(mesh, colors, path)], scene.camera)
            assert ms > 0
            pixels = read_pixels(*timer.size).astype(int)
            h, w = pixels.shape[:2]
            np.testing.assert_allclose(pixels[h // 2, w // 2], np.array(color) * 255, atol=2, err_msg=path)
            np.testing.assert_allclose(pixels[1, 1], np.array(BACKGROUND) * 255, atol=2, err_msg=path)


def test_the_level_under_the_target_with_the_least_run_time_is_named_beside_the_coarsest():
    frames = {"immediate": 20.0, "arrays": 9.0}, {"immediate": 12.0, "arrays": 4.0}, {"immediate": 1.0, "arrays": 2.0}
    levels = [
        Level(None, 100, 80, 0.05, 0.2, 1.0),
        Level(2.0, 400, 250, 0.01, 0.1, 1.0),
        Level(1.0, 900, 500, 0.005, 0.1, 8.0),
    ]
    rows = [Row(lv, choose_render_path(lv.triangles, ms), ms, {}) for lv, ms in zip(levels, frames, strict=True)]
    assert [row.render_path for row in rows] == ["arrays", "arrays", "immediate"]  # the faster timed path
    report = Report("scene.obj", 1, "a machine", 4, 0.02, rows, FrameTiming("llvmpipe"))
    assert report.chosen is rows[1] and report.fastest is rows[1]  # 1 + 4 ms against 8 + 1 ms
    assert report.as_dict()["fastest"] == {"index": 1, "label": levels[1].label, "run_ms": 5.0}
    text = format_table(report)
    assert any(line.endswith("<- least run time; <- coarsest under target") for line in text.splitlines())
    cheap = Row(replace(levels[2], shade_ms=0.5), "immediate", frames[2], {})  # finer and cheaper: 0.5 + 1 ms
    faster = Report("scene.obj", 1, "a machine", 4, 0.02, [*rows[:2], cheap], FrameTiming("llvmpipe"))
    assert faster.chosen is rows[1] and faster.fastest is cheap
    marks = [line for line in format_table(faster).splitlines() if "under target" in line and "<-" in line]
    assert [line.split("<-", 1)[1] for line in marks] == [" coarsest under target", " least run time under target"]


def test_run_times_within_the_tie_of_the_least_name_the_level_with_fewer_triangles():
    levels = [
        Level(None, 100, 80, 0.05, 0.2, 0.040),
        Level(2.0, 2_440, 1_500, 0.015, 0.1, 0.0312),
        Level(1.0, 3_260, 2_000, 0.010, 0.1, 0.0305),  # finer, cheaper by 2 %: noise
        Level(0.5, 9_000, 5_000, 0.004, 0.05, 0.020),  # finer, cheaper by a third: a real gain
    ]
    rows = [Row(lv, "arrays", {}, {}) for lv in levels]
    assert Report("s", 1, "m", 4, 0.02, rows[:3], FrameTiming(None)).fastest is rows[1]
    assert Report("s", 1, "m", 4, 0.02, rows, FrameTiming(None)).fastest is rows[3]


def test_the_table_prints_the_exact_per_pixel_views_frame_time_or_why_it_was_not_timed():
    level = Level(None, 300_000, 150_000, 0.05, 0.1, 3.0)
    row = Row(level, "arrays", {"immediate": None, "arrays": 12.5}, {})
    timed = Report("big.obj", 1, "a machine", 4, 0.02, [row], FrameTiming("llvmpipe", exact_ms=4.25))
    assert "exact per-pixel view (error 0): 4.250 ms per frame of the authored mesh" in format_table(timed)
    off = replace(timed, timing=FrameTiming("llvmpipe", exact_note="per-pixel view off: no GLSL"))
    assert "exact per-pixel view: not timed (per-pixel view off: no GLSL)" in format_table(off)


def test_a_plot_over_the_models_texture_or_not_named_png_is_refused_and_the_files_kept(tmp_path, capsys):
    corpus = Path(__file__).parent / "data" / "formats" / "ply"
    for name in ("sphere_ascii_corner_uvs.ply", "checker.png"):  # the PLY names checker.png as its texture
        shutil.copy(corpus / name, tmp_path / name)
    texture = tmp_path / "checker.png"
    before = texture.read_bytes()
    status, out, err = run(capsys, str(tmp_path / "sphere_ascii_corner_uvs.ply"), "--no-gl", "--plot", str(texture))
    assert status == 2 and out == ""
    assert err == f"vertexlight report: error: --plot: cannot write {texture}: it would replace {texture}\n"
    assert texture.read_bytes() == before
    model = tmp_path / "sphere_ascii_corner_uvs.ply"
    status, out, err = run(capsys, str(model), "--no-gl", "--plot", str(model))
    assert status == 2 and out == ""
    assert err == f"vertexlight report: error: --plot: cannot write {model}: the plot is a PNG file: name it .png\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checker.png", "sphere_ascii_corner_uvs.ply"]
