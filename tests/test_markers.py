"""The arrays the light markers and drop lines are drawn from, and which markers and drop lines are
drawn when lights are many (issue 24); headless: no GL context is made."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from app.gl.markers import DROP_LINE_LIGHTS, LightArrays, display_color, drop_line_lights, on_top
from app.model.scene import Scene
from lighting import PointLight


def lights(count: int) -> list[PointLight]:
    return [
        PointLight(position=(k * 0.5, 1.0, -k * 0.25), color=(k % 3 + 0.5, 0.2, 1.0), radius=1.0 + k, name=str(k))
        for k in range(count)
    ]


def fresh(items: list[PointLight]) -> LightArrays:
    return LightArrays().update(items)


def test_light_arrays_follow_every_replaced_light_as_a_fresh_build_would():
    items = lights(50)
    arrays = LightArrays().update(items)
    items[7] = replace(items[7], position=(9.0, 9.0, 9.0))
    items[31] = replace(items[31], color=(3.0, 0.0, 0.0), enabled=False)
    arrays.update(items)
    expected = fresh(items)
    assert np.array_equal(arrays.positions, expected.positions) and arrays.positions[7].tolist() == [9.0, 9.0, 9.0]
    assert np.array_equal(arrays.colors, expected.colors) and arrays.colors[31].tolist() == [1.0, 0.0, 0.0]
    assert np.array_equal(arrays.enabled, expected.enabled) and not arrays.enabled[31]
    for k, light in enumerate(items):  # the vectorised colors are the markers' display colors
        assert arrays.colors[k].tolist() == list(np.float32(display_color(light.color)))
    del items[3]
    arrays.update(items)
    assert np.array_equal(arrays.positions, fresh(items).positions)


def test_drop_lines_for_every_light_up_to_the_limit_then_for_the_selected_one(floor):
    scene = Scene(floor(4), lights=lights(DROP_LINE_LIGHTS))
    assert drop_line_lights(scene) == list(range(DROP_LINE_LIGHTS))
    scene.lights = lights(DROP_LINE_LIGHTS + 1)
    scene.select(40)
    assert drop_line_lights(scene) == [40]
    scene.select(None)
    assert drop_line_lights(scene) == []


def test_of_markers_piled_in_one_marker_sized_square_only_the_last_drawn_is_kept():
    xy = np.array([[10.0, 10.0], [12.0, 11.0], [13.5, 12.5], [40.0, 10.0], [41.0, 12.0], [90.0, 90.0]])
    shown = np.array([True, True, True, True, True, False])
    kept = on_top(xy, shown, 14.0)
    assert kept.tolist() == [False, False, True, False, True, False]
    alone = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 20.0]])  # a marker apart from the others is always drawn
    assert on_top(alone, np.ones(3, dtype=bool), 14.0).all()
