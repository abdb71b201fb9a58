"""Point lights and the validation of every number a user can give the lighting."""

from __future__ import annotations

import math
import reprlib
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from itertools import compress, count, repeat
from operator import is_not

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


@dataclass(frozen=True, slots=True)
class PointLight:
    """An omnidirectional point light with linear falloff to zero at `radius`.

    Immutable: edit with `dataclasses.replace`, so a changed light is a new
    object and caches can tell a changed light by equality. Its fields are slots: an engine
    reads thousands of lights a frame, whose objects the frame's large passes evict from the
    caches, and a light then takes one memory fetch where a dictionary took more.
    """

    position: tuple[float, float, float]
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    radius: float = 1.0
    enabled: bool = True
    name: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", finite_vector(self.position, "position"))
        object.__setattr__(self, "color", color_vector(self.color))
        object.__setattr__(self, "radius", positive_finite(self.radius, "radius"))
        if not isinstance(self.enabled, bool):
            raise ValueError(f"enabled: expected true or false, got {self.enabled!r}")


def check_lights(lights: Sequence[PointLight]) -> None:
    """A ValueError naming the first item of `lights` that is not a PointLight, before reading their fields."""
    if all(map(isinstance, lights, repeat(PointLight))):  # one C loop: thousands of lights a frame
        return
    wrong = next(compress(count(), (not isinstance(light, PointLight) for light in lights)))
    raise ValueError(f"lights[{wrong}]: expected a PointLight, got {lights[wrong]!r}")


#: Lights compared as one slice, in C, when looking for those that changed (`other_lights`).
_SLICE = 64


def other_lights(previous: list[PointLight], lights: list[PointLight], hint: int | None = None) -> list[int]:
    """The indices both lists hold whose light may have changed since `previous` (another object, not
    equal): slices of `_SLICE` are compared first, in C (a list's comparison skips the same objects
    without a call), and where they differ, the indices holding another object. The usual frame, one
    light edited, looks at one slice's objects, where a flag per light costs several microseconds; a
    drag's, the light edited last (`hint`) changed again, compares the two slices around it. For the
    engine and for the viewer's marker arrays."""
    if (
        hint is not None
        and hint < len(lights) == len(previous)
        and previous[:hint] == lights[:hint]
        and previous[hint + 1 :] == lights[hint + 1 :]
    ):
        return [hint] if previous[hint] is not lights[hint] else []
    others: list[int] = []
    for start in range(0, min(len(previous), len(lights)), _SLICE):
        before, now = previous[start : start + _SLICE], lights[start : start + _SLICE]
        if before != now:
            others += compress(range(start, start + len(now)), map(is_not, before, now))
    return others
