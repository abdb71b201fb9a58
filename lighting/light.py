"""Point lights and the validation of every number a user can give the lighting."""

from __future__ import annotations

import math
import reprlib
import struct
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import compress, count, repeat
from operator import attrgetter, is_not

import numpy as np

#: Largest color component accepted: far above any display, yet a float32 sum
#: of millions of such lights stays finite.
MAX_COLOR = 1e6


def finite_vector(value: Iterable[float], name: str, size: int = 3) -> tuple[float, ...]:
    """`value` as a tuple of `size` finite floats, or ValueError naming `name`."""
    try:
        items = tuple(map(float, value))
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name}: expected {size} numbers, got {reprlib.repr(value)}") from None
    if len(items) != size:
        raise ValueError(f"{name}: expected {size} numbers, got {len(items)}")
    # a finite sum has finite terms (an inf or a NaN would carry into it); a sum that overflows is checked term by term
    if not math.isfinite(sum(items)) and not all(map(math.isfinite, items)):
        raise ValueError(f"{name}: every component must be finite, got {items}")
    return items


def color_vector(value: Iterable[float], name: str = "color") -> tuple[float, float, float]:
    """A validated color: three finite components in [0, MAX_COLOR] (may exceed 1)."""
    items = finite_vector(value, name)
    if not (min(items) >= 0.0 and max(items) <= MAX_COLOR):
        raise ValueError(f"{name}: every component must lie in [0, {MAX_COLOR:g}], got {items}")
    return items  # type: ignore[return-value]


def positive_finite(value: float, name: str) -> float:
    """`value` as a finite float > 0 (a radius, distance, aspect ratio, edge length...), or ValueError naming `name`."""
    try:
        r = float(value)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"{name}: expected a number, got {reprlib.repr(value)}") from None
    if not (math.isfinite(r) and r > 0):
        raise ValueError(f"{name}: must be finite and > 0, got {r}")
    return r


#: A light's numbers in `PointLight.packed`: its position and color (six float64), then radius and enabled.
_VECTORS = struct.Struct("=6d")
_TAIL = struct.Struct("=2d")
#: Columns of `light_numbers`' rows.
POSITION, COLOR, RADIUS, ENABLED = slice(0, 3), slice(3, 6), 6, 7


def _packed_vectors(position: object, color: object) -> tuple[tuple, tuple, bytes] | None:
    """A light's usual position and color validated at once: (position, color, their 48 bytes) when both
    are tuples of three numbers struct converts (what `float` takes of a number, it takes), the position
    finite, the color finite and within [0, MAX_COLOR]; None for anything else, which the checks of
    each field then take, with their messages."""
    if type(position) is not tuple or type(color) is not tuple or len(position) != 3 or len(color) != 3:
        return None
    try:
        packed = _VECTORS.pack(*position, *color)
    except (struct.error, TypeError, ValueError, OverflowError):
        return None
    p0, p1, p2, c0, c1, c2 = _VECTORS.unpack(packed)
    # a finite sum has finite terms (see `finite_vector`); a color's terms are at most MAX_COLOR
    if not (math.isfinite(p0 + p1 + p2) and math.isfinite(c0 + c1 + c2) and min(c0, c1, c2) >= 0.0):
        return None
    if max(c0, c1, c2) > MAX_COLOR:
        return None
    return (p0, p1, p2), (c0, c1, c2), packed


@dataclass(frozen=True, slots=True)
class PointLight:
    """An omnidirectional point light with linear falloff to zero at `radius`.

    Immutable: edit with `dataclasses.replace`, so a changed light is a new
    object and caches can tell a changed light by equality. Its fields are slots: an engine
    reads thousands of lights a frame, whose objects the frame's large passes evict from the
    caches, and a light then takes one memory fetch where a dictionary took more.

    `packed` holds its numbers as eight native float64 (`light_numbers`' columns), made once with
    the light, so that an engine reads thousands of lights' numbers in one join instead of a pass
    over their fields per number.
    """

    position: tuple[float, float, float]
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    radius: float = 1.0
    enabled: bool = True
    name: str = field(default="", compare=False)
    packed: bytes = field(default=b"", init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        usual = _packed_vectors(self.position, self.color)
        if usual is None:  # another kind of input, or a refused one: each field checked, its error named
            position, color = finite_vector(self.position, "position"), color_vector(self.color)
            usual = position, color, _VECTORS.pack(*position, *color)
        position, color, packed = usual
        radius = self.radius
        if not (type(radius) is float and 0.0 < radius < math.inf):  # the usual radius without a call
            radius = positive_finite(radius, "radius")
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled: expected true or false, got {self.enabled!r}")
        set_field = object.__setattr__
        set_field(self, "position", position)
        set_field(self, "color", color)
        set_field(self, "radius", radius)
        set_field(self, "packed", packed + _TAIL.pack(radius, self.enabled))

    def __eq__(self, other: object) -> bool:
        """Equal fields (the name aside), as a dataclass compares them; False for anything but a
        PointLight, never "not implemented": a list of lights compared with another, the lights on the
        left, never hands the comparison to another object's, which may claim to equal any light."""
        if other.__class__ is not self.__class__:
            return False
        return (self.position, self.color, self.radius, self.enabled) == (
            other.position, other.color, other.radius, other.enabled,
        )  # fmt: skip


def light_numbers(lights: Sequence[PointLight]) -> np.ndarray:
    """(L, 8) float64, read-only: each light's `packed` numbers as a row (columns `POSITION`, `COLOR`,
    `RADIUS`, `ENABLED` 1 or 0), joined in one pass in C (about 30 ns a light, where reading the
    fields of a light took about 250)."""
    return np.frombuffer(b"".join(map(attrgetter("packed"), lights)), np.float64).reshape(-1, 8)


def check_lights(lights: Sequence[PointLight]) -> None:
    """A ValueError naming the first item of `lights` that is not a PointLight, before reading their fields."""
    if all(map(isinstance, lights, repeat(PointLight))):  # one C loop: thousands of lights a frame
        return
    wrong = next(compress(count(), (not isinstance(light, PointLight) for light in lights)))
    raise ValueError(f"lights[{wrong}]: expected a PointLight, got {lights[wrong]!r}")


#: Lights compared as one slice, in C, when looking for those that changed (`other_lights`).
_SLICE = 64


def edited_alone(previous: list[PointLight], lights: list[PointLight], hint: int | None) -> list[int] | None:
    """The indices of a drag's frame whose light changed in value: [hint] or [] when the lists, of one
    length, hold the same lights at every other index; None when there is no hint or another index
    differs. `lights` is the caller's own list: its item `hint` is swapped for the previous one while
    the two lists are compared in one C loop (two slices and their comparisons cost three times as
    long), then put back."""
    if hint is None or not hint < len(lights) == len(previous):
        return None
    light, before = lights[hint], previous[hint]
    lights[hint] = before
    try:
        others_same = previous == lights  # the previous lights on the left: see `PointLight.__eq__`
    finally:
        lights[hint] = light
    if not others_same:
        return None
    if type(light) is PointLight and type(before) is PointLight:
        changed = light.packed != before.packed  # the numbers alone: a tenth of the fields' comparison
    else:
        changed = before != light
    return [hint] if changed else []


def other_lights(previous: list[PointLight], lights: list[PointLight]) -> list[int]:
    """The indices both lists hold whose light may have changed since `previous` (another object, not
    equal): slices of `_SLICE` are compared first, in C (a list's comparison skips the same objects
    without a call), and where they differ, the indices holding another object. The usual frame, one
    light edited, looks at one slice's objects, where a flag per light costs several microseconds (a
    drag's frame is told first by `edited_alone`). For the engine and for the viewer's marker arrays."""
    others: list[int] = []
    for start in range(0, min(len(previous), len(lights)), _SLICE):
        before, now = previous[start : start + _SLICE], lights[start : start + _SLICE]
        if before != now:
            others += compress(range(start, start + len(now)), map(is_not, before, now))
    return others
