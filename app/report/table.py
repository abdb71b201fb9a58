"""`vertexlight report`, the table: one row per level, footnotes for what was not timed, the verdict."""

from __future__ import annotations

from app.model.scene import RENDER_PATHS
from app.report.measure import FrameTiming, Report


def _ms(value: float) -> str:
    return f"{value:.3f}" if value < 10 else f"{value:.1f}"


def format_table(report: Report) -> str:
    """The report as text: header, one row per level, footnotes, the chosen level."""
    timed, timing = report.timed, report.timing
    frames = (
        f"frames at {timing.size[0]}x{timing.size[1]} on {timing.renderer}"
        if timed
        else f"no GL frame times: {timing.note}"
    )
    lines = [
        f"scene: {report.scene}, {report.lights} lights, error sampled {report.samples}x{report.samples} per triangle",
        f"machine: {report.machine}",
        frames,
        "",
    ]
    header = ["level", "triangles", "vertices", "rms error", "max error", "shade ms"]
    if timed:
        header += [f"{path} ms" for path in RENDER_PATHS] + ["path", "total ms"]
    table = [header]
    chosen, fastest, notes = report.chosen, report.fastest, report.notes
    for row in report.all_rows:
        level = row.level
        cells = [level.label, f"{level.triangles:,}", f"{level.vertices:,}", f"{level.rms:.4g}", f"{level.max:.4g}"]
        cells.append(_ms(level.shade_ms))
        if timed:
            for path in RENDER_PATHS:
                value = row.frame_ms.get(path)
                why = row.not_timed.get(path)
                cells.append(_ms(value) if value is not None else "-" + "*" * (notes.index(why) + 1 if why else 0))
            cells += [row.render_path, "-" if row.run_ms is None else _ms(row.run_ms)]
        marks = [f"<- {name}" for name, marked in (("least run time", fastest), ("coarsest", chosen)) if row is marked]
        if marks:
            cells.append("; ".join(marks) + " under target")
        table.append(cells)
    widths = [max(len(cells[j]) for cells in table if j < len(cells)) for j in range(len(header))]
    for cells in table:
        text = [c.ljust(widths[0]) if j == 0 else c.rjust(widths[j]) for j, c in enumerate(cells[: len(header)])]
        lines.append("  ".join(text + cells[len(header) :]).rstrip())
    lines += [f"{'*' * (k + 1)} {note}" for k, note in enumerate(notes)]
    lines += report.stopped
    if timed:
        lines.append(
            "frame ms: drawing one frame with fresh colors (as while a light moves), glFinish included; "
            "total = shade + frame on the faster path (the viewer's automatic choice)"
        )
        lines.append(_exact_line(timing))
    fastest = report.fastest
    lines.append("")
    if fastest is not None:
        lines.append(
            f"least run time under rms {report.target:g}: {fastest.level.label} ({fastest.level.triangles:,} "
            f"triangles, rms {fastest.level.rms:.4g}), {report.run_ms(fastest):.3f} ms per update"
        )
    lines.append(_verdict(report))
    return "\n".join(lines)


def _exact_line(timing: FrameTiming) -> str:
    """The exact per-pixel view's frame time, beside which every level's total reads."""
    if timing.exact_ms is None:
        return f"exact per-pixel view: not timed ({timing.exact_note})"
    return (
        f"exact per-pixel view (error 0): {_ms(timing.exact_ms)} ms per frame of the authored mesh, "
        "lit on the GPU (no shading on the CPU)"
    )


def _verdict(report: Report) -> str:
    """The chosen level and its cost, in one line."""
    chosen, cost, authored = report.chosen, report.cost(), report.rows[0].level
    if chosen is None:
        lowest = min(report.rows, key=lambda row: row.level.rms).level
        advice = (
            "the finer levels are over the triangle budget"
            if report.over_budget
            else "try smaller --max-edges or more --levels"
        )
        lowest_text = f"lowest: {lowest.label}, rms {lowest.rms:.4g}"
        return f"no level has an rms error under {report.target:g} ({lowest_text}): {advice}"
    if chosen is report.rows[0]:
        return nothing_to_tessellate(report)
    what = "per frame (shade + draw)" if cost.basis == "shade + frame" else "of shading per update (no GL frame times)"
    # more triangles on the same path cannot cost less: a negative difference is timing noise
    noise = cost.extra_ms < 0 and (cost.basis == "shade" or chosen.render_path == report.rows[0].render_path)
    extra = f"no measurable extra time {what}" if noise else f"{cost.extra_ms:+.3f} ms {what}"
    return (
        f"coarsest under rms {report.target:g}: {chosen.level.label} (rms {chosen.level.rms:.4g}), "
        f"{chosen.level.triangles:,} triangles: {cost.triangles_ratio:.3g}x the authored {authored.triangles:,}, "
        + extra
    )


def nothing_to_tessellate(report: Report) -> str:
    """Why no level is finer than the authored mesh: it already meets the target for these lights,
    with the authored row's own figures (what the scan costs as it is)."""
    authored, run_ms = report.rows[0].level, report.run_ms(report.rows[0])
    lights = f"{report.lights} light" + ("" if report.lights == 1 else "s")
    cost = f", {run_ms:.3f} ms per update" if run_ms is not None else ""
    return (
        f"nothing to tessellate: the mesh as authored is already under rms {report.target:g} for these {lights} "
        f"({authored.triangles:,} triangles, {authored.vertices:,} vertices, rms {authored.rms:.4g}, "
        f"max {authored.max:.4g}{cost}); finer levels would only cost more (a lower --target asks for them)"
    )
