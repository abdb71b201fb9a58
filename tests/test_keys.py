"""The key table (`app.model.keys.KEYS`): the README's controls table is the same, and Controls runs every row."""

from __future__ import annotations

import re

import glfw

from app.model.keys import KEYS
from app.ui.controls import Controls
from tests.builders import ROOT


def readme_controls_table() -> list[tuple[str, str]]:
    """The rows (input, action) of the table under the README's "### Controls" heading."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("### Controls\n", 1)[1].split("\n#", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("|")][2:]  # after the header and rule
    return [tuple(cell.strip() for cell in row.strip("|").split("|")) for row in rows]


def test_the_readme_controls_table_lists_the_key_table_in_its_order_and_words():
    assert readme_controls_table() == [(b.inputs, b.action) for b in KEYS]


def test_every_row_with_a_command_has_a_key_or_character_and_controls_runs_that_command():
    for binding in KEYS:
        if binding.command is None:
            assert not binding.chars and not binding.keys, binding
            continue
        assert binding.chars or binding.keys, binding
        assert callable(getattr(Controls, f"_command_{binding.command}")), binding
        assert all(isinstance(getattr(glfw, f"KEY_{name}"), int) for name in binding.keys), binding
        assert binding.chars == binding.chars.lower(), binding


def test_no_key_or_character_is_bound_twice():
    chars = [c for b in KEYS for c in b.chars]
    keys = [k for b in KEYS for k in b.keys]
    assert len(chars) == len(set(chars)) and len(keys) == len(set(keys))
    assert re.fullmatch(r"[a-z0-9+=\-?]+", "".join(chars))
