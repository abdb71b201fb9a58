"""Window coordinates to framebuffer pixels (HiDPI): scale, points and glScissor boxes."""

from __future__ import annotations

import math

import pytest

from app.model.framebuffer import framebuffer_scale, scissor_box, window_to_framebuffer


def test_a_retina_window_has_two_framebuffer_pixels_per_window_unit():
    assert framebuffer_scale((1280, 720), (2560, 1440)) == (2.0, 2.0)


def test_a_fractional_scale_is_kept_per_axis():
    assert framebuffer_scale((800, 600), (1000, 600)) == (1.25, 1.0)


@pytest.mark.parametrize("window, framebuffer", [((0, 0), (0, 0)), ((800, 0), (1600, 0)), ((800, 600), (0, 0))])
def test_a_minimised_window_has_scale_one_not_a_division_by_zero(window, framebuffer):
    assert framebuffer_scale(window, framebuffer) == (1.0, 1.0)


@pytest.mark.parametrize(
    "window, framebuffer, field",
    [
        ((-1, 600), (800, 600), "window_size"),
        ((800, 600), (math.nan, 600), "framebuffer_size"),
        ("big", (1, 1), "window_size"),
    ],
)
def test_a_negative_or_non_finite_size_is_refused_naming_the_argument(window, framebuffer, field):
    with pytest.raises(ValueError, match=field):
        framebuffer_scale(window, framebuffer)


def test_a_window_point_scales_into_framebuffer_pixels_keeping_the_top_left_origin():
    assert window_to_framebuffer(100.5, 20.0, (2.0, 1.5)) == (201.0, 30.0)


def test_a_scissor_box_is_scaled_and_flipped_to_the_bottom_left_origin():
    # a 100 x 50 rectangle 10 from the left and 20 from the top of a 720-pixel-high framebuffer at scale 2
    assert scissor_box((10, 20, 110, 70), (0, 0), (2.0, 2.0), 720) == (20, 720 - 140, 200, 100)


def test_a_scissor_box_is_relative_to_the_display_origin():
    assert scissor_box((110, 70, 210, 120), (100, 50), (1.0, 1.0), 300) == (10, 300 - 70, 100, 50)


def test_scissor_box_values_are_truncated_like_a_c_integer_cast():
    assert scissor_box((10.7, 0.0, 20.9, 5.5), (0, 0), (1.0, 1.0), 100) == (10, 94, 10, 5)


@pytest.mark.parametrize("rect", [(10, 10, 10, 20), (10, 20, 30, 20), (30, 10, 10, 20)])
def test_an_empty_or_inverted_clip_rectangle_has_no_scissor_box(rect):
    assert scissor_box(rect, (0, 0), (2.0, 2.0), 100) is None
