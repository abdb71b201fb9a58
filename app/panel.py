"""The imgui panel: one function per section, each reading the scene and writing edits back.

No widget state is kept outside the scene: every frame the widgets show the
scene's current values, and a change goes through a `Scene` method.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from imgui_bundle import imgui, implot

from app.controls import KEYS
from app.picking import project
from app.scene import IMMEDIATE_MAX_TRIANGLES, RENDER_PATHS, Scene
from app.stats import FrameStats
from lighting.light import MAX_COLOR

PANEL_WIDTH = 380
_COLOR_FLAGS = imgui.ColorEditFlags_.float | imgui.ColorEditFlags_.hdr
_LOG_SLIDER = imgui.SliderFlags_.logarithmic | imgui.SliderFlags_.no_round_to_format
_ERROR = imgui.ImVec4(1.0, 0.45, 0.4, 1.0)
_OK = imgui.ImVec4(0.6, 1.0, 0.6, 1.0)


def _color(values: list[float]) -> tuple[float, float, float]:
    """A color from a widget: clipped into the range lights accept."""
    return tuple(float(v) for v in np.clip(values, 0.0, MAX_COLOR))  # type: ignore[return-value]


def draw_panel(scene: Scene, stats: FrameStats) -> bool:
    """The whole panel; True when its screenshot button was pressed."""
    height = imgui.get_io().display_size.y
    imgui.set_next_window_pos((10, 10), imgui.Cond_.first_use_ever)
    imgui.set_next_window_size((PANEL_WIDTH, max(100.0, height - 20)), imgui.Cond_.first_use_ever)
    shot = False
    expanded, _ = imgui.begin("vertexlight")
    if expanded:
        _scene_section(scene)
        shot = imgui.button("Screenshot (P)")
        _notice(scene)
        _stats_section(stats)
        _render_section(scene)
        _lights_section(scene)
        _rig_section(scene)
        _help_section()
    imgui.end()
    return shot


def _scene_section(scene: Scene) -> None:
    mesh = scene.mesh
    name = scene.path.name if scene.path else "(mesh)"
    imgui.text(f"{name}: {mesh.triangle_count} triangles, {mesh.vertex_count} vertices")
    texture = Path(mesh.texture).name if mesh.texture else "none"
    imgui.text(f"texture: {texture}")


def _render_section(scene: Scene) -> None:
    imgui.separator_text("Render path")
    auto = f"auto ({scene.auto_render_path})"
    if imgui.radio_button(auto, not scene.render_forced):
        scene.set_render_path(None)
    for path in RENDER_PATHS:
        imgui.same_line()
        if imgui.radio_button(path, scene.render_forced and scene.render_path == path):
            scene.set_render_path(path)
    imgui.push_text_wrap_pos(0.0)
    imgui.text_disabled(f"drawing with {scene.render_path}; auto: immediate up to {IMMEDIATE_MAX_TRIANGLES} triangles")
    imgui.pop_text_wrap_pos()
    scene.cull_back_faces = imgui.checkbox("hide faces seen from behind", scene.cull_back_faces)[1]


def _lights_section(scene: Scene) -> None:
    imgui.separator_text("Lighting")
    changed, ambient = imgui.color_edit3("ambient", list(scene.ambient), _COLOR_FLAGS)
    if changed:
        scene.set_ambient(_color(ambient))
    remove = None
    for index in range(len(scene.lights)):
        imgui.push_id(index)
        if _light_widgets(scene, index):
            remove = index
        imgui.pop_id()
    if remove is not None:
        scene.remove_light(remove)
    if imgui.button("Add light (N)"):
        scene.add_light(scene.camera.target)


def _light_widgets(scene: Scene, index: int) -> bool:
    """The editors of light `index`, applied as one edit (a refused value is reported, the
    light kept); True when its remove button was pressed."""
    light, changes = scene.lights[index], {}
    changed, enabled = imgui.checkbox("##enabled", light.enabled)
    if changed:
        changes["enabled"] = enabled
    imgui.set_item_tooltip("on / off (Space)")
    imgui.same_line()
    title = f"{index + 1}: {light.name or 'light'}" + ("" if light.enabled else " (off)")
    width = imgui.get_content_region_avail().x - 70
    if imgui.selectable(title, index == scene.selected, 0, (width, 0))[0]:
        scene.select(index)
    imgui.same_line()
    removed = imgui.small_button("remove")
    imgui.indent()
    changed, color = imgui.color_edit3("color", list(light.color), _COLOR_FLAGS)
    if changed:
        changes["color"] = _color(color)
    lo, hi = scene.radius_range(light.radius)
    changed, radius = imgui.slider_float("radius", light.radius, lo, hi, "%.4g", _LOG_SLIDER)
    if changed:
        changes["radius"] = radius
    speed = 0.005 * scene.size
    changed, position = imgui.drag_float3("position", list(light.position), speed, 0.0, 0.0, "%.3f")
    if changed:
        changes["position"] = tuple(position)
    imgui.unindent()
    if changes:
        scene.select(index)
        try:
            scene.update_light(index, **changes)
        except ValueError as e:
            scene.notify(f"light {index + 1}: {e}", error=True)
    return removed


def _rig_section(scene: Scene) -> None:
    imgui.separator_text("Light rig (JSON)")
    changed, text = imgui.input_text("file", str(scene.rig_path or ""))
    if changed:
        scene.rig_path = Path(text) if text.strip() else None
    save = imgui.button("Save rig")
    imgui.same_line()
    load = imgui.button("Load rig")
    if (save or load) and scene.rig_path is None:
        scene.notify("rig: enter a file name first", error=True)
    elif save:
        scene.save_rig_file(scene.rig_path)
    elif load:
        scene.load_rig_file(scene.rig_path)


def _stats_section(stats: FrameStats) -> None:
    imgui.separator_text("Frame")
    m, c = stats.medians(), stats.counts
    imgui.text(f"{stats.fps():.1f} fps, frame {m['frame'] * 1e3:.2f} ms (median)")
    imgui.text(f"shading {m['shading'] * 1e3:6.2f} ms   drawing {m['drawing'] * 1e3:6.2f} ms")
    imgui.text(f"panel   {m['panel'] * 1e3:6.2f} ms   swap    {m['swap'] * 1e3:6.2f} ms")
    imgui.text(f"triangles {c.triangles}, vertices {c.vertices}")
    imgui.text(f"lights {c.lights}, skipped {c.lights_skipped}; vertices lit {c.vertices_lit}")
    times = stats.frame_times() * 1e3
    if len(times) and implot.begin_plot("##frame times", (-1, 110), implot.Flags_.no_legend | implot.Flags_.no_menus):
        implot.setup_axes("", "ms", implot.AxisFlags_.no_tick_labels, 0)
        top = max(1.0, float(times.max()) * 1.2)
        implot.setup_axes_limits(0, len(times), 0, top, imgui.Cond_.always)
        implot.plot_line("frame", np.ascontiguousarray(times))
        implot.end_plot()


def _notice(scene: Scene) -> None:
    if scene.notice is not None:
        imgui.push_text_wrap_pos(0.0)
        imgui.text_colored(_ERROR if scene.notice.error else _OK, scene.notice.text)
        imgui.pop_text_wrap_pos()


def _help_section() -> None:
    if imgui.collapsing_header("Controls"):
        for keys, action in KEYS:
            imgui.bullet_text(f"{keys}: {action}")


def draw_marker_labels(scene: Scene, width: float, height: float) -> None:
    """The number of lights 1-9 (their keys) beside their markers, over the scene."""
    draw = imgui.get_background_draw_list()
    white, black = imgui.IM_COL32(255, 255, 255, 255), imgui.IM_COL32(0, 0, 0, 255)
    for index, light in enumerate(scene.lights[:9]):
        at = project(scene.camera, np.array(light.position), width, height)
        if at is None or not (0 <= at[0] <= width and 0 <= at[1] <= height):
            continue
        x, y = at[0] + 11, at[1] - 20
        draw.add_text((x + 1, y + 1), black, str(index + 1))
        draw.add_text((x, y), white, str(index + 1))
