"""`vertexlight report --plot`: log-log rms error against run time per update, one point per level."""

from __future__ import annotations

import math
from itertools import product
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from app.model.png import save_png
from app.model.scene import RENDER_PATHS
from app.report.measure import Report

if TYPE_CHECKING:  # matplotlib is imported when a plot is drawn, not with the report
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


#: Where a point's label may go, in points from the point, tried in this order: the first whose
#: box meets no label placed before and no other point is taken (then the same further out).
_LABEL_OFFSETS = ((6, 4), (6, -12), (-8, 4), (-8, -12), (0, 9), (0, -16), (10, -4), (-12, -4))
#: How many times further out the offsets are tried when every place near the point is taken.
_LABEL_RINGS = 4
#: Minor ticks of a log axis spanning less than a decade (12, 15, 20, 25, 30, 40, ... ms).
_NARROW_SUBS = (1.2, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0)
#: Half the marker's size (points): a label keeps off the other points by that much.
_POINT_POINTS = 4.0


def write_plot(report: Report, out: Path) -> None:
    """`plot_figure` rendered with Agg and written whole or not at all (raises OSError)."""
    figure = plot_figure(report)
    canvas = figure.canvas
    canvas.draw()
    save_png(np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3]), out)


def plot_figure(report: Report) -> Figure:
    """Log-log rms error against run time, points labelled by triangle count (no two labels
    overlapping), the target as a line, the exact per-pixel view's frame time as a vertical line
    (its error is 0); the legend below the axes, clear of the curves; ticks in plain milliseconds
    and plain error values (0.02, not 2x10^-2)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8, 6), dpi=100, layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    points = [(report.run_ms(row), row) for row in report.all_rows]
    shown = [(x, row) for x, row in points if x is not None and x > 0 and row.level.rms > 0]
    hidden = len(points) - len(shown)
    timed, size = report.timed, report.timing.size
    if shown:
        axes.set_xscale("log")
        axes.set_yscale("log")
        axes.margins(0.08)
        uniform = [(x, row) for x, row in shown if row is not report.adaptive]
        axes.plot([x for x, _ in uniform], [row.level.rms for _, row in uniform], color="0.6", zorder=1)
        groups = [(f"drawn {name}", [p for p in shown if p[1].render_path == name]) for name in RENDER_PATHS]
        for (label, group), marker in zip(groups if timed else [("levels", shown)], "os", strict=False):
            if group:
                axes.scatter([x for x, _ in group], [r.level.rms for _, r in group], marker=marker, label=label)
        if any(row is report.adaptive for _, row in shown):
            x = report.run_ms(report.adaptive)
            rms = report.adaptive.level.rms
            axes.scatter([x], [rms], marker="*", s=140, color="tab:purple", label=report.adaptive.level.label, zorder=4)
        for name, style in zip(RENDER_PATHS, (":", "--"), strict=True):  # each path at every level, for comparison
            series = [(r.level.shade_ms + r.frame_ms[name], r.level.rms) for _, r in uniform if r.frame_ms.get(name)]
            if timed and series:
                axes.plot(*zip(*series, strict=True), style, color="0.75", lw=1, label=f"shade + {name}, every level")
        labels = [
            axes.annotate(
                f"{row.level.triangles:,}",
                (x, row.level.rms),
                xytext=_LABEL_OFFSETS[0],
                textcoords="offset points",
                fontsize=8,
            )
            for x, row in shown
        ]
        chosen = report.chosen
        if any(row is chosen for _, row in shown):
            axes.scatter(
                [report.run_ms(chosen)],
                [chosen.level.rms],
                s=160,
                facecolors="none",
                edgecolors="black",
                label=f"coarsest under target: {chosen.level.label}",
                zorder=3,
            )
    exact_ms = report.timing.exact_ms
    if timed and exact_ms is not None and exact_ms > 0:  # error 0 has no place on a log axis: a line at its time
        label = f"exact per-pixel view (error 0): {exact_ms:.3g} ms frame"
        axes.axvline(exact_ms, color="tab:green", linestyle="-.", label=label)
    axes.axhline(report.target, color="tab:red", linestyle="--", label=f"target rms {report.target:g}")
    if timed:
        xlabel = f"run time per update, ms (shade + frame at {size[0]}x{size[1]})"
    else:
        xlabel = "shade time per update, ms (no GL: drawing not measured)"
    axes.set_xlabel(xlabel)
    axes.set_ylabel("rms error (vertex against exact lighting)")
    title = f"{Path(report.scene).name}, {report.lights} lights: error against run time (labels: triangles)"
    if hidden:
        title += f"\n{hidden} level(s) not shown: zero error or no time"
    if report.rows and report.chosen is report.rows[0]:
        title += f"\nthe mesh as authored is already under rms {report.target:g}: nothing to tessellate"
    axes.set_title(title, fontsize=10)
    axes.grid(True, which="both", alpha=0.3)
    if shown:
        _plain_ticks(axes)
    figure.legend(*axes.get_legend_handles_labels(), loc="outside lower center", ncols=2, fontsize=8)
    if shown:
        _place_labels(figure, axes, labels)
    return figure


def _plain_ticks(axes: Axes) -> None:
    """Tick labels as plain numbers on both log axes (9, 10, 20 ms; 0.005, 0.01), the minor ticks
    labelled too where the axis spans less than a few decades (else every decade only)."""
    from matplotlib.ticker import FuncFormatter, LogFormatter, LogLocator

    plain = FuncFormatter(lambda value, _: f"{value:g}")
    for axis, limits in ((axes.xaxis, axes.get_xlim()), (axes.yaxis, axes.get_ylim())):
        if math.log10(max(limits) / min(limits)) < 1:  # within a decade: ticks between 10 and 20 too
            axis.set_minor_locator(LogLocator(subs=_NARROW_SUBS))
        axis.set_major_formatter(plain)
        chooser = LogFormatter(labelOnlyBase=False, minor_thresholds=(2, 0.5))  # which minor ticks get a label
        chooser.set_axis(axis)
        axis.set_minor_formatter(FuncFormatter(lambda value, pos, c=chooser: f"{value:g}" if c(value, pos) else ""))


def _place_labels(figure: Figure, axes: Axes, labels: list) -> None:
    """Move each point's label to the first place near it (`_LABEL_OFFSETS`, then further out)
    where its box meets no label already placed and no other point: labels never overlap."""
    figure.canvas.draw()  # the final layout: boxes in display pixels
    renderer = figure.canvas.get_renderer()
    scale = figure.dpi / 72.0  # display pixels per point
    points = axes.transData.transform([label.xy for label in labels])
    reach = _POINT_POINTS * scale
    placed: list = []
    for k, label in enumerate(labels):
        others = np.delete(points, k, axis=0)
        for ring, (dx, dy) in product(range(1, _LABEL_RINGS + 1), _LABEL_OFFSETS):  # else the last place tried
            label.xyann = (dx * ring, dy * ring)
            box = label.get_window_extent(renderer)
            near = (others[:, 0] > box.x0 - reach) & (others[:, 0] < box.x1 + reach)
            near &= (others[:, 1] > box.y0 - reach) & (others[:, 1] < box.y1 + reach)
            if not near.any() and not any(box.overlaps(other) for other in placed):
                break
        placed.append(box)
