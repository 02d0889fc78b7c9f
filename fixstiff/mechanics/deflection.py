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
from functools import cached_property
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


#: Cells per axis of the coarse grid (a uint32 key per point: counted, never sorted).
COARSE_CELLS = 64
#: Each cell that survives is split into this many cells per axis for the next level.
SPLIT = 8
#: Grid levels: 64, 512 and 4096 cells per axis.
LEVELS = 3
#: Fewer points than this: no grids, every point is a candidate (small point sets are
#: cheaper to test directly).
GRID_MIN_POINTS = 16384
#: Every this-many-th point seeds the lower bound of the grid tests.
SEED_STRIDE = 64
#: Blocks of up to this many twists (an analyze's load cases) go through the grids, each
#: cell tested per twist; a larger block (a sweep's neighbouring load levels) is pruned
#: by step 2 of :func:`max_displacement` alone, over every point.
PER_TWIST = 16
#: Twists per block of the pruned maximum in :func:`max_displacement`.
PRUNE_BLOCK = 128
#: Slack of the pruning tests, relative to ``(|v| + |w| R)^2`` (R the largest |r|): the
#: quadratic form of :func:`_coefficients` is exact only to ~1e-15 of that, so near-ties
#: are kept and decided by the direct formula.
PRUNE_SLACK = 1e-9
#: Keys per block of :meth:`CoarseGrid.check_state`'s gather: its intp index copy (256
#: kB) and output are reused block after block instead of ~5 MB of fresh pages at 500k
#: keys (3.9 -> 0.9 ms in a new process, whose first touch of each page faults).
CHECK_BLOCK = 1 << 15
#: Corners of a box as (x, y, z) picks of (lo, hi).
_CORNERS = np.array([[i >> 2 & 1, i >> 1 & 1, i & 1] for i in range(8)], dtype=bool)


@dataclass(frozen=True)
class CoarseGrid:
    """The coarse grid of :class:`PointBoxes` over a set of points, without the origin
    (so that a part's share can be built once and kept with the part: the mesh cache).

    Attributes
    ----------
    lo, hi : (3,) float [m]
        The points' bounding box.
    key : (M,) uint32
        Each point's cell among ``COARSE_CELLS^3`` cubes of side ``extent / COARSE_CELLS``
        from ``lo`` (``extent`` the box's longest side, 1 if zero), x-major:
        ``floor((x - lo) COARSE_CELLS / extent)`` clipped to the grid.
    cells : (k,) uint32
        The cells with points, ascending (each key once): kept with the keys so that a
        restored grid needs no count over every point (~2.6 ms at 500k points).
    """

    lo: np.ndarray
    hi: np.ndarray
    key: np.ndarray
    cells: np.ndarray

    def __len__(self) -> int:
        return len(self.key)

    @property
    def extent(self) -> float:
        """The box's longest side [m] (1 for a single point)."""
        return _extent(self.lo, self.hi)

    @classmethod
    def build(cls, points: np.ndarray) -> CoarseGrid:
        """The grid of ``points`` (M, 3) [m], M >= 1: one O(M) pass per axis, and one
        count of the keys for the occupied cells."""
        p = points
        m = len(p)
        lo, hi = _bounds(p)
        extent = _extent(lo, hi)
        key = np.zeros(m, dtype=np.uint32)
        c = np.empty(m)
        for a in range(3):
            np.subtract(p[:, a], lo[a], out=c)
            c *= COARSE_CELLS / extent
            np.clip(c, 0, COARSE_CELLS - 1, out=c)
            key *= np.uint32(COARSE_CELLS)
            key += c.astype(np.uint32)  # truncation: floor of a non-negative number
        cells = np.flatnonzero(np.bincount(key, minlength=COARSE_CELLS**3))
        return cls(lo, hi, key, cells.astype(np.uint32))

    def state(self) -> dict[str, np.ndarray]:
        """The grid as plain arrays (the mesh cache): ``box`` (6,) ``lo`` then ``hi``,
        ``key`` (M,) uint32, ``cells`` (k,) uint32."""
        return {"box": np.r_[self.lo, self.hi], "key": self.key, "cells": self.cells}

    @staticmethod
    def check_state(state: dict[str, np.ndarray], m: int) -> str:
        """Why ``state`` cannot be :meth:`state` of a grid over ``m`` points ("" if it can).

        What each check proves: the shapes and dtypes, that :class:`PointBoxes` reads
        exactly M keys and a box; a finite box with ``lo <= hi``, that the cell sizes and
        bounds are finite numbers; the cells strictly ascending and the last below
        ``COARSE_CELLS^3``, that they are distinct cells of the grid; every key below
        ``COARSE_CELLS^3`` and among the cells (one gather of a bool per key from a table
        of the cells, numpy's bounds check of the gather being the range test), that the
        rank table every key indexes is never read outside and that no point's cell is
        left out of the queries (a cell listed without points is only tested in vain).
        That each key is its point's cell (which the exact maximum relies on) is the
        entry's checksum's to guarantee, as for every cached array."""
        box, key, cells = state["box"], state["key"], state["cells"]
        if box.shape != (6,) or key.shape != (m,) or box.dtype != np.float64:
            return "deflection grid shape"
        if key.dtype != np.uint32 or cells.dtype != np.uint32 or cells.ndim != 1:
            return "deflection grid dtype"
        if not (np.all(np.isfinite(box)) and np.all(box[:3] <= box[3:])):
            return "deflection grid box"
        if len(cells) and not (
            int(cells[-1]) < COARSE_CELLS**3 and bool(np.all(cells[1:] > cells[:-1]))
        ):
            return "deflection grid cells"
        listed = np.zeros(COARSE_CELLS**3, dtype=bool)
        listed[cells] = True
        keyed = np.empty(min(m, CHECK_BLOCK), dtype=bool)
        for at in range(0, m, CHECK_BLOCK):
            block = key[at : at + CHECK_BLOCK]
            out = keyed[: len(block)]
            try:
                listed.take(block, out=out)
            except IndexError:
                return "deflection cell key out of range"
            if not out.all():
                return "deflection cell key not among the cells"
        return ""

    @classmethod
    def from_state(cls, state: dict[str, np.ndarray]) -> CoarseGrid:
        """The grid of :meth:`state` (which must have passed :meth:`check_state`)."""
        box = state["box"]
        return cls(box[:3], box[3:], state["key"], state["cells"])


class PointBoxes:
    """Deflection points with grids of boxes, for the exact maximum of
    :func:`max_displacement` without visiting every point (docs/equations.md, "Maximal
    deflection without every point").

    Parameters
    ----------
    points : (M, 3) float [m]
        Held, not copied.
    origin : (3,) float [m]
    grid : CoarseGrid, optional
        The coarse grid of the *last* ``len(grid)`` points, built beforehand (a mesh
        part's vertices after the contacts, :func:`fixstiff.analysis.deflection_points`);
        the points before them (the few contacts) are then candidates of every query.

    On first use, and only for :data:`GRID_MIN_POINTS` points or more, each point's cell
    in a grid of ``COARSE_CELLS^3`` cubes over the points' bounding box is computed (one
    O(M) pass; a uint32 key per point, counted, not sorted) unless ``grid`` gives it; the
    finer levels are cut per query from the points that survive.  A cell's box is its
    cube padded by 1e-10 of the grid's size, so it contains its points whatever the
    rounding of their cells.  No coordinates are copied.
    """

    def __init__(
        self, points: np.ndarray, origin: np.ndarray, grid: CoarseGrid | None = None
    ) -> None:
        self.points = np.asarray(points, float)
        self.origin = np.asarray(origin, float)
        if self.points.ndim != 2 or self.points.shape[1] != 3:
            raise ValueError("deflection points must be an (M, 3) array")
        if grid is not None and not 0 < len(grid) <= len(self.points):
            raise ValueError("a deflection grid of more points than there are, or none")
        self._given = grid

    def __len__(self) -> int:
        return len(self.points)

    @cached_property
    def radius(self) -> float:
        """Largest ``|x - origin|`` over the points [m]."""
        x, y, z = (self.points - self.origin).T
        return float(np.sqrt(np.max(x * x + y * y + z * z)))

    @cached_property
    def _grid(self) -> dict[str, Any]:
        """``R`` [m] the largest |r| over the corners of the points' bounding box padded
        by 1e-10 of its size; with the grid (:data:`GRID_MIN_POINTS` points or more):
        ``first`` the points before it (candidates of every query), ``lo`` (3,) [m] and
        ``extent`` [m] its frame (its points' lowest corner, their box's longest side),
        ``pad`` [m] its cubes' padding, ``key`` (M - first,) uint32 each point's coarse
        cell, ``occupied`` the cells with points."""
        p = self.points
        m = len(p)
        if not m:
            raise ValueError("no deflection points")
        given = self._given
        first = 0 if given is None else m - len(given)
        grid = given if given is not None or m < GRID_MIN_POINTS else CoarseGrid.build(p)
        if grid is None:  # few points: the box of them all, no grid
            lo, hi = _bounds(p)
        else:  # the box of every point: the grid's, with the points before it
            lo, hi = grid.lo, grid.hi
            if first:
                lo = np.minimum(lo, p[:first].min(axis=0))
                hi = np.maximum(hi, p[:first].max(axis=0))
        out: dict[str, Any] = {"R": _box_radius(lo, hi, self.origin)}
        if grid is None or m < GRID_MIN_POINTS:
            return out
        extent = grid.extent
        out.update(
            first=first,
            lo=grid.lo,
            extent=extent,
            pad=_pad(grid.lo, extent, self.origin),
            key=grid.key,
            occupied=grid.cells.astype(np.intp),
        )
        return out

    def cell_of(self, ids: np.ndarray, n: int) -> np.ndarray:
        """(3, len(ids)) int64 -- the cells of the grid's points ``ids`` (counted from
        its first point) in the grid of n cubes per axis over the grid's box."""
        g = self._grid
        out = np.empty((3, len(ids)), dtype=np.int64)
        at = ids + g["first"] if g["first"] else ids
        # whole rows gathered at once (``points[at, a]`` per column is ~3x slower)
        rows = np.take(self.points, at, axis=0)
        for a in range(3):
            c = (rows[:, a] - g["lo"][a]) * (n / g["extent"])
            out[a] = np.clip(c, 0, n - 1)  # truncation: floor of a non-negative number
        return out

    def upper2(self, c: np.ndarray, u: np.ndarray, ijk: np.ndarray, n: int) -> np.ndarray:
        """(nt, len) -- an upper bound of ``|v + w x r|^2`` over the boxes of the cells
        ``ijk`` (3, len) of the grid of n cubes per axis, for unit twists u (nt, 6) with
        coefficients c (:func:`_coefficients`).

        For r = m + s in the box of centre m and half-size h (|s_k| <= h): ``q(r) = q(m)
        + g . s + s^T A s`` with ``g = 2 v x w + 2 (|w|^2 m - w (w . m))`` and ``A = |w|^2 I
        - w w^T <= |w|^2 I``, so ``q(r) <= q(m) + h |g|_1 + 3 h^2 |w|^2``."""
        m = self._centres(ijk, n)
        return self._upper2_at(c, u, m, _quadratic(*m), n)

    def _centres(self, ijk: np.ndarray, n: int) -> np.ndarray:
        """(3, len) [m] -- the centres, relative to the origin, of the cells ``ijk``
        (3, len) of the grid of n cubes per axis."""
        g = self._grid
        return (g["lo"] - self.origin)[:, None] + (ijk + 0.5) * (g["extent"] / n)

    def _upper2_at(
        self, c: np.ndarray, u: np.ndarray, m: np.ndarray, X: np.ndarray, n: int
    ) -> np.ndarray:
        """:meth:`upper2` of the cells of centres m (:meth:`_centres`) and features X
        (``_quadratic(*m)``), given: the coarse cells' are the same for every query."""
        g = self._grid
        size = g["extent"] / n
        h = 0.5 * size + g["pad"]
        qm = c @ X
        w = u[:, 3:]
        w2 = np.sum(w * w, axis=1)[:, None]
        wm = w @ m
        slope = np.zeros_like(qm)
        for k in range(3):
            slope += np.abs(c[:, 1 + k, None] + 2.0 * (w2 * m[k] - w[:, k, None] * wm))
        return qm + h * slope + 3.0 * h * h * w2

    @cached_property
    def coarse(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The occupied coarse cells' ``(ijk (3, k) int64, centres (3, k) [m],
        features (10, k))`` (:meth:`_centres`), the same for every query: made once."""
        n = COARSE_CELLS
        ijk = np.stack(np.unravel_index(self._grid["occupied"], (n, n, n)))
        m = self._centres(ijk, n)
        return ijk, m, _quadratic(*m)

    @cached_property
    def all_features(self) -> np.ndarray:
        """(10, M) features of every point (built when a block of twists needs them)."""
        return self.features(np.arange(len(self)))

    @cached_property
    def seeds(self) -> np.ndarray:
        """(10, ~M / SEED_STRIDE) features of every :data:`SEED_STRIDE`-th point."""
        return self.features(np.arange(0, len(self), SEED_STRIDE))

    def features(self, ids: np.ndarray) -> np.ndarray:
        """X : (10, len(ids)) float -- quadratic features of the points ``ids`` with
        ``|v + w x r|^2 = coefficients(t) @ X`` (:func:`_coefficients`)."""
        return _quadratic(*(self.points[ids] - self.origin).T)


def _quadratic(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """(10, n) -- the features ``(1, x, y, z, x^2, y^2, z^2, xy, xz, yz)`` of
    :func:`_coefficients`'s quadratic form."""
    return np.vstack([np.ones_like(x), x, y, z, x * x, y * y, z * z, x * y, x * z, y * z])


def _bounds(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The corners (3,), (3,) of the bounding box of ``points`` (M, 3), column by column
    (``min(axis=0)`` of an (M, 3) array is ~8x slower)."""
    columns = [points[:, a] for a in range(3)]
    return np.array([c.min() for c in columns]), np.array([c.max() for c in columns])


def _extent(lo: np.ndarray, hi: np.ndarray) -> float:
    """A box's longest side [m], 1 if zero (:attr:`CoarseGrid.extent`)."""
    return float((hi - lo).max()) or 1.0


def _pad(lo: np.ndarray, extent: float, origin: np.ndarray) -> float:
    """The padding [m] of a grid's cubes: 1e-10 of the grid's size and offset from the
    origin, far above the rounding of ``(x - lo) n / extent``."""
    return 1e-10 * (extent + float(np.abs(lo - origin).max()))


def _box_radius(lo: np.ndarray, hi: np.ndarray, origin: np.ndarray) -> float:
    """R [m]: the largest |r| over the corners of the box (lo, hi) padded by
    :func:`_pad` (1 for a box at the origin)."""
    pad = _pad(lo, _extent(lo, hi), origin)
    corners = np.where(_CORNERS, hi - origin + pad, lo - origin - pad)
    return float(np.sqrt(np.max(np.sum(corners * corners, axis=1)))) or 1.0


def point_features(
    points: np.ndarray, origin: np.ndarray, grid: CoarseGrid | None = None
) -> PointBoxes:
    """The points (M, 3) [m] and origin (3,) [m] as :func:`max_displacement` takes them;
    ``grid`` the coarse grid of the last points when built beforehand (:class:`PointBoxes`)."""
    return PointBoxes(points, origin, grid)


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


def max_displacement(t6: np.ndarray, pts: PointBoxes) -> tuple[np.ndarray, np.ndarray]:
    """Exact ``max_m |v + w x r_m|`` over the points for twists t6 (n, 6) [m, rad].

    Parameters
    ----------
    t6 : (n, 6) float [m, rad]
    pts : PointBoxes
        The points and the origin (:func:`point_features`).

    Returns
    -------
    d : (n,) float [m]
        The maximal displacement, ``|v + w x r|`` as :func:`point_displacements` and
        ``numpy.linalg.norm`` compute it.
    index : (n,) int
        The point where it occurs (the first of exact ties, as ``numpy.argmax``).

    Branch and bound (docs/equations.md, "Maximal deflection without every point"), per
    block of twists, on unit twists u (rotations weighted by R):

    1. Blocks of up to :data:`PER_TWIST` twists: the grids of :class:`PointBoxes`.
       ``q = |v + w x r|^2`` is a convex quadratic in r, bounded over a cell's cube by
       its value and gradient at the centre (:meth:`PointBoxes.upper2`); a cell is
       dropped when, for every twist, that bound is below the best point found (every
       :data:`SEED_STRIDE`-th point); the coarse cells first, then the finer cells of
       the points they keep.  Larger blocks start at step 2 with every point.
    2. The surviving points: ``d_m(u) <= d_m(u0) + ||B_m|| |u - u0|`` (a seminorm,
       ``||B_m|| = sqrt(1 + |r_m|^2 / R^2)``) against the farthest point at u0, then per
       twist by the quadratic form, and the near-ties by the direct formula.

    Each test keeps anything within ``PRUNE_SLACK (|v| + |w| R)^2`` (in squares), far
    above the quadratic form's round-off, so the result is the brute force's, bit for bit.
    """
    t6 = np.atleast_2d(np.asarray(t6, float))
    R = pts._grid["R"]
    wt = np.r_[np.ones(3), np.full(3, R)]
    out = np.empty(len(t6))
    arg = np.empty(len(t6), dtype=np.intp)
    for i in range(0, len(t6), PRUNE_BLOCK):
        t = t6[i : i + PRUNE_BLOCK]
        size = np.linalg.norm(t * wt, axis=1)
        u = t / np.where(size > 0, size, 1.0)[:, None]
        scale = np.linalg.norm(u[:, :3], axis=1) + R * np.linalg.norm(u[:, 3:], axis=1)
        tol2 = PRUNE_SLACK * scale**2
        c = _coefficients(u)
        j0 = len(u) // 2
        eps = float(np.max(np.linalg.norm((u - u[j0]) * wt, axis=1)))
        if len(u) <= PER_TWIST and "key" in pts._grid:
            cand = _candidates(pts, u, c, tol2)
            X = pts.features(cand)
        else:  # a sweep's block of neighbouring twists: step 2 alone prunes well
            cand, X = np.arange(len(pts)), pts.all_features
        # 2. the seminorm bound around u0, then per twist
        q0 = c[j0] @ X
        star = X[:, int(np.argmax(q0))]
        lower = np.sqrt(np.maximum(c @ star - tol2, 0.0)).min()
        lip = np.sqrt(1.0 + (X[4] + X[5] + X[6]) / R**2)
        near = np.sqrt(np.maximum(q0, 0.0) + tol2[j0]) + lip * eps >= lower
        cand, X = cand[near], X[:, near]
        q = c @ X
        cand = cand[(q >= (q.max(axis=1) - 2 * tol2)[:, None]).any(axis=0)]
        r = pts.points[cand] - pts.origin
        disp = t[:, None, :3] + np.cross(t[:, None, 3:], r[None, :, :])
        d = np.linalg.norm(disp, axis=-1)
        j = np.argmax(d, axis=1)
        out[i : i + PRUNE_BLOCK] = d[np.arange(len(t)), j]
        arg[i : i + PRUNE_BLOCK] = cand[j]
    return out, arg


def _candidates(pts: PointBoxes, u: np.ndarray, c: np.ndarray, tol2: np.ndarray) -> np.ndarray:
    """Indices (ascending) of the points in the grid cells that step 1 of
    :func:`max_displacement` keeps for unit twists u (nt, 6) of coefficients c, each cell
    tested per twist: the coarse cells, then :data:`LEVELS` - 1 times the cells of the
    survivors split :data:`SPLIT` ways per axis."""
    grid = pts._grid
    floor = ((c @ pts.seeds).max(axis=1) - 2 * tol2)[:, None]
    n = COARSE_CELLS
    cells = grid["occupied"]
    ijk, m, X = pts.coarse
    alive = (pts._upper2_at(c, u, m, X, n) >= floor).any(axis=0)
    # the one pass over every point reads a bool per cell (a table that stays in cache),
    # the survivors' ranks only for them
    kept = np.zeros(n**3, dtype=bool)
    kept[cells[alive]] = True
    ids = np.flatnonzero(kept.take(grid["key"]))  # take: ~1.5x faster than kept[key]
    rank = np.full(n**3, -1, dtype=np.int64)
    rank[cells[alive]] = np.arange(int(alive.sum()))
    parent, ijk = rank[grid["key"][ids]], ijk[:, alive]
    for _ in range(LEVELS - 1):
        # a point's cell among its parent's SPLIT^3, numbered compactly by parent rank
        n *= SPLIT
        sub = pts.cell_of(ids, n)
        sub -= np.take(ijk * SPLIT, parent, axis=1)
        np.clip(sub, 0, SPLIT - 1, out=sub)
        cell = ((parent * SPLIT + sub[0]) * SPLIT + sub[1]) * SPLIT + sub[2]
        cells, rank_of = _split_cells(cell, ijk.shape[1] * SPLIT**3)
        top, rest = np.divmod(cells, SPLIT**3)
        ijk = ijk[:, top] * SPLIT + np.stack(np.unravel_index(rest, (SPLIT,) * 3))
        alive = (pts.upper2(c, u, ijk, n) >= floor).any(axis=0)
        parent = rank_of(alive)
        kept = parent >= 0
        ids, parent, ijk = ids[kept], parent[kept], ijk[:, alive]
    first = grid["first"]
    return np.r_[np.arange(first), ids + first] if first else ids


#: :func:`_split_cells` marks cells in a table when their range is at most this many
#: times the number of points (a few passes over the table are then cheaper than a sort).
TABLE_CELLS_PER_POINT = 16


def _split_cells(cell: np.ndarray, size: int):
    """``(cells, rank_of)`` for the cells (int64, in ``[0, size)``) of some points:
    ``cells`` ascending, each once (``numpy.unique``'s), and ``rank_of(alive)`` (alive
    a bool per cell) each point's cell's rank among the alive cells, -1 where it is not.

    Two exact routes to the same arrays: for a range of at most
    :data:`TABLE_CELLS_PER_POINT` cells a point (the first split), a table over the
    range (a bool per cell seen, then each alive cell's rank, read at every point: no
    sort: 0.36 against 1.0 ms at 33,000 points in 174,080 cells); else ``numpy.unique``'s
    inverse."""
    if size <= TABLE_CELLS_PER_POINT * len(cell):
        seen = np.zeros(size, dtype=bool)
        seen[cell] = True
        cells = np.flatnonzero(seen)

        def from_table(alive: np.ndarray) -> np.ndarray:
            table = np.full(size, -1, dtype=np.int64)
            table[cells[alive]] = np.arange(int(np.count_nonzero(alive)))
            return table[cell]

        return cells, from_table
    cells, which = np.unique(cell, return_inverse=True)

    def from_inverse(alive: np.ndarray) -> np.ndarray:
        return np.where(alive, np.cumsum(alive) - 1, -1)[which.ravel()]

    return cells, from_inverse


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
