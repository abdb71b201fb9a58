"""lighting.AdaptiveTessellation: conforming, within the error target, coarsening back, still at rest."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lighting
from lighting import AdaptiveTessellation, PointLight, gouraud_error
from lighting.geometry.tiles import mesh_tiles
from tests.builders import DEFAULT_SCENE, floor_mesh, triangle_grid

AMBIENT = (0.1, 0.1, 0.1)
#: Three small torches over a floor of 8 big triangles (10 x 10): the issue's first scene.
TORCHES = [
    PointLight((1.3, 0.4, -2.1), (1.0, 0.8, 0.6), 1.0),
    PointLight((-2.2, 0.3, 2.4), (0.5, 0.6, 1.0), 0.7),
    PointLight((3.1, 0.5, 3.3), (0.9, 0.9, 0.9), 0.9),
]
#: Four lights of radius 1.0 in the bundled room: over the floor, by a wall, under the ceiling.
ROOM_LIGHTS = [
    PointLight((-2.0, 0.4, 1.5), (1.0, 0.8, 0.6), 1.0),
    PointLight((2.5, 0.5, -1.0), (0.6, 0.7, 1.0), 1.0),
    PointLight((-4.6, 1.5, -2.0), (1.0, 1.0, 1.0), 1.0),
    PointLight((0.5, 3.6, 0.5), (1.0, 0.9, 0.7), 1.0),
]


def big_floor(uvs: bool = False) -> lighting.Mesh:
    return floor_mesh(cells=2, size=10.0, uvs=uvs)


def welded_edges(mesh: lighting.Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The mesh welded by position: (unique positions, edges as sorted welded pairs (E, 2), how many
    triangles use each edge)."""
    unique, welded = np.unique(mesh.positions, axis=0, return_inverse=True)
    t = welded.ravel()[mesh.triangles]
    edges = np.sort(np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]]), axis=1)
    edges, uses = np.unique(edges, axis=0, return_counts=True)
    return unique, edges, uses


def assert_conforming(result: lighting.Mesh, authored: lighting.Mesh) -> None:
    """No edge of the result is used by more triangles than the authored mesh allows (two), and every
    edge used once lies on an edge used once in the authored mesh: no new vertex hangs."""
    points, edges, uses = welded_edges(result)
    assert uses.max() <= 2
    border = edges[uses == 1]
    a_points, a_edges, a_uses = welded_edges(authored)
    a_border = a_edges[a_uses == 1]
    a0, a1 = a_points[a_border[:, 0]], a_points[a_border[:, 1]]  # (B, 3)
    span = a1 - a0
    length2 = np.sum(span * span, axis=1)
    scale = float(np.abs(authored.positions).max()) + 1.0
    for p, q in zip(points[border[:, 0]], points[border[:, 1]], strict=True):
        on = np.ones(len(a0), dtype=bool)
        for point in (p, q):
            t = np.sum((point - a0) * span, axis=1) / length2
            closest = a0 + t[:, None] * span
            on &= (t >= -1e-9) & (t <= 1 + 1e-9) & (np.linalg.norm(point - closest, axis=1) <= 1e-9 * scale)
        assert on.any(), f"the border edge {p} - {q} lies on no authored border edge: a hanging vertex"


def test_the_floor_under_small_torches_conforms_and_meets_the_target_with_far_fewer_triangles_than_uniform():
    floor = big_floor()
    tess = AdaptiveTessellation(floor, max_error=0.04)
    result = tess.update(TORCHES, AMBIENT)
    assert tess.stats.reached
    assert gouraud_error(result, TORCHES, AMBIENT, samples=16).max <= 0.04
    assert gouraud_error(floor, TORCHES, AMBIENT, samples=16).max > 0.3  # the authored floor misses the pools
    assert_conforming(result, floor)
    assert result.triangle_count < 2_000  # uniform needs 131,072 for this max error
    assert tess.stats.triangles == result.triangle_count and tess.stats.splits > 0


def test_the_bundled_room_with_its_t_junctions_conforms_under_four_small_lights():
    room = lighting.load_obj(DEFAULT_SCENE)
    lights = ROOM_LIGHTS
    assert gouraud_error(room, lights, AMBIENT, samples=16).max > 0.3  # the pools are missing as authored
    tess = AdaptiveTessellation(room, max_error=0.04)
    result = tess.update(lights, AMBIENT)
    assert_conforming(result, room)
    assert tess.stats.reached and result.triangle_count < 2 * room.triangle_count
    assert gouraud_error(result, lights, AMBIENT, samples=16).max <= 0.04


def _scene(draw) -> tuple[lighting.Mesh, list[PointLight]]:
    cells = draw(st.integers(1, 3))
    size = draw(st.floats(2.0, 20.0))
    mesh = floor_mesh(cells=cells, size=size)
    if draw(st.booleans()):  # tilted and shifted: a plane in general position
        angle = draw(st.floats(-1.2, 1.2))
        c, s = np.cos(angle), np.sin(angle)
        turn = np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
        shift = np.array(draw(st.tuples(*[st.floats(-50, 50)] * 3)))
        mesh = lighting.Mesh(mesh.positions @ turn.T + shift, mesh.normals @ turn.T, mesh.triangles)
    lights = []
    for _ in range(draw(st.integers(1, 3))):
        k = draw(st.integers(0, mesh.vertex_count - 1))
        offset = np.array(draw(st.tuples(*[st.floats(-0.3 * size, 0.3 * size)] * 3)))
        # above the plane: a light in it lights only a vertex exactly under it (the spike of d = 0, tested apart)
        position = mesh.positions[k] + offset + mesh.normals[k] * draw(st.floats(1e-3 * size, 0.2 * size))
        radius = draw(st.floats(0.02, 0.5)) * size
        color = draw(st.tuples(*[st.floats(0.0, 2.0)] * 3))
        lights.append(PointLight(tuple(position), color, radius))
    return mesh, lights


scenes = st.composite(_scene)()


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes, st.sampled_from([0.02, 0.04, 0.1]))
def test_random_big_faced_scenes_meet_the_max_error_of_the_metric_whenever_the_budget_allows(scene, max_error):
    mesh, lights = scene
    tess = AdaptiveTessellation(mesh, max_error=max_error)
    result = tess.update(lights, AMBIENT)
    assert tess.stats.reached  # the default budget (200k) allows these small scenes
    assert gouraud_error(result, lights, AMBIENT, samples=16).max <= max_error
    assert_conforming(result, mesh)


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 2), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6)), min_size=1, max_size=6))
def test_after_random_moves_the_mesh_still_conforms_and_meets_the_target(moves):
    floor = big_floor()
    tess = AdaptiveTessellation(floor, max_error=0.04)
    lights = list(TORCHES)
    tess.update(lights, AMBIENT)
    for which, dx, dz in moves:
        x, y, z = lights[which].position
        lights[which] = dataclasses.replace(lights[which], position=(x + dx, y, z + dz))
        result = tess.update(lights, AMBIENT)
        assert tess.stats.reached
        assert gouraud_error(result, lights, AMBIENT, samples=16).max <= 0.04
    assert_conforming(result, floor)


def test_with_every_light_off_or_away_the_mesh_coarsens_to_exactly_the_authored_mesh():
    floor = big_floor(uvs=True)
    tess = AdaptiveTessellation(floor, max_error=0.04)
    assert tess.update(TORCHES, AMBIENT).triangle_count > floor.triangle_count
    assert tess.update([dataclasses.replace(light, enabled=False) for light in TORCHES], AMBIENT) is floor
    tess.update(TORCHES, AMBIENT)
    away = [dataclasses.replace(light, position=(100.0, 50.0, 100.0)) for light in TORCHES]
    result = tess.update(away, AMBIENT)
    for name in ("positions", "normals", "triangles", "uvs"):
        assert np.array_equal(getattr(result, name), getattr(floor, name))
    assert tess.stats.merges > 0 and tess.stats.triangles == floor.triangle_count


def test_the_same_lights_twice_in_a_row_give_the_identical_mesh():
    tess = AdaptiveTessellation(big_floor(), max_error=0.04)
    moved = [dataclasses.replace(TORCHES[0], position=(1.5, 0.4, -2.0)), *TORCHES[1:]]
    for lights in (TORCHES, moved):
        first = tess.update(lights, AMBIENT)
        again = tess.update([dataclasses.replace(light) for light in lights], AMBIENT)  # equal, not the same objects
        assert np.array_equal(first.positions, again.positions) and np.array_equal(first.triangles, again.triangles)
        assert tess.stats.splits == 0 and tess.stats.merges == 0


def test_a_light_at_rest_after_a_move_splits_and_merges_nothing_more():
    """Hysteresis: after the update that follows a move, the mesh is a fixed point of the rules."""
    tess = AdaptiveTessellation(big_floor(), max_error=0.04)
    tess.update(TORCHES, AMBIENT)
    lights = [dataclasses.replace(TORCHES[0], position=(1.0, 0.4, -1.0)), *TORCHES[1:]]
    settled = tess.update(lights, AMBIENT)
    tess._lights, tess._ambient = None, None  # forget the last lights: the next update revisits every triangle
    again = tess.update(lights, AMBIENT)
    assert tess.stats.splits == 0 and tess.stats.merges == 0
    assert np.array_equal(settled.triangles, again.triangles)


def test_new_vertices_lie_on_the_authored_triangles_with_unit_normals_and_linear_uvs():
    grid = triangle_grid(3, h=3.0, z=0.5)  # uv an affine function of position, texture kept
    lights = [PointLight((4.1, 3.3, 0.8), (1.0, 1.0, 1.0), 1.2)]
    result = AdaptiveTessellation(grid, max_error=0.02).update(lights, AMBIENT)
    assert result.vertex_count > grid.vertex_count
    assert np.array_equal(result.positions[: grid.vertex_count], grid.positions)  # authored vertices kept as they are
    assert np.array_equal(result.uvs[: grid.vertex_count], grid.uvs)
    assert np.allclose(result.positions[:, 2], 0.5, atol=0, rtol=0)
    assert np.allclose(np.linalg.norm(result.normals, axis=1), 1.0, atol=1e-15)
    x, y = result.positions[:, 0], result.positions[:, 1]
    assert np.allclose(result.uvs, np.stack([0.25 * x - 0.5 * y + 1, 0.75 * y + 0.1 * x], 1), atol=1e-12)
    assert result.texture == grid.texture


def test_a_curved_surface_gets_the_normalised_mean_normal_at_the_midpoint_of_each_authored_edge_it_splits():
    from tests.builders import icosahedron

    ball = icosahedron()
    lights = [PointLight((0.0, 1.2, 0.0), (1.0, 1.0, 1.0), 0.8)]
    result = AdaptiveTessellation(ball, max_error=0.02).update(lights, AMBIENT)
    t = ball.triangles
    a, b = t.ravel(), t[:, [1, 2, 0]].ravel()
    expected = {
        tuple(ball.positions[i] / 2 + ball.positions[j] / 2): (ball.normals[i] + ball.normals[j])
        / np.linalg.norm(ball.normals[i] + ball.normals[j])
        for i, j in zip(a, b, strict=True)
    }
    matched = 0
    for p, n in zip(result.positions[ball.vertex_count :], result.normals[ball.vertex_count :], strict=True):
        if tuple(p) in expected:
            matched += 1
            assert np.allclose(n, expected[tuple(p)], rtol=0, atol=1e-15)
    assert matched >= 3  # the pool's first splits are of authored edges
    assert np.allclose(np.linalg.norm(result.normals, axis=1), 1.0, rtol=0, atol=1e-15)


def test_a_tight_budget_is_kept_refines_the_worst_first_and_says_the_target_was_not_reached():
    floor = big_floor()
    bright, dim = PointLight((1.3, 0.4, -2.1), (2.0, 2.0, 2.0), 1.0), PointLight((-2.2, 0.3, 2.4), (0.1, 0.1, 0.1), 0.7)
    tess = AdaptiveTessellation(floor, max_error=0.01, budget=120)
    result = tess.update([bright, dim], AMBIENT)
    assert result.triangle_count <= 120
    assert not tess.stats.reached
    near = lambda light: np.linalg.norm(result.positions - light.position, axis=1) < light.radius  # noqa: E731
    assert near(bright).sum() > 3 * max(1, near(dim).sum())  # the bright pool's error went first
    unbounded = AdaptiveTessellation(floor, max_error=0.01)
    unbounded.update([bright, dim], AMBIENT)
    assert unbounded.stats.reached and unbounded.stats.triangles > 120


def test_a_small_move_revisits_only_the_triangles_near_the_moved_light():
    tess = AdaptiveTessellation(big_floor(), max_error=0.04)
    before = tess.update(TORCHES, AMBIENT)
    moved = [dataclasses.replace(TORCHES[0], position=(1.32, 0.4, -2.1)), *TORCHES[1:]]
    after = tess.update(moved, AMBIENT)
    assert 0 < tess.stats.revisited < before.triangle_count / 2
    for light in TORCHES[1:]:  # the other pools untouched
        pool = lambda mesh: mesh.positions[np.linalg.norm(mesh.positions - light.position, axis=1) < light.radius]  # noqa: B023, E731
        assert np.array_equal(np.unique(pool(before), axis=0), np.unique(pool(after), axis=0))


@pytest.mark.parametrize("spot", [(0.0, 0.3, 0.0), (2.5, 0.3, -2.5), (0.0, 0.3, 2.5)])
def test_a_light_just_over_a_vertex_or_an_edge_is_refined_around_and_meets_the_target(spot):
    floor = big_floor()  # (0, 0) is its centre vertex, (2.5, -2.5) a diagonal's midpoint, (0, 2.5) a shared edge's
    lights = [PointLight(spot, (1.0, 1.0, 1.0), 1.0)]
    tess = AdaptiveTessellation(floor, max_error=0.04)
    result = tess.update(lights, AMBIENT)
    assert tess.stats.reached
    assert gouraud_error(result, lights, AMBIENT, samples=16).max <= 0.04
    assert_conforming(result, floor)


def test_a_light_exactly_on_a_vertex_of_a_flat_floor_ends_refining_and_says_its_spike_is_out_of_reach():
    """Exactly on a vertex, the light gives that vertex its full color (the formula's choice at d = 0)
    while every other point of the plane sees it edge-on (n.L = 0): a spike no refinement removes.
    The refinement ends, bounded, reports the target as not reached, and meets it everywhere else."""
    floor = big_floor()
    lights = [PointLight((0.0, 0.0, 0.0), (1.0, 1.0, 1.0), 1.0)]
    tess = AdaptiveTessellation(floor, max_error=0.04)
    result = tess.update(lights, AMBIENT)
    assert not tess.stats.reached and tess.stats.worst > 0.5
    assert result.triangle_count < 2_000
    assert np.isfinite(lighting.shade(result, lights, AMBIENT)).all()
    on = np.flatnonzero(np.all(result.positions == 0.0, axis=1))
    elsewhere = result.triangles[~np.isin(result.triangles, on).any(axis=1)]
    rest = lighting.Mesh(result.positions, result.normals, elsewhere)
    assert gouraud_error(rest, lights, AMBIENT, samples=16).max <= 0.04
    assert_conforming(result, floor)


def test_a_light_of_radius_a_millionth_of_the_face_inside_it_is_resolved_without_running_away():
    floor = big_floor()
    light = PointLight((1.234567, 2e-6, -0.76543), (1.0, 1.0, 1.0), 1e-5)  # the faces are 5 to 7 wide
    tess = AdaptiveTessellation(floor, max_error=0.04)
    result = tess.update([light], AMBIENT)
    assert tess.stats.reached and result.triangle_count < 2_000
    near = np.linalg.norm(result.positions - light.position, axis=1)
    assert near.min() < 1e-5  # vertices reach into the pool that all corners of the face miss
    assert gouraud_error(result, [light], AMBIENT, samples=16).max <= 0.04
    assert_conforming(result, floor)


def test_a_scene_a_million_units_from_the_origin_refines_as_at_the_origin():
    shift = np.array([1e6, -1e6, 1e6])
    floor = big_floor()
    far = lighting.Mesh(floor.positions + shift, floor.normals, floor.triangles)
    there = [dataclasses.replace(light, position=tuple(np.array(light.position) + shift)) for light in TORCHES]
    here_tess, far_tess = AdaptiveTessellation(floor), AdaptiveTessellation(far)
    here_result, far_result = here_tess.update(TORCHES, AMBIENT), far_tess.update(there, AMBIENT)
    assert far_tess.stats.reached
    assert gouraud_error(far_result, there, AMBIENT, samples=16).max <= 0.04
    assert abs(far_result.triangle_count - here_result.triangle_count) <= 0.1 * here_result.triangle_count
    assert_conforming(far_result, far)


def test_a_mesh_of_several_tiles_is_refined_in_the_frames_of_its_tiles_and_meets_the_target():
    small = floor_mesh(cells=2, size=1e-3)
    big = np.array([[-1e6, 0, -1e6], [-1e6, 0, -9e5], [-9e5, 0, -1e6], [1e6, 0, 1e6], [9e5, 0, 1e6], [1e6, 0, 9e5]])
    n = small.vertex_count
    mesh = lighting.Mesh(
        np.vstack([small.positions, big]),
        np.vstack([small.normals, np.tile([0.0, 1.0, 0.0], (6, 1))]),
        np.vstack([small.triangles, [[n, n + 1, n + 2], [n + 3, n + 4, n + 5]]]),
    )
    assert len(mesh_tiles(mesh)) > 1
    lights = [PointLight((1e-4, 2e-5, -2e-4), (1.0, 0.9, 0.8), 1.5e-4)]
    tess = AdaptiveTessellation(mesh, max_error=0.04)
    result = tess.update(lights, AMBIENT)
    assert tess.stats.reached and result.triangle_count > mesh.triangle_count
    assert gouraud_error(result, lights, AMBIENT, samples=16).max <= 0.04
    assert_conforming(result, mesh)


def test_invalid_arguments_raise_value_errors_naming_the_field():
    with pytest.raises(ValueError, match="max_error"):
        AdaptiveTessellation(big_floor(), max_error=0.0)
    with pytest.raises(ValueError, match="max_error"):
        AdaptiveTessellation(big_floor(), max_error=float("nan"))
    with pytest.raises(ValueError, match="budget"):
        AdaptiveTessellation(big_floor(), budget=-3)
    tess = AdaptiveTessellation(big_floor())
    with pytest.raises(ValueError, match="lights"):
        tess.update([(0, 0, 0)], AMBIENT)
    with pytest.raises(ValueError, match="ambient"):
        tess.update(TORCHES, (0.1, float("inf"), 0))


def test_a_long_drag_patches_the_result_into_the_same_triangles_as_a_fresh_assembly_without_growing_unused_rows():
    from lighting.adaptive.tessellation import HOLES, _Result

    floor = big_floor(uvs=True)
    tess = AdaptiveTessellation(floor, max_error=0.04)
    lights = list(TORCHES)

    def corners(positions: np.ndarray, triangles: np.ndarray) -> list:
        return sorted(map(tuple, positions[triangles].reshape(len(triangles), 9).tolist()))

    for k in range(80):
        x = -4.5 + 9.0 * k / 79
        lights[0] = dataclasses.replace(TORCHES[0], position=(x, 0.4, -2.1 + 0.03 * k))
        result = tess.update(lights, AMBIENT)
        fresh = _Result(tess)
        want = tess._positions.data[fresh.ids.view]
        assert corners(result.positions, result.triangles) == corners(want, fresh.triangles.view)
        assert np.array_equal(result.positions, tess.vertex_positions[tess.vertex_ids])
        assert np.array_equal(result.uvs, tess._uvs.data[tess.vertex_ids])
        used = np.zeros(result.vertex_count, dtype=bool)
        used[result.triangles.ravel()] = True
        assert (~used[floor.vertex_count :]).sum() <= max(HOLES * result.vertex_count, 64)
    assert_conforming(result, floor)
