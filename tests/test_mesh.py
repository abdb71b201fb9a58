"""Mesh numerics at the edges of float64: subnormal normals, extents up to the largest float, triangle areas
beside triangles 1e160 away. References are exact (Fraction) or 60-digit (Decimal) values of the same floats."""

from __future__ import annotations

import math
from decimal import Decimal, localcontext
from fractions import Fraction

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import lighting

PROPS = settings(derandomize=True, database=None, deadline=None)
EPS = 2.0**-52

#: Components from subnormal to the largest float, subnormals made likely.
component = st.one_of(
    st.floats(-1.7e308, 1.7e308, allow_nan=False),
    st.sampled_from([5e-324, -5e-324, 1e-320, -1e-320, 2.5e-310, 0.0, 1.7e308]),
    st.integers(-1074, 1023).map(lambda e: math.ldexp(1.0, e)),
)
vectors = st.tuples(component, component, component).filter(any)


def exact_unit(v) -> np.ndarray:
    """v / |v| to 60 digits, rounded once to float64."""
    with localcontext() as ctx:
        ctx.prec = 60
        d = [Decimal(x) for x in v]
        norm = sum(x * x for x in d).sqrt()
        return np.array([float(x / norm) for x in d])


@PROPS
@given(st.lists(vectors, min_size=1, max_size=8))
def test_every_nonzero_normal_is_normalised_to_unit_length_and_its_exact_direction(normals):
    mesh = lighting.Mesh(np.zeros((len(normals), 3)), normals, np.zeros((0, 3), dtype=int))
    expected = np.array([exact_unit(v) for v in normals])
    np.testing.assert_allclose(mesh.normals, expected, rtol=0, atol=2 * EPS)
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, rtol=0, atol=2 * EPS)


def test_the_reported_subnormal_normals_come_out_unit():
    mesh = lighting.Mesh(np.zeros((2, 3)), [[5e-324, 5e-324, 0], [1e-320, 1e-320, 0]], np.zeros((0, 3), dtype=int))
    np.testing.assert_allclose(mesh.normals[:, :2], math.sqrt(0.5), rtol=0, atol=EPS)


unit_points = st.tuples(*[st.floats(-1, 1)] * 3)


@PROPS
@given(
    st.lists(unit_points, min_size=3, max_size=6),
    st.floats(5e-324, 1.7e308),
)
def test_the_frame_holds_a_mesh_at_every_finite_scale(points, size):
    """Offsets stay within [-2, 2] (within [-1, 1] below half sizes of 2**1023) and give the points back."""
    positions = np.array(points) * size
    mesh = lighting.Mesh(positions, [[0.0, 0.0, 1.0]] * len(points), [[0, 1, 2]])
    frame = mesh.frame
    lo, hi = mesh.bounds
    half = max(
        (Fraction(top) - Fraction(bottom)) / 2 for bottom, top in zip(lo.tolist(), hi.tolist(), strict=True)
    )  # exact
    assert frame.scale == math.ldexp(1.0, frame.scale_exponent) and math.isfinite(frame.scale)
    if half > 2**1023:
        assert frame.scale == 2.0**1023  # the largest power of two a float holds
    elif half > Fraction(5e-324):
        assert float(half) <= frame.scale < 2 * float(half)  # the power of two at or above the (rounded) half size
    elif half > 0:
        assert frame.scale == 5e-324  # the smallest
    assert np.abs(frame.local64).max() <= (1 if half <= 2**1023 else 2)
    assert np.isfinite([frame.x, frame.y, frame.z]).all() and np.isfinite(frame.areas).all()
    back = np.ldexp(frame.local64, frame.scale_exponent - 1) + frame.origin / 2  # half of the world point
    np.testing.assert_allclose(back, positions / 2, rtol=0, atol=4 * EPS * max(float(half), 1e-300) + 1e-323)


def test_a_mesh_spanning_the_whole_float_range_has_a_finite_frame():
    mesh = lighting.Mesh([[-1e308, 0, 0], [1e308, 0, 0], [0, 1.7e308, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    assert mesh.frame.scale == 2.0**1023
    np.testing.assert_allclose(mesh.frame.local64[:2, 0], [-1e308 / 2**1023, 1e308 / 2**1023], rtol=1e-15)


@PROPS
@given(st.lists(st.tuples(component, component, component), min_size=1, max_size=5), st.floats(1e-300, 1e300))
def test_to_local_is_the_exact_power_of_two_shift_of_the_offset_and_inf_when_absurdly_far(points, size):
    """World points, any shape (..., 3), in frame units: 2**-e * p - origin, each step rounded once (the
    shift is exact unless subnormal), inf or nan where absurdly far, never an error or a warning; a
    vertex's own position gives its row of `local64` bit for bit."""
    mesh = lighting.Mesh(np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]]) * size + size, [[0, 0, 1]] * 3, [[0, 1, 2]])
    frame = mesh.frame
    world = np.array(points)
    with np.errstate(over="ignore", invalid="ignore"):
        want = np.ldexp(world, -frame.scale_exponent) - frame.origin_local
    with np.errstate(all="raise"):
        got = frame.to_local(world)
        assert np.array_equal(got, want, equal_nan=True)
        assert np.array_equal(frame.to_local(world.reshape(-1, 1, 3)), want.reshape(-1, 1, 3), equal_nan=True)
        assert np.array_equal(frame.to_local(points[0]), want[0], equal_nan=True)  # a tuple, shape (3,)
        assert np.array_equal(frame.to_local(mesh.positions), frame.local64)


def exact_area(corners, unit: int = 0) -> float:
    """Half the length of the exact cross product of the float corners' edges, over 2**unit, to 60 digits."""
    a, b, c = ([Fraction(x) for x in p] for p in corners)
    u, v = [q - p for q, p in zip(b, a, strict=True)], [q - p for q, p in zip(c, a, strict=True)]
    cross = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    square = sum(x * x for x in cross) / Fraction(2) ** (2 * unit + 2)
    with localcontext() as ctx:
        ctx.prec = 60
        return float((Decimal(square.numerator) / Decimal(square.denominator)).sqrt())


def edge_product(corners, unit: int = 0) -> float:
    """|b - a| |c - a| over 2**unit: the scale an area computed from float edges is accurate to."""
    a, b, c = (np.array(p, dtype=float) for p in corners)
    first, second = math.hypot(*(b / 2 - a / 2)), math.hypot(*(c / 2 - a / 2))
    return math.ldexp(first, 1 - unit // 2) * math.ldexp(second, 1 + unit // 2 - unit)


#: A triangle's offset from the origin: 0 or +-10**e.
offset = st.one_of(
    st.just(0.0), st.integers(-300, 300).map(lambda e: 10.0**e), st.integers(-300, 300).map(lambda e: -(10.0**e))
)


@PROPS
@given(
    st.lists(st.tuples(unit_points, unit_points, unit_points), min_size=2, max_size=2),
    st.lists(st.integers(-150, 150), min_size=2, max_size=2),
    st.lists(st.tuples(offset, offset, offset), min_size=2, max_size=2),
)
def test_each_triangle_area_is_accurate_relative_to_the_triangle_beside_one_far_away(shapes, sizes, offsets):
    """Two triangles of sizes 10**s, up to 1e300 apart: each area (in world units, and relative to the largest
    as the error weights see it) within a few roundings of its own edges' product, whatever the other does."""
    corners = [(np.array(shape) * 10.0**s + at).tolist() for shape, s, at in zip(shapes, sizes, offsets, strict=True)]
    mesh = lighting.Mesh(np.concatenate(corners), [[0.0, 0.0, 1.0]] * 6, [[0, 1, 2], [3, 4, 5]])
    unit = mesh.frame.area_exponent
    assert np.isfinite(mesh.frame.areas).all() and mesh.frame.areas.max(initial=0.5) < 1
    for k, triangle in enumerate(corners):
        exact = exact_area(triangle)
        if math.isfinite(exact):
            assert abs(mesh.triangle_areas[k] - exact) <= 8 * EPS * edge_product(triangle) + 1e-320
        else:
            assert mesh.triangle_areas[k] == math.inf
        relative = exact_area(triangle, unit)
        assert abs(mesh.frame.areas[k] - relative) <= 8 * EPS * edge_product(triangle, unit) + 1e-320


def test_a_unit_triangle_beside_one_at_1e160_keeps_its_area():
    positions = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e160, 0, 0], [1e160, 1e150, 0], [1e160, 0, 1e150]]
    mesh = lighting.Mesh(positions, [[0, 0, 1]] * 6, [[0, 1, 2], [3, 4, 5]])
    np.testing.assert_allclose(mesh.triangle_areas, [0.5, 0.5e300], rtol=1e-15)
    np.testing.assert_allclose(mesh.frame.areas[0] / mesh.frame.areas[1], 1e-300, rtol=1e-15)
