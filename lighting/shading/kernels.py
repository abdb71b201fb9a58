"""The one compiled implementation of the lighting formula, and the loops that use it.

`attenuated_cosine` is the formula (att * ndotl of one point and one light); every
loop here (all-pairs shading, the engine's culled cell runs, the error's sample
points) calls it, in float32 on the frame's structure-of-arrays offsets, with no
fastmath: its float32 roundings are those of one plain pass per operation.

Near a light the float32 difference q - p loses its meaning (each coordinate is
rounded to 2**-25 of the mesh half-size): points within `NEAR` of a light are
evaluated again from their float64 offsets, so a light just behind a face gives 0.

Compiled with numba (`cache=True`: once per machine; numba keeps the cache next to
this file, or in the user's cache folder when the package folder is read-only).
Every function takes and returns plain numpy arrays; `light_table` lays out lights.
Each loop is compiled once, serial and without the GIL; `on_cores` runs it on both
cores over slices of its arrays from Python threads. numba's `parallel=True` would
compile every loop a second time, several times slower than the serial one (seconds
in a user's first minute) for the same speed.
Loops and scalar code only: array expressions and slicing inside a kernel cost far
more compile time than the loops they stand for.
"""

from __future__ import annotations

import math
import os
import queue
import threading
from collections.abc import Callable

import numpy as np
from numba import njit

#: Frame units (mesh half-sizes): a point this close to a light is evaluated in float64.
#: float32 differences carry an absolute error of about 2**-24 here, so beyond NEAR the
#: cosine is within 2**-16 of its exact value; within it only a few vertices per light.
NEAR = 2.0**-8
_NEAR2 = np.float32(NEAR * NEAR)
#: A triangle whose box is farther than this from every light has no sample point within NEAR.
_NEAR_BOX2 = (2 * NEAR) ** 2
#: Points per block: the block's inputs and factors stay in the first-level cache
#: while every light passes over them.
BLOCK = 512
#: Points a clustered tile's spans are widened to a multiple of: the widest float32 vector (16 lanes).
_CLUSTER_LANES = 16
#: Absolute slack (frame units, where coordinates are <= 1) on the grid's cell bounds.
_CELL_SLACK = 1e-12
#: Columns of a light table row (see `light_table`).
Q64, INV_R, FAR, FAR_DIR, FAR_ATT, COLOR, REACH = 0, 3, 4, 5, 8, 9, 12
ROW = 13

_jit = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(inline="always", **_jit)
def _frame_units(value, exponent, origin):
    """A world coordinate in a frame's units: value * 2**exponent (exact, a power of two) - origin, float64;
    inf where a point lies absurdly far away. `ShadingFrame.to_local` is the same two operations in numpy."""
    return math.ldexp(value, exponent) - origin


@njit(inline="always", **_jit)
def _is_near(q, i, far):
    """Whether the light at frame position q[i] takes the near path: every coordinate within `far`."""
    return abs(q[i, 0]) <= far and abs(q[i, 1]) <= far and abs(q[i, 2]) <= far


@njit(**_jit)
def near_flags(q, far, out):
    """out[i] = whether frame position q[i] (N, 3) takes the near path (`_is_near`)."""
    for i in range(q.shape[0]):
        out[i] = _is_near(q, i, far)


@njit(inline="always", **_jit)
def attenuated_cosine(lx, ly, lz, nx, ny, nz, neg_inv_r, one):
    """max(0, 1 - d/r) * max(0, n.L/d) for L = (lx, ly, lz), in the precision of the arguments.

    d == 0 (light on the point) gives 1: n.L/d is 0/0, taken as its limit along the normal.
    Clamped separately, so two negatives never make a positive.
    """
    zero = one - one
    d = np.sqrt(lx * lx + ly * ly + lz * lz)
    cosine = (nx * lx + ny * ly + nz * lz) / d
    if not cosine <= one:  # above 1 by rounding, or NaN at d == 0
        cosine = one
    if cosine < zero:
        cosine = zero
    att = d * neg_inv_r + one
    if not att > zero:
        att = zero
    return cosine * att


@njit(inline="always", **_jit)
def block_factors(x, y, z, nx, ny, nz, p64, ids, start, stop, light, out, first):
    """out[first:first + stop - start] = att * ndotl of points start..stop-1 under one light-table row:
    a far row (the mesh a point from there) by its direction and one attenuation, a near one by
    `near_factors` (which see for `p64` and `ids`)."""
    if light[FAR] == 0:
        near_factors(x, y, z, nx, ny, nz, p64, ids, start, stop, light, out, first)
        return
    if start < 0 or first < 0:  # never (see `near_factors`)
        return
    fx, fy, fz = np.float32(light[FAR_DIR]), np.float32(light[FAR_DIR + 1]), np.float32(light[FAR_DIR + 2])
    att = np.float32(light[FAR_ATT])
    for j in range(stop - start):
        i = start + j
        cosine = nx[i] * fx + ny[i] * fy + nz[i] * fz
        out[first + j] = (cosine if cosine > 0 else np.float32(0.0)) * att


@njit(inline="always", **_jit)
def near_factors(x, y, z, nx, ny, nz, p64, ids, start, stop, light, out, first):
    """`block_factors` of a near light-table row, the only kind the grid's kernels meet: without the far
    row's branch, which costs such a loop over a short run of points about 0.1 us a call.

    Point i's float64 offset is p64[ids[i]] (p64[i] when `ids` is empty).
    """
    if start < 0 or first < 0:  # never: tells LLVM the indices below are not negative, so numba's
        return  # wrap-around of negative indices drops out and the loops vectorise (8x faster)
    count = stop - start
    one = np.float32(1.0)
    qx, qy, qz = np.float32(light[Q64]), np.float32(light[Q64 + 1]), np.float32(light[Q64 + 2])
    neg_inv_r = -np.float32(light[INV_R])
    near = False  # a flag, not a count: numba sums integers in int64, which halves the loop's vector width
    for j in range(count):
        i = start + j
        lx, ly, lz = qx - x[i], qy - y[i], qz - z[i]
        out[first + j] = attenuated_cosine(lx, ly, lz, nx[i], ny[i], nz[i], neg_inv_r, one)
        near |= lx * lx + ly * ly + lz * lz < _NEAR2
    if not near:
        return
    for j in range(count):
        i = start + j
        lx, ly, lz = qx - x[i], qy - y[i], qz - z[i]
        if lx * lx + ly * ly + lz * lz < _NEAR2:
            v = ids[i] if len(ids) else i
            out[first + j] = np.float32(
                attenuated_cosine(
                    light[Q64] - p64[v, 0],
                    light[Q64 + 1] - p64[v, 1],
                    light[Q64 + 2] - p64[v, 2],
                    np.float64(nx[i]),
                    np.float64(ny[i]),
                    np.float64(nz[i]),
                    -light[INV_R],
                    1.0,
                )
            )


@njit(**_jit)
def near_run(x, y, z, nx, ny, nz, p64, ids, start, stop, light, out):
    """`near_factors` into out[:stop - start], as a call of its own: the grid's loops call it on their
    runs and the error's on a triangle's samples, where inlined into their long bodies it ran 10-20%
    slower."""
    near_factors(x, y, z, nx, ny, nz, p64, ids, start, stop, light, out, 0)


def _shade(x, y, z, nx, ny, nz, p64, lights, ambient, out):
    """out (V, 3) float32 = ambient + Σ color * factor over the light table, summed in table order.

    Block by block: the block's colors stay in the first-level cache while every light passes.
    """
    empty = np.empty(0, dtype=np.int64)
    count = len(x)
    for b in range((count + BLOCK - 1) // BLOCK):
        start = b * BLOCK
        size = min(BLOCK, count - start)
        factor = np.empty(BLOCK, dtype=np.float32)
        rgb = np.empty((3, BLOCK), dtype=np.float32)
        for k in range(3):
            for j in range(size):
                rgb[k, j] = np.float32(ambient[k])
        for m in range(len(lights)):
            light = lights[m]
            block_factors(x, y, z, nx, ny, nz, p64, empty, start, start + size, light, factor, 0)
            for k in range(3):
                c = np.float32(light[COLOR + k])
                for j in range(size):
                    rgb[k, j] += factor[j] * c
        for j in range(size):
            for k in range(3):
                out[start + j, k] = rgb[k, j]


shade_serial = njit(**_jit)(_shade)


@njit(inline="always", **_jit)
def _cell_index(value, lo, cell, last):
    """The cell along one axis holding `value` (float64), clipped to [0, last]: the one rule for
    the vertices and for the sphere queries, so a query finds every vertex it should."""
    t = (value - lo) / cell
    if not t > 0.0:
        t = 0.0
    if t > last:
        t = last
    return np.int64(math.floor(t))


@njit(**_jit)
def cell_counts(x, y, z, lo, cell, dims, ids, counts, start, stop):
    """For start <= i < stop: ids[i] = the cell id (z, y, x) of point i in the grid of `dims` cells of
    edge `cell` from `lo`, and counts[ids[i]] += 1. One pass; calls on disjoint ranges, each with its
    own counts, may run at the same time."""
    lo0, lo1, lo2 = lo[0], lo[1], lo[2]  # in locals: the stores to ids might alias them
    nx, ny, nz = dims[0], dims[1], dims[2]
    for i in range(start, stop):
        ix = _cell_index(np.float64(x[i]), lo0, cell, nx - 1)
        iy = _cell_index(np.float64(y[i]), lo1, cell, ny - 1)
        iz = _cell_index(np.float64(z[i]), lo2, cell, nz - 1)
        c = (iz * ny + iy) * nx + ix
        ids[i] = c
        counts[c] += 1


@njit(**_jit)
def grid_fill(ids, fill, order, start, stop):
    """order[fill[c]++] = i for start <= i < stop, c = ids[i]: the counting sort's placing pass, stable;
    calls on disjoint ranges may run at the same time when each starts its cells where the ranges
    before it end."""
    for i in range(start, stop):
        c = ids[i]
        at = fill[c]
        fill[c] = at + 1
        order[at] = i


@njit(**_jit)
def gather(source, order, target, row, start, stop):
    """target[row, j] = source[order[j]] for start <= j < stop (a gather: sequential writes)."""
    for j in range(start, stop):
        target[row, j] = source[order[j]]


@njit(inline="always", **_jit)
def _slab_gap(q, lo, cell, j):
    """Distance from q to cell slab j along one axis (0 inside), a hair short."""
    low = lo + j * cell
    return max(max(low - q, q - low - cell) - _CELL_SLACK, 0.0)


@njit(inline="always", **_jit)
def _candidates(starts, ends, runs, i):
    """How many grid points light i's cell runs hold: the points its sphere may reach."""
    candidates = 0
    for r in range(runs[i], runs[i + 1]):
        candidates += ends[r] - starts[r]
    return candidates


@njit(inline="always", **_jit)
def _row_range(offsets, dims, begin, end):
    """(first, last): the rows of cells, (z, y) ids, holding sorted positions begin <= p < end (a
    binary search each): the other rows are not looked at."""
    nx, rows = dims[0], dims[1] * dims[2]
    if begin <= 0 and end >= offsets[rows * nx]:  # every position: no search (a drag's single light)
        return 0, rows - 1
    low, high = 0, rows  # first: the first row ending after begin
    while low < high:
        middle = (low + high) // 2
        if offsets[(middle + 1) * nx] > begin:
            high = middle
        else:
            low = middle + 1
    first = low
    low, high = -1, rows - 1  # last: the last row starting before end
    while low < high:
        middle = (low + high + 1) // 2
        if offsets[middle * nx] < end:
            low = middle
        else:
            high = middle - 1
    return first, low


@njit(**_jit)
def grid_runs(lo, hi, cell, dims, offsets, centers, radii, begin, end):
    """(starts, ends, first): the runs of sorted positions whose cells sphere i overlaps, cut to the
    positions begin <= p < end (0 and the point count: all of them), are starts[r]:ends[r] for
    first[i] <= r < first[i + 1]; a negative radius asks for none.

    One run per (z, y) row of cells the sphere reaches, trimmed along x to the sphere's chord
    through that row; rows whose chord misses the points' box [lo, hi], rows outside [begin, end)
    and empty runs are dropped. Cell indices are those of the points (`_cell_index`), so the runs
    hold every point in the sphere.
    """
    first_row, last_row = _row_range(offsets, dims, begin, end)
    lights = len(radii)
    first = np.zeros(lights + 1, dtype=np.int64)
    spans = np.zeros((lights, 4), dtype=np.int64)
    bound = 0
    for i in range(lights):
        r = radii[i]
        if r >= 0:
            cy, cz = centers[i, 1], centers[i, 2]
            spans[i, 0] = _cell_index(cy - r, lo[1], cell, dims[1] - 1)
            spans[i, 1] = _cell_index(cy + r, lo[1], cell, dims[1] - 1)
            spans[i, 2] = _cell_index(cz - r, lo[2], cell, dims[2] - 1)
            spans[i, 3] = _cell_index(cz + r, lo[2], cell, dims[2] - 1)
            bound += (spans[i, 1] - spans[i, 0] + 1) * (spans[i, 3] - spans[i, 2] + 1)
    starts = np.empty(bound, dtype=np.int64)
    ends = np.empty(bound, dtype=np.int64)
    runs = 0
    for i in range(lights):
        first[i] = runs
        r = radii[i]
        if not r >= 0:
            continue
        cx, cy, cz = centers[i, 0], centers[i, 1], centers[i, 2]
        for iz in range(spans[i, 2], spans[i, 3] + 1):
            gz = _slab_gap(cz, lo[2], cell, iz)
            for iy in range(spans[i, 0], spans[i, 1] + 1):
                if not first_row <= iz * dims[1] + iy <= last_row:
                    continue
                gy = _slab_gap(cy, lo[1], cell, iy)
                room = r * r - gz * gz - gy * gy
                if not room >= 0:
                    continue
                half = np.sqrt(room)
                if cx + half < lo[0] - _CELL_SLACK or cx - half > hi[0] + _CELL_SLACK:
                    continue
                row = (iz * dims[1] + iy) * dims[0]
                run_start = max(begin, offsets[row + _cell_index(cx - half, lo[0], cell, dims[0] - 1)])
                run_end = min(end, offsets[row + _cell_index(cx + half, lo[0], cell, dims[0] - 1) + 1])
                if run_end > run_start:
                    starts[runs], ends[runs] = run_start, run_end
                    runs += 1
    first[lights] = runs
    return starts, ends, first


@njit(**_jit)
def footprints(sorted_points, order, p64, lo, hi, cell, dims, offsets, table, centers, reaches, dense_limit):
    """(kind, vertices, factors, first, visited) for the lights of `table` (near lights; light i's
    cell query is the sphere centers[i], reaches[i], see `grid_runs`):
    kind[i] 2 (dense) when its runs hold more than `dense_limit` points (not evaluated), else 1 when
    it lights a point of them (factor > 0), else 0; the vertex ids (mesh order) and factors of the
    points light i lights are vertices[first[i]:first[i + 1]], factors[...] (in run order, one array
    for all lights); visited the points evaluated."""
    starts, ends, runs = grid_runs(lo, hi, cell, dims, offsets, centers, reaches, 0, len(order))
    lights = len(reaches)
    kind = np.zeros(lights, dtype=np.int8)
    capacity = 0
    for i in range(lights):
        candidates = _candidates(starts, ends, runs, i)
        if candidates > dense_limit:
            kind[i] = 2
        else:
            capacity += candidates
    x, y, z = sorted_points[0], sorted_points[1], sorted_points[2]
    nx, ny, nz = sorted_points[3], sorted_points[4], sorted_points[5]
    vertices = np.empty(capacity, dtype=np.int32)
    factors = np.empty(capacity, dtype=np.float32)
    factor = np.empty(BLOCK, dtype=np.float32)
    first = np.zeros(lights + 1, dtype=np.int64)
    kept = 0
    visited = 0
    for i in range(lights):
        first[i] = kept
        if kind[i] == 2:
            continue
        light = table[i]
        for r in range(runs[i], runs[i + 1]):
            for start in range(starts[r], ends[r], BLOCK):
                stop = min(start + BLOCK, ends[r])
                if start < 0 or kept < 0:  # never (see `near_factors`)
                    continue
                near_run(x, y, z, nx, ny, nz, p64, order, start, stop, light, factor)
                visited += stop - start
                for j in range(stop - start):  # written always, kept if lit: no branch to mispredict
                    vertices[kept] = order[start + j]
                    factors[kept] = factor[j]
                    kept += factor[j] > 0
        kind[i] = kept > first[i]
    first[lights] = kept
    return kind, vertices, factors, first, visited


@njit(**_jit)
def cluster_kinds(lo, hi, cell, dims, offsets, centers, reaches, dense_limit, kind, places):
    """(radii, sparse, bound, dense) of the lights of a clustered frame (culling spheres centers[i], reaches[i],
    see `grid_runs`, of the lights places[i] of the list): kind[places[i]] set to 2 (dense) where light i's
    runs hold more than `dense_limit` points, as `footprints` decides, and radii[i] -1 there (not shaded
    in the tiles), reaches[i] elsewhere; sparse the count of the others; bound the points the rows of
    cells their spheres span hold, summed (at least the pairs the frame evaluates); dense the count of
    kind 2 in `kind` (these and the spheres holding the mesh). A light's bound is
    two lookups per layer of cells; its runs are counted only where that exceeds the limit."""
    lights = len(reaches)
    dense = np.zeros(lights, dtype=np.bool_)
    exact = np.full(lights, -1.0)  # the radii of the lights to count run by run (-1: none)
    nx, ny, nz = dims[0], dims[1], dims[2]
    total = 0
    counted = False
    for i in range(lights):
        r = reaches[i]
        y0 = _cell_index(centers[i, 1] - r, lo[1], cell, ny - 1)
        y1 = _cell_index(centers[i, 1] + r, lo[1], cell, ny - 1)
        z0 = _cell_index(centers[i, 2] - r, lo[2], cell, nz - 1)
        z1 = _cell_index(centers[i, 2] + r, lo[2], cell, nz - 1)
        points = 0
        for iz in range(z0, z1 + 1):
            points += offsets[(iz * ny + y1 + 1) * nx] - offsets[(iz * ny + y0) * nx]
        total += points
        if points > dense_limit:
            exact[i] = r
            counted = True
    if counted:
        starts, ends, runs = grid_runs(lo, hi, cell, dims, offsets, centers, exact, 0, offsets[len(offsets) - 1])
        for i in range(lights):
            dense[i] = exact[i] >= 0 and _candidates(starts, ends, runs, i) > dense_limit
    radii = reaches.copy()
    sparse = lights
    for i in range(lights):
        if dense[i]:
            kind[places[i]] = 2
            radii[i] = -1.0
            sparse -= 1
    dense_lights = 0
    for i in range(len(kind)):
        dense_lights += kind[i] == 2
    return radii, sparse, total, dense_lights


@njit(**_jit)
def lit_kinds(kind, places, radii, lit):
    """After a clustered frame: kind[places[m]] = 1 for each shaded light (radii[m] >= 0) a core's piece
    found lighting a point (lit[c, m], one row per piece); returns how many lights light nothing (kind 0)."""
    for m in range(len(places)):
        if radii[m] >= 0:
            for c in range(lit.shape[0]):
                if lit[c, m]:
                    kind[places[m]] = 1
                    break
    unreached = 0
    for i in range(len(kind)):
        unreached += kind[i] == 0
    return unreached


@njit(**_jit)
def cluster_shade(
    sorted_points, order, p64, lo, hi, cell, dims, offsets, table, centers, radii, tile, was_lit, base, out,
    lit, pieces_per_tile, low, high,
):  # fmt: skip
    """For the tiles low <= t < high of `tile` consecutive sorted positions: the runs of the lights
    (culling spheres centers[m], radii[m]; -1 for a light not to shade) cut to them (`grid_runs`),
    binned into the tiles in light order, pieces_per_tile[t] their count; then each point's local layer
    value summed from zero over the pieces of its tile in light order, float64(factor) * color in float64
    (the sum `accumulate` makes of the same lights' footprints, bit for bit), and its output row base +
    that sum as `write_all` writes it after a re-sum (rounding bound 0); lit[m] = 1 where light m lights
    a point. A tile with no piece whose was_lit[t] is 0 (its rows hold the base already) is left alone.
    The sums are not kept: the local layer is not written. Returns the pairs evaluated (the runs'
    points) and the tiles written. Calls on disjoint tile ranges, each with its own `lit`, may run at the
    same time.

    A light's pieces in a tile are evaluated as one span, widened to whole vectors (`_CLUSTER_LANES`)
    inside the tile: the points the widening adds lie outside its culling sphere, so they add +0.0 to
    their sums, which leaves them as they were, and the loops run whole vectors."""
    count = len(order)
    starts, ends, runs = grid_runs(lo, hi, cell, dims, offsets, centers, radii, low * tile, min(high * tile, count))
    tiles = high - low
    first = np.zeros(tiles + 1, dtype=np.int64)  # tile low + u's pieces: first[u] <= p < first[u + 1]
    visited = 0
    for r in range(runs[len(radii)]):
        visited += ends[r] - starts[r]
        for t in range(starts[r] // tile, (ends[r] - 1) // tile + 1):
            first[t - low + 1] += 1
    for u in range(tiles):
        pieces_per_tile[low + u] = first[u + 1]
        first[u + 1] += first[u]
    pieces = np.empty((first[tiles], 3), dtype=np.int64)  # light, start, stop: a run cut at a tile's bounds
    fill = first[:tiles].copy()
    for m in range(len(radii)):
        for r in range(runs[m], runs[m + 1]):
            for t in range(starts[r] // tile, (ends[r] - 1) // tile + 1):
                p = fill[t - low]
                pieces[p, 0], pieces[p, 1], pieces[p, 2] = m, max(starts[r], t * tile), min(ends[r], (t + 1) * tile)
                fill[t - low] = p + 1
    x, y, z = sorted_points[0], sorted_points[1], sorted_points[2]
    nx, ny, nz = sorted_points[3], sorted_points[4], sorted_points[5]
    lanes = _CLUSTER_LANES
    factor = np.empty(tile, dtype=np.float32)
    acc = np.empty((3, tile), dtype=np.float64)  # indexed in two dimensions: a row view made in a loop costs
    written = 0
    for u in range(tiles):  # its reference counting at every pass
        t = low + u
        if first[u + 1] == first[u] and was_lit[t] == 0:
            continue
        written += 1
        begin = t * tile
        size = min(begin + tile, count) - begin
        if begin < 0:  # never (see `near_factors`)
            continue
        for k in range(3):
            for j in range(size):
                acc[k, j] = 0.0
        p = first[u]
        while p < first[u + 1]:
            m, start, stop = pieces[p, 0], pieces[p, 1], pieces[p, 2]
            p += 1
            while p < first[u + 1] and pieces[p, 0] == m:  # the light's other runs in this tile
                stop = pieces[p, 2]
                p += 1
            low_j = (start - begin) // lanes * lanes
            high_j = min(size, (stop - begin + lanes - 1) // lanes * lanes)
            if low_j < 0 or m < 0:  # never
                continue
            near_run(x, y, z, nx, ny, nz, p64, order, begin + low_j, begin + high_j, table[m], factor)
            span = high_j - low_j
            for k in range(3):  # one channel a loop: the loop's two arrays are told apart, so it vectorises
                color = table[m, COLOR + k]
                for j in range(span):
                    acc[k, low_j + j] += np.float64(factor[j]) * color
            if not lit[m]:  # found lit once, in any tile: not looked for again
                for j in range(span):
                    if factor[j] > 0:
                        lit[m] = 1
                        break
        _write_tile(out, base, order, acc, begin, size)
    return visited, written


@njit(inline="always", **_jit)
def _write_tile(out, base, order, acc, begin, size):
    """out[order[begin + j]] = base + float32(acc[:, j]) for j < size: `_plus_local` with a bound of 0, the
    ambient's row read once when the base is one row (the sums are >= 0: a zero sum adds +0.0 either way)."""
    if base.shape[0] == 1:
        b0, b1, b2 = base[0, 0], base[0, 1], base[0, 2]
        for j in range(size):
            v = order[begin + j]
            out[v, 0] = b0 + np.float32(acc[0, j])
            out[v, 1] = b1 + np.float32(acc[1, j])
            out[v, 2] = b2 + np.float32(acc[2, j])
        return
    for j in range(size):
        v = order[begin + j]
        out[v, 0] = base[v, 0] + np.float32(acc[0, j])
        out[v, 1] = base[v, 1] + np.float32(acc[1, j])
        out[v, 2] = base[v, 2] + np.float32(acc[2, j])


@njit(**_jit)
def clamped_inverse(scale, radius, largest):
    """scale / radius, clamped to `largest` (the float32 range the kernels read an inverse radius in)."""
    return min(scale / radius, largest)


@njit(**_jit)
def near_rows(table, q, radii, colors, scale, largest):
    """Fill `table` (L, ROW) float64, zeros, with the light-table rows of near lights at frame positions
    q (L, 3): inverse radius scale / r clamped to `largest` (the float32 range), reach r / scale,
    colors (L, 3); compiled because the engine builds one for each light moved, every frame (the
    table is made by the caller: a kernel making a 2-d array takes ~30 ms longer to load)."""
    for i in range(len(radii)):
        for k in range(3):
            table[i, Q64 + k] = q[i, k]
            table[i, COLOR + k] = colors[i, k]
        table[i, INV_R] = clamped_inverse(scale, radii[i], largest)
        table[i, REACH] = radii[i] / scale


@njit(**_jit)
def spheres(table, half_extent, margin, slack):
    """(centers, reaches, culled) of near light-table rows as the kernels see them: float32 centers,
    the float32 radius widened by `margin` (relative) and `slack` (absolute), infinite for an inverse
    radius of 0; culled where the sphere does not hold the whole box of half sizes `half_extent`
    around the frame's centre (the light needs its vertices found)."""
    count = len(table)
    centers = np.empty((count, 3))
    reaches = np.empty(count)
    culled = np.empty(count, dtype=np.bool_)
    for i in range(count):
        corner = 0.0
        for k in range(3):
            c = np.float64(np.float32(table[i, Q64 + k]))
            centers[i, k] = c
            side = abs(c) + half_extent[k]
            corner += side * side
        inv_radius = np.float64(np.float32(table[i, INV_R]))
        reaches[i] = (1 + margin) / inv_radius + slack if inv_radius > 0 else np.inf
        culled[i] = np.sqrt(corner) > reaches[i]
    return centers, reaches, culled


@njit(**_jit)
def placed_lights(positions, radii, colors, exponent, origin, far, scale, largest, half_extent, margin, slack):
    """(nearby, table, centers, reaches, culled) of lights at world `positions` (L, 3) in one call, as
    `ShadingFrame.to_local`, `near_flags`, `near_rows` and `spheres` give them one after the other:
    whether each is near, their light-table rows, culling spheres and whether the sphere misses part of
    the mesh (meaningless for far lights). The arguments after the colors are the engine's `Placing`.
    One call where those four, with numpy's indexing between them, cost a clustered frame ~0.2 ms."""
    count = len(radii)
    q = np.empty((count, 3))
    for i in range(count):
        for k in range(3):
            q[i, k] = _frame_units(positions[i, k], exponent, origin[k])
    nearby = np.empty(count, dtype=np.bool_)
    near_flags(q, far, nearby)
    table = np.zeros((count, ROW))
    near_rows(table, q, radii, colors, scale, largest)
    centers, reaches, culled = spheres(table, half_extent, margin, slack)
    return nearby, table, centers, reaches, culled


@njit(**_jit)
def placed_kinds(numbers, exponent, origin, far, scale, largest, half_extent, margin, slack):
    """(kind, places, table, centers, reaches, far_lights) of lights given by their numbers (L, 8), the
    rows of `light.light_numbers` (world position in columns 0-2, color 3-5, radius 6), placed and
    culled by `placed_lights` (the arguments after the numbers are the engine's `Placing`): kind 2 for a
    sphere holding the whole mesh, -1 for a far light (the mesh a point from there: lit whole or not at
    all, which its direction tells, `shade.reaches_box`), else 0; `places` the others, the lights whose
    vertices must be searched, with their light-table rows and culling spheres; far_lights the -1s.
    The columns are split here: three numpy copies cost a frame's cold caches tens of microseconds."""
    count = numbers.shape[0]
    positions, radii, colors = np.empty((count, 3)), np.empty(count), np.empty((count, 3))
    for i in range(count):
        for k in range(3):
            positions[i, k] = numbers[i, k]
            colors[i, k] = numbers[i, 3 + k]
        radii[i] = numbers[i, 6]
    nearby, table, centers, reaches, culled = placed_lights(
        positions, radii, colors, exponent, origin, far, scale, largest, half_extent, margin, slack
    )
    kind = np.zeros(count, dtype=np.int8)
    searched = 0
    far_lights = 0
    for i in range(count):
        if not nearby[i]:
            kind[i] = -1
            far_lights += 1
        elif not culled[i]:
            kind[i] = 2
        else:
            searched += 1
    places = np.empty(searched, dtype=np.int64)
    k = 0
    for i in range(count):
        if nearby[i] and culled[i]:
            places[k] = i
            k += 1
    if searched == count:
        return kind, places, table, centers, reaches, far_lights
    return kind, places, table[places], centers[places], reaches[places], far_lights


@njit(**_jit)
def changed_rows(numbers, before, kept):
    """The indices i < kept whose rows numbers[i] and before[i] (`light.light_numbers`) differ in any
    column, in increasing order: which lights of a long list changed since the last update, by value
    (`FrameEngine._unmatched_many`), in one pass where numpy's compares and reductions cost tens of
    microseconds each in a frame's cold caches."""
    changed = np.empty(kept, dtype=np.int64)
    m = 0
    for i in range(kept):
        for k in range(numbers.shape[1]):
            if numbers[i, k] != before[i, k]:
                changed[m] = i
                m += 1
                break
    return changed[:m]


@njit(**_jit)
def accumulate(layer, vertices, factors, color, low, high):
    """layer[v, k] += float64(factor) * color[k] for each (v, factor) with low <= v < high, k = r, g, b,
    in order (float64): calls on disjoint vertex ranges may run at the same time."""
    for j in range(len(vertices)):
        v = vertices[j]
        if low <= v < high:
            _add_row(layer, v, factors[j], color)


@njit(**_jit)
def accumulate_all(layer, vertices, factors, first, colors, low, high):
    """`accumulate` for many footprints in one call: footprint d is vertices[first[d]:first[d + 1]] and
    the same rows of `factors`, times colors[d] (D, 3), in order (so bit-identical to one call each)."""
    for d in range(len(colors)):
        color = colors[d]
        for j in range(first[d], first[d + 1]):
            v = vertices[j]
            if low <= v < high:
                _add_row(layer, v, factors[j], color)


@njit(inline="always", **_jit)
def _add_row(layer, v, factor, color):
    """layer[v] += float64(factor) * color, channel by channel (float64)."""
    f = np.float64(factor)
    layer[v, 0] += f * color[0]
    layer[v, 1] += f * color[1]
    layer[v, 2] += f * color[2]


@njit(inline="always", **_jit)
def _layered(base, local, k, v, bound):
    """base + local as float32, local taken as 0 within its rounding bound: it holds sums
    of non-negative terms, so a value within the bound of 0 is 0 up to rounding. A base of
    one row is every vertex's (the ambient alone)."""
    return _plus_local(base, k, v, local[v, k], bound)


@njit(inline="always", **_jit)
def _plus_local(base, k, v, extra, bound):
    """`_layered` of a local layer value `extra` of vertex v, channel k. The choice made in float64 and
    then rounded, the same number as rounding first: one select where choosing between float32 values
    took three instructions (a quarter of a drag's row edit)."""
    row = v if base.shape[0] > 1 else 0
    return base[row, k] + np.float32(extra if extra > bound else 0.0)


@njit(**_jit)
def write_all(out, base, local, bound):
    """out (V, 3) = base + local of every vertex (base (V, 3) or one row for all)."""
    for v in range(out.shape[0]):
        for k in range(3):
            out[v, k] = _layered(base, local, k, v, bound)


@njit(**_jit)
def write_rows(out, base, local, bound, vertices):
    """out (V, 3) = base + local on these rows only."""
    for j in range(len(vertices)):
        v = vertices[j]
        for k in range(3):
            out[v, k] = _layered(base, local, k, v, bound)


def _triangle_errors(
    triangles, x, y, z, nx, ny, nz, p64, displayed, weights, bary32, lights, ambient, mean_square, largest
):
    """Per triangle t (rows of `triangles`, corner ids): the mean of e² over its sample points and
    the largest e; where no light reaches its box, -1 and 0 (not sampled).

    weights (S, 3) float64: the barycentrics of the sample points; bary32 (2, S) float32 their first
    two, contiguous (made by the caller: array expressions compile slowly). Points and normals are
    interpolated as v2 + b0 (v0 - v2) + b1 (v1 - v2), exact where the corners agree; where the
    interpolated normal vanishes the point faces nowhere and gets ambient only.
    One triangle at a time, its samples in one row per quantity, each stage one loop over the samples
    (several rows per loop: fewer passes, and LLVM vectorises them); the sums of two triangles at once.
    """
    samples = weights.shape[0]
    empty = np.empty(0, dtype=np.int64)
    triangle_count = triangles.shape[0]
    points = np.empty((6, samples), dtype=np.float32)
    here = np.empty((samples, 3), dtype=np.float64)
    rgb = np.empty((3, samples), dtype=np.float32)
    factor = np.empty(samples, dtype=np.float32)
    facing = np.empty(samples, dtype=np.bool_)
    values = np.empty((9, 3), dtype=np.float32)  # per quantity: v2, v0 - v2, v1 - v2
    reach = np.empty(len(lights), dtype=np.bool_)
    errors = np.empty((2, samples), dtype=np.float32)  # e of two lit triangles, summed together
    pending = -1  # the lit triangle whose e wait in errors[0] for a second one's
    for t in range(triangle_count):
        corner = triangles[t]
        exact = False  # a light within NEAR of the triangle's box: its points need float64 offsets
        reached = False
        for m in range(len(lights)):
            gap2 = _gap2(lights[m], p64, corner)
            reach[m] = gap2 < lights[m, REACH] * lights[m, REACH]
            reached |= reach[m]
            exact |= gap2 < _NEAR_BOX2
        if not reached:
            mean_square[t] = -1.0
            largest[t] = 0.0
            continue
        for k, source in enumerate((x, y, z, nx, ny, nz)):
            c = source[corner[2]]
            values[k, 0], values[k, 1], values[k, 2] = c, source[corner[0]] - c, source[corner[1]] - c
        for k in range(3):
            c = displayed[corner[2], k]
            values[6 + k, 0], values[6 + k, 1] = c, displayed[corner[0], k] - c
            values[6 + k, 2] = displayed[corner[1], k] - c
        w0, w1 = bary32[0], bary32[1]
        # one loop per stage over the sample rows, the corner values in locals: LLVM cannot tell the
        # work buffers apart, so it would reload values[k, :] at every sample and not vectorise
        px, py, pz, qx, qy, qz = points[0], points[1], points[2], points[3], points[4], points[5]
        cx, ax, bx = values[0, 0], values[0, 1], values[0, 2]
        cy, ay, by = values[1, 0], values[1, 1], values[1, 2]
        cz, az, bz = values[2, 0], values[2, 1], values[2, 2]
        for s in range(samples):
            px[s] = cx + w0[s] * ax + w1[s] * bx
            py[s] = cy + w0[s] * ay + w1[s] * by
            pz[s] = cz + w0[s] * az + w1[s] * bz
        cx, ax, bx = values[3, 0], values[3, 1], values[3, 2]
        cy, ay, by = values[4, 0], values[4, 1], values[4, 2]
        cz, az, bz = values[5, 0], values[5, 1], values[5, 2]
        for s in range(samples):
            ux = cx + w0[s] * ax + w1[s] * bx
            uy = cy + w0[s] * ay + w1[s] * by
            uz = cz + w0[s] * az + w1[s] * bz
            length = np.sqrt(ux * ux + uy * uy + uz * uz)
            facing[s] = length > 0
            scale = length if length > 0 else np.float32(1.0)
            qx[s], qy[s], qz[s] = ux / scale, uy / scale, uz / scale
        if exact:
            for s in range(samples):
                for k in range(3):
                    a, b, c = p64[corner[0], k], p64[corner[1], k], p64[corner[2], k]
                    here[s, k] = c + weights[s, 0] * (a - c) + weights[s, 1] * (b - c)
        red, green, blue = rgb[0], rgb[1], rgb[2]
        ar, ag, ab = np.float32(ambient[0]), np.float32(ambient[1]), np.float32(ambient[2])
        for s in range(samples):
            red[s], green[s], blue[s] = ar, ag, ab
        for m in range(len(lights)):
            if reach[m]:
                light = lights[m]
                if light[FAR] == 0:
                    near_run(px, py, pz, qx, qy, qz, here, empty, 0, samples, light, factor)
                else:
                    block_factors(px, py, pz, qx, qy, qz, here, empty, 0, samples, light, factor, 0)
                cr, cg, cb = np.float32(light[COLOR]), np.float32(light[COLOR + 1]), np.float32(light[COLOR + 2])
                for s in range(samples):
                    f = factor[s] if facing[s] else np.float32(0.0)
                    red[s] += f * cr
                    green[s] += f * cg
                    blue[s] += f * cb
        error = errors[0] if pending < 0 else errors[1]
        c0, a0, b0 = values[6, 0], values[6, 1], values[6, 2]
        c1, a1, b1 = values[7, 0], values[7, 1], values[7, 2]
        c2, a2, b2 = values[8, 0], values[8, 1], values[8, 2]
        zero, one = np.float32(0.0), np.float32(1.0)
        for s in range(samples):
            e = max(zero, abs(c0 + w0[s] * a0 + w1[s] * b0 - min(max(red[s], zero), one)))
            e = max(e, abs(c1 + w0[s] * a1 + w1[s] * b1 - min(max(green[s], zero), one)))
            error[s] = max(e, abs(c2 + w0[s] * a2 + w1[s] * b2 - min(max(blue[s], zero), one)))
        if pending < 0:
            pending = t
        else:
            _pair_sums(errors[0], errors[1], pending, t, mean_square, largest)
            pending = -1
    if pending >= 0:
        _pair_sums(errors[0], errors[0], pending, pending, mean_square, largest)


@njit(inline="always", **_jit)
def _pair_sums(e, f, a, b, mean_square, largest):
    """mean_square and largest of triangles a and b from their e per sample point, e and f: each sum
    in sample order as alone, the two interleaved so that their additions overlap."""
    total_a, total_b = 0.0, 0.0
    worst_a, worst_b = np.float32(0.0), np.float32(0.0)
    for s in range(e.shape[0]):
        total_a += np.float64(e[s]) * np.float64(e[s])
        total_b += np.float64(f[s]) * np.float64(f[s])
        worst_a, worst_b = max(worst_a, e[s]), max(worst_b, f[s])
    mean_square[a], largest[a] = total_a / e.shape[0], worst_a
    mean_square[b], largest[b] = total_b / e.shape[0], worst_b


@njit(inline="always", **_jit)
def _gap2(light, p64, corner):
    """Squared distance from the light to the triangle's box (frame units); far lights: 0 if they light
    the mesh at all, else inf."""
    if light[FAR] != 0:
        return 0.0 if light[FAR_ATT] > 0 else np.inf
    gap2 = 0.0
    for k in range(3):
        a, b, c = p64[corner[0], k], p64[corner[1], k], p64[corner[2], k]
        q = light[Q64 + k]
        g = q - min(max(q, min(a, b, c)), max(a, b, c))
        gap2 += g * g
    return gap2


@njit(**_jit)
def moved(
    position, radius, color,
    exponent, origin, far, scale, largest, half_extent, margin, slack,
    sorted_points, order, p64, lo, hi, cell, dims, offsets, dense_limit,
    out, base, local, bound, old_vertices, old_factors, old_color, held, stamps, stamp,
):  # fmt: skip
    """A drag's frame in one call, for one light moved to world `position` (3,), of `radius` and `color`;
    the placing in the frame (`engine.Placing`), the grid (`grid.GridArrays`) and the culling limit, then the
    engine's layers, the light's old footprint and color (negative), whether that footprint is `held` out
    of the local layer (the frames of a drag leave the dragged light out of it), and the rows' marks with
    this frame's mark, each group in its record's order.
    The light placed as `placed_lights` places it; when near, `footprints`; when it lights a point and is
    not dense (kind 1): unless held, the old footprint removed from the local layer (+= old_color, negative,
    times its factors) and its rows rewritten; the new footprint's rows marked and written as base + local +
    color times its factors, the layer left as it is (`_held_rows`); when held, the old footprint's rows
    the new one left rewritten as base + local (`_left_rows`). Every row rounded as `write_rows` rounds,
    with the bound `bound`. Otherwise nothing is written, and kind is 2 for a sphere holding the whole mesh,
    3 for a far light. Returns (kind, vertices, factors, held_bytes, visited, written): what `footprints`
    returns for the light (its kind a scalar, its lit vertices and factors, views of arrays of `held_bytes`
    in all, its candidates' room) and the output rows written."""
    positions = np.empty((1, 3))
    colors = np.empty((1, 3))
    for k in range(3):
        positions[0, k], colors[0, k] = position[k], color[k]
    nearby, table, centers, reaches, culled = placed_lights(
        positions, np.full(1, radius), colors, exponent, origin, far, scale, largest, half_extent, margin, slack
    )
    if not (nearby[0] and culled[0]):
        return 2 if nearby[0] else 3, np.empty(0, dtype=np.int32), np.empty(0, dtype=np.float32), 0, 0, 0
    kind, vertices, factors, first, visited = footprints(
        sorted_points, order, p64, lo, hi, cell, dims, offsets, table, centers, reaches, dense_limit
    )
    lit = first[1]
    written = 0
    if kind[0] == 1:
        if not held:
            _edit_rows(out, base, local, bound, old_vertices, old_factors, len(old_vertices), old_color)
            written += len(old_vertices)
        _held_rows(out, base, local, bound, vertices, factors, lit, color, stamps, stamp)
        written += lit
        if held:
            written += _left_rows(out, base, local, bound, old_vertices, stamps, stamp)
    return kind[0], vertices[:lit], factors[:lit], vertices.nbytes + factors.nbytes, visited, written


@njit(**_jit)
def _edit_rows(out, base, local, bound, vertices, factors, count, color):
    """local[v] += factor * color for the first `count` (v, factor), float64, each row of out then
    rewritten as `write_rows` does, from the sums still in registers (reading them back from the layer cost
    10%). A call of its own: inlined into `moved`'s long body it ran 2x slower."""
    for j in range(count):
        v = vertices[j]
        if v < 0:  # never (see `near_factors`)
            return
        f = np.float64(factors[j])
        for k in range(3):
            extra = local[v, k] + f * color[k]
            local[v, k] = extra
            out[v, k] = _plus_local(base, k, v, extra, bound)


@njit(**_jit)
def _held_rows(out, base, local, bound, vertices, factors, count, color, stamps, stamp):
    """out[v] = base + (local[v] + factor * color) for the first `count` (v, factor), as `write_rows`
    rounds, the local layer read, not written (the sum `accumulate` would store: a light held out of the
    layer shows as if added to it); each row marked with `stamp` in `stamps`."""
    for j in range(count):
        v = vertices[j]
        if v < 0:  # never (see `near_factors`)
            return
        f = np.float64(factors[j])
        stamps[v] = stamp
        for k in range(3):
            out[v, k] = _plus_local(base, k, v, local[v, k] + f * color[k], bound)


@njit(**_jit)
def _left_rows(out, base, local, bound, vertices, stamps, stamp):
    """out[v] = base + local[v] for the rows of `vertices` not marked with `stamp` (those a held light
    left: the rows it still lights were just written), as `write_rows` rounds; how many were written."""
    written = 0
    for j in range(len(vertices)):
        v = vertices[j]
        if v < 0:  # never (see `near_factors`)
            return written
        if stamps[v] != stamp:
            written += 1
            for k in range(3):
                out[v, k] = _layered(base, local, k, v, bound)
    return written


triangle_errors_serial = njit(**_jit)(_triangle_errors)


def _cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def cores() -> int:
    """The most pieces `on_cores` splits a task into: the cores this process may run on."""
    return _cores()


#: Per calling thread, the queues of the threads `on_cores` hands pieces to (one per core but the caller's),
#: made by that thread on first use: they inherit its CPU priority (the viewer's error worker runs niced,
#: its frames do not), so shared helpers would run one caller's work at the other's priority.
_helpers = threading.local()


def _helper(pieces: queue.SimpleQueue) -> None:
    """A helper thread: runs each piece it is handed, then releases the piece's lock; an error is kept
    for the caller, which raises it."""
    while True:
        task, start, stop, done, errors = pieces.get()
        try:
            task(start, stop)
        except BaseException as error:  # handed over to the caller
            errors.append(error)
        finally:
            done.release()


def _helper_queues(count: int) -> list[queue.SimpleQueue]:
    """The calling thread's helpers' queues, at least `count`: the threads made on first need."""
    queues = getattr(_helpers, "queues", None)
    if queues is None:
        queues = _helpers.queues = []
    while len(queues) < count:
        pieces: queue.SimpleQueue = queue.SimpleQueue()
        threading.Thread(target=_helper, args=(pieces,), name="lighting-kernel", daemon=True).start()
        queues.append(pieces)
    return queues


def on_cores(task: Callable[[int, int], None], count: int, align: int = BLOCK) -> None:
    """task(start, stop) over [0, count) in one piece per core, run at the same time.

    The pieces start at multiples of `align` (the kernels' block), so each point is
    computed exactly as in one serial call: the result is bit-identical. The caller
    runs the first piece; the kernels release the GIL, so the pieces overlap. A piece is
    handed to its helper thread through a queue and a lock, both in C: a thread pool's
    futures cost the hand-over some 60 us in a frame's cold caches.
    """
    cores = _cores()
    step = -(-count // cores)
    step = max(align, -(-step // align) * align)
    pieces = [(start, min(start + step, count)) for start in range(0, count, step)]
    if len(pieces) <= 1:
        task(0, count)
        return
    errors: list[BaseException] = []
    waits = []
    for helper, (start, stop) in zip(_helper_queues(len(pieces) - 1), pieces[1:], strict=False):
        done = threading.Lock()
        done.acquire()
        helper.put((task, start, stop, done, errors))
        waits.append(done)
    try:
        task(*pieces[0])
    finally:
        for done in waits:
            done.acquire()
    if errors:
        raise errors[0]


def rows(task: Callable[[int, int], None], count: int, work: int, threshold: int, align: int = BLOCK) -> None:
    """task(start, stop) over [0, count): on every core (`on_cores`) when `work` reaches `threshold`
    (below it waking the other threads costs more than they save), else in one call."""
    if work >= threshold:
        on_cores(task, count, align)
    else:
        task(0, count)
