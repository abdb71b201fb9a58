"""lighting.gouraud_error: the metric of docs/design.md, against cases solved by hand."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lighting
from lighting.io.rig import load_rig
from lighting.measuring.error import centroid_barycentrics
from tests.builders import ROOT, icosahedron, square_facing_z, triangle_grid


def spot_over_square(a: float, h: float, r: float) -> tuple[float, float]:
    """Exact (rms, max) of e for a unit light at height h over the centre of [-a, a]², reaching no corner.

    The corners are dark, so g = 0 and e = f = (1 - d/r) h/d with d = sqrt(rho² + h²) inside the disc
    rho < sqrt(r² - h²), which lies in the square (r² - h² <= a²). With rho drho = d dd:
    ∫∫ f² dA = 2π h² ∫_h^r (1 - d/r)² / d dd = 2π h² [ln(r/h) - 2(r - h)/r + (r² - h²)/(2r²)],
    divided by the area 4a². The largest f is at rho = 0: 1 - h/r.
    """
    assert r * r - h * h <= a * a and 2 * a * a + h * h > r * r
    integral = 2 * math.pi * h * h * (math.log(r / h) - 2 * (r - h) / r + (r * r - h * h) / (2 * r * r))
    return math.sqrt(integral / (4 * a * a)), 1 - h / r


def test_centroid_table_covers_the_triangle_evenly():
    for s in (1, 2, 5, 16):
        b = centroid_barycentrics(s)
        assert b.shape == (s * s, 3)
        np.testing.assert_allclose(b.sum(axis=1), 1, atol=1e-15)
        assert (b > 0).all()
        assert len(np.unique(np.round(b * 3 * s), axis=0)) == s * s
        # centroids of an equal partition: their mean is the triangle's centroid
        np.testing.assert_allclose(b.mean(axis=0), 1 / 3, atol=1e-15)


def brute_force(mesh: lighting.Mesh, lights, ambient, samples: int) -> tuple[float, float, np.ndarray]:
    """The metric spelled out: shade a point mesh of every sample with lighting.shade, no chunks, no culling."""
    b = centroid_barycentrics(samples)
    t = mesh.triangles
    points = lighting.Mesh(
        np.einsum("sk,tkd->tsd", b, mesh.positions[t]).reshape(-1, 3),
        np.einsum("sk,tkd->tsd", b, mesh.normals[t]).reshape(-1, 3),
        np.zeros((0, 3)),
    )
    exact = np.clip(lighting.shade(points, lights, ambient), 0, 1)
    drawn = np.einsum("sk,tkc->tsc", b, np.clip(lighting.shade(mesh, lights, ambient), 0, 1)[t]).reshape(-1, 3)
    e = np.abs(drawn - exact).max(axis=1).reshape(len(t), -1)
    per_triangle = np.sqrt((e**2).mean(axis=1))
    w = mesh.triangle_areas
    return float(np.sqrt(np.sum(w * per_triangle**2) / w.sum())), float(e.max()), per_triangle


def test_matches_brute_force_with_lights_reaching_part_of_the_mesh():
    mesh = lighting.subdivide(icosahedron(jitter=0.3, seed=7), 0.4)
    lights = [
        lighting.PointLight((1.2, 0.2, 0.1), (1, 0.2, 0.1), 0.9),
        lighting.PointLight((-0.3, 1.1, 0.4), (0.1, 0.3, 1), 0.6),
        lighting.PointLight((0, -0.2, -1.3), (2, 2, 2), 1.1),
        lighting.PointLight((0.5, 0.5, 0.5), (1, 1, 1), 0.05),  # inside, reaching nothing
    ]
    err = lighting.gouraud_error(mesh, lights, (0.05, 0.02, 0.0), samples=6)
    rms, peak, per_triangle = brute_force(mesh, lights, (0.05, 0.02, 0.0), 6)
    assert 0 < err.out_of_reach < mesh.triangle_count  # culling had something to skip
    assert err.rms == pytest.approx(rms, rel=1e-4)
    assert err.max == pytest.approx(peak, abs=1e-5)
    np.testing.assert_allclose(err.per_triangle, per_triangle, atol=1e-5)


def test_closed_form_spot_on_a_dark_square():
    a, h, r = 1.0, 0.25, 1.0
    rms, peak = spot_over_square(a, h, r)
    light = lighting.PointLight((0, 0, h), (1, 1, 1), r)
    assert (lighting.shade(square_facing_z(a), [light]) == 0).all()  # the vertices see nothing
    gaps = []
    for s in (4, 16, 64):
        err = lighting.gouraud_error(square_facing_z(a), [light], (0, 0, 0), samples=s)
        gaps.append(abs(err.rms - rms))
        assert err.max <= peak + 1e-6
    assert gaps[0] > gaps[1] > gaps[2]
    assert gaps[1] < 1e-5 * rms and gaps[2] < 1e-6 * rms
    fine = lighting.gouraud_error(square_facing_z(a), [light], (0, 0, 0), samples=256)
    assert peak - 1e-3 < fine.max <= peak + 1e-6
    np.testing.assert_allclose(fine.per_triangle, rms, rtol=1e-6)  # the two halves mirror each other


def test_closed_form_takes_the_largest_channel_over_ambient():
    """Ambient 0.1 lights corners and points alike; e is the green channel, the largest of the light."""
    a, h, r = 1.0, 0.3, 1.0
    rms, peak = spot_over_square(a, h, r)
    light = lighting.PointLight((0, 0, h), (0.2, 1.0, 0.5), r)
    err = lighting.gouraud_error(square_facing_z(a), [light], (0.1, 0.1, 0.1), samples=64)
    assert err.rms == pytest.approx(rms, rel=1e-5)
    assert err.max == pytest.approx(peak, rel=1e-2)


def test_closed_form_far_from_the_origin():
    a, h, r = 1.0, 0.25, 1.0
    rms, _ = spot_over_square(a, h, r)
    offset = np.array([1e6, -2e6, 3e6])
    light = lighting.PointLight(offset + np.array([0, 0, h]), (1, 1, 1), r)
    err = lighting.gouraud_error(square_facing_z(a, offset), [light], (0, 0, 0), samples=64)
    assert err.rms == pytest.approx(rms, rel=1e-5)


def test_a_triangles_error_does_not_depend_on_its_neighbours_in_the_list():
    """Reversed, or without its first lit triangle, the list gives every triangle bit for bit the same
    error: the kernel sums two lit triangles at a time (unlit ones in between), each on its own."""
    mesh = lighting.subdivide(icosahedron(jitter=0.3, seed=7), 0.4)
    lights = [
        lighting.PointLight((1.2, 0.2, 0.1), (1, 0.2, 0.1), 0.9),
        lighting.PointLight((-0.3, 1.1, 0.4), (0.1, 0.3, 1), 0.6),
    ]
    full = lighting.gouraud_error(mesh, lights, (0.05, 0.02, 0.0), samples=5)
    assert 0 < full.out_of_reach < mesh.triangle_count and full.sampled >= 3
    every = np.arange(mesh.triangle_count)
    for order in (every[::-1], np.delete(every, np.flatnonzero(full.per_triangle)[0])):  # other pairs
        part = lighting.Mesh(mesh.positions, mesh.normals, mesh.triangles[order])
        err = lighting.gouraud_error(part, lights, (0.05, 0.02, 0.0), samples=5)
        np.testing.assert_array_equal(err.per_triangle, full.per_triangle[order])


def test_dark_triangles_are_skipped_and_weigh_their_area():
    """A second, unlit square of 3 times the area divides rms² by 4; its triangles are not sampled."""
    a, h, r = 1.0, 0.25, 1.0
    rms, _ = spot_over_square(a, h, r)
    lit, dark = square_facing_z(a), square_facing_z(a * math.sqrt(3), offset=(10, 0, 0))
    both = lighting.Mesh(
        np.concatenate([lit.positions, dark.positions]),
        np.concatenate([lit.normals, dark.normals]),
        np.concatenate([lit.triangles, dark.triangles + 4]),
    )
    light = lighting.PointLight((0, 0, h), (1, 1, 1), r)
    err = lighting.gouraud_error(both, [light], (0, 0, 0), samples=64)
    assert err.rms == pytest.approx(rms / 2, rel=1e-5)
    assert (err.sampled, err.out_of_reach, err.zero_area) == (2, 2, 0)
    np.testing.assert_array_equal(err.per_triangle[2:], 0)
    weights = both.triangle_areas
    assert np.sum(weights * err.per_triangle**2) / weights.sum() == pytest.approx(err.rms**2, rel=1e-9)


def test_constant_exact_lighting_has_no_error():
    """A light 1e9 sizes away lights a flat mesh uniformly (direction and distance fixed): f is constant, so is g."""
    mesh = triangle_grid(4, 0.5)
    light = lighting.PointLight((3e8, 0, 4e8), (1.0, 0.6, 0.2), 1e9)
    colors = np.clip(lighting.shade(mesh, [light], (0.1, 0, 0)), 0, 1)
    np.testing.assert_allclose(
        colors, [[0.1 + 0.5 * 0.8, 0.6 * 0.5 * 0.8, 0.2 * 0.5 * 0.8]] * mesh.vertex_count, rtol=1e-6
    )
    err = lighting.gouraud_error(mesh, [light], (0.1, 0, 0), samples=8)
    assert err.sampled == mesh.triangle_count
    assert err.max == 0


def test_saturated_lighting_has_no_error():
    """A light of color 40 close over a small square saturates vertices and points alike: both display 1."""
    light = lighting.PointLight((0, 0, 0.5), (40, 40, 40), 3)
    mesh = square_facing_z(0.5)
    assert (lighting.shade(mesh, [light]) > 1).all()
    err = lighting.gouraud_error(mesh, [light], (0, 0, 0), samples=16)
    assert err.sampled == 2 and err.rms == 0 and err.max == 0


def test_error_converges_as_samples_grow():
    mesh = square_facing_z(1.0)
    lights = [
        lighting.PointLight((0.3, 0.1, 0.2), (1, 0.5, 0.2), 2.5),
        lighting.PointLight((-0.6, -0.5, 0.4), (0, 0.3, 1), 1.2),
    ]
    values = [lighting.gouraud_error(mesh, lights, (0.05, 0.05, 0.05), samples=s).rms for s in (8, 16, 32, 64, 128)]
    steps = np.abs(np.diff(values))
    assert (steps[1:] < steps[:-1]).all()
    assert steps[-1] < 1e-3 * values[-1]


def test_error_falls_as_tessellation_refines():
    """The known weakness: a light in the middle of a big quad that no vertex sees."""
    mesh = square_facing_z(2.0)
    lights = [lighting.PointLight((0.2, -0.3, 0.3), (1, 1, 1), 1.5), lighting.PointLight((1, 1, 0.5), (1, 0, 0), 1)]
    values = [lighting.gouraud_error(mesh, lights, (0.05, 0.05, 0.05), samples=8).rms]
    for max_edge in (2.0, 1.0, 0.5, 0.25, 0.125):
        fine = lighting.subdivide(mesh, max_edge)
        values.append(lighting.gouraud_error(fine, lights, (0.05, 0.05, 0.05), samples=8).rms)
    assert all(later < earlier for earlier, later in itertools.pairwise(values))
    assert values[-1] < 0.1 * values[0]


def test_default_scene_error_falls_with_max_edge():
    """The bundled room and its rig: 10 m walls lit in the middle, refined to 2, 1, 0.5 and 0.25 m edges."""
    mesh = lighting.load_obj(ROOT / "assets" / "scene.obj")
    rig = load_rig(ROOT / "assets" / "scene_rig.json")
    values = [lighting.gouraud_error(mesh, rig.lights, rig.ambient, samples=8).rms]
    for max_edge in (2.0, 1.0, 0.5, 0.25):
        fine = lighting.subdivide(mesh, max_edge)
        values.append(lighting.gouraud_error(fine, rig.lights, rig.ambient, samples=8).rms)
    assert all(later < earlier for earlier, later in itertools.pairwise(values))
    assert values[-1] < 0.05 * values[0]


def test_cancelling_normals_are_lit_by_ambient_only():
    """Outward normals of an equilateral triangle cancel at its centroid, where a light sits.

    Every corner faces away from the light (ambient 0.2); the centroid, facing nowhere, is ambient too:
    no error. Were its normal taken as facing the light it would show 0.2 + 1.
    """
    s = math.sqrt(3) / 2
    p = [[1, 0, 0], [-0.5, s, 0], [-0.5, -s, 0]]
    mesh = lighting.Mesh(p, p, [[0, 1, 2]])
    light = lighting.PointLight((0, 0, 0), (1, 1, 1), 5)
    np.testing.assert_allclose(lighting.shade(mesh, [light], (0.2, 0.2, 0.2)), 0.2)
    err = lighting.gouraud_error(mesh, [light], (0.2, 0.2, 0.2), samples=1)
    assert err.sampled == 1 and err.max < 1e-6


def test_zero_area_triangles_weigh_nothing():
    flat = lighting.Mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 1]] * 3, [[0, 1, 2], [0, 0, 1], [2, 2, 2]])
    light = lighting.PointLight((1, 0, 0.1), (1, 1, 1), 1)
    err = lighting.gouraud_error(flat, [light], (0, 0, 0))
    assert (err.rms, err.max, err.zero_area, err.sampled) == (0, 0, 3, 0)
    np.testing.assert_array_equal(err.per_triangle, 0)


def test_no_light_means_no_error():
    err = lighting.gouraud_error(icosahedron(0.2), [], (0.3, 0.5, 0.7))
    assert (err.rms, err.max, err.out_of_reach) == (0, 0, 20)


@pytest.mark.parametrize("bad", [0, -3, 1025, 2.5, True, "16", None])
def test_bad_samples_are_refused(bad):
    with pytest.raises(ValueError, match="samples"):
        lighting.gouraud_error(square_facing_z(), [], (0, 0, 0), samples=bad)


def test_bad_ambient_and_lights_are_refused():
    with pytest.raises(ValueError, match="ambient"):
        lighting.gouraud_error(square_facing_z(), [], (-1, 0, 0))
    with pytest.raises(ValueError, match="lights"):
        lighting.gouraud_error(square_facing_z(), [None], (0, 0, 0))
    with pytest.raises(ValueError, match="lights"):
        lighting.gouraud_error(square_facing_z(), 3, (0, 0, 0))


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    radius=st.floats(1e-6, 1e6),
    brightness=st.floats(0, 1e3),
    samples=st.integers(1, 12),
)
def test_error_is_always_finite_and_bounded(seed, radius, brightness, samples):
    rng = np.random.default_rng(seed)
    mesh = icosahedron(jitter=0.4, seed=seed)
    lights = [
        lighting.PointLight(rng.uniform(-2, 2, 3), brightness * rng.uniform(0, 1, 3), radius * rng.uniform(0.5, 2))
        for _ in range(3)
    ] + [lighting.PointLight(mesh.positions[0], (1, 1, 1), radius)]  # one light exactly on a vertex
    err = lighting.gouraud_error(mesh, lights, rng.uniform(0, 0.5, 3), samples)
    ceiling = err.max * (1 + 1e-12)
    assert 0 <= err.rms <= ceiling and err.max <= 1
    assert np.isfinite(err.per_triangle).all() and (err.per_triangle <= ceiling).all()


def test_a_unit_triangle_beside_one_at_1e160_has_area_and_the_weights_follow_the_areas():
    """Its area is 1e-320 of the other's: it is sampled (not taken for zero area) and weighs exactly that."""
    positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e160, 0, 0], [0, 1e160, 0], [0, 0, 1e160]]
    mesh = lighting.Mesh(positions, [[1, 1, 1]] * 6, [[0, 1, 2], [3, 4, 5]])
    light = lighting.PointLight((4e159, 4e159, 4e159), (1, 1, 1), 5e159)  # a pool inside the far triangle
    err = lighting.gouraud_error(mesh, [light], samples=8)
    assert err.zero_area == 0 and err.sampled + err.out_of_reach == 2
    assert err.per_triangle[1] > 0.01
    weights = mesh.frame.areas / mesh.frame.areas.sum()
    np.testing.assert_allclose(weights, [1e-320 / math.sqrt(3), 1], rtol=1e-3, atol=0)  # 1e-320: a subnormal
    np.testing.assert_allclose(err.rms, math.sqrt(weights @ err.per_triangle**2), rtol=1e-12)
