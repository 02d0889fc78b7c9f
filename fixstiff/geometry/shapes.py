"""Analytic part shapes: exact closest points, normals and principal curvatures.

Shapes are axis-aligned in the body frame and centred on ``center`` (default the body
origin).  3-D shapes: :class:`Sphere`, :class:`Ellipsoid`, :class:`Box`, :class:`Cylinder`
(axis z).  Planar shapes are slabs in the x-y plane, flat across the slab (Section V-C):
:class:`Disk`, :class:`Ellipse`, :class:`ArcPolygon`; they return points with z = 0,
normals (nx, ny, 0) and radii ``(r_inplane, inf)`` with directions (in-plane tangent, ez).

Closeness criteria of :meth:`Shape.locate`:

* a point farther than ``max_distance`` (default ``DEFAULT.on_surface *
  characteristic_length``) from the surface is refused (planar shapes: in-plane distance;
  the z coordinate of the point is ignored);
* a point whose closest surface point lies within ``edge_margin`` (default: the same
  ``DEFAULT.on_surface * characteristic_length``) of an edge, corner, rim or polygon
  vertex is refused, because the normal or the curvature is not defined there.  For the box
  and the cylinder this distance is measured along the surface to the edge; for a polygon
  it is the straight distance to the vertex.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from functools import lru_cache
from typing import Any, ClassVar

import numpy as np

from fixstiff.errors import GeometryError
from fixstiff.geometry.surface import (
    ManyPoints,
    SurfacePoint,
    _norms,
    tangent_bases,
    tangent_basis,
)
from fixstiff.linalg import eigh
from fixstiff.numerics import SMALL_BATCH, pow_many
from fixstiff.tolerances import DEFAULT
from fixstiff.vocabulary import ShapeType

_EX, _EY, _EZ = np.eye(3)
_INF2 = np.array([math.inf, math.inf])
_N_SAMPLES = 4096  # dense samples for smooth shapes: the max-deflection error is ~1e-6 l_c
_N_ARC = 1025  # samples per polygon arc (odd: includes the midpoint); error ~1e-6 r
_MAX_BISECT = 2200  # enough for bisection of doubles to reach adjacent floats
_MAX_NEWTON = 200  # monotone Newton: ~log2 of the bracket's scale steps, then quadratic
_MAX_POLISH = 16  # ulps from Newton's last iterate to the sign change of G


def _mm(x: float) -> str:
    return f"{x * 1e3:.3g} mm"


def _mm_point(p: np.ndarray) -> str:
    return "(" + ", ".join(f"{v * 1e3:.4g}" for v in p) + ") mm"


def _number(value: Any, field: str) -> float:
    """A length in metres as a float; unit strings are read by :mod:`fixstiff.io`."""
    if isinstance(value, (str, bytes)):
        raise GeometryError(
            "must be a number in metres",
            field=field,
            value=value,
            expected="a float [m] (unit strings belong in fixture files)",
        )
    try:
        return float(value)
    except (TypeError, ValueError):
        raise GeometryError(
            "must be a number in metres", field=field, value=value, expected="a float [m]"
        ) from None


def _vector(value: Any, n: int, field: str) -> np.ndarray:
    """(n,) float [m] from a sequence of numbers."""
    if isinstance(value, (str, bytes)) or np.ndim(value) != 1 or len(value) != n:
        raise GeometryError(
            f"must be {n} numbers in metres",
            field=field,
            value=value,
            expected=f"a sequence of {n} floats [m]",
        )
    return np.array([_number(x, f"{field}[{i}]") for i, x in enumerate(value)])


def _positive_length(value: Any, field: str) -> float:
    x = _number(value, field)
    if not x > 0.0:
        raise GeometryError(
            f"must be positive, got {_mm(x)}",
            field=field,
            value=value,
            expected="a positive length such as 5 mm",
        )
    return x


def _positive_lengths(value: Any, n: int, field: str) -> np.ndarray:
    v = _vector(value, n, field)
    for i, x in enumerate(v):
        if not x > 0.0:
            raise GeometryError(
                f"must be positive, got {_mm(x)}",
                field=f"{field}[{i}]",
                value=value,
                expected="a positive length such as 5 mm",
            )
    return v


class Shape(ABC):
    """An analytic part surface.

    Attributes
    ----------
    center : (3,) float [m]
        Centre of the shape in the body frame (z = 0 for planar shapes).
    planar : bool
        True for slabs in the x-y plane (planar fixtures).
    type_name : str
        The ``type`` of the shape in fixture files.
    """

    type_name: ClassVar[str]
    planar: ClassVar[bool]
    #: True where :meth:`locate_many` computes with arrays (not a loop over ``locate``):
    #: worth calling for a handful of points.
    bulk: ClassVar[bool] = False
    #: True where the surface has edges, corners or vertices (:meth:`_feature` may name
    #: one); False for the smooth closed surfaces.
    edges: ClassVar[bool] = True
    center: np.ndarray

    @property
    @abstractmethod
    def characteristic_length(self) -> float:
        """l : float [m] -- half the bounding-box diagonal (planar shapes: in-plane)."""

    @abstractmethod
    def sample_points(self) -> np.ndarray:
        """Points on the surface (M, 3) [m] whose largest displacement under a small rigid
        motion bounds that of any point of the part (the part's maximal deflection)."""

    @abstractmethod
    def _closest(
        self, p: np.ndarray, field: str
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Closest surface point of local point ``p``: (q, inward normal, radii, dirs)."""

    @abstractmethod
    def _feature(self, q: np.ndarray, margin: float) -> str | None:
        """Name of the edge/corner/vertex within ``margin`` of local surface point ``q``."""

    def _local(self, point: Any, field: str) -> np.ndarray:
        try:
            p = None if isinstance(point, str) else np.asarray(point, dtype=float)
        except (TypeError, ValueError):
            p = None
        sizes = (2, 3) if self.planar else (3,)
        if p is None or p.shape not in [(n,) for n in sizes] or not np.all(np.isfinite(p)):
            raise GeometryError(
                "not a point",
                field=field,
                value=point,
                expected=f"{' or '.join(map(str, sizes))} finite coordinates [m]",
            )
        p3 = np.zeros(3)
        p3[: p.size] = p
        p3 -= self.center
        if self.planar:
            p3[2] = 0.0  # a slab is flat across its thickness: z does not matter
        return p3

    def locate(
        self,
        point: Any,
        *,
        field: str = "point",
        max_distance: float | None = None,
        edge_margin: float | None = None,
    ) -> SurfacePoint:
        """Project a point onto the surface and return the local contact geometry.

        Parameters
        ----------
        point : (3,) float [m]
            A point in the body frame (planar shapes also accept (2,)).
        field : str
            Path of the point in the fixture description, for error messages.
        max_distance : float [m], optional
            Largest accepted distance from the surface; default
            ``DEFAULT.on_surface * characteristic_length``.
        edge_margin : float [m], optional
            Points whose projection is this close to an edge, corner, rim or vertex are
            refused; default ``DEFAULT.on_surface * characteristic_length``.

        Returns
        -------
        SurfacePoint
            Closest surface point, inward unit normal, signed principal radii (sorted by
            magnitude, smallest first) and directions, distance, ``source="shape:<type>"``.

        Raises
        ------
        GeometryError
            Bad point, too far from the surface, near an edge/corner/vertex, or at a point
            with no unique closest surface point (a sphere's centre, a cylinder's axis).
        """
        tol = DEFAULT.on_surface * self.characteristic_length
        max_distance = tol if max_distance is None else max_distance
        edge_margin = tol if edge_margin is None else edge_margin
        p = self._local(point, field)
        q, normal, radii, dirs = self._closest(p, field)
        dist = float(np.linalg.norm(p - q))
        return self._accepted(
            point, q, q + self.center, normal, radii, dirs, dist, field, max_distance, edge_margin
        )

    def _accepted(
        self,
        point: Any,
        q: np.ndarray,
        on_surface: np.ndarray,
        normal: np.ndarray,
        radii: np.ndarray,
        dirs: np.ndarray,
        dist: float,
        field: str,
        max_distance: float,
        edge_margin: float,
    ) -> SurfacePoint:
        """:meth:`locate`'s checks of a projection (closest point ``q`` local,
        ``on_surface`` in the body frame, distance ``dist``): too far from the surface, or
        at an edge, corner or vertex."""
        if dist > max_distance:
            raise GeometryError(
                f"point is {_mm(dist)} from the surface of the {self.type_name}",
                field=field,
                value=point,
                expected=f"a point on the surface (within {_mm(max_distance)})",
                hint=f"the nearest surface point is {_mm_point(on_surface)}",
            )
        feature = self._feature(q, edge_margin)
        if feature is not None:
            raise GeometryError(
                f"point is {feature} of the {self.type_name}",
                field=field,
                value=point,
                expected=f"a point at least {_mm(edge_margin)} from any edge, corner or vertex",
                hint="the normal or the curvature is not defined there; move the "
                "contact onto a smooth part of the surface",
            )
        return SurfacePoint(
            point=on_surface,
            normal=normal,
            radii=radii,
            directions=dirs,
            distance=dist,
            source=f"shape:{self.type_name}",
        )

    def accepted_many(self, many: ManyPoints, max_distance: float) -> list[SurfacePoint | None]:
        """:meth:`locate_entry`'s SurfacePoint of every entry of a one-dimensional
        :meth:`locate_many` answer that passes its checks, found by one vectorised test
        (``ok``, within ``max_distance``, on a shape without edges); None where
        :meth:`locate_entry` must look at the entry (it answers or raises).  The same
        numbers (rows of ``many``'s arrays) and source."""
        if self.edges:
            return [None] * len(many.ok)
        good = (many.ok & (many.distance <= max_distance)).tolist()
        source = f"shape:{self.type_name}"
        dist = many.distance.tolist()
        return [
            SurfacePoint(
                point=many.point[i],
                normal=many.normal[i],
                radii=many.radii[i],
                directions=many.directions[i],
                distance=dist[i],
                source=source,
            )
            if g
            else None
            for i, g in enumerate(good)
        ]

    def locate_entry(
        self,
        many: ManyPoints,
        i: int,
        point: Any,
        *,
        field: str = "point",
        max_distance: float | None = None,
        edge_margin: float | None = None,
    ) -> SurfacePoint:
        """:meth:`locate` of ``point`` from entry ``i`` of :meth:`locate_many`'s answer for
        it: the same SurfacePoint and the same checks (distance, edges) with the same
        errors; where the entry is not ``ok`` the scalar :meth:`locate` answers (or
        raises)."""
        if not many.ok[i]:
            return self.locate(
                point, field=field, max_distance=max_distance, edge_margin=edge_margin
            )
        tol = DEFAULT.on_surface * self.characteristic_length
        max_distance = tol if max_distance is None else max_distance
        edge_margin = tol if edge_margin is None else edge_margin
        return self._accepted(
            point,
            many.point[i] - self.center,
            many.point[i].copy(),
            many.normal[i].copy(),
            many.radii[i].copy(),
            many.directions[i].copy(),
            float(many.distance[i]),
            field,
            max_distance,
            edge_margin,
        )

    def locate_many(self, points: Any) -> ManyPoints:
        """:meth:`locate` of many points at once, without the distance limit and the edge
        check.

        Parameters
        ----------
        points : (..., 3) float [m]
            Points in the body frame (planar shapes ignore z, as ``locate`` does).

        Returns
        -------
        ManyPoints
            Arrays with the leading dimensions of ``points``; entry by entry what
            ``locate(p, max_distance=inf)`` returns, to round-off.  ``ok`` is False where
            the point has no unique closest surface point or is not finite (numbers NaN):
            the scalar ``locate`` raises the GeometryError there.  Sphere and ellipsoid
            compute all entries as arrays; other shapes loop over the scalar projection.
        """
        P, lead = _points_array(points)
        out = _empty_many(len(P))
        for i, p in enumerate(P):
            if not np.all(np.isfinite(p)):
                continue
            local = self._local(p, "point")
            try:
                q, normal, radii, dirs = self._closest(local, "point")
            except GeometryError:  # no unique closest point (a disk's centre, an axis)
                continue
            out["point"][i] = q + self.center
            out["normal"][i], out["radii"][i], out["directions"][i] = normal, radii, dirs
            out["distance"][i] = float(np.linalg.norm(local - q))
            out["ok"][i] = True
        return _many(out, lead)

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._params().items())
        return f"{type(self).__name__}({args})"

    def _params(self) -> dict[str, Any]:
        return {"center": self.center.tolist()}


def _points_array(points: Any) -> tuple[np.ndarray, tuple[int, ...]]:
    """(k, 3) float points and the leading dimensions of ``points`` (..., 3)."""
    try:
        P = None if isinstance(points, (str, bytes)) else np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        P = None
    if P is None or P.ndim < 1 or P.shape[-1] != 3:
        raise GeometryError(
            "not an array of points",
            field="points",
            value=points,
            expected="an array (..., 3) of coordinates [m]",
        )
    return P.reshape(-1, 3), P.shape[:-1]


def _empty_many(k: int) -> dict[str, np.ndarray]:
    return {
        "point": np.full((k, 3), np.nan),
        "normal": np.full((k, 3), np.nan),
        "radii": np.full((k, 2), np.nan),
        "directions": np.full((k, 2, 3), np.nan),
        "distance": np.full(k, np.nan),
        "ok": np.zeros(k, dtype=bool),
    }


def _many(out: dict[str, np.ndarray], lead: tuple[int, ...]) -> ManyPoints:
    """ManyPoints with leading dimensions ``lead``; entries not ok set to NaN."""
    ok = out["ok"]
    fields = {}
    for name, v in out.items():
        if name != "ok":
            v = np.where(ok.reshape((-1,) + (1,) * (v.ndim - 1)), v, np.nan)
        fields[name] = v.reshape(lead + v.shape[1:])
    return ManyPoints(**fields)


def _center(center: Any, planar: bool) -> np.ndarray:
    if center is None:
        return np.zeros(3)
    n = 2 if planar and hasattr(center, "__len__") and len(center) == 2 else 3
    c = np.zeros(3)
    c[:n] = _vector(center, n, "center")
    if planar and c[2] != 0.0:
        raise GeometryError(
            "a planar shape lies in the plane z = 0",
            field="center[2]",
            value=center,
            expected="z = 0 or an (x, y) centre",
        )
    return c


# ---------------------------------------------------------------------------- 3-D shapes


class Sphere(Shape):
    """Sphere of ``radius`` [m] about ``center``."""

    type_name = ShapeType.SPHERE
    planar = False
    bulk = True
    edges = False

    def __init__(self, radius: Any, center: Any = None) -> None:
        self.radius = _positive_length(radius, "radius")
        self.center = _center(center, False)

    @property
    def characteristic_length(self) -> float:
        return math.sqrt(3.0) * self.radius

    def sample_points(self) -> np.ndarray:
        return self.center + self.radius * _fibonacci_sphere(_N_SAMPLES)

    def _closest(self, p, field):
        d = np.linalg.norm(p)
        if d == 0.0:
            raise GeometryError(
                "point is at the centre of the sphere: no unique closest surface point",
                field=field,
                value=p + self.center,
            )
        u = p / d
        normal = -u
        return self.radius * u, normal, np.full(2, self.radius), tangent_basis(normal)

    def locate_many(self, points: Any) -> ManyPoints:
        """:meth:`Shape.locate_many` as arrays; ``ok`` is False at the centre (no unique
        closest point) and for points that are not finite."""
        P, lead = _points_array(points)
        p = P - self.center
        d = _norms(p)
        ok = np.isfinite(d) & (d > 0.0)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = p / d[:, None]
        normal = -u
        q = self.radius * u
        out = {
            "point": q + self.center,
            "normal": normal,
            "radii": np.full((len(p), 2), self.radius),
            "directions": tangent_bases(np.where(ok[:, None], normal, _EZ)),
            "distance": _norms(p - q),
            "ok": ok,
        }
        return _many(out, lead)

    def _feature(self, q, margin):
        return None

    def _params(self):
        return {"radius": self.radius, **super()._params()}


class Ellipsoid(Shape):
    """Ellipsoid ``sum (x_i / a_i)^2 = 1`` with ``semi_axes`` a (3,) [m] about ``center``."""

    type_name = ShapeType.ELLIPSOID
    planar = False
    bulk = True
    edges = False

    def __init__(self, semi_axes: Any, center: Any = None) -> None:
        self.semi_axes = _positive_lengths(semi_axes, 3, "semi_axes")
        self.center = _center(center, False)

    @property
    def characteristic_length(self) -> float:
        return float(np.linalg.norm(self.semi_axes))

    def sample_points(self) -> np.ndarray:
        return self.center + self.semi_axes * _fibonacci_sphere(_N_SAMPLES)

    def _closest(self, p, field):
        a = self.semi_axes
        q = _closest_on_ellipsoid(a, p)
        grad = q / a**2  # half the gradient of sum x^2/a^2 - 1: outward
        g = np.linalg.norm(grad)
        normal = -grad / g
        radii, dirs = _principal(np.diag(1.0 / a**2) / g, normal)
        return q, normal, radii, dirs

    def locate_many(self, points: Any) -> ManyPoints:
        """:meth:`Shape.locate_many` as arrays (Eberly's root by a vectorised monotone
        Newton, docs/equations.md "Closest point on an ellipsoid"; the curvatures as
        ``_principal``'s, batched).  ``ok`` is False for points with a zero coordinate
        (where Eberly's method reduces the dimension: the axis planes, the centre, the
        interior points near it whose closest point leaves the plane), should the Newton
        iterate leave the bracket or not settle (``locate`` then bisects), and for points
        that are not finite."""
        P, lead = _points_array(points)
        a = self.semi_axes
        p = P - self.center
        order = np.argsort(-a, kind="stable")
        e = a[order]
        y = np.abs(p[:, order])
        ok = np.all(np.isfinite(p) & (p != 0.0), axis=1)
        y = np.where(ok[:, None], y, e)  # harmless stand-ins, reset to NaN at the end
        z = y / e
        g = (z[:, 0] * z[:, 0] + z[:, 1] * z[:, 1] + z[:, 2] * z[:, 2]) - 1.0
        r = (e / e[-1]) ** 2
        if len(p) < SMALL_BATCH:  # the scalar iteration per point: the same root, faster
            # Newton per point in floats, with the brackets' ends of all points at once;
            # the polish of all of them in one array pass (the scalar walk takes ~14
            # evaluations of G per point here, more than the array pass's ~25 calls)
            n = r * z
            rl = r.tolist()
            roots, newton = [], []
            for ni, zi, gi, hi in zip(n.tolist(), z, g.tolist(), _upper_ends(n, g).tolist()):
                it = _newton_steps(tuple(zip(ni, rl)), float(zi[-1]) - 1.0, hi)
                newton.append(it is not None)
                roots.append(_bisect_root(r, zi, gi) if it is None else it)
            s = np.array(roots)
            if any(newton):
                s[newton] = _polish_many(n[newton], r, s[newton])
        else:
            s, converged = _newton_roots(r, z, g)
            ok &= converged | (g == 0.0)
        on = (g == 0.0)[:, None]  # on the surface already
        x_sorted = np.where(on, y, r * y / (s[:, None] + r))
        x = np.empty_like(x_sorted)
        x[:, order] = x_sorted
        q = np.where(p < 0.0, -x, x)
        grad = q / a**2  # half the gradient of sum x^2/a^2 - 1: outward
        gn = _norms(grad)
        normal = -grad / gn[:, None]
        shape_op = np.zeros((len(p), 3, 3))
        shape_op[:, [0, 1, 2], [0, 1, 2]] = (1.0 / a**2) / gn[:, None]
        radii, dirs = _principal_many(shape_op, normal)
        out = {
            "point": q + self.center,
            "normal": normal,
            "radii": radii,
            "directions": dirs,
            "distance": _norms(p - q),
            "ok": ok,
        }
        return _many(out, lead)

    def _feature(self, q, margin):
        return None

    def _params(self):
        return {"semi_axes": self.semi_axes.tolist(), **super()._params()}


def _principal(shape_op: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal radii and directions from a 3x3 shape operator (restricted to the tangent
    plane of ``normal``); sorted by curvature magnitude, largest first."""
    t = tangent_basis(normal)
    m = t @ shape_op @ t.T
    kappa, vecs = np.linalg.eigh(0.5 * (m + m.T))
    order = np.argsort(-np.abs(kappa))
    kappa, vecs = kappa[order], vecs[:, order]
    with np.errstate(divide="ignore"):
        radii = np.where(kappa == 0.0, math.inf, 1.0 / kappa)
    dirs = vecs.T @ t
    if np.dot(np.cross(dirs[0], dirs[1]), normal) < 0.0:  # right-handed with the normal
        dirs[1] = -dirs[1]
    return radii, dirs


def _principal_many(shape_op: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_principal` of k shape operators (k, 3, 3) at normals (k, 3): radii (k, 2)
    and directions (k, 2, 3), by the same operations batched (stacked matmul, eigh)."""
    t = tangent_bases(normal)
    m = t @ shape_op @ np.swapaxes(t, -1, -2)
    # numpy.linalg.eigh's LAPACK call without its checks (~5 us): locate_many's shape
    # operators are finite (stand-ins where a point is bad)
    kappa, vecs = eigh(0.5 * (m + np.swapaxes(m, -1, -2)))
    # argsort(-|kappa|) of two: swap only when the second is strictly larger (it is stable)
    swap = np.abs(kappa[:, 1]) > np.abs(kappa[:, 0])
    kappa = np.where(swap[:, None], kappa[:, ::-1], kappa)
    vecs = np.where(swap[:, None, None], vecs[:, :, ::-1], vecs)
    with np.errstate(divide="ignore"):
        radii = np.where(kappa == 0.0, math.inf, 1.0 / kappa)
    dirs = np.swapaxes(vecs, -1, -2) @ t
    d0, d1 = dirs[:, 0], dirs[:, 1]
    handed = (
        (d0[:, 1] * d1[:, 2] - d0[:, 2] * d1[:, 1]) * normal[:, 0]
        + (d0[:, 2] * d1[:, 0] - d0[:, 0] * d1[:, 2]) * normal[:, 1]
        + (d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]) * normal[:, 2]
    )
    dirs[:, 1] = np.where((handed < 0.0)[:, None], -d1, d1)  # right-handed with the normal
    return radii, dirs


class Box(Shape):
    """Rectangular box with full edge lengths ``size`` (3,) [m] about ``center``."""

    type_name = ShapeType.BOX
    planar = False

    def __init__(self, size: Any, center: Any = None) -> None:
        self.size = _positive_lengths(size, 3, "size")
        self.center = _center(center, False)

    @property
    def characteristic_length(self) -> float:
        return 0.5 * float(np.linalg.norm(self.size))

    def sample_points(self) -> np.ndarray:
        # |displacement| is convex in position, so its maximum is at a corner
        h = 0.5 * self.size
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        return self.center + signs * h

    def _closest(self, p, field):
        h = 0.5 * self.size
        if np.all(np.abs(p) <= h):
            i = int(np.argmin(h - np.abs(p)))
            q = p.copy()
            q[i] = math.copysign(h[i], p[i])
        else:
            q = np.clip(p, -h, h)
        i = int(np.argmin(h - np.abs(q)))
        normal = -math.copysign(1.0, q[i]) * np.eye(3)[i]
        d1, d2 = np.delete(np.eye(3), i, axis=0)
        if np.dot(np.cross(d1, d2), normal) < 0.0:  # right-handed with the normal
            d2 = -d2
        return q, normal, _INF2.copy(), np.vstack([d1, d2])

    def _feature(self, q, margin):
        h = 0.5 * self.size
        faces = [
            f"{'+' if q[i] >= 0 else '-'}{'xyz'[i]}" for i in range(3) if h[i] - abs(q[i]) <= margin
        ]
        if len(faces) == 2:
            return f"on the edge between faces {faces[0]} and {faces[1]}"
        if len(faces) == 3:
            return f"on the corner where faces {faces[0]}, {faces[1]} and {faces[2]} meet"
        return None

    def _params(self):
        return {"size": self.size.tolist(), **super()._params()}


class Cylinder(Shape):
    """Solid cylinder of ``radius`` and ``height`` [m] with flat caps, axis z, about
    ``center``."""

    type_name = ShapeType.CYLINDER
    planar = False

    def __init__(self, radius: Any, height: Any, center: Any = None) -> None:
        self.radius = _positive_length(radius, "radius")
        self.height = _positive_length(height, "height")
        self.center = _center(center, False)

    @property
    def characteristic_length(self) -> float:
        return math.sqrt(2.0 * self.radius**2 + 0.25 * self.height**2)

    def sample_points(self) -> np.ndarray:
        # the rims are the extreme points of the cylinder
        t = np.linspace(0.0, 2.0 * math.pi, _N_SAMPLES // 2, endpoint=False)
        ring = np.column_stack([self.radius * np.cos(t), self.radius * np.sin(t)])
        hz = 0.5 * self.height
        top = np.column_stack([ring, np.full(len(t), hz)])
        bottom = np.column_stack([ring, np.full(len(t), -hz)])
        return self.center + np.vstack([top, bottom])

    def _closest(self, p, field):
        r, hz = self.radius, 0.5 * self.height
        s = math.hypot(p[0], p[1])
        if s <= r and abs(p[2]) <= hz:  # inside: nearest of side and caps
            on_side = r - s <= hz - abs(p[2])
            qs, qz = (r, p[2]) if on_side else (s, math.copysign(hz, p[2]))
        else:
            qs, qz = min(s, r), float(np.clip(p[2], -hz, hz))
            on_side = qs == r and abs(qz) < hz
        if on_side:
            if s == 0.0:
                raise GeometryError(
                    "point is on the axis of the cylinder: no unique closest surface point",
                    field=field,
                    value=p + self.center,
                )
            u = np.array([p[0] / s, p[1] / s, 0.0])
            q = np.array([r * u[0], r * u[1], qz])
            dirs = np.vstack([[u[1], -u[0], 0.0], _EZ])  # circumferential, axial
            return q, -u, np.array([r, math.inf]), dirs
        scale = qs / s if s > 0.0 else 0.0
        q = np.array([p[0] * scale, p[1] * scale, qz])
        normal = -math.copysign(1.0, qz) * _EZ
        d2 = _EY if normal[2] > 0 else -_EY
        return q, normal, _INF2.copy(), np.vstack([_EX, d2])

    def _feature(self, q, margin):
        s = math.hypot(q[0], q[1])
        if self.radius - s <= margin and 0.5 * self.height - abs(q[2]) <= margin:
            cap = "+z" if q[2] >= 0 else "-z"
            return f"on the rim between the side and the {cap} cap"
        return None

    def _params(self):
        return {"radius": self.radius, "height": self.height, **super()._params()}


# ------------------------------------------------------------------------- planar shapes


class PlanarShape(Shape):
    """A slab in the x-y plane, flat across its thickness."""

    planar = True

    @abstractmethod
    def _closest2(self, p: np.ndarray, field: str) -> tuple[np.ndarray, np.ndarray, float]:
        """Closest boundary point of in-plane local point ``p`` (2,): (q, inward normal
        (2,), signed in-plane radius)."""

    def _closest(self, p, field):
        q2, n2, r = self._closest2(p[:2], field)
        normal = np.array([n2[0], n2[1], 0.0])
        tangent = np.array([-n2[1], n2[0], 0.0])
        return (
            np.array([q2[0], q2[1], 0.0]),
            normal,
            np.array([r, math.inf]),
            np.vstack([tangent, _EZ]),
        )

    @property
    def characteristic_length(self) -> float:
        s = self.sample_points()[:, :2]
        return 0.5 * float(np.linalg.norm(s.max(axis=0) - s.min(axis=0)))

    def _feature(self, q, margin):
        return None


class Disk(PlanarShape):
    """Planar disk of ``radius`` [m] about ``center``."""

    type_name = ShapeType.DISK

    def __init__(self, radius: Any, center: Any = None) -> None:
        self.radius = _positive_length(radius, "radius")
        self.center = _center(center, True)

    @property
    def characteristic_length(self) -> float:
        return math.sqrt(2.0) * self.radius

    def sample_points(self) -> np.ndarray:
        t = np.linspace(0.0, 2.0 * math.pi, _N_SAMPLES, endpoint=False)
        return self.center + self.radius * np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)])

    def _closest2(self, p, field):
        d = np.linalg.norm(p)
        if d == 0.0:
            raise GeometryError(
                "point is at the centre of the disk: no unique closest boundary point",
                field=field,
                value=p,
            )
        u = p / d
        return self.radius * u, -u, self.radius

    def _params(self):
        return {"radius": self.radius, **super()._params()}


class Ellipse(PlanarShape):
    """Planar ellipse ``(x/a)^2 + (y/b)^2 = 1`` with ``semi_axes`` (a, b) [m]."""

    type_name = ShapeType.ELLIPSE

    def __init__(self, semi_axes: Any, center: Any = None) -> None:
        self.semi_axes = _positive_lengths(semi_axes, 2, "semi_axes")
        self.center = _center(center, True)

    @property
    def characteristic_length(self) -> float:
        return float(np.linalg.norm(self.semi_axes))

    def sample_points(self) -> np.ndarray:
        t = np.linspace(0.0, 2.0 * math.pi, _N_SAMPLES, endpoint=False)
        a, b = self.semi_axes
        return self.center + np.column_stack([a * np.cos(t), b * np.sin(t), np.zeros_like(t)])

    def _closest2(self, p, field):
        a = self.semi_axes
        q = _closest_on_ellipsoid(a, p)
        grad = q / a**2
        g = np.linalg.norm(grad)
        # curvature of the ellipse: 1 / (a^2 b^2 |grad|^3), with grad = (x/a^2, y/b^2)
        radius = (a[0] * a[1]) ** 2 * g**3
        return q, -grad / g, float(radius)

    def _params(self):
        return {"semi_axes": self.semi_axes.tolist(), **super()._params()}


class ArcPolygon(PlanarShape):
    """Planar polygon whose edges are straight segments or circular arcs.

    Parameters
    ----------
    vertices : (n, 2) float [m]
        Vertices relative to ``center``, n >= 3, in either orientation.
    edge_radii : (n,) float [m], optional
        Signed radius of edge i, from vertex i to vertex i+1 (mod n): ``inf`` straight,
        positive an arc bulging outward (convex), negative an arc bulging inward
        (concave).  Each arc is the shorter one through its two vertices (at most a
        semicircle), so ``|r| >= chord / 2``.  Default: all straight.
    center : (2,) float [m], optional
    """

    type_name = ShapeType.ARC_POLYGON

    def __init__(self, vertices: Any, edge_radii: Any = None, center: Any = None) -> None:
        self.center = _center(center, True)
        self.vertices = _vertices(vertices)
        n = len(self.vertices)
        if edge_radii is None:
            edge_radii = [math.inf] * n
        elif np.ndim(edge_radii) == 0:
            edge_radii = [edge_radii] * n
        self.edge_radii = _vector(edge_radii, n, "edge_radii")
        x, y = self.vertices.T
        area2 = float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))
        if area2 == 0.0:
            raise GeometryError(
                "the vertices enclose no area",
                field="vertices",
                value=vertices,
                expected="a polygon with non-zero area",
            )
        self._orientation = 1.0 if area2 > 0 else -1.0  # +1 counter-clockwise
        self._edges = [self._edge(i) for i in range(n)]
        s = self.sample_points()[:, :2]
        self._lc = 0.5 * float(np.linalg.norm(s.max(axis=0) - s.min(axis=0)))

    @property
    def characteristic_length(self) -> float:
        return self._lc

    def _edge(self, i: int) -> dict[str, Any]:
        a = self.vertices[i]
        b = self.vertices[(i + 1) % len(self.vertices)]
        r = float(self.edge_radii[i])
        chord = float(np.linalg.norm(b - a))
        if chord == 0.0:
            raise GeometryError(
                f"vertices {i} and {(i + 1) % len(self.vertices)} coincide",
                field="vertices",
                value=self.vertices.tolist(),
            )
        t = (b - a) / chord
        n_out = self._orientation * np.array([t[1], -t[0]])
        edge = {"a": a, "b": b, "r": r, "t": t, "n_out": n_out, "chord": chord}
        if math.isinf(r):
            return edge
        if r == 0.0 or abs(r) < 0.5 * chord * (1.0 - 1e-12):
            raise GeometryError(
                f"an arc of radius {_mm(abs(r))} cannot join vertices {_mm(chord)} apart",
                field=f"edge_radii[{i}]",
                value=r,
                expected=f"|r| >= {_mm(0.5 * chord)} (half the chord) or inf",
            )
        mid = 0.5 * (a + b)
        w = math.copysign(1.0, r) * n_out  # from the chord towards the arc
        h = math.sqrt(max(r * r - 0.25 * chord * chord, 0.0))
        edge.update(mid=mid, w=w, c=mid - h * w, R=abs(r))
        return edge

    def sample_points(self) -> np.ndarray:
        pts = [self.vertices]
        for e in self._edges:
            if "c" in e:
                # the arc's midpoint is in direction w from its centre: half the sweep is
                # the angle from a to w (robust for semicircles, where a and b are opposite)
                ua, w = (e["a"] - e["c"]) / e["R"], e["w"]
                sweep = 2.0 * math.atan2(ua[0] * w[1] - ua[1] * w[0], float(np.dot(ua, w)))
                start = math.atan2(ua[1], ua[0])
                ang = start + np.linspace(0.0, sweep, _N_ARC)
                pts.append(e["c"] + e["R"] * np.column_stack([np.cos(ang), np.sin(ang)]))
        p = np.vstack(pts)
        return self.center + np.column_stack([p, np.zeros(len(p))])

    def _closest2(self, p, field):
        # min keeps the first of equally close edges
        candidates = [
            _closest_on_arc(e, p) if "c" in e else _closest_on_segment(e, p) for e in self._edges
        ]
        return min(candidates, key=lambda qnr: float(np.linalg.norm(p - qnr[0])))

    def _feature(self, q, margin):
        d = np.linalg.norm(self.vertices - q[:2], axis=1)
        i = int(np.argmin(d))
        if d[i] <= margin:
            n = len(self.vertices)
            return (
                f"at vertex {i} {_mm_point(self.vertices[i] + self.center[:2])}, where "
                f"edges {(i - 1) % n} and {i} meet"
            )
        return None

    def _params(self):
        return {
            "vertices": self.vertices.tolist(),
            "edge_radii": self.edge_radii.tolist(),
            **super()._params(),
        }


def _vertices(value: Any) -> np.ndarray:
    if isinstance(value, np.ndarray):
        value = value.tolist()
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) < 3:
        raise GeometryError(
            "a polygon needs at least 3 vertices",
            field="vertices",
            value=value,
            expected="a list of [x, y] points",
        )
    return np.array([_vector(v, 2, f"vertices[{i}]") for i, v in enumerate(value)])


def _closest_on_segment(e: dict[str, Any], p: np.ndarray):
    s = float(np.clip(np.dot(p - e["a"], e["t"]), 0.0, e["chord"]))
    return e["a"] + s * e["t"], -e["n_out"], math.inf


def _closest_on_arc(e: dict[str, Any], p: np.ndarray):
    v = p - e["c"]
    d = float(np.linalg.norm(v))
    u = v / d if d > 0.0 else e["w"]  # the arc's centre: every arc point is equally far
    q = e["c"] + e["R"] * u
    if np.dot(q - e["mid"], e["w"]) < 0.0:  # off the (minor) arc: nearest end
        da, db = np.linalg.norm(p - e["a"]), np.linalg.norm(p - e["b"])
        q = e["a"] if da <= db else e["b"]
        u = (q - e["c"]) / e["R"]
    # convex: centre inside, inward normal towards it; concave: centre outside
    return q, -math.copysign(1.0, e["r"]) * u, e["r"]


# ------------------------------------------------------------- closest point on ellipsoid


def _robust_length(v: np.ndarray) -> float:
    m = float(np.max(np.abs(v)))
    return 0.0 if m == 0.0 else m * float(np.linalg.norm(v / m))


def _bisect_root(r: np.ndarray, z: np.ndarray, g: float) -> float:
    """Root s of ``sum (r_i z_i / (s + r_i))^2 = 1`` (Eberly 2013, GetRoot), by bisection
    down to adjacent floats; ``r`` ends with 1 (the smallest axis).  The reference for
    :func:`_newton_root`, which the locator uses."""
    n = r * z
    s0 = float(z[-1]) - 1.0
    s1 = 0.0 if g < 0.0 else _robust_length(n) - 1.0
    s = 0.0
    # plain floats, not 3-element arrays: the same IEEE operations in the same order (a
    # left-to-right sum, as numpy's for so few), so the same root, ~10x faster
    terms = tuple(zip(n.tolist(), r.tolist()))
    for _ in range(_MAX_BISECT):
        s = 0.5 * (s0 + s1)
        if s in (s0, s1):
            break
        g = sum((ni / (s + ri)) ** 2 for ni, ri in terms) - 1.0
        if g > 0.0:
            s0 = s
        elif g < 0.0:
            s1 = s
        else:
            break
    return s


def _newton_root(r: np.ndarray, z: np.ndarray, g: float) -> float:
    """The root of :func:`_bisect_root` by Newton's method from the left end of Eberly's
    bracket (docs/equations.md "Closest point on an ellipsoid"): ``G(s) = sum (n_i / (s +
    r_i))^2 - 1`` is convex and decreasing on ``s > -1``, so from a point where G >= 0 the
    iterates rise monotonically to the root without passing it; they stop when a step no
    longer moves s (a few ulps from the bisection's root).  Bisection takes over should
    round-off ever push an iterate out of the bracket."""
    s = _newton_iterate(r, z, g)
    if s is None:
        return _bisect_root(r, z, g)
    return _polish(tuple(zip((r * z).tolist(), r.tolist())), s)


def _newton_iterate(r: np.ndarray, z: np.ndarray, g: float) -> float | None:
    """:func:`_newton_root`'s Newton iterate before the polish, or None where the
    bisection takes over (an iterate out of the bracket, no settling)."""
    n = r * z
    s1 = 0.0 if g < 0.0 else _robust_length(n) - 1.0
    return _newton_steps(tuple(zip(n.tolist(), r.tolist())), float(z[-1]) - 1.0, s1)


def _newton_steps(terms: tuple[tuple[float, float], ...], s: float, s1: float) -> float | None:
    """:func:`_newton_iterate`'s iteration in floats from ``s`` in the bracket ``[s, s1]``
    (``terms``: the pairs (n_i, r_i))."""
    for _ in range(_MAX_NEWTON):
        Gs, dG = -1.0, 0.0
        for ni, ri in terms:
            u = ni / (s + ri)
            Gs += u * u
            dG -= 2.0 * u * u / (s + ri)
        nxt = s - Gs / dG if Gs > 0.0 and dG < 0.0 else s
        if nxt == s:
            return s
        if not s < nxt <= s1:
            return None
        s = nxt
    return None


def _polish(terms: tuple[tuple[float, float], ...], s: float) -> float:
    """The adjacent floats near Newton's iterate ``s`` where G changes sign, whose
    midpoint the bisection returns -- the same float wherever G is monotone over floats
    near the root and resolves them (``terms``: the pairs (n_i, r_i))."""

    def G(s: float) -> float:  # as _bisect_root sums it, so that the two agree in sign
        return sum((ni / (s + ri)) ** 2 for ni, ri in terms) - 1.0

    Gs = G(s)
    if Gs == 0.0:
        return s
    lo, hi = s, s
    for _ in range(_MAX_POLISH):
        if Gs > 0.0:
            lo, hi = hi, math.nextafter(hi, math.inf)
            Gs = G(hi)
            if Gs <= 0.0:
                return hi if Gs == 0.0 else 0.5 * (lo + hi)
        else:
            lo, hi = math.nextafter(lo, -math.inf), lo
            Gs = G(lo)
            if Gs >= 0.0:
                return lo if Gs == 0.0 else 0.5 * (lo + hi)
    # no sign change within a few ulps: G is flat to its round-off there (s near 0, whose
    # ulps are far finer than G's resolution), and every such float is a root as good as
    # the bisection's
    return s


#: |s| from which _polish_many steps over floats by their bit patterns: 16 ulps from
#: there neither reach 0 (the patterns' order turns at the sign) nor the subnormals.
_POLISH_GRID_MIN = 1e-290
#: The ulp offsets of _polish_many's grid.
_POLISH_STEPS = np.arange(-_MAX_POLISH, _MAX_POLISH + 1)


def _polish_many(n: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """:func:`_polish` of k Newton iterates ``s`` (k,) at once (``n`` (k, 3), ``r`` (3,)):
    G on the 2 _MAX_POLISH + 1 floats around each iterate in one evaluation (the floats
    by their bit patterns, consecutive integers for floats of one sign), then the scalar
    walk's answer read off: the first float in G's direction at s where G reaches 0 or
    changes sign.  The same G (:func:`_G_many`) at the same floats, so the same roots;
    an iterate below ``_POLISH_GRID_MIN`` or not finite is polished by :func:`_polish`."""
    s = np.asarray(s, dtype=float)
    root = s.copy()
    grid = np.isfinite(s) & (np.abs(s) >= _POLISH_GRID_MIN)
    idx: slice | np.ndarray = slice(None)
    if grid.all():  # the usual case: no scalar walks, no gathers
        si, ni = s, n
    else:
        for i in np.flatnonzero(~grid):
            root[i] = _polish(tuple(zip(n[i].tolist(), r.tolist())), float(s[i]))
        idx = np.flatnonzero(grid)
        if not grid.any():
            return root
        si, ni = s[idx], n[idx]
    # one ulp up is pattern + 1 for positive floats, pattern - 1 for negative ones
    bits = si.view(np.int64)[:, None] + np.where(si > 0.0, 1, -1)[:, None] * _POLISH_STEPS
    F = bits.view(np.float64)  # (m, 33): F[:, _MAX_POLISH + j] is j ulps above s
    G = _G_many(ni[:, None, :], r, F)
    c = _MAX_POLISH
    G0 = G[:, c]
    up = G0 > 0.0
    # the walk's j-th float (j = 1..16) and the one before it, in its direction
    at = np.where(up[:, None], F[:, c + 1 :], F[:, c - 1 :: -1])
    prev = np.where(up[:, None], F[:, c:-1], F[:, c:0:-1])
    Gat = np.where(up[:, None], G[:, c + 1 :], G[:, c - 1 :: -1])
    stop = np.where(up[:, None], Gat <= 0.0, Gat >= 0.0)
    j = np.argmax(stop, axis=1)
    rows = np.arange(len(si))
    a, b, Gj = at[rows, j], prev[rows, j], Gat[rows, j]
    lo, hi = np.where(up, b, a), np.where(up, a, b)
    found = np.where(Gj == 0.0, a, 0.5 * (lo + hi))
    root[idx] = np.where(G0 == 0.0, si, np.where(stop[rows, j], found, si))
    return root


def _G_many(n: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """G(s) as :func:`_polish`'s ``G`` sums it (left to right, each term by libm's pow as
    Python's ``** 2``: x * x differs from it by an ulp at times), for ``s`` (...) and
    ``n`` (..., 3) broadcasting against it."""
    t = pow_many(n / (s[..., None] + r), 2.0)
    return ((t[..., 0] + t[..., 1]) + t[..., 2]) - 1.0


def _upper_ends(n: np.ndarray, g: np.ndarray) -> np.ndarray:
    """(k,) -- the right ends ``|n| - 1`` of Eberly's brackets (0 inside, ``g < 0``), as
    :func:`_robust_length` computes them per point (``_norms`` sums as its
    ``np.linalg.norm`` does), for ``n = r z`` (k, 3)."""
    mx = np.max(np.abs(n), axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(g < 0.0, 0.0, np.where(mx == 0.0, 0.0, mx * _norms(n / mx[:, None])) - 1.0)


def _newton_roots(r: np.ndarray, z: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_newton_root` of k entries at once: ``r`` (3,) the shape's, ``z`` (k, 3) and
    ``g`` (k,) the points'.  Every entry takes the same operations as the scalar
    iteration (each stops updating once its step no longer moves it), so the roots are
    the scalar's.  Returns the roots (k,) and whether each converged inside the bracket
    (False: the scalar falls back to bisection there)."""
    n = r * z
    k = len(g)
    s = z[:, -1] - 1.0
    s1 = _upper_ends(n, g)
    ok = np.ones(k, dtype=bool)
    # the entries still iterating, compacted (idx: where they are in the output)
    idx = np.arange(k)
    cols = [n[:, i].copy() for i in range(3)]
    sa, s1a = s.copy(), s1
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        for _ in range(_MAX_NEWTON):
            if idx.size == 0:
                break
            Gs = np.full(idx.size, -1.0)
            dG = np.zeros(idx.size)
            for i in range(3):
                d = sa + r[i]
                u = cols[i] / d
                Gs = Gs + u * u
                dG = dG - 2.0 * u * u / d
            nxt = np.where((Gs > 0.0) & (dG < 0.0), sa - Gs / dG, sa)
            done = nxt == sa
            bad = ~done & ~((sa < nxt) & (nxt <= s1a))
            ok[idx[bad]] = False
            s[idx] = nxt
            move = ~(done | bad)
            if not move.all():
                idx, sa, s1a = idx[move], nxt[move], s1a[move]
                cols = [c[move] for c in cols]
            else:
                sa = nxt
        ok[idx] = False  # not settled in _MAX_NEWTON steps
        # polish to where G changes sign, as _newton_root
        root = s.copy()
        root[ok] = _polish_many(n[ok], r, s[ok])
    return root, ok


def _closest_sorted(e: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Closest point to ``y >= 0`` on the ellipsoid/ellipse with semi-axes ``e``, sorted
    descending (Eberly, "Distance from a point to an ellipse, an ellipsoid, or a
    hyperellipsoid", 2013): reduces to lower dimension where coordinates vanish."""
    k = len(e)
    if k == 1:
        return e.copy()
    if y[-1] > 0.0:
        zero = np.flatnonzero(y[:-1] == 0.0)
        if zero.size:  # the closest point keeps that coordinate 0 (e sorted descending)
            keep = np.delete(np.arange(k), zero[0])
            x = np.zeros(k)
            x[keep] = _closest_sorted(e[keep], y[keep])
            return x
        z = y / e
        g = float(np.sum(z * z)) - 1.0
        if g == 0.0:
            return y.copy()
        r = (e / e[-1]) ** 2
        s = _newton_root(r, z, g)
        return r * y / (s + r)
    # y[-1] == 0: the closest point may leave the plane (interior points near the centre)
    denom = e[:-1] ** 2 - e[-1] ** 2
    numer = e[:-1] * y[:-1]
    if np.all(numer < denom):
        xde = numer / denom
        discr = 1.0 - float(np.sum(xde * xde))
        if discr > 0.0:
            return np.append(e[:-1] * xde, e[-1] * math.sqrt(discr))
    return np.append(_closest_sorted(e[:-1], y[:-1]), 0.0)


def _closest_on_ellipsoid(a: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Exact closest point on ``sum (x_i/a_i)^2 = 1`` to ``p`` (any dimension 2 or 3)."""
    p = np.asarray(p, dtype=float)[: len(a)]
    order = np.argsort(-a, kind="stable")
    x_sorted = _closest_sorted(a[order], np.abs(p[order]))
    x = np.empty_like(x_sorted)
    x[order] = x_sorted
    return np.where(p < 0.0, -x, x)


@lru_cache(maxsize=4)
def _fibonacci_sphere(n: int) -> np.ndarray:
    """``n`` nearly uniform unit vectors (n, 3) (Fibonacci lattice), including the poles'
    neighbourhoods and, by construction, dense enough for max-deflection bounds.  Cached
    (every analysis of a sphere or ellipsoid asks for the same lattice) and read-only."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = math.pi * (3.0 - math.sqrt(5.0)) * i
    s = np.sqrt(1.0 - z * z)
    pts = np.column_stack([s * np.cos(phi), s * np.sin(phi), z])
    out = np.vstack([pts, np.eye(3), -np.eye(3)])  # the axis points are extreme points
    out.flags.writeable = False
    return out
