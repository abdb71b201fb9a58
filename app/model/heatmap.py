"""Colors of the error heat map: a ramp from cold (no error) to hot (the largest error shown).

The ramp runs dark blue, purple, crimson, orange, pale yellow: each step is both
warmer and brighter (luminance rises all along it), so the order of two colors
reads the same on any screen, in grey and for color-blind eyes.
"""

from __future__ import annotations

import numpy as np

#: The ramp's stops, evenly spaced from 0 (cold) to 1 (hot); linear in between.
STOPS = np.array(
    [
        [0.05, 0.05, 0.30],  # no error: dark blue
        [0.35, 0.10, 0.60],
        [0.80, 0.15, 0.35],
        [0.98, 0.50, 0.10],
        [1.00, 0.95, 0.55],  # the largest: pale yellow
    ],
    dtype=np.float64,
)
#: The difference view (|vertex - exact| per pixel) shows this gap and more HOT: a quarter of full
#: brightness, where vertex lighting is plainly wrong; a fixed scale reads the same in every frame.
DIFFERENCE_TOP = 0.25
COLD = tuple(STOPS[0])
HOT = tuple(STOPS[-1])


def heat_colors(values: np.ndarray, top: float) -> np.ndarray:
    """Float32 colors (a trailing axis of 3) of `values` on the ramp from 0 (COLD) to `top` (HOT).

    Values above `top` are HOT, below 0 (and NaN) COLD; with `top` <= 0 (no error
    anywhere) every value is COLD.
    """
    values = np.asarray(values, dtype=np.float64)
    if not (top > 0):
        t = np.zeros(values.shape)
    else:
        with np.errstate(invalid="ignore", over="ignore"):
            t = np.nan_to_num(values / top, nan=0.0, posinf=1.0, neginf=0.0)
    position = np.clip(t, 0.0, 1.0) * (len(STOPS) - 1)
    index = np.minimum(position.astype(np.int64), len(STOPS) - 2)
    fraction = (position - index)[..., None]
    colors = STOPS[index] * (1.0 - fraction) + STOPS[index + 1] * fraction
    return colors.astype(np.float32)


def heat_top(values: np.ndarray) -> float:
    """The value shown hot: the largest of `values` (0 when there are none)."""
    return float(np.max(values, initial=0.0))
