"""Per-tile shading frames: a small feature anywhere in a huge mesh lights as it does alone."""

from __future__ import annotations

import dataclasses
import gc
import weakref
from functools import cache

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lighting import Lighting, Mesh, PointLight, gouraud_error, load_obj, shade, subdivide
from lighting.geometry.tiles import MAX_TILES, RESOLUTION_BITS, mesh_tiles, partition
from lighting.shading.compiled import kernels
from lighting.shading.shade import ShadeStats, light_table, reaching_lights, shade_into
from tests.builders import DEFAULT_SCENE, icosahedron, point_mesh, triangle_grid
from tests.strategies import extreme_lights, extreme_vertices
from tests.test_engine import assert_engine_follows_shade, assert_same_colors, light_for

#: Where the feature sits: 0.9 of the huge mesh's half-size from its centre, where a float32
#: offset of the mesh's own frame steps by 0.06 (60 feature sizes).
OFFSET = np.array([9e5, 0.0, 0.0])
#: Two big triangles far apart make the mesh 2e6 wide; no light of the tests reaches them.
BIG = np.array([[-1e6, -1e6, 0], [-9e5, -1e6, 0], [-1e6, -9e5, 0], [1e6, 1e6, 0], [9e5, 1e6, 0], [1e6, 9e5, 0]])
AMBIENT = (0.05, 0.02, 0.0)


@cache
def feature_and_huge_mesh() -> tuple[Mesh, Mesh]:
    """A 1e-3 sphere (162 vertices) alone at the origin, and the same sphere at OFFSET inside a
    2e6-wide mesh (its positions shifted exactly: both are the same geometry)."""
    sphere = subdivide(icosahedron(), 0.3)
    there = sphere.positions * 5e-4 + OFFSET
    alone = Mesh(there - OFFSET, sphere.normals, sphere.triangles)  # exact: Sterbenz
    n = sphere.vertex_count
    huge = Mesh(
        np.vstack([there, BIG]),
        np.vstack([sphere.normals, np.tile([0.0, 0.0, 1.0], (6, 1))]),
        np.vstack([sphere.triangles, [[n, n + 1, n + 2], [n + 3, n + 4, n + 5]]]),
    )
    return alone, huge


def lights_at(distance: float, seed: int = 0) -> tuple[list[PointLight], list[PointLight]]:
    """Three lights `distance` from the feature's centre (radius twice that), placed around the
    feature alone and around it inside the huge mesh."""
    directions = np.random.default_rng(seed).normal(size=(3, 3))
    there = [d / np.linalg.norm(d) * distance + OFFSET for d in directions]
    colors = [(1.0, 0.8, 0.6), (0.3, 1.0, 0.2), (0.5, 0.5, 1.0)]
    alone = [PointLight(tuple(q - OFFSET), c, 2 * distance) for q, c in zip(there, colors, strict=True)]
    huge = [PointLight(tuple(q), c, 2 * distance) for q, c in zip(there, colors, strict=True)]
    return alone, huge


#: From lights on the feature's scale to beyond the huge mesh's float64 band (2**-8 of its half-size,
#: 4096 units), where its float32 offsets gave errors of 3e-6 to 5e-6 before the tiles.
DISTANCES = [1e-3, 0.1, 4.2e3, 3e4]


@pytest.mark.parametrize("distance", DISTANCES)
def test_a_small_feature_in_a_huge_mesh_shades_within_1e_6_of_the_feature_alone(distance):
    alone, huge = feature_and_huge_mesh()
    near, far = lights_at(distance)
    want = shade(alone, near, AMBIENT)
    assert float(want.max()) > 0.3  # lit, not just ambient
    got = shade(huge, far, AMBIENT)[: alone.vertex_count]
    assert float(np.abs(got - want).max()) <= 1e-6


@pytest.mark.parametrize("distance", DISTANCES)
def test_the_engine_lights_a_small_feature_in_a_huge_mesh_as_the_feature_alone(distance):
    alone, huge = feature_and_huge_mesh()
    near, far = lights_at(distance)
    engine = Lighting(huge)
    for frame in (far, far[:1], far[::-1]):  # new lights, two removed, reordered and re-added
        got = engine.update(frame, AMBIENT)[: alone.vertex_count]
        wanted = shade(alone, [near[far.index(light)] for light in frame], AMBIENT)
        assert float(np.abs(got - wanted).max()) <= 1e-6


@pytest.mark.parametrize("distance", DISTANCES)
def test_the_error_of_a_small_feature_in_a_huge_mesh_is_the_error_of_the_feature_alone(distance):
    alone, huge = feature_and_huge_mesh()
    near, far = lights_at(distance)
    want = gouraud_error(alone, near, AMBIENT, samples=6)
    got = gouraud_error(huge, far, AMBIENT, samples=6)
    assert want.max > 1e-3  # something to measure
    assert abs(got.max - want.max) <= 1e-6
    np.testing.assert_allclose(got.per_triangle[: alone.triangle_count], want.per_triangle, rtol=0, atol=1e-6)
    assert got.per_triangle[alone.triangle_count :].tolist() == [0.0, 0.0]  # out of reach


def test_the_feature_gets_a_tile_of_its_own_whose_box_is_its_own():
    alone, huge = feature_and_huge_mesh()
    tiles = mesh_tiles(huge)
    feature = [tile for tile in tiles if 0 in tile.vertices]
    assert len(feature) == 1 and sorted(feature[0].vertices.tolist()) == list(range(alone.vertex_count))
    np.testing.assert_array_equal(feature[0].mesh.bounds, alone.bounds + OFFSET)
    assert sorted(len(tile.vertices) for tile in tiles) == [3, 3, alone.vertex_count]  # one per big triangle
    assert feature[0].frame.scale == alone.frame.scale


@pytest.mark.parametrize(
    "mesh",
    [lambda: load_obj(DEFAULT_SCENE), lambda: triangle_grid(316), lambda: subdivide(icosahedron(), 0.05)],
    ids=["bundled scene", "100k-vertex grid", "subdivided icosahedron"],
)
def test_ordinary_meshes_are_one_tile_the_mesh_itself(mesh):
    mesh = mesh()
    tiles = mesh_tiles(mesh)
    assert len(tiles) == 1 and tiles[0].mesh is mesh and tiles[0].frame is mesh.frame


def test_a_one_tile_mesh_shades_bit_for_bit_as_one_kernel_call_on_its_frame():
    mesh = load_obj(DEFAULT_SCENE)
    lo, hi = mesh.bounds
    rng = np.random.default_rng(4)
    lights = [PointLight(tuple(rng.uniform(lo, hi)), tuple(rng.uniform(0, 1, 3)), 3.0) for _ in range(5)]
    frame = mesh.frame
    table = light_table(frame, reaching_lights(frame, lights, lo, hi, ShadeStats()))
    want = np.empty((mesh.vertex_count, 3), dtype=np.float32)
    columns = (frame.x, frame.y, frame.z, frame.nx, frame.ny, frame.nz, frame.local64)
    kernels.shade_serial(*columns, table, np.array(AMBIENT), want)
    np.testing.assert_array_equal(shade(mesh, lights, AMBIENT), want)


def chain_of_ever_smaller_triangles(count: int) -> Mesh:
    """Triangles of size 2**-k at 2**-k along x: every midpoint split peels off one triangle."""
    sizes = 2.0 ** -np.arange(count)
    corners = np.stack([sizes, 0 * sizes, 0 * sizes], axis=1)[:, None, :] + sizes[:, None, None] * np.array(
        [[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0]]
    )
    positions = corners.reshape(-1, 3)
    return Mesh(positions, np.tile([0.0, 0.0, 1.0], (len(positions), 1)), np.arange(len(positions)).reshape(-1, 3))


def scattered_tiny_triangles(count: int, spread: float, size: float, seed: int = 0) -> Mesh:
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-spread, spread, (count, 1, 3))
    positions = (centres + size * rng.uniform(-1, 1, (count, 3, 3))).reshape(-1, 3)
    return Mesh(positions, rng.normal(size=positions.shape), np.arange(len(positions)).reshape(-1, 3))


def coincident_points_and_one_tiny_triangle() -> Mesh:
    positions = [[1.0, 2.0, 3.0]] * 50 + [[0.0, 0.0, 0.0], [1e-12, 0, 0], [0, 1e-12, 0]]
    return Mesh(positions, [[0.0, 1.0, 0.0]] * 53, [[0, 1, 2], [50, 51, 52]])


def subnormal_triangles() -> Mesh:
    positions = [[0, 0, 0], [5e-324, 0, 0], [0, 1e-320, 0], [1e-300, 0, 0], [2e-300, 0, 0], [1e-300, 1e-300, 0]]
    return Mesh(positions, [[0.0, 0.0, 1.0]] * 6, [[0, 1, 2], [3, 4, 5]])


def spread_of_1e300() -> Mesh:
    positions = [[-1e300, 0, 0], [-1e300, 1e290, 0], [-1e300, 0, 1e290], [1e300, 0, 0], [1e300, 1, 0], [1e300, 0, 1]]
    return Mesh(positions, [[1.0, 0.0, 0.0]] * 6, [[0, 1, 2], [3, 4, 5]])


@pytest.mark.parametrize(
    "mesh",
    [
        lambda: chain_of_ever_smaller_triangles(1000),
        lambda: scattered_tiny_triangles(20_000, 1e6, 1e-9),
        coincident_points_and_one_tiny_triangle,
        subnormal_triangles,
        spread_of_1e300,
    ],
    ids=["chain of 1000 halving triangles", "20k scattered 1e-9 triangles", "duplicates", "subnormal", "1e300"],
)
def test_pathological_meshes_split_into_a_bounded_partition_and_shade_finite(mesh):
    mesh = mesh()
    tiles = mesh_tiles(mesh)
    assert 1 <= len(tiles) <= MAX_TILES
    assert sorted(np.concatenate([tile.vertices for tile in tiles]).tolist()) == list(range(mesh.vertex_count))
    lo, hi = mesh.bounds
    lights = [PointLight(tuple(lo / 2 + hi / 2), (1.0, 1.0, 1.0), float(np.max(hi / 2 - lo / 2)) * 4 or 1.0)]
    lights += [PointLight(tuple(mesh.positions[k]), (0.5, 0.5, 0.5), 1e-6) for k in (0, mesh.vertex_count - 1)]
    colors = shade(mesh, lights, AMBIENT)
    assert np.isfinite(colors).all()
    assert_same_colors(Lighting(mesh).update(lights, AMBIENT), colors)
    assert np.isfinite(gouraud_error(mesh, lights, AMBIENT, samples=2).rms)


def test_the_chain_splits_only_while_tiles_are_left_and_the_20k_triangles_stop_at_the_tile_bound():
    chain = mesh_tiles(chain_of_ever_smaller_triangles(1000))
    # a triangle with a corner at 2**-k: its box spans 2**-k.. and its own edges are 2**-k-1, so each
    # split peels one triangle until the budget or the subnormal floor stops it
    assert 60 <= len(chain) <= MAX_TILES
    assert len(mesh_tiles(scattered_tiny_triangles(20_000, 1e6, 1e-9))) == MAX_TILES


def test_every_tile_resolves_its_shortest_edge_when_the_bound_is_not_reached():
    _, huge = feature_and_huge_mesh()
    for tile in mesh_tiles(huge):
        lo, hi = tile.mesh.bounds
        edges = np.linalg.norm(huge.positions[huge.triangles] - np.roll(huge.positions[huge.triangles], 1, 1), axis=2)
        mine = np.isin(huge.triangles, tile.vertices)
        shortest = edges[mine[:, [0, 1, 2]] | mine[:, [1, 2, 0]]].min(initial=np.inf)
        assert float(np.max(hi - lo)) <= 2.0**RESOLUTION_BITS * shortest or len(tile.vertices) == 1


def test_partition_splits_at_the_midpoint_so_a_far_cluster_is_its_own_group():
    rng = np.random.default_rng(0)
    cloud = np.vstack([rng.uniform(0, 1, (100, 3)), 1e6 + rng.uniform(0, 1e-3, (5, 3))])
    finest = np.full(len(cloud), 1e-6)
    groups = partition(cloud, cloud, cloud, finest)
    assert any(sorted(g.tolist()) == list(range(100, 105)) for g in groups)


@st.composite
def tiled_edit_sequences(draw):
    """Random light edits on the huge mesh, lights placed around the feature or around the whole mesh."""
    alone, huge = feature_and_huge_mesh()
    around = draw(st.sampled_from([alone, huge]))
    shift = OFFSET if around is alone else 0.0

    def light():
        made = draw(light_for(around))
        return PointLight(tuple(np.array(made.position) + shift), made.color, made.radius, made.enabled)

    lights = [light() for _ in range(draw(st.integers(0, 4)))]
    frames = []
    for _ in range(draw(st.integers(1, 8))):
        op = draw(st.sampled_from(["add", "remove", "replace", "toggle", "reorder", "ambient"]))
        lights = list(lights)
        if op == "add" or not lights:
            lights.insert(draw(st.integers(0, len(lights))), light())
        elif op == "reorder":
            lights = draw(st.permutations(lights))
        elif op != "ambient":
            i = draw(st.integers(0, len(lights) - 1))
            if op == "remove":
                del lights[i]
            elif op == "toggle":
                old = lights[i]
                lights[i] = PointLight(old.position, old.color, old.radius, not old.enabled)
            else:
                lights[i] = light()
        frames.append((lights, draw(st.tuples(*[st.floats(0.0, 0.5)] * 3))))
    return huge, frames


@settings(max_examples=80, deadline=None)
@given(tiled_edit_sequences())
def test_the_engine_on_a_tiled_mesh_matches_shade_under_random_edits(case):
    assert_engine_follows_shade(*case)


def test_a_tiled_engine_counts_each_light_once_and_only_those_reaching_no_tile_as_out_of_reach():
    _, huge = feature_and_huge_mesh()
    _, far = lights_at(0.1)
    missing = PointLight((0.0, 5e5, 0.0), (1.0, 1.0, 1.0), 1.0)
    engine = Lighting(huge)
    engine.update([*far, missing], AMBIENT)
    assert engine.stats.lights == 4 and engine.stats.out_of_reach == 1 and engine.stats.disabled == 0
    engine.update([*far, missing], AMBIENT)  # nothing changed: nothing computed, the counts kept
    assert not engine.changed and engine.stats.vertices_visited == 0 and engine.stats.changed == 0
    assert engine.stats.lights == 4 and engine.stats.out_of_reach == 1
    stats = shade_into(huge, [*far, missing], AMBIENT, np.empty((huge.vertex_count, 3), np.float32))
    assert stats.lights == 4 and stats.out_of_reach == 1 and stats.evaluations == 3 * 162


def test_loose_vertices_impose_nothing_so_a_cloud_of_points_is_one_tile():
    rng = np.random.default_rng(1)
    cloud = point_mesh(rng.uniform(-1e6, 1e6, (1000, 3)) * np.array([1, 1e-12, 1]), rng.normal(size=(1000, 3)))
    assert len(mesh_tiles(cloud)) == 1


@st.composite
def extreme_meshes(draw) -> Mesh:
    """Loose vertices at extreme coordinates (tiny, huge, subnormal, far apart) joined by random triangles."""
    vertices = draw(extreme_vertices)
    corner = st.integers(0, len(vertices) - 1)
    triangles = draw(st.lists(st.tuples(corner, corner, corner), max_size=12))
    return Mesh([v for v, _ in vertices], [n for _, n in vertices], np.array(triangles, dtype=int).reshape(-1, 3))


@settings(max_examples=150, deadline=None)
@given(mesh=extreme_meshes(), lights=extreme_lights)
def test_extreme_meshes_split_into_a_partition_and_tiled_shading_engine_and_error_agree_and_stay_finite(mesh, lights):
    tiles = mesh_tiles(mesh)
    assert 1 <= len(tiles) <= MAX_TILES
    assert sorted(tiles.order.tolist()) == list(range(mesh.vertex_count))
    colors = shade(mesh, lights)
    assert np.isfinite(colors).all()
    assert_same_colors(Lighting(mesh).update(lights), colors)
    error = gouraud_error(mesh, lights, samples=2)
    assert np.isfinite(error.rms) and np.isfinite(error.per_triangle).all()


@pytest.mark.parametrize("kind", ["one tile", "several tiles"])
def test_a_dropped_mesh_is_freed_with_its_tiles(kind):
    alone, huge = feature_and_huge_mesh()
    source = alone if kind == "one tile" else huge
    mesh = Mesh(source.positions, source.normals, source.triangles)
    _, far = lights_at(0.1)
    shade(mesh, far), Lighting(mesh).update(far), gouraud_error(mesh, far, samples=2)
    assert len(mesh_tiles(mesh)) == (1 if kind == "one tile" else 3)
    gone = weakref.ref(mesh)
    del mesh
    gc.collect()
    assert gone() is None


def test_many_lights_moving_around_a_feature_of_a_huge_mesh_go_clustered_in_its_tile_as_shade():
    """80 small lights around the feature, all moving every frame, some onto its vertices: its tile's
    engine takes the clustered path, and the colors are shade's, frame after frame."""
    alone, huge = feature_and_huge_mesh()
    rng = np.random.default_rng(2)
    n = alone.vertex_count
    lights = [
        PointLight(tuple(huge.positions[int(rng.integers(n))] * (1 + 1e-12)), tuple(rng.uniform(0, 2, 3)), 4e-4)
        for _ in range(80)
    ]
    frames = []
    for step in range(4):
        lights = [dataclasses.replace(li, position=tuple(np.add(li.position, rng.normal(0, 5e-5, 3)))) for li in lights]
        lights[step] = dataclasses.replace(lights[step], position=tuple(huge.positions[step]))  # on a vertex
        frames.append((lights, AMBIENT))
    assert_engine_follows_shade(huge, frames)
    engine = Lighting(huge)
    for frame_lights, ambient in frames:
        engine.update(frame_lights, ambient)
    assert any(tile._entries is None for tile in engine.engine.engines)  # clustered: no entries kept
