"""The unloaded analysis in fewer numpy calls (issue 18, goal 3, branch `contacts4`): each
rewritten piece against the array formula it replaced."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fixstiff import load_fixture
from fixstiff.analysis import analyze, hertz_size_ratio
from fixstiff.cli import example_path

HOUSING = load_fixture(example_path("housing_7fixel")).fixture


def _numpy_size_ratio(c, l_c):  # the formula before: a 4-element array's min
    radii = np.abs(np.r_[c.part_radii, c.tip_radii])
    return float(c.semi_axes[0] / min(radii.min(), l_c))


@pytest.mark.parametrize("l_c", [0.001, 0.08, 10.0])
def test_hertz_size_ratio_is_the_array_formula_to_the_bit(l_c):
    an = analyze(dataclasses.replace(HOUSING, loads=()))
    for c in an.contacts:
        assert hertz_size_ratio(c, l_c) == _numpy_size_ratio(c, l_c)
        for radii in ([np.nan, 0.02], [-0.01, np.inf]):  # NaN wins, signs do not count
            odd = dataclasses.replace(c, part_radii=np.array(radii))
            got, ref = hertz_size_ratio(odd, l_c), _numpy_size_ratio(odd, l_c)
            assert got == ref or (np.isnan(got) and np.isnan(ref))
