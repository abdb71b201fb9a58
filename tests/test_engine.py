"""The incremental engine `Lighting` against the stateless `shade`, its culling, caching and drift."""

from __future__ import annotations

import dataclasses
import operator
from functools import cache
from unittest import mock

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lighting import MAX_COLOR, Lighting, Mesh, PointLight, shade
from lighting.shading import engine as engine_module
from lighting.shading.engine import FrameEngine
from lighting.shading.grid import VertexGrid
from tests.builders import triangle_grid
from tests.strategies import extreme_lights, extreme_vertices


def assert_same_colors(got: np.ndarray, want: np.ndarray) -> None:
    """Equal to float32 rounding: 1e-5 of the largest color (at least 1), and relatively."""
    assert got.shape == want.shape and got.dtype == np.float32
    assert np.isfinite(got).all()
    scale = max(1.0, float(np.abs(want).max()))
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-5 * scale)


def wavy_grid(n: int = 30, size: float = 2.0, offset=(0.0, 0.0, 0.0)) -> Mesh:
    """An n x n height field z = h(x, y) with its exact normals and triangles."""
    t = np.linspace(-size / 2, size / 2, n)
    x, y = (a.ravel() for a in np.meshgrid(t, t))
    k = 6.0 / size
    z = 0.05 * size * np.sin(k * x) * np.cos(k * y)
    dzdx = 0.05 * size * k * np.cos(k * x) * np.cos(k * y)
    dzdy = -0.05 * size * k * np.sin(k * x) * np.sin(k * y)
    normals = np.stack([-dzdx, -dzdy, np.ones_like(z)], axis=1)
    i = np.arange(n - 1)
    a = (i[:, None] * n + i[None, :]).ravel()
    triangles = np.concatenate([np.stack([a, a + 1, a + n + 1], 1), np.stack([a, a + n + 1, a + n], 1)])
    return Mesh(np.stack([x, y, z], axis=1) + offset, normals, triangles)


def cloud(n: int = 400, seed: int = 3) -> Mesh:
    """Loose vertices filling a box, random normals: a volume rather than a surface."""
    rng = np.random.default_rng(seed)
    return Mesh(rng.uniform(-1, 1, (n, 3)) * (1.0, 0.5, 2.0), rng.normal(size=(n, 3)), np.zeros((0, 3), int))


@cache
def scene_mesh(kind: str) -> Mesh:
    return {
        "grid": lambda: wavy_grid(20),
        "far": lambda: wavy_grid(20, size=0.07, offset=(1e6, -1e6, 1e6)),  # features of 0.004 at 1e6
        "cloud": lambda: cloud(300),
        "line": lambda: Mesh(
            np.outer(np.linspace(-1, 1, 50), (1.0, 2.0, 0.5)), np.tile((0.0, 0.0, 1.0), (50, 1)), np.zeros((0, 3), int)
        ),
        "point": lambda: Mesh(np.ones((5, 3)) * 3.0, np.eye(3)[[0, 1, 2, 0, 1]], np.zeros((0, 3), int)),
    }[kind]()


def random_lights(mesh: Mesh, count: int, radius: tuple[float, float], seed: int = 0) -> list[PointLight]:
    rng = np.random.default_rng(seed)
    lo, hi = mesh.bounds
    size = float(np.max(hi - lo))
    return [
        PointLight(
            tuple(rng.uniform(lo, hi) + np.array([0.0, 0.0, 0.1 * size])),
            tuple(rng.uniform(0, 2, 3)),
            float(rng.uniform(*radius) * size),
        )
        for _ in range(count)
    ]


# --- the contract the viewer relies on ---------------------------------------------------


def test_update_equals_shade_into_one_reused_read_only_buffer():
    mesh = wavy_grid()
    lights = random_lights(mesh, 12, (0.05, 0.6))
    engine = Lighting(mesh)
    first = engine.update(lights, (0.1, 0.2, 0.3))
    assert_same_colors(first, shade(mesh, lights, (0.1, 0.2, 0.3)))
    assert engine.changed and engine.stats.lights == 12
    with pytest.raises(ValueError, match="read-only"):
        first[0, 0] = 5.0
    moved = [dataclasses.replace(lights[0], position=(0.3, -0.2, 0.4)), *lights[1:]]
    second = engine.update(moved, (0.1, 0.2, 0.3))
    assert second is first  # the same array object, overwritten in place
    assert_same_colors(second, shade(mesh, moved, (0.1, 0.2, 0.3)))


def test_nothing_changed_computes_nothing():
    mesh = wavy_grid()
    lights = random_lights(mesh, 8, (0.1, 0.5))
    engine = Lighting(mesh)
    before = engine.update(lights, (0.1, 0.1, 0.1)).copy()
    again = engine.update(list(lights), (0.1, 0.1, 0.1))  # a new list of the same lights
    assert not engine.changed
    assert engine.stats.changed == engine.stats.vertices_visited == engine.stats.vertices_written == 0
    np.testing.assert_array_equal(again, before)
    equal_copies = [dataclasses.replace(light) for light in lights]  # equal values, new objects
    engine.update(equal_copies, (0.1, 0.1, 0.1))
    assert not engine.changed and engine.stats.vertices_visited == 0


def test_a_long_list_unchanged_reads_no_light_numbers():
    """A list of many lights equal to the last update's, after a clustered frame or a general one, is
    found unchanged in one list comparison, without reading the lights' numbers: nothing computed."""
    mesh = wavy_grid()
    lights = many_small_lights(mesh, 2 * engine_module._CLUSTERED_LIGHTS, 4)
    engine = Lighting(mesh)
    engine.update(lights)  # every light new: clustered
    before = engine.update(lights).copy()
    reads = mock.Mock(wraps=engine_module.light_numbers)
    with mock.patch.object(engine_module, "light_numbers", reads):
        for again in (list(lights), [dataclasses.replace(light) for light in lights]):
            np.testing.assert_array_equal(engine.update(again), before)
            assert not engine.changed and engine.stats.changed == engine.stats.vertices_written == 0
        assert reads.call_count == 0
        moved = list(lights)
        for i in [i for i, light in enumerate(lights) if light.enabled][:2]:
            moved[i] = dataclasses.replace(lights[i], radius=lights[i].radius * 1.5)
        assert_same_colors(engine.update(moved), shade(mesh, moved))  # two changed: their numbers compared
        assert reads.call_count > 0 and engine.stats.changed == 2
        reads.reset_mock()
        engine.update(list(moved))  # after the general path's frame
        assert not engine.changed and reads.call_count == 0


def test_reordering_is_matched_by_value_without_work():
    mesh = wavy_grid()
    lights = random_lights(mesh, 10, (0.1, 0.5))
    engine = Lighting(mesh)
    before = engine.update(lights).copy()
    engine.update(lights[::-1])
    assert not engine.changed and engine.stats.vertices_visited == 0
    np.testing.assert_array_equal(engine.update(lights[3:] + lights[:3]), before)


def test_moving_one_light_recomputes_only_that_light_and_its_rows():
    mesh = wavy_grid(60)
    lights = random_lights(mesh, 30, (0.05, 0.15))
    engine = Lighting(mesh)
    before = engine.update(lights).copy()
    assert engine.written_rows is None  # the first update writes every row
    lights[7] = dataclasses.replace(lights[7], position=(0.1, 0.2, 0.12), radius=0.2)
    colors = engine.update(lights)
    assert_same_colors(colors, shade(mesh, lights))
    s = engine.stats
    assert engine.changed and s.changed == 1 and not s.rebased
    assert 0 < s.vertices_visited < mesh.vertex_count / 10
    assert 0 < s.vertices_written < mesh.vertex_count / 10
    differs = np.flatnonzero((colors != before).any(axis=1))
    assert len(differs) > 0 and set(differs.tolist()) <= set(engine.written_rows.tolist())


def test_recolor_and_toggle_of_a_small_light_reuse_its_cached_factors():
    mesh = wavy_grid(60)
    lights = random_lights(mesh, 6, (0.05, 0.2))
    lights[2] = PointLight((0.1, 0.2, 0.2), (1.0, 1.0, 1.0), 0.4)  # lighting a few % of the mesh
    engine = Lighting(mesh)
    engine.update(lights)
    assert 0 < engine.stats.cache_bytes < 12 * mesh.vertex_count  # small lights: factors kept (12 B each)
    for edit in ({"color": (3.0, 0.0, 0.5)}, {"enabled": False}, {"enabled": True, "color": (0.0, 1.0, 0.0)}):
        lights[2] = dataclasses.replace(lights[2], **edit)
        colors = engine.update(lights)
        assert_same_colors(colors, shade(mesh, lights))
        assert engine.changed and engine.stats.changed == 0 and engine.stats.reused == 1
        assert engine.stats.vertices_visited == 0 and not engine.stats.resummed_base


def test_large_lights_are_summed_by_shades_own_kernel_to_the_bit_after_any_edit():
    mesh = wavy_grid(60)
    lights = random_lights(mesh, 4, (0.5, 1.0))  # each covering most of the mesh: the base layer
    engine = Lighting(mesh)
    np.testing.assert_array_equal(engine.update(lights, (0.1, 0.0, 0.2)), shade(mesh, lights, (0.1, 0.0, 0.2)))
    assert engine.stats.cache_bytes == 0  # no factors kept for them
    edits = ({"color": (3.0, 0.0, 0.5)}, {"enabled": False}, {"enabled": True}, {"position": (0.1, 0.2, 0.3)})
    for edit in edits:
        lights[2] = dataclasses.replace(lights[2], **edit)
        colors = engine.update(lights, (0.1, 0.0, 0.2))
        np.testing.assert_array_equal(colors, shade(mesh, lights, (0.1, 0.0, 0.2)))
        s, moved = engine.stats, "position" in edit
        assert engine.changed and s.resummed_base and (s.changed, s.reused) == (moved, not moved)
        assert s.vertices_visited == mesh.vertex_count * sum(light.enabled for light in lights)  # one pass each


def test_a_small_light_joining_and_leaving_large_ones_keeps_their_sum_to_the_bit():
    mesh = wavy_grid(60)
    large = random_lights(mesh, 2, (0.6, 1.0))
    small = PointLight((0.1, 0.2, 0.2), (1.0, 0.5, 0.0), 0.4)
    ambient = (0.05, 0.1, 0.0)
    engine = Lighting(mesh)
    frames = ([*large], [*large, small], [large[0], small], [large[0]], [large[0], small], [large[1], small], [])
    for lights in frames:  # the base summed into the output alone, then under a small light, and back
        colors = engine.update(lights, ambient)
        assert_same_colors(colors, shade(mesh, lights, ambient))
        if small not in lights:
            np.testing.assert_array_equal(colors, shade(mesh, lights, ambient))
        else:
            assert 0 < engine.stats.cache_bytes < 12 * mesh.vertex_count  # the small one has its factors
    assert engine.stats.resummed_base and engine.stats.vertices_visited == 0  # ambient alone: no kernel pass


def test_a_grid_of_many_points_in_one_place_is_one_cell_in_their_order():
    count = 300_000  # placed on both cores
    mesh = Mesh(np.full((count, 3), 2.5), np.tile((0.0, 0.0, 1.0), (count, 1)), np.zeros((0, 3), int))
    grid = VertexGrid(mesh.frame)
    assert grid.occupied == 1 and grid.offsets.tolist() == [0, count]
    np.testing.assert_array_equal(grid.order, np.arange(count))


def test_the_grid_built_on_both_cores_orders_points_as_one_stable_sort_by_cell():
    mesh = cloud(300_000)  # over PARALLEL_PAIRS points: counted and placed on both cores
    frame = mesh.frame
    grid = VertexGrid(frame, per_cell=16)
    cells = [
        np.clip(np.floor((c.astype(np.float64) - grid.lo[k]) / grid.cell), 0, grid.dims[k] - 1).astype(np.int64)
        for k, c in enumerate((frame.x, frame.y, frame.z))
    ]
    ids = (cells[2] * grid.dims[1] + cells[1]) * grid.dims[0] + cells[0]
    np.testing.assert_array_equal(grid.order, np.argsort(ids, kind="stable"))
    np.testing.assert_array_equal(grid.offsets, np.searchsorted(ids[grid.order], np.arange(len(grid.offsets))))


def test_a_black_small_light_alone_gives_the_ambient():
    mesh = wavy_grid(60)
    black = PointLight((0.1, 0.2, 0.2), (0.0, 0.0, 0.0), 0.4)  # applied, but adds nothing to accumulate
    engine = Lighting(mesh)
    np.testing.assert_array_equal(engine.update([black], (0.1, 0.2, 0.3)), shade(mesh, [black], (0.1, 0.2, 0.3)))
    assert engine.stats.cache_bytes > 0


def test_lights_left_behind_by_most_of_their_batch_get_arrays_of_their_own():
    mesh = wavy_grid(60)
    lights = [PointLight((x, y, 0.2), (1.0, 0.5, 0.2), 0.35) for x in (-0.6, -0.2, 0.2, 0.6) for y in (-0.5, 0.5)]
    engine = Lighting(mesh)
    engine.update(lights)
    batch = engine.engine._entries[0].footprint.batch
    assert batch is not None and all(e.footprint.batch is batch for e in engine.engine._entries)  # views of one batch
    for i in range(5):  # most of the batch moves away, one light at a time
        lights[i] = dataclasses.replace(lights[i], position=(lights[i].position[0], 0.0, 0.2))
        colors = engine.update(lights)
    assert_same_colors(colors, shade(mesh, lights))
    left = [e.footprint for e in engine.engine._entries[5:]]
    assert all(fp.batch is None and fp.vertices.base is None for fp in left)  # copied: the batch is freed
    assert engine.stats.cache_bytes == sum(e.footprint.nbytes for e in engine.engine._entries)


def test_a_batch_of_lights_lighting_few_of_their_candidates_holds_the_lit_points_alone():
    """Tiny lights in the grid's large cells light a few of the points their runs hold: their batch keeps
    those alone, so moving one light leaves the others' footprints views of it (none copied)."""
    mesh = wavy_grid(120)
    lights = [PointLight((x, y, 0.1), (1.0, 0.5, 0.2), 0.104) for x in (-0.6, -0.2, 0.2, 0.6) for y in (-0.5, 0.5)]
    engine = Lighting(mesh)
    engine.update(lights)
    entries = engine.engine._entries
    batch = entries[0].footprint.batch
    lit = sum(e.footprint.nbytes for e in entries)
    assert batch is not None and batch.size == batch.live == lit == engine.stats.cache_bytes
    assert engine.stats.vertices_visited > 2 * lit // 8  # the runs' candidates: more than twice the lit points
    lights[0] = dataclasses.replace(lights[0], position=(-0.6, 0.0, 0.1))
    assert_same_colors(engine.update(lights), shade(mesh, lights))
    assert all(e.footprint.batch is batch for e in engine.engine._entries[1:])  # still views: nothing copied


def test_ambient_change_alone_needs_no_light_recomputation():
    mesh = wavy_grid()
    lights = random_lights(mesh, 6, (0.2, 0.5))
    engine = Lighting(mesh)
    engine.update(lights, (0.0, 0.0, 0.0))
    colors = engine.update(lights, (0.2, 0.0, 0.7))
    assert engine.changed and engine.stats.changed == 0
    assert_same_colors(colors, shade(mesh, lights, (0.2, 0.0, 0.7)))


# --- culling -----------------------------------------------------------------------------


def test_lights_missing_the_mesh_are_skipped_and_counted():
    mesh = wavy_grid()
    engine = Lighting(mesh)
    near = PointLight((0.0, 0.0, 0.5), (1, 1, 1), 1.0)
    engine.update([near])
    before = engine.update([near]).copy()
    away = PointLight((50.0, 0.0, 0.0), (1, 1, 1), 2.0)  # misses the box
    behind = PointLight((0.0, 0.0, -0.5), (1, 1, 1), 0.3)  # in the box, facing no vertex
    off = PointLight((0.0, 0.0, 0.0), (0, 0, 0), 1.0, enabled=False)
    colors = engine.update([near, away, behind, off])
    assert not engine.changed  # nothing they could add
    np.testing.assert_array_equal(colors, before)
    s = engine.stats
    assert (s.lights, s.disabled, s.out_of_reach, s.skipped) == (4, 1, 2, 3)
    assert s.vertices_visited < mesh.vertex_count / 4  # `away` cost no vertex, `behind` only its cells


def test_small_lights_visit_few_vertices_and_big_ones_use_the_whole_mesh():
    mesh = wavy_grid(100)
    small = random_lights(mesh, 10, (0.02, 0.04), seed=5)
    engine = Lighting(mesh)
    assert_same_colors(engine.update(small), shade(mesh, small))
    assert 0 < engine.stats.vertices_visited < 0.05 * mesh.vertex_count
    big = PointLight((0.1, 0.0, 0.5), (1, 1, 1), 10.0)
    assert_same_colors(engine.update([big]), shade(mesh, [big]))
    assert engine.stats.vertices_visited == mesh.vertex_count


def test_the_grid_is_built_once_per_mesh():
    mesh = wavy_grid()
    assert Lighting(mesh).engine.grid is Lighting(mesh).engine.grid
    assert Lighting(wavy_grid()).engine.grid is not Lighting(mesh).engine.grid


@pytest.mark.parametrize("kind", ["grid", "cloud", "line"])
def test_grid_cells_hold_about_the_target_count(kind):
    mesh = {"grid": wavy_grid(120), "cloud": cloud(20000), "line": scene_mesh("line")}[kind]
    grid = VertexGrid(mesh.frame, per_cell=16)
    assert grid.offsets[-1] == mesh.vertex_count
    assert np.all(np.diff(grid.offsets) >= 0)
    np.testing.assert_array_equal(np.sort(grid.order), np.arange(mesh.vertex_count))
    mean = mesh.vertex_count / grid.occupied
    assert 16 / 3 <= mean <= 16 * 3, mean


@settings(max_examples=60, deadline=None)
@given(
    kind=st.sampled_from(["grid", "cloud", "line", "far"]),
    center=st.tuples(*[st.floats(-1.5, 1.5)] * 3),
    radius=st.floats(1e-4, 3.0),
)
def test_grid_runs_hold_every_vertex_the_sphere_holds(kind, center, radius):
    frame = scene_mesh(kind).frame
    grid = VertexGrid(frame, per_cell=4)
    starts, ends = grid.runs(np.array(center), radius)
    found = set()
    for s, e in zip(starts, ends, strict=True):
        found.update(grid.order[s:e].tolist())
    local = np.stack([frame.x, frame.y, frame.z], axis=1).astype(np.float64)
    inside = np.flatnonzero(np.linalg.norm(local - center, axis=1) <= radius)
    assert set(inside.tolist()) <= found


# --- numerical drift ---------------------------------------------------------------------


@pytest.mark.parametrize("movers", [1, 2])
@pytest.mark.parametrize("rebase_every", [1 << 16, 97])
def test_ten_thousand_moves_do_not_drift(rebase_every, movers):
    """One light dragged 10,000 frames: the drag holds it out of the local layer, which its frames leave
    as it is (one edit at the start, no re-sum). Two dragged in turn: each frame adds one back and
    removes the other's old footprint (two edits), the layer re-summed every `rebase_every` edits or
    never, float64 holding the sums to float32 rounding either way."""
    mesh = wavy_grid(40)
    static = random_lights(mesh, 4, (0.2, 0.4), seed=1)
    engine = Lighting(mesh, rebase_every=rebase_every)
    ambient = (0.05, 0.05, 0.05)
    moving = [PointLight((0.0, 0.0, 0.3), (1.0, 0.7, 0.3), 0.25), PointLight((0.2, 0.0, 0.3), (0.2, 0.5, 1.0), 0.3)]
    moving = moving[:movers]
    engine.update([*static, *moving], ambient)
    rebases = 0
    for step in range(10_000):
        angle = step * 0.013
        k = step % movers
        position = (0.7 * np.cos(angle + k), 0.7 * np.sin(3 * angle + k), 0.12)
        moving[k] = dataclasses.replace(moving[k], position=position)
        colors = engine.update([*static, *moving], ambient)
        rebases += engine.stats.rebased
        if step == 10:
            edits = engine.engine._edits
    want = shade(mesh, [*static, *moving], ambient)
    assert_same_colors(colors, want)
    np.testing.assert_allclose(colors, want, atol=1e-5)
    if movers == 1:
        assert rebases == 0 and engine.engine._edits == edits  # none since the drag's first frames
    elif rebase_every > 10_000:
        assert rebases == 0  # float64 accumulation alone held for all 20,000 edits
    else:  # two edits a frame
        assert 10_000 // rebase_every <= rebases <= 2 * 10_000 // rebase_every + 1


def assert_within_rounding(got: np.ndarray, want: np.ndarray, bound: float) -> None:
    """Equal but for the rounding of float64 sums made in another order: a float32 rounding apart, or
    within `bound` (the local layers' rounding bound: a sum within it of 0 may be written as 0)."""
    gap = np.abs(got.astype(np.float64) - want.astype(np.float64))
    assert (gap <= np.spacing(np.abs(want)).astype(np.float64) + 2 * bound).all(), float(gap.max())


def test_a_drag_frame_in_one_call_equals_the_general_path():
    """The one-call path of a drag (`FrameEngine._moved`, which holds the dragged light out of the local
    layer) against the general one (the same engine with it turned off), through random moves (off the
    mesh, far away, back onto it, exactly onto a vertex), resizes (near zero, holding the mesh),
    recolors (up to MAX_COLOR), toggles and re-sums: the same colors but for the rounding of float64 sums
    made in another order, the same counts, every row whose color changed among the rows it says it
    rewrote, and, once no light is held, the same float64 layer to its rounding bound."""
    mesh = wavy_grid(80)
    rng = np.random.default_rng(7)
    small = [
        PointLight((*rng.uniform(-1, 1, 2), 0.15), tuple(rng.uniform(0, 2, 3)), rng.uniform(0.2, 0.35))
        for _ in range(12)
    ]
    lights = [*small, PointLight((0.0, 0.0, 1.0), (0.3, 0.3, 0.3), 5.0)]  # and one covering the mesh
    fast, general = FrameEngine(mesh, rebase_every=101), FrameEngine(mesh, rebase_every=101)
    general._moved = lambda *args: None
    taken = held_frames = folded = 0
    moved = fast._moved

    def counted(*args):
        nonlocal taken, held_frames
        held_frames += fast._held == args[1]
        entries = moved(*args)
        taken += entries is not None
        return entries

    fast._moved = counted
    ambient = (0.05, 0.02, 0.0)
    got = None
    for step in range(800):
        i = int(rng.integers(0, 12))
        if rng.random() < 0.6 and fast._held is not None:
            i = fast._held  # mostly the light dragged last: a drag's frames one after the other
        light, pick = lights[i], rng.random()
        if pick < 0.75:
            x, y, z = light.position
            jump = rng.random()  # now and then off the mesh, far away, or back onto it anywhere
            if jump < 0.03:
                position = (3.0, 3.0, z)
            elif jump < 0.04:
                position = (1e9, 0.0, z)
            elif jump < 0.1:
                position = (*rng.uniform(-1, 1, 2), z)
            elif jump < 0.13:  # exactly on a vertex
                position = tuple(mesh.positions[int(rng.integers(mesh.vertex_count))].tolist())
            else:
                position = (x + rng.normal(0, 0.05), y + rng.normal(0, 0.05), z)
            lights[i] = dataclasses.replace(light, position=position)
        elif pick < 0.85:
            radius = float(np.clip(light.radius * rng.uniform(0.6, 1.6), 0.05, 3))
            extreme = rng.random()  # now and then near zero, or holding the whole mesh
            lights[i] = dataclasses.replace(light, radius=1e-9 if extreme < 0.1 else 1e3 if extreme < 0.2 else radius)
        elif pick < 0.95:
            bright = rng.random() < 0.1  # now and then as bright as a light may be
            lights[i] = dataclasses.replace(
                light, color=(MAX_COLOR,) * 3 if bright else tuple(rng.uniform(0.0, 3.0, 3))
            )
        else:
            lights[i] = dataclasses.replace(light, enabled=not light.enabled)
        before = None if got is None else got.copy()
        got, want = fast.update(lights, ambient), general.update(lights, ambient)
        bound = max(fast._error, general._error) + 1e-15 * (max(ambient) + sum(max(li.color) for li in lights))
        assert_within_rounding(got, want, bound)
        assert fast.changed == general.changed, step
        for name in ("lights", "disabled", "out_of_reach", "changed", "reused", "vertices_visited", "cache_bytes"):
            assert getattr(fast.stats, name) == getattr(general.stats, name), (step, name)
        rows = fast.written_rows
        if before is not None and rows is not None:
            differ = np.flatnonzero((got != before).any(axis=1))
            assert np.isin(differ, rows).all(), step
            assert fast.stats.vertices_written <= len(rows)
        if fast._held is None and fast._local is not None and general._local is not None:
            folded += 1
            assert_within_rounding(fast._local, general._local, bound)
    assert taken >= 120 and held_frames >= 60 and folded >= 100, (taken, held_frames, folded)
    assert_same_colors(got, shade(mesh, lights, ambient))


def small_lights_above(mesh: Mesh, count: int, seed: int) -> list[PointLight]:
    """`count` lights 0.15 above a wavy grid of size 2, each lighting a few percent of it."""
    rng = np.random.default_rng(seed)
    return [
        PointLight((*rng.uniform(-0.8, 0.8, 2), 0.15), tuple(rng.uniform(0.2, 2.0, 3)), rng.uniform(0.2, 0.3))
        for _ in range(count)
    ]


def test_a_drag_leaves_the_local_layer_as_it_is_and_adds_its_light_back_when_another_changes():
    """A drag's first frame removes the light's old footprint from the local layer; its next frames
    leave the layer untouched (no edit, no rounding added), their colors shade's; the first frame
    changing another light adds the dragged one back, after which the layer is the sum a re-sum makes,
    to its rounding bound."""
    mesh = wavy_grid(60)
    lights = small_lights_above(mesh, 6, seed=3)
    engine = FrameEngine(mesh)
    engine.update(lights)
    layer = error = edits = None
    for step in range(40):
        angle = 0.05 * step
        lights[2] = dataclasses.replace(lights[2], position=(0.5 * np.cos(angle), 0.5 * np.sin(angle), 0.1))
        colors = engine.update(lights)
        assert engine._held == 2
        if layer is None:  # the first frame: the old footprint removed
            layer, error, edits = engine._local.copy(), engine._error, engine._edits
        assert np.array_equal(engine._local, layer) and (engine._error, engine._edits) == (error, edits)
        assert_same_colors(colors, shade(mesh, lights))
    lights[4] = dataclasses.replace(lights[4], color=(0.1, 0.9, 0.4))
    assert_same_colors(engine.update(lights), shade(mesh, lights))
    assert engine._held is None and engine._edits == edits + 2  # added back; the recolor edited
    resummed = engine._local.copy()
    engine._rebase_local(engine._entries)
    assert_within_rounding(resummed.astype(np.float32), engine._local.astype(np.float32), error)
    np.testing.assert_allclose(resummed, engine._local, rtol=1e-12, atol=1e-15)


def test_a_drag_whose_row_marks_run_out_starts_them_again():
    """The marks of a drag's frames' rows (a byte a vertex) start again from zero when they run out, the
    colors still shade's."""
    mesh = wavy_grid(40)
    lights = small_lights_above(mesh, 4, seed=5)
    engine = FrameEngine(mesh)
    engine.update(lights)
    for step in range(6):
        if step == 2:
            engine._stamp = engine_module._LAST_STAMP - 1
        lights[1] = dataclasses.replace(lights[1], position=(0.1 * step, 0.05 * step, 0.1))
        assert_same_colors(engine.update(lights), shade(mesh, lights))
        assert engine._held == 1
    assert engine._stamp == 3 and engine._stamps.max() == 3


def test_lights_are_matched_by_identity_then_equality_at_their_index():
    from lighting.shading.engine import _unmatched

    a, b, c, d = (PointLight((float(i), 0.0, 0.0), (1.0, 1.0, 1.0), 1.0) for i in range(4))
    twin = dataclasses.replace(b)  # equal to b, another object
    moved = dataclasses.replace(b, position=(9.0, 0.0, 0.0))
    assert _unmatched([a, b, c], [a, b, c]) == []
    assert _unmatched([a, b, c], [a, twin, c]) == []
    assert _unmatched([a, b, c], [a, moved, c]) == [1]
    assert _unmatched([a, b, c], [moved, b, c]) == [0]
    assert _unmatched([a, b, c], [a, b, moved]) == [2]
    assert _unmatched([a, b, c], [a, twin, moved]) == [2]  # the first other object is equal: matched
    assert _unmatched([a, b, c], [moved, b, d]) == [0, 2]
    assert _unmatched([a, b, c], [c, b, a]) == [0, 2]
    assert _unmatched([a, b], [a, b, c, d]) == [2, 3]
    assert _unmatched([a, b, c], [a, moved]) == [1]
    assert _unmatched([], [a]) == [0]
    assert _unmatched([a], []) == []


def test_the_light_edited_last_is_a_hint_that_never_hides_another_change():
    """`edited_alone` with the index of the light the last update edited finds what `_unmatched` finds
    without it, whichever lights changed, or gives up (None) when another index holds another light;
    the list it swaps an item of is left as it was."""
    from lighting.light import edited_alone
    from lighting.shading.engine import _unmatched

    lights = [PointLight((float(i), 0.0, 0.0), (1.0, 1.0, 1.0), 1.0) for i in range(300)]
    rng = np.random.default_rng(3)
    answered = 0
    for _ in range(200):
        now = list(lights)
        for i in rng.choice(len(now), size=int(rng.integers(0, 4)), replace=False).tolist():
            now[i] = dataclasses.replace(now[i], position=(float(rng.integers(0, 3)), 0.0, 0.0))
        if rng.random() < 0.2:
            now[int(rng.integers(0, len(now)))] = dataclasses.replace(now[0])  # another object, maybe equal
        for hint in (None, 0, int(rng.integers(0, len(now))), len(now) - 1, len(now) + 5):
            before = list(now)
            alone = edited_alone(lights, now, hint)
            assert now == before and all(map(operator.is_, now, before))
            if alone is not None:
                assert alone == _unmatched(lights, now), hint
                answered += 1
            elif hint is not None and hint < len(now):
                assert [i for i in range(len(now)) if i != hint and now[i] != lights[i]], hint
    assert answered > 100
    moved = dataclasses.replace(lights[7], radius=2.0)
    assert edited_alone(lights, [*lights[:7], moved, *lights[8:]], 7) == [7]
    assert edited_alone(lights, [*lights[:7], dataclasses.replace(lights[7]), *lights[8:]], 7) == []  # equal
    assert edited_alone(lights, lights, None) is None
    assert edited_alone(lights, lights[:-1], 5) is None  # a shorter list: no hint holds


def test_the_warm_up_drags_a_light_the_one_call_way(monkeypatch):
    """`lighting.shading.warm.first_edits` (what setup compiles ahead) runs a drag's one-call path, so a user's
    first drag loads its kernel from the cache instead of compiling it."""
    from lighting.shading import warm

    taken = []
    moved = FrameEngine._moved

    def counted(self, *args):
        entries = moved(self, *args)
        taken.append(entries is not None)
        return entries

    monkeypatch.setattr(FrameEngine, "_moved", counted)
    warm.first_edits(*warm.first_frame())
    assert True in taken


@pytest.mark.parametrize("radius", [10.0, 0.3])  # covering the mesh (base layer), or local
def test_removing_a_blinding_light_leaves_no_trace_of_its_rounding(radius):
    mesh = wavy_grid()
    dim = [*random_lights(mesh, 3, (0.3, 0.6)), PointLight((0.1, 0.0, 0.15), (0.5, 0.5, 0.5), 0.25)]  # large, small
    blinding = PointLight((0.0, 0.0, 0.2), (MAX_COLOR, MAX_COLOR, MAX_COLOR), radius)
    engine = Lighting(mesh)
    assert engine.update([*dim, blinding]).max() > MAX_COLOR / 10
    colors = engine.update(dim)
    assert engine.stats.resummed_base == (radius > 1)
    assert not engine.stats.rebased  # the small light stays: its layer was edited, not re-summed
    np.testing.assert_allclose(colors, shade(mesh, dim), rtol=1e-6, atol=1e-6)  # not scaled by 1e6


# --- random scenes and random edit sequences ---------------------------------------------

unit = st.floats(-1.0, 1.0)


@st.composite
def light_for(draw, mesh: Mesh) -> PointLight:
    lo, hi = mesh.bounds
    size = max(float(np.max(hi - lo)), 1e-3)
    where = draw(st.sampled_from(["near", "vertex", "far", "huge"]))
    if where == "vertex":
        position = mesh.positions[draw(st.integers(0, mesh.vertex_count - 1))]
    elif where == "far":
        position = (lo + hi) / 2 + np.array(draw(st.tuples(unit, unit, unit))) * 1e20
    else:
        position = (lo + hi) / 2 + np.array(draw(st.tuples(unit, unit, unit))) * 1.5 * size
    radius = size * 10 ** draw(st.floats(-3, 1.5))
    if where == "far":
        radius = draw(st.sampled_from([1e3, 3e20]))
    elif where == "huge" or draw(st.integers(0, 9)) == 0:
        radius = draw(st.sampled_from([1e-30, 1e30, 1e300, size * 1e-6]))
    color = draw(st.tuples(*[st.floats(0.0, 2.0)] * 3))
    if draw(st.integers(0, 14)) == 0:
        color = (MAX_COLOR, 0.0, MAX_COLOR / 3)
    return PointLight(tuple(position), color, radius, enabled=draw(st.integers(0, 9)) > 0)


@st.composite
def edit_sequences(draw):
    kind = draw(st.sampled_from(["grid", "far", "cloud", "line", "point"]))
    mesh = scene_mesh(kind)
    lights = draw(st.lists(light_for(mesh), max_size=6))
    ambient = draw(st.tuples(*[st.floats(0.0, 0.5)] * 3))
    frames = []
    for _ in range(draw(st.integers(1, 12))):
        op = draw(st.sampled_from(["add", "remove", "move", "recolor", "resize", "toggle", "ambient", "reorder"]))
        lights = list(lights)
        if op == "add" or not lights:
            lights.insert(draw(st.integers(0, len(lights))), draw(light_for(mesh)))
        elif op == "ambient":
            ambient = draw(st.tuples(*[st.floats(0.0, 0.5)] * 3))
        elif op == "reorder":
            lights = draw(st.permutations(lights))
        else:
            i = draw(st.integers(0, len(lights) - 1))
            other = draw(light_for(mesh))
            if op == "remove":
                del lights[i]
            else:
                field = {"move": "position", "recolor": "color", "resize": "radius", "toggle": "enabled"}[op]
                value = (not lights[i].enabled) if op == "toggle" else getattr(other, field)
                lights[i] = dataclasses.replace(lights[i], **{field: value})
        frames.append((lights, ambient))
    return mesh, frames


def assert_engine_follows_shade(mesh, frames) -> None:
    """One engine through `frames` ((lights, ambient) each): shade's colors every frame, `changed` and
    `written_rows` telling the truth, and its counts kept up to date as a fresh engine counts them."""
    engine = Lighting(mesh)
    previous = previous_want = None
    for lights, ambient in frames:
        colors = engine.update(lights, ambient)
        want = shade(mesh, lights, ambient)
        assert_same_colors(colors, want)
        if previous is not None and not engine.changed:
            np.testing.assert_array_equal(colors, previous)
        if previous is not None and engine.changed and engine.written_rows is not None:
            differs = np.flatnonzero((colors != previous).any(axis=1))
            assert set(differs.tolist()) <= set(engine.written_rows.tolist())
        if previous is not None and not np.allclose(want, previous_want, rtol=1e-5, atol=1e-5):
            assert engine.changed  # (reordering changes shade's float32 sum, not the colors)
        s = engine.stats
        assert s.lights == len(lights) and s.disabled == sum(not light.enabled for light in lights)
        fresh = Lighting(mesh)
        fresh.update(lights, ambient)
        assert s.out_of_reach == fresh.stats.out_of_reach  # kept up to date, not recounted
        previous, previous_want = colors.copy(), want


@settings(max_examples=300, deadline=None)
@given(edit_sequences())
def test_random_edit_sequences_match_shade(case):
    assert_engine_follows_shade(*case)


@settings(max_examples=150, deadline=None)
@given(verts=extreme_vertices, lights=extreme_lights)
def test_extreme_coordinates_match_shade(verts, lights):
    mesh = Mesh([v for v, _ in verts], [n for _, n in verts], np.zeros((0, 3), int))
    engine = Lighting(mesh)
    assert_same_colors(engine.update(lights), shade(mesh, lights))
    assert_same_colors(engine.update(lights[:1]), shade(mesh, lights[:1]))


@pytest.mark.parametrize("kind", ["grid", "far", "cloud", "line"])
def test_a_tiny_light_on_any_vertex_lights_that_vertex_only(kind):
    mesh = scene_mesh(kind)
    engine = Lighting(mesh)
    for i, p in enumerate(mesh.positions):
        colors = engine.update([PointLight(tuple(p), (1, 2, 3), 1e-30)])
        np.testing.assert_allclose(colors[i], [1, 2, 3], rtol=1e-6)
        assert np.count_nonzero(colors.any(axis=1)) == np.count_nonzero((mesh.positions == p).all(axis=1))
        assert engine.stats.vertices_visited <= max(64, mesh.vertex_count / 4)  # a cell or so


# --- refusing bad input ------------------------------------------------------------------


def test_bad_input_is_refused_and_leaves_the_engine_working():
    mesh = wavy_grid()
    lights = random_lights(mesh, 3, (0.3, 0.6))
    engine = Lighting(mesh)
    engine.update(lights)
    with pytest.raises(ValueError, match="ambient"):
        engine.update(lights, (-1.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"lights\[1\]"):
        engine.update([lights[0], "a lamp", lights[2]])
    assert_same_colors(engine.update(lights[:2]), shade(mesh, lights[:2]))


@pytest.mark.parametrize("seed", range(4))
def test_adding_and_removing_blinding_lights_leaves_no_negative_color_and_exact_darkness(seed):
    mesh = wavy_grid(60)
    dim = random_lights(mesh, 12, (0.1, 0.3), seed=seed)
    rng = np.random.default_rng(seed)
    engine = Lighting(mesh)
    engine.update(dim)
    for _ in range(5):  # overlapping blinding lights come together and go one by one, among the dim ones
        x, y = rng.uniform(-0.8, 0.8, 2)
        first, second = (
            PointLight((x + dx, y, 0.1), tuple(rng.uniform(0.5, 1, 3) * MAX_COLOR), 0.4) for dx in (0, 0.1)
        )
        engine.update([*dim, first, second])
        engine.update([*dim, second])
        colors = engine.update(dim)
    assert not engine.stats.rebased  # the local layer was edited, not re-summed
    want = shade(mesh, dim)
    assert colors.min() >= 0  # sums of non-negative terms
    dark = want == 0
    assert dark.any() and np.array_equal(colors[dark], want[dark])
    assert_same_colors(colors, want)


@pytest.mark.parametrize(("rebase_every", "rebased"), [(7, True), (1 << 16, False)])
def test_many_lights_moved_together_equal_the_general_path_and_shade(rebase_every, rebased):
    """Twelve of twenty small lights moved at once (`FrameEngine._moved_together`), frame after frame, one
    of them off the mesh and back, one of the others grown to cover the mesh, one sent far away, one a
    recolor among the moves (not a move: the general path), against the same engine without that path,
    bit for bit, and against shade to float32 rounding; the local layer re-summed every frame (due), or
    edited in place."""
    mesh = triangle_grid(100, 0.02)  # [0, 2]^2 in the plane z = 0
    rng = np.random.default_rng(3)
    lights = [
        PointLight((*rng.uniform(0.2, 1.8, 2), 0.05), tuple(rng.uniform(0, 2, 3)), rng.uniform(0.08, 0.12))
        for _ in range(20)
    ]
    fast, general = FrameEngine(mesh, rebase_every), FrameEngine(mesh, rebase_every)
    general._moved_together = lambda *args: None
    taken, resums, together = [], [], fast._moved_together
    fast._moved_together = lambda *args: taken.append(together(*args)) or taken[-1]  # what the path returned
    ambient = (0.05, 0.05, 0.05)
    for step in range(40):
        shift = (0.03 * (-1) ** step, 0.02 * (-1) ** (step // 2), 0.0)  # back and forth: they stay on the mesh
        lights = [dataclasses.replace(li, position=tuple(np.add(li.position, shift))) for li in lights[:12]] + lights[
            12:
        ]
        if step == 10:
            lights[15] = dataclasses.replace(lights[15], position=(1.0, 1.0, 0.2), radius=5.0)  # covering the mesh
        if step == 20:
            lights[16] = dataclasses.replace(lights[16], position=(1e12, 0.0, 0.0))  # far: the mesh a point
        if step in (25, 35):  # one of the moving lights off the mesh (lighting nothing), then back
            lights[5] = dataclasses.replace(lights[5], position=(10.0, 10.0, 0.05) if step == 25 else (1.0, 1.0, 0.05))
        if step == 30:
            lights[0] = dataclasses.replace(lights[0], color=(0.5, 0.0, 2.0))  # a recolor among the moves
        a, b = fast.update(lights, ambient), general.update(lights, ambient)
        assert np.array_equal(a, b), step
        assert (fast.stats.rebased, fast.stats.vertices_written) == (
            general.stats.rebased,
            general.stats.vertices_written,
        )
        resums.append(fast.stats.rebased)
        np.testing.assert_allclose(a, shade(mesh, lights, ambient), atol=2e-6, rtol=0)
    assert (
        sum(matched is not None for matched in taken) == 38
    )  # all but the first frame (nothing to move yet) and the recolor
    assert (sum(resums[1:]) > 30) == rebased


def general_only():
    """The engine's clustered path turned off while in the block: the general path, for comparison."""
    return mock.patch.object(engine_module, "_CLUSTERED_LIGHTS", 1 << 62)


def many_small_lights(mesh: Mesh, count: int, seed: int) -> list[PointLight]:
    """`count` small lights just above vertices of the mesh, a few exactly on vertices, a few disabled,
    one black."""
    rng = np.random.default_rng(seed)
    size = float(np.max(mesh.bounds[1] - mesh.bounds[0]))
    lights = [
        PointLight(
            tuple(mesh.positions[int(rng.integers(mesh.vertex_count))] + (0.0, 0.0, 0.02 * size)),
            tuple(rng.uniform(0, 2, 3)),
            float(rng.uniform(0.08, 0.14) * size),
        )
        for _ in range(count)
    ]
    for i in rng.choice(count, 8, replace=False).tolist():
        lights[i] = dataclasses.replace(lights[i], position=tuple(mesh.positions[int(rng.integers(mesh.vertex_count))]))
    for i in range(3):
        lights[i] = dataclasses.replace(lights[i], enabled=False)
    lights[3] = dataclasses.replace(lights[3], color=(0.0, 0.0, 0.0))
    return lights


def assert_clustered_follows_general(
    mesh: Mesh, lights: list[PointLight], seed: int, frames: int = 5, exact: bool = True
) -> None:
    """One engine with its clustered path and one without, in lockstep: frames with every light moved (a
    few onto vertices, one recolored in place, all off half the mesh, one covering the mesh, one far away,
    one off it), then drags of single lights (the
    state a clustered frame left, made on the first), a recolor, all moving again with a new ambient, and
    a frame changing nothing: the same colors bit for bit (the general path re-sums the local layer on
    the frames the clustered path takes: the same sums in the same order), the same float64 layer once
    made, the same counts (where the general path edits its layer instead, on frames where fewer lights
    reach the mesh, shade's colors), and shade's colors to float32 rounding. Not `exact`: where the general path
    edits the layer instead (lights mostly covering the mesh, so few small ones), shade's colors alone."""
    fast, general = FrameEngine(mesh), FrameEngine(mesh)
    taken, clustered = [], fast._clustered
    fast._clustered = lambda *args: taken.append(len(args[1])) or clustered(*args)
    rng = np.random.default_rng(seed)
    size = float(np.max(mesh.bounds[1] - mesh.bounds[0]))
    ambient = (0.05, 0.02, 0.0)

    same = [True]  # whether the general path re-summed on the last frame the clustered one took
    compared: list[bool] = []  # the frames compared bit for bit (True: clustered)

    def step(frame_lights, ambient, all_moved):
        before = len(taken)
        got = fast.update(frame_lights, ambient)
        with general_only():
            want = general.update(frame_lights, ambient)
        assert len(taken) == before + all_moved
        assert fast.stats.rebased or not all_moved
        if all_moved:  # (a first update edits the layer from zero: the same sums; a later one may edit it)
            same[0] = general.stats.rebased or not before
        if exact and same[0]:
            assert np.array_equal(got, want)
            compared.append(all_moved)
            if not all_moved and fast._local is not None and general._local is not None:
                assert np.array_equal(fast._local, general._local)
        for name in ("lights", "disabled", "out_of_reach"):
            assert getattr(fast.stats, name) == getattr(general.stats, name), name
        assert_same_colors(got, shade(mesh, frame_lights, ambient))

    def moved(frame_lights):
        shift = rng.normal(0, 0.01 * size, (len(frame_lights), 3)) * (1.0, 1.0, 0.0)
        out = [
            dataclasses.replace(li, position=tuple(np.add(li.position, d)))
            for li, d in zip(frame_lights, shift, strict=True)
        ]
        for i in rng.choice(len(out), 4, replace=False).tolist():  # exactly onto a vertex
            out[i] = dataclasses.replace(out[i], position=tuple(mesh.positions[int(rng.integers(mesh.vertex_count))]))
        return out

    step(lights, ambient, True)  # a fresh engine's first update
    for frame in range(frames):
        still = lights[20]
        lights = moved(lights)
        if frame == 0:  # recolored in place among the moves: compared whole, not by position
            lights[20] = dataclasses.replace(still, color=(2.0, 0.0, 1.0))
        if frame == 1:  # the lights leave the left half of the mesh: its rows back to the base
            lights = [dataclasses.replace(li, position=tuple(np.add(li.position, (0.6 * size, 0, 0)))) for li in lights]
        if frame == 1:
            lights[5] = dataclasses.replace(lights[5], radius=10 * size)  # covering the mesh: the base
        if frame == 2:
            lights[6] = dataclasses.replace(lights[6], position=tuple(np.add(lights[6].position, (1e12, 0, 0))))
        if frame == 3:
            lights[7] = dataclasses.replace(lights[7], position=tuple(np.add(lights[7].position, (3 * size, 0, 0))))
        step(lights, ambient, True)
    for i in (len(lights) // 2, 10, len(lights) // 2):  # drags
        for _ in range(3):
            lights[i] = dataclasses.replace(lights[i], position=tuple(np.add(lights[i].position, (0.01 * size, 0, 0))))
            step(lights, ambient, False)
    lights[12] = dataclasses.replace(lights[12], color=(0.5, 2.0, 0.1))
    step(lights, ambient, False)
    step(moved(lights), (0.1, 0.1, 0.2), True)
    before = fast.update(lights, (0.1, 0.1, 0.2)).copy()
    assert fast.stats.rebased  # all moved back: clustered again
    again = fast.update(lights, (0.1, 0.1, 0.2))
    assert not fast.changed and fast.stats.vertices_visited == 0 and np.array_equal(again, before)
    assert not exact or (sum(compared) >= 3 and len(compared) - sum(compared) >= 3), compared


@pytest.mark.parametrize("seed", range(3))
def test_many_lights_moving_together_go_clustered_and_equal_the_general_path_bit_for_bit(seed):
    mesh = wavy_grid(70)
    assert_clustered_follows_general(mesh, many_small_lights(mesh, 96, seed), seed)


def test_many_lights_moving_together_on_a_mesh_far_from_the_origin_equal_the_general_path():
    mesh = scene_mesh("far")  # features of 0.004 at 1e6: the lights' float64 offsets matter
    assert_clustered_follows_general(mesh, many_small_lights(mesh, 80, 5), 5, frames=1)


def test_many_lights_on_a_cloud_of_points_and_a_line_go_clustered_as_shade():
    for kind in ("cloud", "line"):
        mesh = scene_mesh(kind)
        assert_clustered_follows_general(mesh, many_small_lights(mesh, 70, 2), 2, frames=2, exact=False)


@settings(max_examples=150, deadline=None)
@given(edit_sequences())
def test_random_edit_sequences_match_shade_when_any_change_goes_clustered(case):
    """Every frame whose changed lights are at least a quarter of the list takes the clustered path (from one
    light on): what it leaves, lazily made entries and layers, must serve every later edit."""
    with mock.patch.object(engine_module, "_CLUSTERED_LIGHTS", 1):
        assert_engine_follows_shade(*case)


def test_a_list_of_new_but_equal_lights_with_a_few_edits_is_matched_as_those_few_edits():
    """Every light a new object (a list rebuilt each frame): compared in bulk, by position, then whole where
    the position is the same, so a recolor and a toggle in place count as edits and the equal copies do
    not; with so few edits the frame is the general one (not clustered), as shade."""
    mesh = wavy_grid(40)
    lights = many_small_lights(mesh, 100, 4)
    engine = FrameEngine(mesh)
    engine.update(lights)
    copies = [dataclasses.replace(li) for li in lights]
    copies[10] = dataclasses.replace(copies[10], color=(2.0, 2.0, 0.0))  # in place
    copies[11] = dataclasses.replace(copies[11], enabled=False)  # in place
    copies[12] = dataclasses.replace(copies[12], position=tuple(np.add(copies[12].position, (0.05, 0.0, 0.0))))
    colors = engine.update(copies)
    assert engine._entries is not None  # the general path
    assert engine.stats.changed == 1 and engine.stats.reused == 2  # the moved one; the recolored and the toggled
    assert_same_colors(colors, shade(mesh, copies))
    assert not np.array_equal(colors, shade(mesh, lights))


class _ClaimsEqualToAll:
    """Not a light, but says it equals anything (as `unittest.mock.ANY` does)."""

    def __eq__(self, other: object) -> bool:
        return True

    __hash__ = object.__hash__


@pytest.mark.parametrize("count", [10, 100])  # compared slice by slice; as a whole, then by its numbers
@pytest.mark.parametrize("where", [5, 7])  # the light edited last (a drag's frame), another index
@pytest.mark.parametrize("item", [_ClaimsEqualToAll(), np.zeros(3), None], ids=["claims-equal", "array", "None"])
def test_something_else_than_a_light_in_an_unchanged_list_is_refused_and_leaves_no_trace(count, where, item):
    """Whatever the list's length and wherever the item (the light dragged last or another), something
    else than a light is refused naming its index, even one that claims to equal any light and stands
    where an equal light stood (a light compares itself with what is not a light as unequal, and the
    engine compares its previous lights with the new ones, not the other way round); the caller's list
    is left as it was, and the engine's next colors are shade's."""
    mesh = wavy_grid(30)
    lights = many_small_lights(mesh, count, 1)
    lights[5] = dataclasses.replace(lights[5], enabled=True, color=(1.0, 0.5, 0.2))
    engine = Lighting(mesh)
    engine.update(lights)
    for _ in range(2):  # light 5 dragged: it is the hint
        lights[5] = dataclasses.replace(lights[5], position=tuple(np.add(lights[5].position, (0.02, 0.0, 0.0))))
        engine.update(lights)
    given = list(lights)
    given[where] = item
    before = list(given)
    with pytest.raises(ValueError, match=rf"lights\[{where}\]: expected a PointLight"):
        engine.update(given)
    assert all(map(operator.is_, given, before))
    lights[where] = dataclasses.replace(lights[where], radius=lights[where].radius * 1.3)  # a real edit there
    assert_same_colors(engine.update(lights), shade(mesh, lights))
    assert PointLight((0.0, 0.0, 0.0)) != _ClaimsEqualToAll() and [lights[0]] != [_ClaimsEqualToAll()]


def test_a_long_list_with_something_else_than_a_light_is_refused_naming_its_index():
    """The bulk comparison of long lists reads every light's fields: what is not a light is named first."""
    mesh = wavy_grid(20)
    lights = many_small_lights(mesh, 100, 1)
    engine = Lighting(mesh)
    engine.update(lights)
    moved = [dataclasses.replace(li, position=tuple(np.add(li.position, (0.01, 0.0, 0.0)))) for li in lights]
    with pytest.raises(ValueError, match=r"lights\[70\]: expected a PointLight"):
        engine.update([*moved[:70], "a lamp", *moved[71:]])
    with pytest.raises(ValueError, match=r"lights\[99\]: expected a PointLight"):
        Lighting(mesh).update([*moved[:99], (0.0, 0.0, 0.0)])  # a fresh engine: every light new
    assert_same_colors(engine.update(moved), shade(mesh, moved))  # nothing was changed by the refusals
