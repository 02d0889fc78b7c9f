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


def test_svd_is_numpy_linalg_svd_to_the_bit():
    """linalg.svd (numpy's LAPACK gufunc without numpy.linalg's wrapper) against
    numpy.linalg.svd on the shapes analyze uses (6 x k wrenches, k x 6 Jacobians, batched),
    and its LinAlgError where LAPACK fails."""
    from fixstiff.linalg import svd

    rng = np.random.default_rng(7)
    for shape in [(6, 7), (7, 6), (3, 4), (6, 6), (5, 6, 9)]:
        a = rng.normal(size=shape)
        for got, ref in zip(svd(a), np.linalg.svd(a)):
            assert np.array_equal(got, ref)
    with pytest.raises(np.linalg.LinAlgError), np.errstate(invalid="ignore"):
        svd(np.full((6, 7), np.nan))


def test_tilt_springs_without_lines_are_the_formula_to_the_bit():
    from fixstiff.analysis import _tilt_springs
    from fixstiff.geometry import contacts

    cs = contacts.build(HOUSING)
    rng = np.random.default_rng(8)
    for df in (rng.uniform(1e5, 1e8, cs.k), np.r_[np.nan, rng.uniform(1e5, 1e8, cs.k - 1)]):
        ref = np.array(cs.tilt, float, copy=True)
        ref[:, 0] += cs.tilt_lever * df
        assert np.array_equal(_tilt_springs(cs, df), ref, equal_nan=True)
