"""Frame-time statistics: where each frame's time goes (shading, drawing, panel, swap).

`swap` holds the rest of the frame: polling events, the buffer swap and waiting
for the GL driver to finish rasterising what drawing and panel submitted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PHASES = ("shading", "drawing", "panel", "swap")


@dataclass
class FrameCounts:
    """What the mesh holds and what the last lighting update did and left out."""

    triangles: int = 0
    vertices: int = 0
    lights: int = 0
    lights_skipped: int = 0
    vertices_lit: int = 0  # vertex-light pairs the kernel evaluated (only the changed lights)


class FrameStats:
    """The last `history` frames' phase times in seconds, in a ring buffer."""

    def __init__(self, history: int = 240) -> None:
        self._times = np.zeros((history, len(PHASES)), dtype=np.float64)
        self._next = 0
        self.count = 0
        self.counts = FrameCounts()
        self.panel_shown = 0  # frames with the panel: built by imgui, or its image shown
        self.panel_built = 0  # ... of which built

    def record(self, phases: dict[str, float]) -> None:
        """Add one frame: seconds per phase (every name in PHASES)."""
        self._times[self._next] = [phases[name] for name in PHASES]
        self._next = (self._next + 1) % len(self._times)
        self.count += 1

    def last(self, phase: str) -> float:
        """Seconds of `phase` (one of PHASES) in the last recorded frame (0 before any)."""
        return float(self._times[self._next - 1, PHASES.index(phase)]) if self.count else 0.0

    def _recent(self) -> np.ndarray:
        """Recorded rows, oldest first."""
        n = min(self.count, len(self._times))
        return np.roll(self._times, -self._next, axis=0)[-n:] if n else self._times[:0]

    def frame_times(self) -> np.ndarray:
        """Total time of each recorded frame (s), oldest first: the panel's plot."""
        return self._recent().sum(axis=1)

    def plot_top(self) -> tuple[float, bool]:
        """The frame-time plot's upper bound (ms) and whether some frames are above it (drawn clipped).

        1.5x the 95th percentile, not the slowest frame: the first frame (loading the kernels, the
        texture, the window) takes tens of times an ordinary one, and would flatten the plot for
        the next `history` drawn frames, a long while in a viewer that draws only on change.
        """
        times = self.frame_times() * 1e3
        if not len(times):
            return 1.0, False
        top = max(1.0, 1.5 * float(np.percentile(times, 95)))
        return top, bool(times.max() > top)

    def medians(self) -> dict[str, float]:
        """Median seconds per phase and for the whole frame (`frame`); zeros before any frame."""
        rows = self._recent()
        if not len(rows):
            return dict.fromkeys((*PHASES, "frame"), 0.0)
        result = dict(zip(PHASES, np.median(rows, axis=0).tolist(), strict=True))
        result["frame"] = float(np.median(rows.sum(axis=1)))
        return result

    def fps(self) -> float:
        """Frames per second from the median frame time (0 before any frame)."""
        frame = self.medians()["frame"]
        return 1.0 / frame if frame > 0 else 0.0

    def summary(self, render_path: str) -> str:
        """A table for --stats: median, mean and 95th percentile per phase, plus the counts."""
        rows = self._recent()
        frames = (
            f"{self.count} frames" if self.count == len(rows) else f"{self.count} frames (times: the last {len(rows)})"
        )
        lines = [f"{frames}, {render_path} path, {self.fps():.1f} fps (median frame)"]
        if self.panel_shown:
            shown = f"{self.panel_built} of {self.panel_shown} frames shown"
            lines.append(f"panel built on {shown} (its image on the rest)")
        lines.append(f"{'phase':<10}{'median ms':>11}{'mean ms':>10}{'p95 ms':>9}")
        columns = [*(rows[:, k] for k in range(len(PHASES))), rows.sum(axis=1)]
        for name, values in zip((*PHASES, "frame"), columns, strict=True):
            if len(values):
                median, mean, p95 = np.median(values), values.mean(), np.percentile(values, 95)
            else:
                median = mean = p95 = 0.0
            lines.append(f"{name:<10}{median * 1e3:>11.2f}{mean * 1e3:>10.2f}{p95 * 1e3:>9.2f}")
        c = self.counts
        lines.append(
            f"triangles {c.triangles}, vertices {c.vertices}, lights {c.lights} "
            f"(skipped {c.lights_skipped}), vertices lit {c.vertices_lit} (last lighting update)"
        )
        return "\n".join(lines)
