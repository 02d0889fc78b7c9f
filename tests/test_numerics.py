"""The scipy-free kernels against scipy: elliptic integrals and Brent's method."""

import math

import numpy as np
import pytest
from scipy.special import ellipe, ellipk, ellipkm1

from fixstiff.numerics import bracketed_root, elliptic_ke, elliptic_ke_many, pow_many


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


def test_elliptic_many_is_the_scalar_to_the_bit():
    """elliptic_ke_many takes elliptic_ke's operations and stopping rule per entry (its
    shortcuts -- dropping a c^2 term below 1e-30 s, leaving a fixed point early -- change
    no value), so K and E are the scalar's exactly: m over [0, 1), m1 down to 1e-300, m
    down to the smallest subnormal; and against scipy as the scalar is."""
    rng = np.random.default_rng(31)
    m1_small = np.geomspace(1e-300, 0.5, 500)
    m = np.concatenate(
        [rng.uniform(0, 1, 3000), 1.0 - m1_small, np.geomspace(5e-324, 1e-3, 500), [0.0]]
    )
    m1 = 1.0 - m
    m1[3000:3500] = m1_small
    K, E = elliptic_ke_many(m, m1)
    ref = np.array([elliptic_ke(a, b) for a, b in zip(m, m1)])
    np.testing.assert_array_equal(K, ref[:, 0])
    np.testing.assert_array_equal(E, ref[:, 1])
    generic = slice(0, 3000)
    np.testing.assert_allclose(K[generic], ellipk(m[generic]), rtol=2e-15)
    np.testing.assert_allclose(E[generic], ellipe(m[generic]), rtol=2e-15)
    K2, E2 = elliptic_ke_many(m[:4000].reshape(-1, 4, 1), m1[:4000].reshape(-1, 4, 1))
    assert K2.shape == (1000, 4, 1)
    np.testing.assert_array_equal(E2.reshape(-1), E[:4000])


def test_pow_many_is_pythons_pow():
    """libm's pow, as Python's float ** float (numpy's x ** 2 is x * x, which is not)."""
    x = np.random.default_rng(32).uniform(0.0, 3.0, 20000)
    for y in (2.0, 0.25, 1.5, 0.636, -2.0):
        np.testing.assert_array_equal(pow_many(x, y), [float(v) ** y for v in x])
    assert np.any(x * x != np.array([float(v) ** 2.0 for v in x]))  # why it exists


def test_brent_finds_roots_to_tolerance():
    r = bracketed_root(lambda x: x**3 - 2 * x - 5, 2.0, 3.0, rtol=1e-15)
    assert r == pytest.approx(2.0945514815423265, rel=1e-15)
    r = bracketed_root(lambda s: math.exp(s) - 1e-200, math.log(1e-300), 0.0)
    assert r == pytest.approx(math.log(1e-200), rel=1e-13)
    with pytest.raises(ValueError):
        bracketed_root(np.cos, 0.0, 1.0)


def _fundamental_forms(rng, n):
    """(second, first) pairs as PartMesh._surface_point forms them: first = I + g g^T of a
    height function's gradient g, second = its Hessian over sqrt(1 + |g|^2)."""
    for k in range(n):
        g = rng.normal(size=2) * rng.choice([0.0, 1e-3, 0.1, 1.0])
        first = np.eye(2) + np.outer(g, g)
        h = rng.normal(size=3) * rng.choice([1.0, 100.0, 1e4])
        if k % 5 == 0:  # a nearly flat direction
            h[2] = h[0] * 1e-9
        second = -np.array([[h[0], h[1]], [h[1], h[2]]]) / math.sqrt(1.0 + g @ g)
        yield second, first


def test_generalized_eigh_against_scipy():
    """numpy's Cholesky reduction (LAPACK dsygvd's steps) against scipy.linalg.eigh(a, b):
    eigenvalues to 2e-15 of the largest, eigenvectors (sign included) to 1e-12 where the
    eigenvalues are apart, and v^T b v = I, a v = b v w to round-off."""
    from scipy.linalg import eigh

    from fixstiff.linalg import generalized_eigh

    rng = np.random.default_rng(7)
    for a, b in _fundamental_forms(rng, 3000):
        w, v = generalized_eigh(a, b)
        w0, v0 = eigh(a, b)
        scale = np.abs(w0).max()
        assert np.abs(w - w0).max() <= 2e-15 * scale
        assert np.allclose(v.T @ b @ v, np.eye(2), rtol=0, atol=1e-14)
        assert np.abs(a @ v - b @ v * w).max() <= 1e-14 * scale * np.abs(v).max()
        gap = (w0[1] - w0[0]) / scale
        if gap > 1e-6:
            assert np.abs(v - v0).max() <= 1e-12 / gap


def test_generalized_eigh_of_the_identity_pencil_is_eigh():
    from fixstiff.linalg import generalized_eigh

    a = np.array([[2.0, 1.0], [1.0, 3.0]])
    w, v = generalized_eigh(a, np.eye(2))
    w0, v0 = np.linalg.eigh(a)
    assert np.array_equal(w, w0) and np.array_equal(v, v0)


def test_brent_with_known_end_values_skips_them_and_finds_the_same_root():
    calls = []

    def f(x):
        calls.append(x)
        return x**3 - 2 * x - 5

    r = bracketed_root(f, 2.0, 3.0, rtol=1e-15)
    n = len(calls)
    calls.clear()
    again = bracketed_root(f, 2.0, 3.0, rtol=1e-15, fa=f(2.0), fb=f(3.0))
    assert again == r and len(calls) == n  # two given, two fewer inside
    assert 2.0 not in calls[2:] and 3.0 not in calls[2:]
