"""The imgui panel: one function per section, each reading the scene and adding the edits its widgets ask for.

No widget state is kept outside the scene: every frame the widgets show the
scene's current values. The panel does not edit the scene: `draw_panel` returns
the edits (`Scene` methods to call) and the viewer applies them after the frame.

Laid out for the panel's width: long lines wrap, values are typed or dragged
(no slider handle covers their digits). The sections scroll above a status line
of fixed height at the bottom, always in view, that shows the latest result (a
saved file, a refused rig or value) without moving any widget.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from imgui_bundle import imgui, imgui_ctx, implot

from app.gl.capabilities import Features
from app.gl.markers import display_color
from app.model.bake import bake_into_folder
from app.model.error_watch import AutoChoice, ErrorWatch
from app.model.heatmap import DIFFERENCE_TOP, STOPS, heat_top
from app.model.keys import KEYS
from app.model.panel_refresh import REFRESH_HZ
from app.model.picking import project_points
from app.model.scene import DEFAULT_SCENE, RENDER_PATHS, TARGET_KINDS, VIEW_MODES, Edit, Scene
from app.model.stats import FrameStats
from lighting.io.load import EXTENSIONS
from lighting.light import MAX_COLOR
from lighting.measuring.tradeoff import Level, level_label

PANEL_WIDTH = 380
#: Space between the panel and the window's top, left and bottom edges (window pixels).
PANEL_MARGIN = 10
#: Shortest panel: its title bar and a few lines, in a window smaller than that.
MIN_PANEL_HEIGHT = 100.0
#: The panel stands where it is put and follows the window's height: a drag of its title bar or
#: edge would move it over the scene, and a size kept from a smaller window leaves items below
#: the fold (or empty space under them); its background is cleared by the viewer (`draw_panel`).
_WINDOW_FLAGS = (
    imgui.WindowFlags_.no_background
    | imgui.WindowFlags_.no_move
    | imgui.WindowFlags_.no_resize
    | imgui.WindowFlags_.no_collapse
)
#: The panel window's title, its imgui name.
PANEL_TITLE = "vertexlight"
#: Height of the status line, in text lines: a message longer than that is cut (its tooltip has it all).
STATUS_LINES = 4
_COLOR_FLAGS = imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.hdr
_LOG_DRAG = imgui.SliderFlags_.logarithmic | imgui.SliderFlags_.no_round_to_format | imgui.SliderFlags_.always_clamp
_ENTER = imgui.InputTextFlags_.enter_returns_true
_ERROR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
_OK = imgui.ImVec4(0.6, 1.0, 0.6, 1.0)
_STALE = imgui.ImVec4(1.0, 0.8, 0.35, 1.0)
#: The View section's name for each of the scene's view modes.
VIEW_LABELS = dict(zip(VIEW_MODES, ("vertex lighting", "exact per pixel", "split", "difference"), strict=True))
_DIVIDER = imgui.IM_COL32(235, 235, 235, 230)


def _color(values: list[float]) -> tuple[float, float, float]:
    """A color from a widget: clipped into the range lights accept, each component as the person
    meant it (`typed_value`: 0.15, not 0.15000000596046448, in the rig saved)."""
    return tuple(typed_value(v) for v in np.clip(values, 0.0, MAX_COLOR))  # type: ignore[return-value]


def rig_save_path(path: Path) -> Path:
    """Where Save rig writes the rig named `path`: there, except for a file of the checkout's bundled
    scene (`assets/`), which is never overwritten: the current directory instead, as screenshots go."""
    if path.resolve().parent == DEFAULT_SCENE.parent:
        return Path.cwd() / path.name
    return path


@dataclass(frozen=True)
class ExactStatus:
    """What the View section says of the per-pixel view: why it cannot run (`off`), what its last draw left out."""

    off: str | None = None
    notice: str | None = None


@dataclass
class PanelInput:
    """What the user asked for in the panel this frame: scene edits, in order, and a screenshot;
    and where the panel window lies (x, y, width, height in window coordinates: its background,
    which imgui does not draw, is to be cleared there; see `draw_panel`)."""

    edits: list[Edit] = field(default_factory=list)
    screenshot: bool = False
    open: Path | None = None  # a model file to open in place of the scene
    background: tuple[float, float, float, float] | None = None


def draw_panel(
    scene: Scene,
    stats: FrameStats,
    watch: ErrorWatch,
    exact: ExactStatus | None = None,
    idle: bool = False,
    features: Features | None = None,
) -> PanelInput:
    """The whole panel, and what the user asked for in it; `exact`: the per-pixel view's state;
    `idle`: the viewer waits for events after this frame (the panel says so); `features`: the GL
    context's (its summary is the render path's tooltip).

    The window is drawn without its background: blending that rectangle over the scene (a
    third of a 1280x720 frame) was the largest part of the panel's rasterising under
    llvmpipe; the caller clears `background` to the opaque window color instead."""
    imgui.set_next_window_pos((PANEL_MARGIN, PANEL_MARGIN), imgui.Cond_.always)
    imgui.set_next_window_size(panel_size(imgui.get_io().display_size.y), imgui.Cond_.always)
    asked = PanelInput()
    edits = asked.edits
    popup = imgui.get_style().color_(imgui.Col_.popup_bg)
    opaque = imgui.ImVec4(popup.x, popup.y, popup.z, 1.0)  # a popup (level list, color picker) hides what is under it
    with (
        imgui_ctx.push_style_color(imgui.Col_.popup_bg, opaque),
        imgui_ctx.begin(PANEL_TITLE, None, _WINDOW_FLAGS) as window,
    ):
        asked.background = (*imgui.get_window_pos(), *imgui.get_window_size())
        if window.expanded:
            status = STATUS_LINES * imgui.get_text_line_height_with_spacing() + imgui.get_style().item_spacing.y
            with imgui_ctx.begin_child("sections", (0, -status)), imgui_ctx.push_text_wrap_pos(0.0):
                asked.screenshot = _scene_section(scene, edits)  # every line above wraps at the panel's edge
                asked.open = _open_section(scene, edits)
                _stats_section(stats, watch, idle)
                _lights_section(scene, edits)  # what the panel is for: in view at 1280x720
                _tessellation_section(scene, watch, edits)
                _error_view_section(scene, watch, edits)
                _view_section(scene, exact or ExactStatus(), edits)
                _render_section(scene, edits, features)
                _rig_section(scene, edits)
                _help_section()
            _status_line(scene, status)
    return asked


def panel_size(window_height: float) -> tuple[float, float]:
    """The panel's size in a window `window_height` tall: PANEL_WIDTH wide, the window's height
    less the margins above and below (at least MIN_PANEL_HEIGHT)."""
    return PANEL_WIDTH, max(MIN_PANEL_HEIGHT, window_height - 2 * PANEL_MARGIN)


def _scene_section(scene: Scene, edits: list[Edit]) -> bool:
    """The scene's name and size, the screenshot and bake buttons and their folder; True when the
    screenshot button was pressed."""
    mesh = scene.tessellation.authored
    name = scene.path.name if scene.path else "(mesh)"
    texture = Path(mesh.texture).name if mesh.texture else "none"
    imgui.text(f"{name}: {mesh.triangle_count:,} triangles, {mesh.vertex_count:,} vertices; texture: {texture}")
    shot = imgui.button("Screenshot (P)")
    imgui.same_line()
    if imgui.button("Bake"):
        edits.append(Edit(bake_into_folder))
    imgui.set_item_tooltip("write the mesh as drawn with its displayed colors: STEM_lit-TIME.ply in this folder")
    imgui.same_line()
    if imgui.button("Open..."):
        edits.append(Edit(Scene.toggle_open_field))
    imgui.set_item_tooltip("show the field to open another model (or drop its file on the window)")
    imgui.same_line()
    imgui.set_next_item_width(-1)
    folder = str(scene.screenshot_folder or "")
    changed, text = imgui.input_text_with_hint("##screenshots", "screenshot folder", folder)
    if changed:
        chosen = (Path(text.strip()) if text.strip() else None,)
        edits.append(
            Edit(Scene.set_screenshot_folder, chosen, refused="screenshot folder", code_name="screenshot_folder")
        )
    imgui.set_item_tooltip("the folder screenshots are saved in (empty: the current directory)")
    return shot


def _open_section(scene: Scene, edits: list[Edit]) -> Path | None:
    """The Open field (a path; Enter or the button opens it) and the recent files, when shown; the
    file to open."""
    if not scene.show_open_field:
        return None
    chosen = scene.open_field.strip() if imgui.button("Open") else ""
    imgui.set_item_tooltip(f"open the model in the field in place of this one ({', '.join(EXTENSIONS)})")
    imgui.same_line()
    imgui.set_next_item_width(-1)
    entered, text = imgui.input_text_with_hint(
        "##open", "model file, Enter", scene.open_field, imgui.InputTextFlags_.enter_returns_true
    )
    imgui.set_item_tooltip("type a model's path and press Enter, or drop the file on the window")
    if text != scene.open_field:
        edits.append(Edit(Scene.set_open_field, (text,)))
    if entered:
        chosen = text.strip()
    if scene.recent_files and imgui.begin_combo("##recent", "recent files"):
        for recent in scene.recent_files:
            if imgui.selectable(str(recent), False)[0]:
                chosen = str(recent)
        imgui.end_combo()
    return Path(chosen) if chosen else None


def _render_section(scene: Scene, edits: list[Edit], features: Features | None) -> None:
    imgui.separator_text("Render path")
    auto = f"auto ({scene.auto_render_path})"
    if imgui.radio_button(auto, not scene.render_forced):
        edits.append(Edit(Scene.set_render_path, (None,)))
    # why auto chose its path, and what the context offers: a tooltip, so that the reason changing
    # from a guess to a measurement never moves the widgets below (a wrapped line would)
    imgui.set_item_tooltip(scene.auto_render_reason + (f"\n{features.summary()}" if features is not None else ""))
    for path in RENDER_PATHS:
        imgui.same_line()
        imgui.begin_disabled(path in scene.render_paths_off)  # the context cannot draw it: greyed, see below
        if imgui.radio_button(path, scene.render_forced and scene.render_path == path):
            edits.append(Edit(Scene.set_render_path, (path,)))
        imgui.end_disabled()
    for reason in scene.render_paths_off.values():  # what the GL context lacks (the View section says its own)
        imgui.text_colored(_ERROR, reason)
    changed, cull = imgui.checkbox("hide faces seen from behind", scene.cull_back_faces)
    if changed:
        edits.append(Edit(Scene.set_cull_back_faces, (cull,)))


#: Rows of the light list in view at once; more lights scroll inside it (only the rows in view are
#: built: 4,096 lights cost the panel what 8 do).
LIGHT_ROWS = 8


def _lights_section(scene: Scene, edits: list[Edit]) -> None:
    """The ambient color, the list of lights (on / off, click to select, as keys 1-9 and Tab do)
    and the selected light's editors below it: one light's widgets whatever their number."""
    imgui.separator_text("Lighting")
    changed, ambient = imgui.color_edit3("ambient", list(scene.ambient), _COLOR_FLAGS)
    if changed:
        edits.append(Edit(Scene.set_ambient, (_color(ambient),)))
    _light_list(scene, edits)
    index = scene.selected
    if index is not None:
        with imgui_ctx.push_id(f"light {index}"):
            if _light_widgets(scene, index, edits):
                edits.append(Edit(Scene.remove_light, (index,)))
    else:
        imgui.text_disabled("no light selected: click one in the list or on its marker")
    if imgui.button("Add light (N)"):
        edits.append(Edit(Scene.add_light, (scene.camera.target,)))


def light_title(scene: Scene, index: int) -> str:
    """A light's line in the list: its number (its key up to 9) and name, "(off)" when off."""
    light = scene.lights[index]
    return f"{index + 1}: {light.name or 'light'}" + ("" if light.enabled else " (off)")


def _light_list(scene: Scene, edits: list[Edit]) -> None:
    """One row per light in a region LIGHT_ROWS rows tall at most, only the rows in view built
    (imgui's list clipper); the region scrolls to the selected light when it changes."""
    count = len(scene.lights)
    if not count:
        imgui.text_disabled("no lights: Add light (N)")
        return
    style, row = imgui.get_style(), imgui.get_frame_height_with_spacing()
    height = min(count, LIGHT_ROWS) * row - style.item_spacing.y + 2 * style.window_padding.y  # no scrollbar for 8
    with imgui_ctx.begin_child("lights", (0, height), imgui.ChildFlags_.borders):
        selected = scene.selected
        if selected is not None and imgui.get_state_storage().get_int(imgui.get_id("shown"), -1) != selected:
            imgui.get_state_storage().set_int(imgui.get_id("shown"), selected)
            top = imgui.get_scroll_y()
            at = selected * row
            if not top <= at <= top + height - 2 * row:  # out of view: scrolled to it
                imgui.set_scroll_y(max(0.0, at - (min(count, LIGHT_ROWS) // 2) * row))
        clipper = imgui.ListClipper()
        clipper.begin(count, row)
        while clipper.step():
            for index in range(clipper.display_start, clipper.display_end):
                with imgui_ctx.push_id(str(index)):
                    _light_row(scene, index, edits)
        clipper.end()


def _light_row(scene: Scene, index: int, edits: list[Edit]) -> None:
    """A light's row: on / off, its color, its title (a click selects it)."""
    light = scene.lights[index]
    changed, enabled = imgui.checkbox("##enabled", light.enabled)
    if changed:
        edits.append(Edit(Scene.update_light, (index,), {"enabled": enabled}, refused=f"light {index + 1}"))
    imgui.set_item_tooltip("on / off (Space for the selected light)")
    imgui.same_line()
    imgui.color_button("##swatch", imgui.ImVec4(*display_color(light.color), 1.0), imgui.ColorEditFlags_.no_tooltip)
    imgui.same_line()
    # the row's width: a selectable's box reaches half the item spacing past each side of its size
    width = imgui.get_content_region_avail().x - imgui.get_style().item_spacing.x
    if imgui.selectable(light_title(scene, index), index == scene.selected, 0, (width, 0))[0]:
        edits.append(Edit(Scene.select, (index,)))


def _light_widgets(scene: Scene, index: int, edits: list[Edit]) -> bool:
    """The editors of light `index` (the selected one), asked for as one edit (a refused value is
    reported, the light kept); True when its remove button was pressed."""
    light, changes = scene.lights[index], {}
    right = imgui.get_cursor_pos_x() + imgui.get_content_region_avail().x  # the line's end
    imgui.text(light_title(scene, index))
    imgui.same_line(right - imgui.calc_text_size("remove").x - 2 * imgui.get_style().frame_padding.x)
    removed = imgui.small_button("remove")
    imgui.indent()
    changed, color = imgui.color_edit3("color", list(light.color), _COLOR_FLAGS)
    if changed:
        changes["color"] = _color(color)
    lo, hi = scene.radius_range(light.radius)
    changed, radius = imgui.drag_float("radius", light.radius, 0.005 * light.radius, lo, hi, "%.4g", _LOG_DRAG)
    if changed:
        changes["radius"] = typed_value(radius)
    position = _position_fields(light.position)
    if position is not None:
        changes["position"] = position
    imgui.unindent()
    if changes:
        edits.append(Edit(Scene.update_light, (index,), changes, refused=f"light {index + 1}"))
    return removed


#: The position fields' label, on the line above them: each coordinate applies on Enter, as the other
#: typed fields do, and the three fields take the whole line, so 12 significant digits show.
POSITION_LABEL = "position (Enter applies a coordinate)"


def _position_fields(position: tuple[float, float, float]) -> tuple[float, float, float] | None:
    """A light's position as three typed float64 fields on one line under their label; the new position
    when one was typed (Enter), the other coordinates kept bit for bit. Not a drag field: imgui's hold
    float32, which rounds a coordinate to 1/16 at 1e6 from the origin (64 at 1e9) and would move the
    light off a small model there; a light is dragged in the scene, or moved with the arrow keys.
    Twelve significant digits: a millimetre at 1e9 units."""
    imgui.text(POSITION_LABEL)
    spacing = imgui.get_style().item_inner_spacing.x
    width = (imgui.get_content_region_avail().x - 2 * spacing) / 3
    typed = None
    for k in range(3):
        if k:
            imgui.same_line(0, spacing)
        imgui.set_next_item_width(width)
        entered, value = imgui.input_double(f"##position {k}", position[k], 0.0, 0.0, "%.12g", _ENTER)
        if entered and value != position[k]:
            typed = (*position[:k], value, *position[k + 1 :])
    return typed


def _rig_section(scene: Scene, edits: list[Edit]) -> None:
    imgui.separator_text("Light rig (JSON)")
    rig_path = scene.rig_path
    lines = 2 * imgui.get_text_line_height() + 2 * imgui.get_style().frame_padding.y
    flags = imgui.InputTextFlags_.word_wrap | imgui.InputTextFlags_.ctrl_enter_for_new_line
    changed, text = imgui.input_text_multiline("##rig file", str(rig_path or ""), (-1, lines), flags)
    if changed:
        text = text.replace("\n", "").strip()
        rig_path = Path(text) if text else None
        edits.append(Edit(Scene.set_rig_path, (rig_path,)))
    imgui.set_item_tooltip("the rig file Save and Load use (a JSON file): its whole path")
    save = imgui.button("Save rig")
    imgui.same_line()
    load = imgui.button("Load rig")
    if (save or load) and rig_path is None:
        edits.append(Edit(Scene.notify, ("rig: enter a file name first",), {"error": True}))
    elif save:
        target = rig_save_path(rig_path)
        if target != rig_path:  # the field shows where it went: Load rig reads it back
            edits.append(Edit(Scene.set_rig_path, (target,)))
        edits.append(Edit(Scene.save_rig_file, (target,)))
    elif load:
        edits.append(Edit(Scene.load_rig_file, (rig_path,)))


def _stats_section(stats: FrameStats, watch: ErrorWatch, idle: bool) -> None:
    """The frame's readouts, each on a line of its own that never wraps, the numbers in fixed
    columns: whatever their digits, "idle" coming or going, the error going stale, no line
    grows or appears, so nothing below moves under the mouse."""
    imgui.separator_text(f"Frame (readouts refresh at {REFRESH_HZ} Hz)")
    m, c = stats.medians(), stats.counts
    with imgui_ctx.push_text_wrap_pos(-1.0):  # one line each, whatever it holds
        right = imgui.get_cursor_pos_x() + imgui.get_content_region_avail().x  # the line's end
        if stats.count:
            imgui.text(f"{stats.fps():.1f} fps, frame {readout_ms(m['frame'])} ms (median)")  # room for idle
            imgui.set_item_tooltip("the median of the drawn frames (none is drawn while idle)")
        else:
            imgui.text("fps -: no frame timed yet (the first frame)")
        if idle:  # in a column of its own at the line's end: the line is never longer for it
            imgui.same_line(right - imgui.calc_text_size(_IDLE).x)
            imgui.text_disabled(_IDLE)
            imgui.set_item_tooltip("idle: nothing changes, no frame drawn until something does")
        _phase_table(stats)
        imgui.text(f"lights {c.lights:,}, skipped {c.lights_skipped:,}")
        imgui.text(f"vertices lit {c.vertices_lit:,} (last lighting update)")
        _error_readout(watch)
    times = stats.frame_times() * 1e3
    if len(times) and implot.begin_plot("##frame times", (-1, 44), implot.Flags_.no_legend | implot.Flags_.no_menus):
        top, clipped = stats.plot_top()
        implot.setup_axes("", "", implot.AxisFlags_.no_tick_labels, implot.AxisFlags_.no_tick_labels)
        implot.setup_axes_limits(0, len(times), 0, top, imgui.Cond_.always)
        implot.plot_line("frame", np.ascontiguousarray(times))
        label = f"0 to {top:.0f} ms" + (", slower clipped" if clipped else "")  # the scale inside: no ticks
        implot.plot_text(label, 0, top, (imgui.calc_text_size(label).x / 2 + 4, 8))
        implot.end_plot()


#: The word that says the viewer waits for events, at the end of the Frame section's first line.
_IDLE = "idle"
#: The widest number `readout_ms` writes: every column of the phase table holds it.
_WIDEST_MS = "000000"  # five characters and a space between columns


def readout_ms(seconds: float) -> str:
    """Seconds as milliseconds in at most five characters: three decimals below 1 ms (0.331),
    three significant digits below a second (2.85, 16.6, 206), whole milliseconds above (1234,
    99999 at most): the readouts' columns are sized for that."""
    ms = seconds * 1e3
    if not math.isfinite(ms) or ms < 0:
        return "-"
    if ms >= 99999.5:
        return "99999"
    if ms >= 999.5:
        return f"{ms:.0f}"
    return f"{ms:.3f}" if ms < 1 else f"{ms:#.3g}".rstrip(".")


def _phase_table(stats: FrameStats) -> None:
    """The median milliseconds of each phase of the frame, under their names, in columns of fixed
    width (wide enough for any value `readout_ms` writes)."""
    m = stats.medians()
    names = ("shade", "draw", "panel", "swap")
    width = max(imgui.calc_text_size(text).x for text in (*names, _WIDEST_MS))
    flags = imgui.TableFlags_.sizing_fixed_fit | imgui.TableFlags_.no_host_extend_x
    with imgui_ctx.begin_table("phases", 1 + len(names), flags) as table:
        if not table:
            return
        imgui.table_setup_column("ms", imgui.TableColumnFlags_.width_fixed, imgui.calc_text_size("ms: ").x)
        for name in names:
            imgui.table_setup_column(name, imgui.TableColumnFlags_.width_fixed, width)
        imgui.table_next_row()
        for text in ("", *names):
            imgui.table_next_column()
            imgui.text_disabled(text)
        imgui.table_next_row()
        imgui.table_next_column()
        imgui.text("ms:")
        for phase in ("shading", "drawing", "panel", "swap"):
            imgui.table_next_column()
            imgui.text(readout_ms(m[phase]) if stats.count else "-")
    imgui.set_item_tooltip(
        "median milliseconds of each part of the frame: shading the vertices, drawing the scene, the "
        "panel, and the rest (swap, waiting for the rasteriser)"
    )


def _error_readout(watch: ErrorWatch) -> None:
    """The error of the level drawn against exact lighting, and how current it is: two lines
    always, the second saying whether the first is current (stale, computing, waiting)."""
    reading = watch.reading
    if reading is None:
        imgui.text("error rms -, max -")
    elif watch.stale:
        imgui.text_colored(_STALE, f"error rms {reading.level.rms:.4f}, max {reading.level.max:.3f} (stale)")
    else:
        imgui.text(f"error rms {reading.level.rms:.4f}, max {reading.level.max:.3f}")
    s = watch.samples
    imgui.set_item_tooltip(f"against exact lighting at {s * s} points per triangle (samples={s}), in the background")
    if watch.stale:
        note = "  lights moved: recomputed when they rest"
    elif reading is None:
        note = "  computing..." if watch.computing or not watch.settling else "  computed when the lights rest"
    else:
        note = "  of the level drawn, against exact lighting"
    imgui.text_disabled(note)


def _tessellation_section(scene: Scene, watch: ErrorWatch, edits: list[Edit]) -> None:
    """The level drawn and how it is chosen. Its height never depends on what its readouts say: every
    mode holds a field, the mesh drawn and two lines of the mode's readouts (adaptive: its update;
    auto: its choice; a fixed level: those lines kept), each one line cut to the panel's width with the
    whole text in its tooltip; auto mode adds its levels table of one row per level offered and a
    line after it. So nothing below moves as evaluations arrive or adaptive mode comes and goes."""
    imgui.separator_text("Tessellation")
    tessellation = scene.tessellation
    kind = scene.target_kind
    changed, auto = imgui.checkbox("auto:", scene.auto_tessellation)
    if changed:
        edits.append(Edit(Scene.set_auto_tessellation, (auto,)))
    imgui.set_item_tooltip(f"the coarsest level whose {kind} error is below the target, chosen when the lights rest")
    for other in TARGET_KINDS:  # which error the target bounds, on the same line
        imgui.same_line()
        if imgui.radio_button(other, other == kind):
            edits.append(Edit(Scene.set_target_kind, (other,)))
        imgui.set_item_tooltip(f"auto mode keeps the {other} error of the mesh under the target")
    imgui.same_line()
    _field_width("target (Enter)")
    changed, text = imgui.input_text("target (Enter)", f"{scene.target_error:g}", _ENTER)
    if changed:
        _typed(edits, "target", text, Scene.set_target_error, "target_error")
    imgui.set_item_tooltip(f"the {kind} error auto mode must stay below: type a number and press Enter")
    changed, adaptive = imgui.checkbox("adaptive (A)", scene.adaptive)
    if changed:
        edits.append(Edit(Scene.set_adaptive, (adaptive,)))
    imgui.set_item_tooltip("refined only where the lights' pools need it, coarsened where they left, every frame")
    imgui.same_line()
    _field_width("level (T)")
    preview = "adaptive" if scene.adaptive else level_label(scene.max_edge)
    preview += " (auto)" if scene.auto_tessellation else ""
    if imgui.begin_combo("level (T)", preview):
        for max_edge in tessellation.candidates:
            built = tessellation.built(max_edge)
            size = f", {built.triangle_count:,} triangles" if built is not None else ""
            if imgui.selectable(level_label(max_edge) + size, max_edge == scene.max_edge)[0]:
                edits.append(Edit(Scene.set_tessellation, (max_edge,)))
        imgui.end_combo()
    with imgui_ctx.push_text_wrap_pos(-1.0):  # one line each, whatever it holds
        if scene.adaptive:  # its max error where a level's max edge is typed
            _adaptive_rows(scene, edits)
        else:
            _field_width("max edge (Enter)")
            shown = scene.max_edge if scene.max_edge is not None else tessellation.longest_edge
            changed, text = imgui.input_text("max edge (Enter)", f"{shown:.4g}", _ENTER)
            if changed:
                _typed(edits, "max edge", text, Scene.set_tessellation, "max_edge")
            imgui.set_item_tooltip(
                "type any edge length (world units) and press Enter: subdivide until no edge is longer"
            )
        mesh = scene.mesh
        _one_line(f"drawing {mesh.triangle_count:>7,} triangles, {mesh.vertex_count:>7,} vertices")
        if scene.adaptive:
            _adaptive_readouts(scene)
        elif scene.auto_tessellation:
            _auto_choice(watch, tessellation.candidates)
        else:  # the lines the other modes fill, kept: switching mode moves nothing below
            _one_line("update - ms, - splits, - merges", "adaptive mode's last update (A turns it on)", disabled=True)
            _one_line("a fixed level: the one chosen or typed above", "auto and adaptive mode are off", disabled=True)


def _one_line(text: str, tooltip: str = "", color: imgui.ImVec4 | None = None, disabled: bool = False) -> None:
    """`text` on one line, cut to the panel's width ("..." at its end): the line's height never
    depends on what it says; its tooltip holds the whole text (and `tooltip` after it)."""
    room = imgui.get_content_region_avail().x
    shown = text
    if imgui.calc_text_size(text).x > room:
        lo, hi = 0, len(text)  # the longest start of the text that fits with "..."
        while lo < hi:
            mid = (lo + hi + 1) // 2
            lo, hi = (mid, hi) if imgui.calc_text_size(text[:mid] + "...").x <= room else (lo, mid - 1)
        shown = text[:lo].rstrip() + "..."
    if color is not None:
        imgui.text_colored(color, shown)
    elif disabled:
        imgui.text_disabled(shown)
    else:
        imgui.text(shown)
    full = "\n".join(part for part in (text if shown != text else "", tooltip) if part)
    if full:
        imgui.set_item_tooltip(full)


def _adaptive_rows(scene: Scene, edits: list[Edit]) -> None:
    """Adaptive mode's max error, in the place of a level's max edge."""
    _field_width("max error (Enter)")
    changed, text = imgui.input_text("max error (Enter)", f"{scene.max_error:g}", _ENTER)
    if changed:
        _typed(edits, "max error", text, Scene.set_max_error, "max_error")
    imgui.set_item_tooltip("the largest error any point of the adaptive mesh may keep: type a number and press Enter")


def _adaptive_readouts(scene: Scene) -> None:
    """What adaptive mode's last update did, on two lines (as many as the other modes')."""
    stats = scene.tessellation.adaptive_stats
    if stats is None:
        _one_line("update - ms, - splits, - merges", "no update yet", disabled=True)
        _one_line("max error: not updated yet", disabled=True)
        return
    _one_line(
        f"update {readout_ms(stats.milliseconds / 1e3):>5} ms, {stats.splits:>6,} splits, {stats.merges:>6,} merges",
        f"the adaptive update's time (the refinement and the mesh, not its shading) for its {stats.triangles:,} "
        "triangles, and the triangles it split and merged",
    )
    if stats.reached:
        _one_line(
            f"max error reached: worst {stats.worst:.4f}", "every triangle's estimate is within it", disabled=True
        )
    else:
        _one_line(f"max error not reached: {stats.worst:.3f} (triangle budget or resolution)", color=_ERROR)


#: The widest text of each column of auto mode's levels table: its columns keep these widths.
_LEVEL_COLUMNS = {"max edge": "as authored", "triangles": "0,000,000", "rms": "0.0000", "max": "0.000", "shade ms": ""}


def _auto_choice(watch: ErrorWatch, candidates: tuple[float | None, ...]) -> None:
    """Which level auto mode chose and why: its error against the target, and the levels it tried.
    Of fixed height: two lines (the other modes' readouts' place), a table of one row per level
    offered (a level not tried shows "-"), and a line of how it tried, each line cut to the panel's
    width (the whole text in its tooltip)."""
    auto = watch.auto
    if auto is None:
        _one_line("auto: evaluating the levels..." if watch.computing else "auto: when the lights rest", disabled=True)
        _one_line("the levels' errors come in the table below", disabled=True)
    else:
        chosen = auto.chosen
        kind, value = auto.kind, getattr(chosen, auto.kind)
        if auto.met:
            why = f"{kind} {value:.4f} < {auto.target:.4g}"
            full = f"{why}: the coarsest level that meets the target"
        else:
            why = f"none under {kind} {auto.target:.4g}"
            full = f"no level reaches {kind} < {auto.target:.4g}; this one has the least error ({value:.4f})"
        _one_line(f"auto chose {chosen.label}: {why}", full)
        if watch.auto_stale:
            _one_line("stale: lights moved, evaluated again when they rest", color=_STALE)
        else:  # the line kept: the widgets below stay where they are while lights move
            _one_line("current: evaluated since the lights last moved", disabled=True)
    levels = auto.levels if auto is not None else ()
    flags = imgui.TableFlags_.borders_inner_h | imgui.TableFlags_.sizing_fixed_fit
    with imgui_ctx.begin_table("levels", len(_LEVEL_COLUMNS), flags) as table:
        if table:
            for name, widest in _LEVEL_COLUMNS.items():
                width = max(imgui.calc_text_size(name).x, imgui.calc_text_size(widest).x)
                imgui.table_setup_column(name, imgui.TableColumnFlags_.width_fixed, width)
            imgui.table_headers_row()
            for k in range(max(len(candidates), len(levels))):  # as many rows as levels offered
                imgui.table_next_row()
                level = levels[k] if k < len(levels) else None
                _level_row(level, auto, candidates[k] if k < len(candidates) else None)
    if auto is not None and auto.refused:
        _one_line(f"finer levels not tried: {auto.refused}", disabled=True)
    else:
        _one_line("tried coarsest first, until one meets the target", disabled=True)


def _level_row(level: Level | None, auto: AutoChoice | None, max_edge: float | None) -> None:
    """One row of the levels table: `level`'s figures, the chosen one green, an error over the
    target red; a level not tried (None): its max edge and "-"."""
    if level is None:
        imgui.table_next_column()
        imgui.text_disabled("as authored" if max_edge is None else f"{max_edge:.4g}")
        for _ in range(len(_LEVEL_COLUMNS) - 1):
            imgui.table_next_column()
            imgui.text_disabled("-")
        return
    edge = "as authored" if level.max_edge is None else f"{level.max_edge:.4g}"
    shade = readout_ms(level.shade_ms / 1e3)
    cells = (edge, f"{level.triangles:,}", f"{level.rms:.4f}", f"{level.max:.3f}", shade)
    for k, cell in enumerate(cells):
        imgui.table_next_column()
        if level is auto.chosen:
            imgui.text_colored(_OK, cell)
        elif k == (2 if auto.kind == "rms" else 3) and getattr(level, auto.kind) >= auto.target:
            imgui.text_colored(_ERROR, cell)
        else:
            imgui.text(cell)


def _error_view_section(scene: Scene, watch: ErrorWatch, edits: list[Edit]) -> None:
    imgui.separator_text("Error view")
    if imgui.checkbox("heat map of the error (E)", scene.show_error)[0]:
        edits.append(Edit(Scene.toggle_error_view))
    imgui.set_item_tooltip("each triangle flat in the color of its error, untextured: where vertex lighting fails")
    if not scene.show_error:
        return
    reading = watch.reading
    if reading is None:  # as tall as the legend and its lines below: nothing moves when the error comes
        imgui.dummy((imgui.get_content_region_avail().x, _LEGEND_HEIGHT))
        imgui.text_disabled("waiting for the error of this level:")
        imgui.text_disabled("drawing the lighting meanwhile")
        return
    _legend(heat_top(reading.error.per_triangle))
    with imgui_ctx.push_text_wrap_pos(-1.0):  # one line, "(stale)" or not
        imgui.text_disabled("per-triangle rms error, flat, untextured" + (" (stale)" if watch.stale else ""))


def _view_section(scene: Scene, exact: ExactStatus, edits: list[Edit]) -> None:
    """Vertex lighting, the exact per-pixel view, the two split, or their difference (V)."""
    imgui.separator_text("View (V)")
    for k, mode in enumerate(VIEW_MODES):
        if k % 2:
            imgui.same_line(PANEL_WIDTH / 2)
        off = mode != "vertex" and exact.off is not None
        imgui.begin_disabled(off)
        if imgui.radio_button(VIEW_LABELS[mode], scene.view_mode == mode):
            edits.append(Edit(Scene.set_view_mode, (mode,)))
        imgui.end_disabled()
    with imgui_ctx.push_text_wrap_pos(0.0):
        if exact.off is not None:
            imgui.text_colored(_ERROR, exact.off)
        elif scene.view_mode == "split":
            imgui.text_disabled("left: vertex lighting, right: exact per pixel; drag the divider to move it")
        elif scene.view_mode == "exact":
            imgui.text_disabled("the same lights evaluated at every pixel: what the error is measured against")
        if scene.view_mode == "difference" and exact.off is None:
            _legend(DIFFERENCE_TOP, "+")
            imgui.text_disabled("per pixel, max over r, g, b of |vertex - exact|, textured")
            with imgui_ctx.push_text_wrap_pos(-1.0):  # one line whatever it says: its coming and going moves nothing
                if exact.notice is not None:
                    imgui.text_colored(_STALE, "some lights left out of the exact side")
                    imgui.set_item_tooltip(exact.notice)
                else:
                    imgui.text_disabled("every light that reaches the mesh is drawn")


#: Height of the heat map's color ramp (window pixels).
_LEGEND_HEIGHT = 14.0


def _legend(top: float, beyond: str = "") -> None:
    """The heat map's color ramp from 0 to `top`, labelled at both ends (`beyond` after `top`: "+" when
    larger values are HOT too)."""
    draw = imgui.get_window_draw_list()
    x, y = imgui.get_cursor_screen_pos()
    width, height = imgui.get_content_region_avail().x, _LEGEND_HEIGHT
    colors = [imgui.IM_COL32(*(round(255 * c) for c in stop), 255) for stop in STOPS.tolist()]
    segment = width / (len(STOPS) - 1)
    for k in range(len(STOPS) - 1):
        left, right = colors[k], colors[k + 1]
        draw.add_rect_filled_multi_color(
            (x + k * segment, y), (x + (k + 1) * segment, y + height), left, right, right, left
        )
    imgui.dummy((width, height))
    start = imgui.get_cursor_pos_x()
    imgui.text("0")
    label = f"{top:.3g}{beyond}"
    imgui.same_line(start + max(0.0, width - imgui.calc_text_size(label).x))
    imgui.text(label)


def _field_width(label: str) -> None:
    """The next field fills the line and leaves its label room to the right."""
    imgui.set_next_item_width(-imgui.calc_text_size(label).x - imgui.get_style().item_inner_spacing.x)


def typed_value(value: float) -> float:
    """A number from a widget (float32 inside imgui) as the person meant it: 0.001, not
    0.0010000000474974513 (the shortest decimal that is the same float32)."""
    return float(str(np.float32(value)))


def _typed(edits: list[Edit], what: str, text: str, method: Callable[..., object], code_name: str) -> None:
    """A typed number for `method` (a Scene method) into the field the panel calls `what` (the code
    calls it `code_name`); text that is not a number, or a value the scene refuses (ValueError), is said
    in the status line under the panel's name, until a value typed there is accepted."""
    try:
        value = float(text.strip())
    except ValueError:
        said = f"{what}: {text.strip()!r} is not a number; nothing changed"
        edits.append(Edit(Scene.notify, (said,), {"error": True, "about": what}))
        return
    edits.append(Edit(method, (value,), refused=what, code_name=code_name))


def _status_line(scene: Scene, height: float) -> None:
    """The latest result (green) or refusal (red), in a region of fixed height: it never moves a
    widget; the whole text is in its tooltip when it is longer than the region."""
    notice = scene.notice
    size = (0, height - imgui.get_style().item_spacing.y)
    with imgui_ctx.begin_child("status", size, 0, imgui.WindowFlags_.no_scrollbar), imgui_ctx.push_text_wrap_pos(0.0):
        if notice is None:
            imgui.text_disabled("messages: saved files, refused rigs and values")
        else:
            imgui.text_colored(_ERROR if notice.error else _OK, notice.text)
    if notice is not None and imgui.is_item_hovered():
        imgui.set_tooltip(notice.text)


def _help_section() -> None:
    if imgui.collapsing_header("Controls"):
        for binding in KEYS:
            imgui.bullet()
            imgui.text_wrapped(f"{binding.inputs}: {binding.action}")


def draw_divider(x: float, height: float) -> None:
    """The split view's divider at window x, over the scene (under the panel), with a grip in its middle."""
    draw = imgui.get_background_draw_list()
    draw.add_line((x, 0.0), (x, height), _DIVIDER, 2.0)
    draw.add_rect_filled((x - 4.0, height / 2 - 18.0), (x + 4.0, height / 2 + 18.0), _DIVIDER, 3.0)


def draw_marker_labels(scene: Scene, width: float, height: float) -> None:
    """The number of lights 1-9 (their keys) beside their markers, over the scene."""
    labelled = scene.lights[:9]
    if not labelled or not (width > 0 and height > 0):
        return
    draw = imgui.get_background_draw_list()
    white, black = imgui.IM_COL32(255, 255, 255, 255), imgui.IM_COL32(0, 0, 0, 255)
    xy, _, ok = project_points(scene.camera, np.array([light.position for light in labelled]), width, height)
    inside = ok & (xy[:, 0] >= 0) & (xy[:, 0] <= width) & (xy[:, 1] >= 0) & (xy[:, 1] <= height)
    for index in np.flatnonzero(inside).tolist():  # one projection for the nine: each costs ~0.1 ms
        x, y = float(xy[index, 0]) + 11, float(xy[index, 1]) - 20
        draw.add_text((x + 1, y + 1), black, str(index + 1))
        draw.add_text((x, y), white, str(index + 1))
