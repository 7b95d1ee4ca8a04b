"""Argument parsing shared by the subcommands."""

import argparse

import numpy as np
import pytest

from needlebath.cli.args import count, grid, number


def test_number_accepts_fractions_and_rejects_nan():
    assert number("1/12") == pytest.approx(1 / 12, rel=1e-15)
    assert number("0.5") == 0.5
    for bad in ("nan", "inf", "abc", "1/0", ""):
        with pytest.raises(argparse.ArgumentTypeError):
            number(bad)


def test_grid_forms():
    np.testing.assert_allclose(grid("0:1:11"), np.linspace(0, 1, 11))
    np.testing.assert_allclose(grid("0.2,0.6,0.9"), [0.2, 0.6, 0.9])
    np.testing.assert_allclose(grid("0.01:100:5:log"), [0.01, 0.1, 1, 10, 100])
    np.testing.assert_allclose(grid("1/12"), [1 / 12])
    for bad in ("0:1", "0:1:x", "0:1:0", "a,b"):
        with pytest.raises(argparse.ArgumentTypeError):
            grid(bad)


def test_count_bounds():
    c = count("collisions")
    assert c("1e6") == 10**6 and c("10**7") == 10**7 and c("1_000") == 1000
    for bad in ("-5", "0", "1.5", "1e13", "nan", "lots"):
        with pytest.raises(argparse.ArgumentTypeError):
            c(bad)
