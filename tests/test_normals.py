"""Crease-angle clustering of corners (lighting.geometry.normals), against a plain union-find."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from lighting.geometry.normals import _components, crease_clusters


def union_find(n: int, a: list[int], b: list[int]) -> list[int]:
    parent = list(range(n))

    def root(x: int) -> int:
        while parent[x] != x:
            x = parent[x]
        return x

    for x, y in zip(a, b, strict=True):
        parent[root(x)] = root(y)
    return [root(x) for x in range(n)]


@settings(derandomize=True, database=None, deadline=None, max_examples=200)
@given(
    st.integers(1, 60).flatmap(
        lambda n: st.tuples(st.just(n), st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), max_size=120))
    )
)
def test_components_partition_nodes_as_union_find_does(case):
    n, edges = case
    a, b = (np.array([e[k] for e in edges], np.int64) for k in (0, 1))
    ids = _components(n, a, b)
    reference = np.array(union_find(n, a.tolist(), b.tolist()))
    np.testing.assert_array_equal(ids[:, None] == ids[None], reference[:, None] == reference[None])
    np.testing.assert_array_equal(np.unique(ids), np.arange(len(np.unique(reference))))  # dense ids


def test_long_chain_in_reverse_order_is_one_component():
    n = 100_000
    ids = _components(n, np.arange(n - 1, 0, -1), np.arange(n - 2, -1, -1))
    np.testing.assert_array_equal(ids, np.zeros(n))


def test_corners_of_a_folded_pair_join_at_the_shared_edge_only_when_smooth():
    # two triangles (0, 1, 2) and (0, 3, 1) sharing the edge 0-1, written in opposite directions
    positions, counts = np.array([0, 1, 2, 0, 3, 1]), np.array([3, 3])
    gentle = np.array([[0.0, 0.1], [0.0, 0.0], [1.0, 1.0]])
    steep = np.array([[0.0, 1.0], [0.0, 0.0], [1.0, 0.0]])
    np.testing.assert_array_equal(crease_clusters(positions, counts, gentle, 40.0), [0, 1, 2, 0, 3, 1])
    assert len(np.unique(crease_clusters(positions, counts, steep, 40.0))) == 6
    zero_area = np.array([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])  # no normal: joins no neighbour
    assert len(np.unique(crease_clusters(positions, counts, zero_area, 40.0))) == 6
