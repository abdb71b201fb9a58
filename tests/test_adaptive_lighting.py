"""lighting.AdaptiveLighting: the changing adaptive mesh lit as `shade` lights it, lighting only what changed."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lighting
from lighting import AdaptiveLighting, AdaptiveTessellation, PointLight, shade
from tests.test_adaptive import AMBIENT, TORCHES, big_floor


def assert_shaded(mesh: lighting.Mesh, colors: np.ndarray, lights, ambient) -> None:
    want = shade(mesh, lights, ambient)
    assert colors.dtype == np.float32 and colors.shape == want.shape
    scale = max(1.0, float(np.abs(want).max()))
    np.testing.assert_allclose(colors, want, rtol=1e-5, atol=1e-5 * scale)


edits = st.lists(
    st.one_of(
        st.tuples(st.just("move"), st.integers(0, 9), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)),
        st.tuples(st.just("nudge"), st.integers(0, 9), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05)),
        st.tuples(st.just("add"), st.floats(-4.5, 4.5), st.floats(-4.5, 4.5), st.floats(0.3, 1.5)),
        st.tuples(st.just("remove"), st.integers(0, 9)),
        st.tuples(st.just("toggle"), st.integers(0, 9)),
        st.tuples(st.just("recolor"), st.integers(0, 9), st.floats(0.0, 3.0)),
        st.tuples(st.just("ambient"), st.floats(0.0, 0.4)),
    ),
    min_size=1,
    max_size=10,
)


def apply(edit, lights: list[PointLight], ambient):
    kind, *args = edit
    if kind == "add":
        x, z, radius = args
        return [*lights, PointLight((x, 0.4, z), (1.0, 0.9, 0.8), radius)], ambient
    if kind == "ambient":
        return lights, (args[0],) * 3
    if not lights:
        return lights, ambient
    k = args[0] % len(lights)
    light = lights[k]
    if kind in ("move", "nudge"):
        x, y, z = light.position
        light = dataclasses.replace(light, position=(x + args[1], y, z + args[2]))
    elif kind == "remove":
        return lights[:k] + lights[k + 1 :], ambient
    elif kind == "toggle":
        light = dataclasses.replace(light, enabled=not light.enabled)
    else:
        light = dataclasses.replace(light, color=(args[1], args[1] / 2, 1.0))
    return [*lights[:k], light, *lights[k + 1 :]], ambient


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(edits)
def test_after_random_light_edits_the_colors_are_shades_on_the_same_adaptive_mesh(sequence):
    tess = AdaptiveTessellation(big_floor(uvs=True), max_error=0.04)
    engine = AdaptiveLighting(tess)
    lights, ambient = list(TORCHES), AMBIENT
    mesh, colors = engine.update(lights, ambient)
    assert_shaded(mesh, colors, lights, ambient)
    for edit in sequence:
        lights, ambient = apply(edit, lights, ambient)
        mesh, colors = engine.update(lights, ambient)
        assert mesh is tess.mesh
        assert_shaded(mesh, colors, lights, ambient)


def test_a_small_move_lights_only_the_vertices_near_the_moved_light_and_nothing_changed_lights_nothing():
    tess = AdaptiveTessellation(big_floor(), max_error=0.04)
    engine = AdaptiveLighting(tess)
    mesh, colors = engine.update(TORCHES, AMBIENT)
    assert engine.lit == mesh.vertex_count
    before = tess.vertex_ids.copy()
    same, again = engine.update(list(TORCHES), AMBIENT)
    assert engine.lit == 0 and same is mesh and np.array_equal(again, colors)
    moved = [dataclasses.replace(TORCHES[0], position=(1.33, 0.4, -2.1)), *TORCHES[1:]]
    mesh, colors = engine.update(moved, AMBIENT)
    near = np.linalg.norm(mesh.positions - np.array(TORCHES[0].position), axis=1) <= TORCHES[0].radius + 0.03
    new = ~np.isin(tess.vertex_ids, before)  # made by this update's refinement: lit wherever they are
    assert 0 < engine.lit <= int((near | new).sum()) < mesh.vertex_count / 2
    assert_shaded(mesh, colors, moved, AMBIENT)


def test_a_vertex_dropped_and_revived_after_its_light_changed_is_lit_again():
    engine = AdaptiveLighting(AdaptiveTessellation(big_floor(), max_error=0.04))
    engine.update(TORCHES, AMBIENT)
    engine.update(TORCHES[1:], AMBIENT)  # the first pool coarsened away
    brighter = [dataclasses.replace(TORCHES[0], color=(2.0, 2.0, 2.0)), *TORCHES[1:]]
    mesh, colors = engine.update(brighter, AMBIENT)  # revived midpoints, under a light that changed meanwhile
    assert_shaded(mesh, colors, brighter, AMBIENT)
