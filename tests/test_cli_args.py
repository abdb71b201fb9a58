"""The argument types the viewer's and the report's command lines share (app.cli_args)."""

import argparse

import pytest

from app.cli_args import positive_float, positive_floats, positive_int, window_size


def test_positive_float_takes_finite_numbers_above_zero_and_refuses_the_rest_with_the_text():
    assert positive_float("0.25") == 0.25
    for bad in ("0", "-1", "nan", "inf", "x"):
        with pytest.raises(argparse.ArgumentTypeError, match=f"finite number > 0, got {bad!r}"):
            positive_float(bad)


def test_positive_floats_splits_on_commas_and_refuses_the_list_when_one_item_is_bad():
    assert positive_floats("2,1,0.5") == [2.0, 1.0, 0.5]
    with pytest.raises(argparse.ArgumentTypeError, match="separated by commas"):
        positive_floats("2,,1")


def test_positive_int_and_window_size_refuse_zero():
    assert positive_int("3") == 3 and window_size("640x480") == (640, 480)
    with pytest.raises(argparse.ArgumentTypeError):
        positive_int("0")
    with pytest.raises(argparse.ArgumentTypeError):
        window_size("0x480")
