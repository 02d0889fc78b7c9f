"""Hertz point-contact geometry: eqs. (3)-(4) of the paper with errata E1-E3 of docs/equations.md.

Given the relative curvature of two bodies at a contact and their materials, this module
finds the eccentricity of the contact ellipse (eq. 3), beta(e) (eq. 4, corrected), the
force law coefficient ``c`` of ``F = c delta^(3/2)``, the semi-axes and their directions,
and the peak pressure.

Elliptic integrals follow scipy's convention: they take the *parameter* ``m = e^2``, and
near ``e -> 1`` (closely matched concave/convex surfaces) the complementary parameter
``m1 = 1 - m`` is carried separately (as ``scipy.special.ellipkm1`` does) so precision is
kept (docs/equations.md, E2).  They are computed by :mod:`fixstiff.numerics` (AGM), not
scipy, to keep start-up fast.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

from fixstiff.errors import ContactError
from fixstiff.geometry.surface import tangent_bases, tangent_basis
from fixstiff.linalg import eigh
from fixstiff.numerics import (
    SMALL_BATCH,
    bracketed_root,
    elliptic_ke,
    elliptic_ke_many,
    pow_many,
)
from fixstiff.tolerances import DEFAULT

# Below this parameter the 0/0 forms (K - E)/m and (E/(1-m) - K)/m use their series.
_SERIES_M = 0.05
# Ratios r1/r2 above this are solved for log(m1) instead of m (e very near 1).
_LARGE_RATIO = 50.0
# Newton's iterations for eq. (3) (from _eccentricity_start: 2 to 1e-14, 3-5 at round-off).
_MAX_NEWTON = 30
# A ratio within 4 eps of 1 is a circular contact (m = 0).
_CIRCULAR = 4 * float(np.finfo(float).eps)
# Newton's start for eq. (3) (docs/equations.md "A closer start for eq. (3)"): Chebyshev
# coefficients of h(u) = -ln(1 - m) / u, u = ln(ratio), over u in [ln 1.03, ln 50] (the
# Newton branch), fitted by least squares to the bisection's roots at 64 Chebyshev nodes;
# m = -expm1(-u h(u)) is then within 2.3e-9 (relative) of the root.
_START_U = (math.log(1.03), math.log(50.0))
_START_FIT = (
    1.308053274432676,
    -0.03126872346927688,
    -0.004622996100732411,
    0.0013466710489933342,
    -6.534549960386787e-05,
    -3.346173318534649e-05,
    7.75582786053722e-06,
    -7.330697639911303e-08,
    -2.870374030002584e-07,
    5.396740785330928e-08,
    2.064751042113921e-09,
)


@lru_cache(maxsize=1)
def _series_coefficients(n: int = 40) -> tuple[np.ndarray, np.ndarray]:
    """Coefficients of (K - E)/m and (E/(1-m) - K)/m as power series in m, times 2/pi.

    K(m) = pi/2 sum a_n m^n and E(m) = pi/2 sum -a_n m^n / (2n - 1), with
    a_n = ((2n)! / (4^n n!^2))^2 (Abramowitz & Stegun 17.3.11-12).
    """
    k = np.arange(n + 2)
    a = np.ones(n + 2)
    for j in range(1, n + 2):
        a[j] = a[j - 1] * ((2 * j - 1) / (2 * j)) ** 2
    e = -a / (2 * k - 1)
    k_minus_e = (a - e)[1:]  # coefficient of m^(j+1), j = 0..
    e_over_1m = np.cumsum(e)  # E/(1-m) = sum_j (sum_{n<=j} e_n) m^j
    d_minus_k = (e_over_1m - a)[1:]
    return k_minus_e[: n + 1], d_minus_k[: n + 1]


def _elliptic_parts(m: float, m1: float) -> tuple[float, float, float]:
    """Return K(m), (K - E)/m and (E/(1-m) - K)/m without cancellation (m1 = 1 - m)."""
    big_k, big_e = elliptic_ke(m, m1)
    if m < _SERIES_M:
        ke, dk = _series_coefficients()
        powers = m ** np.arange(ke.size)
        return big_k, float(np.pi / 2 * ke @ powers), float(np.pi / 2 * dk @ powers)
    return big_k, (big_k - big_e) / m, (big_e / m1 - big_k) / m


def radius_ratio(m: float, m1: float) -> float:
    """Left-hand side of eq. (3): r_rel^1 / r_rel^2 as a function of the parameter m = e^2."""
    _, k_minus_e, d_minus_k = _elliptic_parts(m, m1)
    return d_minus_k / k_minus_e


@lru_cache(maxsize=1)
def _series_ratio() -> float:
    """radius_ratio at ``m = _SERIES_M``: roots below it are left to the bracket."""
    return radius_ratio(_SERIES_M, 1.0 - _SERIES_M)


def _ratio_and_slope(m: float) -> tuple[float, float]:
    """radius_ratio(m) = D / B and its derivative in m, for ``_SERIES_M <= m < 1``
    (docs/equations.md "Eccentricity by Newton's method"): with ``B = (K - E)/m``,
    ``D = (E/m1 - K)/m``, ``dK/dm = (E - m1 K)/(2 m m1)`` and ``dE/dm = (E - K)/(2 m)``
    (Abramowitz & Stegun 17.3.10-11), ``B' = (E/(2 m1) - B)/m`` and
    ``D' = ((E/m1 - K/2)/m1 - D)/m``."""
    m1 = 1.0 - m
    return _ratio_and_slope_of(m, m1, *elliptic_ke(m, m1))


def _ratio_and_slope_of(m: Any, m1: Any, big_k: Any, big_e: Any) -> tuple[Any, Any]:
    """The arithmetic of :func:`_ratio_and_slope` from K and E, for floats or arrays."""
    B = (big_k - big_e) / m
    D = (big_e / m1 - big_k) / m
    dB = (big_e / (2.0 * m1) - B) / m
    dD = ((big_e / m1 - 0.5 * big_k) / m1 - D) / m
    return D / B, (dD * B - D * dB) / (B * B)


def _eccentricity_start(ratio: float) -> float:
    """Newton's first iterate for eq. (3): m = -expm1(-u h(u)), u = ln(ratio), h by
    Clenshaw's recurrence over ``_START_FIT`` (within 2.3e-9 of the root for ratios in
    [1.03, 50]; a start, so any error only costs Newton steps)."""
    return float(_eccentricity_start_of(ratio, math.log, math.expm1))


def _eccentricity_start_many(ratio: np.ndarray) -> np.ndarray:
    """:func:`_eccentricity_start` of an array of ratios: the same operations in the same
    order, numpy's log and expm1 for math's (libm's either way where numpy has no SIMD
    loop of its own for them, as :func:`fixstiff.numerics.pow_many` assumes of pow:
    ``tests/test_hertz.py`` checks the two agree to the bit)."""
    return _eccentricity_start_of(ratio, np.log, np.expm1)


def _eccentricity_start_of(ratio: Any, log: Any, expm1: Any) -> Any:
    """The arithmetic of :func:`_eccentricity_start` for floats (``math``'s log and expm1)
    or arrays (numpy's), as :func:`_beta_of` takes its ``power``."""
    u = log(ratio)
    lo, hi = _START_U
    x = (2.0 * u - (lo + hi)) / (hi - lo)
    b1 = b2 = 0.0
    for c in _START_FIT[:0:-1]:
        b1, b2 = 2.0 * x * b1 - b2 + c, b1
    return -expm1(-u * (x * b1 - b2 + _START_FIT[0]))


def _newton_eccentricity(ratio: float, xtol: float) -> float | None:
    """m = e^2 solving eq. (3) by Newton's method from :func:`_eccentricity_start`
    (docs/equations.md "A closer start for eq. (3)"), for roots at ``m >= _SERIES_M`` as
    Hamrock and Brewe's approximation ``a/b ~ 1.0339 ratio^0.636`` (J. Lubr. Technol.
    105, 1983) decides them; None (the caller brackets instead) for smaller ones, where f is
    too flat for m to be determined to xtol, or should an iterate leave ``[_SERIES_M, 1)``.
    Stops when a step is below ``xtol m``: the step after it would be below
    ``(xtol m)^2 f''/f'``, so m is the root to xtol -- or, without taking it, at a step
    that does not shrink: the iterates then circle between floats a few 1e-15 apart, the
    round-off floor of eq. (3)'s ratio (near m = 0.05-0.15, with ``(K - E)/m``
    cancelling), where no method resolves the root further and a step that grew is
    noise, not progress (docs/equations.md "Eccentricity by Newton's method")."""
    m = 1.0 - (1.0339 * ratio**0.636) ** -2.0
    if m < 2.0 * _SERIES_M or _series_ratio() >= ratio:
        return None
    # Hamrock and Brewe's guess decides the branch, as before; Newton starts closer
    m = _eccentricity_start(ratio)
    last = math.inf
    for _ in range(_MAX_NEWTON):
        r, slope = _ratio_and_slope(m)
        step = (r - ratio) / slope
        if abs(step) >= last:
            return m
        m -= step
        if not _SERIES_M <= m < 1.0:
            return None
        if abs(step) <= xtol * m:
            return m
        last = abs(step)
    return None


def eccentricity(
    ratio: float, *, field: str | None = None, xtol: float = DEFAULT.eccentricity_xtol
) -> tuple[float, float]:
    """Solve eq. (3) for the contact ellipse's eccentricity.

    Parameters
    ----------
    ratio : float
        ``r_rel^1 / r_rel^2 >= 1``, the ratio of the larger to the smaller principal radius
        of relative curvature.

    Returns
    -------
    m, m1 : float
        ``m = e^2`` and ``m1 = 1 - e^2 = (b/a)^2``, each to full relative precision.
    """
    if not np.isfinite(ratio) or ratio < 1.0:
        raise ContactError(
            "the ratio of the principal radii of relative curvature is not a "
            "finite number >= 1 (radii far out of range)",
            field=field,
            value=ratio,
            expected="radii of real bodies",
        )
    if ratio - 1.0 <= _CIRCULAR:
        return 0.0, 1.0
    if ratio < _LARGE_RATIO:
        m_newton = _newton_eccentricity(ratio, xtol)
        if m_newton is not None:
            return m_newton, 1.0 - m_newton
        # bracket: radius_ratio is 1 at m = 0 and grows without bound as m -> 1
        m = bracketed_root(lambda m: radius_ratio(m, 1.0 - m) - ratio, 0.0, 1.0 - 1e-9, rtol=xtol)
        return m, 1.0 - m
    # e -> 1: unknown s = log(m1) keeps b/a precise down to m1 ~ 1e-300
    s = bracketed_root(
        lambda s: np.log(radius_ratio(-np.expm1(s), np.exp(s))) - np.log(ratio),
        np.log(1e-300),
        np.log(0.5),
        rtol=xtol,
    )
    return float(-np.expm1(s)), float(np.exp(s))


def beta(m: float, m1: float) -> float:
    """beta(e) of eq. (4), corrected (docs/equations.md, E1):
    ``pi Phi^(1/4) / (sqrt(2) e K^(3/2))``, ``Phi = (K - E)(E/(1 - e^2) - K)``; beta(0) = 1
    (circular contact)."""
    return float(_beta_of(*_elliptic_parts(m, m1), pow))


def _beta_of(
    big_k: Any, k_minus_e: Any, d_minus_k: Any, power: Any, phi4_over_e: Any = None
) -> Any:
    """The arithmetic of :func:`beta` from K, (K - E)/m, (E/m1 - K)/m; ``power`` is
    Python's ``pow`` for floats, :func:`fixstiff.numerics.pow_many` for arrays (libm's
    pow either way, so the two agree to the bit); ``phi4_over_e``: the first step's
    ``power(k_minus_e * d_minus_k, 0.25)`` when the caller has it."""
    if phi4_over_e is None:  # Phi^(1/4) / e, finite at e = 0
        phi4_over_e = power(k_minus_e * d_minus_k, 0.25)
    return np.pi * phi4_over_e / (np.sqrt(2.0) * power(big_k, 1.5))


def _axes_factor(m: float, m1: float) -> float:
    """``Phi^(1/4) / (sqrt(K) e)`` of Johnson's semi-axis formula (docs/equations.md, E3)."""
    return float(_axes_factor_of(*_elliptic_parts(m, m1), pow))


def _axes_factor_of(
    big_k: Any, k_minus_e: Any, d_minus_k: Any, power: Any, phi4_over_e: Any = None
) -> Any:
    """The arithmetic of :func:`_axes_factor`, for floats or arrays (as :func:`_beta_of`)."""
    if phi4_over_e is None:
        phi4_over_e = power(k_minus_e * d_minus_k, 0.25)
    return phi4_over_e / np.sqrt(big_k)


def _force_coefficient(beta: Any, E_star: Any, r_e: Any) -> Any:
    """c [N/m^1.5] of ``F = c delta^(3/2)``: ``c = 4/3 beta E* sqrt(r_e)`` (eq. 4)."""
    return 4.0 / 3.0 * beta * E_star * np.sqrt(r_e)


def _semi_axes_of(r_e: Any, axes_factor: Any, m1: Any, delta: Any) -> np.ndarray:
    """(a, b) (..., 2) [m] at overlap delta (Johnson ch. 4, docs/equations.md E3):
    ``a = sqrt(2 r_e delta) Phi^(1/4) / (sqrt(K) e)``, ``b = a sqrt(1 - e^2)``."""
    a = np.sqrt(2.0 * r_e * np.asarray(delta, dtype=float)) * axes_factor
    return np.stack([a, a * np.sqrt(m1)], axis=-1)


def _max_pressure_of(c: Any, ab: np.ndarray, delta: Any) -> np.ndarray:
    """p0 [Pa], the peak pressure ``3 F / (2 pi a b)`` with ``F = c delta^1.5``."""
    d = np.asarray(delta, dtype=float)
    return 3.0 * c * d**1.5 / (2.0 * np.pi * ab[..., 0] * ab[..., 1])


@dataclass(frozen=True)
class HertzGeometry:
    """Hertz point contact between a fingertip and the part at one contact.

    Attributes
    ----------
    radii : (2,) float [m]
        Principal radii of relative curvature ``r_rel^1 >= r_rel^2`` (Section III-B).
    directions : (2, 3) float
        Their directions on the tangent plane; the major semi-axis ``a`` lies along
        ``directions[0]``, the minor ``b`` along ``directions[1]``.
    m, m1 : float
        ``e^2`` and ``1 - e^2`` from eq. (3).
    beta : float
        beta(e) of eq. (4).
    E_star : float [Pa]
        Effective modulus, ``1/E* = (1 - nu_A^2)/E_A + (1 - nu_B^2)/E_B``.
    """

    radii: np.ndarray
    directions: np.ndarray
    m: float
    m1: float
    beta: float
    E_star: float

    @cached_property
    def r_e(self) -> float:
        """r_e : float [m] -- equivalent radius ``sqrt(r_rel^1 r_rel^2)`` (eq. 4)."""
        return float(np.sqrt(self.radii[0] * self.radii[1]))

    @property
    def eccentricity(self) -> float:
        """e = sqrt(1 - b^2/a^2) of the contact ellipse."""
        return float(np.sqrt(self.m))

    @cached_property
    def c(self) -> float:
        """c : float [N/m^1.5] -- ``F = c delta^(3/2)``, ``c = 4/3 beta E* sqrt(r_e)`` (eq. 4)."""
        return _force_coefficient(self.beta, self.E_star, self.r_e)

    @cached_property
    def axes_factor(self) -> float:
        """``Phi^(1/4) / (sqrt(K) e)`` of the semi-axes (docs/equations.md, E3)."""
        return _axes_factor(self.m, self.m1)

    def semi_axes(self, delta: np.ndarray) -> np.ndarray:
        """(a, b) : (..., 2) float [m] -- contact semi-axes at overlap delta (Johnson ch. 4):
        ``a = sqrt(2 r_e delta) Phi^(1/4) / (sqrt(K) e)``, ``b = a sqrt(1 - e^2)``."""
        return _semi_axes_of(self.r_e, self.axes_factor, self.m1, delta)

    def max_pressure(self, delta: np.ndarray) -> np.ndarray:
        """p0 : float [Pa] -- peak pressure ``3F / (2 pi a b)`` at overlap delta."""
        return _max_pressure_of(self.c, self.semi_axes(delta), delta)


def contact_ellipses(
    geoms: tuple[HertzGeometry, ...], delta: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Semi-axes (k, 2) [m] and peak pressures (k,) [Pa] of k Hertz contacts at overlaps
    ``delta`` (k,) [m] in one pass: :meth:`HertzGeometry.semi_axes` and
    :meth:`HertzGeometry.max_pressure` of each (Johnson ch. 4, docs/equations.md E3), the
    same elementwise operations on arrays, so the same bits.  A contact without overlap
    (``delta <= 0``) has no pressure: 0, not the formula's 0/0."""
    r_e = np.array([g.r_e for g in geoms], float)
    factor = np.array([g.axes_factor for g in geoms], float)
    m1 = np.array([g.m1 for g in geoms], float)
    c = np.array([g.c for g in geoms], float)
    d = np.asarray(delta, dtype=float)
    ab = _semi_axes_of(r_e, factor, m1, d)
    with np.errstate(invalid="ignore", divide="ignore"):
        p0 = np.where(d > 0.0, _max_pressure_of(c, ab, d), 0.0)
    return ab, p0


def relative_curvature(
    L_A: np.ndarray, L_B: np.ndarray, normal: np.ndarray, *, field: str | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Principal radii and directions of ``L_rel = L_A + L_B`` on the tangent plane.

    Parameters
    ----------
    L_A, L_B : (3, 3) float [1/m]
        Curvature matrices of finger and part at the contact (zero along the normal).
    normal : (3,) float
        The contact normal.

    Returns
    -------
    radii : (2,) float [m]
        ``r_rel^1 >= r_rel^2 > 0``.
    directions : (2, 3) float
        Corresponding unit directions.

    Raises
    ------
    ContactError
        When L_rel is not positive definite: the bodies do not touch at an isolated point
        (flat on flat, a line contact, or a concave surface tighter than the convex one).
    """
    T = tangent_basis(normal)
    L2 = T @ (L_A + L_B) @ T.T
    kappa, vec = np.linalg.eigh(0.5 * (L2 + L2.T))
    scale = max(np.abs(T @ L_A @ T.T).max(), np.abs(T @ L_B @ T.T).max(), 1e-300)
    if kappa[0] <= 1e-12 * scale:
        if abs(kappa[0]) <= 1e-12 * scale:
            what = (
                "the relative curvature vanishes along one direction: a line or area "
                "contact (e.g. a flat pad on a flat face or on a cylinder's axis), "
                "which Hertz point-contact theory does not cover"
            )
        else:
            what = (
                "the relative curvature is not positive definite: a concave surface is "
                "tighter than the convex body pressed into it, so they do not touch at a "
                "single point"
            )
        with np.errstate(divide="ignore"):  # a vanishing curvature is an infinite radius
            radii = 1.0 / kappa
        raise ContactError(
            what,
            field=field,
            value=radii,
            expected="positive radii of relative curvature",
            hint="give the fingertip a finite radius smaller than any concave "
            "part radius, or use a linear/power model for flat pads",
        )
    directions = (T.T @ vec).T
    return 1.0 / kappa, directions


def hertz_geometry(
    L_A: np.ndarray,
    L_B: np.ndarray,
    normal: np.ndarray,
    E_star: float,
    *,
    field: str | None = None,
    xtol: float = DEFAULT.eccentricity_xtol,
) -> HertzGeometry:
    """Hertz contact of finger and part from their curvature matrices and E* (eqs. 3-4);
    ``xtol`` is the relative tolerance of the eccentricity solve (Tolerances)."""
    radii, directions = relative_curvature(L_A, L_B, normal, field=field)
    m, m1 = eccentricity(radii[0] / radii[1], field=field, xtol=xtol)
    return HertzGeometry(
        radii=radii, directions=directions, m=m, m1=m1, beta=beta(m, m1), E_star=float(E_star)
    )


# ----------------------------------------------------------------- many contacts at once


@dataclass(frozen=True)
class HertzMany:
    """Hertz geometry of many contacts at once (:func:`hertz_many`): entry by entry what
    :func:`hertz_geometry` gives, to the bit; where ``ok`` is False the numbers are NaN and
    the caller uses :func:`hertz_geometry` (which answers or raises the ContactError).

    Attributes
    ----------
    radii : (..., 2) float [m]
        Principal radii of relative curvature ``r_rel^1 >= r_rel^2``.
    directions : (..., 2, 3) float
        Their directions (``HertzGeometry.directions``).
    m, m1 : (...) float
        ``e^2`` and ``1 - e^2`` from eq. (3).
    beta : (...) float
        beta(e) of eq. (4).
    axes_factor : (...) float
        ``Phi^(1/4) / (sqrt(K) e)`` of the semi-axes (docs/equations.md, E3).
    r_e : (...) float [m]
        ``sqrt(r_rel^1 r_rel^2)``.
    c : (...) float [N/m^1.5]
        ``F = c delta^(3/2)``, ``c = 4/3 beta E* sqrt(r_e)`` (eq. 4).
    E_star : (...) float [Pa]
        The effective moduli given.
    ok : (...) bool
        True where computed here; False: use :func:`hertz_geometry` for that entry.
    """

    radii: np.ndarray
    directions: np.ndarray
    m: np.ndarray
    m1: np.ndarray
    beta: np.ndarray
    axes_factor: np.ndarray
    r_e: np.ndarray
    c: np.ndarray
    E_star: np.ndarray
    ok: np.ndarray

    def geometry(self, j: int) -> HertzGeometry:
        """Entry ``j`` (of a one-dimensional batch, ``ok``) as a :class:`HertzGeometry`,
        its derived values (``r_e``, ``c``, ``axes_factor``) taken from the batch instead
        of being computed again on first use: each equals the scalar's to the bit."""
        return self.geometries([j])[0]

    def geometries(self, index: Any) -> list[HertzGeometry]:
        """:meth:`geometry` of the entries ``index`` (of a one-dimensional batch, ``ok``),
        the batch's numbers read out once (``tolist``: the same floats as ``float(v[j])``)
        rather than entry by entry."""
        idx = list(index)
        radii, dirs = self.radii[idx], self.directions[idx]  # copies, a row per entry
        m, m1, beta_, E = (v[idx].tolist() for v in (self.m, self.m1, self.beta, self.E_star))
        r_e, c, axes = (v[idx].tolist() for v in (self.r_e, self.c, self.axes_factor))
        out = []
        for n in range(len(idx)):
            g = HertzGeometry(
                radii=radii[n], directions=dirs[n], m=m[n], m1=m1[n], beta=beta_[n], E_star=E[n]
            )
            # the cached_property slots: a frozen dataclass keeps them in its __dict__
            g.__dict__.update(r_e=r_e[n], c=c[n], axes_factor=axes[n])
            out.append(g)
        return out

    def semi_axes(self, delta: np.ndarray) -> np.ndarray:
        """(a, b) : (..., 2) float [m] at overlaps delta (...) [m]: the formula of
        :meth:`HertzGeometry.semi_axes`, entry by entry."""
        return _semi_axes_of(self.r_e, self.axes_factor, self.m1, delta)

    def max_pressure(self, delta: np.ndarray) -> np.ndarray:
        """p0 : (...) float [Pa] at overlaps delta (...) [m], as
        :meth:`HertzGeometry.max_pressure`."""
        return _max_pressure_of(self.c, self.semi_axes(delta), delta)


def _as_batch(value: Any, tail: tuple[int, ...], field: str) -> np.ndarray:
    try:
        v = None if isinstance(value, (str, bytes)) else np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        v = None
    if v is None or v.ndim < len(tail) or v.shape[v.ndim - len(tail) :] != tail:
        raise ContactError(
            "not an array of the expected shape",
            field=field,
            value=value,
            expected=f"an array (..., {', '.join(map(str, tail))}) of floats",
        )
    return v


def _newton_eccentricity_many(ratio: np.ndarray, xtol: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_newton_eccentricity` of k ratios at once, the same operations per entry
    (each stops updating once its step is below ``xtol m``).  Returns m (k,) and whether
    the Newton branch applies and converged there (False where the scalar returns None).
    Fewer than ``SMALL_BATCH`` ratios are solved by the scalar iteration itself."""
    if ratio.size < SMALL_BATCH:
        roots = [_newton_eccentricity(x, xtol) for x in ratio.tolist()]
        ok = np.array([r is not None for r in roots], bool)
        return np.array([0.5 if r is None else r for r in roots]), ok
    m = 1.0 - pow_many(1.0339 * pow_many(ratio, 0.636), -2.0)
    ok = ~(m < 2.0 * _SERIES_M) & ~(_series_ratio() >= ratio)
    idx = np.flatnonzero(ok)
    m = np.full(len(m), 0.5)  # stand-ins, never used
    m[idx] = _eccentricity_start_many(ratio[idx])  # as the scalar starts
    last = np.full(len(m), np.inf)
    for _ in range(_MAX_NEWTON):
        if idx.size == 0:
            break
        mi = m[idx]
        r, slope = _ratio_and_slope_of(mi, 1.0 - mi, *elliptic_ke_many(mi, 1.0 - mi))
        step = (r - ratio[idx]) / slope
        size = np.abs(step)
        grew = size >= last[idx]  # at round-off: the iterate before this step is kept
        mi = np.where(grew, mi, mi - step)
        m[idx] = mi
        left = ~((_SERIES_M <= mi) & (mi < 1.0))
        ok[idx[left]] = False
        done = grew | (size <= xtol * mi)
        last[idx] = size
        idx = idx[~left & ~done]
    ok[idx] = False  # no convergence in _MAX_NEWTON steps
    return m, ok


def hertz_many(
    L_A: np.ndarray,
    L_B: np.ndarray,
    N: np.ndarray,
    E_star: np.ndarray,
    *,
    xtol: float = DEFAULT.eccentricity_xtol,
    bases: np.ndarray | None = None,
) -> HertzMany:
    """:func:`hertz_geometry` of many contacts as arrays (eqs. 3-4): the batched relative
    curvature, Newton's method for eq. (3) from Hamrock and Brewe's guess on all entries
    at once (docs/equations.md "Eccentricity by Newton's method"), the AGM for K and E
    (:func:`fixstiff.numerics.elliptic_ke_many`), beta and the axes factor.

    Parameters
    ----------
    L_A, L_B : (..., 3, 3) float [1/m]
        Curvature matrices of finger and part.
    N : (..., 3) float
        Contact normals.
    E_star : (...) float [Pa]
        Effective moduli.  The leading dimensions broadcast together.
    bases : (..., 2, 3) float or None
        The normals' :func:`fixstiff.geometry.surface.tangent_bases` when the caller has
        them (:attr:`fixstiff.geometry.contacts.ContactSet.tangent`): not computed again.

    Returns
    -------
    HertzMany
        ``ok`` is False (numbers NaN) where the relative curvature is not positive
        definite (``relative_curvature`` raises), where eq. (3) is not solved by Newton's
        method in the scalar code (Hamrock and Brewe's first guess below
        ``m = 2 * 0.05`` or a ratio at most ``radius_ratio(0.05)``, ratios of 50 and
        more, an iterate leaving ``[0.05, 1)``, no convergence: the scalar brackets
        there), and for inputs that are not finite.
        A circular contact (ratio within 4 eps of 1) is ok: m = 0, as the scalar.
    """
    LA = _as_batch(L_A, (3, 3), "L_A")
    LB = _as_batch(L_B, (3, 3), "L_B")
    Nv = _as_batch(N, (3,), "N")
    E = np.asarray(E_star, dtype=float)
    shapes = {LA.shape[:-2], LB.shape[:-2], Nv.shape[:-1], E.shape}
    lead = shapes.pop() if len(shapes) == 1 else np.broadcast_shapes(*shapes)
    LA, LB, Nv, E = (  # broadcast only what needs it (each broadcast_to costs ~4 us)
        (v if v.shape == lead + tail else np.broadcast_to(v, lead + tail)).reshape((-1,) + tail)
        for v, tail in ((LA, (3, 3)), (LB, (3, 3)), (Nv, (3,)), (E, ()))
    )
    finite = (
        np.isfinite(LA).all(axis=(1, 2))
        & np.isfinite(LB).all(axis=(1, 2))
        & np.isfinite(Nv).all(axis=1)
        & np.isfinite(E)
        & (Nv != 0.0).any(axis=1)
    )
    fine = bool(finite.all())
    if not fine:  # stand-ins where an input is bad (their entries are not ok)
        Nv = np.where(finite[:, None], Nv, [0.0, 0.0, 1.0])
        LA = np.where(finite[:, None, None], LA, 0.0)
        LB = np.where(finite[:, None, None], LB, 0.0)
    # relative_curvature, batched
    if bases is None:
        T = tangent_bases(Nv)
    else:  # the rows tangent_bases gives, the stand-in normal's where an input is bad
        T = _as_batch(bases, (2, 3), "bases")
        if T.shape != lead + (2, 3):
            T = np.broadcast_to(T, lead + (2, 3))
        T = T.reshape(-1, 2, 3)
        if not fine:
            T = np.where(finite[:, None, None], T, tangent_bases(Nv))
    Tt = np.swapaxes(T, -1, -2)
    L2 = T @ (LA + LB) @ Tt
    scale = np.maximum(
        np.maximum(np.abs(T @ LA @ Tt).max(axis=(1, 2)), np.abs(T @ LB @ Tt).max(axis=(1, 2))),
        1e-300,
    )
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # numpy.linalg.eigh's LAPACK call without its checks: where it fails (curvatures
        # that overflow) kappa is NaN, the ratio below not finite and the entry not ok
        kappa, vec = eigh(0.5 * (L2 + np.swapaxes(L2, -1, -2)))
        ok = finite & ~(kappa[:, 0] <= 1e-12 * scale)
        radii = 1.0 / kappa
        ratio = np.where(ok, radii[:, 0] / radii[:, 1], 2.0)
        directions = np.swapaxes(Tt @ vec, -1, -2)
        ok &= np.isfinite(ratio) & (ratio >= 1.0)
        # eccentricity: circular, Newton's branch, or left to the scalar
        circular = ok & (ratio - 1.0 <= _CIRCULAR)
        newton = ok & ~circular & (ratio < _LARGE_RATIO)
        m_n, conv = _newton_eccentricity_many(np.where(newton, ratio, 2.0), xtol)
        ok &= circular | (newton & conv)
        m = np.where(circular, 0.0, m_n)
        m = np.where(ok, m, 0.5)  # stand-ins, reset to NaN at the end
        m1 = 1.0 - m
        big_k, big_e = elliptic_ke_many(m, m1)
        k_minus_e = (big_k - big_e) / m  # m = 0: the circular constants below
        d_minus_k = (big_e / m1 - big_k) / m
        # Phi^(1/4) / e once: beta and the axes factor both start from it
        phi4 = pow_many(k_minus_e * d_minus_k, 0.25)
        beta_ = _beta_of(big_k, k_minus_e, d_minus_k, pow_many, phi4)
        axes = _axes_factor_of(big_k, k_minus_e, d_minus_k, pow_many, phi4)
    if circular.any():
        beta_ = np.where(circular, beta(0.0, 1.0), beta_)
        axes = np.where(circular, _axes_factor(0.0, 1.0), axes)
    every = bool(ok.all())
    if not every:
        radii = np.where(ok[:, None], radii, 1.0)  # stand-ins, reset to NaN at the end
    r_e = np.sqrt(radii[:, 0] * radii[:, 1])
    c = _force_coefficient(beta_, E, r_e)

    def out(v: np.ndarray) -> np.ndarray:
        if not every:
            v = np.where(ok.reshape((-1,) + (1,) * (v.ndim - 1)), v, np.nan)
        return v.reshape(lead + v.shape[1:])

    return HertzMany(
        radii=out(radii),
        directions=out(directions),
        m=out(m),
        m1=out(m1),
        beta=out(beta_),
        axes_factor=out(axes),
        r_e=out(r_e),
        c=out(c),
        E_star=E.reshape(lead).copy(),
        ok=ok.reshape(lead),
    )
