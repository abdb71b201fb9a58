"""lighting.subdivide: edge limit, conformity (no cracks, no duplicates), area, counts, attributes."""

from __future__ import annotations

import importlib
import math
import re
import tracemalloc

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import lighting
from lighting.geometry.subdivide import SUBDIVIDE_MAX_TRIANGLES
from lighting.mesh import safe_norm
from tests.builders import ROOT, affine_uv, cube_with_seams, icosahedron, triangle_grid

subdivide_module = importlib.import_module("lighting.geometry.subdivide")  # the function shadows the module


def edge_lengths(mesh: lighting.Mesh) -> np.ndarray:
    t, p = mesh.triangles, mesh.positions
    return safe_norm(p[t[:, [1, 2, 0]]] / 2 - p[t] / 2) * 2


def position_edge_counts(mesh: lighting.Mesh) -> np.ndarray:
    """How many triangles use each edge, edges identified by the positions of their ends."""
    _, where = np.unique(mesh.positions, axis=0, return_inverse=True)
    t = where.ravel()[mesh.triangles]
    e = np.sort(np.stack([t, t[:, [1, 2, 0]]], axis=2).reshape(-1, 2), axis=1)
    return np.unique(e, axis=0, return_counts=True)[1]


def boundary_segments(mesh: lighting.Mesh) -> np.ndarray:
    """(k, 2, 3) ends of the edges that a single triangle uses, edges identified by position."""
    unique, where = np.unique(mesh.positions, axis=0, return_inverse=True)
    t = where.ravel()[mesh.triangles]
    e = np.sort(np.stack([t, t[:, [1, 2, 0]]], axis=2).reshape(-1, 2), axis=1)
    edges, counts = np.unique(e, axis=0, return_counts=True)
    return unique[edges[counts == 1]]


def lies_on(segments: np.ndarray, support: np.ndarray, tolerance: float = 1e-9) -> np.ndarray:
    """Whether each segment lies within one of the support segments (both ends on the same one)."""
    a, b = support[None, :, 0], support[None, :, 1]
    ab = b - a
    length2 = np.einsum("ijk,ijk->ij", ab, ab)

    def distance(p: np.ndarray) -> np.ndarray:  # (k, m) from each point to each support segment
        t = np.clip(np.einsum("ijk,ijk->ij", p[:, None] - a, ab) / length2, 0, 1)
        return np.linalg.norm(p[:, None] - (a + t[..., None] * ab), axis=2)

    return ((distance(segments[:, 0]) < tolerance) & (distance(segments[:, 1]) < tolerance)).any(axis=1)


def distinct_corner_count(mesh: lighting.Mesh) -> int:
    parts = [mesh.positions, mesh.normals] + ([mesh.uvs] if mesh.uvs is not None else [])
    return len(np.unique(np.concatenate(parts, axis=1), axis=0))


@pytest.mark.parametrize("max_edge", [1.5, 0.9, 0.4, 0.25, 0.1])
def test_no_edge_longer_than_max_edge(max_edge):
    for mesh in (icosahedron(jitter=0.3), cube_with_seams(), triangle_grid(3, 0.7)):
        fine = lighting.subdivide(mesh, max_edge)
        assert edge_lengths(fine).max() <= max_edge
        np.testing.assert_allclose(fine.triangle_areas.sum(), mesh.triangle_areas.sum(), rtol=1e-12)


@pytest.mark.parametrize("mesh", [icosahedron(jitter=0.35, seed=3), cube_with_seams()], ids=["icosahedron", "cube"])
@pytest.mark.parametrize("max_edge", [0.8, 0.33, 0.12])
def test_closed_mesh_stays_watertight_without_duplicates(mesh, max_edge):
    assert (position_edge_counts(mesh) == 2).all()
    fine = lighting.subdivide(mesh, max_edge)
    assert fine.triangle_count > mesh.triangle_count
    assert (position_edge_counts(fine) == 2).all()
    assert distinct_corner_count(fine) == fine.vertex_count


def test_shared_vertices_stay_shared():
    """On a mesh with one vertex per position, every index edge is used twice: nothing was split apart."""
    fine = lighting.subdivide(icosahedron(jitter=0.35, seed=5), 0.2)
    assert len(np.unique(fine.positions, axis=0)) == fine.vertex_count
    t = fine.triangles
    edges = np.sort(np.stack([t, t[:, [1, 2, 0]]], axis=2).reshape(-1, 2), axis=1)
    assert (np.unique(edges, axis=0, return_counts=True)[1] == 2).all()


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), jitter=st.floats(0.0, 0.5), max_edge=st.floats(0.08, 2.5))
def test_random_closed_meshes_stay_conforming(seed, jitter, max_edge):
    mesh = icosahedron(jitter=jitter, seed=seed)
    fine = lighting.subdivide(mesh, max_edge)
    assert edge_lengths(fine).max() <= max_edge
    assert (position_edge_counts(fine) == 2).all()
    assert distinct_corner_count(fine) == fine.vertex_count
    np.testing.assert_allclose(fine.triangle_areas.sum(), mesh.triangle_areas.sum(), rtol=1e-12)
    # winding kept: the surface still encloses the same volume, with the same sign
    np.testing.assert_allclose(signed_volume(fine), signed_volume(mesh), rtol=1e-9)


def signed_volume(mesh: lighting.Mesh) -> float:
    a, b, c = (mesh.positions[mesh.triangles[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6)


@pytest.mark.parametrize("k", [1, 2, 4, 8])
def test_regular_grid_counts(k):
    """Halving a grid of side h j times gives the grid of side h / k, k = 2**j: (n k + 1)² vertices, 2 (n k)² triangles.

    Each round splits every edge when the short edges (side s) exceed max_edge, so the squares halve; it
    stops once the diagonal s sqrt(2) fits. With max_edge = 1.5 h / k, rounds continue while s = h / 2**r
    >= 2 h / k > max_edge and stop at s = h / k, where the diagonal 1.414 h / k <= max_edge.
    """
    n, h = 3, 1.0
    fine = lighting.subdivide(triangle_grid(n, h), 1.5 * h / k)
    assert fine.vertex_count == (n * k + 1) ** 2
    assert fine.triangle_count == 2 * (n * k) ** 2
    lattice = np.round(fine.positions[:, :2] * k / h)
    np.testing.assert_allclose(fine.positions[:, :2], lattice * h / k, atol=1e-12)
    assert len(np.unique(lattice, axis=0)) == fine.vertex_count


def test_uvs_interpolate_linearly_and_texture_is_kept():
    fine = lighting.subdivide(triangle_grid(2, 1.0), 0.3)
    assert fine.texture == "checker.png"
    np.testing.assert_allclose(fine.uvs, affine_uv(fine.positions), atol=1e-12)


def test_normals_are_renormalised_midpoints():
    n = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 0.0]])
    mesh = lighting.Mesh([[0, 0, 0], [2, 0, 0], [1, 0.5, 0]], n, [[0, 1, 2]])
    fine = lighting.subdivide(mesh, 1.9)  # only edge 0-1 (length 2) is too long
    assert fine.vertex_count == 4 and fine.triangle_count == 2
    expected = mesh.normals[0] + mesh.normals[1]
    np.testing.assert_allclose(fine.normals[3], expected / np.linalg.norm(expected), atol=1e-15)
    np.testing.assert_allclose(fine.positions[3], [1, 0, 0])
    finer = lighting.subdivide(icosahedron(jitter=0.2), 0.15)
    np.testing.assert_allclose(np.linalg.norm(finer.normals, axis=1), 1, atol=1e-12)


def test_two_splits_cut_along_the_shorter_diagonal():
    """Edges 2 and 1.58 exceed 1.05, edge 0.71 does not; the quad left by the corner triangle has
    diagonals 0.71 and 1.27: cutting along the shorter one finishes in one round with 3 triangles."""
    mesh = lighting.Mesh([[0, 0, 0], [2, 0, 0], [0.5, 0.5, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    fine = lighting.subdivide(mesh, 1.05)
    assert fine.triangle_count == 3 and fine.vertex_count == 5
    assert edge_lengths(fine).max() <= 1.05


def test_opposite_normals_take_the_lower_index_normal():
    mesh = lighting.Mesh([[0, 0, 0], [2, 0, 0], [1, 0.5, 0]], [[0, 0, 1], [0, 0, -1], [0, 0, 1]], [[0, 1, 2]])
    fine = lighting.subdivide(mesh, 1.9)
    np.testing.assert_array_equal(fine.normals[3], [0, 0, 1])


def test_seam_vertices_split_separately_at_the_same_positions():
    """A square whose diagonal is a uv seam: 6 vertices, the diagonal's ends duplicated with other uvs
    and numbered the other way round (its midpoints must not depend on the order)."""
    p = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 0], [0, 0, 0], [0, 1, 0]], dtype=float)
    uv = np.array([[0, 0], [1, 0], [1, 1], [6, 6], [5, 5], [5, 6]], dtype=float)
    mesh = lighting.Mesh(p, np.tile([0.0, 0, 1], (6, 1)), [[0, 1, 2], [4, 3, 5]], uv)
    fine = lighting.subdivide(mesh, 0.3)
    on_diagonal = np.isclose(fine.positions[:, 0], fine.positions[:, 1], atol=0)
    side = fine.uvs[:, 0] >= 5  # vertices of the second triangle
    first = fine.positions[on_diagonal & ~side]
    second = fine.positions[on_diagonal & side]
    assert len(first) > 2
    np.testing.assert_array_equal(np.unique(first, axis=0), np.unique(second, axis=0))  # no crack
    assert position_edge_counts(fine).max() == 2  # interior edges shared, through the seam too
    assert lies_on(boundary_segments(fine), boundary_segments(mesh)).all()  # the only open edges: the square's
    assert distinct_corner_count(fine) == fine.vertex_count


@pytest.mark.parametrize("max_edge", [1.0, 0.3])
def test_default_scene_subdivides_without_cracks(max_edge):
    """The bundled room is open and has T-junctions of its own: every open edge after must lie on one before."""
    mesh = lighting.load_obj(ROOT / "assets" / "scene.obj")
    fine = lighting.subdivide(mesh, max_edge)
    assert edge_lengths(fine).max() <= max_edge
    assert lies_on(boundary_segments(fine), boundary_segments(mesh)).all()
    assert distinct_corner_count(fine) == fine.vertex_count
    np.testing.assert_allclose(fine.triangle_areas.sum(), mesh.triangle_areas.sum(), rtol=1e-12)
    assert fine.texture == mesh.texture


def test_far_from_the_origin_splits_the_same():
    near = lighting.subdivide(icosahedron(jitter=0.3), 0.2)
    offset = np.array([1e6, -2e6, 3e6])
    moved = icosahedron(jitter=0.3)
    moved = lighting.Mesh(moved.positions + offset, moved.normals, moved.triangles, moved.uvs)
    far = lighting.subdivide(moved, 0.2)
    np.testing.assert_array_equal(far.triangles, near.triangles)
    np.testing.assert_allclose(far.positions - offset, near.positions, atol=1e-9)


@pytest.mark.parametrize("scale", [2.0**1020, 2.0**-1000])
def test_extreme_scales_split_like_unit_scale(scale):
    """Scaling by a power of two is exact, so the splits must be the same, without overflow or underflow."""
    unit = icosahedron(jitter=0.3)
    scaled = lighting.Mesh(unit.positions * scale, unit.normals, unit.triangles, unit.uvs)
    near, far = lighting.subdivide(unit, 0.3), lighting.subdivide(scaled, 0.3 * scale)
    np.testing.assert_array_equal(far.triangles, near.triangles)
    np.testing.assert_array_equal(far.positions, near.positions * scale)


def test_nothing_to_split_returns_the_mesh():
    mesh = triangle_grid(2)
    assert lighting.subdivide(mesh, 2.0) is mesh


def test_degenerate_triangles_do_not_crash_or_make_nan():
    p = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 3, 0], [5, 5, 5]]
    n = [[0, 0, 1], [0, 0, 1], [0, 1, 0], [1, 0, 0], [0, 0, -1]]
    triangles = [[0, 1, 2], [0, 0, 3], [4, 4, 4], [3, 3, 0], [0, 2, 1]]  # collinear, repeated, a point
    mesh = lighting.Mesh(p, n, triangles)
    fine = lighting.subdivide(mesh, 0.3)
    assert np.isfinite(fine.positions).all() and np.isfinite(fine.normals).all()
    assert edge_lengths(fine).max() <= 0.3
    assert fine.triangle_areas.sum() == 0


@pytest.mark.parametrize("bad", [0, -1.0, math.nan, math.inf, "far", None])
def test_bad_max_edge_is_refused(bad):
    with pytest.raises(ValueError, match="max_edge"):
        lighting.subdivide(triangle_grid(1), bad)


def test_runaway_is_refused_before_work():
    big = triangle_grid(1, 1000.0)  # area 1e6: at max_edge 0.1 it needs over 2e8 triangles
    with pytest.raises(ValueError, match=f"limit of {SUBDIVIDE_MAX_TRIANGLES:,}"):
        lighting.subdivide(big, 0.1)


def test_runaway_on_zero_area_is_refused_by_count():
    """A long sliver has no area to bound it: the per-round count stops it."""
    sliver = lighting.Mesh([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    with pytest.raises(ValueError, match="limit of 1,000"):
        lighting.subdivide(sliver, 1e-3, max_triangles=1000)
    fine = lighting.subdivide(sliver, 0.05, max_triangles=10_000)
    assert edge_lengths(fine).max() <= 0.05


def test_an_icosahedron_scaled_to_the_top_of_the_float_range_splits_like_the_unit_one():
    unit = icosahedron()
    huge = lighting.Mesh(unit.positions * 1.5e308, unit.normals, unit.triangles, unit.uvs)
    near, far = lighting.subdivide(unit, 0.6), lighting.subdivide(huge, 0.6 * 1.5e308)
    np.testing.assert_array_equal(far.triangles, near.triangles)
    np.testing.assert_allclose(far.positions / 1.5e308, near.positions, rtol=0, atol=1e-15)
    assert np.isfinite(far.frame.areas).all() and np.isfinite(far.positions).all()


#: A triangle's shape: fat, a sliver (a corner near the opposite edge), a needle (two corners close), collinear.
shapes = st.tuples(
    st.tuples(*[st.floats(-1, 1)] * 3),
    st.tuples(*[st.floats(-1, 1)] * 3),
    st.tuples(*[st.floats(-1, 1)] * 3),
    st.sampled_from(["fat", "sliver", "needle", "collinear"]),
)


def shaped_triangle(shape, offset: float, size: float) -> lighting.Mesh:
    a, b, c, kind = (np.array(p) if isinstance(p, tuple) else p for p in shape)
    c = {"fat": c, "sliver": 0.3 * a + 0.7 * b + 1e-6 * c, "needle": a + 1e-4 * c, "collinear": 0.3 * a + 0.7 * b}[kind]
    return lighting.Mesh(offset + size * np.array([a, b, c]), [[0.0, 0.0, 1.0]] * 3, [[0, 1, 2]])


@settings(derandomize=True, database=None, deadline=None, max_examples=60)
@given(shapes, st.sampled_from([0.0, 1.0, 1e6, -1e12, 1e300]), st.floats(1.0, 1024.0))
def test_the_count_before_building_is_the_count_built(shape, offset, ratio):
    """The rounds replayed on edge lengths alone give the triangles the rounds on vertices make."""
    mesh = shaped_triangle(shape, offset, (abs(offset) or 1.0) * 1e-3)
    half = subdivide_module._half_lengths(mesh.positions, mesh.triangles, mesh.triangles[:, [1, 2, 0]])
    step = float(safe_norm(subdivide_module._rounding_steps(mesh.positions[mesh.triangles])).max())
    max_edge = 2 * float(half.max()) / ratio + 64 * step  # clear of lengths at the limit by more than rounding
    if max_edge == 0:
        return  # the corners coincide: nothing to split
    try:
        fine = lighting.subdivide(mesh, max_edge, max_triangles=200_000)
    except ValueError as refused:
        assert "float64 resolution" in str(refused) or "limit of 200,000" in str(refused)
        return
    counted = subdivide_module._count_triangles(half, max_edge / 2, 10**9)
    # equal but where an edge is within a rounding of max_edge (a median computed from lengths, not vertices)
    assert abs(counted - fine.triangle_count) <= max(2, fine.triangle_count / 50)
    assert edge_lengths(fine).max() <= max_edge * (1 + 1e-12)


def test_a_sliver_that_would_exceed_the_limit_is_refused_before_allocating():
    """No area bounds its pieces (about 4**k: most rounds split all three edges): the old per-round count built
    up to the limit (2 million triangles here, hundreds of MB) before refusing; the count from lengths refuses
    at once."""
    sliver = lighting.Mesh([[0, 0, 0], [1, 0, 0], [0.3, 1e-9, 0]], [[0, 0, 1]] * 3, [[0, 1, 2]])
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="limit of 2,000,000"):
            lighting.subdivide(sliver, 2e-4, max_triangles=2_000_000)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 1_000_000
    with pytest.raises(ValueError, match=re.escape("needs at least 20,971,520 triangles")):  # 5 * 4**12, counted
        lighting.subdivide(sliver, 2e-4, max_triangles=20_000_000)


@pytest.mark.parametrize(
    ("corners", "max_edge"),
    [
        ([[1.0, 0, 0], [np.nextafter(1.0, 2), 0, 0], [1.0, 2.3e-16, 0]], 1e-16),  # a midpoint rounds onto an end
        ([[1e6, 0, 0], [1e6 + 1e-9, 0, 0], [1e6, 1e-9, 0]], 5e-10),  # 1e-9 at 1e6 is 8 steps; half of it is not
        ([[0, 0, 0], [1e-300, 0, 0], [0, 5e-324, 0]], 1e-320),  # subnormal
    ],
)
def test_max_edge_below_the_float64_resolution_of_the_coordinates_is_refused_at_once(corners, max_edge):
    mesh = lighting.Mesh(corners, [[0, 0, 1]] * 3, [[0, 1, 2]])
    with pytest.raises(ValueError, match=r"max_edge: .* below the float64 resolution"):
        lighting.subdivide(mesh, max_edge, max_triangles=1000)  # the old rounds ran on until the count stopped them


@settings(derandomize=True, database=None, deadline=None, max_examples=60)
@given(shapes, st.sampled_from([1.0, -1e6, 1e12, 1e300, 2.0**-1000]), st.floats(8.01, 64.0))
def test_max_edge_just_above_the_resolution_ends_with_every_edge_under_it(shape, offset, steps):
    """Triangles a few hundred steps wide, split to just above 8 steps: no refusal and no endless rounds."""
    step = float(np.spacing(offset)) * math.sqrt(3)
    mesh = shaped_triangle(shape, offset, 256 * step)
    corners = mesh.positions[mesh.triangles]
    max_edge = steps * float(safe_norm(subdivide_module._rounding_steps(corners)).max())
    if not max_edge > 0:
        return  # the corners coincide: nothing to split
    fine = lighting.subdivide(mesh, max_edge, max_triangles=1_000_000)
    assert edge_lengths(fine).max() <= max_edge
