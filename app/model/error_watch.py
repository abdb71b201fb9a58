"""The error of what the viewer shows, computed in a background thread once the lights rest.

The viewer calls `tick()` every frame. While the lighting (lights, ambient)
keeps changing, as when a light is dragged, nothing is computed and the last
reading is marked stale. Once it has rested `settle` seconds, one job goes to a
worker thread:
- a fixed tessellation: the error of the level shown;
- auto mode: the offered levels, coarsest first, until one meets the target
  (triangle counts only grow along the series, so none after it can be
  coarser); the one with the fewest triangles under the target (its rms or its max,
  the scene's `target_kind`) is picked among those evaluated, and `tick` returns
  the switch to it as an `Edit` for the viewer to apply. The levels' readings
  come back too, so the error of the level switched to shows at once.
`tick` never waits for the worker: it hands jobs over and takes finished
results from a queue; `on_result` (called from the worker thread as each result
is queued: the viewer posts a glfw empty event) and `due_in` tell a viewer that
waits for events when `tick` has something to do. numpy releases the GIL for most of the work, so frames
keep coming meanwhile; on Linux the worker thread also runs at a lower CPU
priority (WORKER_NICE), so that on a busy machine the frames come first (with
Mesa's llvmpipe the frames themselves need the CPU to rasterise). A result for
a lighting state other than the current one is discarded when it arrives; a
job still waiting when a newer one is handed over is dropped, and a running
auto evaluation stops before its next level.
"""

from __future__ import annotations

import contextlib
import math
import os
import queue
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

import lighting
from app.model.scene import Edit, Scene
from app.model.tessellation import Tessellation
from lighting.light import PointLight
from lighting.measuring.error import SAMPLES, ErrorResult
from lighting.measuring.tradeoff import Level, measure_level

#: Sample steps per triangle edge in the live readout: the report's (256 points per triangle), so
#: the panel shows the report's number for the level and lights shown; with the compiled error
#: kernel that costs what 64 points did before (100k triangles: 0.06 s on 2 cores).
LIVE_SAMPLES = SAMPLES
#: Seconds the lighting must stay unchanged before its error is computed.
SETTLE_SECONDS = 0.3
#: Shading updates timed per level (their median is the level's shade_ms).
SHADE_REPEAT = 3
#: How long `close` waits for a running computation to finish.
CLOSE_SECONDS = 5.0
#: The worker thread's nice value (Linux, where each thread has its own). Measured on 2 busy
#: cores with llvmpipe: the default scene's frames went from 20 to 37 ms while an error ran at
#: nice 0 and stayed at 20-25 ms at 10. The price is latency when the frames take all the CPU:
#: the error of 200k triangles (0.4 s alone) came after 1.2 s at nice 0 (frames 58 -> 120 ms
#: meanwhile), 2.8 s at 5 (72 ms), 7.9 s at 10 (62 ms).
WORKER_NICE = 10

Evaluate = Callable[..., ErrorResult]


@dataclass(frozen=True)
class LightingState:
    """What the error depends on besides the mesh: compared by value (light names aside)."""

    lights: tuple[PointLight, ...]
    ambient: tuple[float, float, float]

    @classmethod
    def of(cls, scene: Scene) -> LightingState:
        return cls(tuple(scene.lights), scene.ambient)


@dataclass(frozen=True, eq=False)
class Reading:
    """The error of one level under one lighting state, and its cost."""

    state: LightingState
    mesh: lighting.Mesh
    level: Level  # max_edge, triangles, vertices, rms, max, shade_ms
    error: ErrorResult
    seconds: float  # wall time of the measurement: error and shade timing (in the background)


@dataclass(frozen=True, eq=False)
class AutoChoice:
    """The levels auto mode evaluated for one lighting state and target, and the one it chose:
    the coarsest under the target, or the least wrong evaluated when none is."""

    state: LightingState
    tessellation: Tessellation
    target: float
    levels: tuple[Level, ...]  # coarsest first
    chosen: Level
    refused: str | None  # why finer levels were not evaluated (too many triangles), if so
    kind: str = "rms"  # which error the target bounds: "rms" or "max"

    @property
    def met(self) -> bool:
        return getattr(self.chosen, self.kind) < self.target


@dataclass(frozen=True, eq=False)
class _Job:
    key: tuple
    state: LightingState
    shown: tuple[float | None, lighting.Mesh] | None  # a fixed level: its limit and mesh
    auto: tuple[Tessellation, float, str] | None  # auto mode: the levels, the target and its kind
    known: dict  # Mesh -> Reading already computed for this state


@dataclass(frozen=True)
class _Done:
    key: tuple


@dataclass(frozen=True)
class _Failed:
    state: LightingState
    message: str


class ErrorWatch:
    """Keeps the error of `scene`'s shown level and, in auto mode, its level choice up to date.

    `reading` is the error of the level shown (None until one is computed for it),
    `stale` whether the lights changed since; `auto` the last auto evaluation;
    `computing` whether a job is out; `discarded` counts results that came back
    for a lighting state no longer current. `evaluate` and `clock` are
    replaceable for tests; `on_result()` is called from the worker thread after
    each result it queues (it must be thread-safe, such as glfw.post_empty_event).
    """

    def __init__(
        self,
        scene: Scene,
        samples: int = LIVE_SAMPLES,
        settle: float = SETTLE_SECONDS,
        clock: Callable[[], float] = time.monotonic,
        evaluate: Evaluate = lighting.gouraud_error,
        on_result: Callable[[], None] | None = None,
    ) -> None:
        self.scene = scene
        self._on_result = on_result
        self._waiting_to_settle = False  # the last tick came while the lighting had not rested yet
        self.samples = samples
        self.settle = settle
        self._clock = clock
        self._evaluate = evaluate
        self._state: LightingState | None = None
        self._changed_at = -math.inf
        self._readings: dict[lighting.Mesh, Reading] = {}  # the current state's, per level mesh
        self._shown: Reading | None = None
        self.auto: AutoChoice | None = None
        self.discarded = 0
        self._submitted: tuple | None = None  # key of the last job handed over
        self._outstanding: tuple | None = None  # ... while the worker has not finished it
        self._results: queue.SimpleQueue = queue.SimpleQueue()
        self._wake = threading.Condition()
        self._next: _Job | None = None
        self._closed = False
        self._thread = threading.Thread(target=self._run, name="vertexlight-error", daemon=True)
        self._thread.start()

    # ----- main thread ----------------------------------------------------------------

    @property
    def reading(self) -> Reading | None:
        """The latest reading of the level shown (possibly for older lights: see `stale`)."""
        current = self._readings.get(self.scene.mesh)  # the level may have switched since `tick`
        if current is not None:
            return current
        shown = self._shown
        return shown if shown is not None and shown.mesh is self.scene.mesh else None

    @property
    def stale(self) -> bool:
        """True when `reading` was computed for other lights or ambient than the current ones."""
        return self.reading is not None and self.reading.state != self._state

    @property
    def auto_stale(self) -> bool:
        """True when `auto` was evaluated for other lights or ambient than the current ones."""
        return self.auto is not None and self.auto.state != self._state

    @property
    def computing(self) -> bool:
        return self._outstanding is not None

    @property
    def settling(self) -> bool:
        """True while the lights have changed within the last `settle` seconds."""
        return self._clock() - self._changed_at < self.settle

    def due_in(self) -> float | None:
        """Seconds until `tick` has something to do: 0 when results wait to be taken in, the time
        left until the lighting has rested when the last tick came before that; None otherwise
        (a viewer with nothing else to draw may wait for events until then)."""
        if not self._results.empty():
            return 0.0
        if self._waiting_to_settle:
            return max(0.0, self._changed_at + self.settle - self._clock())
        return None

    def tick(self) -> list[Edit]:
        """Once per frame: note lighting edits, take finished results in, hand over the job the
        rested lighting needs. Never waits. Returns the scene edits decided: in auto mode the
        switch to the level chosen, and a notice when a computation failed."""
        now = self._clock()
        state = LightingState.of(self.scene)
        if state != self._state:
            if self._state is not None:
                self._changed_at = now
            self._state = state
            self._readings = {}
            self._submitted = None  # the same lights may come back: ask again then
        edits = self._collect()
        self._waiting_to_settle = now - self._changed_at < self.settle
        if not self._waiting_to_settle:
            edits += self._hand_over(switching=any(edit.method is Scene.show_level for edit in edits))
        shown = self._readings.get(self.scene.mesh)
        if shown is not None:
            self._shown = shown
        return edits

    def _collect(self) -> list[Edit]:
        edits: list[Edit] = []
        while True:
            try:
                item = self._results.get_nowait()
            except queue.Empty:
                return edits
            if isinstance(item, _Done):
                if item.key == self._outstanding:
                    self._outstanding = None
            elif item.state != self._state:
                self.discarded += 1
            elif isinstance(item, Reading):
                self._readings[item.mesh] = item
            elif isinstance(item, AutoChoice):
                self.auto = item
                if self._auto_current():
                    edits.append(Edit(Scene.show_level, (item.chosen.max_edge,)))
            else:
                edits.append(Edit(Scene.notify, (f"error not computed: {item.message}",), {"error": True}))

    def _auto_current(self) -> bool:
        """Whether `auto` answers the scene's current auto question (lights, target, mesh)."""
        scene, auto = self.scene, self.auto
        return (
            scene.auto_tessellation
            and auto is not None
            and auto.state == self._state
            and auto.target == scene.target_error
            and auto.kind == scene.target_kind
            and auto.tessellation is scene.tessellation
        )

    def _hand_over(self, switching: bool) -> list[Edit]:
        """Hand over the job the current question needs, if not yet asked; in auto mode with the
        answer known (auto switched back on) the switch to its level, unless `switching` already."""
        scene, state = self.scene, self._state
        if scene.auto_tessellation:
            if self._auto_current():
                if scene.max_edge != self.auto.chosen.max_edge and not switching:  # auto back on: choice known
                    return [Edit(Scene.show_level, (self.auto.chosen.max_edge,))]
                return []
            question = (scene.tessellation, scene.target_error, scene.target_kind)
            key = (state, "auto", *question)
            job = _Job(key, state, None, question, dict(self._readings))
        else:
            if scene.mesh in self._readings:
                return []
            key = (state, "level", scene.mesh)
            job = _Job(key, state, (scene.max_edge, scene.mesh), None, {})
        if key == self._submitted:
            return []
        self._submitted = self._outstanding = key
        with self._wake:
            self._next = job
            self._wake.notify()
        return []

    def close(self) -> None:
        """Stop the worker (a computation under way is waited for, up to CLOSE_SECONDS)."""
        with self._wake:
            self._closed = True
            self._next = None
            self._wake.notify()
        self._thread.join(CLOSE_SECONDS)

    # ----- worker thread --------------------------------------------------------------

    def _run(self) -> None:
        if sys.platform.startswith("linux"):  # elsewhere a thread id is no process id to renice
            with contextlib.suppress(OSError):  # a sandbox may forbid it: then at normal priority
                os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), WORKER_NICE)
        while True:
            with self._wake:
                while self._next is None and not self._closed:
                    self._wake.wait()
                if self._closed:
                    return
                job, self._next = self._next, None
            try:
                self._work(job)
            except Exception as e:  # reported in the panel; the worker lives on
                self._put(_Failed(job.state, f"{type(e).__name__}: {e}"))
            self._put(_Done(job.key))

    def _put(self, item: object) -> None:
        """Queue a result for `tick` and say so (`on_result`)."""
        self._results.put(item)
        if self._on_result is not None:
            self._on_result()

    def _superseded(self, job: _Job) -> bool:
        """A newer job waits, the lights changed since (the result would be discarded), or closing."""
        return self._next is not None or self._closed or self._state != job.state

    def _work(self, job: _Job) -> None:
        if job.shown is not None:
            self._put(self._measure(job.state, *job.shown))
            return
        tessellation, target, kind = job.auto
        levels: list[Level] = []
        refused = None
        for max_edge in tessellation.candidates:
            if self._superseded(job):
                return
            try:
                mesh = tessellation.mesh(max_edge)
            except ValueError as e:  # too many triangles: so are the finer ones
                refused = str(e)
                break
            reading = job.known.get(mesh)
            if reading is None:
                reading = self._measure(job.state, max_edge, mesh)
                self._put(reading)
            levels.append(reading.level)
            if getattr(reading.level, kind) < target:
                break
        under = [level for level in levels if getattr(level, kind) < target]
        error = lambda level: getattr(level, kind)  # noqa: E731
        chosen = min(under, key=lambda level: level.triangles) if under else min(levels, key=error)
        self._put(AutoChoice(job.state, tessellation, target, tuple(levels), chosen, refused, kind))

    def _measure(self, state: LightingState, max_edge: float | None, mesh: lighting.Mesh) -> Reading:
        start = time.perf_counter()
        level, error = measure_level(
            mesh, max_edge, state.lights, state.ambient, self.samples, SHADE_REPEAT, self._evaluate
        )
        return Reading(state, mesh, level, error, time.perf_counter() - start)
