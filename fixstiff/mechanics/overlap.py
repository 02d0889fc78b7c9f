"""Overlap gradients and Hessians: eq. (8), eqs. (9)-(10) in 3-D and eq. (11) in the plane.

All functions are vectorised over k contacts.  Twists are ordered (v, omega) =
(x, y, z, rx, ry, rz); the planar functions use (x, y, theta).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fixstiff.errors import ContactError
from fixstiff.linalg import cross, eigh, hat, pack, packed_indices, sym, tangent_inverse


def grad_delta(p: np.ndarray, N: np.ndarray) -> np.ndarray:
    """Overlap gradients, eq. (8): ``grad delta_i = (-N_i, p_i x (-N_i))``.

    Parameters
    ----------
    p : (..., k, 3) float [m]
        Contact points relative to the body origin (``p_i = R z_i``); leading axes:
        variants of a fixture.
    N : (..., k, 3) float
        Inward unit normals of the part.

    Returns
    -------
    (..., k, 6) float [1, m]
        One gradient per row; ``-grad delta_i`` is the unit contact wrench.
    """
    return -np.concatenate([N, cross(p, N)], axis=-1)


def finger_curvature_under_load(
    L_A: np.ndarray, N: np.ndarray, delta: np.ndarray, *, exact: bool = True
) -> np.ndarray:
    """Curvature of the compressed finger: ``L_Abar = L_A (I - delta L_A)^-1`` (Sec. IV-C).

    With ``exact=False`` returns ``L_A`` itself: Howard and Kumar's approximation [19],
    which neglects the change of the finger's curvature under the local deformation.

    Parameters
    ----------
    L_A : (..., k, 3, 3) float [1/m]
        Undeformed fingertip curvature matrices (tangent-plane operators).
    N : (k, 3) float
        Contact normals.
    delta : (..., k) float [m]
        Overlaps.
    """
    if not exact:
        return np.broadcast_to(L_A, np.broadcast_shapes(L_A.shape, np.shape(delta) + (3, 3)))
    d = np.asarray(delta, dtype=float)
    if np.any(d * max_tip_curvature(L_A) >= 1.0):
        raise ContactError(
            "overlap exceeds the fingertip's radius of curvature",
            expected="delta much smaller than the tip radius",
        )
    # (I - delta L_A) is 1 along the normal, where L_A vanishes: invertible, and L_A kills
    # that direction again on multiplication.
    M = np.eye(3) - d[..., None, None] * L_A
    return L_A @ np.linalg.inv(M)


def max_tip_curvature(L_A: np.ndarray) -> np.ndarray:
    """(k,) float [1/m] -- largest principal curvature of each fingertip (0 if none is
    convex); an overlap delta with ``delta * kappa_max >= 1`` reaches the tip's centre of
    curvature and L_Abar does not exist."""
    return np.maximum(np.linalg.eigvalsh(L_A)[..., -1], 0.0)


def hess_delta(p: np.ndarray, N: np.ndarray, L_Abar: np.ndarray, L_B: np.ndarray) -> np.ndarray:
    """Overlap Hessians in 3-D, Proposition 4.4: ``D^2 delta_i = P_i^T Q_i P_i``.

    ``Q_i`` is eq. (9) and ``P_i`` eq. (10); ``Lbar_rel^-1`` is the inverse on the tangent
    plane (docs/equations.md, E4).

    Parameters
    ----------
    p : (k, 3) float [m]
        Contact points relative to the body origin.
    N : (k, 3) float
        Inward unit normals.
    L_Abar : (..., k, 3, 3) float [1/m]
        Curvature of the compressed fingers (:func:`finger_curvature_under_load`).
    L_B : (k, 3, 3) float [1/m]
        Curvature matrices of the part at the contacts.

    Returns
    -------
    (..., k, 6, 6) float [1/m, 1, m]
        Symmetric Hessians (blocks: translation-translation [1/m], mixed [1],
        rotation-rotation [m]).
    """
    p_hat, N_hat = hat(p), hat(N)
    L_B = np.broadcast_to(L_B, L_Abar.shape)
    Lrel_inv = tangent_inverse(L_Abar + L_B, np.broadcast_to(N, L_Abar.shape[:-1]))
    A_Linv = L_Abar @ Lrel_inv
    inner = np.block([[-A_Linv @ L_B, A_Linv], [np.swapaxes(A_Linv, -1, -2), Lrel_inv]])

    eye, zero = np.broadcast_to(np.eye(3), p_hat.shape), np.zeros_like(p_hat)
    M = np.block([[eye, -p_hat], [zero, N_hat]])
    nn = N[..., :, None] * N[..., None, :]
    P = np.block([[eye - nn, nn @ p_hat], [zero, eye]])
    extra = np.block([[zero, zero], [zero, sym(np.swapaxes(N_hat, -1, -2) @ p_hat)]])

    Mt = np.swapaxes(M, -1, -2)
    Q = Mt @ inner @ M + extra
    H = np.swapaxes(P, -1, -2) @ Q @ P
    return sym(H)


@dataclass(frozen=True)
class TangentHessian:
    """The preload-independent part of eqs. (9)-(10) at k point contacts, written in a
    tangent basis (docs/equations.md, "Overlap Hessians in a tangent basis").

    With T_i (2, 3) the fingertip's principal directions, ``L_A = T^T diag(alpha) T`` and
    ``L_B = T^T b T`` (both vanish along N), ``D^2 delta = E + C^T inner(delta) C``: the
    2x2 blocks ``-y b``, ``y`` and ``z`` of eq. (9)'s 4x4 inner matrix carry all the
    dependence on the overlap.  Leading axes (before k) are variants of a fixture.

    Attributes
    ----------
    alpha : (..., k, 2) float [1/m]
        Principal curvatures of the undeformed fingertips.
    b : (..., k, 2, 2) float [1/m]
        The part's curvature in the fingertip's principal basis.
    C : (..., k, 4, 6) float [1, m]
        ``blockdiag(T, T) M P`` of eqs. (9)-(10): rows ``[t_j, p x t_j]`` and
        ``[0, t_j x N]``.
    E : (..., k, 6, 6) float [m]
        ``(P^T [[O, O], [O, (N_hat^T p_hat)_s]] P)_s``.
    """

    alpha: np.ndarray
    b: np.ndarray
    C: np.ndarray
    E: np.ndarray


def _frobenius(a: np.ndarray) -> np.ndarray:
    """``np.linalg.norm(a, axis=(-2, -1))`` of real (..., m, n) a, the same sum."""
    return np.sqrt(np.add.reduce(a * a, axis=(-2, -1)))


def tangent_hessian(
    p: np.ndarray,
    N: np.ndarray,
    L_A: np.ndarray,
    L_B: np.ndarray,
    rtol: float,
    bases: np.ndarray | None = None,
) -> TangentHessian | None:
    """The :class:`TangentHessian` of k contacts (``p, N`` (..., k, 3), ``L_A, L_B``
    (..., k, 3, 3); leading axes: variants of a fixture; ``bases`` their
    :func:`fixstiff.geometry.surface.tangent_bases` when known), or None when a curvature
    matrix does not act on the tangent plane alone (``L N != 0`` or not symmetric, to ``rtol`` of
    its norm): :func:`hess_delta` then applies as written."""
    from fixstiff.geometry.surface import tangent_bases

    lead = p.shape[:-1]
    T0 = (tangent_bases(N) if bases is None else bases).reshape(lead + (2, 3))
    T0t = np.swapaxes(T0, -1, -2)
    # the principal frame of the fingertip; numpy.linalg.eigh's LAPACK call without its
    # checks: the contacts' L_A passed them in Hertz's or the point-contact check already
    alpha, R = eigh(T0 @ L_A @ T0t)
    T = np.swapaxes(R, -1, -2) @ T0
    Tt = np.swapaxes(T, -1, -2)
    b = T @ L_B @ Tt
    b = 0.5 * (b + np.swapaxes(b, -1, -2))
    for L, m in ((L_A, alpha[..., :, None] * np.eye(2)), (L_B, b)):
        scale = np.maximum(_frobenius(L), np.finfo(float).tiny)
        if (_frobenius(L - Tt @ m @ T) > rtol * scale).any():
            return None
    # C = blockdiag(T, T) M P of eqs. (9)-(10) = [[T, -T p_hat], [O, T N_hat]] (T N = 0):
    # rows [t_j, p x t_j] and [0, t_j x N]
    C = np.zeros(lead + (4, 6))
    C[..., :2, :3] = T
    C[..., :2, 3:] = cross(p[..., None, :], T)
    C[..., 2:, 3:] = cross(T, N[..., None, :])
    # P^T [[O, O], [O, X]] P = [[O, O], [O, X]]: P's second block row is [O, I]
    E = np.zeros(lead + (6, 6))
    E[..., 3:, 3:] = sym(np.swapaxes(hat(N), -1, -2) @ hat(p))
    return TangentHessian(alpha, b, C, E)


#: The pairs (r, s), r <= s, of the symmetrised inner matrix of eq. (9) whose entries
#: multiply ``c_r c_s^T + c_s c_r^T`` (``c_r c_r^T`` on the diagonal); rows 0, 1 of C are
#: ``[t_j, p x t_j]``, rows 2, 3 ``[0, t_j x N]``.
_INNER_PAIRS = ((0, 0), (0, 1), (1, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 2), (2, 3), (3, 3))
_PAIR_R, _PAIR_S = (np.array(i) for i in zip(*_INNER_PAIRS))
_PAIR_WEIGHT = np.where(_PAIR_R == _PAIR_S, 0.5, 1.0)[:, None]


def _signed_selection(
    entries: dict[tuple[int, int], tuple[int, float]], shape: tuple[int, int]
) -> np.ndarray:
    """(5, prod(shape)) float: ``x @`` it is a (shape) table whose entry (r, c) is
    ``sign * x[i]`` of a 5-vector x, ``{(r, c): (i, sign)}``, and 0 elsewhere (exact: one
    nonzero term per entry)."""
    out = np.zeros((5,) + shape)
    for (r, c), (i, sign) in entries.items():
        out[i, r, c] = sign
    return out.reshape(5, -1)


# hessian_coefficients' numerators: features (1, b00, b01, b11, det b); rows the monomials
# (1, abar_0, abar_1, abar_0 abar_1), columns X00 X01 X11 X02 X03 X12 X13 X22 X23 X33 det:
# z = adj(S)/det, y = abar z, -(y b)_jj = -(abar_j det b + abar_0 abar_1 b_jj) and
# -(y b)_01 = -abar_0 abar_1 b01 (docs/equations.md)
_NUMERATORS = _signed_selection(
    {
        (0, 7): (3, 1.0), (0, 8): (2, -1.0), (0, 9): (1, 1.0), (0, 10): (4, 1.0),
        (1, 0): (4, -1.0), (1, 3): (3, 1.0), (1, 4): (2, -1.0), (1, 9): (0, 1.0),
        (1, 10): (3, 1.0),
        (2, 2): (4, -1.0), (2, 5): (2, -1.0), (2, 6): (1, 1.0), (2, 7): (0, 1.0),
        (2, 10): (1, 1.0),
        (3, 0): (1, -1.0), (3, 1): (2, -1.0), (3, 2): (3, -1.0), (3, 3): (0, 1.0),
        (3, 6): (0, 1.0), (3, 10): (0, 1.0),
    },
    (4, 11),
)  # fmt: skip
# the monomials times g_0 g_1 over (1, delta, delta^2) (rows) from the terms
# (1, alpha_0, alpha_1, alpha_0 alpha_1, -(alpha_0 + alpha_1))
_MONOMIALS = _signed_selection(
    {
        (0, 0): (0, 1.0), (0, 1): (1, 1.0), (0, 2): (2, 1.0), (0, 3): (3, 1.0),
        (1, 0): (4, 1.0), (1, 1): (3, -1.0), (1, 2): (3, -1.0),
        (2, 0): (3, 1.0),
    },
    (3, 4),
)  # fmt: skip
#: Powers of the overlap in the numerators and the denominator of the closed form.
_POWERS = np.arange(3.0)


def hessian_coefficients(plan: TangentHessian) -> np.ndarray:
    """(..., k, 3, 22) float -- eqs. (9)-(10) at k point contacts as a ratio of quadratics
    in the overlap (docs/equations.md "Overlap Hessians as a ratio of quadratics"): with
    ``D = (1, delta, delta^2)``, ``D @ coefficients`` is the Hessian's packed upper
    triangle (21 entries, :func:`fixstiff.linalg.packed_indices`) times its denominator,
    which is the last entry."""
    alpha, b, C, E = plan.alpha, plan.b, plan.C, plan.E
    a0, a1 = alpha[..., 0], alpha[..., 1]
    b00, b01, b11 = b[..., 0, 0], b[..., 0, 1], b[..., 1, 1]
    o = np.ones_like(a0)
    # numerators of sym(inner)'s entries (_INNER_PAIRS order) and of det(abar + b), over
    # the monomials (1, abar_0, abar_1, abar_0 abar_1): +-1 times one of these features
    features = np.stack([o, b00, b01, b11, b00 * b11 - b01 * b01], axis=-1)
    Q = (features @ _NUMERATORS).reshape(features.shape[:-1] + (4, 11))
    # c_r c_s^T + c_s c_r^T of every pair at once, packed: (..., k, 10, 21); the diagonal
    # pairs' sum is 2 c_r c_r^T, halved exactly
    rows, cols, _ = packed_indices(6)
    cr, cs = C[..., _PAIR_R, :], C[..., _PAIR_S, :]
    M = (cr[..., rows] * cs[..., cols] + cs[..., rows] * cr[..., cols]) * _PAIR_WEIGHT
    det = Q[..., 10:]
    num = Q[..., :10] @ M + det * pack(E)[..., None, :]
    # abar_j = alpha_j / g_j with g_j = 1 - delta alpha_j: times g_0 g_1 the monomials are
    # g_0 g_1, alpha_0 g_1, alpha_1 g_0, alpha_0 alpha_1 -- quadratics in delta (rows)
    p = a0 * a1
    terms = np.stack([o, a0, a1, p, -(a0 + a1)], axis=-1)
    mono = (terms @ _MONOMIALS).reshape(terms.shape[:-1] + (3, 4))
    return mono @ np.concatenate([num, det], axis=-1)


def packed_hessians(coefficients: np.ndarray, delta: np.ndarray) -> np.ndarray:
    """(..., k, P) float -- packed overlap Hessians at overlaps ``delta`` (..., k) [m] from
    ``coefficients`` (..., k, 3, P + 1) (:func:`hessian_coefficients`: a numerator
    quadratic in delta per entry, the denominator last)."""
    D = np.asarray(delta, dtype=float)[..., None, None] ** _POWERS
    num = (D @ coefficients)[..., 0, :]
    return num[..., :-1] / num[..., -1:]


def hess_delta_tangent(
    plan: TangentHessian, delta: np.ndarray, *, exact: bool = True
) -> np.ndarray:
    """Overlap Hessians (..., k, 6, 6) of eqs. (9)-(10) from a :class:`TangentHessian` at
    overlaps ``delta`` (..., k) [m] -- :func:`hess_delta` with ``L_Abar`` of
    :func:`finger_curvature_under_load`, in the closed form of
    :func:`hessian_coefficients` (``exact=False``: the undeformed tip, delta = 0 in
    L_Abar).  Symmetric to the bit."""
    d = np.asarray(delta, dtype=float)
    H = packed_hessians(hessian_coefficients(plan), d if exact else np.zeros_like(d))
    return H[..., packed_indices(6)[2]]


def hess_delta_planar(
    p: np.ndarray, N: np.ndarray, kappa_Abar: np.ndarray, kappa_B: np.ndarray
) -> np.ndarray:
    """Overlap Hessians of a planar grasp, Corollary 4.5 (eq. 11), in curvature form.

    Eq. (11) multiplied through by ``kappa_Abar kappa_B`` so that flat bodies
    (curvature 0, radius inf) need no limits::

        D^2 delta = 1/(kA + kB) [[kA kB (N N^T - I),       kA (1 - kB rho) J N        ],
                                  [kA (1 - kB rho) (J N)^T, (1 + kA rho)(1 - kB rho)]]

    with ``kA = 1/r_Abar``, ``kB = 1/r_B``, ``rho = -p.N``, ``J = [[0, 1], [-1, 0]]``.

    Parameters
    ----------
    p, N : (k, 2) float
        In-plane contact points [m] relative to the origin and inward unit normals.
    kappa_Abar : (..., k) float [1/m]
        In-plane curvature of the compressed fingers, ``1/(r_A - delta)``.
    kappa_B : (k,) float [1/m]
        In-plane curvature of the part (0 where flat).

    Returns
    -------
    (..., k, 3, 3) float
        Hessians over (x, y, theta).
    """
    kA = np.asarray(kappa_Abar, dtype=float)
    kB = np.broadcast_to(np.asarray(kappa_B, dtype=float), kA.shape)
    s = kA + kB
    if np.any(s <= 0):
        raise ContactError(
            "relative curvature is not positive: a concave surface is tighter "
            "than the body pressed into it, or flat on flat",
            expected="1/r_A + 1/r_B > 0",
        )
    rho = -np.einsum("ki,ki->k", p, N)
    JN = np.stack([N[:, 1], -N[:, 0]], axis=-1)
    nn_minus_i = N[:, :, None] * N[:, None, :] - np.eye(2)
    c11 = kA * kB / s
    c12 = kA * (1.0 - kB * rho) / s
    c22 = (1.0 + kA * rho) * (1.0 - kB * rho) / s
    H = np.zeros(kA.shape + (3, 3))
    H[..., :2, :2] = c11[..., None, None] * nn_minus_i
    H[..., :2, 2] = c12[..., None] * JN
    H[..., 2, :2] = H[..., :2, 2]
    H[..., 2, 2] = c22
    return H


def hess_delta_pad(p: np.ndarray, N: np.ndarray) -> np.ndarray:
    """Overlap Hessians of flat pads on flat faces (docs/equations.md, "Flat pads").

    The overlap of a pad is measured at its centre c = p, fixed in space, against the
    part's face moving with x -> R x + d: ``delta = (R n) . (R p + d - c)`` with n = -N the
    outward normal; to second order

        D^2 delta = [[O, N_hat], [N_hat^T, (N p^T)_s - (N . p) I]]

    Parameters
    ----------
    p : (k, 3) float [m]
        Pad centres relative to the body origin.
    N : (k, 3) float
        Inward unit normals.

    Returns
    -------
    (k, 6, 6) float
    """
    k = len(p)
    H = np.zeros((k, 6, 6))
    Nh = hat(N)
    H[:, :3, 3:] = Nh
    H[:, 3:, :3] = np.swapaxes(Nh, -1, -2)
    outer = N[:, :, None] * p[:, None, :]
    H[:, 3:, 3:] = sym(outer) - np.einsum("ki,ki->k", N, p)[:, None, None] * np.eye(3)
    return H


def hess_delta_line(
    p: np.ndarray,
    N: np.ndarray,
    axis: np.ndarray,
    R: np.ndarray,
    kappa_B: np.ndarray | None = None,
    length: np.ndarray | None = None,
) -> np.ndarray:
    """Overlap Hessians of line contacts: a cylinder (radius R_A, curvature ``kA = 1/R_A``
    across the line; inf for a flat tip such as a V-block's face) on a face straight along the
    line (curvature ``kappa_B = 1/R_B`` across, signed: < 0 a hole; 0 or None a flat
    face), both straight along the unit axis a (docs/equations.md "Line contacts").

    The overlap is measured in the slice through the line's centre p.  At p, with
    ``b = N x a``, ``s = kappa_A + kappa_B > 0`` and the twist written about p, its
    Hessian is the planar eq. (11) across the line and the face's turning along it:

        H0 = [[-(kA kB / s) b b^T,            (kA / s) b a^T - a b^T],
              [((kA / s) b a^T - a b^T)^T,    (1 / s) a a^T         ]]

    and about the origin ``J^T H0 J`` plus ``(N . p) I - (N p^T)_s`` in the rotations
    (J: the twist about p of one about the origin, the second-order term: the lever of
    the pad's :func:`hess_delta_pad`).  For a flat face this is the pad's plus
    ``R_A a a^T`` (rolling about the axis is a sphere's of R_A; tilting across it none:
    the line's tilt spring).  A line of ``length`` L averaged as Winkler slices adds the
    skew about N, ``-(L^2 / 12) (kA kB / s) N N^T``: slices at s along the line move
    sideways by ``s omega . N`` and lose ``(s omega . N)^2 kA kB / (2 s)`` of overlap.

    Parameters
    ----------
    p : (k, 3) float [m]
        Line centres relative to the body origin.
    N : (k, 3) float
        Inward unit normals.
    axis : (k, 3) float
        Unit axes, in the tangent planes.
    R : (k,) float [m]
        Tip radii R_A (inf: a flat tip, on a curved face only).
    kappa_B : (k,) float [1/m] or None
        Curvatures of the part across the line (signed, 0: flat; None: all flat).
    length : (k,) float [m] or None
        Line lengths (None: no skew term).

    Returns
    -------
    (k, 6, 6) float
    """
    H = hess_delta_pad(p, N)
    R = np.asarray(R, float)
    aa = axis[:, :, None] * axis[:, None, :]
    if kappa_B is None or not np.any(kappa_B):  # flat faces: the pad's plus R_A a a^T
        H[:, 3:, 3:] += R[:, None, None] * aa
        return H
    kA, kB = 1.0 / R, np.asarray(kappa_B, float)
    s = kA + kB
    b = cross(N, axis)
    Ttt = -(kA * kB / s)[:, None, None] * b[:, :, None] * b[:, None, :]
    Ttr = -(kB / s)[:, None, None] * b[:, :, None] * axis[:, None, :]  # (kA/s - 1) b a^T
    Trr = aa / s[:, None, None]
    if length is not None:
        NN = N[:, :, None] * N[:, None, :]
        Trr = Trr - (np.asarray(length, float) ** 2 / 12.0 * kA * kB / s)[:, None, None] * NN
    ph = hat(p)
    mix = Ttr - Ttt @ ph  # J = [[I, -p_hat], [0, I]]
    H[:, :3, :3] += Ttt
    H[:, :3, 3:] += mix
    H[:, 3:, :3] += np.swapaxes(mix, -1, -2)
    H[:, 3:, 3:] += Trr + ph @ Ttr - np.swapaxes(Ttr, -1, -2) @ ph - ph @ Ttt @ ph
    return sym(H)


def tilt_rows(
    N: np.ndarray,
    line_axis: np.ndarray | None = None,
    pad_axis: np.ndarray | None = None,
    bases: np.ndarray | None = None,
) -> np.ndarray:
    """(..., k, 2, 6) float -- a contact's tilts as rows over the DOF: a pad's rotations
    about the two tangent axes of its face, ``[0, t_j]`` (a rectangular pad's, ``pad_axis``
    (k, 3) finite: about its side w's direction a and about ``N x a``); a line
    contact's (``line_axis`` (k, 3) finite) one rotation about ``N x a``, the in-plane
    axis across the line, and a zero row (the tilting springs act on them).  ``N`` (...,
    k, 3): leading axes are variants of a fixture; ``bases``: their
    :func:`fixstiff.geometry.surface.tangent_bases` when known."""
    from fixstiff.geometry.surface import tangent_bases

    T = (tangent_bases(N) if bases is None else bases.copy()).reshape(N.shape[:-1] + (2, 3))
    if pad_axis is not None:
        rect = np.isfinite(pad_axis).all(axis=-1)
        if rect.any():  # np.cross costs more than the rest: only where there is one
            a = np.nan_to_num(pad_axis)
            T[..., rect, 0, :] = a[rect]
            T[..., rect, 1, :] = cross(N, a)[..., rect, :]
    if line_axis is not None:
        line = np.isfinite(line_axis).all(axis=-1)
        if line.any():
            across = cross(N, np.nan_to_num(line_axis))
            T[..., line, 0, :] = across[..., line, :]
            T[..., line, 1, :] = 0.0
    rows = np.zeros(N.shape[:-1] + (2, 6))
    rows[..., 3:] = T
    return rows
