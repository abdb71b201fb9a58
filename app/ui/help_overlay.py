"""F1 / ?: the controls table (`app.model.keys.KEYS`) over the scene, in the part of the window the
panel leaves free; drawn on the overlay's background list, so it takes no input."""

from __future__ import annotations

from imgui_bundle import imgui

from app.model.keys import KEYS

#: Pixels between the table's box and the window's or panel's edge, and inside the box.
MARGIN = 16.0
PADDING = 10.0
#: The box: dark and nearly opaque, so the text reads over a bright scene.
_BOX = (0.05, 0.05, 0.07, 0.92)
_TITLE = "Controls (F1 or ? hides this)"


def draw_help(left: float, width: float, height: float) -> None:
    """The table in a box from window x `left` to the window's right edge (`width`), rows of
    input and action, the actions wrapped to the box."""
    draw = imgui.get_background_draw_list()
    x0, y0 = left + MARGIN, MARGIN
    x1 = max(x0 + 200.0, width - MARGIN)
    column = max(imgui.calc_text_size(b.inputs).x for b in KEYS) + 2 * PADDING
    wrap = max(60.0, x1 - x0 - column - 2 * PADDING)
    rows = []
    y = y0 + PADDING + imgui.get_text_line_height_with_spacing() * 1.5
    for b in KEYS:
        rows.append((y, b))
        y += imgui.calc_text_size(b.action, False, wrap).y + 4.0
    box = imgui.color_convert_float4_to_u32(_BOX)
    draw.add_rect_filled((x0, y0), (x1, min(height - MARGIN, y + PADDING)), box, 6.0)
    white = imgui.IM_COL32(255, 255, 255, 255)
    grey = imgui.IM_COL32(200, 205, 215, 255)
    font, size = imgui.get_font(), imgui.get_font_size()
    draw.add_text((x0 + PADDING, y0 + PADDING), white, _TITLE)
    for y, b in rows:
        draw.add_text((x0 + PADDING, y), white, b.inputs)
        draw.add_text(font, size, (x0 + PADDING + column, y), grey, b.action, wrap_width=wrap)
