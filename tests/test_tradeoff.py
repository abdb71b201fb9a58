"""The error-against-run-time series and the rule that picks a tessellation."""

import itertools

import numpy as np
import pytest

import lighting.measuring.tradeoff as tradeoff
from lighting import Mesh, PointLight
from lighting.measuring.tradeoff import Level, coarsest_under, default_max_edges, longest_edge, measure, triangle_budget


def big_square(size=10.0) -> Mesh:
    """Two triangles; a small light over the middle reaches none of the corners."""
    s = size / 2
    p = [[-s, 0, -s], [s, 0, -s], [s, 0, s], [-s, 0, s]]
    return Mesh(p, [[0, 1, 0]] * 4, [[0, 2, 1], [0, 3, 2]], uvs=[[0, 0], [1, 0], [1, 1], [0, 1]])


LIGHT = [PointLight((0.0, 0.5, 0.0), (1, 1, 1), 2.0)]


def test_longest_edge_and_default_series():
    m = big_square(10)
    assert longest_edge(m) == pytest.approx(10 * np.sqrt(2))
    edges = default_max_edges(m, levels=4)
    np.testing.assert_allclose(edges, 5 * np.sqrt(2) / 2.0 ** np.arange(4))


def test_series_error_falls_and_cost_grows_with_tessellation():
    m = big_square(10)
    levels = measure(m, LIGHT, (0.1, 0.1, 0.1), [4.0, 1.0, 0.25], samples=8, repeat=3).levels
    assert [lv.max_edge for lv in levels] == [None, 4.0, 1.0, 0.25]
    assert levels[0].triangles == 2 and levels[0].vertices == 4
    # as authored, the light touches no vertex: the whole pool of light is missed
    # exact lighting peaks right under the light (ndotl 1, att 1 - 0.5/2): no sample can exceed it
    assert 0.3 < levels[0].max <= 0.75
    rms = [lv.rms for lv in levels]
    # not monotonic at every step: a first split puts one vertex under the light and smears
    # its color over large triangles; but fine enough, the error vanishes
    assert rms[2] < rms[0] / 5 and rms[3] < rms[2] / 5
    tris = [lv.triangles for lv in levels]
    assert all(a < b for a, b in itertools.pairwise(tris))
    assert all(lv.shade_ms > 0 for lv in levels)


def test_progress_is_reported_for_every_level():
    seen = []
    measure(big_square(), LIGHT, (0, 0, 0), [2.0], samples=2, repeat=1, progress=lambda i, n, _: seen.append((i, n)))
    assert seen == [(0, 2), (1, 2), (2, 2)]


def test_the_triangle_budget_is_20x_the_authored_mesh_between_200k_and_2m():
    assert triangle_budget(2) == 200_000
    assert triangle_budget(69_451) == 1_389_020  # the Stanford bunny
    assert triangle_budget(124_008) == 2_000_000  # ogre
    assert triangle_budget(5_000_000) == 2_000_000


def test_a_level_over_the_budget_is_not_built_and_the_levels_measured_are_returned(monkeypatch):
    m = big_square(10)
    built = []
    real = tradeoff.subdivide
    monkeypatch.setattr(tradeoff, "subdivide", lambda mesh, e, budget: built.append(real(mesh, e, budget)) or built[-1])
    series = measure(m, LIGHT, (0.1, 0.1, 0.1), [1.0, 0.01, 0.5], samples=2, repeat=1, budget=10_000)
    assert [lv.max_edge for lv in series.levels] == [None, 1.0, 0.5]  # 0.01 needs ~1.2M triangles
    assert all(mesh.triangle_count <= 10_000 for mesh in built)
    assert series.notes == ("not built, over the budget of 10,000 triangles: max edge 0.01",)


def test_refining_stops_one_level_after_the_first_under_the_target():
    m = big_square(10)
    edges = [4.0, 1.0, 0.5, 0.25, 0.125]
    full = measure(m, LIGHT, (0.1, 0.1, 0.1), edges, samples=4, repeat=1).levels
    target = full[2].rms * 1.01  # max edge 1.0 is the first under it
    assert all(lv.rms >= target for lv in full[:2])
    series = measure(m, LIGHT, (0.1, 0.1, 0.1), edges, samples=4, repeat=1, target=target)
    assert [lv.max_edge for lv in series.levels] == [None, 4.0, 1.0, 0.5]
    assert series.notes == (f"2 finer level(s) not measured: max edge 1 is under rms {target:g}",)
    authored_under = measure(m, LIGHT, (0.1, 0.1, 0.1), edges, samples=4, repeat=1, target=1.0)
    assert [lv.max_edge for lv in authored_under.levels] == [None, 4.0]


def test_running_out_of_memory_on_a_level_returns_the_coarser_ones(monkeypatch):
    real = tradeoff.measure_level

    def measure_level(mesh, max_edge, *args):
        if max_edge is not None and max_edge < 1:
            raise MemoryError
        return real(mesh, max_edge, *args)

    monkeypatch.setattr(tradeoff, "measure_level", measure_level)
    series = measure(big_square(), LIGHT, (0, 0, 0), [2.0, 0.5, 0.25], samples=2, repeat=1)
    assert [lv.max_edge for lv in series.levels] == [None, 2.0]
    assert series.notes == ("max edge 0.5 and finer not measured: out of memory",)


def test_a_bad_limit_is_refused_before_anything_is_measured():
    with pytest.raises(ValueError, match=r"^max_edges:"):
        measure(big_square(), LIGHT, (0, 0, 0), [1.0, -2.0], samples=2, repeat=1)


def level(triangles, rms):
    return Level(max_edge=1.0 / triangles, triangles=triangles, vertices=triangles, rms=rms, max=rms, shade_ms=1.0)


def test_coarsest_under_target_picks_fewest_triangles_meeting_it():
    levels = [level(10, 0.5), level(40, 0.019), level(160, 0.01), level(20, 0.03)]
    assert coarsest_under(levels, 0.02).triangles == 40
    assert coarsest_under(levels, 0.6).triangles == 10
    assert coarsest_under(levels, 0.005) is None
    with pytest.raises(ValueError, match=r"^target:"):
        coarsest_under(levels, 0)
