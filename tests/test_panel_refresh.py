"""When the panel is built and when its last image is shown (`app.model.panel_refresh`), headless."""

from __future__ import annotations

import math

import pytest

from app.model.panel_refresh import REFRESH_HZ, PanelRefresh

KEY = ((1280, 720), (1280, 720), False, None, 0)


def built_once(period: float = 0.1, settle_frames: int = 3) -> PanelRefresh:
    """A refresh whose first builds (one per settle frame, at t = 0) are done."""
    refresh = PanelRefresh(period, settle_frames)
    for _ in range(settle_frames):
        assert refresh.must_build(0.0, KEY)
        refresh.built(0.0, KEY, reusable=True)
    return refresh


def test_the_first_frame_builds_and_the_next_ones_reuse_its_image_until_the_period_ends():
    refresh = built_once(period=0.1)
    assert not refresh.must_build(0.05, KEY)
    refresh.reused()
    assert not refresh.must_build(0.0999, KEY)
    assert refresh.must_build(0.1, KEY)


def test_an_input_builds_this_frame_and_the_settle_frames_after_it_then_reuse_resumes():
    refresh = built_once(settle_frames=3)
    refresh.input()
    for k in range(3):
        assert refresh.must_build(0.01 + k * 0.001, KEY), k
        refresh.built(0.01 + k * 0.001, KEY, reusable=True)
    assert not refresh.must_build(0.02, KEY)


def test_a_build_that_is_not_reusable_hover_popup_or_active_widget_means_the_next_frame_builds_too():
    refresh = built_once()
    refresh.built(0.0, KEY, reusable=False)
    assert refresh.must_build(0.001, KEY)
    refresh.built(0.001, KEY, reusable=True)
    assert not refresh.must_build(0.002, KEY)


def test_a_change_of_what_the_image_depends_on_builds_at_once_and_for_the_settle_frames_after_it():
    refresh = built_once(settle_frames=3)
    idle = (*KEY[:2], True, *KEY[3:])
    assert refresh.must_build(0.001, idle) and not refresh.must_build(0.001, KEY)
    resized = ((1000, 600), (1000, 600), False, None, 0)
    for k in range(3):
        assert refresh.must_build(0.01, resized), k
        refresh.built(0.01, resized, reusable=True)
    assert not refresh.must_build(0.02, resized)


def test_a_refresh_is_due_at_the_period_end_only_after_a_frame_showed_the_old_image():
    refresh = built_once(period=0.1)
    assert refresh.due_in(0.05) is None  # the last frame showed a fresh panel: nothing owed
    refresh.reused()
    assert refresh.due_in(0.05) == pytest.approx(0.05)
    assert refresh.due_in(0.5) == 0.0
    refresh.built(0.5, KEY, reusable=True)
    assert refresh.due_in(0.55) is None


def test_the_default_period_is_the_refresh_rate_the_panel_states():
    assert PanelRefresh().period == pytest.approx(1.0 / REFRESH_HZ)


@pytest.mark.parametrize("period", [0.0, -1.0, math.inf, math.nan])
def test_a_period_that_is_not_a_finite_positive_time_is_refused(period):
    with pytest.raises(ValueError, match="period"):
        PanelRefresh(period)


def test_settle_frames_below_one_are_refused():
    with pytest.raises(ValueError, match="settle_frames"):
        PanelRefresh(0.1, 0)
