"""Small linear-algebra helpers shared by the stiffness core."""

from __future__ import annotations

import importlib
from functools import cache
from typing import Any

import numpy as np


def generalized_eigh(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and vectors of the symmetric-definite pencil ``a v = w b v``
    (b symmetric positive definite), normalised so that ``v.T @ b @ v = I``.

    The steps of LAPACK's ``dsygvd``, which ``scipy.linalg.eigh(a, b)`` calls: b = L L^T
    (Cholesky), the standard problem C = L^-1 a L^-T solved by ``numpy.linalg.eigh``
    (``dsyevd``), v = L^-T y.  For the 2x2 fundamental forms of a mesh fit it agrees with
    scipy to ~1e-16 in the eigenvalues (``tests/test_numerics.py``), without importing
    scipy.linalg (~0.2 s).
    """
    lower = np.linalg.cholesky(b)
    inv = np.linalg.inv(lower)
    c = inv @ a @ inv.T
    w, y = np.linalg.eigh(0.5 * (c + c.T))  # symmetric up to rounding: its lower half used
    return w, inv.T @ y


#: hat(v)'s entries +v_i (rows, columns) and the i of each; the transposed places hold -v_i.
_HAT_PLUS = (np.array([0, 1, 2]), np.array([2, 0, 1]))
_HAT_PLUS_FROM = np.array([1, 2, 0])


def hat(v: np.ndarray) -> np.ndarray:
    """v_hat : (..., 3, 3) float -- the skew matrix with ``hat(v) @ u == cross(v, u)``."""
    v = np.asarray(v, dtype=float)
    out = np.zeros(v.shape[:-1] + (3, 3))
    out[..., _HAT_PLUS[0], _HAT_PLUS[1]] = v[..., _HAT_PLUS_FROM]
    out[..., _HAT_PLUS[1], _HAT_PLUS[0]] = -v[..., _HAT_PLUS_FROM]
    return out


_NEXT, _PREV = (1, 2, 0), (2, 0, 1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of (..., 3) vectors (broadcast), to the bit -- the same products
    and differences, ``a1 b2 - a2 b1`` etc. -- as two index gathers instead of
    ``np.cross``'s Python-level axis handling (~15 us on small arrays)."""
    return a[..., _NEXT] * b[..., _PREV] - a[..., _PREV] * b[..., _NEXT]


def sym(a: np.ndarray) -> np.ndarray:
    """(A)_s = (A + A^T) / 2 over the last two axes (notation of eq. 9)."""
    return 0.5 * (a + np.swapaxes(a, -1, -2))


def tangent_projector(normal: np.ndarray) -> np.ndarray:
    """I - N N^T : (..., 3, 3) float -- projection onto the tangent plane of unit N."""
    n = np.asarray(normal, dtype=float)
    return np.eye(3) - n[..., :, None] * n[..., None, :]


def tangent_inverse(L: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Inverse of a curvature-like matrix on the tangent plane (docs/equations.md, E4: the
    inverse of ``L_rel`` in eq. 9 is taken on the tangent plane; the normal is its null
    direction).

    Parameters
    ----------
    L : (..., 3, 3) float
        Symmetric matrix acting on the tangent plane of ``normal``.
    normal : (..., 3) float
        Unit normals.

    Returns
    -------
    (..., 3, 3) float
        ``T^T (T L T^T)^-1 T`` with T an orthonormal tangent basis.
    """
    n = np.asarray(normal, dtype=float)
    # (L + N N^T)^-1 - N N^T inverts L on the tangent plane and is zero along N
    nn = n[..., :, None] * n[..., None, :]
    return np.linalg.inv(L + nn) - nn


def dof_indices(planar: bool) -> np.ndarray:
    """Indices of the analysed DOF within (x, y, z, rx, ry, rz): planar uses (x, y, theta)."""
    return np.array([0, 1, 5]) if planar else np.arange(6)


def length_scaling(planar: bool, l_c: float | np.ndarray) -> np.ndarray:
    """diag(I, I/l_c) of Section V-A as a vector over the analysed DOF, (n,); (B, n) for
    one l_c per variant of a fixture, ``l_c`` (B,)."""
    if np.ndim(l_c):
        lc = np.asarray(l_c, float)[:, None]
        return np.concatenate([np.ones_like(lc), 1.0 / lc], axis=1)[
            :, (0, 0, 1) if planar else (0, 0, 0, 1, 1, 1)
        ]
    if planar:
        return np.array([1.0, 1.0, 1.0 / l_c])
    r = 1.0 / l_c
    return np.array([1.0, 1.0, 1.0, r, r, r])


@cache
def packed_indices(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Index tables of symmetric n x n matrices stored as their upper triangles
    (``n (n + 1) / 2`` entries, row by row): ``(rows, cols, full)`` with ``A[..., rows,
    cols]`` the packed form of A and ``Ap[..., full]`` (n, n) the matrix again, so that an
    unpacked matrix is symmetric to the bit.  Read-only (shared)."""
    rows, cols = np.triu_indices(n)
    full = np.empty((n, n), dtype=np.intp)
    full[rows, cols] = full[cols, rows] = np.arange(len(rows))
    for a in (rows, cols, full):
        a.setflags(write=False)
    return rows, cols, full


def pack(a: np.ndarray) -> np.ndarray:
    """(..., n (n + 1) / 2) float -- the upper triangle of symmetric (..., n, n) ``a``."""
    rows, cols, _ = packed_indices(a.shape[-1])
    return a[..., rows, cols]


def outer_packed(u: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
    """(..., n (n + 1) / 2) float -- ``u v^T + v u^T`` packed (``u u^T`` when v is None),
    of (..., n) vectors."""
    rows, cols, _ = packed_indices(u.shape[-1])
    if v is None:
        return u[..., rows] * u[..., cols]
    return u[..., rows] * v[..., cols] + v[..., rows] * u[..., cols]


def _lapack_gufunc(name: str) -> Any:
    """numpy's own LAPACK gufunc ``name`` (what ``numpy.linalg.eigvalsh``/``eigh`` call
    after their argument checks, ~5 us a call on 6x6 matrices), or None where this numpy
    does not have it."""
    try:
        module = importlib.import_module("numpy.linalg._umath_linalg")
    except ImportError:  # pragma: no cover - every numpy since 1.8 has it
        return None
    return getattr(module, name, None)


_EIGVALSH_LO = _lapack_gufunc("eigvalsh_lo")
_EIGH_LO = _lapack_gufunc("eigh_lo")
_SVD_F = _lapack_gufunc("svd_f")


def eigvalsh(a: np.ndarray) -> np.ndarray:
    """``numpy.linalg.eigvalsh(a)`` of float (..., n, n) ``a`` (lower triangle), the same
    LAPACK call and bits without its Python checks: where LAPACK fails (a NaN or inf
    entry) the eigenvalues are NaN and no ``LinAlgError`` is raised (call it under
    ``np.errstate(over="ignore", invalid="ignore", divide="ignore")``, as numpy.linalg
    does, to silence the warnings, and check the result)."""
    if _EIGVALSH_LO is None:  # pragma: no cover
        return np.linalg.eigvalsh(a)
    return _EIGVALSH_LO(a, signature="d->d")


def eigh(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``numpy.linalg.eigh(a)`` as :func:`eigvalsh`: eigenvalues (..., n) ascending and
    unit eigenvectors (..., n, n) (columns), NaN where LAPACK fails."""
    if _EIGH_LO is None:  # pragma: no cover
        w, v = np.linalg.eigh(a)
        return w, v
    w, v = _EIGH_LO(a, signature="d->dd")
    return w, v


def svd(a: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``numpy.linalg.svd(a)`` (full matrices) of a finite float (..., m, n) ``a``: the
    same LAPACK call and bits without its Python checks and error state (~8 us a call on
    a 6 x 7 matrix); LinAlgError where LAPACK does not converge, as numpy raises."""
    if _SVD_F is None:  # pragma: no cover
        u, s, vt = np.linalg.svd(a)
        return u, s, vt
    u, s, vt = _SVD_F(a, signature="d->ddd")
    if not np.isfinite(s).all():
        raise np.linalg.LinAlgError("SVD did not converge")
    return u, s, vt
