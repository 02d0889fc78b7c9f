"""Mesh repair at load: merge coincident vertices, drop degenerate and duplicate faces,
make the winding consistent and the normals point out of the part.

Everything here is numpy (scipy's k-d tree only for a cluster of many vertices to
merge): no trimesh repair function is used (``fix_winding`` and
``fix_normals`` need networkx, which fixstiff does not depend on).
"""

from __future__ import annotations

import math

import numpy as np

from fixstiff.errors import MeshError
from fixstiff.geometry.mesh.arrays import (
    INDEX,
    blocks,
    bounds,
    components,
    dot_rows,
    face_data,
    mix,
    mm,
    take_rows,
    unique_ids,
)
from fixstiff.geometry.mesh.shells import Shells
from fixstiff.geometry.mesh.topology import Topology

#: A face is degenerate when its height is below this fraction of its longest edge.
DEGENERATE_HEIGHT = 1e-10
#: Sizes [m] outside this range draw a unit warning.
PLAUSIBLE_SIZE = (1e-3, 5.0)
#: Sizes [m] outside this range are refused by :func:`load_mesh` itself, before its
#: areas, volumes and relative tolerances overflow or underflow (size^3 stays within
#: float64).  The plausible size of a part is checked where the fixture file is read
#: (``units.PLAUSIBLE["length"]``), with the file's location.
SIZE_LIMITS = (1e-30, 1e30)
#: Direction of the sweep that finds candidate pairs for the vertex merge: generic, so
#: that no grid or symmetry plane of a CAD part is perpendicular to it.
_SWEEP = np.array([0.5410027, 0.6201943, 0.5681234]) / np.linalg.norm(
    [0.5410027, 0.6201943, 0.5681234]
)


def first_occurrence(first: np.ndarray, inverse: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Groups renumbered in the order of their first members: ``first`` (k,) the first
    member of each group, ``inverse`` each member's group; both in the new numbers."""
    order = np.argsort(first, kind="stable")
    rank = np.empty(len(order), dtype=INDEX)
    rank[order] = np.arange(len(order), dtype=INDEX)
    return first[order], rank[inverse]


def merge_exact(corners: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Merge bit-identical vertices (``-0.0`` is ``0.0``), in first-occurrence order.

    Parameters
    ----------
    corners : (n, 3) float64
    faces : (m, 3) int

    Returns
    -------
    vertices : (u, 3) float64
    faces : (m, 3) int32
    """
    rows = corners + 0.0
    bits = rows.view(np.uint64)
    key = mix(mix(mix(bits[:, 0]) ^ bits[:, 1]) ^ bits[:, 2])
    order = np.argsort(key, kind="stable")  # a group's first member first
    ks = key[order]
    new = np.empty(len(ks), dtype=bool)
    new[0], new[1:] = True, ks[1:] != ks[:-1]
    inverse = np.empty(len(ks), dtype=np.int64)
    inverse[order] = np.cumsum(new) - 1
    first = order[new]
    if not np.array_equal(rows[first][inverse], rows):  # a 64-bit hash collision
        _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
        inverse = inverse.ravel()
    first, inverse = first_occurrence(first, inverse)
    return rows[first], inverse[faces].astype(INDEX)


def merge_close(
    vertices: np.ndarray, faces: np.ndarray, relative: float
) -> tuple[np.ndarray, np.ndarray, int]:
    """Merge vertices closer than ``relative`` times the bounding-box diagonal.

    Vertices within the distance are linked and each connected group becomes its
    lowest-numbered vertex, so the order of the kept vertices is unchanged and a mesh
    with nothing to merge comes back as it was.  A rounding grid would split pairs that
    straddle a cell boundary (0.0 vs -2.7e-16 does, on any grid).  The pairs: two
    vertices within ``r`` have projections on any direction within ``r``, so only the
    vertices in runs of sorted projections with gaps <= ``r`` can pair (on a generic
    direction, none at all for most meshes); :func:`_close_pairs` finds the pairs among
    those and :func:`.arrays.components` the groups (no scipy import on a cold load).

    Parameters
    ----------
    vertices : (n, 3) float [m]
    faces : (m, 3) int
    relative : float
        :attr:`~fixstiff.tolerances.Tolerances.mesh_merge`.

    Returns
    -------
    vertices : (u, 3) float, faces : (m, 3) int32, merged : int
        The number of vertices merged away.
    """
    lo, hi = bounds(vertices)
    diagonal = float(np.linalg.norm(hi - lo))
    radius = relative * diagonal
    if radius == 0.0 or len(vertices) < 2:
        return vertices, faces.astype(INDEX, copy=False), 0
    proj = vertices @ _SWEEP
    # the sorted projections alone say whether any pair can exist (most meshes: none),
    # and which values the candidates have: a sort of floats is ~5x faster than their
    # argsort, and the few candidates are found by their values (a vertex whose
    # projection equals a candidate's is one: a gap of 0)
    ordered = np.sort(proj)
    close = np.diff(ordered) <= radius
    if not close.any():
        return vertices, faces.astype(INDEX, copy=False), 0
    member = np.zeros(len(vertices), dtype=bool)
    member[:-1] |= close
    member[1:] |= close
    values = ordered[member]  # ascending
    del ordered, close, member
    at = np.minimum(np.searchsorted(values, proj), len(values) - 1)
    candidates = np.flatnonzero(values[at] == proj)  # ascending
    del values, at
    pairs = _close_pairs(vertices[candidates], proj[candidates], radius)
    del proj
    if len(pairs) == 0:
        return vertices, faces.astype(INDEX, copy=False), 0
    pairs = candidates[pairs]
    n = len(vertices)
    n_groups, label = components(n, pairs[:, 0], pairs[:, 1])
    # the lowest vertex of each group represents it
    first = np.full(n_groups, n, dtype=np.int64)
    np.minimum.at(first, label, np.arange(n))
    first, inverse = first_occurrence(first, label)
    return take_rows(vertices, first), inverse[faces], n - n_groups


#: Candidate pairs per point, in the order of the projections, beyond which
#: :func:`_close_pairs` takes scipy's k-d tree (a cluster of many vertices within the
#: merge distance: the pass per offset would be quadratic in its size).
_MAX_OFFSET = 32


def _close_pairs(points: np.ndarray, proj: np.ndarray, radius: float) -> np.ndarray:
    """Index pairs (k, 2), i < j, of the rows of ``points`` (n, 3) at most ``radius``
    apart (``|x_i - x_j|^2 <= radius^2``, summed x, y, z as scipy's ``query_pairs``
    does); ``proj`` (n,): their projections on :data:`_SWEEP`.

    Two points within ``radius`` have projections within it, so in the order of the
    projections each point is paired with the next ones while they are that close: one
    vectorised pass per offset, as many passes as the largest run of close projections
    (the candidates of :func:`merge_close` come in pairs and triples).  Beyond
    :data:`_MAX_OFFSET` the k-d tree finds them (the same pairs).
    """
    order = np.argsort(proj, kind="stable")
    p = proj[order]
    found = []
    for offset in range(1, len(p)):
        near = np.flatnonzero(p[offset:] - p[:-offset] <= radius)
        if len(near) == 0:
            break
        if offset > _MAX_OFFSET:
            from scipy.spatial import cKDTree

            pairs = cKDTree(points).query_pairs(radius, output_type="ndarray")
            return pairs.astype(np.int64).reshape(-1, 2)
        i, j = order[near], order[near + offset]
        d = points[i] - points[j]
        within = np.flatnonzero(
            d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2] <= radius * radius
        )
        found.append(np.column_stack([np.minimum(i, j), np.maximum(i, j)])[within])
    if not found:
        return np.empty((0, 2), dtype=np.int64)
    return np.concatenate(found).astype(np.int64)


def drop_degenerate(
    vertices: np.ndarray, faces: np.ndarray, field: str, warnings: list[str]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Faces with area (height above DEGENERATE_HEIGHT of the longest edge, so the test
    does not depend on units) and their :func:`face_data` (without ``longest_sq``, with
    ``six_v``); MeshError if there are none."""
    data = face_data(vertices, faces, volumes=True)
    cross, longest_sq = data["cross"], data.pop("longest_sq")
    good = np.empty(len(faces), dtype=bool)
    for b in blocks(len(faces)):  # (whole, the products would be a face-sized temporary)
        np.greater(
            dot_rows(cross[b], cross[b]), DEGENERATE_HEIGHT**2 * longest_sq[b] ** 2, out=good[b]
        )
    del longest_sq
    if not good.any():
        raise MeshError(
            "mesh has only degenerate (zero-area) faces",
            field=field,
            value=f"{len(good)} faces",
            expected="triangles with area",
        )
    if not good.all():
        warnings.append(f"removed {int((~good).sum())} degenerate (zero-area) faces")
        faces = faces[good]
        data = {k: v[good] for k, v in data.items()}
    return faces, data


def drop_duplicates(
    faces: np.ndarray, topo: Topology, warnings: list[str]
) -> tuple[np.ndarray, Topology]:
    """Remove faces on the same three vertices.  Such faces sit on edges with more than two
    faces, or are the two faces of a manifold edge, so only those are examined."""
    # the two faces of an edge are twins when their third vertices coincide
    twin = topo.pair_twin
    # (unique_ids, not np.union1d: np.unique imports numpy.ma, ~12 ms of every cold load)
    suspects = unique_ids(
        np.concatenate(
            [topo.nonmanifold_faces(), np.concatenate([topo.pair_a[twin], topo.pair_b[twin]]) // 3]
        )
    )
    if len(suspects) == 0:
        return faces, topo
    _, keep = np.unique(np.sort(faces[suspects], axis=1), axis=0, return_index=True)
    drop = np.setdiff1d(suspects, suspects[keep])
    if len(drop) == 0:
        return faces, topo
    warnings.append(f"removed {len(drop)} duplicate faces")
    faces = np.delete(faces, drop, axis=0)
    del topo
    return faces, Topology(faces)


def consistent_winding(
    vertices: np.ndarray, faces: np.ndarray, topo: Topology, field: str
) -> np.ndarray | None:
    """Faces to flip (an (m,) bool mask) so that every manifold edge is walked in opposite
    directions by its two faces, or None if the winding is already consistent.

    A breadth-first search over the faces would give each face the parity of its path to
    a root; the same parities come from the connected components of the *orientation
    double cover*: face ``f`` has two copies, ``f+`` (as wound) and ``f-`` (flipped); an
    edge whose faces agree links ``a+``-``b+`` and ``a-``-``b-``, one whose faces disagree
    links ``a+``-``b-`` and ``a-``-``b+``.  A shell is orientable exactly when ``f+`` and
    ``f-`` fall in different components; the faces in the component of the shell's larger
    half keep their winding (fewest flips: a CAD export with a few flipped faces keeps
    the exporter's orientation), the others are flipped.

    Raises
    ------
    MeshError
        A shell is non-orientable (a Moebius strip): its inside is undefined.
    """
    if len(topo.pair_a) == 0:  # no face shares an edge with another: nothing to agree on
        return None
    agree = topo.pair_agree
    if agree.all():
        return None
    m = len(faces)
    fa, fb = topo.pair_a // 3, topo.pair_b // 3
    cross = np.where(agree, 0, m).astype(INDEX)  # a disagreeing edge crosses to the copies
    rows = np.concatenate([fa, fa + m])
    cols = np.concatenate([fb + cross, (fb + m - cross)])
    del fa, fb, cross
    _, label = components(2 * m, rows, cols)
    del rows, cols
    plus, minus = label[:m], label[m:]
    twisted = plus == minus
    if twisted.any():
        face = int(np.flatnonzero(twisted)[0])
        raise MeshError(
            "face winding cannot be made consistent (non-orientable surface, e.g. a "
            f"Moebius strip, through face {face} at {mm(vertices[faces[face]].mean(axis=0))} "
            "mm): the inside of the part is undefined",
            field=field,
            value=f"{int(twisted.sum())} faces on non-orientable shells",
            expected="an orientable (closed) surface",
        )
    size = np.bincount(plus, minlength=2 * m)  # faces kept as wound if that half is kept
    # keep the larger half; on a tie, the half holding the lower-numbered component
    keep_plus = (size[plus] > size[minus]) | ((size[plus] == size[minus]) & (plus < minus))
    return ~keep_plus


def orient(
    vertices: np.ndarray,
    faces: np.ndarray,
    topo: Topology,
    field: str,
    warnings: list[str],
    six_v: np.ndarray | None = None,
) -> tuple[np.ndarray, Topology, Shells, bool]:
    """Consistent winding, normals out of the part.

    Returns (faces, topology, shells, whether any face was flipped).  Each closed shell
    is turned so that the material lies inside the outermost shells and outside the
    cavities nested in them: outermost shells get a positive volume; a nested shell keeps
    its winding relative to the shell around it (CAD exports wind a cavity inward), so it
    is flipped only together with an inside-out outermost shell.  Open shells keep their
    winding: their inside is what the winding says.  ``six_v``: the faces'
    :func:`.arrays.triple` as :func:`face_data` computed them, if still these faces.
    """
    flips = consistent_winding(vertices, faces, topo, field)
    flipped = flips is not None
    if flips is not None:
        faces = faces.copy()
        faces[flips] = faces[flips, ::-1]
        topo = topo.flip(flips)
        warnings.append(f"face winding was inconsistent: fixed ({int(flips.sum())} faces flipped)")
    shells = Shells.build(vertices, faces, topo, six_v if flips is None else None)
    turn = shells.turn_out()
    if turn is not None:
        mask = turn[shells.label]
        if mask.all():
            faces = faces[:, ::-1].copy()
            topo = topo.flip()
        else:
            faces = faces.copy()
            faces[mask] = faces[mask, ::-1]
            topo = topo.flip(mask)
        shells = shells.turned(turn)
        flipped = True
        warnings.append("face normals pointed into the part: inverted")
    if not topo.watertight:
        warnings.append(
            "mesh is not watertight: the inside is taken from the face winding; "
            "contacts at open edges are refused"
        )
    warnings.extend(shells.warnings())
    return faces, topo, shells, flipped


def check_size(size: float, scale: float, field: str) -> None:
    """Refuse a bounding-box diagonal [m] outside SIZE_LIMITS (or not finite): the later
    steps (areas, volumes, tolerances relative to the size) would overflow or underflow.
    Blamed on ``scale`` when one was given."""
    low, high = SIZE_LIMITS
    if math.isfinite(size) and low <= size <= high:
        return
    if scale != 1.0:
        where, what = field.rsplit(".", 1)[0] + ".scale", f"scale {scale:g} makes the mesh"
    else:
        where, what = field, "the mesh is"
    raise MeshError(
        f"{what} {size:.3g} m across: beyond what can be computed with",
        field=where,
        value=scale if scale != 1.0 else f"{size:.3g} m",
        expected=f"a mesh between {low:g} m and {high:g} m across",
    )


def check_units(vertices: np.ndarray, scale: float, warnings: list[str]) -> None:
    """Warn when the part size [m] looks like the wrong unit."""
    lo, hi = bounds(vertices)
    size = float(np.max(hi - lo))
    low, high = PLAUSIBLE_SIZE
    if size > high:
        hint = "set part.scale: 0.001" if scale == 1.0 else "check part.scale"
        warnings.append(f"mesh size {size:.4g} m looks like millimetres: {hint}")
    elif size < low:
        warnings.append(
            f"mesh size {size:.4g} m is very small: check part.scale (is the "
            "file already in metres?)"
        )
