"""Fuzzed light rigs: every file ends in a valid Rig (which saves and reloads exactly) or in one RigError
naming the file and the field, or saying why the file itself is not a rig.

Generated JSON values put anywhere in a valid rig, byte mutations of the shipped rig, nesting at
every depth, extreme numbers, files that are not regular files or too large, and the regressions.
"""

from __future__ import annotations

import json
import math
import os
import re
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lighting import MAX_COLOR, PointLight, RigError
from lighting.io import rig
from lighting.io.rig import Rig, load_rig, save_rig
from tests.builders import ROOT
from tests.strategies import FUZZ
from tests.test_fuzz_obj import mutate, mutation

SHIPPED = ROOT / "assets" / "scene_rig.json"

#: What a RigError says after "<path>: ": a field ("lights[2].color[1]: ...") or why the file is no rig.
FIELD = re.compile(r"(rig|version|ambient|lights)(\[\d+\])?(\.(name|position|color|radius|enabled))?(\[\d+\])?: ")
FILE_PROBLEMS = (
    "not valid JSON: ",
    "not UTF-8 text (invalid byte at offset ",
    "JSON nested too deeply to be a rig",
    "duplicate key ",
    "no such file",
    "is a directory, not a rig file",
    "is not a regular file (a device, pipe or socket), not a rig file",
    "cannot be read: ",
)


def light_json(**changes: object) -> dict:
    light = {"name": "a", "position": [0, 1, 2], "color": [1, 0.5, 0], "radius": 3, "enabled": True}
    return {**light, **changes}


def rig_json(*lights: dict, ambient: object = (0.1, 0.1, 0.1)) -> dict:
    return {"version": 1, "ambient": list(ambient) if isinstance(ambient, tuple) else ambient, "lights": list(lights)}


def assert_valid_rig(result: Rig) -> None:
    for light in result.lights:
        assert isinstance(light, PointLight) and isinstance(light.name, str) and isinstance(light.enabled, bool)
        assert all(math.isfinite(v) for v in light.position)
        assert all(0 <= v <= MAX_COLOR for v in light.color)
        assert math.isfinite(light.radius) and light.radius > 0
    assert all(0 <= v <= MAX_COLOR for v in result.ambient)


def outcome(path: Path) -> Rig | RigError:
    """load_rig(path): a valid Rig that saves and reloads exactly, or one short RigError naming the
    file and then a field or a file-level problem; any other exception fails."""
    try:
        result = load_rig(path)
    except RigError as e:
        message = str(e)
        assert "\n" not in message and len(message) < 500, message
        assert message.startswith(f"{path}: "), message
        rest = message[len(f"{path}: ") :]
        assert FIELD.match(rest) or rest.startswith(FILE_PROBLEMS), message
        return e
    assert_valid_rig(result)
    again = path.with_name(path.name + ".saved.json")
    save_rig(again, result)
    reloaded = load_rig(again)
    assert reloaded == result and [li.name for li in reloaded.lights] == [li.name for li in result.lights]
    return result


def write(tmp_path: Path, content: object, name: str = "rig.json") -> Path:
    """`content` as JSON (NaN and Infinity allowed), or as-is when it is already text or bytes."""
    path = tmp_path / name
    if isinstance(content, str):
        content = content.encode("utf-8", "surrogatepass")
    elif not isinstance(content, bytes):
        content = json.dumps(content).encode()
    path.write_bytes(content)
    return path


# --- generated values anywhere in a rig ---------------------------------------------------------

surrogate = st.characters(min_codepoint=0xD800, max_codepoint=0xDFFF)  # valid in JSON ("\\ud800"), not in UTF-8
scalar = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.sampled_from([10**400, -(10**400), 10**308, 2**63, -1, 0, 1, 2]),
    st.floats(),  # nan, inf, -0.0, 5e-324, 1e308
    st.sampled_from([MAX_COLOR, MAX_COLOR * (1 + 1e-15), 1e-300, 1e30, 1e-30]),
    st.text(max_size=20),
    st.lists(surrogate, min_size=1, max_size=3).map("".join),  # st.text would drop them
)
json_value = st.recursive(
    scalar,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
)
vector = st.lists(st.one_of(st.floats(-1e300, 1e300), st.integers(-5, 5), scalar), min_size=0, max_size=4)
LIGHT_KEYS = ["name", "position", "color", "radius", "enabled"]


@st.composite
def fuzzed_rig(draw) -> dict:
    """A valid rig of a few lights, then a few edits: a value replaced, a key dropped or added."""
    lights = [light_json(name=f"l{k}") for k in range(draw(st.integers(0, 3)))]
    data = rig_json(*lights)
    for _ in range(draw(st.integers(1, 3))):
        target = data if not lights or draw(st.booleans()) else draw(st.sampled_from(lights))
        keys = list(target) or ["version"]
        key = draw(st.sampled_from([*keys, *LIGHT_KEYS, "extra"]))
        action = draw(st.sampled_from(["value", "vector", "drop"]))
        if action == "drop":
            target.pop(key, None)
        else:
            target[key] = draw(json_value if action == "value" else vector)
    return data


@settings(FUZZ, max_examples=400)
@given(fuzzed_rig())
def test_fuzzed_rig_values_load_or_fail_naming_the_field(tmp_path_factory, data):
    outcome(write(tmp_path_factory.mktemp("rig"), json.dumps(data)))


@settings(FUZZ, max_examples=300)
@given(st.lists(mutation, min_size=1, max_size=6))
def test_mutated_shipped_rig_loads_or_fails_cleanly(tmp_path_factory, mutations):
    outcome(write(tmp_path_factory.mktemp("rig"), mutate(SHIPPED.read_bytes(), mutations)))


@settings(FUZZ, max_examples=200)
@given(st.binary(max_size=500))
def test_random_bytes_fail_cleanly(tmp_path_factory, data):
    outcome(write(tmp_path_factory.mktemp("rig"), data))


finite = st.floats(allow_nan=False, allow_infinity=False)
valid_light = st.builds(
    PointLight,
    position=st.tuples(finite, finite, finite),
    color=st.tuples(*[st.floats(0, MAX_COLOR)] * 3),
    radius=st.floats(min_value=5e-324, allow_infinity=False),
    enabled=st.booleans(),
    name=st.lists(st.one_of(st.characters(), surrogate), max_size=12).map("".join),  # st.text drops surrogates
)


@settings(FUZZ, max_examples=150)
@given(st.lists(valid_light, max_size=6), st.tuples(*[st.floats(0, MAX_COLOR)] * 3))
def test_every_valid_rig_saves_and_reloads_exactly(tmp_path_factory, lights, ambient):
    path = tmp_path_factory.mktemp("rig") / "rig.json"
    saved = Rig(tuple(lights), ambient)
    save_rig(path, saved)
    assert outcome(path) == saved


# --- nesting, numbers, sizes ---------------------------------------------------------------------


@pytest.mark.parametrize("depth", [2, 50, 900, 990, 1_000, 5_000, 200_000])
@pytest.mark.parametrize("where", ["top", "ambient", "lights", "light", "name", "radius", "object"])
def test_nesting_at_any_depth_is_one_rig_error(tmp_path, depth, where):
    nested = "[" * depth + "]" * depth if where != "object" else '{"a":' * depth + "1" + "}" * depth
    template = {
        "top": "@",
        "ambient": rig_json(ambient="@"),
        "lights": {**rig_json(), "lights": "@"},
        "light": rig_json("@"),
        "name": rig_json(light_json(name="@")),
        "radius": rig_json(light_json(radius="@")),
        "object": rig_json("@"),
    }[where]
    text = json.dumps(template).replace('"@"', nested)
    error = outcome(write(tmp_path, text))
    assert isinstance(error, RigError)
    if depth >= 5_000:
        assert "JSON nested too deeply to be a rig" in str(error)


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("radius", "1e309", "lights[0].radius: must be finite and > 0, got inf"),
        ("radius", "1" + "0" * 400, "lights[0].radius: number too large"),
        ("radius", "9" * 5000, "lights[0].radius: must be finite and > 0, got inf"),  # was "Exceeds the limit"
        ("radius", "-0.0", "lights[0].radius: must be finite and > 0, got -0.0"),
        ("radius", "-1", "lights[0].radius: must be finite and > 0, got -1.0"),
        ("radius", "NaN", "lights[0].radius: must be finite and > 0, got nan"),
        ("color", "[1000000.0000000001, 0, 0]", "lights[0].color: every component must lie in [0, 1e+06]"),
        ("color", "[NaN, 0, 0]", "lights[0].color: every component must be finite"),
        ("color", "[-1e-300, 0, 0]", "lights[0].color: every component must lie in [0, 1e+06]"),
        ("position", "[-Infinity, 0, 0]", "lights[0].position: every component must be finite"),
        ("position", "[0, 0, " + "9" * 400 + "]", "lights[0].position[2]: number too large"),
        ("position", "[0, 0, 0, 0]", "lights[0].position: expected 3 numbers, got 4"),
        ("enabled", "1", "lights[0].enabled: expected true or false, got 1"),
        ("name", "[]", "lights[0].name: expected a string, got an array"),
    ],
)
def test_extreme_values_are_refused_naming_the_field(tmp_path, field, value, message):
    text = json.dumps(rig_json(light_json(**{field: "@"}))).replace('"@"', value)
    error = outcome(write(tmp_path, text))
    assert isinstance(error, RigError) and str(error).startswith(f"{tmp_path / 'rig.json'}: {message}"), error


def test_extreme_but_valid_values_load(tmp_path):
    lights = [
        light_json(position=[1e308, -1e308, 5e-324], color=[MAX_COLOR, 0, 1e-300], radius=5e-324),
        light_json(position=[0, 0, 0], color=[0, 0, 0], radius=1.7976931348623157e308, enabled=False),
    ]
    result = outcome(write(tmp_path, rig_json(*lights, ambient=(MAX_COLOR, 0, 0))))
    assert result.lights[0].radius == 5e-324 and result.lights[1].radius == 1.7976931348623157e308
    assert result.lights[0].position == (1e308, -1e308, 5e-324) and result.ambient == (MAX_COLOR, 0.0, 0.0)


def test_file_over_the_size_limit_is_refused_before_reading(tmp_path):
    path = tmp_path / "huge.json"
    with path.open("wb") as f:  # sparse: only the size counts
        f.truncate(rig.MAX_RIG_BYTES + 1)
    with pytest.raises(RigError, match=r"huge\.json: is 16\.0 MB, over the 16 MB limit for a rig file"):
        load_rig(path)


def test_fifty_thousand_lights_load(tmp_path):
    lights = [light_json(name=f"light {k}", position=[k, -k, 0.5 * k], radius=1 + k) for k in range(50_000)]
    path = write(tmp_path, rig_json(*lights))
    assert path.stat().st_size > 5 * 2**20
    result = load_rig(path)
    assert len(result.lights) == 50_000
    assert result.lights[-1] == PointLight((49_999.0, -49_999.0, 24_999.5), (1.0, 0.5, 0.0), 50_000.0)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="POSIX pipes")  # CI runs Linux: never skipped there
def test_devices_pipes_directories_and_missing_files(tmp_path):
    fifo = tmp_path / "pipe.json"
    os.mkfifo(fifo)  # read the usual way, it would wait for a writer forever
    for path in (fifo, Path("/dev/zero"), tmp_path, tmp_path / "missing.json", tmp_path / "a\0b.json"):
        assert isinstance(outcome(path), RigError)


# --- regressions ---------------------------------------------------------------------------------


def test_lone_surrogate_name_saves_and_reloads(tmp_path):
    """Was UnicodeEncodeError on save: JSON allows "\\ud800", UTF-8 cannot encode it."""
    path = write(tmp_path, rig_json(light_json(name="\ud800 x \udfff")))
    result = outcome(path)
    assert result.lights[0].name == "\ud800 x \udfff"


def test_thousands_of_digits_name_the_field(tmp_path):
    """Was RigError without a field: "Exceeds the limit (4300 digits) ... sys.set_int_max_str_digits()"."""
    text = json.dumps(rig_json(light_json(radius="@"))).replace('"@"', "9" * 5000)
    assert str(outcome(write(tmp_path, text))).endswith("lights[0].radius: must be finite and > 0, got inf")
    text = json.dumps({"version": "@", "ambient": [0, 0, 0], "lights": []}).replace('"@"', "1" * 5000)
    assert "version: this program reads version 1, got inf" in str(outcome(write(tmp_path, text)))


def test_nul_byte_in_a_save_path_is_a_rig_error(tmp_path):
    """Was ValueError (embedded null byte) from os.path.realpath."""
    with pytest.raises(RigError, match="cannot save: embedded null byte"):
        save_rig(tmp_path / "a\0b.json", Rig(()))


def test_long_key_or_value_makes_a_short_message(tmp_path):
    key = "k" * 1_000_000
    for text in (
        json.dumps({**rig_json(), key: 1}),
        json.dumps({"version": "v" * 1_000_000, "ambient": [0, 0, 0], "lights": []}),
        f'{{"{key}": 1, "{key}": 2}}',
    ):
        error = outcome(write(tmp_path, text))
        assert isinstance(error, RigError) and len(str(error)) < 300
    light = light_json(enabled="x" * 1_000_000)  # was a 1 MB message (the validator's repr)
    error = outcome(write(tmp_path, rig_json(light)))
    assert str(error).endswith("lights[0].enabled: expected true or false, got 'xxxxxxxxxxxx...xxxxxxxxxxxxx'")
