"""Spatial search on a mesh: bounded k-d trees, exact closest points, winding numbers."""

from __future__ import annotations

from typing import Any

import numpy as np

from fixstiff.geometry.mesh.arrays import INDEX, blocks, in_range

#: scipy's ``ckdtreenode`` (``ckdtree_decl.h`` in scipy's sources): the node buffer of
#: ``cKDTree.__getstate__`` is an array of these.  A cache entry records the scipy version
#: that wrote it and is only restored by the same one.
#: ``less``/``greater`` are raw pointers, which ``__setstate__`` recomputes from the
#: ``_less``/``_greater`` offsets; a stored buffer has them zeroed (so that it is the same
#: bytes from every build).
TREE_NODE = np.dtype(
    [
        ("split_dim", "<i8"),
        ("children", "<i8"),
        ("split", "<f8"),
        ("start_idx", "<i8"),
        ("end_idx", "<i8"),
        ("less", "<u8"),
        ("greater", "<u8"),
        ("_less", "<i8"),
        ("_greater", "<i8"),
    ]
)
#: ``leafsize`` of every tree built here (scipy's default).
LEAFSIZE = 16


class TreeStateError(ValueError):
    """A k-d tree state that is not what :func:`tree_state` writes (never restored)."""


def tree_state(tree) -> dict[str, np.ndarray]:
    """The arrays that rebuild ``tree`` (a ``cKDTree``) without its data: ``nodes``
    (k, 9) int64 (the :data:`TREE_NODE` fields in order, ``split`` as its bits; pointers
    zeroed), ``indices`` (n,) int64 and ``bounds`` (2, m): mins and maxes.
    :class:`TreeStateError` for a state of another layout."""
    state = tree.__getstate__()
    if len(state) != 10 or state[4] != LEAFSIZE or state[8] is not None:
        raise TreeStateError("cKDTree.__getstate__ of an unknown layout")
    buffer, _, n, m, _, maxes, mins, indices = state[:8]
    raw = np.frombuffer(buffer, dtype=np.uint8)
    if raw.nbytes % TREE_NODE.itemsize or indices.shape != (n,) or indices.dtype != np.int64:
        raise TreeStateError("cKDTree node buffer of an unknown layout")
    # the state's buffer is a fresh copy of the tree's: zeroed in place when writable
    nodes = raw.view(TREE_NODE) if raw.flags.writeable else raw.view(TREE_NODE).copy()
    nodes["less"] = nodes["greater"] = 0
    flat = nodes.view(np.int64).reshape(len(nodes), TREE_NODE.itemsize // 8)
    return {"nodes": flat, "indices": indices, "bounds": np.stack([mins, maxes])}


def check_tree_state(nodes: np.ndarray, indices: np.ndarray, bounds: np.ndarray, n: int) -> str:
    """Why the state cannot be the tree of ``n`` points ("" if it can): every index and
    offset that scipy's C++ follows is in range, and every child comes after its parent
    (so that a query walks a finite tree).  Vectorised, block by block (the node rows
    are read once, while in cache): O(nodes + n)."""
    if nodes.dtype != np.int64 or nodes.ndim != 2 or nodes.shape[1:] != (9,) or not len(nodes):
        return "node layout"
    # every tree here is over 3-D points: the split dimensions index their 3 columns
    if indices.shape != (n,) or bounds.shape != (2, 3) or not np.all(np.isfinite(bounds)):
        return "indices or bounds"
    if not in_range(indices, 0, n):
        return "point index out of range"
    if nodes[0, 1] != n:
        return "root does not hold every point"
    k, m = len(nodes), bounds.shape[1]
    for b in blocks(k, 2):
        rows = nodes[b]
        dim, start, end = rows[:, 0], rows[:, 3], rows[:, 4]
        if not in_range(dim, -1, m):
            return "split dimension"
        if not (in_range(start, 0, n + 1) and in_range(end, 0, n + 1)):
            return "node range"
        if not np.array_equal(rows[:, 1], end - start) or np.any(start > end):
            return "node counts"
        own = np.arange(b.start, b.stop)[dim >= 0]
        for child in (rows[dim >= 0, 7], rows[dim >= 0, 8]):
            if np.any(child <= own) or not in_range(child, 0, k):
                return "child offset"
    return ""


def restore_tree(data: np.ndarray, nodes: np.ndarray, indices: np.ndarray, bounds: np.ndarray):
    """The ``cKDTree`` of :func:`tree_state` over ``data`` (the points it was built on;
    shared, not copied).  The state must have passed :func:`check_tree_state`."""
    from scipy.spatial import cKDTree

    tree = cKDTree.__new__(cKDTree)
    buffer = np.ascontiguousarray(nodes).view("S1").reshape(-1)  # scipy copies it
    n, m = data.shape
    mins, maxes = bounds
    tree.__setstate__((buffer, data, n, m, LEAFSIZE, maxes, mins, indices, None, None))
    return tree


def build_tree(points: np.ndarray):
    """A ``cKDTree`` over ``points``: unbalanced (builds ~2x faster; queries are few)."""
    from scipy.spatial import cKDTree

    return cKDTree(points, leafsize=LEAFSIZE, balanced_tree=False, compact_nodes=False)


class BoundedTree:
    """Primitives with centres and bounding radii; finds all that can lie within a distance.

    Radii are binned by powers of two and each bin has its own k-d tree, so that a few
    huge CAD triangles do not widen every query.  The centres are held once, sorted by
    bin (each tree is built on a slice of them, without a copy); :meth:`centres_of` looks
    them up by primitive id.

    Parameters
    ----------
    centres : (n, 3) float [m], or a function of primitive ids (k,) giving their centres
        (called once for all primitives, in bin order: no unsorted copy is ever held)
    radii : (n,) float [m]
        Every point of primitive ``i`` is within ``radii[i]`` of ``centres[i]``.
    """

    def __init__(self, centres, radii: np.ndarray) -> None:
        self.bins: list[tuple[Any, np.ndarray, float]] = []
        self._pos = None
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
            self._centres = centres[order] if len(splits) else centres
        if len(splits):  # with one bin the ids are in order: no lookup table
            self._pos = np.empty(len(order), dtype=INDEX)
            self._pos[order] = np.arange(len(order), dtype=INDEX)
        for lo, hi in zip(np.r_[0, splits], np.r_[splits, len(order)], strict=True):
            ids = order[lo:hi]
            self.bins.append((build_tree(self._centres[lo:hi]), ids, float(radii[ids].max())))
        self._order, self._splits = order, np.r_[0, splits, len(order)].astype(np.int64)

    def state(self) -> dict[str, np.ndarray]:
        """The tree as plain arrays (the mesh cache): ``order`` (n,) primitive ids in bin
        order, ``splits`` (bins + 1,) where each bin starts in it, ``rmax`` (bins,), and
        the bins' k-d trees (:func:`tree_state`) concatenated: ``nodes``, ``node_splits``
        (bins + 1,), ``indices`` (n,, each bin's into its slice), ``bounds`` (bins, 2, 3).
        The centres are not included (:meth:`from_state` takes them)."""
        if not self.bins:
            return {
                "order": np.empty(0, dtype=INDEX),
                "splits": np.zeros(1, dtype=np.int64),
                "rmax": np.empty(0),
                "nodes": np.empty((0, TREE_NODE.itemsize // 8), dtype=np.int64),
                "node_splits": np.zeros(1, dtype=np.int64),
                "indices": np.empty(0, dtype=np.int64),
                "bounds": np.empty((0, 2, 3)),
            }
        states = [tree_state(tree) for tree, _, _ in self.bins]
        return {
            "order": self._order,
            "splits": self._splits,
            "rmax": np.array([rmax for _, _, rmax in self.bins]),
            "nodes": np.concatenate([s["nodes"] for s in states]),
            "node_splits": np.cumsum([0] + [len(s["nodes"]) for s in states], dtype=np.int64),
            "indices": np.concatenate([s["indices"] for s in states]),
            "bounds": np.stack([s["bounds"] for s in states]),
        }

    @staticmethod
    def check_state(state: dict[str, np.ndarray], n: int) -> str:
        """Why ``state`` cannot be :meth:`state` of a tree over ``n`` primitives ("" if it
        can): shapes, bins that partition the ids, and each bin's :func:`check_tree_state`."""
        order, splits, nsplits = state["order"], state["splits"], state["node_splits"]
        bins = len(state["rmax"])
        if n == 0:
            return "" if bins == 0 and len(order) == 0 else "an empty tree with bins"
        if order.shape != (n,) or state["indices"].shape != (n,) or bins == 0:
            return "tree size"
        if splits.shape != (bins + 1,) or nsplits.shape != (bins + 1,):
            return "tree bins"
        if state["bounds"].shape != (bins, 2, 3) or not np.all(np.isfinite(state["rmax"])):
            return "tree bounds"
        for cuts, total in ((splits, n), (nsplits, len(state["nodes"]))):
            if cuts[0] != 0 or cuts[-1] != total or np.any(np.diff(cuts) <= 0):
                return "tree bin starts"
        if not in_range(order, 0, n):
            return "primitive id out of range"
        for b in range(bins):
            lo, hi = int(splits[b]), int(splits[b + 1])
            why = check_tree_state(
                state["nodes"][nsplits[b] : nsplits[b + 1]],
                state["indices"][lo:hi],
                state["bounds"][b],
                hi - lo,
            )
            if why:
                return f"bin {b}: {why}"
        return ""

    @classmethod
    def from_state(cls, centres: np.ndarray, state: dict[str, np.ndarray]) -> BoundedTree:
        """The tree of :meth:`state` over ``centres`` (in bin order, as the tree held
        them), which must have passed :meth:`check_state`."""
        self = cls.__new__(cls)
        self._centres, self._order, self._splits = centres, state["order"], state["splits"]
        self.bins, self._pos = [], None
        order, splits, nsplits = self._order, self._splits, state["node_splits"]
        if len(splits) > 2:
            self._pos = np.empty(len(order), dtype=INDEX)
            self._pos[order] = np.arange(len(order), dtype=INDEX)
        for b, rmax in enumerate(state["rmax"]):
            lo, hi = int(splits[b]), int(splits[b + 1])
            tree = restore_tree(
                centres[lo:hi],
                state["nodes"][nsplits[b] : nsplits[b + 1]],
                state["indices"][lo:hi],
                state["bounds"][b],
            )
            self.bins.append((tree, order[lo:hi], float(rmax)))
        return self

    def centres_of(self, ids: np.ndarray) -> np.ndarray:
        """Centres (k, 3) of primitives ``ids``."""
        return self._centres[ids if self._pos is None else self._pos[ids]]

    def within(self, point: np.ndarray, distance: float) -> np.ndarray:
        """Ids of every primitive that may have a point within ``distance`` of ``point``."""
        found = [
            ids[tree.query_ball_point(point, distance + rmax)] for tree, ids, rmax in self.bins
        ]
        return np.concatenate(found) if found else np.empty(0, dtype=int)

    def nearest_centres(self, point: np.ndarray) -> np.ndarray:
        """One id per bin: the primitive whose centre is nearest (an upper-bound seed)."""
        return np.array([ids[tree.query(point)[1]] for tree, ids, _ in self.bins], dtype=int)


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
