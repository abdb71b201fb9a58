"""The interactive viewer: one window, one scene, one frame per `step()`.

Each frame (`step`): poll input (glfw callbacks -> `Controls` -> scene edits),
let the error watcher take in its background results and apply what it decided
(in auto mode a switch of tessellation level: engine and draw stage are then made
anew for the new mesh), shade the vertices through `lighting.Lighting` (only
what changed), clamp the colors for display, draw the mesh (`app.gl.mesh_draw.MeshDraw`:
the scene's render path or its error heat map, in the scene's view mode: vertex lighting, the
exact per-pixel view, the two split by a divider, or their difference), applying the edits it
returns, and the light markers, the light numbers and the F1 help (`Overlay`), then the imgui
panel when it must be built (`PanelRefresh`: input aimed at it, imgui engaged, its readouts
1/REFRESH_HZ old), applying the edits it returns, handing what it says about input to `Controls`
(`PanelState`) and keeping its pixels, or else its last image (`PanelImage`), and swap. No stage
but `Controls` edits the scene itself: the others return `Edit`s that `step` applies. `run` draws a
frame only when something may have changed (`wants_frame`: input, window events, --animate,
background results, the render-path measurement, the panel's refresh due, and a few frames
after each event while imgui settles) and otherwise waits for events. Drivable in-process: the
input handlers are methods (`on_key`, `on_char`, `on_cursor`, `on_mouse_button`,
`on_scroll`) that tests call with synthetic events, and `screenshot()` renders a
frame and returns it.
"""

from __future__ import annotations

import math
import sys
import time
from contextlib import AbstractContextManager
from dataclasses import dataclass
from pathlib import Path

import glfw
import numpy as np
from imgui_bundle import imgui, implot
from imgui_bundle.python_backends.glfw_backend import GlfwRenderer

import lighting
from app.gl.capabilities import Features, current_features
from app.gl.gl_view import begin_scene, clear_box
from app.gl.imgui_fixed import FixedFunctionRenderer
from app.gl.markers import draw_drop_lines, draw_markers, draw_radius, drop_line_lights
from app.gl.mesh_draw import Frame, MeshDraw, measuring_paths
from app.gl.panel_image import Box, PanelImage, clamp_box
from app.gl.render_immediate import STREAMS
from app.gl.renderers import Renderer
from app.gl.screenshot import read_pixels
from app.gl.texture import Texture, load_texture
from app.gl.window import close_window, open_window
from app.gl.wireframe import Wireframe
from app.model.autosave import keep_unsaved, restore_unsaved
from app.model.error_watch import ErrorWatch, Reading
from app.model.framebuffer import framebuffer_scale, scissor_box
from app.model.opening import open_scene
from app.model.panel_refresh import PanelRefresh
from app.model.picking import FootPoints
from app.model.png import save_png, timestamped_path
from app.model.scene import Edit, Scene
from app.model.stats import FrameCounts, FrameStats
from app.ui.controls import Controls, PanelState
from app.ui.help_overlay import draw_help
from app.ui.overlay import Overlay
from app.ui.panel import (
    PANEL_WIDTH,
    ExactStatus,
    PanelInput,
    draw_divider,
    draw_marker_labels,
    draw_panel,
)

#: imgui.is_popup_open for any popup at any level (a combo list, a color picker).
_ANY_POPUP = imgui.PopupFlags_.any_popup_id | imgui.PopupFlags_.any_popup_level
#: --animate: the light circles its start position once per this many frames.
ANIMATION_FRAMES = 120
#: Frames drawn after the last event however soon they come: imgui shows a click or a
#: keystroke's effect a frame or two after it (hover, active item, then the edit applied).
SETTLE_FRAMES = 3
#: ... and for this long after it: imgui's tooltips appear once the mouse has rested 0.15-0.4 s.
SETTLE_SECONDS = 0.5
#: Longest wait for events while idle: Ctrl+C is noticed, and the timeout costs nothing.
IDLE_WAKE_SECONDS = 0.25


@dataclass
class ViewerOptions:
    """How the window runs: its size, vsync, the --animate demo, immediate mode's stream, and
    where light edits not saved are kept on quitting (`app.model.autosave`; None: not kept)."""

    size: tuple[int, int] = (1280, 720)
    vsync: bool = True
    animate: bool = False
    stream: str = STREAMS[0]  # one of app.gl.render_immediate.STREAMS
    unsaved_folder: Path | None = None


class Viewer(AbstractContextManager):  # `with`: closed at the end
    """The window, GL resources, imgui and lighting engine around one `Scene`.

    Opening it initialises glfw (WindowError when there is no display or no
    OpenGL 1.2 context) and reads what the context offers (`features`: the panel is
    drawn by imgui-bundle's renderer where GLSL 3.30 runs, else by the fixed-function
    one; the arrays path and the per-pixel view are off without what they need);
    `close()` releases everything and terminates glfw, so several viewers can run
    one after another in a process.
    """

    def __init__(self, scene: Scene, options: ViewerOptions | None = None) -> None:
        self.scene = scene
        self.options = options or ViewerOptions()
        title = f"vertexlight - {scene.path.name}" if scene.path else "vertexlight"
        self.window = open_window(*self.options.size, title)
        self._gui: GlfwRenderer | None = None
        self._overlay: Overlay | None = None  # the light numbers and the divider: an imgui context of their own
        self._panel_image: PanelImage | None = None  # the panel's last build, shown on the frames that do not build it
        self.mesh_draw: MeshDraw | None = None  # the draw stage of the mesh (renderers, path probe, exact view)
        self.texture: Texture | None = None
        self.watch: ErrorWatch | None = None
        self._feet = FootPoints()  # where each light's drop line meets the surface
        self._wire: Wireframe | None = None  # the wireframe overlay of the current mesh, made when first shown
        self._dropped: Path | None = None  # a file dropped on the window, opened by the next frame
        self._dropped_also = 0  # how many more files that drop held (one model is opened: said in its notice)
        try:
            self.features: Features = current_features()
            glfw.swap_interval(1 if self.options.vsync else 0)
            imgui.create_context()
            implot.create_context()
            self._io = imgui.get_io()
            self._io.set_ini_filename(None)  # no imgui.ini left in the working directory
            # a click (without a drag) into a number field takes the keyboard, as in the typed fields: typed
            # digits go to it, not to the scene's keys (1-9 select a light)
            self._io.config_drag_click_to_input_text = True
            self._gui = self._panel_renderer()(self.window, attach_callbacks=False)
            self._overlay = Overlay(self._io.fonts)
            self._panel_image = PanelImage()
            self._refresh = PanelRefresh(settle_frames=SETTLE_FRAMES)
            self.panel_built = False  # whether the last frame built the panel (else it showed its last image)
            self._take_scene(scene)
            self.stats = FrameStats()
            self.frame_count = 0
            self._animation_center: np.ndarray | None = None
            self.idle = False  # nothing to draw: the last frame's panel said so, `run` waits for events
            self._event_at = time.monotonic()  # the last input or window event
            self._frames_since_event = 0
            self._framebuffer_size = glfw.get_framebuffer_size(self.window)  # this frame's, read once by `step`
            self._gui_time: float | None = None  # glfw time of the last imgui frame
            self._install_callbacks()
        except BaseException:
            self.close()
            raise

    def _take_scene(self, scene: Scene) -> None:
        """Show `scene`: its texture, lighting engine, draw stage, error watch and input, the camera
        framing it (at start, and when another file is opened)."""
        self.scene = scene
        if self.features.arrays_off:
            scene.turn_off_render_path("arrays", self.features.arrays_off)
        self._free_scene_parts()
        self.texture, warning = load_texture(scene.mesh)
        if warning:
            print(f"vertexlight: warning: {warning}", file=sys.stderr)
            scene.notify(warning, error=True)
        self._build_engine()
        self.mesh_draw = MeshDraw(scene.mesh, self.texture, self.options.stream, self.features.exact_view_off)
        self.watch = ErrorWatch(scene, on_result=glfw.post_empty_event)  # wakes `run` from its wait
        self.controls = Controls(scene)
        self.controls.panel_margin = PANEL_WIDTH + 10
        self.controls.new_frame(glfw.get_window_size(self.window))
        self.controls.frame_scene(home=True)
        scene.set_split(self.controls.free_middle())
        self._feet = FootPoints()

    def _free_scene_parts(self) -> None:
        """Free the error watch, draw stage and texture of the scene shown: another takes its place,
        or the viewer closes."""
        for part in (self.watch, self.mesh_draw):
            if part is not None:
                part.close()
        if self.texture is not None:
            self.texture.delete()
        self.watch = self.mesh_draw = self.texture = None

    def open_file(self, path: Path) -> bool:
        """Open another model in this window (dropped on it, or the panel's Open field) with its rig
        beside it or the default rig; the current scene's unsaved lights are kept as on quitting
        (restored when it is opened again). One that cannot be opened is a red status line and the
        current scene stays. Whether it was opened."""
        width, height = glfw.get_window_size(self.window)
        scene = open_scene(self.scene, Path(path), aspect=width / height if width and height else 16 / 9)
        if scene is None:
            return False
        kept = self.keep_unsaved()
        if self.options.unsaved_folder is not None:
            restore_unsaved(scene, self.options.unsaved_folder)
        if kept is not None and scene.notice is not None and not scene.notice.error:
            scene.notify(f"{scene.notice.text}; the unsaved lights of {self.scene.path.name} kept in {kept}")
        self._take_scene(scene)
        glfw.set_window_title(self.window, f"vertexlight - {scene.path.name}")
        return True

    # ----- input: glfw callbacks, also called directly by tests ---------------------------

    def _install_callbacks(self) -> None:
        w = self.window
        glfw.set_key_callback(w, lambda _w, key, scancode, action, mods: self.on_key(key, scancode, action, mods))
        glfw.set_char_callback(w, lambda _w, codepoint: self.on_char(codepoint))
        glfw.set_cursor_pos_callback(w, lambda _w, x, y: self.on_cursor(x, y))
        glfw.set_mouse_button_callback(w, lambda _w, button, action, mods: self.on_mouse_button(button, action, mods))
        glfw.set_scroll_callback(w, lambda _w, dx, dy: self.on_scroll(dx, dy))
        # window events: resized, uncovered, focus, minimised, the cursor in or out: draw again
        glfw.set_framebuffer_size_callback(w, lambda *_: self.on_panel_event())
        glfw.set_window_refresh_callback(w, lambda *_: self.on_window_event())
        glfw.set_window_focus_callback(w, lambda *_: self.on_panel_event())
        glfw.set_window_iconify_callback(w, lambda *_: self.on_window_event())
        glfw.set_cursor_enter_callback(w, lambda _w, entered: self.on_cursor_enter(bool(entered)))
        glfw.set_drop_callback(w, lambda _w, paths: self.on_drop(paths))

    def on_drop(self, paths: list[str]) -> None:
        """Files dropped on the window: the first is opened by the next frame."""
        self.on_panel_event()
        if paths:
            self._dropped, self._dropped_also = Path(paths[0]), len(paths) - 1

    def on_window_event(self) -> None:
        """Something happened that the next frames must show: input or a window event."""
        self._event_at = time.monotonic()
        self._frames_since_event = 0
        self.idle = False

    def on_panel_event(self) -> None:
        """An event the panel must react to: it is built on this and the next frames (not shown from its image)."""
        self.on_window_event()
        self._refresh.input()

    def on_cursor_enter(self, entered: bool) -> None:
        """The cursor entered or left the window; once it has left, imgui hovers nothing."""
        self.on_panel_event()
        if not entered:
            self._io.add_mouse_pos_event(-imgui.FLT_MAX, -imgui.FLT_MAX)

    def on_key(self, key: int, scancode: int, action: int, mods: int) -> None:
        self.on_panel_event()  # keys also edit what the panel shows (selection, a light's position)
        if key != glfw.KEY_TAB:  # Tab selects the next light: imgui would move the keyboard into a field
            self._gui.keyboard_callback(self.window, key, scancode, action, mods)
        self.controls.key(key, action, mods)

    def on_char(self, codepoint: int) -> None:
        self.on_panel_event()
        self._gui.char_callback(self.window, codepoint)
        self.controls.char(codepoint)

    def on_cursor(self, x: float, y: float) -> None:
        over_panel = self.controls.gui_has_mouse()
        self._io.add_mouse_pos_event(x, y)  # the event's position (the backend's handler re-reads the real cursor)
        self.controls.cursor_moved(x, y)
        if over_panel or self.controls.gui_has_mouse():  # over the panel, onto it or off it: its hover changes
            self.on_panel_event()
        else:
            self.on_window_event()

    def on_mouse_button(self, button: int, action: int, mods: int) -> None:
        self.on_panel_event()  # a press on the scene may select a light
        self._gui.mouse_button_callback(self.window, button, action, mods)
        self.controls.mouse_button(button, action, mods)

    def on_scroll(self, dx: float, dy: float) -> None:
        self.on_panel_event()
        self._gui.scroll_callback(self.window, dx, dy)
        self.controls.scroll(dx, dy)

    # ----- frames ---------------------------------------------------------------------

    @property
    def should_close(self) -> bool:
        return bool(glfw.window_should_close(self.window)) or self.controls.quit_requested

    @property
    def _renderer(self) -> Renderer | None:
        """The renderer the mesh was last drawn with."""
        return self.mesh_draw.renderer

    def run(self, seconds: float | None = None) -> None:
        """Until the window is closed (its close button, or Ctrl+Q), or for `seconds`: a frame
        whenever `wants_frame`, then one more whose panel says the viewer is idle, then waiting for
        events (or the next deadline: the error watcher's settle time, the end of imgui's settling).
        On closing, light edits not saved are kept (`ViewerOptions.unsaved_folder`)."""
        end = math.inf if seconds is None else time.monotonic() + seconds
        while not self.should_close and time.monotonic() < end:
            if self.wants_frame():
                self.step()
            elif not self.idle:
                self.idle = True
                self.step()  # the panel says "idle"
            else:
                glfw.wait_events_timeout(max(0.0, min(self.wait_seconds(), end - time.monotonic())))
        if self.should_close:
            self.keep_unsaved()

    def keep_unsaved(self) -> Path | None:
        """The lights not saved into the user's folder (where the next open restores them); the file
        written, None when nothing was unsaved or keeping is off. Said on stderr: the window is gone."""
        folder = self.options.unsaved_folder
        kept = keep_unsaved(self.scene, folder) if folder is not None else None
        if kept is not None:
            print(f"vertexlight: light edits not saved, kept in {kept} (restored on the next open)", file=sys.stderr)
        return kept

    def wants_frame(self) -> bool:
        """Whether the next frame may differ from the last: --animate, a background result or
        settle time due, the render-path measurement under way, or a recent event (SETTLE_FRAMES
        and SETTLE_SECONDS). Never while minimised."""
        if glfw.get_framebuffer_size(self.window) == (0, 0):
            return False
        now = time.monotonic()
        recent = self._frames_since_event < SETTLE_FRAMES or now - self._event_at < SETTLE_SECONDS
        due = self.watch.due_in() == 0.0 or self._refresh.due_in(now) == 0.0
        return recent or due or self.options.animate or measuring_paths(self.scene)

    def wait_seconds(self) -> float:
        """How long `run` may wait for events: until the error watcher or the panel's refresh is due,
        or IDLE_WAKE_SECONDS."""
        dues = (self.watch.due_in(), self._refresh.due_in(time.monotonic()), IDLE_WAKE_SECONDS)
        return min(due for due in dues if due is not None)

    def step(self, capture: bool = False) -> np.ndarray | None:
        """One frame; with `capture`, the frame as (H, W, 3) uint8, read before the swap. Every scene
        change a stage of the frame decides (the error watcher, --animate, the mesh's draw stage,
        the panel, the screenshot's outcome) is returned by it and applied here, in the frame's order."""
        start = time.perf_counter()
        glfw.poll_events()
        if self._dropped is not None:
            (dropped, self._dropped), (also, self._dropped_also) = (self._dropped, None), (self._dropped_also, 0)
            if self.open_file(dropped) and also and self.scene.notice is not None:
                self.scene.notify(
                    f"{self.scene.notice.text} (the first of {also + 1} files dropped: one model at a time)"
                )
        scene = self.scene
        if self.options.animate:
            scene.apply(self._animate())
        width, height = self._framebuffer_size = glfw.get_framebuffer_size(self.window)
        self.controls.new_frame(glfw.get_window_size(self.window))
        polled = time.perf_counter()

        if self.frame_count:  # the first frame goes out before the error readout starts: they would share the cores
            scene.apply(self.watch.tick())  # in auto mode: the level chosen
        scene.refresh_adaptive()  # in adaptive mode: the mesh refined for the lights (only what changed)
        rebuilt = self._sync_mesh()
        changed = self._shade() or rebuilt
        shaded = time.perf_counter()

        if begin_scene(scene.camera, scene.mesh.frame, width, height):
            scene.apply(self.mesh_draw.draw(scene, Frame(self._display, changed, self.heat_map(), (width, height))))
            pixel_scale = framebuffer_scale(self.controls.window_size, (width, height))[1]
            if scene.wireframe:
                self._wireframe().draw(pixel_scale, scene.cull_back_faces)
            dropped = drop_line_lights(scene)
            feet = self._feet.below(scene.tessellation.authored, [scene.lights[k].position for k in dropped])
            draw_drop_lines(scene, dropped, feet, pixel_scale, self.features.depth_clamp)
            draw_radius(scene, pixel_scale)
            draw_markers(scene, pixel_scale)
        drawn = time.perf_counter()

        self._draw_overlay()
        screenshot_key, close_popups = self.controls.take_requests()
        asked = self._draw_panel(close_popups)
        scene.apply(asked.edits)
        if asked.open is not None:
            self._dropped = asked.open  # opened at the start of the next frame, as a dropped file
        gui = time.perf_counter()

        shot = asked.screenshot or screenshot_key
        pixels = read_pixels(width, height) if capture or shot else None
        if shot:
            scene.apply(self._save_screenshot(pixels))
        glfw.swap_buffers(self.window)
        end = time.perf_counter()
        self.frame_count += 1
        self._frames_since_event += 1
        self.stats.record(
            {
                "shading": shaded - polled,
                "drawing": drawn - shaded,
                "panel": gui - drawn,
                "swap": end - gui + polled - start,
            }
        )
        return pixels if capture else None

    def screenshot(self) -> np.ndarray:
        """Render one frame and return it as (H, W, 3) uint8, top row first."""
        return self.step(capture=True)

    def _panel_renderer(self) -> type[GlfwRenderer]:
        """imgui-bundle's programmable renderer where it runs (a little faster), else ours: the same pixels."""
        return GlfwRenderer if self.features.programmable_panel else FixedFunctionRenderer

    def _adaptive_engine(self) -> lighting.AdaptiveLighting | None:
        """In adaptive mode, the lighting kept with the adaptive mesh shown (its colors are that mesh's)."""
        engine = self.scene.tessellation.adaptive_lighting
        return engine if self.scene.adaptive and engine is not None and engine.mesh is self.scene.mesh else None

    def _build_engine(self) -> None:
        """A lighting engine and display buffer for the scene's current mesh: in adaptive mode the
        tessellation's `AdaptiveLighting`, kept from one adaptive mesh to the next."""
        adaptive = self._adaptive_engine()
        self.engine = lighting.Lighting(self.scene.mesh) if adaptive is None else adaptive
        self._shown_version = -1  # the adaptive lighting's version the display holds (none yet)
        self._mesh = self.scene.mesh
        self._display = np.zeros((self._mesh.vertex_count, 3), dtype=np.float32)  # clamped colors

    def _sync_mesh(self) -> bool:
        """After a change of tessellation level or adaptive mesh: engine (unless the adaptive one goes
        on) and draw stage for the new mesh (same lights, camera and texture); True if it changed."""
        adaptive = self._adaptive_engine()
        kept = adaptive is self.engine or not isinstance(self.engine, lighting.AdaptiveLighting)
        if self.scene.mesh is self._mesh and kept:  # (an adaptive engine no longer fed is replaced)
            return False
        if adaptive is not None and adaptive is self.engine:
            self._mesh = self.scene.mesh
            self._display = np.zeros((self._mesh.vertex_count, 3), dtype=np.float32)
            self._shown_version = -1  # the new display holds none of its colors yet
        else:
            self._build_engine()
        self.mesh_draw.set_mesh(self.scene.mesh)
        return True

    def _wireframe(self) -> Wireframe:
        """The wireframe overlay of the scene's current mesh (made anew when the mesh changes)."""
        if self._wire is None or self._wire.mesh is not self.scene.mesh:
            self._wire = Wireframe(self.scene.mesh)
        return self._wire

    def _shade(self) -> bool:
        """Recompute the vertex colors if the lights or ambient changed; True if they did."""
        scene = self.scene
        if isinstance(self.engine, lighting.AdaptiveLighting):
            return self._shade_adaptive()
        colors = self.engine.update(scene.lights, scene.ambient)
        if not self.engine.changed:
            return False
        np.clip(colors, 0.0, 1.0, out=self._display)
        s = self.engine.stats
        self._count(s.lights, s.skipped, s.vertices_visited)
        return True

    def _shade_adaptive(self) -> bool:
        """The adaptive lighting's colors, which `Scene.refresh_adaptive` brought up to date with the
        mesh: taken when they moved on since the display's (they are the mesh's: `_sync_mesh` ran)."""
        engine = self.engine
        if engine.version == self._shown_version:
            return False
        self._shown_version = engine.version
        np.clip(engine.colors, 0.0, 1.0, out=self._display)
        lights = sum(light.enabled for light in self.scene.lights)
        self._count(lights, 0, engine.lit)
        return True

    def _count(self, lights: int, skipped: int, lit: int) -> None:
        """The panel's counts of the frame's shading."""
        mesh = self.scene.mesh
        self.stats.counts = FrameCounts(
            triangles=mesh.triangle_count,
            vertices=mesh.vertex_count,
            lights=lights,
            lights_skipped=skipped,
            vertices_lit=lit,
        )

    def heat_map(self) -> Reading | None:
        """The reading the heat map shows (E): the latest of the level drawn, None when the
        heat map is off or no reading of this level exists yet (the lighting is drawn then)."""
        return self.watch.reading if self.scene.show_error else None

    def _draw_overlay(self) -> None:
        """The light numbers beside their markers, the split view's divider and the F1 help (its own
        imgui context)."""
        window_size = self.controls.window_size

        def content() -> None:
            if self.controls.divider_x is not None:
                draw_divider(self.controls.divider_x, window_size[1])
            draw_marker_labels(self.scene, *window_size)
            if self.scene.show_help:
                draw_help(self.controls.free_left(), *window_size)

        scale = framebuffer_scale(window_size, self._framebuffer_size)
        self._overlay.draw(content, window_size, scale, self._gui.render)

    def _panel_key(self) -> tuple:
        """What the panel's image depends on besides its live readouts (`PanelRefresh`'s key)."""
        scene = self.scene
        sizes = (self._framebuffer_size, self.controls.window_size)
        return (*sizes, scene.show_panel, self.idle, scene.notice, scene.selected)

    def _draw_panel(self, close_popups: bool) -> PanelInput:
        """The panel: built by imgui when it must be (`PanelRefresh`), else its last image; what the
        user asked for in it (nothing on a frame that shows the image: no input reached it)."""
        now, key = time.monotonic(), self._panel_key()
        self.panel_built = not self.scene.show_panel or self._refresh.must_build(now, key)
        self.stats.panel_shown += self.scene.show_panel
        self.stats.panel_built += self.scene.show_panel and self.panel_built
        if not self.panel_built:
            self._panel_image.draw(self._framebuffer_size)
            self._refresh.reused()
            return PanelInput()
        asked, box = self._build_panel(close_popups)
        panel = self.controls.panel
        engaged = self._io.want_capture_mouse or self._io.want_capture_keyboard or panel.wants_mouse
        reusable = box is not None and not engaged and not panel.popup_open
        self._refresh.built(now, key, reusable and self._panel_image.capture(box))
        return asked

    def _build_panel(self, close_popups: bool) -> tuple[PanelInput, Box | None]:
        """The imgui frame of the panel; what the user asked for in it, and its box (`_panel_box`);
        what it says about input goes to `Controls` as one `PanelState`."""
        self._imgui_inputs()
        imgui.new_frame()
        if close_popups:  # Esc with a popup open (the popups are drawn below)
            imgui.internal.close_popup_to_level(0, True)
        stage = self.mesh_draw
        exact = ExactStatus(stage.exact_off, stage.exact.notice if stage.exact is not None else None)
        shown = self.scene.show_panel
        asked = (
            draw_panel(self.scene, self.stats, self.watch, exact, self.idle, self.features) if shown else PanelInput()
        )
        rect = None
        if asked.background is not None:  # where the panel is: presses and wheel events there are its
            x, y, width, height = asked.background
            rect = (x, y, x + width, y + height)
        imgui.render()
        # the keys a panel field takes do not reach the scene: for the events until the next build
        self.controls.set_panel(
            PanelState(
                rect=rect,
                wants_mouse=imgui.is_any_item_active(),
                wants_keyboard=self._io.want_capture_keyboard,
                popup_open=imgui.is_popup_open("", _ANY_POPUP),
            )
        )
        box = self._panel_box(asked.background)
        if box is not None:  # the panel window's opaque background, which `draw_panel` leaves undrawn
            color = imgui.get_style().color_(imgui.Col_.window_bg)
            clear_box(box, (color.x, color.y, color.z))
        self._gui.render(imgui.get_draw_data())
        return asked, box

    def _imgui_inputs(self) -> None:
        """What the backend's `process_inputs` sets (display size, framebuffer scale, time step),
        from the sizes this frame already read: each glfw size query is a round trip to the X
        server, 1-2 ms each on a busy machine, and the backend makes two more a frame."""
        window_size = self.controls.window_size
        self._io.display_size = imgui.ImVec2(*window_size)
        self._io.display_framebuffer_scale = imgui.ImVec2(*framebuffer_scale(window_size, self._framebuffer_size))
        now = glfw.get_time()
        self._io.delta_time = max(now - self._gui_time, 1e-3) if self._gui_time is not None else 1.0 / 60.0
        self._gui_time = now

    def _panel_box(self, rect: tuple[float, float, float, float] | None) -> Box | None:
        """The panel window's rectangle (window coordinates) in framebuffer pixels, cut to the framebuffer."""
        if rect is None:
            return None
        x, y, width, height = rect
        scale = framebuffer_scale(self.controls.window_size, self._framebuffer_size)
        box = scissor_box((x, y, x + width, y + height), (0.0, 0.0), scale, self._framebuffer_size[1])
        return None if box is None else clamp_box(box, self._framebuffer_size)

    def _save_screenshot(self, pixels: np.ndarray) -> list[Edit]:
        """P or the panel button: the frame as a timestamped PNG in the screenshot folder; the
        status line's word on it."""
        path = timestamped_path(
            self.scene.path.stem if self.scene.path else "vertexlight", self.scene.screenshot_folder
        )
        try:
            save_png(pixels, path)
        except (OSError, ValueError) as e:  # ValueError: an empty frame (a minimised window)
            where = str(path) if path.is_absolute() else f"{path} in the current directory"
            named = "" if str(path) in str(e) else f" ({where})"
            return [Edit(Scene.notify, (f"screenshot not saved: {e}{named}",), {"error": True})]
        return [Edit(Scene.notify, (f"screenshot saved to {path}",))]

    def _animate(self) -> list[Edit]:
        """--animate: the selected light circles where it started, as if dragged round."""
        index = self.scene.selected
        if index is None:
            return []
        if self._animation_center is None:
            self._animation_center = np.array(self.scene.lights[index].position)
        angle = 2 * math.pi * self.frame_count / ANIMATION_FRAMES
        offset = 0.1 * self.scene.size * np.array([math.cos(angle) - 1.0, 0.0, math.sin(angle)])
        return [Edit(Scene.move_light, (index, self._animation_center + offset))]

    # ----- shutdown -------------------------------------------------------------------

    def close(self) -> None:
        """Free the GL objects and imgui, destroy the window, terminate glfw. Idempotent."""
        if self.window is None:
            return
        self._free_scene_parts()
        if self._panel_image is not None:
            self._panel_image.delete()
        if self._overlay is not None:
            self._overlay.close()  # before the panel's context, which owns the font atlas
        if self._gui is not None:
            self._gui.shutdown()
        self._panel_image = self._overlay = self._gui = None
        if imgui.get_current_context() is not None:
            implot.destroy_context()
            imgui.destroy_context()
        close_window(self.window)
        self.window = None

    def __exit__(self, *exc: object) -> None:
        self.close()
