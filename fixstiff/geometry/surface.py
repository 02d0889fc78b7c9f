"""Local surface geometry at a contact: the common currency of shapes, meshes and files.

Analytic shapes (:mod:`fixstiff.geometry.shapes`), meshes (:mod:`fixstiff.geometry.mesh`)
and explicitly described contacts all produce a :class:`SurfacePoint`; the stiffness core
only ever sees these.  Anything that can locate contacts on a part is a :class:`Surface`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class Surface(Protocol):
    """A part's surface: analytic shape, mesh or CAD model.

    Attributes
    ----------
    characteristic_length : float [m]
        The part's size (half its bounding-box diagonal or the like): the default l_c and
        the scale of the on-surface tolerance.
    """

    @property
    def characteristic_length(self) -> float: ...

    def locate(
        self, point: Any, *, field: str = ..., max_distance: float | None = None
    ) -> SurfacePoint:
        """The contact geometry at the surface point closest to ``point`` (3,) [m];
        farther than ``max_distance`` [m] is refused (GeometryError)."""
        ...

    def sample_points(self) -> np.ndarray:
        """Points (M, 3) [m] over which the maximal deflection is taken."""
        ...


@dataclass(frozen=True)
class SurfacePoint:
    """Contact geometry of the part at one point.

    Attributes
    ----------
    point : (3,) float [m]
        The point on the part's surface, in the body frame (before subtracting the origin).
    normal : (3,) float
        Inward unit normal N of the part (points into the part, Section II).
    radii : (2,) float [m]
        Signed principal radii of curvature of the part: positive where convex, negative
        where concave, ``inf`` where flat (docs/equations.md, Errata: signs).
    directions : (2, 3) float
        Unit principal directions belonging to ``radii``; orthogonal to ``normal`` and to
        each other.
    distance : float [m]
        Distance from the requested point to the surface (0 for explicit geometry).
    source : str
        Where the geometry came from: ``explicit``, ``shape:<type>``, ``mesh`` or
        ``step:<face type>`` (a CAD face: ``step:cylinder``, ``step:bspline``, ...).
    fit : dict
        Diagnostics of how the geometry was obtained (mesh fits: residual, neighbourhood
        radius, vertex count, degree; CAD faces: face number, face type, (u, v)); empty for
        analytic shapes.
    """

    point: np.ndarray
    normal: np.ndarray
    radii: np.ndarray
    directions: np.ndarray
    distance: float = 0.0
    source: str = "explicit"
    fit: dict[str, Any] = field(default_factory=dict)

    @property
    def curvature_matrix(self) -> np.ndarray:
        """L : (3, 3) float [1/m] -- the curvature matrix (Weingarten map) of Section III-B,
        ``sum_k (1/r_k) d_k d_k^T``; zero along the normal."""
        return curvature_matrix(self.radii, self.directions)


@dataclass(frozen=True)
class ManyPoints:
    """Contact geometry of a part at many points at once (``Shape.locate_many``).

    Each entry is what :meth:`Shape.locate` returns for that point in its
    :class:`SurfacePoint`, without the distance limit and the edge check; where ``ok`` is
    False the vectorised method does not apply (a degenerate point, see the shape's
    ``locate_many``), the entry's numbers are NaN and the caller asks the scalar
    ``locate`` instead (which answers or raises the proper GeometryError).

    Attributes
    ----------
    point : (..., 3) float [m]
        Closest surface point, body frame.
    normal : (..., 3) float
        Inward unit normal.
    radii : (..., 2) float [m]
        Signed principal radii, in ``locate``'s order (largest curvature first).
    directions : (..., 2, 3) float
        Unit principal directions belonging to ``radii``, right-handed with the normal.
    distance : (...) float [m]
        Distance from the requested point to the surface.
    ok : (...) bool
        True where the entry was computed here; False: use the scalar ``locate``.
    """

    point: np.ndarray
    normal: np.ndarray
    radii: np.ndarray
    directions: np.ndarray
    distance: np.ndarray
    ok: np.ndarray


def curvature_matrix(radii: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Curvature matrix from signed principal radii and directions.

    Parameters
    ----------
    radii : (..., 2) float [m]
        Signed principal radii (``inf`` for flat).
    directions : (..., 2, 3) float
        Orthonormal principal directions on the tangent plane.

    Returns
    -------
    L : (..., 3, 3) float [1/m]
        ``sum_k d_k d_k^T / r_k`` (Section III-B).
    """
    kappa = 1.0 / np.asarray(radii, dtype=float)
    d = np.asarray(directions, dtype=float)
    return (np.swapaxes(d, -1, -2) * kappa[..., None, :]) @ d


def tangent_basis(normal: np.ndarray) -> np.ndarray:
    """Two unit vectors (2, 3) spanning the plane orthogonal to ``normal``, right-handed
    with it (t1 x t2 = normal)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    # helper x (or y) crossed with n, written out: np.cross costs ~20 us on 3-vectors
    t1 = np.array([0.0, -n[2], n[1]]) if abs(n[0]) < 0.9 else np.array([n[2], 0.0, -n[0]])
    t1 /= np.linalg.norm(t1)
    t2 = np.array(
        [n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2], n[0] * t1[1] - n[1] * t1[0]]
    )
    return np.vstack([t1, t2])


def _norms(v: np.ndarray) -> np.ndarray:
    """Row norms of (k, 3) v, summed in the order ``np.linalg.norm`` of one row sums."""
    return np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])


def tangent_bases(normals: np.ndarray) -> np.ndarray:
    """(k, 2, 3) -- :func:`tangent_basis` of each of k normals (k, 3) in one pass, to the
    bit (the same operations on whole columns, written into one array: ``np.stack`` costs
    ~4 us a call on a handful of rows)."""
    N = np.asarray(normals, dtype=float).reshape(-1, 3)
    n = N / _norms(N)[:, None]
    n0, n1, n2 = n[:, 0], n[:, 1], n[:, 2]
    out = np.empty((len(n), 2, 3))
    t1 = out[:, 0]
    # helper x crossed with n, [0, -n2, n1]; helper y's [n2, 0, -n0] where |n0| >= 0.9
    x = np.abs(n0) < 0.9
    t1[:, 0] = np.where(x, 0.0, n2)
    t1[:, 1] = np.where(x, -n2, 0.0)
    t1[:, 2] = np.where(x, n1, -n0)
    t1 /= _norms(t1)[:, None]
    a0, a1, a2 = t1[:, 0], t1[:, 1], t1[:, 2]
    out[:, 1, 0] = n1 * a2 - n2 * a1
    out[:, 1, 1] = n2 * a0 - n0 * a2
    out[:, 1, 2] = n0 * a1 - n1 * a0
    return out
