"""When the panel is built again by imgui, and when the image of its last build is shown instead.

Rasterising the panel's widgets and text costs llvmpipe more than the whole scene does, yet
while a light moves only a few numbers in it change. So a frame shows the panel's last image
unless the panel must react: an input event aimed at it (which owes the next `settle_frames`
frames a build, as imgui shows a click's effect a frame or two after it), the last build
engaged with the user (mouse over the panel, a widget active, a popup, tooltip or text field
open: its image is not reusable), a change of what the image depends on (`key`: the window's
sizes, the panel shown, a notice, ...; it too owes `settle_frames` builds, as imgui lays out a
window anew over a frame or two), or its live readouts (frame times, a moving light's fields)
older than the refresh period. After frames that showed an old image, a build is due
at the end of the period (`due_in`) even if nothing else happens, so the last frame before
the viewer waits for events never shows stale values for long. Pure logic: no GL, no imgui.
"""

from __future__ import annotations

import math
from collections.abc import Hashable

#: How often the panel's live readouts are redrawn while everything else stays: readable, as
#: tools' frame counters are (2-15 Hz), and a tenth of the frames at ~100 fps.
REFRESH_HZ = 10


class PanelRefresh:
    """Decides frame by frame whether the panel is built (imgui) or its last image reused."""

    def __init__(self, period: float = 1.0 / REFRESH_HZ, settle_frames: int = 3) -> None:
        if not (math.isfinite(period) and period > 0):
            raise ValueError(f"period: expected a finite time > 0 s, got {period!r}")
        if settle_frames < 1:
            raise ValueError(f"settle_frames: expected at least 1, got {settle_frames!r}")
        self.period = period
        self.settle_frames = settle_frames
        self._owed = 0  # builds owed to recent input
        self._key: Hashable | None = None  # what the last build was for
        self._reusable = False  # whether its image may be shown again
        self._built_at = -math.inf
        self._stale = False  # a frame has shown the image since it was built

    def input(self) -> None:
        """An event aimed at the panel (key, button, wheel, the cursor over it or leaving it):
        it is built on this and the next frames."""
        self._owed = self.settle_frames

    def must_build(self, now: float, key: Hashable) -> bool:
        """Whether this frame builds the panel: input owed, no reusable image for `key`, or the
        readouts at least a period old."""
        return self._owed > 0 or not self._reusable or key != self._key or now - self._built_at >= self.period

    def built(self, now: float, key: Hashable, reusable: bool) -> None:
        """This frame built the panel for `key`; `reusable`: its image was kept and shows no
        hover, active widget, popup or tooltip, so a later frame may show it."""
        self._owed = self.settle_frames - 1 if key != self._key else max(0, self._owed - 1)
        self._key = key
        self._reusable = reusable
        self._built_at = now
        self._stale = False

    def reused(self) -> None:
        """This frame showed the last image."""
        self._stale = True

    def due_in(self, now: float) -> float | None:
        """Seconds until a build is due although nothing happens (0: now), None when the last
        frame drawn showed a fresh panel."""
        if not self._stale:
            return None
        return max(0.0, self._built_at + self.period - now)
