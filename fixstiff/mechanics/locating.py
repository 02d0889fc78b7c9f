"""Locating accuracy of the locators (Asada and By, 1985; docs/equations.md, "Locating
accuracy").

A locator i that stands proud of its nominal position by ``d_i`` along the part's inward
normal N_i moves the part until the contact closes again: with the overlap gradient
``grad delta_i`` of eq. (8), ``d_i + grad delta_i . q = 0``.  The *locating Jacobian*
``J = -G`` (rows ``(N_i, p_i x N_i)``, the locators' unit normal wrenches, over the
analysed DOF) gives

    J q = d,        q = J^+ d

exactly for a 3-2-1 layout (J square) and in least squares for a redundant one.  The part
is located deterministically when J has full column rank (6, planar 3); its null space is
the motion the locators leave free.  Over a box of locator tolerances ``|d_i| <= t_i`` the
worst twist component is ``sum_i |J^+_ji| t_i``; the worst point error over the part
``max_x max_d |v + omega x (x - origin)|`` is attained at a vertex of the box (the norm is
convex in d), so the vertices are enumerated.  For independent errors of standard
deviation sigma_i the twist covariance is ``C = J^+ diag(sigma^2) J^+T``.

Pure numpy; everything is SI (m, rad).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from fixstiff.linalg import length_scaling, svd
from fixstiff.mechanics.deflection import (
    describe_motion,
    full_twist,
    max_displacement,
    point_displacements,
    point_features,
)
from fixstiff.tolerances import DEFAULT, Tolerances

#: Largest number of locators whose 2^(k-1) tolerance-box vertices are enumerated for the
#: exact worst point error (32768 twists); beyond it the triangle-inequality bound is given.
MAX_ENUMERATED = 16

Distribution = Literal["uniform", "normal"]
#: sigma / t: a uniform error on [-t, t] has sigma = t / sqrt(3); a normal one is taken to
#: have t = 3 sigma (99.7 % inside the tolerance).
SIGMA_PER_TOLERANCE = {"uniform": 1.0 / np.sqrt(3.0), "normal": 1.0 / 3.0}


@dataclass(frozen=True)
class Locating:
    """Locating accuracy of a fixture's locators.

    Attributes
    ----------
    names : tuple of str
        The locators, in fixel order.
    jacobian : (k, n) float [1, m]
        Locating Jacobian J: rows ``(N_i, p_i x N_i)`` over the analysed DOF.
    singular_values : (min(k, n),) float
        Of the scaled Jacobian ``J diag(I, I/l_c)`` (dimensionless), descending.
    rank : int
        Number of singular values above ``Tolerances.locating_rank`` times the largest.
    deterministic : bool
        ``rank == n``: the locators fix every DOF (Asada and By).
    unconstrained : tuple of str
        The motions the locators leave free, in words (empty when deterministic).
    tolerances : (k,) float [m]
        Locator tolerances t_i (NaN where none is given).
    distribution : str
        Of the independent locator errors for the RMS: ``uniform`` on [-t_i, t_i] or
        ``normal`` with ``t_i = 3 sigma_i``.
    sensitivity : (n, k) float [1, 1/m] or None
        ``J^+``: the part's twist per unit locator error; None when not deterministic.
    worst_twist : (n,) float [m, rad] or None
        Largest ``|q_j|`` of each DOF over the tolerance box; None when not deterministic
        or a tolerance is missing.
    worst_point_error : float [m] or None
        Largest point displacement over the part's points and the tolerance box.
    worst_point : (3,) float [m] or None
        Where it occurs (body frame).
    worst_exact : bool
        ``worst_point_error`` is the exact maximum (the box's vertices were enumerated,
        k <= :data:`MAX_ENUMERATED`); False: an upper bound
        ``max_x sum_i t_i |B_x J^+ e_i|``.
    covariance : (n, n) float [m^2, m, rad^2] or None
        Twist covariance ``J^+ diag(sigma^2) J^+T``.
    rms_point_error : float [m] or None
        Largest RMS point displacement over the part's points:
        ``max_x sqrt(trace Cov(u_x))``.
    rms_point : (3,) float [m] or None
        Where it occurs (body frame).
    """

    names: tuple[str, ...]
    jacobian: np.ndarray
    singular_values: np.ndarray
    rank: int
    deterministic: bool
    unconstrained: tuple[str, ...]
    tolerances: np.ndarray
    distribution: str
    sensitivity: np.ndarray | None = None
    worst_twist: np.ndarray | None = None
    worst_point_error: float | None = None
    worst_point: np.ndarray | None = None
    worst_exact: bool = True
    covariance: np.ndarray | None = None
    rms_point_error: float | None = None
    rms_point: np.ndarray | None = None

    @property
    def missing_tolerances(self) -> tuple[str, ...]:
        """Locators without a tolerance."""
        return tuple(n for n, t in zip(self.names, self.tolerances) if np.isnan(t))


def jacobian_from_gradients(grad: np.ndarray) -> np.ndarray:
    """The locating Jacobian J (k, n) [1, m] from overlap gradients (k, n) (eq. 8):
    ``J = -grad delta``, the locators' unit normal wrenches."""
    return -np.asarray(grad, float)


def locate(
    grad: np.ndarray,
    names: tuple[str, ...] | list[str],
    tolerances: np.ndarray,
    points: np.ndarray,
    origin: np.ndarray,
    *,
    planar: bool,
    l_c: float,
    distribution: Distribution = "uniform",
    tol: Tolerances = DEFAULT,
) -> Locating:
    """Locating accuracy of the locators whose overlap gradients are ``grad``.

    Parameters
    ----------
    grad : (k, n) float [1, m]
        Overlap gradients (eq. 8) of the locators only, over the analysed DOF.
    names : sequence of str
        The locators' names.
    tolerances : (k,) float [m]
        Tolerance t_i of each locator along its normal (NaN: none given).
    points : (M, 3) float [m]
        Points of the part (body frame) over which the point error is taken.
    origin : (3,) float [m]
        Body origin (twists are about it).
    planar : bool
    l_c : float [m]
        Characteristic length: rotations are weighed by it in the rank test.
    distribution : ``"uniform"`` or ``"normal"``
        Of the independent locator errors for the RMS (``t = 3 sigma`` for normal).
    tol : Tolerances
        ``locating_rank`` is the relative singular-value threshold.

    Returns
    -------
    Locating
    """
    J = jacobian_from_gradients(grad)
    k, n = J.shape
    t = np.asarray(tolerances, float).reshape(k)
    origin = np.asarray(origin, float)
    points = np.asarray(points, float)
    length = length_scaling(planar, l_c)
    # dimensionless columns (the moments p x N over l_c) so that the threshold is relative
    U, s, Vt = svd(J * length[None, :])  # numpy.linalg.svd(full_matrices=True)'s call
    rank = int(np.sum(s > tol.locating_rank * s[0])) if s.size and s[0] > 0 else 0
    free = tuple(describe_motion(v * length, planar, origin, l_c) for v in Vt[rank:])
    base = (tuple(names), J, s, rank, rank == n, free, t, distribution)
    if rank < n:
        return Locating(*base)
    # J = J_s D^-1 with full column rank: J^+ = D J_s^+ (D = diag(length))
    A = length[:, None] * ((Vt.T / s[None, :]) @ U[:, :n].T)
    if np.isnan(t).any():
        return Locating(*base, sensitivity=A)
    worst, where, exact = worst_point_error(A, t, points, origin, planar)
    sigma = t * SIGMA_PER_TOLERANCE[distribution]
    C = (A * sigma[None, :] ** 2) @ A.T
    rms = rms_point_errors(C, points, origin, planar)
    j = int(np.argmax(rms))
    return Locating(
        *base,
        sensitivity=A,
        worst_twist=np.abs(A) @ t,
        worst_point_error=worst,
        worst_point=where,
        worst_exact=exact,
        covariance=C,
        rms_point_error=float(rms[j]),
        rms_point=points[j],
    )


def box_vertices(k: int) -> np.ndarray:
    """Signs (2^(k-1), k) of the vertices of a k-box, one of each pair +-s (the point
    error is the same at s and -s), in Gray-code order: neighbouring vertices differ in one
    sign, so their twists are close, which the pruned maximum of
    :func:`fixstiff.mechanics.deflection.max_displacement` profits from."""
    i = np.arange(2 ** max(k - 1, 0))
    gray = i ^ (i >> 1)
    bits = (gray[:, None] >> np.arange(k - 1)[None, :]) & 1
    return np.hstack([np.ones((len(i), 1)), 1.0 - 2.0 * bits])


def worst_point_error(
    A: np.ndarray, t: np.ndarray, points: np.ndarray, origin: np.ndarray, planar: bool
) -> tuple[float, np.ndarray, bool]:
    """Largest ``|v + omega x (x - origin)|`` over the points x and the box ``|d_i| <= t_i``
    for the twist ``A d``.

    Parameters
    ----------
    A : (n, k) float
        ``J^+``.
    t : (k,) float [m]
    points : (M, 3) float [m]
    origin : (3,) float [m]
    planar : bool

    Returns
    -------
    (error [m], point (3,) [m], exact)
        Exact over the 2^(k-1) vertices when k <= :data:`MAX_ENUMERATED`; otherwise the
        bound ``max_x sum_i t_i |B_x A e_i|`` (triangle inequality) and ``exact`` False.
    """
    k = A.shape[1]
    if k <= MAX_ENUMERATED:
        twists = full_twist((box_vertices(k) * t[None, :]) @ A.T, planar)
        d, idx = max_displacement(twists, point_features(points, origin))
        j = int(np.argmax(d))
        return float(d[j]), points[idx[j]], True
    bound = np.zeros(len(points))
    for i in range(k):
        u = point_displacements(full_twist(A[:, i], planar), points, origin)
        bound += t[i] * np.linalg.norm(u, axis=-1)
    j = int(np.argmax(bound))
    return float(bound[j]), points[j], False


def rms_point_errors(
    C: np.ndarray, points: np.ndarray, origin: np.ndarray, planar: bool
) -> np.ndarray:
    """RMS displacement ``sqrt(E |v + omega x r|^2)`` of each point, (M,) [m], for a
    zero-mean twist of covariance C (n, n):
    ``E|u|^2 = tr C_vv + 2 r . e + tr(C_ww) |r|^2 - r^T C_ww r`` with ``r = x - origin``
    and ``e = E[v x omega]`` (``e_k = eps_kij C_vw,ij``)."""
    if planar:
        P = np.zeros((6, 3))
        P[[0, 1, 5], [0, 1, 2]] = 1.0
        C = P @ C @ P.T
    Cvv, Cvw, Cww = C[:3, :3], C[:3, 3:], C[3:, 3:]
    e = np.array([Cvw[1, 2] - Cvw[2, 1], Cvw[2, 0] - Cvw[0, 2], Cvw[0, 1] - Cvw[1, 0]])
    r = np.asarray(points, float) - origin
    ms = (
        np.trace(Cvv)
        + 2.0 * r @ e
        + np.trace(Cww) * np.sum(r * r, axis=1)
        - np.einsum("mi,ij,mj->m", r, Cww, r)
    )
    return np.sqrt(np.maximum(ms, 0.0))


__all__ = [
    "MAX_ENUMERATED",
    "SIGMA_PER_TOLERANCE",
    "Locating",
    "box_vertices",
    "jacobian_from_gradients",
    "locate",
    "rms_point_errors",
    "worst_point_error",
]
