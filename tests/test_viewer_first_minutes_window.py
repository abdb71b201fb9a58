"""What a new user meets in the first minutes, in the real window: dragging lights over the
floor, the views F and R, the keyboard and the panel (issue 10). Checked on the scene and on
screenshots; input goes through the viewer's glfw callbacks (or the X server, with xdotool)."""

from __future__ import annotations

import json
import subprocess

import glfw
import numpy as np
import pytest
from imgui_bundle import imgui

from app.gl.markers import display_color
from app.model.picking import project
from app.model.scene import Scene, load_scene
from app.ui.panel import PANEL_TITLE, PANEL_WIDTH
from tests.builders import DEFAULT_SCENE
from tests.test_viewer_window import SIZE, drag, render


@pytest.fixture
def room() -> Scene:
    """The bundled room with its red, blue and white lights, panel hidden."""
    scene = load_scene(DEFAULT_SCENE, aspect=SIZE[0] / SIZE[1])
    scene.show_panel = False
    return scene


def line_pixel_near(image: np.ndarray, x: float, y: float, color: np.ndarray, reach: int = 3) -> bool:
    """Whether a pixel of `color` (within 4 levels) lies within `reach` pixels of (x, y)."""
    xi, yi = round(x), round(y)
    window = image[yi - reach : yi + reach + 1, xi - reach : xi + reach + 1]
    return bool((np.abs(window - color).max(axis=2) <= 4).any())


def test_dragging_the_red_light_down_the_screen_slides_it_over_the_floor_with_a_drop_line(open_viewer, room):
    scene = room
    viewer = open_viewer(scene, SIZE)
    red = scene.lights[0]
    x, y, _ = project(scene.camera, np.array(red.position), *SIZE)
    drag(viewer, (x, y), (0.0, 120.0))
    image = render(viewer)

    moved = np.array(scene.lights[0].position)
    floor_y = scene.mesh.bounds[0][1]
    assert moved[1] == pytest.approx(red.position[1], abs=1e-9)  # it kept its height: 0.5 above the floor
    assert project(scene.camera, moved, *SIZE)[:2] == pytest.approx((x, y + 120.0), abs=1e-6)
    # the drop line: the light's color between the light and its foot on the floor, and the foot dot
    color = np.array(display_color(red.color)) * 255
    foot = np.array([moved[0], floor_y, moved[2]])
    for t in (0.3, 0.5, 0.7):
        at = project(scene.camera, moved + t * (foot - moved), *SIZE)
        assert line_pixel_near(image, at[0], at[1], color), t
    fx, fy, _ = project(scene.camera, foot, *SIZE)
    assert line_pixel_near(image, fx, fy, color, reach=1)


@pytest.mark.window
def test_a_window_too_large_for_memory_is_refused_at_once_with_its_size_and_the_limit():
    from app.gl.window import WindowError, open_window

    with pytest.raises(WindowError, match=r"^a 9000x9000 window needs about 1\.1 GiB .* limit of 1 GiB"):
        open_window(9000, 9000, "too large", visible=False)


@pytest.mark.window
def test_a_window_larger_than_the_gl_viewport_is_refused_naming_both_sizes(monkeypatch):
    from app.gl import window

    monkeypatch.setattr(window.GL, "glGetIntegerv", lambda name: (1024, 1024))
    with pytest.raises(window.WindowError, match=r"^a 1280x720 window is larger than this OpenGL draws \(1024x1024"):
        window.open_window(1280, 720, "too wide", visible=False)


@pytest.mark.parametrize(
    ("argv", "says"),
    [
        (["--size", "-5x10"], "--size: width and height must lie in 1..16384, got '-5x10'"),
        (["--frames", "-3"], "--frames: expected a whole number >= 1, got '-3'"),
        (["report", "--max-edges", "-1,2", "--no-gl"], "--max-edges: expected finite numbers > 0"),
    ],
)
def test_a_negative_value_is_refused_by_its_own_check_not_as_a_missing_argument(capsys, argv, says):
    from app.main import main

    try:
        status = main(argv)
    except SystemExit as e:  # argparse's usage error
        status = e.code
    err = capsys.readouterr().err
    assert status == 2 and says in err and "expected one argument" not in err, err


@pytest.mark.parametrize("command", [[], ["report", "--no-gl"]])
def test_a_scene_that_cannot_be_loaded_is_named_once(capsys, tmp_path, command):
    from app.main import main

    bad = tmp_path / "bad.obj"
    bad.write_text("v 0 0 0\nv x 0 0\nf 1 2 3\n")
    assert main([*command[:1], str(bad), *command[1:]]) == 2
    err = capsys.readouterr().err
    assert err.count(str(bad)) == 1 and f"cannot load {bad}:2: v: bad number 'x'" in err, err


# ----- the keyboard and the mouse through the X server (xdotool), with the panel shown --------


class XInput:
    """Real X input to the viewer's window with xdotool (keys go to the window under the pointer:
    Xvfb has no window manager), each action followed by frames that take it in."""

    def __init__(self, viewer) -> None:
        self.viewer = viewer
        self.window = glfw.get_x11_window(viewer.window)
        self.frames(2)

    def frames(self, n: int = 3) -> None:
        for _ in range(n):
            self.viewer.step()

    def run(self, *args: object, frames: int = 3) -> None:
        subprocess.run(["xdotool", *map(str, args)], check=True, timeout=20)
        self.frames(frames)

    def move(self, x: float, y: float, frames: int = 3) -> None:
        self.run("mousemove", "--window", self.window, round(x), round(y), frames=frames)

    def click(self, x: float, y: float, button: int = 1) -> None:
        self.move(x, y)
        self.run("click", button)

    def key(self, *names: str) -> None:
        self.run("key", *names)

    def scroll_panel(self, steps: int) -> None:
        """The wheel turned `steps` notches down over the panel's sections, then frames that take it in."""
        self.move(PANEL_WIDTH / 2, 300)
        for _ in range(steps):
            self.run("click", 5, frames=1)
        self.frames(2)


class ItemRects:
    """Where the panel drew its widgets last frame: imgui calls wrapped to record each item's
    rectangle by label, so a test can click into a field wherever the layout puts it."""

    def __init__(self, monkeypatch, *names: str) -> None:
        self.rects: dict[str, tuple[float, float, float, float]] = {}  # the first item of each label
        self._frame, self._seen = -1, set()
        for name in names:
            real = getattr(imgui, name)
            monkeypatch.setattr(imgui, name, self._recording(real))

    def _recording(self, real):
        def call(label, *args, **kwargs):
            result = real(label, *args, **kwargs)
            if imgui.get_frame_count() != self._frame:
                self._frame, self._seen = imgui.get_frame_count(), set()
            if label not in self._seen:
                self._seen.add(label)
                (x0, y0), (x1, y1) = imgui.get_item_rect_min(), imgui.get_item_rect_max()
                self.rects[label] = (x0, y0, x1, y1)
            return result

        return call

    def center(self, label: str) -> tuple[float, float]:
        x0, y0, x1, y1 = self.rects[label]
        return (x0 + x1) / 2, (y0 + y1) / 2

    def start(self, label: str) -> tuple[float, float]:
        """A point inside the item near its left end (where a field's text is, not a label)."""
        x0, y0, _, y1 = self.rects[label]
        return x0 + 12, (y0 + y1) / 2


@pytest.fixture
def room_with_panel(room) -> Scene:
    room.show_panel = True
    return room


SCENE_SPOT = (SIZE[0] - 60, 60)  # over the scene, clear of the panel, the lights and the mesh


def test_tab_selects_the_next_light_and_never_hands_the_keyboard_to_the_panel(open_viewer, room_with_panel):
    scene = room_with_panel
    x = XInput(open_viewer(scene, SIZE))
    rig, target = scene.rig_path, scene.target_error
    x.move(*SCENE_SPOT)
    x.key("Tab")
    assert scene.selected == 1 and not imgui.get_io().want_text_input
    x.key("e")  # went into the "rms <" field
    assert scene.show_error
    x.key("shift+Tab")
    assert scene.selected == 0 and not imgui.get_io().want_text_input
    x.key("9")  # replaced the rig path
    x.key("e")
    assert not scene.show_error and scene.rig_path == rig and scene.target_error == target


def test_keys_go_to_a_field_after_a_click_into_it_and_enter_esc_or_a_click_on_the_scene_give_them_back(
    open_viewer, room_with_panel, monkeypatch
):
    scene = room_with_panel
    items = ItemRects(monkeypatch, "input_text")
    x = XInput(open_viewer(scene, SIZE))
    label = "max edge (Enter)"  # the custom max edge field
    for give_back in (["key", "Return"], ["key", "Escape"], ["click", SCENE_SPOT]):
        x.click(*items.start(label))
        assert imgui.get_io().want_text_input, give_back
        x.key("h")  # typed into the field, not the scene's H (hide the panel)
        assert scene.show_panel, give_back
        x.key("BackSpace")
        if give_back[0] == "key":
            x.key(give_back[1])
        else:
            x.click(*give_back[1])
        assert not imgui.get_io().want_text_input, give_back
        assert not x.viewer.should_close, give_back  # Esc ended the edit, it did not quit
    x.key("e")
    assert scene.show_error


def test_esc_closes_an_open_popup_and_never_quits_ctrl_q_does(open_viewer, room_with_panel, monkeypatch):
    scene = room_with_panel
    items = ItemRects(monkeypatch, "begin_combo", "color_edit3")
    x = XInput(open_viewer(scene, SIZE))
    x.scroll_panel(3)  # the first light's color in view, clear of the status line
    popups = imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level
    combo = next(label for label in items.rects if label.startswith("level"))
    _, y0, x1, y1 = items.rects["color"]  # the first light's color: swatch, then its label, at the right
    swatch = x1 - imgui.calc_text_size("color").x - imgui.get_style().item_inner_spacing.x - (y1 - y0) / 2
    for opener in (items.center(combo), (swatch, (y0 + y1) / 2)):
        x.click(*opener)
        assert imgui.is_popup_open("", popups), opener
        x.move(*SCENE_SPOT)  # keys go to the window under the pointer
        x.key("Escape")
        assert not imgui.is_popup_open("", popups) and not x.viewer.should_close, opener
    x.key("Escape")
    x.key("Escape")
    assert not x.viewer.should_close
    x.key("q")
    assert not x.viewer.should_close
    x.key("ctrl+q")
    assert x.viewer.should_close


def test_the_wheel_over_the_panel_scrolls_only_the_panel_from_the_first_event(open_viewer, room_with_panel):
    scene = room_with_panel
    x = XInput(open_viewer(scene, SIZE))
    x.move(*SCENE_SPOT)
    distance = scene.camera.distance
    x.move(PANEL_WIDTH / 2, SIZE[1] / 2, frames=0)  # onto the panel and, before any frame, the wheel
    x.run("click", 5)
    assert scene.camera.distance == distance
    x.move(*SCENE_SPOT, frames=0)
    x.run("click", 5)
    assert scene.camera.distance > distance  # the scene still zooms, from its first event too


# ----- the panel's layout: nothing cut at 1280x720, the common sections without scrolling at 1920x1080 --


class CutItems:
    """Every widget and text line the panel draws, checked as it is drawn: an item whose right
    edge passes the right edge of the space left for it (the panel's content region) is cut."""

    DRAWN = (
        "text",
        "text_disabled",
        "text_colored",
        "bullet_text",
        "checkbox",
        "radio_button",
        "button",
        "small_button",
        "selectable",
        "input_text",
        "input_text_multiline",
        "input_text_with_hint",
        "drag_float",
        "input_double",
        "color_edit3",
        "begin_combo",
    )

    def __init__(self, monkeypatch) -> None:
        self.cut: dict[str, float] = {}
        self.sliders: list[str] = []
        for name in self.DRAWN:
            monkeypatch.setattr(imgui, name, self._checked(getattr(imgui, name)))
        real_slider = imgui.slider_float
        monkeypatch.setattr(
            imgui, "slider_float", lambda label, *a, **k: self.sliders.append(label) or real_slider(label, *a, **k)
        )

    def _checked(self, real):
        def call(*args, **kwargs):
            right = imgui.get_cursor_screen_pos().x + imgui.get_content_region_avail().x
            result = real(*args, **kwargs)
            past = imgui.get_item_rect_max().x - right
            if past > 0.5:
                label = next((a for a in args if isinstance(a, str)), "?")
                self.cut[label] = past
            return result

        return call


def long_named_scene(tmp_path) -> Scene:
    """The bundled room under a long file name (as stanford-bunny.obj's title line was cut)."""
    scene = load_scene(DEFAULT_SCENE, aspect=16 / 9)
    scene.path = tmp_path / "stanford-bunny-scanned-at-high-resolution.obj"
    scene.rig_path = tmp_path / "a-folder-with-a-long-name" / "stanford-bunny-scanned_rig.json"
    return scene


def test_at_1280x720_nothing_in_the_panel_is_cut_the_controls_help_included(open_viewer, tmp_path, monkeypatch):
    cut = CutItems(monkeypatch)
    items = ItemRects(monkeypatch, "collapsing_header")
    x = XInput(open_viewer(long_named_scene(tmp_path), (1280, 720)))
    x.move(PANEL_WIDTH / 2, 400)
    for _ in range(12):
        x.run("click", 5, frames=1)  # scroll the panel to its end
    x.frames(3)
    x.click(*items.start("Controls"))
    x.frames(3)
    assert not cut.cut, cut.cut
    assert not cut.sliders, cut.sliders  # a slider's handle covers the end of its value ("4.5", "0.02")


def test_at_1920x1080_the_common_sections_fit_without_scrolling(open_viewer, room_with_panel, monkeypatch):
    scrolls = []  # how far each child region (the sections, then the status line) can scroll
    real_end = imgui.end_child
    monkeypatch.setattr(imgui, "end_child", lambda: scrolls.append(imgui.get_scroll_max_y()) or real_end())
    x = XInput(open_viewer(room_with_panel, (1920, 1080)))
    x.frames(3)
    assert imgui.internal.find_window_by_name(PANEL_TITLE).scroll_max.y == 0
    assert len(scrolls) >= 2 and scrolls[-2:] == [0.0, 0.0], scrolls[-2:]


# ----- feedback: next to its cause, in a status line that never moves the layout ---------------


class Drawn:
    """What the panel drew in the last frame: (function, label) -> rectangle, in drawing order."""

    TEXT = ("text", "text_disabled", "text_colored", "text_wrapped", "bullet_text", "set_tooltip")
    ITEMS = ("button", "small_button", "checkbox", "input_text", "selectable", "collapsing_header")

    def __init__(self, monkeypatch) -> None:
        self.items: dict[tuple[str, str], tuple[float, float, float, float]] = {}
        self._frame = -1
        for name in (*self.TEXT, *self.ITEMS):
            monkeypatch.setattr(imgui, name, self._recording(name, getattr(imgui, name)))

    def _recording(self, name, real):
        def call(*args, **kwargs):
            result = real(*args, **kwargs)
            if imgui.get_frame_count() != self._frame:
                self._frame, self.items = imgui.get_frame_count(), {}
            label = next((a for a in args if isinstance(a, str)), "?")
            (x0, y0), (x1, y1) = imgui.get_item_rect_min(), imgui.get_item_rect_max()
            self.items.setdefault((name, label), (x0, y0, x1, y1))
            return result

        return call

    def texts(self) -> dict[str, tuple[float, float, float, float]]:
        return {label: rect for (name, label), rect in self.items.items() if name in self.TEXT}

    def find(self, part: str) -> list[tuple[str, tuple[float, float, float, float]]]:
        return [(label, rect) for label, rect in self.texts().items() if part in label]

    def center(self, name: str, label: str) -> tuple[float, float]:
        x0, y0, x1, y1 = self.items[(name, label)]
        return (x0 + x1) / 2, (y0 + y1) / 2

    def layout(self) -> dict[tuple[str, str], float]:
        """The top of every widget (not the text lines, which include the messages)."""
        return {key: rect[1] for key, rect in self.items.items() if key[0] in self.ITEMS}


def visible_in_panel(rect, panel) -> bool:
    x0, y0, x1, y1 = rect
    return panel[0] <= x0 and x1 <= panel[2] and panel[1] <= y0 and y1 <= min(panel[3], SIZE[1])


def test_rig_results_show_in_view_without_moving_the_layout_and_a_success_clears_a_refusal(
    open_viewer, room_with_panel, tmp_path, monkeypatch
):
    scene = room_with_panel
    good, bad = tmp_path / "rig.json", tmp_path / "broken.json"
    bad.write_text("{broken")
    scene.rig_path = good
    drawn = Drawn(monkeypatch)
    x = XInput(open_viewer(scene, SIZE))
    x.move(PANEL_WIDTH / 2, 400)
    for _ in range(12):
        x.run("click", 5, frames=1)  # scroll to the rig section at the end
    x.move(*SCENE_SPOT)
    before = drawn.layout()
    x.click(*drawn.center("button", "Save rig"))
    x.move(*SCENE_SPOT)
    assert good.exists()
    (said,) = drawn.find("rig saved")
    assert visible_in_panel(said[1], x.viewer.controls.panel.rect), said
    assert drawn.layout() == before  # the message took no room from the widgets

    scene.rig_path = bad
    x.click(*drawn.center("button", "Load rig"))
    x.move(*SCENE_SPOT)
    (refused,) = drawn.find("refused")
    assert visible_in_panel(refused[1], x.viewer.controls.panel.rect) and drawn.layout() == before
    scene.rig_path = good
    x.click(*drawn.center("button", "Save rig"))
    x.move(*SCENE_SPOT)
    assert drawn.find("rig saved") and not drawn.find("refused")
    assert drawn.layout() == before


def test_a_typed_edge_length_is_written_as_typed_and_one_that_does_not_parse_says_so(
    open_viewer, room_with_panel, monkeypatch
):
    scene = room_with_panel
    drawn = Drawn(monkeypatch)
    items = ItemRects(monkeypatch, "input_text")
    x = XInput(open_viewer(scene, SIZE))
    field = "max edge (Enter)"
    for typed, says in (("0.001", "0.001"), ("abc", "abc")):
        x.click(*items.start(field))
        x.key("ctrl+a")
        x.run("type", typed)
        x.key("Return")
        x.move(*SCENE_SPOT)
        messages = [label for label, _ in drawn.find(says)]
        assert messages, (typed, list(drawn.texts()))
        assert not any("0.0010000000" in label for label in drawn.texts()), typed
    assert any("not a number" in label for label in messages), messages


def test_the_first_frame_says_no_frame_is_timed_yet_instead_of_0_fps(open_viewer, room_with_panel, monkeypatch):
    drawn = Drawn(monkeypatch)
    viewer = open_viewer(room_with_panel, SIZE)
    viewer.screenshot()  # as `--frames 1` does
    texts = list(drawn.texts())
    assert not any("0.0 fps" in text for text in texts), texts
    assert any(text.startswith("fps -") for text in texts), texts


# ----- the report on a model whose finer levels would not fit ----------------------------------


QUAD = "v -5 0 -5\nv 5 0 -5\nv 5 0 5\nv -5 0 5\nvn 0 1 0\nf 1//1 3//1 2//1\nf 1//1 4//1 3//1\n"


def test_the_report_prints_what_it_measured_when_finer_levels_exceed_the_triangle_budget(tmp_path, capsys):
    from app.main import main

    scene = tmp_path / "quad.obj"
    scene.write_text(QUAD)  # 2 triangles: budget 200,000; 12 halvings would need ~33 million
    status = main(["report", str(scene), "--no-gl", "--levels", "12", "--samples", "1", "--target", "1e-9"])
    out, err = capsys.readouterr()
    assert status == 0, err
    rows = [line for line in out.splitlines() if line.startswith(("as authored", "max edge"))]
    assert len(rows) >= 6 and "not built, over the budget of 200,000 triangles" in out
    assert "over the triangle budget" in out.splitlines()[-1]  # the verdict says why it stopped


def test_the_report_never_prints_a_negative_cost_from_timing_noise(tmp_path):
    from app.report.measure import FrameTiming, Report, Row
    from app.report.table import format_table
    from lighting.measuring.tradeoff import Level

    scene = tmp_path / "quad.obj"
    scene.write_text(QUAD)
    levels = [Level(None, 2, 4, 0.5, 0.6, 0.0021), Level(1.0, 200, 121, 0.001, 0.002, 0.0011)]
    rows = [Row(level, "immediate") for level in levels]
    timing = FrameTiming(None, "--no-gl given")
    verdict = format_table(Report(str(scene), 1, "m", 1, 0.02, rows, timing)).splitlines()[-1]
    assert "-0.001" not in verdict and "no measurable extra" in verdict, verdict


def test_every_key_of_the_controls_table_reaches_the_scene_with_the_panel_shown(
    open_viewer, room_with_panel, tmp_path, monkeypatch
):
    monkeypatch.chdir(tmp_path)
    scene = room_with_panel
    x = XInput(open_viewer(scene, SIZE))
    x.move(*SCENE_SPOT)
    camera = scene.camera
    startup = (camera.target.copy(), camera.distance)

    def press(key: str, check) -> None:
        before = check()
        x.key(key)
        assert not imgui.get_io().want_text_input, key
        assert check() != before, key

    press("2", lambda: scene.selected)
    press("Tab", lambda: scene.selected)
    press("shift+Tab", lambda: scene.selected)
    press("Right", lambda: scene.lights[1].position)
    press("Page_Up", lambda: scene.lights[1].position[1])
    press("plus", lambda: scene.lights[1].radius)
    press("minus", lambda: scene.lights[1].radius)
    press("space", lambda: scene.lights[1].enabled)
    press("n", lambda: len(scene.lights))
    press("Delete", lambda: len(scene.lights))
    press("t", lambda: scene.max_edge)
    press("shift+t", lambda: scene.max_edge)
    press("e", lambda: scene.show_error)
    x.run("mousemove", "--window", x.window, SIZE[0] - 200, SIZE[1] - 200)
    x.run("mousedown", 1, frames=1)
    x.move(SIZE[0] - 120, SIZE[1] - 180, frames=1)
    x.run("mouseup", 1)  # an orbit (about the target), and a zoom toward the cursor: F then frames again
    press("ctrl+z", lambda: len(scene.lights))  # the light Delete removed is back
    press("ctrl+shift+z", lambda: len(scene.lights))
    press("ctrl+z", lambda: len(scene.lights))
    press("ctrl+y", lambda: len(scene.lights))
    x.run("click", 4)
    press("f", lambda: (tuple(camera.target), camera.distance))
    press("r", lambda: (tuple(camera.target), camera.distance, camera.yaw))
    assert tuple(camera.target) == tuple(startup[0]) and camera.distance == startup[1]
    press("p", lambda: sorted(tmp_path.glob("scene-*.png")))
    press("h", lambda: scene.show_panel)
    press("h", lambda: scene.show_panel)
    press("F1", lambda: scene.show_help)
    press("question", lambda: scene.show_help)
    x.key("Escape")
    assert not x.viewer.should_close
    x.key("ctrl+q")
    assert x.viewer.should_close


def test_normals_on_the_command_line_reach_the_loader_for_the_viewer_and_the_report(tmp_path, capsys, monkeypatch):
    import app.main
    from app.main import main

    obj = tmp_path / "pyramid.obj"  # positions only, no vn and no s: "auto" makes it smooth within 40 degrees
    obj.write_text("v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nv 0.5 0.05 0.5\nf 1 2 5\nf 2 3 5\nf 3 4 5\nf 4 1 5\n")
    for normals, vertices in (("flat", 12), ("smooth", 5), ("auto", 5)):
        assert main(["report", str(obj), "--no-gl", "--json", "--levels", "1", "--normals", normals]) == 0
        assert json.loads(capsys.readouterr().out)["levels"][0]["vertices"] == vertices, normals
    seen = []

    def load_scene(*args, normals, **kwargs):
        seen.append(normals)
        raise OSError("seen")  # the viewer stops there, before opening a window

    monkeypatch.setattr(app.main, "load_scene", load_scene)
    assert main([str(obj), "--normals", "flat", "--frames", "1"]) == 2
    assert seen == ["flat"]
    with pytest.raises(SystemExit):
        main([str(obj), "--normals", "bent"])
    assert "invalid choice: 'bent'" in capsys.readouterr().err
