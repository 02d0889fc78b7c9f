"""Stiffness scaling and curvature diagnostics of Section V.

``S = diag(I, I/l_c) / sqrt(k_c)`` makes ``K~ = S^T K S`` dimensionless with
``||K~1|| ~ 1``; ``K~2 = sum gamma_i Psi_i`` (eq. 13) then measures curvature effects
against first-order ones.  Defaults (documented in the README):

* ``k_c`` -- the mean contact stiffness ``mean(f'_i)``; the paper's examples use other
  multiples (Examples 4-5: 3 f'/2, Examples 7, 9: f'), so it is overridable.
* ``l_c`` -- the part's characteristic length (half its bounding-box diagonal) when the
  part has a shape or mesh, else the largest distance of a contact from the origin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixstiff.linalg import (
    eigvalsh,
    hat,
    length_scaling,
    svd,
    sym,
    tangent_inverse,
    tangent_projector,
)


@dataclass(frozen=True)
class Scaling:
    """Characteristic parameters of Section V-A.

    Attributes
    ----------
    k_c : float [N/m]
        Characteristic contact stiffness.
    l_c : float [m]
        Characteristic length of the part.
    delta_c : float [m]
        Characteristic preload overlap ``f_T / k_c``.
    """

    k_c: float
    l_c: float
    delta_c: float

    def S(self, planar: bool) -> np.ndarray:
        """S : (n, n) float -- ``diag(I, I/l_c) / sqrt(k_c)`` over the analysed DOF."""
        return np.diag(length_scaling(planar, self.l_c)) / np.sqrt(self.k_c)

    def scale(self, K: np.ndarray, planar: bool) -> np.ndarray:
        """K~ = S^T K S (dimensionless); K may carry leading batch axes."""
        s = length_scaling(planar, self.l_c) / np.sqrt(self.k_c)
        return K * s[:, None] * s[None, :]


def psi(hess: np.ndarray, scaling: Scaling, planar: bool) -> np.ndarray:
    """Psi_i of eq. (13): ``delta_c diag(I, I/l_c) D^2 delta_i diag(I, I/l_c)``; (k, n, n)."""
    d = length_scaling(planar, scaling.l_c)
    return scaling.delta_c * hess * d[:, None] * d[None, :]


def psi_split(
    p: np.ndarray, N: np.ndarray, L_Abar: np.ndarray, L_B: np.ndarray, scaling: Scaling
) -> tuple[np.ndarray, np.ndarray]:
    """Lemma 5.1: ``Psi_i = Psi_a + Psi_b`` (3-D), Psi_a >= 0 and Psi_b small.

    With ``cal_L_Abar = P L_Abar P``, ``cal_L_B = P L_B P`` (P the tangent projector) and
    ``cal_L_S = L_B p_hat + N_hat`` (eq. 14)::

        Psi_a = [[dc A^T Lr^-1 A,        dc/lc A Lr^-1 S       ],
                 [dc/lc S^T Lr^-1 A,     dc/lc^2 S^T Lr^-1 S   ]]
        Psi_b = [[-dc A, O], [O, dc/lc^2 (-p_hat^T cal_L_B p_hat + (N_hat p_hat)_s)]]

    (the lower-right factor of Psi_a is printed as ``dc/lc`` in the OCR text; ``dc/lc^2``
    is what makes ``Psi_a + Psi_b = Psi`` -- checked by the tests).

    Returns
    -------
    Psi_a, Psi_b : (k, 6, 6) float
    """
    P = tangent_projector(N)
    A = P @ L_Abar @ P
    B = P @ L_B @ P
    p_hat, N_hat = hat(p), hat(N)
    S_ = L_B @ p_hat + N_hat
    Lr = tangent_inverse(L_Abar + L_B, N)
    dc, lc = scaling.delta_c, scaling.l_c
    At = np.swapaxes(A, -1, -2)
    St = np.swapaxes(S_, -1, -2)
    psi_a = np.block(
        [
            [dc * At @ Lr @ A, dc / lc * A @ Lr @ S_],
            [dc / lc * St @ Lr @ A, dc / lc**2 * St @ Lr @ S_],
        ]
    )
    zero = np.zeros_like(A)
    lower = dc / lc**2 * (-np.swapaxes(p_hat, -1, -2) @ B @ p_hat + sym(N_hat @ p_hat))
    psi_b = np.block([[-dc * A, zero], [zero, lower]])
    return sym(psi_a), sym(psi_b)


def curvature_indicator(r_A: np.ndarray, r_B: np.ndarray, scaling: Scaling) -> np.ndarray:
    """Curvature-effect indicator chi of Definition 5.1, as Table I computes it
    (docs/equations.md, E6):
    ``chi = (r / l_c)^2 delta_c / |Delta r|``, ``r = min(|r_A|, |r_B|)``,
    ``Delta r = |r_A| - |r_B|``.  Defined where one body is concave or flat at the contact;
    NaN elsewhere (both convex), inf for an exact match.

    Parameters
    ----------
    r_A, r_B : (k,) float [m]
        In-plane signed radii of finger and part.
    """
    rA, rB = np.abs(np.asarray(r_A, float)), np.abs(np.asarray(r_B, float))
    defined = (np.asarray(r_A) < 0) | (np.asarray(r_B) < 0) | np.isinf(rA) | np.isinf(rB)
    r = np.minimum(rA, rB)
    with np.errstate(divide="ignore", invalid="ignore"):
        dr = np.abs(rA - rB)
        chi = np.where(np.isinf(r), 0.0, (r / scaling.l_c) ** 2 * scaling.delta_c / dr)
    return np.where(defined, chi, np.nan)


@dataclass(frozen=True)
class Margins:
    """The numbers behind Proposition 5.2 / Corollary 7.1 and Proposition 7.2.

    Attributes
    ----------
    first_order_lhs : float
        ``sigma_min^2(Gamma) min f'_i / k_c`` (left of eqs. 15, 17); sigma_min the smallest
        singular value of Gamma (n-th).
    first_order_rhs : float
        ``max(delta_c ||L_A||, delta_c ||L_B||, delta_c / l_c)`` (right of eqs. 15, 17).
    second_order_lhs : float
        Left of eq. (19) with the smallest *nonzero* singular value of Gamma.
    second_order_rhs : float
        ``delta_c / l_c`` (right of eq. 19).
    null_curvature : float or None
        ``lambda_min(U^T K~2^0 U)`` of Proposition 7.2, U a basis of the first-order null
        motions (None when there are none); compare with ``(delta_c/l_c)^2``.
    """

    first_order_lhs: float
    first_order_rhs: float
    second_order_lhs: float
    second_order_rhs: float
    null_curvature: float | None

    @property
    def condition_15(self) -> float:
        """LHS / RHS of eq. (15): >> 1 means first-order stability implies stability."""
        return self.first_order_lhs / self.first_order_rhs

    @property
    def condition_19(self) -> float:
        """LHS / RHS of eq. (19)."""
        return self.second_order_lhs / self.second_order_rhs


def spectral_norm(L: np.ndarray) -> np.ndarray:
    """(k,) float [1/m] -- spectral norms of symmetric curvature matrices L (k, 3, 3), finite
    (a contact set's: the Hertz and point-contact checks passed them); numpy.linalg's
    eigvalsh call without its wrapper (:func:`fixstiff.linalg.eigvalsh`)."""
    return np.abs(eigvalsh(np.asarray(L, float))).max(axis=-1)


def margins(
    grad: np.ndarray,
    df: np.ndarray,
    L_A_norm: np.ndarray,
    L_B_norm: np.ndarray,
    K2_undeformed_scaled: np.ndarray,
    scaling: Scaling,
    planar: bool,
    rank_tol: float,
) -> Margins:
    """Evaluate the conditions of Proposition 5.2 (eq. 15), Corollary 7.1 (eq. 17) and
    Proposition 7.2 (eq. 19).

    Parameters
    ----------
    grad : (k, n) float
        Overlap gradients.
    df : (k,) float [N/m]
        Contact stiffnesses f'_i.
    L_A_norm, L_B_norm : (k,) float [1/m]
        Spectral norms of the curvature matrices (:func:`spectral_norm`).
    K2_undeformed_scaled : (n, n) float
        ``K~2^0`` -- K~2 evaluated with ``L_A`` in place of ``L_Abar`` (delta_i = 0).
    """
    Gamma = (grad * length_scaling(planar, scaling.l_c)).T  # (n, k)
    u, sv, _ = svd(Gamma)
    n = Gamma.shape[0]
    nonzero = sv[sv > rank_tol * sv[0]]
    s_min = sv[n - 1] if sv.size >= n else 0.0
    dmin = float(np.min(df)) / scaling.k_c
    rhs1 = scaling.delta_c * max(np.max(L_A_norm), np.max(L_B_norm), 1.0 / scaling.l_c)
    U = u[:, nonzero.size :]  # first-order null motions: U^T Gamma = 0
    null_curv = float(np.linalg.eigvalsh(U.T @ K2_undeformed_scaled @ U)[0]) if U.shape[1] else None
    return Margins(
        first_order_lhs=float(s_min**2 * dmin),
        first_order_rhs=float(rhs1),
        second_order_lhs=float(nonzero[-1] ** 2 * dmin),
        second_order_rhs=float(scaling.delta_c / scaling.l_c),
        null_curvature=null_curv,
    )
