"""Hertz point contact (eqs. 3-4, errata E1-E3 of docs/equations.md) against closed forms
and Johnson's elliptical-contact relations (Contact Mechanics, 1985, sec. 4.2)."""

import numpy as np
import pytest
from scipy.special import ellipe, ellipk

from fixstiff.geometry.surface import curvature_matrix, tangent_basis
from fixstiff.mechanics.hertz import beta, eccentricity, hertz_geometry, radius_ratio

N = np.array([0.0, 0.0, 1.0])


def sphere(r):
    return curvature_matrix([r, r], tangent_basis(N))


def test_beta_is_one_for_circular_contact():
    assert beta(0.0, 1.0) == pytest.approx(1.0, abs=1e-15)
    m, m1 = eccentricity(1.0 + 1e-9)
    assert beta(m, m1) == pytest.approx(1.0, abs=1e-12)


def test_sphere_on_sphere_force_law():
    # F = 4/3 E* sqrt(R) delta^1.5 with 1/R = 1/R1 + 1/R2 (Johnson eq. 4.22)
    E_star, R1, R2, delta = 100e9, 0.01, 0.03, 2e-6
    hz = hertz_geometry(sphere(R1), sphere(R2), N, E_star)
    R = 1 / (1 / R1 + 1 / R2)
    assert hz.c * delta**1.5 == pytest.approx(4 / 3 * E_star * np.sqrt(R) * delta**1.5, rel=1e-14)
    a, b = hz.semi_axes(delta)
    assert a == pytest.approx(np.sqrt(R * delta), rel=1e-14) and b == pytest.approx(a, rel=1e-14)
    F = hz.c * delta**1.5
    assert hz.max_pressure(delta) == pytest.approx(3 * F / (2 * np.pi * a * a), rel=1e-14)


def johnson_ellipse(m: float, b: float, p0: float, E_star: float):
    """Johnson sec. 4.2 for a given ellipse (e^2 = m, minor semi-axis b, peak pressure p0):
    curvatures A = 1/(2R'), B = 1/(2R''), approach delta and load P:
    A = p0 b (K - E) / (E* e^2 a^2), B = p0 b ((a/b)^2 E - K) / (E* e^2 a^2),
    delta = p0 b K / E*, P = 2/3 pi a b p0."""
    K, E = ellipk(m), ellipe(m)
    a = b / np.sqrt(1 - m)
    A = p0 * b * (K - E) / (E_star * m * a**2)
    B = p0 * b * ((a / b) ** 2 * E - K) / (E_star * m * a**2)
    return 1 / (2 * A), 1 / (2 * B), p0 * b * K / E_star, 2 / 3 * np.pi * a * b * p0, a


@pytest.mark.parametrize("m", [0.05, 0.3, 0.6, 0.9, 0.99, 0.999, 0.99999])
def test_against_johnson_elliptical_contact(m):
    E_star, b, p0 = 80e9, 1e-4, 1.2e9
    R1, R2, delta, P, a = johnson_ellipse(m, b, p0, E_star)
    assert R1 > R2
    t = tangent_basis(N)
    L_rel = curvature_matrix([R1, R2], t)  # all curvature on one body, the other flat
    hz = hertz_geometry(L_rel, np.zeros((3, 3)), N, E_star)
    assert hz.m == pytest.approx(m, rel=1e-10)
    assert hz.c * delta**1.5 == pytest.approx(P, rel=1e-10)
    axes = hz.semi_axes(delta)
    assert axes[0] == pytest.approx(a, rel=1e-10) and axes[1] == pytest.approx(b, rel=1e-10)
    assert hz.max_pressure(delta) == pytest.approx(p0, rel=1e-10)
    # the major axis lies along the larger relative radius
    assert abs(hz.directions[0] @ t[0]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("ratio", [1.5, 2.0, 10.0, 49.9, 50.1, 100.0, 1e3, 1e6, 1e10])
def test_eccentricity_solves_eq3(ratio):
    m, m1 = eccentricity(ratio)
    assert m + m1 == pytest.approx(1.0, abs=1e-15)
    assert radius_ratio(m, m1) == pytest.approx(ratio, rel=1e-12)


def test_eccentricity_near_one_keeps_precision():
    # Johnson's asymptote for very elongated ellipses: b/a -> 0 as the ratio grows;
    # m1 = (b/a)^2 must stay positive and monotone far beyond double-precision 1 - m.
    m1s = [eccentricity(r)[1] for r in (1e8, 1e10, 1e12)]
    assert all(x > 0 for x in m1s) and m1s[0] > m1s[1] > m1s[2]
    assert m1s[2] < 1e-12


def test_greenwood_approximation_at_moderate_ratios():
    # b/a ~ (R''/R')^(2/3) (Johnson eq. 4.33, accurate to a few per cent)
    for ratio in (2.0, 5.0, 10.0):
        m, m1 = eccentricity(ratio)
        assert np.sqrt(m1) == pytest.approx(ratio ** (-2 / 3), rel=0.05)


def test_eccentricity_slope_against_differences():
    """The analytic d(radius_ratio)/dm of the Newton solve against central differences
    (step 1e-6 m: truncation ~1e-12, round-off ~1e-10 of the slope)."""
    from fixstiff.mechanics.hertz import _ratio_and_slope

    for m in (0.06, 0.2, 0.5, 0.9, 0.99):
        r, slope = _ratio_and_slope(m)
        assert r == radius_ratio(m, 1.0 - m)
        h = 1e-6 * m
        fd = (radius_ratio(m + h, 1.0 - m - h) - radius_ratio(m - h, 1.0 - m + h)) / (2 * h)
        assert slope == pytest.approx(fd, rel=1e-6)


#: eq. (3)'s evaluation noise, as a multiple of eps times the ratio: radius_ratio at floats
#: around its root scatters by up to ~70 eps near m = 0.05 (the Newton branch's low end,
#: ratios 1.039-1.07), 4-50 eps from m = 0.07 to 0.8; Newton's residual measured at most
#: 69 eps over 6,000 random ratios, 3,000 of them in [1.039, 1.2] (105 eps before the
#: iteration stopped without taking a step that grew)
_EQ3_NOISE = 96


@pytest.mark.parametrize(
    "ratio",
    np.r_[
        np.geomspace(1.0, 49.99, 60),
        np.geomspace(1.0392, 1.2, 40),  # the noisiest stretch, m ~ 0.05-0.2
        1.0392386136131906,  # 105 eps with a step that grew taken (review of contacts4)
        1.04174,
    ],
)
def test_newton_eccentricity_is_the_bracketed_root(ratio):
    """Newton's m agrees with Brent's on the whole bracket [0, 1) within xtol (1e-14)
    plus the resolution of eq. (3) in double precision: |f| at either is up to
    ``_EQ3_NOISE`` eps of the ratio, which moves the root by up to that over f' (and m has
    its own float spacing); roots too near 0 are left to the bracket."""
    from fixstiff.mechanics.hertz import _newton_eccentricity, _ratio_and_slope
    from fixstiff.numerics import bracketed_root
    from fixstiff.tolerances import DEFAULT

    xtol = DEFAULT.eccentricity_xtol
    m_brent = bracketed_root(lambda m: radius_ratio(m, 1.0 - m) - ratio, 0.0, 1.0 - 1e-9, rtol=xtol)
    m = _newton_eccentricity(ratio, xtol)
    if m_brent < 0.1:
        assert m is None or m_brent >= 0.05
    if m is None:
        assert eccentricity(ratio)[0] == m_brent  # the bracket, as before
        return
    assert eccentricity(ratio) == (m, 1.0 - m)
    eps, ulp = np.finfo(float).eps, np.spacing(m)
    _, slope = _ratio_and_slope(m)
    noise = _EQ3_NOISE * eps * ratio
    # each root is within the resolution noise / f' (and a float of m) of the true one
    resolution = noise / slope + ulp
    assert abs(m - m_brent) <= xtol * m_brent + 2 * resolution
    assert abs(radius_ratio(m, 1.0 - m) - ratio) <= noise


def _bisected_root(ratio):
    """eq. (3)'s root by bisection on [0, 1) down to adjacent floats: the reference."""
    lo, hi = 0.0, 1.0 - 1e-12
    while True:
        mid = 0.5 * (lo + hi)
        if mid in (lo, hi):
            return mid
        if radius_ratio(mid, 1.0 - mid) < ratio:
            lo = mid
        else:
            hi = mid


def test_eccentricity_start_is_within_3e_9_of_the_root():
    """Newton's start for eq. (3) (docs/equations.md "A closer start for eq. (3)") over
    the Newton branch's ratios, against bisection: within 3e-9 (the fit's 2.3e-9)."""
    from fixstiff.mechanics.hertz import _eccentricity_start

    rng = np.random.default_rng(41)
    ratios = np.exp(rng.uniform(np.log(1.03), np.log(50.0), 400))
    for r in np.r_[ratios, 1.03, 50.0]:
        ref = _bisected_root(r)
        assert abs(_eccentricity_start(r) - ref) <= 3e-9 * ref


def test_eccentricity_start_fit_is_the_least_squares_fit_of_the_roots():
    """The fit's coefficients are what docs/equations.md says: the degree-10 Chebyshev
    least-squares fit of h(u) = -ln(1 - m)/u at 64 Chebyshev nodes of [ln 1.03, ln 50]."""
    from fixstiff.mechanics.hertz import _START_FIT, _START_U

    lo, hi = _START_U
    x = np.cos(np.pi * (np.arange(64) + 0.5) / 64)
    u = x * (hi - lo) / 2 + (hi + lo) / 2
    h = [-np.log1p(-_bisected_root(np.exp(ui))) / ui for ui in u]
    fit = np.polynomial.chebyshev.chebfit(x, h, 10)
    np.testing.assert_allclose(_START_FIT, fit, rtol=0, atol=1e-12)


def test_newton_from_the_start_takes_two_evaluations(monkeypatch):
    """From within 3e-9 the first step leaves ~1e-17 (quadratic convergence), so the
    second step stops the iteration (below xtol m); at the round-off floor of eq. (3)
    (m ~ 0.07-0.2, where its evaluation is 10-50 eps noisy) the steps after the first are
    noise, and the iteration stops when they no longer shrink: 3-5 evaluations (Hamrock
    and Brewe's start took 4-5 everywhere)."""
    from fixstiff.mechanics import hertz

    calls: list[float] = []
    real = hertz._ratio_and_slope
    monkeypatch.setattr(hertz, "_ratio_and_slope", lambda m: calls.append(m) or real(m))
    counts = []
    for r in np.geomspace(1.05, 49.9, 400):
        calls.clear()
        if hertz._newton_eccentricity(float(r), 1e-14) is not None:
            assert 2 <= len(calls) <= 5, (r, len(calls))
            counts.append(len(calls))
    assert len(counts) > 380 and np.mean(np.array(counts) == 2) >= 0.95


def test_eccentricity_start_of_arrays_is_the_scalar_start_to_the_bit():
    """The batched Newton (SMALL_BATCH entries and more) starts where the scalar does."""
    from fixstiff.mechanics.hertz import _eccentricity_start, _eccentricity_start_many

    rng = np.random.default_rng(42)
    ratios = np.exp(rng.uniform(np.log(1.03), np.log(50.0), 20000))
    ref = [_eccentricity_start(r) for r in ratios.tolist()]
    assert np.array_equal(_eccentricity_start_many(ratios), ref)
