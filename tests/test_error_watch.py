"""Headless tests of the background error watcher: what it computes, when, and what it throws away.

A real worker thread runs; the clock is a fake one the test advances, and where
a test must catch the worker mid-computation the evaluation waits on an event.
Waits for results are bounded (`until`), so a broken watcher fails instead of hanging.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Iterator

import numpy as np
import pytest

import lighting
from app.model.error_watch import LIVE_SAMPLES, SETTLE_SECONDS, ErrorWatch
from app.model.scene import Edit, Scene
from app.report.measure import build_report
from lighting import PointLight
from lighting.measuring.tradeoff import coarsest_under

AMBIENT = (0.1, 0.1, 0.1)
#: Over the middle of a 10 x 10 floor of two triangles: it reaches none of their corners.
CENTRED = PointLight(position=(0.0, 0.5, 0.0), color=(1.0, 1.0, 1.0), radius=2.0)
#: Generous bound on waiting for the worker (a liveness bound, not a speed claim).
WAIT = 60.0


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def tick(watch: ErrorWatch) -> list[Edit]:
    """One frame of the watcher as the viewer runs it: its edits applied to the scene."""
    edits = watch.tick()
    watch.scene.apply(edits)
    return edits


def until(watch: ErrorWatch, done: Callable[[], bool]) -> None:
    """Tick until `done()` holds; fail after WAIT seconds."""
    deadline = time.monotonic() + WAIT
    while not done():
        assert time.monotonic() < deadline, "the worker never delivered"
        tick(watch)
        time.sleep(0.002)


class Gate:
    """An evaluation that waits for the test's go before computing the real error."""

    def __init__(self) -> None:
        self.started = threading.Event()
        self.go = threading.Event()
        self.calls: list[tuple] = []

    def __call__(self, mesh, lights, ambient, samples):
        self.calls.append((mesh, tuple(lights), ambient, samples))
        self.started.set()
        assert self.go.wait(WAIT)
        return lighting.gouraud_error(mesh, lights, ambient, samples)


@pytest.fixture
def watches() -> Iterator[Callable[..., ErrorWatch]]:
    made = []

    def make(scene: Scene, **kwargs) -> ErrorWatch:
        made.append(ErrorWatch(scene, **kwargs))
        return made[-1]

    yield make
    for watch in made:
        watch.close()


def test_the_reading_is_gouraud_error_of_the_level_shown_under_the_current_lights(floor, watches):
    scene = Scene(floor(4, 10.0), [CENTRED], AMBIENT)
    watch = watches(scene)
    tick(watch)
    until(watch, lambda: watch.reading is not None)
    reading = watch.reading
    expected = lighting.gouraud_error(scene.mesh, [CENTRED], AMBIENT, samples=LIVE_SAMPLES)
    assert reading.mesh is scene.mesh and not watch.stale and not watch.computing
    assert (reading.level.rms, reading.level.max) == (expected.rms, expected.max)
    assert (reading.error.rms, reading.error.max) == (expected.rms, expected.max) and expected.rms > 0.01
    np.testing.assert_array_equal(reading.error.per_triangle, expected.per_triangle)
    assert (reading.level.triangles, reading.level.vertices) == (32, 25) and reading.level.max_edge is None
    assert reading.level.shade_ms > 0 and reading.seconds > 0


def test_the_reading_is_the_reports_number_for_the_level_shown(floor, watches):
    scene = Scene(floor(4, 10.0), [CENTRED], AMBIENT)
    watch = watches(scene)
    tick(watch)
    until(watch, lambda: watch.reading is not None)
    report = build_report(scene, "floor", [], gl=False).rows[0].level  # `vertexlight report`'s own sampling
    assert report.max_edge is None and (watch.reading.level.rms, watch.reading.level.max) == (report.rms, report.max)


def test_tick_never_waits_for_the_worker_and_a_result_for_old_lights_is_discarded(floor, watches):
    scene = Scene(floor(4, 10.0), [CENTRED], AMBIENT)
    gate, clock = Gate(), Clock()
    watch = watches(scene, evaluate=gate, clock=clock)
    tick(watch)  # the first lights need no settling: handed over at once
    assert gate.started.wait(WAIT)
    tick(watch)  # returns while the worker is held inside the evaluation
    assert watch.computing and watch.reading is None and not gate.go.is_set()

    scene.update_light(0, position=(1.0, 0.5, 0.0))  # the lights move meanwhile
    tick(watch)
    gate.go.set()
    until(watch, lambda: watch.discarded == 1)
    assert watch.reading is None and len(gate.calls) == 1  # nothing shown for the old lights

    clock.now += SETTLE_SECONDS + 0.01  # the new lights rested: their own computation
    until(watch, lambda: watch.reading is not None)
    assert gate.calls[1][1] == (scene.lights[0],)
    expected = lighting.gouraud_error(scene.mesh, scene.lights, AMBIENT, LIVE_SAMPLES)
    assert watch.reading.level.rms == expected.rms and not watch.stale


def test_nothing_is_computed_while_the_lights_move_and_the_last_reading_turns_stale(floor, watches):
    scene = Scene(floor(4, 10.0), [CENTRED], AMBIENT)
    clock = Clock()
    calls = []
    watch = watches(scene, clock=clock, evaluate=lambda *a: calls.append(a) or lighting.gouraud_error(*a))
    tick(watch)
    until(watch, lambda: watch.reading is not None and not watch.computing)
    first = watch.reading
    for step in range(1, 20):  # a drag: a new position each frame, frames 10 ms apart
        scene.update_light(0, position=(0.05 * step, 0.5, 0.0))
        clock.now += 0.01
        tick(watch)
        assert watch.reading is first and watch.stale and watch.settling
    time.sleep(0.05)
    tick(watch)
    assert len(calls) == 1 and not watch.computing  # none handed over during the drag
    clock.now += SETTLE_SECONDS - 0.02
    tick(watch)
    assert len(calls) == 1 and watch.settling
    clock.now += 0.04
    until(watch, lambda: not watch.stale)
    assert len(calls) == 2 and watch.reading is not first
    assert tuple(calls[1][1]) == tuple(scene.lights)


def test_switching_back_to_a_level_already_read_needs_no_new_computation(floor, watches):
    scene = Scene(floor(4, 10.0), [CENTRED], AMBIENT)
    calls = []
    watch = watches(scene, evaluate=lambda *a: calls.append(a[0]) or lighting.gouraud_error(*a))
    tick(watch)
    until(watch, lambda: watch.reading is not None)
    authored = watch.reading
    scene.set_tessellation(scene.tessellation.max_edges[2])
    tick(watch)
    assert watch.reading is None  # the reading of another mesh is not shown for this one
    until(watch, lambda: watch.reading is not None)
    assert watch.reading.mesh is scene.mesh and watch.reading.level.max_edge == scene.max_edge
    scene.set_tessellation(None)
    tick(watch)
    assert watch.reading is authored and calls == [
        scene.mesh,
        scene.tessellation.built(scene.tessellation.max_edges[2]),
    ]


def expected_auto_choice(scene: Scene, target: float):
    """The coarsest offered level under the target, computed here level by level."""
    t = scene.tessellation
    levels = []
    for max_edge in t.candidates:
        mesh = t.authored if max_edge is None else lighting.subdivide(t.authored, max_edge)
        error = lighting.gouraud_error(mesh, scene.lights, scene.ambient, LIVE_SAMPLES)
        levels.append((max_edge, mesh.triangle_count, error.rms))
    good = [level for level in levels if level[2] < target]
    return min(good, key=lambda level: level[1]) if good else None, levels


def test_auto_switches_to_the_coarsest_level_under_the_target_trying_coarsest_first(floor, watches):
    scene = Scene(floor(1, 10.0), [CENTRED], AMBIENT)
    target = 0.02
    (max_edge, triangles, rms), levels = expected_auto_choice(scene, target)
    index = [level[0] for level in levels].index(max_edge)
    assert 2 <= index < len(levels) - 1  # a real choice: neither end, coarser ones over the target
    calls = []
    watch = watches(scene, evaluate=lambda *a: calls.append(a[0].triangle_count) or lighting.gouraud_error(*a))
    scene.set_auto_tessellation(True)
    tick(watch)
    until(watch, lambda: watch.auto is not None)
    auto = watch.auto
    assert auto.met and auto.target == target and auto.chosen.max_edge == max_edge and auto.chosen.rms == rms
    assert [level.max_edge for level in auto.levels] == [level[0] for level in levels[: index + 1]]
    assert calls == [level[1] for level in levels[: index + 1]]  # cheap first, none finer than needed
    assert coarsest_under(auto.levels, target) is auto.chosen
    assert scene.max_edge == max_edge and scene.mesh.triangle_count == triangles and scene.auto_tessellation
    tick(watch)
    assert watch.reading.mesh is scene.mesh and watch.reading.level is auto.chosen  # its error, at once
    assert not watch.computing and len(calls) == index + 1


def test_the_watcher_returns_the_auto_level_switch_and_leaves_the_scene_to_the_viewer(floor, watches):
    scene = Scene(floor(1, 10.0), [CENTRED], AMBIENT)
    (max_edge, _, _), _ = expected_auto_choice(scene, scene.target_error)
    watch = watches(scene)
    scene.set_auto_tessellation(True)
    decided: list[Edit] = []
    deadline = time.monotonic() + WAIT
    while watch.auto is None:
        assert time.monotonic() < deadline, "the worker never delivered"
        decided += watch.tick()
        time.sleep(0.002)
    assert decided == [Edit(Scene.show_level, (max_edge,))]
    assert scene.max_edge is None  # not applied by the watcher
    scene.apply(decided)
    assert scene.max_edge == max_edge
    assert watch.reading is not None and watch.reading.level is watch.auto.chosen  # its error, before the next tick
    assert watch.tick() == []


def test_auto_without_a_level_meeting_the_target_keeps_the_least_wrong(floor, watches):
    scene = Scene(floor(1, 10.0), [CENTRED], AMBIENT)
    scene.set_target_error(1e-6)
    best, levels = expected_auto_choice(scene, 1e-6)
    assert best is None
    least = min(levels, key=lambda level: level[2])
    watch = watches(scene)
    scene.set_auto_tessellation(True)
    tick(watch)
    until(watch, lambda: watch.auto is not None)
    assert not watch.auto.met and len(watch.auto.levels) == len(levels)
    assert scene.max_edge == least[0] and watch.auto.chosen.rms == least[2]


def test_auto_keeps_the_authored_mesh_when_it_already_meets_the_target(floor, watches):
    far = PointLight(position=(0.0, 0.5, 0.0), color=(1.0, 1.0, 1.0), radius=20.0)  # reaches every corner
    scene = Scene(floor(1, 10.0), [far], (0.0, 0.0, 0.0))
    scene.set_target_error(0.5)
    calls = []
    watch = watches(scene, evaluate=lambda *a: calls.append(a[0]) or lighting.gouraud_error(*a))
    scene.set_auto_tessellation(True)
    tick(watch)
    until(watch, lambda: watch.auto is not None)
    assert watch.auto.chosen.max_edge is None and scene.max_edge is None
    assert calls == [scene.tessellation.authored]  # no finer level built nor evaluated
    assert scene.tessellation.built(scene.tessellation.max_edges[0]) is None


def test_a_failed_computation_is_reported_and_not_retried_until_the_lights_change(floor, watches):
    scene = Scene(floor(2, 4.0), [CENTRED], AMBIENT)
    clock = Clock()
    calls = []

    def broken(*args):
        calls.append(args)
        raise MemoryError("out of memory")

    watch = watches(scene, evaluate=broken, clock=clock)
    tick(watch)
    until(watch, lambda: scene.notice is not None and not watch.computing)
    assert scene.notice.error and "MemoryError" in scene.notice.text and "out of memory" in scene.notice.text
    for _ in range(5):
        tick(watch)
    assert len(calls) == 1 and watch.reading is None and not watch.computing
    scene.set_ambient((0.2, 0.2, 0.2))
    tick(watch)
    clock.now += SETTLE_SECONDS + 0.01
    until(watch, lambda: len(calls) == 2)


def test_close_stops_the_worker(floor):
    watch = ErrorWatch(Scene(floor(2, 4.0), [CENTRED]))
    tick(watch)
    watch.close()
    assert not watch._thread.is_alive()


def test_due_in_tells_a_waiting_viewer_when_to_tick_and_the_worker_calls_on_result(floor, watches):
    scene = Scene(floor(4, 10.0), [CENTRED], AMBIENT)
    clock, woken = Clock(), threading.Event()
    watch = watches(scene, clock=clock, on_result=woken.set)
    assert watch.due_in() is None  # nothing asked yet
    tick(watch)  # the first lights are handed over at once
    assert woken.wait(WAIT)  # called from the worker thread
    deadline = time.monotonic() + WAIT
    while watch.due_in() != 0.0:  # the result waits in the queue
        assert time.monotonic() < deadline
        time.sleep(0.002)
    until(watch, lambda: watch.reading is not None and not watch.computing)
    assert watch.due_in() is None  # all taken in: nothing to do until the lights move

    scene.update_light(0, position=(1.0, 0.5, 0.0))
    tick(watch)
    assert watch.due_in() == pytest.approx(SETTLE_SECONDS)
    clock.now += SETTLE_SECONDS / 2
    assert watch.due_in() == pytest.approx(SETTLE_SECONDS / 2)
    clock.now += SETTLE_SECONDS
    assert watch.due_in() == 0.0  # rested: the next tick hands the job over
