"""The report's plot read as a user reads it (issue 22): point labels that never overlap, the legend
clear of the curves, ticks in plain units; and the verdict when the authored mesh already meets the
target. Checked on the drawn figure: text boxes, tick labels, the legend's box."""

from __future__ import annotations

import itertools

from app.report.measure import FrameTiming, Report, Row
from app.report.plot import plot_figure
from app.report.table import format_table
from lighting.measuring.tradeoff import Level

#: The bunny's levels as its report measured them: the authored scan and its first subdivisions,
#: two of them a few percent apart in size, error and time ("69,451" and "71,572" overlapped).
BUNNY = [
    (None, 69451, 35231, 0.0131, 0.21, 3.10, 9.2),
    (0.0125, 71572, 36300, 0.0127, 0.205, 3.18, 9.3),
    (0.00625, 80114, 40611, 0.0094, 0.17, 3.5, 10.4),
    (0.003125, 120990, 61054, 0.0061, 0.12, 5.2, 13.9),
    (0.0015625, 301221, 151231, 0.0032, 0.07, 12.4, 29.5),
]


def report(rows=BUNNY, target: float = 0.005) -> Report:
    levels = [
        Row(Level(edge, tris, verts, rms, mx, shade), "arrays", {"immediate": frame * 1.6, "arrays": frame})
        for edge, tris, verts, rms, mx, shade, frame in rows
    ]
    timing = FrameTiming("llvmpipe", size=(1280, 720), exact_ms=21.0)
    return Report("bunny.obj", 3, "test machine", 16, target, levels, timing)


def drawn(figure):
    figure.canvas.draw()
    return figure.canvas.get_renderer()


def test_no_two_point_labels_overlap_even_for_levels_a_few_percent_apart():
    figure = plot_figure(report())
    renderer = drawn(figure)
    (axes,) = figure.axes
    labels = [text for text in axes.texts if text.get_text().replace(",", "").isdigit()]
    assert sorted(text.get_text() for text in labels) == sorted(f"{row[1]:,}" for row in BUNNY)
    boxes = [text.get_window_extent(renderer) for text in labels]
    for a, b in itertools.combinations(range(len(boxes)), 2):
        assert not boxes[a].overlaps(boxes[b]), (labels[a].get_text(), labels[b].get_text())


def test_the_legend_lies_outside_the_axes_so_it_covers_no_curve():
    figure = plot_figure(report())
    renderer = drawn(figure)
    (axes,) = figure.axes
    legends = figure.legends + ([axes.get_legend()] if axes.get_legend() else [])
    assert legends
    for legend in legends:
        assert not legend.get_window_extent(renderer).overlaps(axes.get_window_extent(renderer))


def test_tick_labels_are_plain_numbers_in_milliseconds_and_error():
    figure = plot_figure(report())
    drawn(figure)
    (axes,) = figure.axes
    for axis in (axes.xaxis, axes.yaxis):
        texts = [t.get_text() for t in axis.get_ticklabels(which="both") if t.get_text() and t.get_visible()]
        assert len(texts) >= 2, texts
        for text in texts:
            float(text)  # "9", "20", "0.005": never "$\\mathdefault{3\\times10^{0}}$"


def test_when_the_authored_mesh_meets_the_target_the_verdict_says_why_with_its_figures():
    table = format_table(report(BUNNY[:1], target=0.02))
    verdict = table.splitlines()[-1]
    assert verdict.startswith("nothing to tessellate: the mesh as authored is already under rms 0.02")
    for figure in ("for these 3 lights", "69,451 triangles", "35,231 vertices", "rms 0.0131", "max 0.21", "12.300 ms"):
        assert figure in verdict, (figure, verdict)
    title = plot_figure(report(BUNNY[:1], target=0.02)).axes[0].get_title()
    assert "nothing to tessellate" in title


def test_the_every_level_curves_join_the_uniform_levels_alone_not_the_adaptive_mesh():
    """The adaptive row is a mesh of its own (its star), not a level after the finest uniform one."""
    base = report()
    adaptive = Row(Level(None, 90000, 45000, 0.004, 0.05, 4.0), "arrays", {"immediate": 15.0, "arrays": 10.0})
    figure = plot_figure(Report(*[getattr(base, f) for f in ("scene", "lights", "machine", "samples", "target")],
                                base.rows, base.timing, adaptive=adaptive))  # fmt: skip
    (axes,) = figure.axes
    curves = [line for line in axes.get_lines() if line.get_label().endswith("every level")]
    assert len(curves) == 2
    for line in curves:
        assert len(line.get_xdata()) == len(BUNNY), line.get_label()
        assert 90000 not in line.get_xdata() and 0.004 not in line.get_ydata()
