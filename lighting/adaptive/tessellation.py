"""Adaptive tessellation: the authored mesh refined only where the lights' pools need it.

A forest of bisection trees, one per authored triangle (newest-vertex bisection). Each triangle
keeps its corners newest vertex first, (v0, v1, v2): it splits at the midpoint m of its
refinement edge v1-v2 into (m, v0, v1) and (m, v2, v0), each with the edge opposite m as its own
refinement edge, winding kept. An authored triangle's refinement edge is its longest (ties broken
by the welded vertex ids, the same from both sides), the marking under which the forced splits
below always end (Mitchell 1991).

Conforming: a triangle splits together with every triangle that shares its refinement edge
(found by welded position, so a normal or uv seam splits both sides at the same float64 midpoint);
a neighbour whose own refinement edge differs is split first, which turns the shared edge into
its child's refinement edge. No new vertex ever hangs. The authored mesh's own borders and
T-junctions stay as they are: an edge no other triangle shares splits alone.

Coarsening: the triangles split at one midpoint (two, or one on a border) merge back into their
parents when all their children are leaves and every parent's estimated error is under
`MERGE_FRACTION` of the target: between that and the target nothing changes (hysteresis), so a
light at rest gives a still mesh. Trees and midpoints are kept once made: splitting again revives
the same children and vertices, so memory grows with the area ever refined, not with time.

Incremental: an update revisits only the leaves whose boxes meet the spheres of the lights that
changed (old and new places) or were added or removed, and the parents of those; all of them when
the ambient changes. Refinement goes in rounds, the worst estimate first, within the triangle
budget of the report (`triangle_budget`): a split that would overshoot it is undone and the
update says the target was not reached (`AdaptiveStats.reached`). The result's arrays are kept and
patched where leaves changed (`_Result`), then copied once into the new mesh: no pass in Python or
numpy over the whole mesh, only the copy at memory speed.

New vertices: positions at float64 midpoints, normals interpolated and normalised, uvs linear,
as `subdivide` makes them: the surface, its silhouette and its texture are the authored ones.
"""

from __future__ import annotations

import heapq
import time
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace
from itertools import chain

import numpy as np

from ..geometry.subdivide import _MIN_STEPS, _half_lengths, _mid_normals
from ..light import PointLight, color_vector, positive_finite
from ..measuring.error import SAMPLES, _light_list
from ..measuring.estimate import SLACK, corner_mesh, triangle_errors
from ..measuring.tradeoff import triangle_budget
from ..mesh import Mesh, ShadingFrame, safe_norm

#: Siblings merge when their parents' estimate is under this fraction of the target: a resting
#: light leaves every triangle between it and the target, where neither a split nor a merge happens.
MERGE_FRACTION = 0.5
#: Refinement splits, before estimating their children, every leaf within this factor of the worst
#: estimate left: the worst go first (what a binding budget keeps) in a few batched estimates.
BAND = 0.5
#: The node grid's cells per axis over the mesh's box (`_NodeGrid`): a small light's sphere meets a few
#: cells of a few dozen nodes each, where testing every node's box cost milliseconds at 75k nodes.
GRID_CELLS = 64
#: Bisections below an authored triangle at most: 2**-30 of its edge, far below any pool worth drawing
#: (a radius of 1e-6 of the face needs about 40), and a bound on any stiff case.
MAX_DEPTH = 64
#: The result's midpoint rows no leaf uses (kept for a revival) are dropped, the arrays built afresh, past
#: this fraction of the rows: a drag's trail is shed every few dozen updates, its cost spread thin.
HOLES = 0.25


@dataclass(frozen=True)
class AdaptiveStats:
    """What the last `update` did and whether it met the target."""

    triangles: int
    vertices: int
    splits: int  # triangles split (forced ones included)
    merges: int  # triangles merged back into their parents
    revisited: int  # triangles whose estimate was computed again
    worst: float  # the largest estimate over the result's triangles
    reached: bool  # every triangle's estimate is within max_error
    milliseconds: float  # the update's wall time, refinement and the result mesh included


class _Rows:
    """A growable (n, width) array: appends amortised by doubling."""

    def __init__(self, rows: np.ndarray) -> None:
        self.data = np.array(rows)
        self.n = len(rows)

    def append(self, rows: np.ndarray) -> int:
        """Append rows; the index of the first."""
        first = self.n
        if first + len(rows) > len(self.data):
            grown = np.empty((max(2 * len(self.data), first + len(rows)), *self.data.shape[1:]), self.data.dtype)
            grown[:first] = self.data[:first]
            self.data = grown
        self.data[first : first + len(rows)] = rows
        self.n = first + len(rows)
        return first

    @property
    def view(self) -> np.ndarray:
        return self.data[: self.n]


class _NodeGrid:
    """Every node's box (the authored frame's units) and uniform grids over the frame's box, GRID_CELLS
    per axis and coarser by halves (a node's level: the finest whose cells are at least its box, so it
    is listed in at most eight cells). Boxes never change, so each node is added once; a sphere's
    candidates are the nodes of the cells its box meets, level by level."""

    def __init__(self, frame: ShadingFrame) -> None:
        self.lo, self.hi = _Rows(np.empty((0, 3))), _Rows(np.empty((0, 3)))
        self.half = float(np.max(frame.half_extent)) or 1.0
        self.cell = 2 * self.half / GRID_CELLS
        self.levels = GRID_CELLS.bit_length()  # the coarsest has one cell
        self.cells: dict[int, list[int]] = {}
        self.span: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # per level holding nodes: its cells' index box
        self.count = 0  # the nodes added

    def _index(self, x: np.ndarray, level: np.ndarray | int) -> np.ndarray:
        size = self.cell * np.exp2(level)
        last = (GRID_CELLS >> np.asarray(level)) - 1
        return np.clip(np.floor((x + self.half) / size), 0, last).astype(np.int64)

    def _key(self, level: np.ndarray | int, cell: np.ndarray) -> np.ndarray:
        return ((np.asarray(level) * GRID_CELLS + cell[..., 0]) * GRID_CELLS + cell[..., 1]) * GRID_CELLS + cell[..., 2]

    def add(self, tess: AdaptiveTessellation) -> None:
        """Add the nodes made since the last call."""
        n = tess._corners.n
        if self.count == n:
            return
        corners = tess._local.data[tess._corners.data[self.count : n]]
        lo, hi = corners.min(axis=1), corners.max(axis=1)
        self.lo.append(lo)
        self.hi.append(hi)
        ids = np.arange(self.count, n)
        self.count = n
        extent = np.max(hi - lo, axis=1) / self.cell
        level = np.clip(np.ceil(np.log2(np.maximum(extent, 1.0))), 0, self.levels - 1).astype(np.int64)
        first, last = self._index(lo, level[:, None]), self._index(hi, level[:, None])
        for value in np.unique(level).tolist():
            at = level == value
            low, high = first[at].min(axis=0), last[at].max(axis=0)
            if value in self.span:
                low, high = np.minimum(low, self.span[value][0]), np.maximum(high, self.span[value][1])
            self.span[value] = (low, high)
        keys, owners = [], []
        for offset in np.ndindex(2, 2, 2):
            cell = first + np.array(offset)
            inside = (cell <= last).all(axis=1)
            keys.append(self._key(level[inside], cell[inside]))
            owners.append(ids[inside])
        keys, owners = np.concatenate(keys), np.concatenate(owners)
        order = np.argsort(keys, kind="stable")
        keys, owners = keys[order], owners[order]
        starts = np.flatnonzero(np.concatenate([[True], keys[1:] != keys[:-1]])).tolist() if len(keys) else []
        bounds = [*starts, len(keys)]
        for k, start in enumerate(starts):  # one dict append per cell, not per node
            self.cells.setdefault(int(keys[start]), []).extend(owners[start : bounds[k + 1]].tolist())

    def near(self, q: np.ndarray, r: float) -> np.ndarray:
        """The nodes whose boxes may meet the sphere (q, r) (a node may come twice)."""
        if not (np.isfinite(q).all() and np.isfinite(r)):
            return np.arange(self.count)
        found: list[list[int]] = []
        for level, (low, high) in sorted(self.span.items()):  # the sphere's cells within those holding nodes
            first = np.maximum(self._index(q - r, level), low)
            last = np.minimum(self._index(q + r, level), high)
            if (first > last).any():
                continue
            if int(np.prod(last - first + 1)) > 4096:  # a sphere over most of a fine grid: every node
                return np.arange(self.count)
            (x0, y0, z0), (x1, y1, z1) = first.tolist(), last.tolist()
            for i in range(x0, x1 + 1):  # plain ints: a few dozen cells, each one dict look-up
                for j in range(y0, y1 + 1):
                    base = ((level * GRID_CELLS + i) * GRID_CELLS + j) * GRID_CELLS
                    for k in range(z0, z1 + 1):
                        nodes = self.cells.get(base + k)
                        if nodes is not None:
                            found.append(nodes)
        return np.fromiter(chain.from_iterable(found), dtype=np.int64)


class AdaptiveTessellation:
    """The authored mesh refined where the lights need it, coarsened where they left (see the module).

    `update(lights, ambient)` returns the mesh for those lights: the authored mesh itself when no
    triangle needs refining; `stats` says what the update did and whether the target was met.
    Guarantee (budget permitting): `gouraud_error(result, lights, ambient, samples).max <= max_error`.
    """

    def __init__(self, mesh: Mesh, max_error: float = 0.04, budget: int | None = None, samples: int = SAMPLES) -> None:
        self.authored = mesh
        self.max_error = positive_finite(max_error, "max_error")
        self.budget = triangle_budget(mesh.triangle_count) if budget is None else int(positive_finite(budget, "budget"))
        self.samples = samples
        #: split above this: the estimate's own margin below the target (see `estimate.SLACK`)
        self._split_at = self.max_error - min(SLACK, self.max_error / 4)
        vertex_count = mesh.vertex_count
        _, welded = np.unique(mesh.positions, axis=0, return_inverse=True)
        self._positions = _Rows(mesh.positions)
        self._local = _Rows(mesh.frame.local64)  # the authored frame's units: boxes against spheres
        self._normals = _Rows(mesh.normals)
        self._uvs = None if mesh.uvs is None else _Rows(mesh.uvs)
        self._welded = _Rows(welded.ravel())  # per vertex: its welded (by position) id
        self._welded_count = int(welded.max(initial=-1)) + 1
        self._midpoint: dict[tuple[int, int], int] = {}  # vertex pair -> midpoint vertex
        self._welded_midpoint: dict[tuple[int, int], int] = {}  # welded pair -> welded midpoint
        roots = _roots(mesh, welded.ravel())
        count = mesh.triangle_count
        self._corners = _Rows(roots)  # per node: its corners, newest vertex first
        self._parent = _Rows(np.full(count, -1, dtype=np.int64))
        self._child = _Rows(np.full(count, -1, dtype=np.int64))  # first child (the second follows), -1: none yet
        self._depth = _Rows(np.zeros(count, dtype=np.int64))
        self._leaf = _Rows(np.ones(count, dtype=bool))
        self._error = _Rows(np.zeros(count))
        self._leaves = count
        self._grid = _NodeGrid(mesh.frame)  # every node's box, and a grid of them: the nodes near a light
        self._edges: dict[tuple[int, int], list[int]] = {}  # welded edge -> leaves on it
        for t, corners in enumerate(self._welded.view[roots].tolist()):
            for edge in _edges_of(corners):
                self._edges.setdefault(edge, []).append(t)
        self._groups: dict[int, list[int]] = {}  # welded midpoint -> the triangles split there together
        self._vertex_count_authored = vertex_count
        self._lights: list[PointLight] | None = None
        self._ambient: tuple[float, float, float] | None = None
        self._over: set[int] = set()  # leaves over the target left unsplit (budget or resolution)
        self._result: Mesh = mesh
        self._out: _Result | None = None  # the result's arrays, patched where leaves changed (`_assemble`)
        self._touched: list[int] = []  # nodes whose leaf state changed since the last result
        self.vertex_ids = np.arange(vertex_count)  # per vertex of the result: its id in the tessellation
        self.stats = AdaptiveStats(count, vertex_count, 0, 0, 0, 0.0, True, 0.0)

    # ----- the update -----

    def update(self, lights: Iterable[PointLight], ambient: Sequence[float] = (0.0, 0.0, 0.0)) -> Mesh:
        """The mesh refined for these lights (see the class). Raises ValueError naming the field."""
        start = time.perf_counter()
        lights = [light for light in _light_list(lights) if light.enabled]
        ambient = color_vector(ambient, "ambient")
        if self._lights is None or ambient != self._ambient:
            dirty = np.flatnonzero(self._leaf.view)
        else:
            changed = changed_lights(self._lights, lights)
            if not changed:
                elapsed = (time.perf_counter() - start) * 1e3
                self.stats = replace(self.stats, splits=0, merges=0, revisited=0, milliseconds=elapsed)
                return self._result
            dirty = self._leaves_near(changed)
        self._lights, self._ambient = lights, ambient
        keys = self._group_keys(dirty)
        members = [p for key in keys if self._mergeable(key) for p in self._groups[key]]
        parents = np.unique(np.array(members, dtype=np.int64))  # every parent the first merges ask about
        self._evaluate(np.concatenate([dirty, parents]))  # in the same batch: one estimate call fewer
        revisited = len(dirty) + len(parents)
        merges, evaluated = self._coarsen(dirty, fresh=True)
        revisited += evaluated
        candidates = set(dirty.tolist()) | self._over
        splits, evaluated = self._refine(candidates)
        revisited += evaluated
        self._result = self._assemble()
        worst = float(self._error.data[self._out.node.view].max(initial=0.0))
        self.stats = AdaptiveStats(
            self._result.triangle_count,
            self._result.vertex_count,
            splits,
            merges,
            revisited,
            worst,
            not self._over,
            (time.perf_counter() - start) * 1e3,
        )
        return self._result

    @property
    def vertex_positions(self) -> np.ndarray:
        """(N, 3) float64 positions of every vertex the tessellation ever made, by id (`vertex_ids`), read-only."""
        view = self._positions.view.view()
        view.flags.writeable = False
        return view

    @property
    def mesh(self) -> Mesh:
        """The last update's result (the authored mesh before any)."""
        return self._result

    # ----- estimates -----

    def _evaluate(self, nodes: np.ndarray) -> None:
        """Compute the estimate of these nodes again (batched: one call for all)."""
        if len(nodes):
            self._error.data[nodes] = triangle_errors(
                self._positions.view, self._normals.view, self._corners.data[nodes], self._lights, self._ambient,
                self.samples, MERGE_FRACTION * self.max_error,  # pool bounds under it decide nothing
            )  # fmt: skip

    def _leaves_near(self, lights: list[PointLight]) -> np.ndarray:
        """The leaves whose boxes meet any of these lights' spheres (in the authored frame's units,
        where every coordinate is at most 1: no overflow; a hair generous, as the estimate culls exactly):
        the candidates from the node grid (`_NodeGrid`), then each box against each sphere."""
        self._grid.add(self)
        frame = self.authored.frame
        found = []
        for light in lights:
            q = frame.to_local(np.asarray(light.position, dtype=np.float64))
            with np.errstate(over="ignore", invalid="ignore"):
                r = light.radius / frame.scale * (1 + 1e-9)
            nodes = self._grid.near(q, r)
            nodes = nodes[self._leaf.data[nodes]]
            lo, hi = self._grid.lo.data[nodes], self._grid.hi.data[nodes]
            with np.errstate(over="ignore", invalid="ignore"):
                gap = np.maximum(lo - q, 0.0) + np.maximum(q - hi, 0.0)  # per axis: the box's distance
                found.append(nodes[np.einsum("ij,ij->i", gap, gap) < r * r])
        return np.unique(np.concatenate(found)) if found else np.zeros(0, dtype=np.int64)  # a node once

    # ----- coarsening -----

    def _coarsen(self, dirty: np.ndarray, fresh: bool) -> tuple[int, int]:
        """Merge the groups around the dirty leaves whose parents are comfortably under the target,
        again up the trees while merges happen; (triangles merged, estimates computed). `fresh`: the
        parents of the dirty leaves' groups are estimated already."""
        merged = evaluated = 0
        keys = self._group_keys(dirty)
        while keys:
            groups = [(key, self._groups[key]) for key in sorted(keys) if self._mergeable(key)]
            if not groups:
                break
            parents = np.array([p for _, members in groups for p in members], dtype=np.int64)
            if not fresh:
                self._evaluate(parents)
                evaluated += len(parents)
            fresh = False
            limit = MERGE_FRACTION * self.max_error
            done = []
            for key, members in groups:
                if all(self._error.data[p] <= limit for p in members):
                    self._merge(key, members)
                    done.extend(members)
                    merged += 2 * len(members)
            keys = self._group_keys(np.array(done, dtype=np.int64))
        return merged, evaluated

    def _group_keys(self, nodes: np.ndarray) -> set[int]:
        """The groups (welded midpoints) whose split made these nodes: a child's newest vertex."""
        nodes = nodes[self._parent.data[nodes] >= 0]
        return set(self._welded.data[self._corners.data[nodes, 0]].tolist())

    def _mergeable(self, key: int) -> bool:
        members = self._groups.get(key)
        if members is None:
            return False
        leaf, child = self._leaf.data, self._child.data
        return all(leaf[child[p]] and leaf[child[p] + 1] for p in members)

    def _merge(self, key: int, members: list[int]) -> None:
        for p in members:
            first = int(self._child.data[p])
            self._touched += [p, first, first + 1]
            for c in (first, first + 1):
                self._leaf.data[c] = False
                self._over.discard(c)
                for edge in _edges_of(self._welded.data[self._corners.data[c]].tolist()):
                    self._edges[edge].remove(c)
            self._leaf.data[p] = True
            for edge in _edges_of(self._welded.data[self._corners.data[p]].tolist()):
                self._edges[edge].append(p)
        self._leaves -= len(members)
        del self._groups[key]

    # ----- refinement -----

    def _refine(self, candidates: set[int]) -> tuple[int, int]:
        """Split every leaf over the target, the worst estimates first, within the budget; in bands
        (the leaves within `BAND` of the worst left, then their children estimated in one batch);
        (triangles split, estimates computed)."""
        self._over = set()
        split = evaluated = 0
        out_of_budget = False
        error = self._error.data
        heap = [(-float(error[c]), c) for c in candidates if self._leaf.data[c] and error[c] > self._split_at]
        heapq.heapify(heap)
        while heap:
            worst = -heap[0][0]
            band = []
            while heap and -heap[0][0] >= BAND * worst:
                band.append(heapq.heappop(heap)[1])
            made: list[int] = []
            for t in band:
                if not self._leaf.data[t]:
                    continue  # split meanwhile, by a neighbour's conformity
                if out_of_budget or not self._splittable(t):
                    self._over.add(t)
                    continue
                groups = self._bisect(t)
                if groups is None:  # over the budget: undone
                    out_of_budget = True
                    self._over.add(t)
                    continue
                for members in groups:
                    split += len(members)
                    for p in members:
                        first = int(self._child.data[p])
                        made += [first, first + 1]
            made_array = np.array([c for c in made if self._leaf.data[c]], dtype=np.int64)
            self._evaluate(made_array)
            evaluated += len(made_array)
            error = self._error.data
            for c in made_array.tolist():
                if error[c] > self._split_at:
                    heapq.heappush(heap, (-float(error[c]), c))
        return split, evaluated

    def _splittable(self, t: int) -> bool:
        """Whether t may split: not too deep, and its refinement edge many float64 steps long."""
        if self._depth.data[t] >= MAX_DEPTH:
            return False
        _, v1, v2 = self._corners.data[t]
        a, b = self._positions.data[v1], self._positions.data[v2]
        step = np.spacing(np.maximum(np.abs(a), np.abs(b))).max()
        return bool(safe_norm(b / 2 - a / 2) * 2 > _MIN_STEPS * step)

    def _bisect(self, t: int) -> list[list[int]] | None:
        """Split t and whatever conformity forces first; the groups split, in order. None (and nothing
        changed) when that would put the mesh over the budget."""
        done: list[tuple[int, list[int]]] = []
        stack = [t]
        while stack:
            n = stack[-1]
            if not self._leaf.data[n]:
                stack.pop()
                continue
            edge = self._refinement_edge(n)
            sharing = self._edges[edge]
            blocker = next((s for s in sharing if self._refinement_edge(s) != edge), None)
            if blocker is not None:
                if len(stack) > 4 * MAX_DEPTH * 64:
                    raise RuntimeError("adaptive tessellation: a conformity chain did not end")  # never, by the marking
                stack.append(blocker)
                continue
            members = list(sharing)
            if self._leaves + len(members) > self.budget:
                for key, group in reversed(done):
                    self._merge(key, group)
                return None
            done.append((self._split_group(edge, members), members))
            stack.pop()
        return [members for _, members in done]

    def _refinement_edge(self, n: int) -> tuple[int, int]:
        w = self._welded.data
        _, v1, v2 = self._corners.data[n]
        a, b = int(w[v1]), int(w[v2])
        return (a, b) if a < b else (b, a)

    def _split_group(self, edge: tuple[int, int], members: list[int]) -> int:
        """Split every triangle of `members` (all on `edge`, their refinement edge) at its midpoint;
        the group's key (the welded midpoint)."""
        key = self._welded_midpoint.get(edge)
        if key is None:
            key = self._welded_count
            self._welded_count += 1
            self._welded_midpoint[edge] = key
        for p in members:
            v0, v1, v2 = (int(v) for v in self._corners.data[p])
            m = self._vertex_between(v1, v2, key)
            first = int(self._child.data[p])
            if first < 0:
                first = self._corners.append(np.array([[m, v0, v1], [m, v2, v0]], dtype=np.int64))
                self._parent.append(np.array([p, p]))
                self._child.append(np.array([-1, -1]))
                self._depth.append(np.full(2, self._depth.data[p] + 1))
                self._leaf.append(np.zeros(2, dtype=bool))
                self._error.append(np.zeros(2))
                self._child.data[p] = first
            self._leaf.data[p] = False
            self._touched += [p, first, first + 1]
            for edge_p in _edges_of(self._welded.data[self._corners.data[p]].tolist()):
                self._edges[edge_p].remove(p)
            for c in (first, first + 1):
                self._leaf.data[c] = True
                for edge_c in _edges_of(self._welded.data[self._corners.data[c]].tolist()):
                    self._edges.setdefault(edge_c, []).append(c)
        self._leaves += len(members)
        self._groups[key] = list(members)
        return key

    def _vertex_between(self, a: int, b: int, welded: int) -> int:
        """The midpoint vertex of vertices a and b (made once, kept)."""
        pair = (a, b) if a < b else (b, a)
        m = self._midpoint.get(pair)
        if m is None:
            lo, hi = self._positions.data[[pair[0]]], self._positions.data[[pair[1]]]
            m = self._positions.append(lo / 2 + hi / 2)
            self._local.append(self.authored.frame.to_local(self._positions.data[[m]]))
            self._normals.append(_mid_normals(self._normals.data[[pair[0]]], self._normals.data[[pair[1]]]))
            if self._uvs is not None:
                self._uvs.append(self._uvs.data[[pair[0]]] / 2 + self._uvs.data[[pair[1]]] / 2)
            self._welded.append(np.array([welded]))
            self._midpoint[pair] = m
        return m

    # ----- the result -----

    def _assemble(self) -> Mesh:
        """The leaves as a mesh: the authored vertices first (all, as authored), then the midpoints the
        leaves use (and a few they used, `_Result`); the authored mesh itself where nothing is refined.
        Only the leaves changed since the last result are patched in; the arrays are then copied once."""
        authored = self.authored
        touched = np.unique(np.array(self._touched, dtype=np.int64))
        self._touched = []
        out = self._out
        if out is not None:
            out.patch(self, touched)
        if out is None or out.stale:
            out = self._out = _Result(self)
        if self._leaves == authored.triangle_count:  # every root a leaf: nothing refined
            self.vertex_ids = np.arange(authored.vertex_count)
            return authored
        self.vertex_ids = out.ids.view.copy()
        result = corner_mesh(out.positions.view.copy(), out.normals.view.copy(), out.triangles.view.copy())
        uvs = None if out.uvs is None else out.uvs.view.copy()
        if uvs is not None:
            uvs.setflags(write=False)
        result.uvs, result.texture = uvs, authored.texture
        return result


class _Result:
    """The result mesh's arrays, kept across updates and patched where leaves changed: a leaf's triangle
    row (removed by moving the last row into its place), a vertex row per tessellation vertex the leaves
    use, the authored ones first as authored. A midpoint no leaf uses any more keeps its row (a revival
    finds it there) until such unused rows pass `HOLES` of the rows, when the arrays are built afresh in
    node order: the cost of an update follows what changed, not the mesh."""

    def __init__(self, tess: AdaptiveTessellation) -> None:
        leaves = np.flatnonzero(tess._leaf.view)
        authored = tess.authored
        corners = tess._corners.data[leaves]
        roots = leaves < authored.triangle_count
        corners[roots] = authored.triangles[leaves[roots]]  # the authored winding and corner order
        count = tess._positions.n
        used = np.zeros(count, dtype=bool)
        used[: authored.vertex_count] = True
        used[corners.ravel()] = True
        ids = np.flatnonzero(used)
        self.row = np.full(count, -1, dtype=np.int64)  # per tessellation vertex: its row, -1 none
        self.row[ids] = np.arange(len(ids))
        self.uses = np.bincount(corners.ravel(), minlength=count)  # per tessellation vertex: leaf corners on it
        self.ids = _Rows(ids)  # per row: its tessellation vertex
        self.positions = _Rows(tess._positions.data[ids])
        self.normals = _Rows(tess._normals.data[ids])
        self.uvs = None if tess._uvs is None else _Rows(tess._uvs.data[ids])
        self.triangles = _Rows(self.row[corners])
        self.node = _Rows(leaves)  # per triangle row: its leaf
        self.slot = np.full(tess._corners.n, -1, dtype=np.int64)  # per node: its triangle row, -1 none
        self.slot[leaves] = np.arange(len(leaves))
        self.unused = 0  # midpoint rows no leaf uses
        self.first_midpoint = authored.vertex_count

    @property
    def stale(self) -> bool:
        return self.unused > max(HOLES * self.ids.n, 64)

    def patch(self, tess: AdaptiveTessellation, touched: np.ndarray) -> None:
        """Bring the rows up to the leaves, looking only at the touched nodes."""
        if not len(touched):
            return
        self._grow(tess)
        leaf, slot = tess._leaf.data[touched], self.slot[touched]
        gone, new = touched[~leaf & (slot >= 0)], touched[leaf & (slot < 0)]
        authored = tess.authored
        corners = tess._corners.data[new]
        roots = new < authored.triangle_count
        corners[roots] = authored.triangles[new[roots]]
        affected = np.unique(np.concatenate([tess._corners.data[gone].ravel(), corners.ravel()]))
        affected = affected[affected >= self.first_midpoint]
        self.unused -= int(((self.uses[affected] == 0) & (self.row[affected] >= 0)).sum())
        np.subtract.at(self.uses, tess._corners.data[gone].ravel(), 1)
        np.add.at(self.uses, corners.ravel(), 1)
        self._remove(self.slot[gone])
        self.slot[gone] = -1
        missing = np.unique(corners.ravel())
        missing = missing[self.row[missing] < 0]
        if len(missing):
            self.row[missing] = self.ids.append(missing) + np.arange(len(missing))
            self.positions.append(tess._positions.data[missing])
            self.normals.append(tess._normals.data[missing])
            if self.uvs is not None:
                self.uvs.append(tess._uvs.data[missing])
        self.slot[new] = self.triangles.append(self.row[corners]) + np.arange(len(new))
        self.node.append(new)
        self.unused += int(((self.uses[affected] == 0) & (self.row[affected] >= 0)).sum())

    def _grow(self, tess: AdaptiveTessellation) -> None:
        """Room for the nodes and vertices made since (none of them in a row yet)."""
        if len(self.slot) < tess._corners.n:
            self.slot = np.concatenate([self.slot, np.full(tess._corners.n - len(self.slot), -1, dtype=np.int64)])
        if len(self.row) < tess._positions.n:
            extra = tess._positions.n - len(self.row)
            self.row = np.concatenate([self.row, np.full(extra, -1, dtype=np.int64)])
            self.uses = np.concatenate([self.uses, np.zeros(extra, dtype=self.uses.dtype)])

    def _remove(self, rows: np.ndarray) -> None:
        """Remove these triangle rows: the last rows kept move into the places freed below the new end."""
        if not len(rows):
            return
        n = self.triangles.n
        end = n - len(rows)
        tail = np.arange(end, n)
        movers = tail[~np.isin(tail, rows)]
        places = np.sort(rows[rows < end])
        self.triangles.data[places] = self.triangles.data[movers]
        self.node.data[places] = self.node.data[movers]
        self.slot[self.node.data[places]] = places
        self.triangles.n = self.node.n = end


def _roots(mesh: Mesh, welded: np.ndarray) -> np.ndarray:
    """The authored triangles rotated (winding kept) so that the corner opposite the longest edge comes
    first; ties by the welded ids of the edge, so both triangles on an edge rank it alike."""
    t = mesh.triangles
    ends = t[:, [1, 2, 0]]  # edge k runs from corner k to corner k + 1
    half = _half_lengths(mesh.positions, t, ends)
    lo, hi = np.minimum(welded[t], welded[ends]), np.maximum(welded[t], welded[ends])
    rows = np.arange(len(t))
    best = np.zeros(len(t), dtype=np.int64)
    for k in (1, 2):
        h, a, b = half[rows, best], lo[rows, best], hi[rows, best]
        better = (half[:, k] > h) | ((half[:, k] == h) & ((lo[:, k] > a) | ((lo[:, k] == a) & (hi[:, k] > b))))
        best[better] = k
    turn = (best[:, None] + 2 + np.arange(3)) % 3  # the corner opposite edge k is corner k + 2
    return np.take_along_axis(t, turn, axis=1)


def _edges_of(corners: list[int]) -> tuple[tuple[int, int], ...]:
    """A triangle's three edges as sorted welded pairs."""
    a, b, c = corners
    return (a, b) if a < b else (b, a), (b, c) if b < c else (c, b), (c, a) if c < a else (a, c)


def changed_lights(old: list[PointLight], new: list[PointLight]) -> list[PointLight]:
    """The lights in one list and not the other (as multisets, by value): a moved light in both places."""
    if len(old) == len(new):  # the usual edit: a few lights replaced in place; the rest, by identity, cost nothing
        differ = [k for k, (a, b) in enumerate(zip(old, new, strict=True)) if a is not b and a != b]
        old, new = [old[k] for k in differ], [new[k] for k in differ]  # what both hold cancels in the difference
    if old == new:
        return []
    before, after = Counter(old), Counter(new)
    return list((before - after).elements()) + list((after - before).elements())
