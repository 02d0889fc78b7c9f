"""Spatial search on a mesh: bounded k-d trees, exact closest points, winding numbers."""

from __future__ import annotations

from typing import Any

import numpy as np

from fixstiff.geometry.mesh.arrays import INDEX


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
        from scipy.spatial import cKDTree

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
            # unbalanced trees build ~2x faster; queries are few
            tree = cKDTree(self._centres[lo:hi], balanced_tree=False, compact_nodes=False)
            self.bins.append((tree, ids, float(radii[ids].max())))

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
