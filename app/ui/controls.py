"""Mouse and keyboard input (glfw events) turned into scene and camera edits.

Mouse: left-drag on empty space orbits about the view target (the model's centre once framed;
with Ctrl, about the surface point under the cursor), right or middle drag pans, the wheel
zooms toward the cursor; a left press on a light marker selects it and dragging moves it in the
horizontal plane through the light, so it keeps its height (in a nearly horizontal
view: the plane facing the camera); with Shift, along the vertical; never beyond
`app.model.picking.drag_reach` of the scene centre. The camera draws the target in the middle
of the part of the window the panel leaves free (`OrbitCamera.shift`), so the model orbits
there, clear of the panel.
Keys: the table `app.model.keys.KEYS` maps them to the commands here (`_command_*`).
Printable commands come from glfw's char events, so they follow the user's
keyboard layout; the others (arrows, Tab...) from key events.

Input the panel takes does not reach the scene, the first event included: a
press or wheel event where the panel is (`PanelState.rect`, from the last frame: the
cursor position is the event's own, not where imgui last saw it), or while the
panel is using the mouse (`wants_mouse`: an item held, a popup open), or a
key while a panel field has the keyboard (`wants_keyboard`). The viewer hands the panel's
state over once a frame as one frozen `PanelState` (`new_frame`). A drag begun in
the scene keeps following the cursor and always ends on release. Esc closes an
open popup (`close_popups_requested`) and never quits: Ctrl+Q (`quit_requested`) or the
window's close button do. Ctrl+Z / Ctrl+Shift+Z / Ctrl+Y undo and redo the light edits
(`Scene.undo`); a gesture (a drag) is one step. No GL here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import glfw
import numpy as np

from app.model.keys import KEYS, Binding
from app.model.picking import (
    UP,
    drag_in_plane,
    drag_plane_normal,
    drag_vertical,
    keyboard_move,
    pick_marker,
    ray_from_pixel,
    surface_hit,
)
from app.model.scene import Scene
from lighting.light import PointLight

#: A click this close (window pixels) to a marker's centre picks it (markers have a 7 px radius).
PICK_PIXELS = 12.0
#: A left press this close (window pixels) to the split view's divider drags it instead of orbiting.
DIVIDER_GRAB_PIXELS = 8.0
#: Arrow and PageUp/PageDown keys move the selected light by this fraction of the scene size.
KEY_STEP = 0.02
#: + and - multiply or divide the selected light's radius by this.
RADIUS_FACTOR = 1.1
_SHIFT_KEYS = (glfw.KEY_LEFT_SHIFT, glfw.KEY_RIGHT_SHIFT)
_ARROWS = {glfw.KEY_LEFT: (-1, 0), glfw.KEY_RIGHT: (1, 0), glfw.KEY_UP: (0, 1), glfw.KEY_DOWN: (0, -1)}
_PAGES = {glfw.KEY_PAGE_UP: 1, glfw.KEY_PAGE_DOWN: -1}
#: glfw key code -> its binding, and typed character (lower case) -> its binding, from the table.
_BY_KEY: dict[int, Binding] = {getattr(glfw, f"KEY_{name}"): b for b in KEYS for name in b.keys}
_BY_CHAR: dict[str, Binding] = {char: b for b in KEYS for char in b.chars}


@dataclass(frozen=True)
class PanelState:
    """What the panel's last frame says about input: where it is (x0, y0, x1, y1 in window
    coordinates; None: not shown), whether an item of it holds the mouse (a slider dragged) or a
    field the keyboard, and whether a popup (color picker, level list) is open."""

    rect: tuple[float, float, float, float] | None = None
    wants_mouse: bool = False
    wants_keyboard: bool = False
    popup_open: bool = False


@dataclass
class Orbit:
    """An orbit drag: about the target (pivot None) or a point of the surface."""

    pivot: np.ndarray | None = field(default=None)


@dataclass
class LightDrag:
    """A light being dragged: where it and the cursor were when the drag (re)started."""

    index: int
    light: PointLight  # the light as the drag last left it: anything else changing it ends the drag
    start: np.ndarray
    start_xy: tuple[float, float]
    offset: np.ndarray  # light minus the drag point under the start cursor: no jump on grab
    vertical: bool
    plane: np.ndarray  # normal of the plane a plain drag moves in (`drag_plane_normal` at the start)


class Controls:
    """Turns glfw-style events into edits of `scene` and its camera.

    The viewer hands over the window size (cursor units) and the panel's `PanelState` once a
    frame (`new_frame`), and `panel_margin` (the width the panel covers on the left) once;
    `screenshot_requested`, `quit_requested` and `close_popups_requested` are raised for the
    viewer to act on (they need the window or imgui).
    """

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.window_size = (0, 0)
        self.cursor = (0.0, 0.0)
        self.shift = False
        self.panel = PanelState()
        self.close_popups_requested = False
        self.panel_margin = 0.0
        self.drag: str | Orbit | LightDrag | None = None  # an Orbit, "pan", "divider" or a LightDrag
        self._drag_button: int | None = None
        self.screenshot_requested = False
        self.quit_requested = False

    def new_frame(self, window_size: tuple[int, int]) -> None:
        """This frame's window size (cursor units). When the width changes, the target keeps its
        distance in pixels from the window's middle (the panel keeps its width), so a model centred
        beside the panel stays there."""
        old, new = self.window_size[0], window_size[0]
        if old > 0 and new > 0 and new != old:
            self.scene.camera.shift *= old / new
        self.window_size = window_size

    def set_panel(self, panel: PanelState) -> None:
        """What the panel's latest build says about input (for the events until its next build). A
        panel item taken or let go (a slider, a color picker, a button) ends the undo step under way,
        so a slider drag is one step."""
        if panel.wants_mouse != self.panel.wants_mouse:
            self.scene.history.seal()
        self.panel = panel

    def take_requests(self) -> tuple[bool, bool]:
        """(screenshot, close popups): what the keys asked of the viewer since the last call."""
        asked = (self.screenshot_requested, self.close_popups_requested)
        self.screenshot_requested = self.close_popups_requested = False
        return asked

    def _center_view(self) -> None:
        """The camera draws the target in the middle of the part of the window the panel leaves free
        (as `frame_scene` leaves it: hiding the panel does not move the view)."""
        w = self.window_size[0]
        self.scene.camera.shift = self._free_margin() / w if w > 0 else 0.0

    @property
    def divider_x(self) -> float | None:
        """The split view's divider (window x), where one is drawn; None otherwise."""
        return self.scene.split * self.window_size[0] if self.scene.view_mode == "split" else None

    # ----- mouse ------------------------------------------------------------------------

    def mouse_button(self, button: int, action: int, mods: int) -> None:
        """A press starts an orbit, pan or light drag (not in a zero-size window: nothing is
        shown); the release of that button ends it."""
        if action == glfw.RELEASE:
            if button == self._drag_button:
                self.drag, self._drag_button = None, None
                self.scene.history.seal()  # the drag was one step
            return
        if action != glfw.PRESS or self.drag is not None or self.gui_has_mouse() or min(self.window_size) <= 0:
            return
        self.shift = bool(mods & glfw.MOD_SHIFT)
        if button == glfw.MOUSE_BUTTON_LEFT:
            hit = self._marker_under_cursor()
            if hit is None:
                pivot = self._pivot() if mods & glfw.MOD_CONTROL else None
                self.drag = "divider" if self._on_divider() else Orbit(pivot)
            else:
                self.scene.history.seal()
                self.scene.select(hit)
                self.drag = self._anchor(hit)
        elif button in (glfw.MOUSE_BUTTON_RIGHT, glfw.MOUSE_BUTTON_MIDDLE):
            self.drag = "pan"
        else:
            return
        self._drag_button = button

    def cursor_moved(self, x: float, y: float) -> None:
        """Cursor motion (window coordinates): continues the current drag."""
        dx, dy = x - self.cursor[0], y - self.cursor[1]
        self.cursor = (x, y)
        if isinstance(self.drag, Orbit):
            self.scene.camera.orbit(dx, dy, self.drag.pivot)
        elif self.drag == "pan":
            self.scene.camera.pan(dx, dy, self.window_size[1])
        elif self.drag == "divider":
            self.scene.set_split(x / self.window_size[0])
        elif isinstance(self.drag, LightDrag):
            self._move_dragged_light()

    def _on_divider(self) -> bool:
        """Whether the cursor is within DIVIDER_GRAB_PIXELS of the split view's divider (when one is drawn)."""
        return self.divider_x is not None and abs(self.cursor[0] - self.divider_x) <= DIVIDER_GRAB_PIXELS

    def _pivot(self) -> np.ndarray | None:
        """The surface point under the cursor (Ctrl + left drag orbits about it), None off the mesh."""
        ray = ray_from_pixel(self.scene.camera, *self.cursor, *self.window_size)
        return None if ray is None else surface_hit(self.scene.mesh, *ray)

    def scroll(self, dx: float, dy: float) -> None:
        """The wheel zooms toward the cursor (dy > 0: closer): the point under it at the target's depth stays put."""
        if self.gui_has_mouse():
            return
        camera = self.scene.camera
        ray = ray_from_pixel(camera, *self.cursor, *self.window_size)
        toward = None
        if ray is not None:
            origin, direction = ray
            along = float(direction @ camera.forward())
            toward = origin + (camera.distance / along) * direction if along > 0 else None
        camera.zoom(dy, toward)

    def gui_has_mouse(self) -> bool:
        """Whether the panel takes a press or wheel event at the cursor."""
        if self.panel.wants_mouse or self.panel.popup_open:
            return True
        if self.panel.rect is None:
            return False
        x0, y0, x1, y1 = self.panel.rect
        return x0 <= self.cursor[0] <= x1 and y0 <= self.cursor[1] <= y1

    def _marker_under_cursor(self) -> int | None:
        if not self.scene.lights:
            return None
        centers = np.array([light.position for light in self.scene.lights])
        return pick_marker(self.scene.camera, *self.cursor, *self.window_size, centers, PICK_PIXELS)

    def _drag_point(
        self, start: np.ndarray, start_xy: tuple[float, float], vertical: bool, plane: np.ndarray
    ) -> np.ndarray | None:
        """The point under the cursor on the drag's line or plane; None when out of reach."""
        camera, (x, y), (w, h) = self.scene.camera, self.cursor, self.window_size
        if vertical:
            return drag_vertical(camera, start, start_xy, x, y, w, h)
        return drag_in_plane(camera, start, plane, x, y, w, h)

    def _anchor(self, index: int) -> LightDrag:
        """Start (or restart, when Shift changes) dragging light `index` from the cursor."""
        light = self.scene.lights[index]
        start = np.array(light.position)
        plane = drag_plane_normal(self.scene.camera, start)
        under = self._drag_point(start, self.cursor, self.shift, plane)
        offset = np.zeros(3) if under is None else start - under
        return LightDrag(index, light, start, self.cursor, offset, self.shift, plane)

    def _move_dragged_light(self) -> None:
        drag = self.drag
        assert isinstance(drag, LightDrag)
        lights = self.scene.lights
        if drag.index >= len(lights) or lights[drag.index] is not drag.light:  # removed or edited meanwhile
            self.drag = self._drag_button = None
            return
        if drag.vertical != self.shift:
            self.drag = self._anchor(drag.index)
            return
        point = self._drag_point(drag.start, drag.start_xy, drag.vertical, drag.plane)
        if point is None:  # the cursor above the horizon: the light waits where it was
            return
        self.scene.move_light(drag.index, point + drag.offset)
        drag.light = lights[drag.index]

    def frame_scene(self, home: bool = False) -> None:
        """F: the whole mesh in view from the current direction, centred in the part of the
        window the panel leaves free; with `home` (the first view) also the view R returns
        to. Nothing for a zero-size window."""
        w, h = self.window_size
        if min(w, h) <= 0:
            return
        margin = self._free_margin()
        camera = self.scene.camera
        camera.frame(*self.scene.mesh.bounds, aspect=(w - margin) / h)
        self._center_view()
        if home:
            camera.set_home()

    def _free_margin(self) -> float:
        """The width (window units) the panel covers on the left, at most half the window; 0 when hidden."""
        return min(self.panel_margin, self.window_size[0] / 2) if self.scene.show_panel else 0.0

    def free_left(self) -> float:
        """Where the part of the window the panel leaves free begins (window x)."""
        return self._free_margin()

    def free_middle(self) -> float:
        """The middle of the part of the window the panel leaves free (where `frame_scene` centres the
        mesh), as a fraction of the window's width: where the split divider starts."""
        w = self.window_size[0]
        return 0.5 if w <= 0 else (w + self._free_margin()) / (2 * w)

    # ----- keyboard ---------------------------------------------------------------------

    def key(self, key: int, action: int, mods: int) -> None:
        """Non-printable keys (arrows, PageUp/PageDown, Tab, Space, Delete, Esc; Shift is tracked)."""
        if key in _SHIFT_KEYS:
            self.shift = action != glfw.RELEASE
            if isinstance(self.drag, LightDrag):
                self._move_dragged_light()
            return
        binding = _BY_KEY.get(key)
        if action == glfw.RELEASE or binding is None:
            return
        if binding.command == "close_popup":  # also while a field has the keyboard: imgui ends its edit
            if action == glfw.PRESS:
                self._command_close_popup(key, mods)
            return
        if self.panel.wants_keyboard or (binding.ctrl and not mods & glfw.MOD_CONTROL):
            return
        if action == glfw.PRESS:
            self.scene.history.seal()  # each press is a step of its own; its repeats join it
        if action == glfw.REPEAT and not binding.repeat:
            return  # acts once per press
        getattr(self, f"_command_{binding.command}")(key, mods)

    def char(self, codepoint: int) -> None:
        """Printable commands, as typed in the user's layout: 1-9, + - N F R T H E P ?."""
        if self.panel.wants_keyboard:
            return
        typed = chr(codepoint)
        binding = _BY_CHAR.get(typed.lower())
        if binding is not None:
            self.scene.history.seal()
            getattr(self, f"_command_{binding.command}")(typed)

    # ----- the commands of the key table (key commands get the key and mods, char commands what was typed) --

    def _command_move_horizontally(self, key: int, mods: int) -> None:
        scene, light = self.scene, self.scene.selected_light
        if light is not None:
            dx, dz = _ARROWS[key]
            step = KEY_STEP * scene.size
            scene.move_light(scene.selected, keyboard_move(scene.camera, np.array(light.position), dx, dz, step))

    def _command_move_vertically(self, key: int, mods: int) -> None:
        scene, light = self.scene, self.scene.selected_light
        if light is not None:
            scene.move_light(scene.selected, np.array(light.position) + KEY_STEP * scene.size * _PAGES[key] * UP)

    def _command_select_next(self, key: int, mods: int) -> None:
        self.scene.select_next(-1 if mods & glfw.MOD_SHIFT else 1)

    def _command_toggle_light(self, key: int, mods: int) -> None:
        if self.scene.selected is not None:
            self.scene.toggle_light(self.scene.selected)

    def _command_remove_light(self, key: int, mods: int) -> None:
        if self.scene.selected is not None:
            self.scene.remove_light(self.scene.selected)

    def _command_quit(self, key: int, mods: int) -> None:
        self.quit_requested = True

    def _command_close_popup(self, key: int, mods: int) -> None:
        if self.panel.popup_open:
            self.close_popups_requested = True  # Esc closes the popup; the edit in it is kept

    def _command_undo(self, key: int, mods: int) -> None:
        if mods & glfw.MOD_SHIFT:
            self._command_redo(key, mods)
        else:
            self._end_light_drag()
            self.scene.undo()

    def _command_redo(self, key: int, mods: int) -> None:
        self._end_light_drag()
        self.scene.redo()

    def _end_light_drag(self) -> None:
        """An undo during a drag ends the drag (its light is put back elsewhere)."""
        if isinstance(self.drag, LightDrag):
            self.drag = self._drag_button = None
            self.scene.history.seal()

    def _command_help(self, key: int | str, mods: int = 0) -> None:
        self.scene.show_help = not self.scene.show_help

    def _command_select_light(self, typed: str) -> None:
        self.scene.select(int(typed) - 1)

    def _command_scale_radius(self, typed: str) -> None:
        if self.scene.selected is not None:
            self.scene.scale_radius(self.scene.selected, RADIUS_FACTOR if typed in "+=" else 1 / RADIUS_FACTOR)

    def _command_add_light(self, typed: str) -> None:
        self.scene.add_light(self.scene.camera.target)

    def _command_frame(self, typed: str) -> None:
        self.frame_scene()

    def _command_reset_view(self, typed: str) -> None:
        self.scene.camera.reset()

    def _command_step_tessellation(self, typed: str) -> None:
        self.scene.step_tessellation(-1 if typed == "T" else 1)

    def _command_toggle_adaptive(self, typed: str) -> None:
        self.scene.toggle_adaptive()

    def _command_toggle_wireframe(self, typed: str) -> None:
        self.scene.toggle_wireframe()

    def _command_error_view(self, typed: str) -> None:
        self.scene.toggle_error_view()

    def _command_cycle_view(self, typed: str) -> None:
        self.scene.cycle_view_mode(-1 if typed == "V" else 1)

    def _command_toggle_panel(self, typed: str) -> None:
        self.scene.show_panel = not self.scene.show_panel

    def _command_screenshot(self, typed: str) -> None:
        self.screenshot_requested = True
