"""Numerical extremes as properties: random meshes and lights through subdivide, shade and gouraud_error.

test_shade.py covers shade alone on point clouds; here the meshes have triangles (degenerate ones
included: zero area, repeated and collinear corners) at every scale (1e-20, 1, 1e20, 1e300, and
features of 0.01 at 1e6), the lights sit on vertices, far away, with radii of 1e-30 and 1e30 and
colors up to MAX_COLOR, and the whole pipeline runs: OBJ text -> load_obj -> subdivide -> shade ->
gouraud_error. Nothing may crash, warn of an overflow or invalid value, or make a NaN or inf.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lighting
from lighting import MAX_COLOR, PointLight
from lighting.geometry.subdivide import _rounding_steps
from lighting.mesh import safe_norm

PROPS = settings(derandomize=True, database=None, deadline=None, suppress_health_check=[HealthCheck.too_slow])
EPS32 = 2.0**-24


def assert_valid_mesh(mesh: lighting.Mesh) -> None:
    """The invariants every Mesh that comes out of the core must hold."""
    assert isinstance(mesh, lighting.Mesh)
    v, t = mesh.vertex_count, mesh.triangle_count
    assert v > 0 and t > 0
    assert mesh.positions.shape == (v, 3) and mesh.normals.shape == (v, 3) and mesh.triangles.shape == (t, 3)
    assert np.isfinite(mesh.positions).all() and np.isfinite(mesh.normals).all()
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, rtol=0, atol=1e-12)
    assert mesh.triangles.dtype.kind == "i"
    assert mesh.triangles.min() >= 0 and mesh.triangles.max() < v
    if mesh.uvs is not None:
        assert mesh.uvs.shape == (v, 2) and np.isfinite(mesh.uvs).all()


@pytest.fixture(autouse=True)
def numpy_warnings_fail():
    """An overflow or invalid-value warning on the way means an inf or NaN was made somewhere."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        yield


# --- random scenes ---------------------------------------------------------------------------------

#: (feature size, offset): where the mesh sits and how big its features are.
FRAMES = [(1.0, 0.0), (1e-20, 0.0), (1e20, 0.0), (1e300, 0.0), (0.01, 1e6), (1e-3, -1e12)]
unit = st.floats(-1, 1)
direction = st.tuples(unit, unit, unit).filter(lambda n: np.linalg.norm(n) > 1e-3)


@st.composite
def meshes(draw) -> lighting.Mesh:
    """A few triangles over a few vertices, with degenerate ones mixed in: repeated corners,
    collinear corners (a vertex at the midpoint of two others), duplicated vertices."""
    size, offset = draw(st.sampled_from(FRAMES))
    n = draw(st.integers(3, 8))
    points = np.array(draw(st.lists(st.tuples(unit, unit, unit), min_size=n, max_size=n)))
    a, b = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
    points = np.vstack([points, points[a] / 2 + points[b] / 2, points[a]])  # collinear, duplicate
    positions = offset + size * points
    normals = np.array(draw(st.lists(direction, min_size=n + 2, max_size=n + 2)))
    corner = st.integers(0, n + 1)
    triangles = draw(st.lists(st.tuples(corner, corner, corner), min_size=1, max_size=10))
    triangles += [(a, b, n), (a, a, b), (n + 1, a, b)]  # collinear, repeated, coincident corners
    used, triangles = np.unique(np.array(triangles), return_inverse=True)  # every vertex in a triangle
    return lighting.Mesh(positions[used], normals[used], triangles.reshape(-1, 3))


def extent(mesh: lighting.Mesh) -> float:
    """The mesh's size, or its feature size when all its vertices coincide."""
    lo, hi = mesh.bounds
    return float(np.max(hi / 2 - lo / 2)) * 2 or float(np.max(np.abs(lo))) * 1e-6 or 1.0


@st.composite
def lights_for(draw, mesh: lighting.Mesh, max_size: int = 5) -> list[PointLight]:
    """Lights exactly on a vertex, near the mesh, just off a vertex or very far, radii from 1e-30 to 1e30."""
    size, centre = extent(mesh), mesh.bounds.mean(axis=0)
    lights = []
    for _ in range(draw(st.integers(1, max_size))):
        where = draw(st.sampled_from(["vertex", "near", "off vertex", "far"]))
        vertex = mesh.positions[draw(st.integers(0, mesh.vertex_count - 1))]
        offset = np.array(draw(st.tuples(unit, unit, unit)))
        position = {
            "vertex": vertex,
            "near": centre + 2 * size * offset,
            "off vertex": vertex + 1e-9 * size * offset,
            "far": centre + min(1e8 * size, 1e307) * offset,  # past the far-path threshold (2**24 sizes)
        }[where]
        radius = draw(st.one_of(st.floats(0.05, 4).map(lambda f: f * size), st.sampled_from([1e-30, 1e30])))
        color = draw(st.tuples(*[st.one_of(st.floats(0, 4), st.sampled_from([0.0, MAX_COLOR]))] * 3))
        enabled = draw(st.booleans()) or where == "vertex"
        lights.append(PointLight(tuple(position), color, radius, enabled))
    return lights


ambient = st.tuples(*[st.floats(0, 1)] * 3)


def light_parts(mesh: lighting.Mesh, lights: list[PointLight], ambient) -> np.ndarray:
    """shade of the whole scene checked against its parts: each light alone lies in [0, its color],
    lights sitting on a vertex give it their full color, and the total is ambient plus the parts
    up to float32 rounding of the running sum. Returns the total."""
    total = lighting.shade(mesh, lights, ambient)
    assert total.dtype == np.float32 and np.isfinite(total).all()
    parts = np.zeros(total.shape)
    for light in lights:
        part = lighting.shade(mesh, [light]).astype(np.float64)
        color = np.float32(light.color).astype(np.float64)
        assert np.isfinite(part).all() and (part >= 0).all() and (part <= color).all()
        on = (mesh.positions == light.position).all(axis=1)
        if light.enabled:
            np.testing.assert_array_equal(part[on], np.broadcast_to(color, part[on].shape))
        else:
            assert not part.any()
        parts += part
    expected = np.float32(ambient).astype(np.float64) + parts
    bound = (len(lights) + 1) * 2 * EPS32 * expected
    assert (np.abs(total - expected) <= bound).all()
    return total


def longest_edge(mesh: lighting.Mesh) -> float:
    """In world units, computed in the frame's units so that it never overflows."""
    p, t = mesh.frame.local64, mesh.triangles
    return float(np.linalg.norm(p[t[:, [1, 2, 0]]] - p[t], axis=2).max()) * mesh.frame.scale


def assert_sane_error(err, mesh: lighting.Mesh) -> None:
    assert np.isfinite([err.rms, err.max]).all() and np.isfinite(err.per_triangle).all()
    assert 0 <= err.rms <= err.max * (1 + 1e-9) + 1e-12 and err.max <= 1
    assert (err.per_triangle >= 0).all() and (err.per_triangle <= err.max * (1 + 1e-9) + 1e-12).all()
    assert err.sampled + err.out_of_reach + err.zero_area == mesh.triangle_count
    assert not err.per_triangle[mesh.frame.areas == 0].any()


@PROPS
@given(st.data())
def test_subdivide_keeps_vertices_and_area_and_bounds_edges(data):
    mesh = data.draw(meshes())
    max_edge = extent(mesh) * data.draw(st.floats(0.2, 2))
    corners = mesh.positions[mesh.triangles]
    steps = safe_norm(_rounding_steps(corners))  # how far a new vertex may be off the exact midpoint
    try:
        fine = lighting.subdivide(mesh, max_edge)
    except ValueError as refused:  # only where a midpoint is not resolved: a feature of 1e-3 at 1e12
        assert "float64 resolution" in str(refused) and max_edge <= 8 * steps.max()
        return
    assert_valid_mesh(fine)
    assert longest_edge(fine) <= max_edge * (1 + 1e-9)
    v = mesh.vertex_count
    np.testing.assert_array_equal(fine.positions[:v], mesh.positions)
    np.testing.assert_array_equal(fine.bounds, mesh.bounds)  # new vertices are midpoints: same frame
    # the pieces cover the triangle up to the rounding of their new vertices, which may give a collinear
    # triangle's pieces an area of a step times their length, in each of the few rounds (max_edge >= extent / 5);
    # all in the coarse mesh's area unit 2**area_exponent (frame.areas; scale**2 if it has none), which never overflows
    unit = mesh.frame.area_exponent if mesh.frame.areas.any() else 2 * mesh.frame.scale_exponent
    lengths = safe_norm(corners[:, [1, 2, 0]] / 2 - corners / 2) * 2
    atol = 16 * float(np.ldexp(steps, -(unit // 2)) @ np.ldexp(lengths.sum(axis=1), unit // 2 - unit))
    fine_sum = np.ldexp(fine.frame.areas.sum(), fine.frame.area_exponent - unit)
    np.testing.assert_allclose(fine_sum, mesh.frame.areas.sum(), rtol=1e-12, atol=atol)


@PROPS
@given(st.data())
def test_shade_and_error_of_random_scenes_are_finite_and_bounded(data):
    mesh = data.draw(meshes())
    lights, amb = data.draw(lights_for(mesh)), data.draw(ambient)
    light_parts(mesh, lights, amb)
    assert_sane_error(lighting.gouraud_error(mesh, lights, amb, samples=data.draw(st.integers(1, 4))), mesh)


def obj_text(mesh: lighting.Mesh) -> str:
    """The mesh as OBJ, one v and one vn per vertex, numbers in round-trip form."""
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in mesh.positions.tolist()]
    lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in mesh.normals.tolist()]
    lines += ["f " + " ".join(f"{i + 1}//{i + 1}" for i in t) for t in mesh.triangles.tolist()]
    return "\n".join(lines) + "\n"


@settings(PROPS, max_examples=60)
@given(st.data())
def test_pipeline_load_subdivide_shade_error(tmp_path_factory, data):
    mesh = data.draw(meshes())
    path = Path(tmp_path_factory.mktemp("pipeline")) / "m.obj"
    path.write_text(obj_text(mesh))
    loaded = lighting.load_obj(path)
    assert_valid_mesh(loaded)
    np.testing.assert_array_equal(loaded.positions, mesh.positions)  # every vertex used: same order
    np.testing.assert_array_equal(loaded.triangles, mesh.triangles)
    np.testing.assert_allclose(loaded.normals, mesh.normals, rtol=0, atol=1e-15)

    lights, amb = data.draw(lights_for(loaded)), data.draw(ambient)
    coarse = light_parts(loaded, lights, amb)
    try:
        fine = lighting.subdivide(loaded, extent(loaded) * data.draw(st.floats(0.25, 1)))
    except ValueError as refused:  # features of 1e-3 at 1e12 are a few float64 steps: not split finer
        assert "float64 resolution" in str(refused)
        fine = loaded
    assert_valid_mesh(fine)
    colors = light_parts(fine, lights, amb)
    # the original vertices keep their place, frame and normal: they light the same
    np.testing.assert_allclose(colors[: loaded.vertex_count], coarse, rtol=1e-6, atol=1e-6 * (1 + coarse.max()))
    for m in (loaded, fine):
        assert_sane_error(lighting.gouraud_error(m, lights, amb, samples=2), m)


# --- thousands of lights, and meshes made only of degenerate triangles -------------------------------


@pytest.mark.parametrize(("size", "offset"), [(1.0, 0.0), (0.01, 1e6), (1e20, 0.0)])
def test_thousands_of_lights_on_a_subdivided_mesh(size, offset):
    rng = np.random.default_rng(11)
    positions = offset + size * rng.uniform(-1, 1, (40, 3))
    normals = rng.normal(size=(40, 3))
    mesh = lighting.subdivide(lighting.Mesh(positions, normals, rng.integers(0, 40, (30, 3))), 0.5 * size)
    lights = [
        PointLight(
            tuple(offset + size * rng.uniform(-1.2, 1.2, 3)),
            tuple(rng.choice([0.0, 0.3, 2.0, MAX_COLOR], 3)),
            float(size * rng.uniform(0.1, 3)),
        )
        for _ in range(2000)
    ]
    lights += [
        PointLight(tuple(p), (MAX_COLOR, 1.0, 0.0), r) for p, r in zip(positions[:20], [1e-30, 1e30] * 10, strict=True)
    ]
    total = light_parts(mesh, lights, (0.1, 0.2, 0.3))
    assert total.max() > 1e6  # far above 1, unclamped and finite
    assert_sane_error(lighting.gouraud_error(mesh, lights, (0.1, 0.2, 0.3), samples=3), mesh)


def test_a_mesh_of_degenerate_triangles_only():
    """Collinear, repeated and coincident corners, a sliver 1e-300 thick: no area anywhere (or all but none)."""
    p = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1e-300, 0], [5, 5, 5], [5, 5, 5]]
    n = [[0, 0, 1], [0, 1, 0], [0, 0, -1], [1, 0, 0], [0, 1, 0], [0, -1, 0]]
    t = [[0, 1, 2], [0, 0, 2], [4, 4, 4], [4, 5, 4], [0, 2, 3], [2, 1, 0]]
    mesh = lighting.Mesh(p, n, t)
    lights = [
        PointLight((1, 0, 0), (1, 2, 3), 1e-30),  # on a collinear vertex
        PointLight((5, 5, 5), (MAX_COLOR, 0, 1), 1e30),  # on two coincident vertices
        PointLight((1, 1, 0), (1, 1, 1), 2.5),
    ]
    for m in (mesh, lighting.subdivide(mesh, 0.3)):
        assert_valid_mesh(m)
        light_parts(m, lights, (0.05, 0.05, 0.05))
        err = lighting.gouraud_error(m, lights, (0.05, 0.05, 0.05), samples=4)
        assert_sane_error(err, m)
        assert err.zero_area + err.sampled + err.out_of_reach == m.triangle_count
        thin = m.frame.areas > 0  # only the sliver has an area (1e-300: positive in float64)
        assert err.zero_area == m.triangle_count - thin.sum()
