"""The vectorised `shade` against a plain scalar reference and the tutorial's cases."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from lighting import Lighting, Mesh, PointLight, shade
from lighting.light import light_numbers
from lighting.shading.shade import F32_MAX, ShadeStats, place_lights, reaching_lights
from tests.builders import point_grid, point_mesh, square_facing_y
from tests.strategies import extreme_lights, extreme_vertices


def reference_vertex(p, n, lights, ambient):
    """The formula written plainly: one vertex, one light at a time, float64 scalars."""
    ln = math.hypot(*n)
    n = [c / ln for c in n]
    color = list(ambient)
    for light in lights:
        if not light.enabled:
            continue
        L = [q - v for q, v in zip(light.position, p, strict=True)]
        d = math.hypot(*L)
        att = max(0.0, 1.0 - d / light.radius)
        ndotl = 1.0 if d == 0 else max(0.0, sum(a * b for a, b in zip(n, L, strict=True)) / d)
        for k in range(3):
            color[k] += light.color[k] * att * ndotl
    return color


def reference(mesh, lights, ambient):
    return np.array(
        [reference_vertex(p, n, lights, ambient) for p, n in zip(mesh.positions, mesh.normals, strict=True)]
    )


UP = (0.0, 1.0, 0.0)


def test_red_plus_blue_is_violet():
    m = point_mesh([(0, 0, 0)], [UP])
    red = PointLight((0, 1, 0), (1, 0, 0), 4)
    blue = PointLight((0, 1, 0), (0, 0, 1), 4)
    violet = PointLight((0, 1, 0), (1, 0, 1), 4)
    np.testing.assert_allclose(shade(m, [red, blue]), shade(m, [violet]), atol=1e-7)
    np.testing.assert_allclose(shade(m, [violet])[0], [0.75, 0, 0.75], atol=1e-6)


def test_half_radius_along_normal_gives_half_color():
    m = point_mesh([(0, 0, 0)], [UP])
    got = shade(m, [PointLight((0, 2, 0), (0.8, 0.6, 0.4), 4)])
    np.testing.assert_allclose(got[0], [0.4, 0.3, 0.2], atol=1e-6)


def test_beyond_radius_gives_nothing_even_facing_away():
    # Facing away *and* beyond the radius: both factors negative; their product
    # would be positive if they were not clamped separately.
    m = point_mesh([(0, 0, 0), (0, 0, 0)], [UP, (0, -1, 0)])
    got = shade(m, [PointLight((0, 5, 0), (1, 1, 1), 2)], ambient=(0.1, 0.2, 0.3))
    np.testing.assert_array_equal(got, np.float32([[0.1, 0.2, 0.3]] * 2))


def test_light_behind_face_gives_nothing():
    m = point_mesh([(0, 0, 0)], [UP])
    got = shade(m, [PointLight((0.3, -1, 0), (1, 1, 1), 10)])
    np.testing.assert_array_equal(got, np.zeros((1, 3), np.float32))


def test_grazing_light_gives_nothing():
    m = point_mesh([(0, 0, 0)], [UP])
    np.testing.assert_array_equal(shade(m, [PointLight((1, 0, 0), (1, 1, 1), 10)]), np.zeros((1, 3)))


def test_light_exactly_on_vertex_gives_full_color():
    m = point_mesh([(1, 2, 3), (1, 2.5, 3)], [UP, UP])
    got = shade(m, [PointLight((1, 2, 3), (0.5, 2.0, 0.25), 1)])
    np.testing.assert_allclose(got[0], [0.5, 2.0, 0.25], rtol=1e-6)
    # the neighbour lies below the light: back-facing, unlit
    np.testing.assert_array_equal(got[1], [0, 0, 0])


def test_disabled_light_is_ignored():
    m = square_facing_y()
    off = PointLight((0, 1, 0), (1, 1, 1), 5, enabled=False)
    np.testing.assert_array_equal(shade(m, [off], (0.2, 0.2, 0.2)), np.full((4, 3), 0.2, np.float32))


def test_output_is_float32_vertex_rows_and_not_clamped():
    m = square_facing_y()
    got = shade(m, [PointLight((0, 1, 0), (50, 50, 50), 100)])
    assert got.dtype == np.float32 and got.shape == (4, 3) and got.flags.c_contiguous
    assert got.max() > 1


@pytest.mark.parametrize(
    ("field", "kwargs"),
    [
        ("radius", {"radius": 0}),
        ("radius", {"radius": -1}),
        ("radius", {"radius": float("inf")}),
        ("radius", {"radius": float("nan")}),
        ("color", {"color": (1, float("nan"), 0)}),
        ("color", {"color": (-0.1, 0, 0)}),
        ("color", {"color": (1e7, 0, 0)}),
        ("color", {"color": (1, 1)}),
        ("position", {"position": (0, float("inf"), 0)}),
        ("position", {"position": (float("inf"), float("-inf"), 0)}),
        ("position", {"position": (float("nan"), 1e308, 1e308)}),
        ("position", {"position": "abc"}),
        ("position", {"position": [0, float("nan"), 0]}),
        ("position", {"position": [1, 2, 3, 4]}),
        ("position", {"position": (1, 2, "x")}),
        ("position", {"position": (1, 2, 10**400)}),
        ("color", {"color": [0.5, -1, 0]}),
        ("enabled", {"enabled": "yes"}),
    ],
)
def test_invalid_light_is_refused_naming_the_field(field, kwargs):
    args = {"position": (0, 0, 0), "color": (1, 1, 1), "radius": 1.0} | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        PointLight(**args)


def test_finite_components_whose_sum_overflows_are_accepted():
    """The finiteness check sums the components first: a sum that overflows is not taken for an infinite one."""
    light = PointLight((1e308, 1e308, -1e308), (1e6, 1e6, 0), 1e308)
    assert light.position == (1e308, 1e308, -1e308) and light.color == (1e6, 1e6, 0.0)


@pytest.mark.parametrize(
    "position",
    [
        (1, 2, 3),  # ints
        [0.5, -0.25, 1e-300],  # a list
        (np.float32(0.1), np.float64(0.2), np.int64(3)),  # numpy scalars
        np.array([0.1, 0.2, 0.3]),  # an array (not a tuple or list)
        ("0.5", "1e3", "-2"),  # strings, as float() reads them
        (1e308, 1e308, -1e308),  # a sum that overflows
    ],
)
def test_light_numbers_are_the_validated_fields_whatever_form_they_came_in(position):
    """`packed` is made with the light from the numbers it validated, by struct or by float(): the same
    numbers the fields hold, read back in one join; it takes no part in equality or repr."""
    lights = [PointLight(position, (0.25, 1, 2e5), 0.5), PointLight((0, 0, 0), enabled=False)]
    numbers = light_numbers(lights)
    expected = [tuple(float(v) for v in position), (0.25, 1.0, 2e5), 0.5, 1.0]
    assert lights[0].position == expected[0] and all(type(v) is float for v in lights[0].position)
    assert numbers.shape == (2, 8) and numbers.dtype == np.float64
    assert numbers[0].tolist() == [*expected[0], *expected[1], expected[2], expected[3]]
    assert numbers[1].tolist() == [0, 0, 0, 1, 1, 1, 1, 0]
    moved = dataclasses.replace(lights[0], position=(4, 5, 6), radius=2)
    assert light_numbers([moved])[0, :3].tolist() == [4, 5, 6] and light_numbers([moved])[0, 6] == 2
    assert moved == PointLight((4, 5, 6), (0.25, 1, 2e5), 2) and "packed" not in repr(moved)
    assert light_numbers([]).shape == (0, 8)


@pytest.mark.parametrize("ambient", [(float("nan"), 0, 0), (-1, 0, 0), (0, 0)])
def test_invalid_ambient_is_refused(ambient):
    with pytest.raises(ValueError, match=r"^ambient:"):
        shade(square_facing_y(), [], ambient)


@pytest.mark.parametrize(
    ("field", "kwargs"),
    [
        ("positions", {"positions": [[0, 0, float("nan")]]}),
        ("normals", {"normals": [[0, 0, 0]]}),
        ("normals", {"normals": [[0, float("inf"), 0]]}),
        ("triangles", {"triangles": [[0, 0, 1]]}),
        ("uvs", {"uvs": [[0.5]]}),
    ],
)
def test_invalid_mesh_is_refused_naming_the_field(field, kwargs):
    args = {"positions": [[0, 0, 0]], "normals": [[0, 1, 0]], "triangles": np.zeros((0, 3), int)} | kwargs
    with pytest.raises(ValueError, match=f"^{field}:"):
        Mesh(**args)


def test_mesh_normalises_normals_and_is_immutable():
    m = point_mesh([(0, 0, 0)], [(0, 3, 4)])
    np.testing.assert_allclose(m.normals[0], [0, 0.6, 0.8])
    with pytest.raises(ValueError):
        m.positions[0, 0] = 1.0


# --- random scenes against the reference -------------------------------------------------

coord = st.floats(-10, 10, allow_nan=False)
vec3 = st.tuples(coord, coord, coord)
unit_ok = vec3.filter(lambda v: math.hypot(*v) > 1e-3)
color = st.tuples(*[st.floats(0, 5)] * 3)
light_st = st.builds(PointLight, position=vec3, color=color, radius=st.floats(0.05, 40), enabled=st.booleans())


@settings(max_examples=150, deadline=None)
@given(
    verts=st.lists(st.tuples(vec3, unit_ok), min_size=1, max_size=40),
    lights=st.lists(light_st, max_size=6),
    ambient=color,
)
def test_matches_scalar_reference_on_random_scenes(verts, lights, ambient):
    m = point_mesh([v for v, _ in verts], [n for _, n in verts])
    # float32 offsets resolve ~1e-7 of the mesh size; very near a light, n.L/d
    # amplifies that. Keep lights either on a vertex or clearly apart from it.
    size = max(1.0, float(np.ptp(m.positions, axis=0).max()))
    for light in lights:
        d = np.linalg.norm(m.positions - light.position, axis=1)
        assume(np.all((d == 0) | (d > 1e-3 * size)))
    want = reference(m, lights, ambient)
    scale = 1 + sum(max(light.color) for light in lights)
    np.testing.assert_allclose(shade(m, lights, ambient), want, atol=2e-5 * scale, rtol=0)


# --- extremes ----------------------------------------------------------------------------


def test_far_from_origin_lights_like_at_origin():
    """Features of 0.01 at 1e6: float32 alone would quantise them to 0.06."""
    near = point_grid(size=0.07)
    far = point_grid(size=0.07, offset=(1e6, -1e6, 1e6))
    light = PointLight((0.01, 0.02, 0.005), (1, 0.5, 0.25), 0.05)
    moved = PointLight(tuple(np.add(light.position, (1e6, -1e6, 1e6))), light.color, light.radius)
    a, b = shade(near, [light]), shade(far, [moved])
    assert a.max() > 0.3
    np.testing.assert_allclose(b, a, atol=2e-5)
    np.testing.assert_allclose(b, reference(far, [moved], (0, 0, 0)), atol=2e-5)


@pytest.mark.parametrize("radius", [1e-30, 1e-300, 5e-324])
def test_tiny_radius_lights_only_the_vertex_it_sits_on(radius):
    m = point_grid()
    on = tuple(m.positions[10])
    got = shade(m, [PointLight(on, (1, 2, 3), radius)])
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got[10], [1, 2, 3], rtol=1e-6)
    np.testing.assert_array_equal(np.delete(got, 10, axis=0), 0)
    # and slightly off every vertex it lights nothing
    off = PointLight((on[0] + 1e-9, on[1] + 1e-9, on[2]), (1, 2, 3), radius)
    np.testing.assert_array_equal(shade(m, [off]), 0)


@pytest.mark.parametrize("distance", [1.0, 1e10, 1e25, 1e29])
def test_huge_radius_is_finite_and_matches_reference(distance):
    m = point_grid()
    light = PointLight((0.2, distance, -0.1), (1, 1, 1), 1e30)
    got = shade(m, [light])
    assert np.isfinite(got).all()
    np.testing.assert_allclose(got, reference(m, [light], (0, 0, 0)), atol=1e-5)
    assert got.min() > 0.5


@pytest.mark.parametrize("scale", [1e20, 1e-20, 1e300])
def test_extreme_coordinates_scale_invariant(scale):
    """The formula is scale-free: scaling the scene and radii changes nothing."""
    m = point_grid(size=2.0)
    lights = [PointLight((0.3, 0.5, 0.1), (1, 0.5, 0.2), 1.2), PointLight((-0.5, 0.2, 0.4), (0.1, 0.7, 0.9), 0.8)]
    big = point_mesh(m.positions * scale, m.normals)
    big_lights = [PointLight(tuple(np.multiply(li.position, scale)), li.color, li.radius * scale) for li in lights]
    a, b = shade(m, lights), shade(big, big_lights)
    assert np.isfinite(b).all() and a.max() > 0.3
    np.testing.assert_allclose(b, a, atol=1e-5)


@pytest.mark.parametrize("scale", [1e-310, 1e-316, 2e-318, 1e-320])
def test_a_mesh_of_subnormal_size_shades_to_float32_precision_of_its_own_numbers(scale):
    """A subnormal coordinate holds few digits (about 18 bits at 2e-318), so the scaled scene is not the unit
    one; lit against the formula on its own numbers (rescaled exactly by a power of two for the reference,
    whose products would underflow), it is within the float32 bound of every other scale."""
    m = point_grid(size=2.0)
    lights = [PointLight((0.3, 0.5, 0.1), (1, 0.5, 0.2), 1.2), PointLight((-0.5, 0.2, 0.4), (0.1, 0.7, 0.9), 0.8)]
    small = point_mesh(m.positions * scale, m.normals)
    small_lights = [PointLight(tuple(np.multiply(li.position, scale)), li.color, li.radius * scale) for li in lights]
    up = -math.frexp(scale)[1]  # exact: every subnormal times 2**up is a normal float
    exact = reference(
        point_mesh(np.ldexp(small.positions, up), small.normals),
        [PointLight(tuple(np.ldexp(li.position, up)), li.color, math.ldexp(li.radius, up)) for li in small_lights],
        (0, 0, 0),
    )
    got = shade(small, small_lights)
    assert got.max() > 0.3
    np.testing.assert_allclose(got, exact, atol=3e-7, rtol=0)
    np.testing.assert_allclose(Lighting(small).update(small_lights), got, atol=1e-7, rtol=0)


def test_thousand_lights_equal_the_sum_of_each_alone():
    rng = np.random.default_rng(7)
    m = point_grid(n=20, size=4.0)
    lights = [
        PointLight(tuple(rng.uniform(-2.5, 2.5, 3)), tuple(rng.uniform(0, 3, 3)), float(rng.uniform(0.1, 3)))
        for _ in range(1000)
    ]
    ambient = (0.05, 0.1, 0.15)
    total = shade(m, lights, ambient)
    parts = sum(shade(m, [light]).astype(np.float64) for light in lights) + ambient
    assert total.max() > 10  # colors far above 1 are kept, not clamped
    np.testing.assert_allclose(total, parts, rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(total, reference(m, lights, ambient), rtol=1e-5, atol=1e-3)


@settings(max_examples=200, deadline=None)
@given(verts=extreme_vertices, lights=extreme_lights)
def test_extreme_values_stay_finite_and_bounded(verts, lights):
    m = point_mesh([v for v, _ in verts], [n for _, n in verts])
    total = shade(m, lights).astype(np.float64)
    assert np.isfinite(total).all()
    parts = [shade(m, [light]).astype(np.float64) for light in lights]
    for light, part in zip(lights, parts, strict=True):
        assert np.all(part >= 0) and np.all(part <= np.float32(light.color) * (1 + 1e-6))
    np.testing.assert_allclose(total, sum(parts, np.zeros_like(total)), rtol=1e-5)


def box_corner_mesh() -> Mesh:
    """Two opposite corners of a 2 x 2 x 2 box; the corner at (1, 1, 1) faces +x."""
    return point_mesh([(-1, -1, -1), (1, 1, 1)], [(-1, 0, 0), (1, 0, 0)])


@pytest.mark.parametrize("gap", [1.7e-12, 1e-9, 1e-15])
def test_a_light_just_behind_a_corner_vertex_leaves_it_dark_and_just_in_front_lights_it(gap):
    mesh = box_corner_mesh()
    behind = PointLight((1 - gap, 1, 1), (1, 1, 1), 1.0)
    in_front = PointLight((1 + gap, 1, 1), (1, 1, 1), 1.0)
    np.testing.assert_array_equal(shade(mesh, [behind])[1], [0, 0, 0])
    np.testing.assert_allclose(shade(mesh, [in_front])[1], [1, 1, 1], rtol=1e-6)
    for light, want in ((behind, 0.0), (in_front, 1.0)):  # the engine shares the kernel
        np.testing.assert_allclose(Lighting(mesh).update([light])[1], [want] * 3, rtol=1e-6)
    np.testing.assert_allclose(shade(mesh, [in_front])[1], reference_vertex((1, 1, 1), (1, 0, 0), [in_front], (0,) * 3))


def test_placed_lights_name_the_numbers_the_kernels_read_near_clamped_and_far():
    m = point_grid()
    frame = m.frame
    near = PointLight((0.1, 0.5, 0.0), (1, 0.5, 0.25), 2.0)
    tiny = PointLight(tuple(m.positions[10]), (1, 2, 3), 1e-300)  # scale / radius beyond float32: clamped
    far = PointLight((0.0, 1e30, 0.0), (0.2, 0.3, 0.4), 2e30)
    placed = place_lights(frame, reaching_lights(frame, [near, tiny, far], *m.bounds, ShadeStats()))
    assert placed.far.tolist() == [False, False, True]
    np.testing.assert_array_equal(placed.positions[:2], frame.to_local(np.array([near.position, tiny.position])))
    assert placed.inverse_radii.tolist()[:2] == [frame.scale / 2.0, F32_MAX]
    np.testing.assert_allclose(placed.far_directions[2], [0, 1, 0], atol=1e-15)
    assert placed.far_attenuations[2] == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_array_equal(placed.colors, [near.color, tiny.color, far.color])
