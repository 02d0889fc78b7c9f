"""Regions a fixel may move over while a layout is optimised (``fixstiff optimize``).

Each region maps a vector of design variables ``x`` (bounded, some integer) to a point on
the part's surface and says how far that point is outside the region (0: inside), so
the optimiser (:mod:`fixstiff.optimize`) searches a box of variables and every point it
tries is a surface point the ordinary pipeline locates:

* :class:`PointsRegion` -- a list of candidate points, snapped onto the part when read;
  one integer variable, the candidate's index.
* :class:`BoxRegion` -- the surface inside an axis-aligned box: the variables are a point
  of the box, moved onto the nearest surface point (:func:`fixstiff.geometry.snap.snap`);
  where that point leaves the box the layout is infeasible, by the distance outside
  over l (the part's characteristic length).
* :class:`MeshFaceRegion` -- the triangles of a mesh connected to the fixel's triangle
  whose inward normals are within an angle of the fixel's normal; the variables are
  tangent-plane coordinates at the fixel, mapped to the nearest point of those triangles,
  so every trial point lies on the face.
* :class:`SurfaceFaceRegion` -- the same on an analytic shape or a STEP part: the
  tangent-plane point is moved onto the nearest surface point, and a point whose normal
  is more than the angle from the fixel's is infeasible, by the excess angle [rad].  On a
  convex shape the points whose normals lie within an angle of a given normal form one
  connected patch (the Gauss map of a convex surface is monotone), so no connectivity
  test is needed there.

Pure geometry over the part's locator; no I/O.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fixstiff.errors import FixstiffError, GeometryError
from fixstiff.geometry.snap import snap
from fixstiff.geometry.surface import tangent_basis
from fixstiff.vocabulary import RegionType

#: Bisection steps that find how far a face reaches along a tangent direction (the
#: reach is then known to 2^-40 of the part's size).
_REACH_STEPS = 40
#: Coarse steps along a tangent direction before the bisection (a face narrower than
#: 1/64 of the search length between two crossings could be missed).
_REACH_SCAN = 64


@dataclass(frozen=True)
class Placement:
    """A trial point of a region.

    Attributes
    ----------
    point : (3,) float [m] or None
        The surface point (None when none could be placed: an edge, a corner).
    violation : float
        How far the point is outside the region (dimensionless; 0 inside): a distance
        over l, an angle in rad, or 1 where no point could be placed.
    reason : str
        Why the point is outside the region (empty inside).
    """

    point: np.ndarray | None
    violation: float = 0.0
    reason: str = ""


@dataclass(frozen=True)
class Region(ABC):
    """Where one fixel may move (abstract: one subclass per :class:`RegionType`).

    Attributes
    ----------
    fixel : str
        The fixel's name, as written.
    index : int
        Its position in ``fixture.fixels``.
    field : str
        The region's field in the fixture file (``optimize.fixels.L1``), for messages.
    lower, upper : (d,) float
        Bounds of the design variables.
    integral : (d,) bool
        Which variables take integer values.
    """

    fixel: str
    index: int
    field: str
    lower: np.ndarray
    upper: np.ndarray
    integral: np.ndarray

    kind = ""

    @abstractmethod
    def place(self, x: np.ndarray) -> Placement:
        """The surface point of variables ``x`` (d,) and how far it is outside the region."""

    @abstractmethod
    def encode(self, point: np.ndarray) -> np.ndarray:
        """Variables (d,) inside the bounds whose point is (or is nearest to) ``point``."""


@dataclass(frozen=True)
class PointsRegion(Region):
    """Candidate points (n, 3) [m], already on the part."""

    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    kind = RegionType.POINTS

    def place(self, x: np.ndarray) -> Placement:
        return Placement(self.points[int(round(float(x[0])))].copy())

    def encode(self, point: np.ndarray) -> np.ndarray:
        d = np.linalg.norm(self.points - np.asarray(point, float), axis=1)
        return np.array([float(np.argmin(d))])


@dataclass(frozen=True)
class BoxRegion(Region):
    """The part's surface inside the box ``[lower, upper]`` (the variables' bounds)."""

    locator: Any = None
    planar: bool = False
    slack: float = 0.0  # [m] a surface point this far outside the box still counts
    length: float = 1.0  # [m] l, the scale of the violation

    kind = RegionType.BOX

    def place(self, x: np.ndarray) -> Placement:
        return _box_placement(
            self.locator, self._point(x), self.lower, self.upper, self.slack, self.length
        )

    def _point(self, x: np.ndarray) -> np.ndarray:
        p = np.zeros(3)
        p[: len(x)] = x
        return p

    def encode(self, point: np.ndarray) -> np.ndarray:
        n = len(self.lower)
        return np.clip(np.asarray(point, float)[:n], self.lower, self.upper)


def _box_placement(
    locator: Any, near: np.ndarray, lo: np.ndarray, hi: np.ndarray, slack: float, length: float
) -> Placement:
    try:
        q = np.asarray(snap(locator, near, field="box").surface.point, float)
    except FixstiffError as err:
        return Placement(None, 1.0, err.message)
    outside = float(np.linalg.norm(q[: len(lo)] - np.clip(q[: len(lo)], lo, hi)))
    if outside <= slack:
        return Placement(q)
    return Placement(q, outside / length, "the surface point nearest the trial leaves the box")


def box_meets_surface(
    locator: Any, lo: np.ndarray, hi: np.ndarray, slack: float, per_axis: int = 5
) -> bool:
    """Whether some surface point lies in the box: a ``per_axis``^d grid of the box is
    snapped onto the part and one snapped point must land in it (within ``slack`` [m])."""
    axes = [np.linspace(a, b, per_axis) for a, b in zip(lo, hi, strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))
    for g in grid:
        p = np.zeros(3)
        p[: len(g)] = g
        if _box_placement(locator, p, lo, hi, slack, 1.0).violation == 0.0:
            return True
    return False


@dataclass(frozen=True)
class MeshFaceRegion(Region):
    """Triangles (m, 3, 3) [m] of a mesh face, searched in the tangent plane at ``origin``."""

    triangles: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 3)))
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    tangents: np.ndarray = field(default_factory=lambda: np.eye(3)[:2])

    kind = RegionType.FACE

    def place(self, x: np.ndarray) -> Placement:
        from fixstiff.geometry.mesh.proximity import closest_points

        p = self.origin + x @ self.tangents
        q = closest_points(self.triangles, np.broadcast_to(p, (len(self.triangles), 3)).copy())
        return Placement(q[int(np.argmin(np.linalg.norm(q - p, axis=1)))])

    def encode(self, point: np.ndarray) -> np.ndarray:
        u = self.tangents @ (np.asarray(point, float) - self.origin)
        return np.clip(u, self.lower, self.upper)


def mesh_face(
    locator: Any, point: np.ndarray, normal: np.ndarray, angle: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The face of a mesh at a fixel: the triangles connected (across shared edges) to the
    one under ``point`` whose inward normals are within ``angle`` [rad] of ``normal``.

    Returns
    -------
    triangles : (m, 3, 3) float [m]
        Empty when the fixel's own triangle is outside the angle.
    tangents : (2, 3) float
        The tangent basis at the fixel (the search coordinates).
    lower, upper : (2,) float [m]
        The face's extent in those coordinates.
    """
    mesh = locator.mesh
    inward = -np.asarray(mesh.face_normals, float)
    ok = inward @ np.asarray(normal, float) >= math.cos(angle)
    seed = snap(locator, point, field="face").face
    t = tangent_basis(normal)
    if seed is None or not ok[seed]:
        return np.zeros((0, 3, 3)), t, np.zeros(2), np.zeros(2)
    pairs = np.asarray(mesh.face_adjacency, int)
    pairs = pairs[ok[pairs[:, 0]] & ok[pairs[:, 1]]]
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = len(inward)
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    faces = np.flatnonzero(ok & (label == label[seed]))
    tri = np.asarray(mesh.triangles, float)[faces]
    uv = (tri.reshape(-1, 3) - np.asarray(point, float)) @ t.T
    return tri, t, uv.min(axis=0), uv.max(axis=0)


@dataclass(frozen=True)
class SurfaceFaceRegion(Region):
    """The patch of an analytic shape or STEP part around ``origin`` whose normals are
    within ``angle`` [rad] of ``normal``, searched in the tangent plane at ``origin``."""

    locator: Any = None
    origin: np.ndarray = field(default_factory=lambda: np.zeros(3))
    normal: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    tangents: np.ndarray = field(default_factory=lambda: np.eye(3)[:2])
    angle: float = math.radians(1.0)

    kind = RegionType.FACE

    def place(self, x: np.ndarray) -> Placement:
        return _face_placement(
            self.locator, self.origin + x @ self.tangents, self.normal, self.angle
        )

    def encode(self, point: np.ndarray) -> np.ndarray:
        u = self.tangents @ (np.asarray(point, float) - self.origin)
        return np.clip(u, self.lower, self.upper)


def _face_placement(locator: Any, near: np.ndarray, normal: np.ndarray, angle: float) -> Placement:
    try:
        sp = snap(locator, near, field="face").surface
    except FixstiffError as err:
        return Placement(None, 1.0, err.message)
    off = math.acos(float(np.clip(np.dot(sp.normal, normal), -1.0, 1.0)))
    if off <= angle:
        return Placement(np.asarray(sp.point, float))
    return Placement(
        np.asarray(sp.point, float), off - angle, "the surface there turns away from the face"
    )


def surface_face(
    locator: Any, point: np.ndarray, normal: np.ndarray, angle: float, planar: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Tangent basis (d, 3) at a fixel of an analytic or STEP part and the face's reach
    ``lower, upper`` (d,) [m] along it (d = 2, planar 1): along each tangent direction the
    farthest trial point whose surface point keeps its normal within ``angle``, found by a
    scan over the part's size and a bisection."""
    n = np.asarray(normal, float)
    t = np.array([[-n[1], n[0], 0.0]]) / math.hypot(n[0], n[1]) if planar else tangent_basis(n)
    span = 2.0 * float(locator.characteristic_length)
    lower, upper = np.zeros(len(t)), np.zeros(len(t))
    for i, d in enumerate(t):
        for sign, out in ((-1.0, lower), (1.0, upper)):
            out[i] = sign * _reach(locator, np.asarray(point, float), sign * d, n, angle, span)
    return t, lower, upper


def _reach(
    locator: Any, p: np.ndarray, d: np.ndarray, n: np.ndarray, angle: float, span: float
) -> float:
    inside = 0.0
    for s in np.linspace(0.0, span, _REACH_SCAN + 1)[1:]:
        if _face_placement(locator, p + s * d, n, angle).violation > 0:
            break
        inside = float(s)
    else:
        return inside
    lo, hi = inside, float(s)
    for _ in range(_REACH_STEPS):
        mid = 0.5 * (lo + hi)
        if _face_placement(locator, p + mid * d, n, angle).violation > 0:
            hi = mid
        else:
            lo = mid
    return lo


def snap_candidates(locator: Any, points: np.ndarray, field: str) -> tuple[np.ndarray, np.ndarray]:
    """Candidate points (n, 3) [m] snapped onto the part, and how far each moved [m].

    Raises
    ------
    GeometryError
        A candidate snaps onto an edge or a corner, located at ``field[i]``.
    """
    found = [snap(locator, p, field=f"{field}[{i}]").surface for i, p in enumerate(points)]
    return (
        np.array([np.asarray(sp.point, float) for sp in found]),
        np.array([sp.distance for sp in found]),
    )


def check_nonempty(region: Region) -> None:
    """A face region that spans no area is refused (the fixel cannot move)."""
    if region.kind == RegionType.FACE and not np.all(region.upper - region.lower > 0):
        raise GeometryError(
            f"the face of fixel {region.fixel} is empty: no surface around the fixel has its "
            "normal within the angle",
            field=region.field,
            expected="a face that extends around the fixel: give a larger angle (e.g. "
            "angle: 10 deg for a curved face)",
        )
