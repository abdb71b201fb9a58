"""The controls table: every mouse and keyboard input of the viewer, what it does, and which command it runs.

One table drives three things: `app.ui.controls.Controls` dispatches keys and
typed characters through it, the panel's Controls help lists it, and the
README's controls table is checked against it (tests/test_keys.py). Keys are
named as glfw names them (`KEY_` + name), so this module needs no glfw.
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass


@dataclass(frozen=True)
class Binding:
    """One row of the controls table.

    `inputs` and `action` are the row as shown; `command` the `Controls` command
    it runs (None: mouse input, which the drag code handles); `chars` the typed
    characters that run it (either case: they follow the keyboard layout); `keys`
    the glfw key names that run it; `ctrl` whether those keys act only with Ctrl held (and
    never without); `repeat` whether a held key runs it again.
    """

    inputs: str
    action: str
    command: str | None = None
    chars: str = ""
    keys: tuple[str, ...] = ()
    ctrl: bool = False
    repeat: bool = False


KEYS = (
    Binding(
        "left drag",
        "orbit around the model's centre (the view target); on a light marker: select it and slide it at its "
        "height (in the horizontal plane through it, across the floor; in a nearly horizontal view, in the plane "
        "facing the camera), never further than 3 scene sizes from the centre",
    ),
    Binding("Ctrl + left drag", "orbit around the surface point under the cursor"),
    Binding("left drag on the split divider", "move the divider"),
    Binding("Shift + left drag", "move the light along the vertical"),
    Binding("right / middle drag", "pan"),
    Binding("wheel", "zoom toward the cursor"),
    Binding("1-9", "select light 1-9", "select_light", chars="123456789"),
    Binding("Tab / Shift+Tab", "select the next / previous light", "select_next", keys=("TAB",)),
    Binding(
        "arrows",
        "move the selected light horizontally, relative to the view",
        "move_horizontally",
        keys=("LEFT", "RIGHT", "UP", "DOWN"),
        repeat=True,
    ),
    Binding(
        "PageUp / PageDown",
        "move the selected light up / down",
        "move_vertically",
        keys=("PAGE_UP", "PAGE_DOWN"),
        repeat=True,
    ),
    Binding("+ / -", "scale the selected light's radius (x1.1)", "scale_radius", chars="+=-"),
    Binding("Space", "switch the selected light on / off", "toggle_light", keys=("SPACE",)),
    Binding("N", "new white light at the view target, in the middle of the view", "add_light", chars="n"),
    Binding("Delete / Backspace", "remove the selected light", "remove_light", keys=("DELETE", "BACKSPACE")),
    Binding(
        "Ctrl+Z / Ctrl+Shift+Z",
        "undo / redo the last light or ambient edit (a drag is one step)",
        "undo",
        keys=("Z",),
        ctrl=True,
        repeat=True,
    ),
    Binding("Ctrl+Y", "redo", "redo", keys=("Y",), ctrl=True, repeat=True),
    Binding("T / Shift+T", "finer / coarser tessellation level (leaves auto mode)", "step_tessellation", chars="t"),
    Binding(
        "A",
        "adaptive tessellation on / off: refined only where the lights' pools need it (leaves auto mode; off"
        " shows again the level shown before)",
        "toggle_adaptive",
        chars="a",
    ),
    Binding(
        "W", "wireframe on / off: the triangles' edges over the mesh, in every view", "toggle_wireframe", chars="w"
    ),
    Binding("E", "error heat map on / off: each triangle colored by its error", "error_view", chars="e"),
    Binding(
        "V / Shift+V",
        "next / previous view: vertex lighting, exact per pixel, split (drag the divider), difference",
        "cycle_view",
        chars="v",
    ),
    Binding("F", "frame the scene from the current direction", "frame", chars="f"),
    Binding("R", "return to the startup view", "reset_view", chars="r"),
    Binding("H", "hide / show the panel", "toggle_panel", chars="h"),
    Binding(
        "P",
        "save a screenshot SCENE-YYYYmmdd-HHMMSS.png in the current directory (or the folder set in the panel); "
        "the status line says where",
        "screenshot",
        chars="p",
    ),
    Binding("F1 / ?", "show / hide this table over the scene", "help", chars="?", keys=("F1",)),
    Binding(
        "Esc",
        "close the open popup (color picker, level list) or end the edit in a field; never quits",
        "close_popup",
        keys=("ESCAPE",),
    ),
    Binding(
        "Ctrl+Q / the window's close button",
        "quit; light edits not saved are kept and restored on the next open of the same scene",
        "quit",
        keys=("Q",),
        ctrl=True,
    ),
)


def controls_text(width: int = 100) -> str:
    """The table as plain text (`vertexlight --help` ends with it): one row a line, the action
    wrapped under itself within `width` columns."""
    column = max(len(b.inputs) for b in KEYS) + 2
    lines = []
    for b in KEYS:
        wrapped = textwrap.wrap(b.action, max(20, width - column)) or [""]
        lines.append(b.inputs.ljust(column) + wrapped[0])
        lines.extend(" " * column + rest for rest in wrapped[1:])
    return "\n".join(lines)
