"""Light rig files: exact round trip, one clear RigError per malformed file, saves that never lose the old file."""

from __future__ import annotations

import errno
import json
import os
import stat
from pathlib import Path

import pytest

from lighting import PointLight, RigError
from lighting.io.rig import Rig, load_rig, save_rig

RIG = Rig(
    (
        PointLight(position=(-3.25, 0.5, 1e-7), color=(1.0, 0.2, 0.15), radius=4.0, name="red"),
        PointLight(position=(1e6, -2.0, 0.1), color=(0.0, 0.0, 37.5), radius=1e-3, enabled=False, name="bleu é"),
        PointLight(position=(0.0, 3.0, 0.0), color=(1.0, 1.0, 1.0), radius=0.1 + 0.2, name=""),
    ),
    ambient=(0.15, 0.1, 0.3333333333333333),
)

GOOD_LIGHT = {"name": "red", "position": [0, 1, 2], "color": [1, 0, 0], "radius": 3, "enabled": True}


def _rig_json(**light_changes: object) -> dict:
    """A valid rig with two lights; the second one changed (None removes a key)."""
    second = {**GOOD_LIGHT, "name": "blue"}
    for key, value in light_changes.items():
        if value is None:
            del second[key]
        else:
            second[key] = value
    return {"version": 1, "ambient": [0.15, 0.15, 0.15], "lights": [GOOD_LIGHT, second]}


def _names(rig: Rig) -> list[str]:
    return [light.name for light in rig.lights]


def test_save_then_load_gives_the_same_rig(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    save_rig(path, RIG)
    loaded = load_rig(path)
    assert loaded == RIG
    assert _names(loaded) == ["red", "bleu é", ""]  # names do not take part in light equality
    assert loaded.lights[2].radius == 0.1 + 0.2  # floats survive bit for bit
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["version"] == 1
    assert data["ambient"] == [0.15, 0.1, 0.3333333333333333]
    assert data["lights"][1] == {
        "name": "bleu é",
        "position": [1e6, -2.0, 0.1],
        "color": [0.0, 0.0, 37.5],
        "radius": 1e-3,
        "enabled": False,
    }


def test_saving_a_loaded_rig_reproduces_the_file(tmp_path: Path) -> None:
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    save_rig(first, RIG)
    save_rig(second, load_rig(first))
    assert first.read_bytes() == second.read_bytes()


def test_a_rig_without_lights_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    save_rig(path, Rig((), ambient=(0.5, 0.5, 0.5)))
    assert load_rig(path) == Rig((), (0.5, 0.5, 0.5))


def test_hand_written_rig_with_integers_and_a_bom_loads(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    path.write_bytes(b"\xef\xbb\xbf" + json.dumps(_rig_json()).encode())
    rig = load_rig(path)
    assert rig.lights[1] == PointLight(position=(0.0, 1.0, 2.0), color=(1.0, 0.0, 0.0), radius=3.0)
    assert _names(rig) == ["red", "blue"]
    assert rig.ambient == (0.15, 0.15, 0.15)


def test_a_rig_a_person_writes_without_version_name_or_enabled_loads_with_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "mine.json"
    light = {"position": [0, 1, 2], "color": [1, 0.5, 0], "radius": 3}
    lights = [GOOD_LIGHT, light, {**light, "enabled": False}]
    path.write_text(json.dumps({"ambient": [0.1, 0.1, 0.1], "lights": lights}))
    rig = load_rig(path)
    assert _names(rig) == ["red", "light 2", "light 3"]  # a missing name: "light N", N its place from 1
    assert [light.enabled for light in rig.lights] == [True, True, False]
    assert rig.lights[1] == PointLight(position=(0, 1, 2), color=(1, 0.5, 0), radius=3.0, name="light 2")
    save_rig(path, rig)  # saved with every key
    saved = json.loads(path.read_text())
    assert saved["version"] == 1 and all(set(item) == set(GOOD_LIGHT) for item in saved["lights"])


MALFORMED = {
    # name: (file text, expected message after "<path>: ")
    "negative radius": (_rig_json(radius=-1), "lights[1].radius: must be finite and > 0, got -1.0"),
    "zero radius": (_rig_json(radius=0), "lights[1].radius: must be finite and > 0, got 0.0"),
    "radius as string": (_rig_json(radius="2"), "lights[1].radius: expected a number, got a string"),
    "radius as boolean": (_rig_json(radius=True), "lights[1].radius: expected a number, got a boolean"),
    "radius too large": (_rig_json(radius=10**400), "lights[1].radius: number too large"),
    "missing radius": (_rig_json(radius=None), "lights[1]: missing key 'radius'"),
    "unknown key": (_rig_json(radus=2), "lights[1]: unknown key 'radus'"),
    "color null component": (_rig_json(color=[1, None, 0]), "lights[1].color[1]: expected a number, got null"),
    "color two components": (_rig_json(color=[1, 0]), "lights[1].color: expected 3 numbers, got 2"),
    "color negative": (_rig_json(color=[1, -0.5, 0]), "lights[1].color: every component must lie in [0, 1e+06]"),
    "color not array": (_rig_json(color="red"), "lights[1].color: expected an array of 3 numbers, got a string"),
    "position not array": (_rig_json(position={"x": 1}), "lights[1].position: expected an array of 3 numbers"),
    "enabled as string": (_rig_json(enabled="yes"), "lights[1].enabled: expected true or false, got 'yes'"),
    "name as number": (_rig_json(name=5), "lights[1].name: expected a string, got a number"),
    "light not object": ({"version": 1, "ambient": [0, 0, 0], "lights": [[1, 2]]}, "lights[0]: expected a JSON"),
    "lights not array": ({"version": 1, "ambient": [0, 0, 0], "lights": {}}, "lights: expected an array of lights"),
    "missing lights": ({"version": 1, "ambient": [0, 0, 0]}, "rig: missing key 'lights'"),
    "missing ambient": ({"version": 1, "lights": []}, "rig: missing key 'ambient'"),
    "missing position": (_rig_json(position=None), "lights[1]: missing key 'position'"),
    "future version": ({"version": 2, "ambient": [0, 0, 0], "lights": []}, "version: this program reads version 1"),
    "version as boolean": ({"version": True, "ambient": [0, 0, 0], "lights": []}, "version: this program reads"),
    "version as float": ({"version": 1.5, "ambient": [0, 0, 0], "lights": []}, "version: this program reads"),
    "ambient negative": ({"version": 1, "ambient": [0, -1, 0], "lights": []}, "ambient: every component must lie"),
    "ambient too short": ({"version": 1, "ambient": [0.1], "lights": []}, "ambient: expected 3 numbers, got 1"),
    "top level array": ([1, 2, 3], "rig: expected a JSON object, got an array"),
    "top level unknown key": ({"version": 1, "ambient": [0, 0, 0], "lights": [], "x": 1}, "rig: unknown key 'x'"),
}

MALFORMED_TEXT = {
    "NaN color": (
        '{"version": 1, "ambient": [0, 0, 0], "lights": [{"name": "a", "position": [0, 0, 0], '
        '"color": [NaN, 0, 0], "radius": 1, "enabled": true}]}',
        "lights[0].color: every component must be finite",
    ),
    "Infinity position": (
        '{"version": 1, "ambient": [0, 0, 0], "lights": [{"name": "a", "position": [0, -Infinity, 0], '
        '"color": [1, 0, 0], "radius": 1, "enabled": true}]}',
        "lights[0].position: every component must be finite",
    ),
    "overflowing radius": (
        '{"version": 1, "ambient": [0, 0, 0], "lights": [{"name": "a", "position": [0, 0, 0], '
        '"color": [1, 0, 0], "radius": 1e999, "enabled": true}]}',
        "lights[0].radius: must be finite and > 0, got inf",
    ),
    "NaN ambient": ('{"version": 1, "ambient": [0, NaN, 0], "lights": []}', "ambient: every component must be finite"),
    "duplicate key": (
        '{"version": 1, "ambient": [0, 0, 0], "ambient": [1, 1, 1], "lights": []}',
        "duplicate key 'ambient'",
    ),
    "not JSON": ("version = 1\n", "not valid JSON: Expecting value at line 1 column 1"),
    "truncated": ('{"version": 1, "ambient": [0, 0', "not valid JSON"),
    "empty file": ("", "not valid JSON"),
    "nested too deeply": ("[" * 200_000 + "]" * 200_000, "JSON nested too deeply to be a rig"),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_rig_raises_one_rig_error_naming_the_field(tmp_path: Path, case: str) -> None:
    data, message = MALFORMED[case]
    path = tmp_path / "rig.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(RigError) as info:
        load_rig(path)
    assert str(info.value).startswith(f"{path}: {message}")


@pytest.mark.parametrize("case", sorted(MALFORMED_TEXT))
def test_malformed_json_text_raises_one_rig_error(tmp_path: Path, case: str) -> None:
    text, message = MALFORMED_TEXT[case]
    path = tmp_path / "rig.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(RigError) as info:
        load_rig(path)
    assert str(info.value).startswith(f"{path}: {message}")


def test_non_utf8_file_is_refused_with_the_offset(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    path.write_bytes(b'{"version": 1, "name": "caf\xe9"}')
    with pytest.raises(RigError, match=r"rig\.json: not UTF-8 text \(invalid byte at offset 27\)"):
        load_rig(path)


def test_missing_file_and_directory_are_refused(tmp_path: Path) -> None:
    with pytest.raises(RigError, match=r"nothing\.json: no such file"):
        load_rig(tmp_path / "nothing.json")
    with pytest.raises(RigError, match=r": is a directory, not a rig file"):
        load_rig(tmp_path)


def test_rig_error_is_a_value_error() -> None:
    assert issubclass(RigError, ValueError)


def test_rig_validates_what_it_is_given() -> None:
    with pytest.raises(ValueError, match=r"ambient: every component must lie in"):
        Rig((), ambient=(0.1, -0.1, 0.1))
    with pytest.raises(ValueError, match=r"lights\[1\]: expected a PointLight, got dict"):
        Rig((RIG.lights[0], {"radius": 1}))  # type: ignore[arg-type]
    rig = Rig([RIG.lights[0]], ambient=[1, 2, 3])  # type: ignore[arg-type]
    assert rig.lights == (RIG.lights[0],)
    assert rig.ambient == (1.0, 2.0, 3.0)


@pytest.mark.parametrize("failing", ["replace", "fsync"])
def test_failed_save_keeps_the_old_file_and_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, failing: str
) -> None:
    path = tmp_path / "rig.json"
    save_rig(path, Rig(RIG.lights[:1], (0.1, 0.1, 0.1)))
    old = path.read_bytes()

    def disk_full(*args: object) -> None:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, failing, disk_full)
    with pytest.raises(RigError, match=rf"rig\.json: cannot save: {os.strerror(errno.ENOSPC)}"):
        save_rig(path, RIG)
    monkeypatch.undo()
    assert path.read_bytes() == old
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.json"]
    assert load_rig(path) == Rig(RIG.lights[:1], (0.1, 0.1, 0.1))


def test_save_into_a_missing_directory_raises(tmp_path: Path) -> None:
    with pytest.raises(RigError, match=r"cannot save: No such file or directory"):
        save_rig(tmp_path / "absent" / "rig.json", RIG)
    assert list(tmp_path.iterdir()) == []


def test_save_onto_a_directory_raises_and_keeps_it(tmp_path: Path) -> None:
    target = tmp_path / "rig.json"
    target.mkdir()
    (target / "keep").write_text("x")
    with pytest.raises(RigError, match=r"rig\.json: cannot save: "):
        save_rig(target, RIG)
    assert (target / "keep").read_text() == "x"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rig.json"]


def test_save_keeps_the_permissions_of_the_file_it_replaces(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    path.write_text("{}")
    path.chmod(0o640)
    save_rig(path, RIG)
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    fresh = tmp_path / "fresh.json"
    umask = os.umask(0o022)
    os.umask(umask)
    save_rig(fresh, RIG)
    assert stat.S_IMODE(fresh.stat().st_mode) == 0o666 & ~umask  # like any new file, not a private temp file


def test_save_through_a_symlink_writes_the_file_it_points_to(tmp_path: Path) -> None:
    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    save_rig(link, RIG)
    assert link.is_symlink()
    assert load_rig(real) == RIG
