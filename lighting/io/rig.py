"""Light rigs as JSON files: a set of point lights plus the scene ambient.

Format (version 1), unknown keys refused::

    {"version": 1, "ambient": [r, g, b],
     "lights": [{"name": "red", "position": [x, y, z], "color": [r, g, b], "radius": r, "enabled": true}, ...]}

"ambient", "lights" and each light's "position", "color" and "radius" are required; a rig a
person writes may leave out the rest, which take their defaults: "version" 1, "enabled" true,
"name" "light N" (N its place in the list, from 1). Saved rigs carry every key.

Loading checks the JSON types here and the values with the validators of
`lighting.light`, so a rig file accepts exactly what `PointLight` accepts.
Only a regular file of at most MAX_RIG_BYTES is read (a pipe or /dev/zero is
refused before reading); nesting deeper than Python's recursion limit and
integers too long to convert are refused like any malformed value.
Saving is atomic: the previous file survives any failed or interrupted save.
"""

from __future__ import annotations

import json
import reprlib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from ..light import PointLight, color_vector
from .files import read_file, write_atomic

VERSION = 1
#: Largest rig file read (bytes): some hundred thousand lights.
MAX_RIG_BYTES = 16 * 2**20
#: JSON integers with more digits are read as floats (inf): int() refuses 4300 digits and more
#: (640 at the least its limit can be set to).
_INT_DIGITS = 600
_RIG_KEYS = ("version", "ambient", "lights")
_LIGHT_KEYS = ("name", "position", "color", "radius", "enabled")
#: The keys a file may leave out, with their defaults (a light's name comes from its index).
_RIG_DEFAULTS = {"version": VERSION}
_LIGHT_DEFAULTS = {"enabled": True}
_JSON_TYPES = {
    type(None): "null",
    bool: "a boolean",
    int: "a number",
    float: "a number",
    str: "a string",
    list: "an array",
    dict: "an object",
}


class RigError(ValueError):
    """A malformed light-rig file; the message names the file and the field."""


@dataclass(frozen=True)
class Rig:
    """Point lights and the ambient color they are shown with."""

    lights: tuple[PointLight, ...]
    ambient: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        lights = tuple(self.lights)
        for i, light in enumerate(lights):
            if not isinstance(light, PointLight):
                raise ValueError(f"lights[{i}]: expected a PointLight, got {type(light).__name__}")
        object.__setattr__(self, "lights", lights)
        object.__setattr__(self, "ambient", color_vector(self.ambient, "ambient"))


def load_rig(path: str | Path) -> Rig:
    """Read a rig file; any problem raises one RigError naming the file and the field."""
    try:
        return _rig_from_json(_read_json(Path(path)))
    except ValueError as e:  # every check below raises ValueError naming the field
        raise RigError(f"{path}: {e}") from None


def save_rig(path: str | Path, rig: Rig) -> None:
    """Write a rig file atomically: a synced temporary file in the same directory, then a rename.

    On failure (full disk, read-only or missing directory, path is a directory)
    raises RigError, removes the temporary file and leaves the old file as it was.
    Saving through a symlink replaces the file it points to.
    """
    # a lone surrogate in a name (JSON allows "\\udc80") is written as that same escape
    data = _rig_to_json(rig).encode("utf-8", "backslashreplace")
    try:
        write_atomic(path, data)
    except (OSError, ValueError) as e:  # ValueError: a NUL byte in the path
        raise RigError(f"{path}: cannot save: {getattr(e, 'strerror', None) or e}") from None


def _read_json(path: Path) -> object:
    raw = read_file(path, MAX_RIG_BYTES, "a rig file")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise ValueError(f"not UTF-8 text (invalid byte at offset {e.start})") from None
    try:
        # NaN and Infinity literals parse to non-finite floats, which the validators refuse by field
        return json.loads(text, object_pairs_hook=_unique_keys, parse_int=_parse_int)
    except json.JSONDecodeError as e:
        raise ValueError(f"not valid JSON: {e.msg} at line {e.lineno} column {e.colno}") from None
    except RecursionError:
        raise ValueError("JSON nested too deeply to be a rig") from None


def _parse_int(text: str) -> int | float:
    """A JSON integer; past _INT_DIGITS digits a float (inf), far beyond any valid value either way."""
    return int(text) if len(text) <= _INT_DIGITS else float(text)


def _unique_keys(pairs: list[tuple[str, object]]) -> dict[str, object]:
    result: dict[str, object] = {}
    for key, value in pairs:
        if key in result:
            raise ValueError(f"duplicate key {_cut_repr(key)}")
        result[key] = value
    return result


def _rig_from_json(data: object) -> Rig:
    data = _object(data, "rig", _RIG_KEYS, _RIG_DEFAULTS)
    version = data.get("version", VERSION)
    if type(version) is not int or version != VERSION:
        raise ValueError(f"version: this program reads version {VERSION}, got {_cut_repr(version)}")
    ambient = color_vector(_json_numbers(data["ambient"], "ambient"), "ambient")
    lights = data["lights"]
    if not isinstance(lights, list):
        raise ValueError(f"lights: expected an array of lights, got {_json_type(lights)}")
    return Rig(tuple(_light_from_json(item, i) for i, item in enumerate(lights)), ambient)


def _light_from_json(data: object, index: int) -> PointLight:
    field = f"lights[{index}]"
    data = _object(data, field, _LIGHT_KEYS, {**_LIGHT_DEFAULTS, "name": None})
    name = data.get("name", f"light {index + 1}")
    if not isinstance(name, str):
        raise ValueError(f"{field}.name: expected a string, got {_json_type(name)}")
    enabled = data.get("enabled", _LIGHT_DEFAULTS["enabled"])
    if not isinstance(enabled, bool):
        raise ValueError(f"{field}.enabled: expected true or false, got {_cut_repr(enabled)}")
    position = _json_numbers(data["position"], f"{field}.position")
    color = _json_numbers(data["color"], f"{field}.color")
    radius = _json_number(data["radius"], f"{field}.radius")
    try:
        return PointLight(position=position, color=color, radius=radius, enabled=enabled, name=name)
    except ValueError as e:  # the validator's message starts with the light's own field name
        raise ValueError(f"{field}.{e}") from None


def _object(data: object, field: str, keys: tuple[str, ...], optional: Mapping[str, object]) -> dict[str, object]:
    """`data` as a JSON object with `keys` and no other, those of `optional` allowed to be missing."""
    if not isinstance(data, dict):
        raise ValueError(f"{field}: expected a JSON object, got {_json_type(data)}")
    for key in keys:
        if key not in data and key not in optional:
            raise ValueError(f"{field}: missing key {key!r}")
    unknown = [key for key in data if key not in keys]
    if unknown:
        raise ValueError(f"{field}: unknown key {_cut_repr(unknown[0])} (expected {', '.join(keys)})")
    return data


def _json_number(value: object, field: str) -> float:
    """A JSON number as a float (booleans and strings refused; range checks are the validators')."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"{field}: expected a number, got {_json_type(value)}")
    try:
        return float(value)
    except OverflowError:
        raise ValueError(f"{field}: number too large") from None


def _json_numbers(value: object, field: str) -> list[float]:
    """A JSON array of numbers as floats (its length is checked by the validators)."""
    if not isinstance(value, list):
        raise ValueError(f"{field}: expected an array of 3 numbers, got {_json_type(value)}")
    return [_json_number(v, f"{field}[{k}]") for k, v in enumerate(value)]


def _cut_repr(value: object, limit: int = 60) -> str:
    """A value from the file for a message, cut short: a 10 MB key or a deep array makes a short message."""
    text = reprlib.repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _json_type(value: object) -> str:
    return _JSON_TYPES.get(type(value), type(value).__name__)


def _rig_to_json(rig: Rig) -> str:
    """One light per line, floats in shortest round-trip form: readable, diffable, exact."""
    lights = [
        json.dumps(
            {
                "name": light.name,
                "position": list(light.position),
                "color": list(light.color),
                "radius": light.radius,
                "enabled": light.enabled,
            },
            ensure_ascii=False,
            allow_nan=False,
        )
        for light in rig.lights
    ]
    lights_text = "[\n    " + ",\n    ".join(lights) + "\n  ]" if lights else "[]"
    header = f'{{\n  "version": {VERSION},\n  "ambient": {json.dumps(list(rig.ambient))},\n'
    return f'{header}  "lights": {lights_text}\n}}\n'
