"""The plain-data scene the viewer edits: mesh, lights, ambient, selection, render path, camera,
tessellation and the error view.

Every edit goes through a method here, so the keyboard, the mouse and the panel
change the scene the same way and each edit is testable without a window. The
stages that run inside a frame (the error watcher, the panel) do not edit the
scene themselves: they return `Edit`s, which the viewer hands to `Scene.apply`.
Lights are immutable `PointLight`s: an edit replaces one, which is how the
lighting engine tells what changed.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

import lighting
from app.model.camera import DEFAULT_YAW, OrbitCamera
from app.model.history import History, LightState
from app.model.resources import bundled
from app.model.tessellation import Tessellation
from lighting.io.files import MeshWarning
from lighting.io.rig import Rig, RigError, load_rig, save_rig
from lighting.light import PointLight, color_vector, positive_finite
from lighting.measuring.tradeoff import level_label

#: The scene `vertexlight` and `vertexlight report` open when given none.
DEFAULT_SCENE = bundled("scene.obj")
#: The first is the reference, drawable on any context; the others fall back to it (`turn_off_render_path`).
RENDER_PATHS = ("immediate", "arrays")
#: Immediate mode's streams of per-corner calls (`app.gl.render_immediate`), the default first.
IMMEDIATE_STREAMS = ("compiled", "elements", "pointers", "tutorial")
#: The automatic choice draws up to this many triangles in immediate mode: a textured
#: triangle is 9 PyOpenGL calls, measured ~5.5 us with Mesa llvmpipe, so about 14 ms
#: of drawing, which with shading, the panel and the swap keeps 30 fps or more.
AUTO_IMMEDIATE_MAX_TRIANGLES = 2500
DEFAULT_AMBIENT = (0.15, 0.15, 0.15)
#: Where a scene's own rig is looked for: next to SCENE.obj, named SCENE_rig.json.
RIG_SUFFIX = "_rig.json"
#: Radii the panel slider offers, in multiples of the scene size.
RADIUS_RANGE = (1e-3, 1e2)
#: What the viewer draws: vertex lighting (the product), the exact per-pixel view, the two split
#: left / right by a divider, or their per-pixel difference in the heat map's colors.
VIEW_MODES = ("vertex", "exact", "split", "difference")
#: The split divider starts in the middle of the window (a fraction of its width).
DEFAULT_SPLIT = 0.5
#: The rms error a level must stay below: auto tessellation's starting target (editable) and the
#: report's default --target.
DEFAULT_TARGET_ERROR = 0.02
#: What auto mode's target bounds: the rms over the mesh, or the max (a missing pool: the rms of a big
#: scene hides it, rms 0.006 while the max is 0.33).
TARGET_KINDS = ("rms", "max")
#: The adaptive mesh's max error, in the viewer's adaptive mode and the report's adaptive row: small
#: pools show at 0.04 (at most a 25th of a full-white light lost anywhere).
DEFAULT_MAX_ERROR = 0.04


def one_of(value: str, choices: Sequence[str], name: str) -> str:
    """`value` if it is one of `choices`, else ValueError naming the field."""
    if value not in choices:
        raise ValueError(f"{name}: expected one of {', '.join(choices)}, got {value!r}")
    return value


def choose_render_path(triangle_count: int, measured_ms: Mapping[str, float | None] | None = None) -> str:
    """The render path for a mesh: with `measured_ms` (frame milliseconds of every path for this
    mesh, measured on this machine) the faster one, so that auto never runs the slower; before
    any measurement the guess from its size, immediate (the reference) while it stays interactive."""
    if measured_ms is not None and all(measured_ms.get(path) is not None for path in RENDER_PATHS):
        return min(RENDER_PATHS, key=lambda path: measured_ms[path])
    return "immediate" if triangle_count <= AUTO_IMMEDIATE_MAX_TRIANGLES else "arrays"


def render_path_reason(triangle_count: int, measured_ms: Mapping[str, float | None] | None = None) -> str:
    """Why `choose_render_path` chose its path, for the panel: "auto: arrays, 4.1 ms vs immediate
    9.0 ms measured", or the size rule while not measured."""
    chosen = choose_render_path(triangle_count, measured_ms)
    if measured_ms is not None and all(measured_ms.get(path) is not None for path in RENDER_PATHS):
        others = ", ".join(f"{path} {measured_ms[path]:.1f} ms" for path in RENDER_PATHS if path != chosen)
        return f"auto: {chosen}, {measured_ms[chosen]:.1f} ms vs {others} measured"
    side = "up to" if chosen == "immediate" else "above"
    return f"auto: {chosen}, {side} {AUTO_IMMEDIATE_MAX_TRIANGLES} triangles (not measured yet)"


def default_rig_path(scene_path: Path) -> Path:
    """Where the rig of SCENE.obj lives: SCENE_rig.json beside it."""
    return scene_path.with_name(scene_path.stem + RIG_SUFFIX)


def scene_size(mesh: lighting.Mesh) -> float:
    """Half the diagonal of the mesh's box: the scale of steps, radii and new lights (> 0)."""
    lo, hi = mesh.bounds
    half = math.hypot(*(hi / 2 - lo / 2))
    return half if half > 0 else 1.0


#: The product's rig, as in the bundled room: (name, color, direction from the model's centre
#: in the first view's frame: towards the eye, screen right, world up). Red front-left, blue
#: front-right, white front and above: each lights the faces the first view sees.
DEFAULT_RIG = (
    ("red", (1.0, 0.2, 0.15), (1.0, -0.9, 0.35)),
    ("blue", (0.25, 0.4, 1.0), (1.0, 0.9, 0.35)),
    ("white", (1.0, 1.0, 1.0), (0.6, 0.0, 1.0)),
)
#: Default radii in bounding-sphere radii: from its place a light reaches across the whole model.
DEFAULT_RADIUS_FACTOR = 2.0


def default_lights(mesh: lighting.Mesh, camera: OrbitCamera) -> list[PointLight]:
    """The product's red, blue and white lights for a mesh without a rig, placed for `camera`
    (the first view): each on the viewer's side of the model, halfway between the mesh's box
    and its bounding sphere along its direction, so it stands outside the box (lighting faces,
    not the inside of a solid) and inside the sphere the first view frames (its marker on
    screen); radii twice the sphere's radius."""
    lo, hi = mesh.bounds
    center, half = lo / 2 + hi / 2, hi / 2 - lo / 2
    radius = scene_size(mesh)
    basis = np.stack([-camera.forward(), camera.right(), np.array([0.0, 1.0, 0.0])])
    lights = []
    for name, color, weights in DEFAULT_RIG:
        direction = np.asarray(weights) @ basis
        direction /= np.linalg.norm(direction)
        with np.errstate(divide="ignore"):
            to_box = float(np.min(np.where(direction != 0, half / np.abs(direction), np.inf)))
        along = (min(to_box, radius) + radius) / 2
        position = tuple(float(v) for v in center + along * direction)
        lights.append(PointLight(position=position, color=color, radius=DEFAULT_RADIUS_FACTOR * radius, name=name))
    return lights


#: The sides a first view may look from, as yaws (the eye at +Z, +X, -X, -Z), in order of preference:
#: +Z first, the files' convention for a model's front.
FRONT_SIDES = (0.0, math.pi / 2, -math.pi / 2, math.pi)
#: Another side is the front only when it shows this much more visible area than the preferred one:
#: a model about as large from every side keeps the convention.
FRONT_AREA_MARGIN = 1.1


def first_view_yaw(mesh: lighting.Mesh, offset: float = DEFAULT_YAW) -> float:
    """The yaw of the first view: from the model's front, the horizontal side (+Z, +X, -X, -Z)
    whose faces turned toward it cover the largest area seen from there (+Z, the convention, unless
    another is FRONT_AREA_MARGIN larger: a cow is seen from its flank, not its tail), turned by
    `offset` as every first view is. Vectorised over the triangles, in the mesh's local frame."""
    local, triangles = mesh.frame.local64, mesh.triangles
    if len(triangles) == 0:
        return offset
    a, b, c = (local[triangles[:, k]] for k in range(3))
    normals = np.cross(b - a, c - a)  # twice the area along each axis
    areas = []
    for yaw in FRONT_SIDES:
        toward = np.array([math.sin(yaw), 0.0, math.cos(yaw)])
        areas.append(float(np.maximum(normals @ toward, 0.0).sum()))
    best = 0
    for side in range(1, len(FRONT_SIDES)):
        if areas[side] > FRONT_AREA_MARGIN * areas[best]:
            best = side
    return math.remainder(FRONT_SIDES[best] + offset, math.tau)


@dataclass(frozen=True)
class Notice:
    """A message for the panel's status line (and stderr when it is an error)."""

    text: str
    error: bool = False
    about: str | None = None  # the panel field it refuses (`Edit.refused`): a later success there clears it


@dataclass(frozen=True)
class Edit:
    """A change a frame stage decided on: `method` (a Scene method) called with `args` and `kwargs`
    when the viewer applies it. With `refused` set (the field as the panel shows it), a ValueError
    from it (a value the scene refuses) becomes an error notice starting with `refused` instead of
    propagating, `code_name` (the code's name of the value, which its messages start with) replaced by
    it; such a notice is cleared by the next edit of the same `refused` that succeeds."""

    method: Callable[..., object]
    args: tuple = ()
    kwargs: Mapping[str, object] = field(default_factory=dict)
    refused: str | None = None
    code_name: str | None = None


class Scene:
    """What the viewer shows and the user edits; plain data, no GL.

    `lights` and `ambient` are what the engine shades with; `selected` indexes
    `lights` (or is None); `render_path` is one of RENDER_PATHS, chosen from the
    mesh size unless `render_forced`; `cull_back_faces` hides faces seen from
    behind (the lighting is one-sided).

    `mesh` is the level of `tessellation` being drawn (`max_edge`, None: as
    authored); with `auto_tessellation` the error watcher picks it, the coarsest
    level whose error (rms or max: `target_kind`) is below `target_error`. With `adaptive` the mesh
    is the adaptive tessellation for `max_error`, refined each frame where the lights need it
    (`refresh_adaptive`). `replace_mesh` loads a new authored mesh. `show_error` draws the error
    heat map instead of the lighting; `wireframe` draws the triangles' edges over any view.

    `view_mode` is one of VIEW_MODES; `split` is where the split view's divider
    stands, as a fraction of the window's width (so a resize keeps it in place).
    """

    def __init__(
        self,
        mesh: lighting.Mesh,
        lights: list[PointLight] | None = None,
        ambient: tuple[float, float, float] = DEFAULT_AMBIENT,
        *,
        path: Path | None = None,
        rig_path: Path | None = None,
        render: str | None = None,
        aspect: float = 16 / 9,
    ) -> None:
        self.render_forced = False
        self.adaptive = False
        self.max_error = DEFAULT_MAX_ERROR
        self.wireframe = False
        self.render_paths_off: dict[str, str] = {}  # path -> why the GL context cannot draw it
        self._frame_ms: dict[lighting.Mesh, dict[str, float]] = {}  # per level mesh: measured per path
        self.replace_mesh(mesh)
        self.camera = OrbitCamera.framing(*mesh.bounds, aspect=aspect, yaw=first_view_yaw(mesh))
        self.lights = list(default_lights(mesh, self.camera) if lights is None else lights)
        self.ambient = color_vector(ambient, "ambient")
        self.path = path
        self.rig_path = rig_path if rig_path is not None else (default_rig_path(path) if path else None)
        self.set_render_path(render)
        self.selected: int | None = 0 if self.lights else None
        self.show_panel = True
        self.show_help = False  # F1 / ?: the controls table over the scene
        self.cull_back_faces = True
        self.notice: Notice | None = None
        self.auto_tessellation = False
        self.target_error = DEFAULT_TARGET_ERROR
        self.target_kind = TARGET_KINDS[0]
        self.show_error = False
        self.screenshot_folder: Path | None = None  # where P saves; None: the current directory
        self.recent_files: list[Path] = []  # files opened before in this window, the latest first
        self.open_field = ""  # the panel's Open field: a path being typed
        self.show_open_field = False  # the Open field and recent files shown (the panel's "Open..." button)
        self.view_mode = VIEW_MODES[0]
        self.split = DEFAULT_SPLIT
        self.history = History()  # undo / redo of the light and ambient edits
        self.saved_state = self.light_state()  # the lights as last loaded or saved: `unsaved` compares

    # ----- mesh and tessellation --------------------------------------------------------

    @property
    def mesh(self) -> lighting.Mesh:
        """The mesh drawn and shaded: the current level of `tessellation`."""
        return self._mesh

    def replace_mesh(self, mesh: lighting.Mesh) -> None:
        """A new authored mesh, drawn as authored (its levels are built anew when asked for)."""
        self.tessellation = Tessellation(mesh)
        self.size = scene_size(mesh)
        self.adaptive = False
        self._level_before_adaptive: float | None = None  # what adaptive mode's end shows again
        self._show(None, mesh)

    def _show(self, max_edge: float | None, mesh: lighting.Mesh) -> None:
        self._mesh = mesh
        self.max_edge = max_edge
        if self.render_paths_off:  # the context cannot draw them all: nothing to choose or measure
            self.auto_render_path = RENDER_PATHS[0]
            self.auto_render_reason = f"auto: {RENDER_PATHS[0]}, the one path this OpenGL context draws"
        else:
            measured = self._frame_ms.get(mesh)
            self.auto_render_path = choose_render_path(mesh.triangle_count, measured)
            self.auto_render_reason = render_path_reason(mesh.triangle_count, measured)
        if not self.render_forced:
            self.render_path = self.auto_render_path

    @property
    def measured_frame_ms(self) -> dict[str, float] | None:
        """The frame milliseconds of each path measured for the mesh drawn (`set_frame_ms`), or None."""
        return self._frame_ms.get(self._mesh)

    def set_frame_ms(self, mesh: lighting.Mesh, milliseconds: Mapping[str, float]) -> None:
        """The frame time of each render path measured for `mesh` (a level): the automatic
        choice takes the faster from now on."""
        self._frame_ms[mesh] = dict(milliseconds)
        if mesh is self._mesh:
            self._show(self.max_edge, mesh)

    def show_level(self, max_edge: float | None) -> bool:
        """Draw level `max_edge` (None: as authored), subdividing it on first use; the render
        path follows the new size unless forced. A refused limit is reported in the notice and
        the current level kept (False)."""
        try:
            mesh = self.tessellation.mesh(max_edge)
        except ValueError as e:
            self.notify(f"tessellation refused, {level_label(self.max_edge)} kept: {e}", error=True)
            return False
        self._show(max_edge, mesh)
        return True

    def set_tessellation(self, max_edge: float | None) -> bool:
        """The user's choice of level: leaves auto and adaptive mode and shows it (see `show_level`)."""
        self.auto_tessellation = False
        self.adaptive = False
        return self.show_level(max_edge)

    def set_auto_tessellation(self, enabled: bool) -> None:
        """Auto mode on or off (on leaves adaptive mode, showing the authored mesh until auto chooses);
        off keeps the level auto chose last."""
        self.auto_tessellation = bool(enabled)
        if self.auto_tessellation and self.adaptive:
            self.adaptive = False
            self._show(None, self.tessellation.authored)

    def set_adaptive(self, enabled: bool) -> None:
        """Adaptive mode (A) on: leaves auto mode, the mesh refined where the lights need it; off: the
        level shown before it was turned on (chosen with T, typed or as authored) is shown again."""
        if enabled and not self.adaptive:
            self._level_before_adaptive = self.max_edge
        was = self.adaptive
        self.adaptive = bool(enabled)
        if self.adaptive:
            self.auto_tessellation = False
            self.refresh_adaptive()
        elif was:
            self.show_level(self._level_before_adaptive)

    def toggle_adaptive(self) -> None:
        """A: adaptive mode on / off (see `set_adaptive`)."""
        self.set_adaptive(not self.adaptive)

    def set_max_error(self, max_error: float) -> None:
        """The adaptive mesh's max error: finite and > 0, else ValueError naming it."""
        self.max_error = positive_finite(max_error, "max_error")
        self.refresh_adaptive()

    def refresh_adaptive(self) -> bool:
        """In adaptive mode, the mesh for the current lights (only what changed is refined: nothing
        when they did not); True when the mesh changed. The render path's measurement carries over
        from one adaptive mesh to the next (a drag would otherwise measure every frame)."""
        if not self.adaptive:
            return False
        mesh = self.tessellation.update_adaptive(self.max_error, self.lights, self.ambient)
        if mesh is self._mesh:
            return False
        measured = self._frame_ms.pop(self._mesh, None) if self.max_edge is None else None
        if measured is not None and mesh is not self.tessellation.authored:
            self._frame_ms[mesh] = measured
        self._show(None, mesh)
        return True

    def toggle_wireframe(self) -> None:
        """The triangles' edges drawn over the mesh (W), in every view."""
        self.wireframe = not self.wireframe

    def set_target_kind(self, kind: str) -> None:
        """Which error auto mode's target bounds: "rms" or "max" (ValueError naming target_kind otherwise)."""
        self.target_kind = one_of(kind, TARGET_KINDS, "target_kind")

    def step_tessellation(self, step: int) -> bool:
        """T / Shift+T: the next finer (step 1) or coarser (-1) offered level; leaves auto mode."""
        return self.set_tessellation(self.tessellation.finer(self.max_edge, step))

    def set_target_error(self, target: float) -> None:
        """The error (`target_kind`) auto mode must stay below: finite and > 0, else ValueError naming it."""
        self.target_error = positive_finite(target, "target_error")

    # ----- messages, render path, error view --------------------------------------------

    def apply(self, edits: Iterable[Edit]) -> None:
        """Make the edits a frame stage returned, in order (see `Edit`)."""
        for edit in edits:
            before = self.notice
            try:
                edit.method(self, *edit.args, **edit.kwargs)
            except ValueError as e:
                if edit.refused is None:
                    raise
                reason = str(e)
                if edit.code_name and reason.startswith(f"{edit.code_name}: "):
                    reason = reason[len(edit.code_name) + 2 :]
                self.notify(f"{edit.refused}: {reason}", error=True, about=edit.refused)
                continue
            if edit.refused is None:
                continue
            if self.notice is not before and self.notice is not None:  # what the edit said (a refusal it kept)
                named = edit.code_name
                text = self.notice.text.replace(f"{named}: ", f"{edit.refused}: ") if named else None
                self.notice = replace(self.notice, text=text or self.notice.text, about=edit.refused)
            elif before is not None and before.error and before.about == edit.refused:
                self.notice = None  # the value refused before is now accepted

    def notify(self, text: str, error: bool = False, about: str | None = None) -> None:
        """Show `text` in the panel's status line (`about`: the panel field it is about, see `Edit`)."""
        self.notice = Notice(text, error, about)

    def set_render_path(self, path: str | None) -> None:
        """Force a render path, or with None go back to the automatic choice. A path the GL
        context cannot draw (`render_paths_off`) leaves the automatic choice on, the notice saying why."""
        if path is not None and path not in RENDER_PATHS:
            raise ValueError(f"render: expected one of {', '.join(RENDER_PATHS)}, got {path!r}")
        if path in self.render_paths_off:
            self.notify(self.render_paths_off[path], error=True)
            path = None
        self.render_path = path or self.auto_render_path
        self.render_forced = path is not None

    def turn_off_render_path(self, path: str, reason: str) -> None:
        """The GL context cannot draw `path` (e.g. no buffer objects for arrays), `reason` says why:
        the automatic choice and a path forced to it fall back to immediate mode (which needs OpenGL 1.0)."""
        self.render_paths_off[path] = reason
        forced = self.render_path if self.render_forced else None
        self._show(self.max_edge, self._mesh)
        self.set_render_path(forced)

    def set_cull_back_faces(self, enabled: bool) -> None:
        """Hide faces seen from behind (see `app.gl.gl_view.cull_back_faces`), or draw them."""
        self.cull_back_faces = bool(enabled)

    def set_open_field(self, text: str) -> None:
        """The path typed in the panel's Open field."""
        self.open_field = text

    def toggle_open_field(self) -> None:
        """Show or hide the panel's Open field and recent files."""
        self.show_open_field = not self.show_open_field

    def set_screenshot_folder(self, folder: Path | None) -> None:
        """Where P saves screenshots (None: the current directory). A file typed there (a model's
        path, typed into the field beside Open...) is kept but said at once, not at the next P."""
        self.screenshot_folder = folder
        if folder is not None and folder.is_file():
            self.notify(f"screenshot_folder: {folder} is a file, not a folder (to open a model: Open...)", error=True)

    def set_rig_path(self, path: Path | None) -> None:
        """The rig file the panel's Save and Load use (None: none entered)."""
        self.rig_path = path

    def toggle_error_view(self) -> None:
        """E: the error heat map instead of the lighting, and back."""
        self.show_error = not self.show_error

    def set_view_mode(self, mode: str) -> None:
        """Draw as `mode` (one of VIEW_MODES); ValueError naming the field for another."""
        self.view_mode = one_of(mode, VIEW_MODES, "view_mode")

    def cycle_view_mode(self, step: int = 1) -> None:
        """V / Shift+V: the next (step 1) or previous (-1) view mode, wrapping around."""
        self.view_mode = VIEW_MODES[(VIEW_MODES.index(self.view_mode) + step) % len(VIEW_MODES)]

    def set_split(self, fraction: float) -> None:
        """Put the split divider at `fraction` of the window's width, kept within [0, 1]; a
        non-finite fraction is ignored."""
        if math.isfinite(fraction):
            self.split = min(max(float(fraction), 0.0), 1.0)

    # ----- selection --------------------------------------------------------------------

    @property
    def selected_light(self) -> PointLight | None:
        return None if self.selected is None else self.lights[self.selected]

    def select(self, index: int | None) -> None:
        """Select light `index`; an index with no light leaves the selection alone."""
        if index is None or 0 <= index < len(self.lights):
            self.selected = index

    def select_next(self, step: int = 1) -> None:
        """Tab: the next light (step -1: the previous), wrapping around."""
        if not self.lights:
            return
        if self.selected is None:
            self.selected = 0 if step > 0 else len(self.lights) - 1
        else:
            self.selected = (self.selected + step) % len(self.lights)

    # ----- light edits (each replaces the light) ----------------------------------------

    def update_light(self, index: int, **changes: object) -> None:
        """Replace light `index` with `changes` applied; ValueError (naming the field) if invalid."""
        light = replace(self.lights[index], **changes)
        if light != self.lights[index]:
            self._before_edit()
            self.lights[index] = light

    def move_light(self, index: int, position: np.ndarray) -> None:
        """Put light `index` at `position`; a non-finite position is ignored."""
        if np.isfinite(position).all():
            self.update_light(index, position=tuple(float(v) for v in position))

    def scale_radius(self, index: int, factor: float) -> None:
        """Multiply the radius of light `index`, kept within the panel slider's range."""
        lo, hi = self.radius_range(self.lights[index].radius)
        self.update_light(index, radius=min(hi, max(lo, self.lights[index].radius * factor)))

    def toggle_light(self, index: int) -> None:
        self.update_light(index, enabled=not self.lights[index].enabled)

    def add_light(self, position: np.ndarray) -> int:
        """A white light at `position` with the radius of the selected light (else the scene size); selects it."""
        radius = self.selected_light.radius if self.selected_light else self.size
        name = f"light {len(self.lights) + 1}"
        self._before_edit()
        self.lights.append(PointLight(position=tuple(position), color=(1.0, 1.0, 1.0), radius=radius, name=name))
        self.selected = len(self.lights) - 1
        return self.selected

    def remove_light(self, index: int) -> None:
        """Remove light `index`; the selection moves to its neighbour (None when no light is left)."""
        self.lights[index]  # IndexError before anything is recorded
        self._before_edit()
        del self.lights[index]
        if not self.lights:
            self.selected = None
        elif self.selected is not None:
            self.selected = min(self.selected - (self.selected > index), len(self.lights) - 1)

    def set_ambient(self, color: tuple[float, float, float]) -> None:
        ambient = color_vector(color, "ambient")
        if ambient != self.ambient:
            self._before_edit()
            self.ambient = ambient

    # ----- undo / redo ------------------------------------------------------------------

    def light_state(self) -> LightState:
        """The lights and ambient now, as the undo history keeps them."""
        return LightState(tuple(self.lights), tuple(self.ambient))

    def _before_edit(self) -> None:
        self.history.before_edit(self.light_state())

    def _put_state(self, state: LightState) -> None:
        """Lights and ambient back to `state`; the selection kept where a light is left."""
        self.lights = list(state.lights)
        self.ambient = state.ambient
        if not self.lights:
            self.selected = None
        elif self.selected is None or self.selected >= len(self.lights):
            self.selected = len(self.lights) - 1

    def _step(self, take: Callable[[LightState], LightState | None], none: str) -> bool:
        """Lights and ambient put to the state `take` (the history's undo or redo) gives for the
        current one; False, with `none` said, when it gives none."""
        state = take(self.light_state())
        if state is None:
            self.notify(none)
            return False
        self._put_state(state)
        return True

    def undo(self) -> bool:
        """Ctrl+Z: the lights and ambient before the last step (a drag is one); False when there is none."""
        return self._step(self.history.undo, "nothing to undo")

    def redo(self) -> bool:
        """Ctrl+Shift+Z or Ctrl+Y: the step the last undo took back; False when there is none."""
        return self._step(self.history.redo, "nothing to redo")

    @property
    def unsaved(self) -> bool:
        """Whether the lights or ambient differ from the rig last loaded or saved (quitting keeps them)."""
        return self.light_state() != self.saved_state

    def radius_range(self, radius: float | None = None) -> tuple[float, float]:
        """The radii the panel slider spans: scene size times RADIUS_RANGE, widened to hold `radius`."""
        lo, hi = (self.size * f for f in RADIUS_RANGE)
        if radius is not None:
            lo, hi = min(lo, radius), max(hi, radius)
        return lo, hi

    # ----- rigs -------------------------------------------------------------------------

    def rig(self) -> Rig:
        return Rig(lights=list(self.lights), ambient=self.ambient)

    def apply_rig(self, rig: Rig) -> None:
        """Replace lights and ambient with the rig's (one undoable step); selects its first light."""
        ambient = color_vector(rig.ambient, "ambient")
        self._before_edit()
        self.history.seal()
        self.lights = list(rig.lights)
        self.ambient = ambient
        self.selected = 0 if self.lights else None

    def save_rig_file(self, path: Path) -> bool:
        """Save lights and ambient to `path` (atomically); the outcome goes to the notice."""
        try:
            save_rig(path, self.rig())
        except (OSError, ValueError) as e:
            self.notify(f"rig not saved: {e}", error=True)
            return False
        self.saved_state = self.light_state()
        self.notify(f"rig saved to {path}")
        return True

    def read_rig_file(self, path: Path, refused: str) -> Rig | None:
        """The rig in `path`, or None when it cannot be read, said as an error notice after `refused`
        (the current lights are left as they are)."""
        try:
            return load_rig(path)
        except (OSError, RigError) as e:
            self.notify(f"{refused}: {e}", error=True)
            return None

    def load_rig_file(self, path: Path) -> bool:
        """Load lights and ambient from `path`; a rig that cannot be read is refused with a
        notice and the current lights are kept."""
        rig = self.read_rig_file(path, "rig refused, current lights kept")
        if rig is None:
            return False
        self.apply_rig(rig)
        self.saved_state = self.light_state()
        self.notify(f"rig loaded from {path}")
        return True


def load_scene(
    path: Path, rig_path: Path | None = None, render: str | None = None, aspect: float = 16 / 9, normals: str = "auto"
) -> Scene:
    """A scene file in any format `lighting.load_mesh` reads (its normals as it gives them: "auto",
    "smooth" or "flat") with its lights: from `rig_path` if given, else SCENE_rig.json beside it if
    present, else the default rig (`default_lights`). A rig the user named (`rig_path`) that
    cannot be used raises RigError (naming the file and why): they asked for those lights.
    SCENE_rig.json that cannot be read is refused with a notice and the default rig used; so
    are the loader's warnings (MeshWarning). A bad file raises a ValueError (ObjError, MeshError) or OSError."""
    rig = load_rig(rig_path) if rig_path is not None else None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MeshWarning)
        mesh = lighting.load_mesh(path, normals=normals)
    problems = [str(w.message) for w in caught if issubclass(w.category, MeshWarning)]
    for w in caught:
        if not issubclass(w.category, MeshWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    own = default_rig_path(path)
    scene = Scene(mesh, path=path, rig_path=rig_path or own, render=render, aspect=aspect)
    if rig is None and own.exists():
        try:
            rig = load_rig(own)
        except RigError as e:
            problems.append(f"rig refused: {e}; using the default rig")
    if rig is not None:
        scene.apply_rig(rig)
        scene.history = History()  # the lights the scene opens with are not an edit to undo
        scene.saved_state = scene.light_state()
    if problems:
        scene.notify("; ".join(problems), error=True)
    return scene
