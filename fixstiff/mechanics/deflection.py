"""Deflection of the part under load wrenches (Section VI, Example 8).

The twist of the part under an external wrench is ``qdot = K^-1 w`` and a part point x
moves by ``v + omega x (x - origin)``.  The *maximal deflection* is the largest such
displacement over the part's points.  Friction only stiffens a frictionless grasp
(Section VIII), so by eq. (24) the frictionless worst-case displacement over unit wrenches
bounds the frictional one: the numbers here are conservative when friction is present.
"""

from __future__ import annotations

from dataclasses import dataclass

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
        Contact forces under the load, to first order: ``F_i + f'_i grad delta_i . qdot``.
        A force at or below zero means the fixel lifts off and the linearised answer no
        longer holds.
    """

    name: str
    wrench: np.ndarray
    twist: np.ndarray
    max_point_deflection: float
    max_point: np.ndarray
    contact_forces: np.ndarray | None = None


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


def deflect(
    K: np.ndarray,
    wrench: np.ndarray,
    points: np.ndarray,
    origin: np.ndarray,
    planar: bool,
    name: str = "",
    *,
    forces: np.ndarray | None = None,
    df: np.ndarray | None = None,
    grad: np.ndarray | None = None,
) -> Deflection:
    """Twist and maximal point deflection under one wrench; K must be positive definite.

    With the preload ``forces`` (k,) [N], contact stiffnesses ``df`` (k,) [N/m] and overlap
    gradients ``grad`` (k, n), also the contact forces under the load (to first order).
    """
    twist = np.linalg.solve(K, wrench)
    u = np.linalg.norm(point_displacements(full_twist(twist, planar), points, origin), axis=-1)
    i = int(np.argmax(u))
    loaded = None if forces is None else forces + df * (grad @ twist)
    return Deflection(
        name, np.asarray(wrench, float), twist, float(u[i]), np.asarray(points[i]), loaded
    )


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
