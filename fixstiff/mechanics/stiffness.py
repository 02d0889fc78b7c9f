"""Stiffness matrix assembly: Theorem 4.1 (eq. 7) and gravity (Lemma 4.6).

``K = K1 + K2 (+ D^2 U)`` with ``K1 = sum f'_i grad_i grad_i^T`` (first-order effects) and
``K2 = sum F_i D^2 delta_i`` (curvature effects).  Inputs may carry leading batch axes
(e.g. one row per preload level in a sweep); the contact axis is the last before the
matrix axes.
"""

from __future__ import annotations

import numpy as np

from fixstiff.linalg import hat, sym


def K1(df: np.ndarray, grad: np.ndarray) -> np.ndarray:
    """First-order summand of eq. (7).

    Parameters
    ----------
    df : (..., k) float [N/m]
        Contact stiffnesses ``f'_i(delta_i)``.
    grad : (k, n) or (..., k, n) float
        Overlap gradients (eq. 8), restricted to the analysed DOF (one set, or one per
        batch entry).

    Returns
    -------
    (..., n, n) float [N/m, N, N·m/rad]
    """
    return np.einsum("...k,...ki,...kj->...ij", df, grad, grad)


def K2(force: np.ndarray, hess: np.ndarray) -> np.ndarray:
    """Second-order (curvature) summand of eq. (7).

    Parameters
    ----------
    force : (..., k) float [N]
        Contact forces ``F_i = f_i(delta_i)``.
    hess : (..., k, n, n) float
        Overlap Hessians (eqs. 10-11).

    Returns
    -------
    (..., n, n) float [N/m, N, N·m/rad]
    """
    return np.einsum("...k,...kij->...ij", force, hess)


def gravity_wrench(mass: float, gravity: np.ndarray, p_cm: np.ndarray) -> np.ndarray:
    """Wrench of gravity on the part about the origin: ``(m g, p_cm x m g)`` (6,) [N, N·m].

    This is ``-grad U`` of Lemma 4.6 with ``g = -g e`` for an arbitrary gravity vector.
    """
    weight = mass * np.asarray(gravity, dtype=float)
    return np.r_[weight, np.cross(p_cm, weight)]


def gravity_hessian(mass: float, gravity: np.ndarray, p_cm: np.ndarray) -> np.ndarray:
    """D^2 U of Lemma 4.6, (6, 6) float [N·m/rad in the rotation block].

    ``D^2 U = [[O, O], [O, (h_hat p_cm_hat)_s]]`` with ``h = -m g`` (``h = m g e`` for the
    paper's vertical ``e`` and gravity ``-g e``).
    """
    h = -mass * np.asarray(gravity, dtype=float)
    D = np.zeros((6, 6))
    D[3:, 3:] = sym(hat(h) @ hat(np.asarray(p_cm, dtype=float)))
    return D
