"""Stability classes of Section IV and V from the scaled stiffness matrices.

* ``first-order-stable``: K~1 and K~ positive definite;
* ``second-order-stable``: K~1 singular, K~ positive definite (curvature stabilises);
* ``unstable``: K~ has a negative eigenvalue;
* ``neutral``: K~ singular -- a free motion (e.g. a sphere held by frictionless points
  can spin about its centre).

Eigenvalues count as zero within ``Tolerances.eig_zero * max(||K~1||, ||K~||)``: relative
to the matrices themselves, so the verdict does not depend on the choice of k_c or l_c.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fixstiff.errors import ContactError
from fixstiff.linalg import eigh, eigvalsh
from fixstiff.tolerances import DEFAULT, Tolerances
from fixstiff.vocabulary import StabilityClass

#: Class names in the order of the class indices of :func:`classify_eigenvalues`.
CLASSES = StabilityClass.values()


@dataclass(frozen=True)
class Stability:
    """Verdict on a grasp.

    Attributes
    ----------
    cls : str
        One of :data:`CLASSES`.
    reason : str
        One line in words.
    eigenvalues : (n,) float
        Eigenvalues of K~ (ascending, dimensionless).
    eigenvectors : (n, n) float
        Matching unit eigenvectors of K~ (columns), in scaled coordinates.
    eigenvalues_K1 : (n,) float
        Eigenvalues of K~1 (ascending).
    zero_tol : float
        The threshold used for "zero".
    curvature_destabilised : bool
        Stable to first order but curvature makes it unstable (Example 7).
    near_marginal : bool
        First-order stable but with smallest eigenvalue below ``Tolerances.marginal``
        (Section VI: curvature may then destabilise it as the preload grows).
    """

    cls: str
    reason: str
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    eigenvalues_K1: np.ndarray
    zero_tol: float
    curvature_destabilised: bool
    near_marginal: bool

    @property
    def stable(self) -> bool:
        return self.cls in ("first-order-stable", "second-order-stable")


def zero_threshold(lam1: np.ndarray, lam: np.ndarray, tol: Tolerances = DEFAULT) -> np.ndarray:
    """Magnitude below which a scaled eigenvalue counts as zero.

    Parameters
    ----------
    lam1, lam : (..., n) float
        Eigenvalues of K~1 and of K~.

    Returns
    -------
    (...,) float
        ``eig_zero * max(|lam1|, |lam|)`` -- scale-free (a change of k_c multiplies both).
    """
    scale = np.maximum(np.abs(lam1).max(axis=-1), np.abs(lam).max(axis=-1))
    return tol.eig_zero * scale


def classify_eigenvalues(
    lam: np.ndarray, lam1_min: np.ndarray, zero: float | np.ndarray
) -> np.ndarray:
    """Vectorised class index (into :data:`CLASSES`) from min eigenvalues of K~ and K~1.

    Parameters
    ----------
    lam : (...,) float
        Smallest eigenvalue of K~ per case.
    lam1_min : (...,) float
        Smallest eigenvalue of K~1 per case.
    zero : float or (...,) float
        Eigenvalues within ``+-zero`` count as zero (one threshold, or one per case).
    """
    lam = np.asarray(lam)
    # the innermost choice is 0 (K~1 definite) or 1 (singular): lam1_min <= zero itself
    return np.where(lam < -zero, 2, np.where(lam <= zero, 3, np.asarray(lam1_min) <= zero))


def classify_stacked(
    both: np.ndarray, tol: Tolerances = DEFAULT, *, vectors: bool = False
) -> tuple[np.ndarray, np.ndarray | None, np.ndarray, np.ndarray | None, np.ndarray, np.ndarray]:
    """Eigen-analysis and class of B grasps from K~ and K~1 (scaled stiffness matrices).

    Parameters
    ----------
    both : (B, 2, n, n) float
        ``both[:, 0]`` K~ and ``both[:, 1]`` K~1 (dimensionless), so that one LAPACK call
        does both, each matrix on its own.
    vectors : bool
        Also the eigenvectors of K~ and K~1.

    Returns
    -------
    lam : (B, n) float
        Ascending eigenvalues of K~.
    vec : (B, n, n) float or None
        Unit eigenvectors of K~ (columns).
    lam1 : (B, n) float
        Ascending eigenvalues of K~1.
    vec1 : (B, n, n) float or None
        Unit eigenvectors of K~1 (columns).
    zero : (B,) float
        :func:`zero_threshold`.
    cls : (B,) int
        Index into :data:`CLASSES`.

    Raises
    ------
    ContactError
        A scaled matrix is not finite (k_c or l_c far out of range): LAPACK's NaN
        eigenvalues (call it under ``np.errstate(over="ignore", invalid="ignore",
        divide="ignore")``, as ``numpy.linalg`` does, to silence the warnings they come
        with).
    """
    vec = vec1 = None
    if vectors:
        lams, vecs = eigh(both)
        vec, vec1 = vecs[:, 0], vecs[:, 1]
    else:
        lams = eigvalsh(both)
    # zero_threshold of the two at once; a NaN or inf eigenvalue makes it, and so the
    # largest threshold, not finite (maximum propagates NaN)
    zero = tol.eig_zero * np.maximum.reduce(np.abs(lams), axis=(-2, -1))
    if not math.isfinite(np.maximum.reduce(zero, axis=None, initial=0.0)):
        raise ContactError(
            "the scaled stiffness matrix is not finite: k_c or l_c is out of "
            "range for this fixture",
            field="l_c",
            value=(float(np.nanmax(np.abs(both[:, 0]))),),
            expected="k_c of the order of the contact stiffnesses and l_c of the part's size",
        )
    lam, lam1 = lams[:, 0], lams[:, 1]
    cls = classify_eigenvalues(lam[..., 0], lam1[..., 0], zero)
    return lam, vec, lam1, vec1, zero, cls


#: A DOF axis counts as lying in a degenerate eigenspace when its squared projection on it
#: is within this of the largest (an axis in the space projects to 1, round-off aside).
_AXIS_IN_SPACE = 1e-6


def softest_vector(lam: np.ndarray, vec: np.ndarray, tol: Tolerances = DEFAULT) -> np.ndarray:
    """The softest mode's eigenvector (n,), unique even where the smallest eigenvalue is
    degenerate.

    ``lam`` (n,) ascending and ``vec`` (n, n) from ``eigh``.  Eigenvalues within
    ``tol.eig_degenerate * max |lam|`` of the smallest span one eigenspace, in which
    ``eigh``'s basis is round-off (it differs between machines: a square plate's two equal
    translations come out as x on one, y on another).  The mode reported is then the
    projection of the first DOF axis that lies in that space (or is closest to it).
    """
    scale = float(np.max(np.abs(lam))) or 1.0
    m = int(np.sum(lam - lam[0] <= tol.eig_degenerate * scale))
    if m == 1:
        return vec[:, 0]
    P = vec[:, :m] @ vec[:, :m].T
    d = np.diag(P)
    j = int(np.flatnonzero(d >= d.max() - _AXIS_IN_SPACE)[0])
    return P[:, j] / np.linalg.norm(P[:, j])


def stability(
    lam: np.ndarray,
    vec: np.ndarray,
    lam1: np.ndarray,
    zero: float,
    cls_index: int,
    tol: Tolerances = DEFAULT,
    describe: Callable[[np.ndarray], str] | None = None,
) -> Stability:
    """The :class:`Stability` verdict of one grasp from its entry of :func:`classify_stacked`.

    ``lam``, ``lam1`` : (n,); ``vec`` : (n, n); ``describe`` maps a scaled eigenvector to
    words (for the reason line).
    """
    cls = CLASSES[int(cls_index)]

    def words() -> str:  # only the reasons of a soft or unstable grasp name the mode
        return describe(softest_vector(lam, vec, tol)) if describe else "the softest mode"

    n_null = int(np.sum(np.abs(lam1) <= zero))
    destabilised = bool(cls == "unstable" and lam1[0] > zero)
    if cls == "first-order-stable":
        reason = "K1 is positive definite: the contacts' first-order geometry alone holds the part"
    elif cls == "second-order-stable":
        reason = (
            f"K1 is singular ({n_null} free first-order motion{'s' * (n_null > 1)}); "
            f"curvature effects (K2) make K positive definite"
        )
    elif cls == "neutral":
        reason = f"K is singular: {words()} is free (zero stiffness)"
    elif destabilised:
        reason = (
            f"stable to first order, but curvature destabilises it: K has a negative "
            f"eigenvalue along {words()}"
        )
    else:
        reason = f"K has a negative eigenvalue: the part escapes by {words()}"
    # Section VI: a first-order stable grasp is close to marginal when its smallest
    # eigenvalue is small; second-order stable grasps are soft by nature (curvature only).
    near = cls == "first-order-stable" and lam[0] < tol.marginal
    return Stability(cls, reason, lam, vec, lam1, float(zero), destabilised, bool(near))
