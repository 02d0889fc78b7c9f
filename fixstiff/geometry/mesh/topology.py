"""Edge topology of a triangle mesh: manifold edges (two faces), open and non-manifold ones."""

from __future__ import annotations

import numpy as np

from fixstiff.geometry.mesh.arrays import (
    INDEX,
    blocks,
    components,
    row_vertex,
    sort_keys,
    unique_ids,
)

#: Face-edge rows sorted at a time when the edge topology is built: each bucket holds
#: ~24 bytes a row of temporaries (at 1M faces the topology's peak is 89 MB at 2^19
#: rows, 124 MB at 2^20, against the pipeline's 129 MB); at 5M faces 2^19 to 2^21 rows
#: take the same 1.4-1.9 s here (2^18: 2.0 s).  A bucket's key and position must fit
#: one int64 for the packed sort (:func:`.arrays.sort_keys`; else a stable argsort).
ROWS_PER_BUCKET = 1 << 19
#: At least this many buckets, so that a smaller mesh's temporaries stay a fraction of it.
MIN_BUCKETS = 8


class Topology:
    """Edges of a triangle mesh, from a sort of the face edges.

    Face-edge row ``r = 3f + k`` is the directed edge ``faces[f, k] -> faces[f, (k+1) % 3]``.
    Edge ids number the unique undirected edges by (lower vertex, higher vertex).  Only
    compact int32 tables are kept (no per-row copy of the edges): the rows are sorted in
    buckets of lower-vertex ranges, which gives the same edge order as one sort.

    Attributes
    ----------
    n_edges : int
    pairs : (k,) int32
        Ids of the manifold edges (two faces), ascending.
    pair_a, pair_b : (k,) int32
        The two face-edge rows of each manifold edge (which is which is not defined).
    pair_agree : (k,) bool
        The two faces walk the edge in opposite directions (their windings agree; kept
        up to date by :meth:`flip`): :meth:`consistent_pairs` of all pairs.
    pair_twin : (k,) bool
        The two faces have the same third vertex (they are duplicates).
    others : (j,) int32
        Ids of the other edges, ascending: open (one face) or non-manifold (more).
    other_counts : (j,) int32
        Faces on each of them.
    other_rows : (sum(other_counts),) int32
        Their face-edge rows, edge after edge.
    """

    def __init__(self, faces: np.ndarray) -> None:
        m = len(faces)
        n_vertices = int(faces.max()) + 1
        n_buckets = max(MIN_BUCKETS, min(255, (3 * m) // ROWS_PER_BUCKET))
        # bucket of each row by its lower vertex; the int64 keys lower * n + higher are
        # made bucket by bucket (holding them all would double this method's memory)
        bucket_of = np.empty((m, 3), dtype=np.uint8)
        for b in blocks(m):
            f = faces[b].astype(np.int64)
            for k in range(3):
                bucket_of[b, k] = np.minimum(f[:, k], f[:, (k + 1) % 3]) * n_buckets // n_vertices
        # the rows of each bucket, ascending: one radix sort of the uint8 bucket numbers
        # (a pass of bucket == k for each of up to 255 buckets costs more)
        bounds = np.zeros(n_buckets + 1, dtype=np.int64)
        np.cumsum(np.bincount(bucket_of.ravel(), minlength=n_buckets), out=bounds[1:])
        by_bucket = np.argsort(bucket_of.ravel(), kind="stable").astype(INDEX)
        del bucket_of
        flat = faces.ravel()
        parts: dict[str, list[np.ndarray]] = {
            name: []
            for name in (
                "pairs",
                "pair_a",
                "pair_b",
                "pair_agree",
                "pair_twin",
                "others",
                "other_counts",
                "other_rows",
            )
        }

        def add(name: str, values: np.ndarray) -> None:
            parts[name].append(values.astype(INDEX))

        n_edges = 0
        for bk in range(n_buckets):
            rows = by_bucket[bounds[bk] : bounds[bk + 1]]
            if len(rows) == 0:
                continue
            start_v, end_v = row_vertex(flat, rows, 0), row_vertex(flat, rows, 1)
            kb = np.minimum(start_v, end_v).astype(np.int64)
            kb -= kb.min()  # the same order, fewer bits for the packed sort
            kb *= n_vertices
            kb += np.maximum(start_v, end_v)  # ordered as lower * n + higher
            # read here, in row order, what the repair asks of every pair: the rows'
            # directions and the faces' third vertices (at random later: ~4x slower)
            forward = start_v < end_v
            third = row_vertex(flat, rows, 2)
            del start_v, end_v
            kb, order = sort_keys(kb)
            rows, forward, third = rows[order], forward[order], third[order]
            del order
            new = np.empty(len(kb), dtype=bool)
            new[0] = True
            np.not_equal(kb[1:], kb[:-1], out=new[1:])
            start = np.flatnonzero(new)
            counts = np.diff(np.append(start, len(kb)))
            two = counts == 2
            add("pairs", n_edges + np.flatnonzero(two))
            add("pair_a", rows[start[two]])
            add("pair_b", rows[start[two] + 1])
            first, second = start[two], start[two] + 1
            parts["pair_agree"].append(forward[first] != forward[second])
            parts["pair_twin"].append(third[first] == third[second])
            if not two.all():
                ids = np.flatnonzero(~two)
                add("others", n_edges + ids)
                add("other_counts", counts[ids])
                add("other_rows", rows[np.repeat(~two, counts)])
            n_edges += len(start)
            del kb, rows, forward, third, new, start, counts, two, first, second
        del by_bucket

        def joined(name: str, dtype=INDEX) -> np.ndarray:
            values = parts.pop(name)
            return np.concatenate(values) if values else np.empty(0, dtype)

        self.n_edges = n_edges
        self.pairs = joined("pairs")
        self.pair_a = joined("pair_a")
        self.pair_b = joined("pair_b")
        self.pair_agree = joined("pair_agree", bool)
        self.pair_twin = joined("pair_twin", bool)
        self.others = joined("others")
        self.other_counts = joined("other_counts")
        self.other_rows = joined("other_rows")

    def winding_consistent(self, faces: np.ndarray) -> bool:
        """Each manifold edge is walked in opposite directions by its two faces."""
        return all(self.consistent_pairs(faces, b).all() for b in blocks(len(self.pair_a), 8))

    def consistent_pairs(self, faces: np.ndarray, which: slice = slice(None)) -> np.ndarray:
        """(k,) bool: the two faces of manifold edge ``pairs[which]`` walk it in opposite
        directions (their windings agree)."""
        flat = faces.ravel()
        return row_vertex(flat, self.pair_a[which], 0) == row_vertex(flat, self.pair_b[which], 1)

    def shell_labels(self, n_faces: int) -> tuple[int, np.ndarray]:
        """Connected components of the faces across manifold edges: (count, (m,) int32
        label of each face), numbered in the order of their lowest faces
        (:func:`.arrays.components`).  A shell is one such component."""
        return components(n_faces, self.pair_a // 3, self.pair_b // 3)

    @property
    def watertight(self) -> bool:
        return len(self.others) == 0

    def other_first_rows(self) -> np.ndarray:
        """One face-edge row of each of ``others``."""
        return self.other_rows[np.cumsum(self.other_counts) - self.other_counts]

    def nonmanifold_faces(self) -> np.ndarray:
        """Faces on the edges shared by more than two faces."""
        member = np.repeat(self.other_counts > 2, self.other_counts)
        return unique_ids(self.other_rows[member] // 3)

    def flip(self, faces: np.ndarray | None = None) -> Topology:
        """The topology after faces ``(a, b, c)`` became ``(c, b, a)`` (all faces, or those
        where the (m,) bool mask ``faces`` is set): the same edges; row ``k`` of a flipped
        face becomes row ``(1, 0, 2)[k]`` (``(a, b)`` is now ``(b, a)``)."""
        new_k = np.array([1, 0, 2], dtype=INDEX)
        if faces is not None:  # a pair with one face flipped changes its agreement
            self.pair_agree ^= faces[self.pair_a // 3] ^ faces[self.pair_b // 3]
        for rows in (self.pair_a, self.pair_b, self.other_rows):
            k = rows % 3
            shift = new_k[k] - k
            if faces is not None:
                shift *= faces[rows // 3]
            rows += shift
        return self


def edge_vertices(faces: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(lower, higher) vertex (k, 2) of the edges of face-edge rows ``rows``."""
    flat = faces.ravel()
    a, b = row_vertex(flat, rows, 0), row_vertex(flat, rows, 1)
    return np.column_stack([np.minimum(a, b), np.maximum(a, b)])
