"""Deflection of the part under load wrenches (Section VI, Example 8).

The twist of the part under an external wrench is ``qdot = K^-1 w`` and a part point x
moves by ``v + omega x (x - origin)``.  The *maximal deflection* is the largest such
displacement over the part's points.  Friction only stiffens a frictionless grasp
(Section VIII), so by eq. (24) the frictionless worst-case displacement over unit wrenches
bounds the frictional one: the numbers here are conservative when friction is present.
:class:`FrictionalDeflection` is the frictional response itself (docs/equations.md
"Friction").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class Deflection:
    """Response of the part to one load case.

    Attributes
    ----------
    name : str
    wrench : (n,) float [N, N·m]
    twist : (n,) float [m, rad]
        ``K^-1 w`` in DOF order.
    max_point_deflection : float [m]
        Largest displacement over the part's points.
    max_point : (3,) float [m]
        Where it occurs (body frame).
    contact_forces : (k,) float [N] or None
        Contact forces under the load, from the nonlinear equilibrium of the unilateral
        contacts (0: lifted off).
    contact_forces_linear : (k,) float [N] or None
        To first order: ``F_i + f'_i grad delta_i . qdot`` (negative: would pull).
    lifted_off : tuple of str
        Contacts that held at the base state and carry no force under the load.
    lift_off_factor : float or None
        Smallest multiple of the load at which a contact lifts off (None: none up to
        1000 x; NaN: not searched, ``analyze(lift_off_search=False)``); at or below 1 the
        fixture does not hold the part under this load.
    nonlinear_twist : (n,) float [m, rad] or None
        Displacement under the load from the nonlinear solve.
    nonlinear_max_point_deflection : float [m] or None
        Largest point displacement for ``nonlinear_twist``.
    nonlinear_max_point : (3,) float [m] or None
    first_lift_off : str or None
        The contact that lifts off first as the load grows to ``lift_off_factor``.
    escaped : bool
        No equilibrium under the load: the contacts cannot hold it.
    pad_tilt_margin : (k,) float or None
        Per flat pad and line contact the edge-lift margin under the load, e.g. a circular
        pad's ``1 - 3 |M| / (F a)`` (< 0: its edge lifts; ``analysis.pad_tilt_margin``);
        NaN for other contacts.
    """

    name: str
    wrench: np.ndarray
    twist: np.ndarray
    max_point_deflection: float
    max_point: np.ndarray
    contact_forces: np.ndarray | None = None
    contact_forces_linear: np.ndarray | None = None
    lifted_off: tuple[str, ...] = ()
    lift_off_factor: float | None = None
    nonlinear_twist: np.ndarray | None = None
    nonlinear_max_point_deflection: float | None = None
    nonlinear_max_point: np.ndarray | None = None
    first_lift_off: str | None = None
    escaped: bool = False
    pad_tilt_margin: np.ndarray | None = None

    @property
    def holds(self) -> bool:
        """The fixture holds the part under this load: an equilibrium exists and no
        contact lifts off."""
        return not self.escaped and not self.lifted_off


@dataclass(frozen=True)
class FrictionalDeflection:
    """Linear frictional response of the part to one load case, without slip
    (docs/equations.md "Friction").

    Attributes
    ----------
    name : str
    twist : (n,) float [m, rad]
        ``(K + K_t)^-1 w`` from the base state.
    max_point_deflection : float [m]
    max_point : (3,) float [m]
    tangential_forces : (k, 2) float [N]
        ``k_t W_t^T dq`` along each contact's tangents (0 for frictionless contacts).
    normal_forces : (k,) float [N]
        ``F_n + f'_n g . dq``.
    slip_margin : (k,) float
        ``1 - |f_t| / (mu f_n)`` (< 0: slips); NaN for frictionless contacts and
        contacts without force.
    slip_factor : float or None
        Smallest multiple of the load at which a contact slips (None: none does).
    first_slip : str or None
        That contact.
    after_slip : fixstiff.kernel.SlipPath or None
        When a contact slips under the load: the load followed past slip (sliding
        contacts carry mu f_n): whether the fixture still holds, and its deflection.
    slipped : tuple of str
        The contacts that slip on that path, in order.
    """

    name: str
    twist: np.ndarray
    max_point_deflection: float
    max_point: np.ndarray
    tangential_forces: np.ndarray
    normal_forces: np.ndarray
    slip_margin: np.ndarray
    slip_factor: float | None
    first_slip: str | None
    after_slip: Any = None
    slipped: tuple[str, ...] = ()

    @property
    def slips(self) -> bool:
        """A contact slips under the load (slip factor <= 1)."""
        return self.slip_factor is not None and self.slip_factor <= 1.0


def full_twist(twist: np.ndarray, planar: bool) -> np.ndarray:
    """(…, 6) twist (v, omega) from a planar (x, y, theta) or 3-D twist."""
    twist = np.asarray(twist, dtype=float)
    if not planar:
        return twist
    out = np.zeros(twist.shape[:-1] + (6,))
    out[..., [0, 1, 5]] = twist
    return out


def point_displacements(twist6: np.ndarray, points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """u : (..., M, 3) float [m] -- ``v + omega x (x - origin)`` for each point."""
    v, w = twist6[..., None, :3], twist6[..., None, 3:]
    r = np.asarray(points, dtype=float) - origin
    return v + np.cross(w, r)


def point_features(points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """X : (10, M) float -- quadratic features of the points with ``|v + w x r|^2 =
    coefficients(t) @ X`` (:func:`_coefficients`), r = points - origin [m]."""
    r = np.asarray(points, float) - origin
    x, y, z = r.T
    return np.vstack([np.ones_like(x), x, y, z, x * x, y * y, z * z, x * y, x * z, y * z])


def _coefficients(t6: np.ndarray) -> np.ndarray:
    """(n, 10) coefficients with ``|v + w x r|^2 = |v|^2 + 2 r.(v x w) + |w|^2 |r|^2 -
    (w.r)^2 = C @ X`` for twists t6 (n, 6) [m, rad]."""
    v, w = t6[:, :3], t6[:, 3:]
    w2 = np.sum(w * w, axis=1)
    wx, wy, wz = w.T
    return np.column_stack(
        [
            np.sum(v * v, axis=1),
            2.0 * np.cross(v, w),
            w2 - wx * wx,
            w2 - wy * wy,
            w2 - wz * wz,
            -2 * wx * wy,
            -2 * wx * wz,
            -2 * wy * wz,
        ]
    )


#: Twists per block of the pruned maximum in :func:`max_displacement`.
PRUNE_BLOCK = 128
#: Relative slack of the pruning test: the quadratic form of :func:`_coefficients` is
#: exact only to round-off, so near-ties are kept and decided by the direct formula.
PRUNE_SLACK = 1e-9


def max_displacement(t6: np.ndarray, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``max_m |v + w x r_m|`` over the points for twists t6 (n, 6) [m, rad].

    Parameters
    ----------
    t6 : (n, 6) float [m, rad]
    X : (10, M) float
        :func:`point_features` of the points (rows 1-3 are r = x - origin).

    Returns
    -------
    d : (n,) float [m]
        The maximal displacement.
    index : (n,) int
        The point where it occurs (the first of exact ties).

    ``d_m(t) = |B_m t|`` with ``B_m = [I, -r_m^]`` is a seminorm, so for unit twists u, u0
    (rotations weighted by ``l = max |r|``) ``|d_m(u) - d_m(u0)| <= ||B_m|| |u - u0|`` and
    ``||B_m|| = sqrt(1 + |r_m|^2 / l^2)``.  In a block of twists around u0 a point can be
    the farthest only if ``d_m(u0) + ||B_m|| eps >= min_i d_m*(u_i)`` (m* the farthest at
    u0, eps the block's largest ``|u_i - u0|``); the maximum is then taken over those
    candidates with the direct formula ``|v + w x r|``.
    """
    t6 = np.atleast_2d(np.asarray(t6, float))
    r = X[1:4].T
    r2 = X[4] + X[5] + X[6]
    ell = float(np.sqrt(r2.max())) or 1.0
    L = np.sqrt(1.0 + r2 / ell**2)
    wt = np.r_[np.ones(3), np.full(3, ell)]
    out = np.empty(len(t6))
    arg = np.empty(len(t6), dtype=np.intp)
    for i in range(0, len(t6), PRUNE_BLOCK):
        t = t6[i : i + PRUNE_BLOCK]
        size = np.linalg.norm(t * wt, axis=1)
        u = t / np.where(size > 0, size, 1.0)[:, None]
        u0 = u[len(u) // 2]
        d0 = np.sqrt(np.maximum(_coefficients(u0[None]) @ X, 0.0))[0]
        eps = float(np.max(np.linalg.norm((u - u0) * wt, axis=1)))
        m_star = int(np.argmax(d0))
        lower = np.sqrt(np.maximum(_coefficients(u) @ X[:, m_star], 0.0)).min()
        keep = np.flatnonzero(d0 + L * eps >= lower * (1.0 - PRUNE_SLACK))
        q = _coefficients(t) @ X[:, keep]
        near = (q >= q.max(axis=1, keepdims=True) * (1.0 - PRUNE_SLACK)).any(axis=0)
        keep = keep[near]
        disp = t[:, None, :3] + np.cross(t[:, None, 3:], r[keep][None, :, :])
        d = np.linalg.norm(disp, axis=-1)
        j = np.argmax(d, axis=1)
        out[i : i + PRUNE_BLOCK] = d[np.arange(len(t)), j]
        arg[i : i + PRUNE_BLOCK] = keep[j]
    return out, arg


def describe_motion(twist: np.ndarray, planar: bool, origin: np.ndarray, l_c: float) -> str:
    """Describe a (scaled or unscaled) twist in words: a translation, a rotation about an
    axis through a point, or a screw.

    The twist's rotation part is compared with its translation over the length l_c; a
    twist counts as a pure translation or rotation when the other part is below 2 %.
    """
    t6 = full_twist(np.asarray(twist, float), planar)
    v, w = t6[:3], t6[3:]
    nv, nw = np.linalg.norm(v), np.linalg.norm(w) * l_c
    if nw <= 0.02 * nv:
        return f"translation along {_axis_words(v)}"
    # axis through the point closest to the origin: r = w x v / |w|^2
    r = np.cross(w, v) / np.dot(w, w) + np.asarray(origin, float)
    pitch = np.dot(w, v) / np.dot(w, w)
    through = (
        "the origin"
        if np.linalg.norm(r - origin) <= 0.02 * l_c
        else "(" + ", ".join(f"{x * 1e3:.3g}" for x in r[: 2 if planar else 3]) + ") mm"
    )
    axis = _axis_words(w)
    if abs(pitch) <= 0.02 * l_c:
        return f"rotation about {axis} through {through}"
    return f"screw about {axis} through {through} (pitch {pitch * 1e3:.3g} mm/rad)"


def _axis_words(u: np.ndarray) -> str:
    u = u / np.linalg.norm(u)
    k = int(np.argmax(np.abs(u)))
    if abs(u[k]) >= 0.999:
        return "xyz"[k]
    return "(" + ", ".join(f"{x:.3f}" for x in u) + ")"
