"""`vertexlight report --plot`: log-log rms error against run time per update, one point per level."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from app.model.png import save_png
from app.model.scene import RENDER_PATHS
from app.report.measure import Report


def write_plot(report: Report, out: Path) -> None:
    """Log-log rms error against run time, points labelled by triangle count, the target as a
    line, the exact per-pixel view's frame time as a vertical line (its error is 0); rendered with
    Agg and written whole or not at all (raises OSError)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=(8, 5.5), dpi=100)
    canvas = FigureCanvasAgg(figure)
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
            series = [(r.level.shade_ms + r.frame_ms[name], r.level.rms) for _, r in shown if r.frame_ms.get(name)]
            if timed and series:
                axes.plot(*zip(*series, strict=True), style, color="0.75", lw=1, label=f"shade + {name}, every level")
        for x, row in shown:
            axes.annotate(
                f"{row.level.triangles:,}", (x, row.level.rms), textcoords="offset points", xytext=(6, 4), fontsize=8
            )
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
    axes.set_title(title, fontsize=10)
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    figure.tight_layout()
    canvas.draw()
    save_png(np.ascontiguousarray(np.asarray(canvas.buffer_rgba())[..., :3]), out)
