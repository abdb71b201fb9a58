"""The scene's adaptive mode and auto mode's max target, headless: what the panel and the keys edit."""

from __future__ import annotations

import dataclasses

import pytest

from app.model.scene import Scene
from lighting import PointLight
from tests.test_error_watch import AMBIENT, CENTRED, tick, until, watches  # noqa: F401 (a fixture)

TORCH = PointLight((0.8, 0.3, -0.6), (1.0, 0.9, 0.7), 1.0)


def test_adaptive_mode_refines_for_the_lights_follows_them_and_leaves_for_a_level_or_auto(floor):
    scene = Scene(floor(2, 10.0), [TORCH], AMBIENT)
    authored = scene.mesh
    scene.set_adaptive(True)
    refined = scene.mesh
    assert refined.triangle_count > 10 * authored.triangle_count and scene.max_edge is None
    assert not scene.refresh_adaptive() and scene.mesh is refined  # the lights did not change: nothing done
    scene.lights[0] = dataclasses.replace(TORCH, position=(-2.0, 0.3, 2.0))
    assert scene.refresh_adaptive() and scene.mesh is not refined
    scene.set_tessellation(2.5)
    assert not scene.adaptive and scene.max_edge == 2.5
    assert not scene.refresh_adaptive()
    scene.set_adaptive(True)
    scene.set_auto_tessellation(True)
    assert not scene.adaptive and scene.mesh is authored
    scene.toggle_adaptive()
    assert scene.adaptive and not scene.auto_tessellation
    scene.toggle_adaptive()
    assert scene.mesh is authored


def test_a_typed_max_error_refines_again_and_a_bad_one_is_a_value_error_naming_it(floor):
    scene = Scene(floor(2, 10.0), [TORCH], AMBIENT)
    scene.set_adaptive(True)
    coarse = scene.mesh.triangle_count
    scene.set_max_error(0.01)
    assert scene.max_error == 0.01 and scene.mesh.triangle_count > coarse
    assert scene.tessellation.adaptive_stats.reached
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="max_error"):
            scene.set_max_error(bad)
    with pytest.raises(ValueError, match="target_kind"):
        scene.set_target_kind("mean")


def test_auto_mode_with_a_max_target_picks_the_coarsest_level_whose_max_error_is_under_it(floor, watches):  # noqa: F811
    scene = Scene(floor(1, 10.0), [CENTRED], AMBIENT)
    scene.set_target_error(0.1)
    scene.set_target_kind("max")
    watch = watches(scene)
    scene.set_auto_tessellation(True)
    tick(watch)
    until(watch, lambda: watch.auto is not None)
    auto = watch.auto
    assert auto.kind == "max" and auto.met and auto.chosen.max < 0.1
    assert all(level.max >= 0.1 for level in auto.levels[:-1])  # the coarser ones tried miss it
    assert auto.chosen.rms < auto.chosen.max  # rms would have stopped earlier: the max is what a pool needs
    scene.set_target_kind("rms")
    tick(watch)
    until(watch, lambda: watch.auto is not None and watch.auto.kind == "rms")
    assert watch.auto.chosen.triangles <= auto.chosen.triangles


def test_adaptive_mode_off_shows_again_the_level_shown_before_it_was_turned_on(floor):
    """T picks a level, A on refines for the lights, A off: the level picked, not the authored mesh."""
    scene = Scene(floor(2, 10.0), [TORCH], AMBIENT)
    scene.set_tessellation(2.5)
    level = scene.mesh
    scene.toggle_adaptive()
    assert scene.adaptive and scene.mesh is not level and scene.max_edge is None
    scene.toggle_adaptive()
    assert not scene.adaptive and scene.max_edge == 2.5 and scene.mesh is level
