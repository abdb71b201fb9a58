"""Argument types shared by `vertexlight` and `vertexlight report`: a clear usage error for bad values."""

from __future__ import annotations

import argparse

from lighting.light import positive_finite


def window_size(text: str) -> tuple[int, int]:
    """WIDTHxHEIGHT such as 1280x720, each in 1..16384."""
    try:
        width, height = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1280x720, got {text!r}") from None
    if not (0 < width <= 16384 and 0 < height <= 16384):
        raise argparse.ArgumentTypeError(f"width and height must lie in 1..16384, got {text!r}")
    return width, height


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    try:
        return positive_finite(text, "value")
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}") from None


def positive_floats(text: str) -> list[float]:
    """Finite numbers > 0 separated by commas, such as 2,1,0.5."""
    try:
        return [positive_finite(item, "value") for item in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected finite numbers > 0 separated by commas (such as 2,1,0.5), got {text!r}"
        ) from None
