"""`vertexlight report`'s adaptive row: beside the uniform levels, within its max error, in the pick."""

from __future__ import annotations

import json

import lighting
from app.report.command import main as report_main
from app.report.measure import AdaptiveLevel, FrameTiming, Report, Row, measure_adaptive
from app.report.table import format_table
from lighting.io.rig import Rig, save_rig
from lighting.light import PointLight
from lighting.measuring.tradeoff import Level
from tests.test_report import QUAD_OBJ

TORCH = PointLight(position=(1.2, 0.4, -0.7), color=(1.0, 0.9, 0.7), radius=1.0, name="torch")


def quad_with_a_torch(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text(QUAD_OBJ)
    save_rig(tmp_path / "quad_rig.json", Rig(lights=(TORCH,), ambient=(0.1, 0.1, 0.1)))
    return path


def test_the_json_report_has_an_adaptive_row_within_its_max_error_and_far_smaller_than_the_uniform_levels(
    tmp_path, capsys
):
    quad = quad_with_a_torch(tmp_path)
    assert report_main([str(quad), "--no-gl", "--json", "--samples", "16", "--max-error", "0.05"]) == 0
    data = json.loads(capsys.readouterr().out)
    adaptive = data["adaptive"]
    assert adaptive["label"] == "adaptive, max error 0.05" and adaptive["max_error"] == 0.05
    assert adaptive["max"] <= 0.05 and adaptive["reached"]
    mesh = lighting.load_obj(quad)
    fine = lighting.AdaptiveTessellation(mesh, max_error=0.05).update([TORCH], (0.1, 0.1, 0.1))
    assert adaptive["triangles"] == fine.triangle_count and adaptive["vertices"] == fine.vertex_count
    assert adaptive["max"] == lighting.gouraud_error(fine, [TORCH], (0.1, 0.1, 0.1), 16).max
    assert adaptive["shade_ms"] > 0
    assert all(level["max"] > 0.05 for level in data["levels"])  # the uniform levels measured all miss the pool
    assert not any(level["label"].startswith("adaptive") for level in data["levels"])  # a row beside them


def test_no_adaptive_leaves_the_row_out_and_the_table_prints_it_otherwise(tmp_path, capsys):
    quad = quad_with_a_torch(tmp_path)
    assert report_main([str(quad), "--no-gl", "--json", "--samples", "4", "--no-adaptive", "--levels", "2"]) == 0
    assert json.loads(capsys.readouterr().out)["adaptive"] is None
    assert report_main([str(quad), "--no-gl", "--samples", "4", "--levels", "2"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("adaptive, max error 0.04")]
    assert len(rows) == 1


def test_measure_adaptive_times_the_update_after_a_nudge_and_leaves_the_mesh_of_the_lights_given():
    quad = lighting.Mesh([[-5, 0, -5], [5, 0, -5], [5, 0, 5], [-5, 0, 5]], [[0, 1, 0]] * 4, [[0, 3, 2], [0, 2, 1]])
    level, fine = measure_adaptive(quad, [TORCH], (0.1, 0.1, 0.1), 0.04, samples=16, repeat=3)
    assert isinstance(level, AdaptiveLevel) and level.max_edge is None
    assert level.triangles == fine.triangle_count > quad.triangle_count
    assert level.max <= 0.04 and level.reached and level.shade_ms > 0


def test_the_pick_names_the_adaptive_row_when_it_has_the_least_run_time_under_the_target():
    levels = [Level(None, 100, 80, 0.05, 0.3, 1.0), Level(2.0, 40_000, 20_000, 0.01, 0.05, 3.0)]
    rows = [Row(levels[0], "arrays", {"arrays": 2.0}, {}), Row(levels[1], "arrays", {"arrays": 9.0}, {})]
    adaptive = Row(AdaptiveLevel(None, 600, 320, 0.004, 0.039, 1.5, 0.04, True), "arrays", {"arrays": 2.5}, {})
    report = Report("scene.obj", 1, "a machine", 16, 0.02, rows, FrameTiming("llvmpipe"), adaptive=adaptive)
    assert report.fastest is adaptive and report.chosen is rows[1]  # the coarsest uniform level stays named
    assert report.as_dict()["fastest"] == {"index": None, "label": "adaptive, max error 0.04", "run_ms": 4.0}
    text = format_table(report)
    line = next(line for line in text.splitlines() if line.startswith("adaptive, max error 0.04"))
    assert line.endswith("<- least run time under target")
    slower = Row(AdaptiveLevel(None, 600, 320, 0.004, 0.039, 20.0, 0.04, True), "arrays", {"arrays": 2.5}, {})
    assert Report("s", 1, "m", 16, 0.02, rows, FrameTiming("llvmpipe"), adaptive=slower).fastest is rows[1]
