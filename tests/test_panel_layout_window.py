"""The panel as a user meets it in the real window: widgets that stay where the mouse aims while the
readouts change, a panel that follows the window's height and stays put, every item reachable,
popups that hide what is under them, and a light list that serves thousands of lights (issues 22
and 24). Input goes through the X server (xdotool) or glfw's window calls."""

from __future__ import annotations

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui

from app.model.error_watch import AutoChoice, LightingState
from app.model.scene import Scene, load_scene
from app.model.stats import FrameStats
from app.ui.panel import LIGHT_ROWS, PANEL_MARGIN, PANEL_WIDTH
from lighting import PointLight
from lighting.measuring.tradeoff import Level
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_first_minutes_window import SCENE_SPOT, Drawn, ItemRects, XInput
from tests.test_viewer_window import SIZE

pytestmark = pytest.mark.window


@pytest.fixture
def room() -> Scene:
    """The bundled room with its three lights, the panel shown."""
    return load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])


def frame_times(seconds: float) -> FrameStats:
    """Statistics whose every phase of every frame took `seconds`: the readouts' widest digits."""
    stats = FrameStats()
    for _ in range(240):
        stats.record(dict.fromkeys(("shading", "drawing", "panel", "swap"), seconds))
    return stats


def test_no_widget_moves_while_the_mouse_moves_over_the_panel_and_the_readouts_change(open_viewer, room, monkeypatch):
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(room, SIZE))
    viewer = x.viewer
    x.move(PANEL_WIDTH / 2, 300)
    first = drawn.layout()
    assert ("button", "Add light (N)") in first and ("input_text", "max edge (Enter)") in first
    light = np.array(room.lights[0].position)
    # what changed under the mouse: idle coming and going, frame times of every width, the error
    # going stale while a light moves and fresh again, the mouse over field after field
    cases = [(0.0004, False), (1.234, True), (0.0166, False), (87.6, True), (0.0022, True), (0.31, False)]
    for k, (seconds, idle) in enumerate(cases):
        viewer.stats = frame_times(seconds)
        viewer.idle = idle
        room.move_light(0, light + np.array([0.05 * (k + 1), 0.0, 0.0]))  # the error readout goes stale
        x.move(40 + 50 * k, 120 + 90 * k, frames=2)
        assert drawn.layout() == first, (seconds, idle)
    for _ in range(400):  # the lights rest: the error is computed, its readout current again
        if viewer.watch.reading is not None and not viewer.watch.stale:
            break
        viewer.step()
    x.move(PANEL_WIDTH - 30, 200)
    assert not viewer.watch.stale
    assert drawn.layout() == first


def panel_height(viewer) -> float:
    _, y0, _, y1 = viewer.controls.panel.rect
    return y1 - y0


def resize(x: XInput, width: int, height: int) -> None:
    glfw.set_window_size(x.viewer.window, width, height)
    for _ in range(30):  # the X server's configure event, then imgui's frames
        glfw.wait_events_timeout(0.02)
        x.frames(1)
        if glfw.get_window_size(x.viewer.window) == (width, height):
            break
    x.frames(4)


def test_the_panel_follows_the_window_height_as_it_shrinks_and_grows_again(open_viewer, room):
    x = XInput(open_viewer(room, SIZE))
    assert panel_height(x.viewer) == SIZE[1] - 2 * PANEL_MARGIN
    for width, height in ((800, 500), (1600, 900), (1280, 720)):
        resize(x, width, height)
        assert panel_height(x.viewer) == height - 2 * PANEL_MARGIN, (width, height)


def scroll_to_the_end(x: XInput) -> None:
    """The wheel over the sections' scrollbar (not over the light list, which scrolls itself)."""
    x.move(PANEL_MARGIN + PANEL_WIDTH - 12, 300)
    for _ in range(40):
        x.run("click", 5, frames=1)
    x.frames(3)


def test_every_item_can_be_scrolled_into_view_at_1280x720_with_8_lights_and_a_gl_1_4_contexts_reasons(
    open_viewer, room, monkeypatch
):
    while len(room.lights) < 8:
        room.add_light(room.camera.target)
    room.turn_off_render_path("arrays", "arrays: off, OpenGL 1.4 without GL_ARB_vertex_buffer_object " * 2)
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(room, (1280, 760)))
    x.viewer.mesh_draw.exact_off = "per-pixel view: off, it needs OpenGL 2.0 with GLSL 1.20; this context is 1.4 " * 2
    resize(x, 1280, 720)  # as a window manager fits the window to the screen after it opened
    scroll_to_the_end(x)
    status = min(rect[1] for label, rect in drawn.find("messages: saved files"))
    _, y0, _, y1 = x.viewer.controls.panel.rect
    assert y1 <= 720
    for key in (("button", "Save rig"), ("button", "Load rig"), ("collapsing_header", "Controls")):
        top, bottom = drawn.items[key][1], drawn.items[key][3]
        assert y0 < top and bottom <= status, (key, drawn.items[key], status)
    x.click(*drawn.center("collapsing_header", "Controls"))
    scroll_to_the_end(x)
    last = max(rect[3] for label, rect in drawn.texts().items() if label.startswith(("Esc: ", "Ctrl+Q")))
    assert y0 < last <= status


def test_dragging_the_panels_title_bar_leaves_the_panel_where_it_is(open_viewer, room):
    x = XInput(open_viewer(room, SIZE))
    before, camera = x.viewer.controls.panel.rect, (room.camera.yaw, room.camera.pitch)
    x.move(PANEL_WIDTH / 2, PANEL_MARGIN + 8)  # on the title bar
    x.run("mousedown", 1, frames=2)
    for k in range(1, 6):
        x.move(PANEL_WIDTH / 2 + 80 * k, PANEL_MARGIN + 8 + 30 * k, frames=2)
    x.run("mouseup", 1)
    assert x.viewer.controls.panel.rect == before
    assert (room.camera.yaw, room.camera.pitch) == camera  # nor did the drag reach the scene


def test_the_level_list_popup_hides_the_widgets_under_it(open_viewer, room, monkeypatch):
    items = ItemRects(monkeypatch, "begin_combo", "selectable")
    x = XInput(open_viewer(room, SIZE))
    x.click(*items.center("level (T)"))
    x.move(*SCENE_SPOT)
    image = x.viewer.screenshot()
    assert imgui.is_popup_open("", imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level)
    color = imgui.get_style().color_(imgui.Col_.popup_bg)
    background = np.round(np.array([color.x, color.y, color.z]) * 255)
    entries = [rect for label, rect in items.rects.items() if label.startswith("max edge")]
    assert entries
    # the popup's rows, right of their text: nothing but the popup's own background, opaque
    for _, y0, x1, y1 in entries:
        px, py = round(x1 - 4), round((y0 + y1) / 2)
        assert np.abs(image[py, px].astype(float) - background).max() <= 1, (px, py, image[py, px], background)


def many_lights(scene: Scene, count: int) -> None:
    lo, hi = scene.mesh.bounds
    side = int(np.ceil(np.sqrt(count)))
    spots = np.stack(np.meshgrid(np.linspace(lo[0], hi[0], side), np.linspace(lo[2], hi[2], side)), -1)
    y = lo[1] + 0.5
    scene.lights = [
        PointLight(position=(float(a), y, float(b)), color=(1.0, 1.0, 1.0), radius=0.3, name=f"l{k + 1}")
        for k, (a, b) in enumerate(spots.reshape(-1, 2)[:count])
    ]
    scene.select(0)


def test_with_4096_lights_the_panel_builds_the_rows_in_view_and_a_click_or_tab_selects(open_viewer, room, monkeypatch):
    many_lights(room, 4096)
    rows: list[str] = []
    real = imgui.selectable
    monkeypatch.setattr(imgui, "selectable", lambda label, *a, **k: rows.append(label) or real(label, *a, **k))
    items = ItemRects(monkeypatch, "selectable", "small_button")
    x = XInput(open_viewer(room, SIZE))
    rows.clear()
    x.frames(1)
    built = [label for label in rows if label[:1].isdigit()]
    assert 0 < len(built) <= LIGHT_ROWS + 2, built  # imgui's clipper builds the rows in view (and one measured)
    x.move(PANEL_WIDTH / 2, 300)
    x.click(*items.center("5: l5"))
    assert room.selected == 4
    x.move(*SCENE_SPOT)
    for _ in range(3):
        x.key("shift+Tab")
    assert room.selected == 1
    x.key("shift+Tab")
    rows.clear()
    x.key("shift+Tab")
    assert room.selected == 4095  # wrapped round to the last light: the list scrolled to show it
    assert "4096: l4096" in rows
    x.move(PANEL_WIDTH / 2, 300)
    x.click(*items.center("remove"))
    assert len(room.lights) == 4095


def await_reading(viewer) -> None:
    for _ in range(600):
        if viewer.watch.reading is not None and not viewer.watch.computing and not viewer.watch.stale:
            return
        viewer.step()
    raise AssertionError("no error reading")


def test_no_widget_moves_as_the_error_arrives_goes_stale_and_the_difference_views_notice_comes_and_goes(
    open_viewer, room, monkeypatch
):
    while len(room.lights) < 40:  # more lights reach the room than one pass of the exact view holds
        room.add_light(room.camera.target)
    room.select(0)
    room.show_error, room.view_mode = True, "difference"
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(room, SIZE))
    viewer = x.viewer
    await_reading(viewer)
    x.move(PANEL_WIDTH / 2, 250)
    first = drawn.layout()
    assert viewer.mesh_draw.exact.notice is not None
    x.move(*SCENE_SPOT)
    x.run("key", "t", frames=0)  # a finer level: its error not known yet, the error view waits for it
    states = set()
    for k in range(60):  # the cursor over the panel every frame: each frame builds it
        viewer.on_cursor(PANEL_WIDTH / 2, 250 + k % 2)
        viewer.step()
        states.add(viewer.watch.reading is None)
        assert drawn.layout() == first, k
    assert states == {True, False}  # it waited, then the error came
    for index in range(10, 40):  # lights off: the difference view draws them all, its notice goes
        room.update_light(index, enabled=False)
    room.move_light(0, np.array(room.lights[0].position) + np.array([0.1, 0.0, 0.0]))  # the error goes stale
    x.move(PANEL_WIDTH / 2, 310)
    assert viewer.mesh_draw.exact.notice is None and viewer.watch.stale
    assert drawn.layout() == first


def evaluation(scene: Scene, tried: int, met: bool = True, refused: str | None = None, stale: bool = False):
    """An auto evaluation of the scene's first `tried` levels, each wider in its digits than the last,
    the last chosen (under the target when `met`); `stale`: for other lights than the scene's."""
    target = scene.target_error
    levels = tuple(
        Level(max_edge, 12 * 10**k, 7 * 10**k, (0.5 if met and k == tried - 1 else 2.0) * target, 0.9 + k, 0.03 * 10**k)
        for k, max_edge in enumerate(scene.tessellation.candidates[:tried])
    )
    state = LightingState((), scene.ambient) if stale else LightingState.of(scene)
    return AutoChoice(state, scene.tessellation, target, levels, levels[-1], refused, "rms")


def below_the_tessellation_section(drawn: Drawn) -> dict[tuple[str, str], float]:
    """The tops of the widgets drawn after the Tessellation section (from the Error view's first on)."""
    layout = list(drawn.layout().items())
    start = next(k for k, (key, _) in enumerate(layout) if key == ("checkbox", "heat map of the error (E)"))
    return dict(layout[start:])


def test_no_widget_below_the_tessellation_section_moves_as_auto_evaluations_arrive_or_adaptive_mode_comes_and_goes(
    open_viewer, room, monkeypatch
):
    room.set_auto_tessellation(True)
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(room, SIZE))
    watch = x.viewer.watch
    monkeypatch.setattr(watch, "tick", list)  # the panel shows the evaluations below, not the worker's
    watch.auto = None
    x.move(PANEL_WIDTH / 2, 300)
    first = below_the_tessellation_section(drawn)
    assert ("button", "Save rig") in first
    levels = len(room.tessellation.candidates)
    refusal = "max_edge: the level would have 12,345,678 triangles, more than the budget of 2,000,000 " * 2
    # one level, then every level, none under the target, a long refusal, stale, and back to none
    cases = [
        evaluation(room, 1),
        evaluation(room, levels, met=False),
        evaluation(room, 3, met=False, refused=refusal),
        evaluation(room, levels - 1, stale=True),
        evaluation(room, 2, refused=refusal, stale=True),
        None,
    ]
    for k, auto in enumerate(cases):
        watch.auto = auto
        x.move(40 + 40 * k, 250 + 60 * k, frames=2)
        assert drawn.find("auto chose" if auto else "auto: ")  # the evaluation is the one shown
        assert below_the_tessellation_section(drawn) == first, k
        if auto is not None and auto.refused:  # the refusal on one line, cut at the panel's edge
            (label, (_, y0, x1, y1)), *_ = drawn.find("finer levels not tried")
            assert label.endswith("...") and x1 <= PANEL_MARGIN + PANEL_WIDTH and y1 - y0 < 20, (label, x1, y1 - y0)
    room.set_auto_tessellation(False)
    x.move(PANEL_WIDTH / 2, 300)
    fixed = below_the_tessellation_section(drawn)
    x.key("a")  # adaptive on, its readouts changing with the lights and the max error
    assert room.adaptive
    light = np.array(room.lights[0].position)
    readouts = set()
    for k, max_error in enumerate((0.05, 0.004, 0.0005, 0.5)):
        room.set_max_error(max_error)
        room.move_light(0, light + np.array([0.3 * k, 0.0, 0.0]))
        x.move(60 + 50 * k, 280 + 50 * k, frames=2)
        readouts |= {label for label, _ in drawn.find(" ms, ") if " - " not in label}  # the update's line
        readouts |= {label for label, _ in drawn.find("drawing ")}
        assert below_the_tessellation_section(drawn) == fixed, max_error
    assert len(readouts) >= 6, readouts  # the update's figures and the mesh's size changed
    x.key("a")  # and off again
    assert not room.adaptive
    assert below_the_tessellation_section(drawn) == fixed


def test_at_1280x720_the_lights_editors_are_in_view_as_the_panel_opens(open_viewer, room, monkeypatch):
    """What the panel is for, without scrolling: the ambient, the light list and the selected light's
    editors (down to Add light), between the panel's top and its status line."""
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(room, SIZE))
    x.frames(3)
    status = min(rect[1] for label, rect in drawn.find("messages: saved files"))
    _, top, _, _ = x.viewer.controls.panel.rect
    for key in (
        ("selectable", "1: red"),
        ("selectable", "3: white"),
        ("small_button", "remove"),
        ("button", "Add light (N)"),
    ):
        assert key in drawn.items, key
        y0, y1 = drawn.items[key][1], drawn.items[key][3]
        assert top < y0 and y1 <= status, (key, drawn.items[key], status)
