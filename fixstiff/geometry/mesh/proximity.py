"""Spatial search on a mesh: cell grids, bounded search, exact closest points, winding
numbers.

The search structures are numpy only: ``import scipy.spatial`` (for its k-d tree) costs
~0.3 s, more than a whole ``fixstiff analyze`` of the shipped mesh example besides it.
"""

from __future__ import annotations

import math

import numpy as np

from fixstiff.geometry.mesh.arrays import INDEX, blocks, bounds, in_range, sort_keys, take_rows

#: Points per occupied cell the grid aims at, for points on a surface (occupied cells
#: ~ (extent / cell)^2): a ball query of a few point spacings reads a few dozen cells.
CELL_POINTS = 4
#: Largest number of cells along one axis (the cell key stays well inside int64).
MAX_CELLS = 1 << 20
#: A ball query is a superset by this relative slack on the radius (its callers filter
#: by exact distances): no point at the radius is lost to the rounding of squares.
BALL_SLACK = 1e-9


class CellGrid:
    """Points (n, 3) in a uniform grid of cubic cells, sorted by cell key.

    A query visits the cells its ball's bounding box overlaps: for each row of cells along
    z one ``searchsorted`` pair on the sorted keys gives the points of the row, whose
    exact distances then decide.  Where the box has more rows than an eighth of the
    points, every point is tested instead.  Distances are ``sqrt(dx*dx + dy*dy + dz*dz)``,
    summed in that order (as scipy's k-d tree does).

    Parameters
    ----------
    points : (n, 3) float [m]
        Held, not copied.
    """

    def __init__(self, points: np.ndarray) -> None:
        self.points = points
        n = len(points)
        if n == 0:
            self.lo, self.cell = np.zeros(3), 1.0
            self.dims = np.ones(3, dtype=np.int64)
            self.keys = np.empty(0, dtype=np.int64)
            self.order = np.empty(0, dtype=INDEX)
            self.pad = 0.0
            return
        self.lo, hi = bounds(points)
        extent = float((hi - self.lo).max())
        per_axis = min(MAX_CELLS, max(1, round(math.sqrt(n / CELL_POINTS))))
        self.cell = extent / per_axis if extent > 0 else 1.0
        # cell = floor((x - lo) / cell), as _box computes it; monotone in x, so the last
        # cell along an axis is the highest point's (no pass for the maxima)
        dims = [int(np.floor((hi[axis] - self.lo[axis]) / self.cell)) + 1 for axis in range(3)]
        self.dims = np.array(dims, dtype=np.int64)
        key = np.empty(n, dtype=np.int64)
        for b in blocks(n, 8):  # block by block: no point-sized float temporaries
            kb = key[b]
            kb[:] = 0
            for axis in range(3):
                c = np.subtract(points[b, axis], self.lo[axis])
                c /= self.cell
                np.floor(c, out=c)
                kb *= dims[axis]
                kb += c.astype(np.int64)
        # the box's pad: rounding of (p -+ r - lo) / cell never drops a point at the edge
        self.pad = 1e-12 * float(self.dims.max()) * self.cell
        self.keys, order = sort_keys(key)
        self.order = order.astype(INDEX, copy=False)

    def state(self) -> dict[str, np.ndarray]:
        """The grid as plain arrays (the mesh cache), without its points: ``frame`` (4,)
        the grid's corner ``lo`` and the cell size, ``dims`` (3,) int64 cells per axis,
        ``keys`` (n,) int64 the sorted cell keys and ``order`` (n,) the points in key
        order."""
        return {
            "frame": np.r_[self.lo, self.cell],
            "dims": self.dims,
            "keys": self.keys,
            "order": self.order,
        }

    @staticmethod
    def check_state(state: dict[str, np.ndarray], n: int) -> str:
        """Why ``state`` cannot be :meth:`state` of a grid over ``n`` points ("" if it
        can).  The checksums of the mesh cache guarantee that the arrays are the ones
        written; these checks guarantee that even arrays that got past them cannot make
        a query fail or read outside, each proving:

        - shapes and dtypes: a query reads n keys and n point indices of the expected
          width;
        - a finite frame of positive cell size, cells per axis in [1, MAX_CELLS + 1]:
          a query's cell range is finite and its row keys fit in int64;
        - keys sorted (one vectorised comparison of neighbours): ``searchsorted`` gives
          ``starts <= ends``, so no negative run length; and, being sorted, all inside
          the grid when the first and the last are (no pass of their own);
        - ``order`` in range (one pass over it seen as unsigned): every point index a
          query follows is valid; and a permutation (:func:`_is_permutation`): no point is
          lost to a query or found twice.
        """
        frame, dims, keys, order = state["frame"], state["dims"], state["keys"], state["order"]
        if frame.shape != (4,) or dims.shape != (3,) or keys.shape != (n,) or order.shape != (n,):
            return "grid shape"
        if keys.dtype != np.int64 or dims.dtype != np.int64 or order.dtype != INDEX:
            return "grid dtype"
        if not (np.all(np.isfinite(frame)) and frame[3] > 0):
            return "grid frame"
        # cell = extent / per_axis with per_axis <= MAX_CELLS: at most MAX_CELLS + 1 cells
        if not in_range(dims, 1, MAX_CELLS + 2):
            return "grid dimensions"
        if n == 0:
            return ""
        cells = int(dims[0]) * int(dims[1]) * int(dims[2])
        if np.any(keys[1:] < keys[:-1]):
            return "cell keys not sorted"
        if keys[0] < 0 or keys[-1] >= cells:
            return "cell key out of range"
        if not in_range(order, 0, n):
            return "point index out of range"
        if not _is_permutation(order):
            return "points not a permutation"
        return ""

    @classmethod
    def from_state(cls, points: np.ndarray, state: dict[str, np.ndarray]) -> CellGrid:
        """The grid of :meth:`state` over ``points`` (held, not copied), which must have
        passed :meth:`check_state`: nothing is sorted again."""
        self = cls.__new__(cls)
        self.points = points
        frame = state["frame"]
        self.lo, self.cell = frame[:3], float(frame[3])
        self.dims, self.keys, self.order = state["dims"], state["keys"], state["order"]
        # as the constructor computes it
        self.pad = 1e-12 * float(self.dims.max()) * self.cell if len(points) else 0.0
        return self

    def _box(self, p: np.ndarray, r: float) -> np.ndarray:
        """Indices of every point in the cells that the ball (p, r)'s box overlaps (all
        points when those cells outnumber them), ascending."""
        n = len(self.order)
        r = r * (1.0 + BALL_SLACK) + self.pad
        a = np.floor((p - r - self.lo) / self.cell)
        b = np.floor((p + r - self.lo) / self.cell)
        top = self.dims - 1
        if np.any(b < 0) or np.any(a > top):
            return np.empty(0, dtype=INDEX)
        a = np.maximum(a, 0).astype(np.int64)
        b = np.minimum(b, top).astype(np.int64)
        span = b - a + 1
        if int(span[0]) * int(span[1]) >= n // 8:  # rows of cells cost more than testing all
            return np.arange(n, dtype=INDEX)
        rows = np.arange(a[0], b[0] + 1)[:, None] * self.dims[1] + np.arange(a[1], b[1] + 1)
        rows = rows.ravel() * self.dims[2]
        starts = np.searchsorted(self.keys, rows + a[2], side="left")
        ends = np.searchsorted(self.keys, rows + b[2], side="right")
        lengths = ends - starts
        total = int(lengths.sum())
        if total == 0:
            return np.empty(0, dtype=INDEX)
        offsets = np.repeat(starts - (np.cumsum(lengths) - lengths), lengths)
        return np.sort(self.order[offsets + np.arange(total)])

    def distances(self, p: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """Euclidean distances (k,) from ``p`` to points ``ids``."""
        d = self.points[ids] - p
        return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])

    def ball(self, p: np.ndarray, r: float) -> np.ndarray:
        """Indices (ascending) of the points within ``r`` of ``p`` -- and possibly a few
        within ``r (1 + BALL_SLACK)``: a superset for callers that test exactly."""
        ids = self._box(p, r)
        if len(ids) == 0:
            return ids
        return ids[self.distances(p, ids) <= r * (1.0 + BALL_SLACK)]

    def _start_radius(self, p: np.ndarray) -> float:
        """A first search radius: one cell, or the distance to the grid if farther."""
        outside = np.maximum(self.lo - p, 0.0) + np.maximum(
            p - (self.lo + self.dims * self.cell), 0.0
        )
        return max(self.cell, float(np.sqrt(outside @ outside)))

    def nearest(self, p: np.ndarray) -> int:
        """Index of the point nearest ``p`` (the lowest index among equally near ones)."""
        if len(self.order) == 0:
            raise ValueError("nearest point of an empty grid")
        r = self._start_radius(p)
        while True:  # a point found within r: the nearest is within r too, so in the box
            ids = self._box(p, r)
            if len(ids):
                d = self.distances(p, ids)
                if d.min() <= r:
                    return int(ids[np.argmin(d)])
            r *= 2.0

    def kth_distance(self, p: np.ndarray, k: int) -> float:
        """Distance from ``p`` to its ``k``-th nearest point (k >= 1; inf if fewer)."""
        n = len(self.order)
        if k > n:
            return math.inf
        r = self._start_radius(p)
        while True:  # k points within r: the k nearest are within r too
            ids = self._box(p, r)
            d = self.distances(p, ids)
            if len(ids) == n or np.count_nonzero(d <= r) >= k:
                return float(np.partition(d, k - 1)[k - 1])
            r *= 2.0


class BoundedTree:
    """Primitives with centres and bounding radii; finds all that can lie within a distance.

    Radii are binned by powers of two and each bin has its own :class:`CellGrid`, so that a
    few huge CAD triangles do not widen every query.  The centres are held once, sorted by
    bin (each grid is built on a slice of them, without a copy); :meth:`centres_of` looks
    them up by primitive id.

    Parameters
    ----------
    centres : (n, 3) float [m], or a function of primitive ids (k,) giving their centres
        (called once for all primitives, in bin order: no unsorted copy is ever held)
    radii : (n,) float [m]
        Every point of primitive ``i`` is within ``radii[i]`` of ``centres[i]``.
    lookup : function of primitive ids (k,) giving their centres (k, 3), optional
        What :meth:`centres_of` answers with (the same numbers as ``centres``): without
        it, a table of each id's place in bin order (n int32, an O(n) scatter per tree
        built or restored, ~20 ms at 5M faces) is made instead.
    """

    def __init__(self, centres, radii: np.ndarray, lookup=None) -> None:
        self.bins: list[tuple[CellGrid, np.ndarray, float]] = []
        self._pos = None
        self._lookup = lookup
        if len(radii) == 0:
            self._centres = np.empty((0, 3))
            return
        top = float(radii.max())
        scratch = np.maximum(radii, top * 1e-12)
        np.divide(top, scratch, out=scratch)
        np.log2(scratch, out=scratch)
        level = np.floor(scratch, out=scratch).astype(np.int16)
        del scratch
        order = np.argsort(level, kind="stable").astype(INDEX)
        splits = np.flatnonzero(np.diff(level[order])) + 1
        del level
        if callable(centres):
            self._centres = centres(order)
        else:
            self._centres = take_rows(centres, order) if len(splits) else centres
        if len(splits) and lookup is None:  # with one bin the ids are in order
            self._pos = _places(order)
        for lo, hi in zip(np.r_[0, splits], np.r_[splits, len(order)], strict=True):
            ids = order[lo:hi]
            self.bins.append((CellGrid(self._centres[lo:hi]), ids, float(radii[ids].max())))
        self._order, self._splits = order, np.r_[0, splits, len(order)].astype(np.int64)

    def state(self) -> dict[str, np.ndarray]:
        """The tree as plain arrays (the mesh cache): ``order`` (n,) primitive ids in bin
        order, ``splits`` (bins + 1,) where each bin starts in it, ``rmax`` (bins,), and
        the bins' grids (:meth:`CellGrid.state`) stacked: ``frames`` (bins, 4), ``dims``
        (bins, 3), ``keys`` (n,) and ``grid_order`` (n,, each bin's into its slice).  The
        centres are not included (:meth:`from_state` takes them)."""
        if not self.bins:
            return {
                "order": np.empty(0, dtype=INDEX),
                "splits": np.zeros(1, dtype=np.int64),
                "rmax": np.empty(0),
                "frames": np.empty((0, 4)),
                "dims": np.empty((0, 3), dtype=np.int64),
                "keys": np.empty(0, dtype=np.int64),
                "grid_order": np.empty(0, dtype=INDEX),
            }
        states = [grid.state() for grid, _, _ in self.bins]
        return {
            "order": self._order,
            "splits": self._splits,
            "rmax": np.array([rmax for _, _, rmax in self.bins]),
            "frames": np.stack([s["frame"] for s in states]),
            "dims": np.stack([s["dims"] for s in states]),
            "keys": np.concatenate([s["keys"] for s in states]),
            "grid_order": np.concatenate([s["order"] for s in states]),
        }

    @staticmethod
    def _grid_state(state: dict[str, np.ndarray], b: int) -> dict[str, np.ndarray]:
        """Bin ``b``'s :meth:`CellGrid.state` in the stacked ``state``."""
        lo, hi = int(state["splits"][b]), int(state["splits"][b + 1])
        return {
            "frame": state["frames"][b],
            "dims": state["dims"][b],
            "keys": state["keys"][lo:hi],
            "order": state["grid_order"][lo:hi],
        }

    @staticmethod
    def check_state(state: dict[str, np.ndarray], n: int) -> str:
        """Why ``state`` cannot be :meth:`state` of a tree over ``n`` primitives ("" if it
        can): shapes, bins that partition the ids (``order`` a permutation of them), and
        each bin's :meth:`CellGrid.check_state`."""
        order, splits = state["order"], state["splits"]
        bins = len(state["rmax"])
        if n == 0:
            return "" if bins == 0 and len(order) == 0 else "an empty tree with bins"
        if bins == 0 or any(state[k].shape != (n,) for k in ("order", "keys", "grid_order")):
            return "tree size"
        if (
            splits.shape != (bins + 1,)
            or state["frames"].shape != (bins, 4)
            or state["dims"].shape != (bins, 3)
        ):
            return "tree bins"
        if not np.all(np.isfinite(state["rmax"])):
            return "tree bounds"
        if splits[0] != 0 or splits[-1] != n or np.any(np.diff(splits) <= 0):
            return "tree bin starts"
        if not in_range(order, 0, n):
            return "primitive id out of range"
        whole = _is_ascending(order) if bins == 1 else _is_permutation(order)
        if not whole:  # an id twice and another never: every query would miss that one
            return "primitive ids not a permutation"
        sizes = np.diff(splits)
        for b in range(bins):
            why = CellGrid.check_state(BoundedTree._grid_state(state, b), int(sizes[b]))
            if why:
                return f"bin {b}: {why}"
        return ""

    @classmethod
    def from_state(
        cls, centres: np.ndarray, state: dict[str, np.ndarray], lookup=None
    ) -> BoundedTree:
        """The tree of :meth:`state` over ``centres`` (in bin order, as the tree held
        them), which must have passed :meth:`check_state`; ``lookup`` as in the
        constructor."""
        self = cls.__new__(cls)
        self._centres, self._order, self._splits = centres, state["order"], state["splits"]
        self.bins, self._pos, self._lookup = [], None, lookup
        order, splits = self._order, self._splits
        if len(splits) > 2 and lookup is None:
            self._pos = _places(order)
        for b, rmax in enumerate(state["rmax"]):
            lo, hi = int(splits[b]), int(splits[b + 1])
            grid = CellGrid.from_state(centres[lo:hi], BoundedTree._grid_state(state, b))
            self.bins.append((grid, order[lo:hi], float(rmax)))
        return self

    def centres_of(self, ids: np.ndarray) -> np.ndarray:
        """Centres (k, 3) of primitives ``ids``."""
        if self._lookup is not None:
            return self._lookup(ids)
        return self._centres[ids if self._pos is None else self._pos[ids]]

    def within(self, point: np.ndarray, distance: float) -> np.ndarray:
        """Ids (ascending) of every primitive that may have a point within ``distance`` of
        ``point`` (a superset: the callers measure exactly; a tie among them goes to the
        lowest id)."""
        found = [ids[grid.ball(point, distance + rmax)] for grid, ids, rmax in self.bins]
        return np.sort(np.concatenate(found)) if found else np.empty(0, dtype=int)

    def nearest_centres(self, point: np.ndarray) -> np.ndarray:
        """One id per bin: the primitive whose centre is nearest (an upper-bound seed)."""
        return np.array([ids[grid.nearest(point)] for grid, ids, _ in self.bins], dtype=int)


def _is_permutation(order: np.ndarray) -> bool:
    """Whether ``order`` (n,), already known to be in [0, n), holds every index once: n
    indices in range cover [0, n) exactly when none repeats.  One scatter into a bool
    array, block by block through one reused index buffer: numpy scatters through intp
    indices, and converting all of an int32 ``order`` at once writes (and page-faults) an
    8n-byte temporary -- by blocks the scatter takes half the time (BENCHMARKS.md, "The
    repeat analyze: the fits without the hat matrix")."""
    n = len(order)
    seen = np.zeros(n, dtype=bool)
    buf = None
    for part in blocks(n):
        if buf is None:  # the first block is the largest
            buf = np.empty(part.stop - part.start, dtype=np.intp)
        ids = buf[: part.stop - part.start]
        ids[...] = order[part]
        seen[ids] = True
    return bool(seen.all())


def _is_ascending(order: np.ndarray) -> bool:
    """Whether ``order`` (n,), already known to be in [0, n), is ``arange(n)``: n strictly
    ascending indices in [0, n) are exactly those.  A one-bin tree's order is that (its
    stable sort of equal levels), and this test is cheaper than :func:`_is_permutation`'s
    scatter."""
    return bool(np.all(order[1:] > order[:-1]))


def _places(order: np.ndarray) -> np.ndarray:
    """The inverse (n,) of the permutation ``order``: each id's place in it."""
    places = np.empty(len(order), dtype=INDEX)
    places[order] = np.arange(len(order), dtype=INDEX)
    return places


def segment_distances(point: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Distances (n,) from ``point`` to segments ``a``-``b`` (n, 3) and the parameter t."""
    ab = b - a
    t = np.einsum("ij,ij->i", point - a, ab) / np.einsum("ij,ij->i", ab, ab)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - point, axis=1), t


def closest_points(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Closest point (n, 3) of each triangle (n, 3, 3) to each point (n, 3).

    Ericson, *Real-Time Collision Detection*, ClosestPtPointTriangle, vectorised: the same
    operations as ``trimesh.triangles.closest_point`` (trimesh 4.x, MIT licence), so the
    results are identical, without importing trimesh for it.
    """
    result = np.zeros_like(points, dtype=np.float64)
    remain = np.ones(len(points), dtype=bool)
    ones = [1.0, 1.0, 1.0]  # x @ ones: a faster row sum
    a, b, c = triangles[:, 0, :], triangles[:, 1, :], triangles[:, 2, :]
    ab, ac, ap = b - a, c - a, points - a
    d1, d2 = np.dot(ab * ap, ones), np.dot(ac * ap, ones)
    is_a = (d1 <= 0.0) & (d2 <= 0.0)  # vertex region of A
    if is_a.any():
        result[is_a] = a[is_a]
        remain[is_a] = False
    collapsed_ab = np.all(ab == 0.0, axis=1)  # A = B: the segment AC (or a point)
    if collapsed_ab.any():
        segment = ac[collapsed_ab]
        length_squared = np.sum(segment**2, axis=1)
        factor = np.zeros(len(segment), dtype=np.float64)
        np.divide(
            np.sum(ap[collapsed_ab] * segment, axis=1),
            length_squared,
            out=factor,
            where=length_squared > 0,
        )
        result[collapsed_ab] = a[collapsed_ab] + np.clip(factor, 0, 1)[:, None] * segment
        remain[collapsed_ab] = False
    bp = points - b
    d3, d4 = np.dot(ab * bp, ones), np.dot(ac * bp, ones)
    is_b = (d3 >= 0.0) & (d4 <= d3) & remain  # vertex region of B
    if is_b.any():
        result[is_b] = b[is_b]
        remain[is_b] = False
    vc = (d1 * d4) - (d3 * d2)
    is_ab = (vc <= 0.0) & (d1 >= 0.0) & (d3 <= 0.0) & remain  # edge region of AB
    if is_ab.any():
        v = (d1[is_ab] / (d1[is_ab] - d3[is_ab])).reshape((-1, 1))
        result[is_ab] = a[is_ab] + (v * ab[is_ab])
        remain[is_ab] = False
    cp = points - c
    d5, d6 = np.dot(ab * cp, ones), np.dot(ac * cp, ones)
    is_c = (d6 >= 0.0) & (d5 <= d6) & remain  # vertex region of C
    if is_c.any():
        result[is_c] = c[is_c]
        remain[is_c] = False
    vb = (d5 * d2) - (d1 * d6)
    is_ac = (vb <= 0.0) & (d2 >= 0.0) & (d6 <= 0.0) & remain  # edge region of AC
    if is_ac.any():
        w = (d2[is_ac] / (d2[is_ac] - d6[is_ac])).reshape((-1, 1))
        result[is_ac] = a[is_ac] + w * ac[is_ac]
        remain[is_ac] = False
    va = (d3 * d6) - (d5 * d4)
    is_bc = (va <= 0.0) & ((d4 - d3) >= 0.0) & ((d5 - d6) >= 0.0) & remain  # edge BC
    if is_bc.any():
        d43 = d4[is_bc] - d3[is_bc]
        w = (d43 / (d43 + (d5[is_bc] - d6[is_bc]))).reshape((-1, 1))
        result[is_bc] = b[is_bc] + w * (c[is_bc] - b[is_bc])
        remain[is_bc] = False
    if remain.any():  # inside the face: barycentric coordinates
        denom = 1.0 / (va[remain] + vb[remain] + vc[remain])
        v = (vb[remain] * denom).reshape((-1, 1))
        w = (vc[remain] * denom).reshape((-1, 1))
        result[remain] = a[remain] + (ab[remain] * v) + (ac[remain] * w)
    return result


def winding_numbers(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Generalised winding numbers (k,) of ``points`` (k, 3) [m] with respect to the
    triangles ``vertices[faces]``: the solid angles they subtend over 4 pi (Van Oosterom
    and Strackee, IEEE Trans. Biomed. Eng. 30(2), 1983).  For a closed, outward-wound
    shell: 1 inside, 0 outside, 1/2 on the surface; -1 inside an inward-wound one."""
    points = np.atleast_2d(points)
    total = np.zeros(len(points))
    step = max(1, (1 << 17) // len(points))  # (k, step, 3) temporaries of ~3 MB
    for start in range(0, len(faces), step):
        tri = vertices[faces[start : start + step]]
        a, b, c = (tri[None, :, j, :] - points[:, None, :] for j in range(3))
        la, lb, lc = (np.sqrt(np.einsum("kfi,kfi->kf", x, x)) for x in (a, b, c))
        det = np.einsum("kfi,kfi->kf", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("kfi,kfi->kf", a, b) * lc
            + np.einsum("kfi,kfi->kf", a, c) * lb
            + np.einsum("kfi,kfi->kf", b, c) * la
        )
        total += 2.0 * np.arctan2(det, den).sum(axis=1)
    return total / (4.0 * np.pi)
