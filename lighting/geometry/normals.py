"""Smooth vertex normals split at a crease angle, for meshes whose file gives no normals.

Two polygons that share an edge are smooth across it when their normals differ by less than
the crease angle: a cube (90 degrees at every edge) stays sharp, a scanned surface (a few
degrees between neighbours) becomes smooth. The corners of the polygons around a position
fall into clusters joined across smooth edges; each cluster becomes one vertex whose normal is
the area-weighted sum of its polygons' normals. Everything is vectorised: the clusters are the
connected components of a graph of corners, found by label hooking and pointer jumping.
"""

from __future__ import annotations

import numpy as np

#: Largest angle (degrees) between neighbouring polygons still shaded smooth across their edge:
#: above the 10-30 degrees between faces of scanned or subdivided surfaces, below the 90 of a
#: box and the 45 of a chamfer, so hard edges stay hard.
CREASE_DEGREES = 40.0


def crease_clusters(positions: np.ndarray, counts: np.ndarray, face_normals: np.ndarray, crease: float) -> np.ndarray:
    """Per corner, a cluster id (0..K-1): corners at one position joined across smooth edges.

    `positions` holds each corner's position index, polygon after polygon (`counts` corners
    each); `face_normals` is (3, F), any length (zero for a zero-area polygon, which joins
    no neighbour). Edges are the polygons' own sides (not their fan triangles); an edge met
    by more than two polygons joins them in the order they come.
    """
    corners = len(positions)
    start = np.cumsum(counts) - counts
    face = np.repeat(np.arange(len(counts)), counts)
    following = np.arange(corners) + 1
    last = start + counts - 1
    following[last] = start  # each corner's side runs to the next corner of its polygon
    p, q = positions, positions[following]
    side = np.flatnonzero(p != q)  # a side from a position to itself has no direction
    edge = np.minimum(p[side], q[side]) * (int(positions.max()) + 1) + np.maximum(p[side], q[side])
    order = np.argsort(edge)
    side, edge = side[order], edge[order]
    pair = np.flatnonzero(edge[1:] == edge[:-1])  # sides i, i+1 on one edge
    a, b = side[pair], side[pair + 1]

    unit = _unit(face_normals)
    fa, fb = face[a], face[b]
    cosine = unit[0, fa] * unit[0, fb] + unit[1, fa] * unit[1, fb] + unit[2, fa] * unit[2, fb]
    smooth = cosine >= np.cos(np.radians(crease))
    a, b = a[smooth], b[smooth]
    # join the corners at each end of the shared edge: a's start with b's start or b's end
    same = p[a] == p[b]
    ends_a = np.r_[a, following[a]]
    ends_b = np.r_[np.where(same, b, following[b]), np.where(same, following[b], b)]
    return _components(corners, ends_a, ends_b)


def _unit(normals: np.ndarray) -> np.ndarray:
    """(3, F) normals scaled to length 1, zero where zero; exact for subnormal lengths."""
    largest = np.abs(normals).max(axis=0)
    scaled = np.ldexp(normals, -np.frexp(largest)[1])
    length = np.sqrt((scaled**2).sum(axis=0))
    return np.divide(scaled, length, out=np.zeros_like(scaled), where=length > 0)


def _components(n: int, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Dense connected-component ids (0..K-1) of n nodes joined by edges a[i]-b[i].

    Each round hooks the larger root of every edge onto the smaller and then jumps pointers
    until every node names its root; labels only decrease, so it ends, in few rounds for
    the short chains around a mesh vertex.
    """
    parent = np.arange(n)
    while True:
        ra, rb = parent[a], parent[b]
        differ = ra != rb
        if not differ.any():
            break
        np.minimum.at(parent, np.maximum(ra, rb)[differ], np.minimum(ra, rb)[differ])
        while True:
            grand = parent[parent]
            if (grand == parent).all():
                break
            parent = grand
    root = parent == np.arange(n)
    return (np.cumsum(root) - 1)[parent]
