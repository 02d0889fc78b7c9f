"""The scipy-free kernels against scipy: elliptic integrals and Brent's method."""

import math

import numpy as np
import pytest
from scipy.special import ellipe, ellipk, ellipkm1

from fixstiff.numerics import bracketed_root, elliptic_ke


@pytest.mark.parametrize("m", [0.0, 1e-12, 1e-6, 0.01, 0.3, 0.5, 0.9, 0.999])
def test_elliptic_against_scipy(m):
    K, E = elliptic_ke(m, 1.0 - m)
    assert K == pytest.approx(ellipk(m), rel=2e-15)
    assert E == pytest.approx(ellipe(m), rel=2e-15)


@pytest.mark.parametrize("m1", [1e-6, 1e-12, 1e-50, 1e-300])
def test_elliptic_near_one_keeps_precision(m1):
    K, E = elliptic_ke(1.0 - m1, m1)
    assert K == pytest.approx(ellipkm1(m1), rel=1e-14)
    if m1 >= 1e-12:
        assert E == pytest.approx(ellipe(1.0 - m1), rel=1e-13)
    else:  # E(m) -> 1 + m1/2 (ln(4/sqrt(m1)) - 1/2) as m1 -> 0 (A&S 17.3.36)
        assert E == pytest.approx(1 + m1 / 2 * (math.log(4 / math.sqrt(m1)) - 0.5), rel=1e-13)


def test_brent_finds_roots_to_tolerance():
    r = bracketed_root(lambda x: x**3 - 2 * x - 5, 2.0, 3.0, rtol=1e-15)
    assert r == pytest.approx(2.0945514815423265, rel=1e-15)
    r = bracketed_root(lambda s: math.exp(s) - 1e-200, math.log(1e-300), 0.0)
    assert r == pytest.approx(math.log(1e-200), rel=1e-13)
    with pytest.raises(ValueError):
        bracketed_root(np.cos, 0.0, 1.0)
