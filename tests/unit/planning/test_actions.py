"""The planner's actions built from a library (mplib.planning.actions)."""

import dataclasses

import numpy as np
import pytest

from mplib.errors import LibraryError
from mplib.library import read_library
from mplib.planning.actions import clothoid_alpha_max
from mplib.resources import shipped


def test_clothoid_alpha_max_needs_the_librarys_steady_turn_table():
    """A library without /clothoid names what is missing (it was a TypeError on None)."""
    lib = read_library(shipped("library")["paper_car_mu055"])
    alpha = clothoid_alpha_max(lib, np.array([0.002]), np.array([20.0]), 15.0)
    assert alpha.shape == (1,) and 0 < alpha[0] < 0.2  # a gentle lane change [rad]
    with pytest.raises(LibraryError, match="no /clothoid group"):
        clothoid_alpha_max(dataclasses.replace(lib, clothoid=None), 0.002, 20.0, 15.0)
