"""Part meshes: load a CAD mesh, place fixels on it, fit normals and principal curvatures.

:func:`load_mesh` reads any file trimesh reads (STL, OBJ, PLY, ...), applies the unit
``scale``, removes degenerate and duplicate faces, makes the winding consistent and the
normals point out of the part, and warns when the size looks like the wrong unit.
:meth:`PartMesh.locate` turns a fixel point into a :class:`~fixstiff.surface.SurfacePoint`:

1. **Closest point.**  Exact point-triangle distances over candidate faces that provably
   include the closest one: faces are binned by circumradius ``R_f`` and a face is a
   candidate when its centroid is within ``d_ub + R_bin`` of the point, ``d_ub`` being an
   exact distance to some face (every point of a face is within ``R_f`` of its centroid).
   trimesh's ``proximity.closest_point`` is not used: it needs rtree, rebuilds a tree on
   every call and its tie-break picks non-closest faces on metre-scaled meshes.
2. **Neighbourhood.**  Faces reached from the closest face without crossing a sharp, open
   or non-manifold edge and whose normals stay within 45 degrees of its normal (so a wall
   on the other side of a thin plate or beyond an edge never enters the fit).
3. **Local fit.**  Weighted least-squares height fits ``h(u, v)`` (Gaussian weights) in the
   tangent frame of the closest face, for several degrees and neighbourhood radii.  Which
   one is reported is decided from the data (Lepski's rule): the least noisy fit whose
   second derivatives agree, within their standard errors, with every noisier fit.  On
   exact meshes that is a degree-4 fit on a small neighbourhood, on noisy ones a degree-2
   fit on a large one.
4. **Geometry.**  Normal, principal curvatures and directions of the fitted surface (first
   and second fundamental forms).  Vertex normals are not used: on CAD-style faceted
   cylinders they are ~20 degrees off.

trimesh is imported only inside this module's functions, and not at all for a binary
STL (read here; closest points computed here) unless the winding needs repair or
:attr:`PartMesh.mesh` is used; importing :mod:`fixstiff` does not import this module.

Memory: indices are int32, the STL is read in blocks, sorts run bucket by bucket and
per-face arrays are computed block by block, so that loading and locating on a 1M-face
STL peaks at ~3x the mesh's own arrays (float64 vertices + int64 faces; BENCHMARKS.md).
"""

from __future__ import annotations

import logging
import math
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from fixstiff import tolerances as _tolerances
from fixstiff.errors import GeometryError, MeshError
from fixstiff.geometry.surface import SurfacePoint

log = logging.getLogger(__name__)

#: Vertices the smallest fit neighbourhood must hold (before the normal filter).
MIN_VERTICES = 30
#: Neighbourhood radius at least this many shortest edges of the closest face.
MIN_EDGES = 3.0
#: Faces whose normal is farther than this from the closest face's stay out of the fit [deg].
NORMAL_WINDOW_DEG = 45.0
#: Candidate fits: (polynomial degree, neighbourhood radius over the base radius), from the
#: most flexible (least bias, most noise) to the smoothest (least noise, most bias).
FIT_CANDIDATES: tuple[tuple[int, float], ...] = (
    (4, 1.0),
    (4, 1.5),
    (3, 1.5),
    (2, 1.7),
    (2, 2.7),
)
#: Lepski's rule: two fits agree when their second derivatives differ by at most this many
#: combined standard errors.
AGREEMENT_SIGMAS = 4.0
#: A curvature within this many standard errors of zero is reported flat.
FLAT_SIGMAS = 3.0
#: Neighbouring faces whose normals' cosine is within this of 1 are coplanar.
PLANAR_COS = 1e-10
#: A face is degenerate when its height is below this fraction of its longest edge.
DEGENERATE_HEIGHT = 1e-10
#: Sizes [m] outside this range draw a unit warning.
PLAUSIBLE_SIZE = (1e-3, 5.0)

_KIND_SMOOTH, _KIND_SHARP, _KIND_OPEN, _KIND_NONMANIFOLD = 0, 1, 2, 3


#: Faces (or face-edge rows) per block when large per-face arrays are computed block by
#: block: the temporaries of a block stay small (~1 MB) instead of several copies of the
#: whole mesh.
_BLOCK = 1 << 15
#: Face-edge rows sorted at a time when the edge topology is built: a bucket of this size
#: sorts ~2x faster than one sort of all rows (cache), and its temporaries stay small.
_ROWS_PER_BUCKET = 1 << 18
#: Vertex and face indices are stored as int32 (half the bytes of int64).
_INDEX = np.int32


def _blocks(n: int, size: int | None = None):
    """Slices covering range(n) in blocks of ``size`` (default ``_BLOCK``)."""
    size = size or _BLOCK
    for start in range(0, n, size):
        yield slice(start, min(start + size, n))


# --------------------------------------------------------------------------- loading


def load_mesh(path: str | Path, scale: float = 1.0, *, field: str = "part.mesh") -> PartMesh:
    """Read a part mesh, clean and orient it.

    Vertices closer than ``MERGE_RELATIVE`` of the part size are merged (STL stores three
    per triangle), degenerate and duplicate faces dropped, the winding made consistent and,
    for a closed mesh, the normals turned out of the part.

    A binary STL is read without trimesh (and trimesh is not imported unless the winding
    needs repair or :attr:`PartMesh.mesh` is used); other formats are read by trimesh.

    Parameters
    ----------
    path : str or Path
        Any mesh file trimesh reads (STL, OBJ, PLY, OFF, GLB, ...).
    scale : float
        Factor from file units to metres (``0.001`` for a file in millimetres).
    field : str
        Fixture-file field named in errors.

    Returns
    -------
    PartMesh
        The cleaned mesh with its warnings.

    Raises
    ------
    MeshError
        Missing or empty file, not a mesh, only degenerate faces, a bad ``scale``, or a
        winding that cannot be made consistent (non-orientable surface).
    """
    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise MeshError(
            "mesh scale must be a positive number",
            field=field.rsplit(".", 1)[0] + ".scale",
            value=scale,
            expected="a positive factor to metres",
        )
    vertices, faces, merged = _read(Path(path), field)
    vertices = vertices * float(scale)
    if not merged:
        vertices, faces = _merge_vertices(vertices, faces)
    faces = np.ascontiguousarray(faces, dtype=_INDEX)
    warnings: list[str] = []
    data: dict[str, np.ndarray] | None
    faces, data = _drop_degenerate(vertices, faces, field, warnings)
    topo = _Topology(faces)
    n_faces = len(faces)
    faces, topo = _drop_duplicates(faces, topo, warnings)
    faces, topo, flipped = _orient(vertices, faces, topo, field, warnings)
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    if not used.all():  # unreferenced vertices would distort neighbourhoods
        # the renumbering keeps the vertex order, hence the edge order and the topology
        remap = (np.cumsum(used) - 1).astype(_INDEX)
        vertices, faces = vertices[used], remap[faces]
    del used
    _check_units(vertices, scale, warnings)
    for text in warnings:  # callers show PartMesh.warnings; log for library users
        log.info("%s: %s", path, text)
    if len(faces) != n_faces or flipped:
        data = None  # PartMesh recomputes the face data
    # handed over in a dict that PartMesh empties, so that the topology (only needed to
    # build the edge tables) is freed before the search trees are built
    parts = {"topology": topo, "face_data": data}
    del topo, data
    return PartMesh._from_arrays(vertices, faces, parts, warnings=warnings, field=field)


def _read(path: Path, field: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """Vertices (n, 3) float, faces (m, 3) int of a file and whether duplicate vertices
    are already merged; MeshError saying why not."""
    expected = "a mesh file (STL, OBJ, PLY, ...)"
    if not path.is_file():
        raise MeshError("mesh file not found", field=field, value=str(path), expected=expected)
    if path.stat().st_size == 0:
        raise MeshError("mesh file is empty", field=field, value=str(path), expected=expected)
    raw = _read_binary_stl(path)
    if raw is not None:
        return (*raw, True)
    import trimesh  # ~0.3 s on top of scipy: only for what the fast reader does not read

    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise MeshError(
            f"cannot read mesh file: {exc}", field=field, value=str(path), expected=expected
        ) from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError("file holds no triangles", field=field, value=str(path), expected=expected)
    vertices = np.asarray(loaded.vertices, dtype=float)
    if not np.all(np.isfinite(vertices)):
        raise MeshError("mesh has non-finite vertex coordinates", field=field, value=str(path))
    return vertices, np.asarray(loaded.faces, dtype=np.int64), False


_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])
#: Hash buckets (top bits of the corner hash) sorted one at a time by the STL reader.
_STL_BUCKET_BITS = 4


def _read_binary_stl(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Binary STL read straight into arrays (trimesh's reader is ~5x slower), or None if
    the file is not a well-formed binary STL (trimesh then reads it).

    STL repeats each shared vertex with identical floats, so corners are merged on their
    float32 bit patterns (through a 64-bit hash, collisions checked) and only the unique
    vertices are converted to float64.  The file is read in blocks into the corner array
    and the hashes; the hashes are then sorted bucket by bucket (their top bits), which
    numbers the vertices in hash order as one sort would, with small temporaries.

    Returns
    -------
    vertices : (n, 3) float64
    faces : (m, 3) int32
    """
    if path.suffix.lower() != ".stl":
        return None
    size = path.stat().st_size
    with path.open("rb") as fh:
        head = fh.read(84)
        if len(head) < 84:
            return None
        count = int(np.frombuffer(head, dtype="<u4", count=1, offset=80)[0])
        if count == 0 or size != 84 + 50 * count:
            return None
        corners = np.empty((3 * count, 3), dtype=np.float32)
        key = np.empty(3 * count, dtype=np.uint64)
        per_block = _BLOCK
        buf = bytearray(per_block * _STL_RECORD.itemsize)
        for block in _blocks(count, per_block):
            n = block.stop - block.start
            view = memoryview(buf)[: n * _STL_RECORD.itemsize]
            if fh.readinto(view) != len(view):
                return None
            records = np.frombuffer(buf, dtype=_STL_RECORD, count=n)
            rows = slice(3 * block.start, 3 * block.stop)
            c = corners[rows]
            np.add(records["v"].reshape(-1, 3), np.float32(0.0), out=c)  # -0.0 -> 0.0
            if not np.all(np.isfinite(c)):
                return None
            key[rows] = _corner_key(c)
        del buf, records, view
    top = (key >> np.uint64(64 - _STL_BUCKET_BITS)).astype(np.uint8)
    inverse = np.empty(len(key), dtype=_INDEX)
    first, n_groups = [], 0
    for bucket in range(1 << _STL_BUCKET_BITS):
        rows = np.flatnonzero(top == bucket)
        if len(rows) == 0:
            continue
        kb = key[rows]
        order = np.argsort(kb)
        kb, rows = kb[order], rows[order]
        del order
        new = np.empty(len(kb), dtype=bool)
        new[0] = True
        np.not_equal(kb[1:], kb[:-1], out=new[1:])
        inverse[rows] = np.cumsum(new, dtype=_INDEX) + (n_groups - 1)
        first.append(rows[new])
        n_groups += int(np.count_nonzero(new))
        del kb, rows, new
    del key, top
    unique = corners[np.concatenate(first)]
    del first
    for block in _blocks(len(corners), 8 * _BLOCK):  # a 64-bit hash collision: sort rows
        if not np.array_equal(unique[inverse[block]], corners[block]):
            _, first_row, inv = np.unique(corners, axis=0, return_index=True, return_inverse=True)
            unique, inverse = corners[first_row], inv.ravel().astype(_INDEX)
            break
    del corners
    return unique.astype(float), inverse.reshape(-1, 3)


def _corner_key(corners: np.ndarray) -> np.ndarray:
    """64-bit hash (n,) of float32 corners (n, 3) through their bit patterns."""
    bits = corners.view(np.uint32).astype(np.uint64)
    return _mix((bits[:, 0] << np.uint64(32)) | bits[:, 1]) ^ _mix(bits[:, 2] + np.uint64(1))


#: Vertices closer than this fraction of the part size are one vertex.
MERGE_RELATIVE = 1e-10


def _mix(x: np.ndarray) -> np.ndarray:
    """splitmix64 finaliser: a well-spread 64-bit hash of uint64 keys."""
    x = x ^ (x >> np.uint64(30))
    x = x * np.uint64(0xBF58476D1CE4E5B9)
    x = x ^ (x >> np.uint64(27))
    x = x * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def _group(key: np.ndarray, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group equal ``rows`` (n, 3) through their 64-bit hashes ``key`` (n,).

    Sorting one uint64 is several times faster than sorting rows; a hash collision is
    detected and falls back to sorting rows.

    Returns
    -------
    first : (u,) int
        One row index per group.
    inverse : (n,) int
        Group of every row.
    """
    order = np.argsort(key)
    ks = key[order]
    new = np.empty(len(ks), dtype=bool)
    new[0], new[1:] = True, ks[1:] != ks[:-1]
    inverse = np.empty(len(ks), dtype=np.int64)
    inverse[order] = np.cumsum(new) - 1
    first = order[new]
    if not np.array_equal(rows[first][inverse], rows):
        _, first, inverse = np.unique(rows, axis=0, return_index=True, return_inverse=True)
    return first, inverse.ravel()


def _merge_vertices(vertices: np.ndarray, faces: np.ndarray):
    """Merge vertices equal on a grid of MERGE_RELATIVE times the part size."""
    size = float(np.max(vertices.max(axis=0) - vertices.min(axis=0))) or 1.0
    grid = np.round(vertices / (size * MERGE_RELATIVE)).astype(np.int64)
    key = grid.view(np.uint64)
    first, inverse = _group(_mix(_mix(_mix(key[:, 0]) ^ key[:, 1]) ^ key[:, 2]), grid)
    if len(first) == len(vertices):
        return vertices, faces
    return vertices[first], inverse[faces]


def _drop_degenerate(
    vertices: np.ndarray, faces: np.ndarray, field: str, warnings: list[str]
) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Faces with area (height above DEGENERATE_HEIGHT of the longest edge, so the test
    does not depend on units) and their :func:`_face_data` (without ``longest_sq``);
    MeshError if there are none."""
    data = _face_data(vertices, faces)
    cross = data["cross"]
    good = np.einsum("ij,ij->i", cross, cross) > DEGENERATE_HEIGHT**2 * data.pop("longest_sq") ** 2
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


def _face_data(vertices: np.ndarray, faces: np.ndarray) -> dict[str, np.ndarray]:
    """Per face (m faces): ``cross`` (m, 3) [m^2] = e0 x e1 (twice the area, along the
    outward normal), ``longest_sq`` (m,) [m^2] and ``circum`` (m,) [m], the farthest
    vertex from the centroid (:func:`_centroids`; not kept: the face tree holds them).
    Computed block by block (the temporaries would otherwise be ~12 face arrays)."""
    m = len(faces)
    out = {"cross": np.empty((m, 3)), "longest_sq": np.empty(m), "circum": np.empty(m)}
    for b in _blocks(m):
        f = faces[b]
        v0, v1, v2 = (vertices[f[:, k]] for k in range(3))
        e0, e1, e2 = v1 - v0, v2 - v1, v0 - v2
        out["longest_sq"][b] = np.maximum.reduce(
            [np.einsum("ij,ij->i", e, e) for e in (e0, e1, e2)]
        )
        centroid = (v0 + v1 + v2) / 3.0
        circum_sq = np.maximum.reduce(
            [np.einsum("ij,ij->i", d, d) for d in (v0 - centroid, v1 - centroid, v2 - centroid)]
        )
        out["cross"][b] = np.cross(e0, e1)
        out["circum"][b] = np.sqrt(circum_sq)
    return out


def _centroids(vertices: np.ndarray, faces: np.ndarray, ids: np.ndarray) -> np.ndarray:
    """Centroids (k, 3) [m] of faces ``ids``, block by block."""
    out = np.empty((len(ids), 3))
    for b in _blocks(len(ids)):
        f = faces[ids[b]]
        out[b] = (vertices[f[:, 0]] + vertices[f[:, 1]] + vertices[f[:, 2]]) / 3.0
    return out


def _row_vertex(flat: np.ndarray, rows: np.ndarray, shift: int) -> np.ndarray:
    """Vertex ``shift`` corners after the start of face-edge rows ``rows`` (0: the
    edge's start, 1: its end, 2: the face's third vertex); ``flat`` = faces.ravel()."""
    k = rows % 3
    return flat[rows - k + (k + shift) % 3]


class _Topology:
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
        The two face-edge rows of each manifold edge.
    others : (j,) int32
        Ids of the other edges, ascending: open (one face) or non-manifold (more).
    other_counts : (j,) int32
        Faces on each of them.
    other_rows : (sum(other_counts),) int32
        Their face-edge rows, edge after edge.
    """

    n_edges: int
    pairs: np.ndarray
    pair_a: np.ndarray
    pair_b: np.ndarray
    others: np.ndarray
    other_counts: np.ndarray
    other_rows: np.ndarray

    def __init__(self, faces: np.ndarray) -> None:
        m = len(faces)
        n_vertices = int(faces.max()) + 1
        n_buckets = max(1, min(255, (3 * m) // _ROWS_PER_BUCKET))
        # bucket of each row by its lower vertex; the int64 keys lower * n + higher are
        # made bucket by bucket (holding them all would double this method's memory)
        bucket: np.ndarray = np.empty((m, 3), dtype=np.uint8)
        for b in _blocks(m):
            f = faces[b].astype(np.int64)
            for k in range(3):
                bucket[b, k] = np.minimum(f[:, k], f[:, (k + 1) % 3]) * n_buckets // n_vertices
        bucket = bucket.ravel()
        flat = faces.ravel()
        parts: dict[str, list[np.ndarray]] = {
            name: []
            for name in ("pairs", "pair_a", "pair_b", "others", "other_counts", "other_rows")
        }

        def add(name: str, values: np.ndarray) -> None:
            parts[name].append(values.astype(_INDEX))

        n_edges = 0
        for b in range(n_buckets):
            rows = np.flatnonzero(bucket == b)
            if len(rows) == 0:
                continue
            start_v = _row_vertex(flat, rows, 0).astype(np.int64)
            end_v = _row_vertex(flat, rows, 1).astype(np.int64)
            kb = np.minimum(start_v, end_v) * n_vertices + np.maximum(start_v, end_v)
            del start_v, end_v
            order = np.argsort(kb)
            kb, rows = kb[order], rows[order]
            new = np.empty(len(kb), dtype=bool)
            new[0] = True
            np.not_equal(kb[1:], kb[:-1], out=new[1:])
            start = np.flatnonzero(new)
            counts = np.diff(np.append(start, len(kb)))
            two = counts == 2
            add("pairs", n_edges + np.flatnonzero(two))
            add("pair_a", rows[start[two]])
            add("pair_b", rows[start[two] + 1])
            if not two.all():
                ids = np.flatnonzero(~two)
                add("others", n_edges + ids)
                add("other_counts", counts[ids])
                add("other_rows", rows[np.repeat(~two, counts)])
            n_edges += len(start)
            del kb, rows, order, new, start, counts, two
        del bucket
        self.n_edges = n_edges
        for name, values in parts.items():
            setattr(self, name, np.concatenate(values) if values else np.empty(0, _INDEX))
            values.clear()

    def winding_consistent(self, faces: np.ndarray) -> bool:
        """Each manifold edge is walked in opposite directions by its two faces."""
        flat = faces.ravel()
        return all(
            np.array_equal(
                _row_vertex(flat, self.pair_a[b], 0), _row_vertex(flat, self.pair_b[b], 1)
            )
            for b in _blocks(len(self.pair_a), 8 * _BLOCK)
        )

    @property
    def watertight(self) -> bool:
        return len(self.others) == 0

    def other_first_rows(self) -> np.ndarray:
        """One face-edge row of each of ``others``."""
        return self.other_rows[np.cumsum(self.other_counts) - self.other_counts]

    def nonmanifold_faces(self) -> np.ndarray:
        """Faces on the edges shared by more than two faces."""
        member = np.repeat(self.other_counts > 2, self.other_counts)
        return np.unique(self.other_rows[member] // 3)

    def flip(self) -> _Topology:
        """The topology after every face ``(a, b, c)`` became ``(c, b, a)``: the same edges;
        row ``k`` of a face becomes row ``(1, 0, 2)[k]`` (``(a, b)`` is now ``(b, a)``)."""
        new_k = np.array([1, 0, 2], dtype=_INDEX)
        for rows in (self.pair_a, self.pair_b, self.other_rows):
            k = rows % 3
            rows += new_k[k] - k
        return self


def _edge_vertices(faces: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """(lower, higher) vertex (k, 2) of the edges of face-edge rows ``rows``."""
    flat = faces.ravel()
    a, b = _row_vertex(flat, rows, 0), _row_vertex(flat, rows, 1)
    return np.column_stack([np.minimum(a, b), np.maximum(a, b)])


def _drop_duplicates(faces: np.ndarray, topo: _Topology, warnings: list[str]):
    """Remove faces on the same three vertices.  Such faces sit on edges with more than two
    faces, or are the two faces of a manifold edge, so only those are examined."""
    flat = faces.ravel()
    # the two faces of an edge are twins when their third vertices coincide
    twin = np.empty(len(topo.pair_a), dtype=bool)
    for b in _blocks(len(twin), 8 * _BLOCK):
        twin[b] = _row_vertex(flat, topo.pair_a[b], 2) == _row_vertex(flat, topo.pair_b[b], 2)
    suspects = np.union1d(
        topo.nonmanifold_faces(), np.concatenate([topo.pair_a[twin], topo.pair_b[twin]]) // 3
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
    return faces, _Topology(faces)


def _signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume enclosed by a closed mesh [m^3], negative when its normals point inward."""
    total = 0.0
    for b in _blocks(len(faces)):
        v0, v1, v2 = (vertices[faces[b, k]] for k in range(3))
        total += float(np.einsum("ij,ij->", v0, np.cross(v1, v2)))
    return total / 6.0


def _orient(
    vertices: np.ndarray, faces: np.ndarray, topo: _Topology, field: str, warnings: list[str]
):
    """Consistent winding, normals out of the part; returns (faces, topology, whether any
    face was flipped)."""
    flipped = False
    if not topo.winding_consistent(faces):
        import trimesh

        flipped = True
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        trimesh.repair.fix_winding(mesh)  # slow BFS over faces, only when needed
        faces = np.ascontiguousarray(mesh.faces, dtype=_INDEX)
        del mesh
        topo = _Topology(faces)
        if not topo.winding_consistent(faces):
            raise MeshError(
                "face winding cannot be made consistent (non-orientable surface): the "
                "inside of the part is undefined",
                field=field,
                expected="an orientable (closed) surface",
            )
        warnings.append("face winding was inconsistent: fixed")
    if topo.watertight:
        if _signed_volume(vertices, faces) < 0:
            faces = faces[:, ::-1].copy()
            topo = topo.flip()
            flipped = True
            warnings.append("face normals pointed into the part: inverted")
    else:
        warnings.append(
            "mesh is not watertight: the inside is taken from the face winding; "
            "contacts at open edges are refused"
        )
    return faces, topo, flipped


def _check_units(vertices: np.ndarray, scale: float, warnings: list[str]) -> None:
    """Warn when the part size [m] looks like the wrong unit."""
    size = float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    low, high = PLAUSIBLE_SIZE
    if size > high:
        hint = "set part.scale: 0.001" if scale == 1.0 else "check part.scale"
        warnings.append(f"mesh size {size:.4g} m looks like millimetres: {hint}")
    elif size < low:
        warnings.append(
            f"mesh size {size:.4g} m is very small: check part.scale (is the "
            "file already in metres?)"
        )


# --------------------------------------------------------------------------- spatial search


class _BoundedTree:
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
        order = np.argsort(level, kind="stable").astype(_INDEX)
        splits = np.flatnonzero(np.diff(level[order])) + 1
        del level
        if callable(centres):
            self._centres = centres(order)
        else:
            self._centres = centres[order] if len(splits) else centres
        if len(splits):  # with one bin the ids are in order: no lookup table
            self._pos = np.empty(len(order), dtype=_INDEX)
            self._pos[order] = np.arange(len(order), dtype=_INDEX)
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


def _segment_distances(point: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Distances (n,) from ``point`` to segments ``a``-``b`` (n, 3) and the parameter t."""
    ab = b - a
    t = np.einsum("ij,ij->i", point - a, ab) / np.einsum("ij,ij->i", ab, ab)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(a + t[:, None] * ab - point, axis=1), t


# --------------------------------------------------------------------------- the part mesh


class PartMesh:
    """A cleaned part mesh that places fixels and fits the local surface geometry.

    Parameters
    ----------
    mesh : trimesh.Trimesh
        Already cleaned and oriented (see :func:`load_mesh`), in metres.
    warnings : list of str
        What loading noticed.
    tol : Tolerances
        Thresholds (``on_surface``, ``mesh_flat``, ``mesh_sharp_angle``,
        ``mesh_edge_clearance``).
    field : str
        Fixture-file field of the mesh, named in mesh errors.

    Attributes
    ----------
    mesh : trimesh.Trimesh
        The mesh after scale, merge and winding fix; normals point out of the part.  For a
        mesh from :func:`load_mesh` it is made (and trimesh imported) on first access.
    warnings : list of str
        E.g. ``"mesh size 120 m looks like millimetres: set part.scale: 0.001"``.
    characteristic_length : float [m]
        Half the bounding-box diagonal.
    n_vertices, n_faces : int
    """

    def __init__(
        self,
        mesh,
        *,
        warnings: list[str] | None = None,
        tol: _tolerances.Tolerances | None = None,
        field: str = "part.mesh",
        topology: _Topology | None = None,
        _face_data: dict[str, np.ndarray] | None = None,
    ) -> None:
        self.mesh = mesh  # an instance attribute: the lazy property below is not used
        faces = np.ascontiguousarray(mesh.faces, dtype=_INDEX)
        self._setup(
            np.asarray(mesh.vertices, dtype=float),
            faces,
            {"topology": topology, "face_data": _face_data},
            warnings,
            tol,
            field,
        )

    @classmethod
    def _from_arrays(
        cls,
        vertices: np.ndarray,
        faces: np.ndarray,
        parts: dict,
        *,
        warnings: list[str] | None = None,
        tol: _tolerances.Tolerances | None = None,
        field: str = "part.mesh",
    ) -> PartMesh:
        """A PartMesh of cleaned arrays, without trimesh; ``parts`` may hold the
        ``topology`` and ``face_data`` of these faces (taken out of the dict)."""
        self = cls.__new__(cls)
        self._setup(vertices, faces, parts, warnings, tol, field)
        return self

    def _setup(
        self,
        vertices: np.ndarray,
        faces: np.ndarray,
        parts: dict,
        warnings: list[str] | None,
        tol: _tolerances.Tolerances | None,
        field: str,
    ) -> None:
        self.warnings = list(warnings or [])
        self.tol = tol or _tolerances.DEFAULT
        self.field = field
        self._vertices, self._faces = vertices, faces
        lo, hi = vertices.min(axis=0), vertices.max(axis=0)
        self.characteristic_length = 0.5 * float(np.linalg.norm(hi - lo))
        data = parts.pop("face_data", None) or _face_data(vertices, faces)
        normals = data["cross"]  # normalised in place: no second (m, 3) array
        normals /= np.sqrt(np.einsum("ij,ij->i", normals, normals))[:, None]
        self._normals, self._circum = normals, data["circum"]
        del data
        self._build_edges(parts.pop("topology", None) or _Topology(faces))
        self._face_tree = _BoundedTree(lambda ids: _centroids(vertices, faces, ids), self._circum)
        self._mask = np.zeros(len(faces), dtype=bool)  # BFS scratch, kept all-False

    @cached_property
    def mesh(self):
        """The cleaned mesh as a ``trimesh.Trimesh`` (made on first access)."""
        import trimesh

        return trimesh.Trimesh(self._vertices.copy(), self._faces, process=False)

    @property
    def n_vertices(self) -> int:
        return len(self._vertices)

    @property
    def n_faces(self) -> int:
        return len(self._faces)

    # ---------------------------------------------------------------- topology

    def _build_edges(self, topo: _Topology) -> None:
        """Per face-edge neighbour across smooth edges, and the tree of feature edges."""
        nf = len(self._faces)
        cos_sharp = math.cos(math.radians(self.tol.mesh_sharp_angle))
        neighbour = np.full(3 * nf, -1, dtype=_INDEX)
        sharp_ids, sharp_rows, sharp_angle = [], [], []
        for b in _blocks(len(topo.pairs), 8 * _BLOCK):
            fe_a, fe_b = topo.pair_a[b], topo.pair_b[b]
            fa, fb = fe_a // 3, fe_b // 3
            cosang = np.einsum("ij,ij->i", self._normals[fa], self._normals[fb])
            smooth = cosang >= cos_sharp
            neighbour[fe_a[smooth]] = fb[smooth]
            neighbour[fe_b[smooth]] = fa[smooth]
            sharp = ~smooth
            sharp_ids.append(topo.pairs[b][sharp])
            sharp_rows.append(fe_a[sharp])
            sharp_angle.append(np.degrees(np.arccos(np.clip(cosang[sharp], -1, 1))))
        self._neighbour = neighbour.reshape(nf, 3)
        n_other = len(topo.others)
        ids = np.concatenate(sharp_ids + [topo.others])
        rows = np.concatenate(sharp_rows + [topo.other_first_rows()])
        kind = np.concatenate(
            [
                np.full(len(ids) - n_other, _KIND_SHARP, dtype=np.int8),
                np.where(topo.other_counts > 2, _KIND_NONMANIFOLD, _KIND_OPEN).astype(np.int8),
            ]
        )
        angle = np.concatenate(sharp_angle + [np.full(n_other, np.nan)])
        order = np.argsort(ids, kind="stable")  # feature edges in edge order
        self._feat_vertices = _edge_vertices(self._faces, rows[order])
        self._feat_ends = self._vertices[self._feat_vertices]  # (k, 2, 3)
        self._feat_kind = kind[order]
        self._feat_angle = angle[order]
        mid = self._feat_ends.mean(axis=1)
        half = 0.5 * np.linalg.norm(self._feat_ends[:, 1] - self._feat_ends[:, 0], axis=1)
        self._feat_tree = _BoundedTree(mid, half)
        self.n_sharp_edges = int((self._feat_kind == _KIND_SHARP).sum())
        self.n_open_edges = int((self._feat_kind == _KIND_OPEN).sum())
        self.n_nonmanifold_edges = int((self._feat_kind == _KIND_NONMANIFOLD).sum())

    # ---------------------------------------------------------------- public API

    def locate(
        self, point, *, field: str = "fixels[0].point", max_distance: float | None = None
    ) -> SurfacePoint:
        """Closest surface point of a fixel with the fitted normal and curvature.

        Parameters
        ----------
        point : (3,) float [m]
            The fixel's contact point, in the part's frame.
        field : str
            Fixture-file field named in errors.
        max_distance : float [m], optional
            Farthest the point may be from the surface; default
            ``tol.on_surface * characteristic_length``.

        Returns
        -------
        SurfacePoint
            ``point`` on the mesh, inward ``normal`` and principal ``radii`` /
            ``directions`` of the fitted surface (``inf`` where flat), ``distance``,
            ``source="mesh"`` and ``fit`` = {residual [m], radius [m], n_vertices, degree,
            face, offset [m], curvature_sigma [1/m], normal_deviation_deg, candidates}.

        Raises
        ------
        GeometryError
            The point is farther than ``max_distance`` from the surface, or within
            ``tol.mesh_edge_clearance * characteristic_length`` of a sharp edge or corner,
            or too few vertices surround it to fit a surface.
        MeshError
            The mesh is non-manifold or open where the fixel sits.
        """
        p = np.asarray(point, dtype=float).reshape(-1)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise GeometryError(
                "a fixel point must be 3 finite coordinates",
                field=field,
                value=point,
                expected="[x, y, z] in metres",
            )
        face, x, dist = self._closest(p)
        limit = (
            self.tol.on_surface * self.characteristic_length
            if max_distance is None
            else float(max_distance)
        )
        if dist > limit:
            raise GeometryError(
                f"point is {dist * 1e3:.4g} mm from the part surface (closest surface point "
                f"{_mm(x)} mm); at most {limit * 1e3:.3g} mm is accepted",
                field=field,
                value=p.tolist(),
                expected="a point on the part surface",
            )
        self._check_features(x, field)
        return self._fit_surface(face, x, dist, field)

    def locate_many(self, points, *, fields=None) -> list[SurfacePoint]:
        """:meth:`locate` for each row of ``points``.

        Parameters
        ----------
        points : (M, 3) float [m]
        fields : sequence of str, optional
            One field name per point; default ``fixels[i].point``.

        Returns
        -------
        list of SurfacePoint
        """
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        if fields is None:
            fields = [f"fixels[{i}].point" for i in range(len(pts))]
        return [self.locate(p, field=f) for p, f in zip(pts, fields, strict=True)]

    def sample_points(self) -> np.ndarray:
        """Points (M, 3) [m] of the part for maximal deflection: all its vertices.

        A point's displacement ``|v + omega x r|`` is convex in r, so its maximum over the
        part is at a vertex of the convex hull -- one of the mesh's vertices.  Taking them
        all is exact and, at ~2 ms a load, much cheaper than building the hull (0.5 s at
        100k faces)."""
        return self._vertices.copy()

    # ---------------------------------------------------------------- closest point

    def _closest(self, p: np.ndarray) -> tuple[int, np.ndarray, float]:
        """(face id, closest point (3,) [m], distance [m]) by exact search."""
        seed = self._face_tree.nearest_centres(p)
        _, _, d_seed = self._exact(seed, p)
        candidates = self._face_tree.within(p, float(d_seed.min()) * (1 + 1e-12))
        ids, pts, dist = self._exact(candidates, p)
        best = int(np.argmin(dist))
        return int(ids[best]), pts[best], float(dist[best])

    def _exact(self, ids: np.ndarray, p: np.ndarray):
        pts = _closest_points(self._vertices[self._faces[ids]], np.broadcast_to(p, (len(ids), 3)))
        return ids, pts, np.linalg.norm(pts - p, axis=1)

    # ---------------------------------------------------------------- sharp features

    def _features_near(self, x: np.ndarray, radius: float):
        """(feature ids, distances, segment parameters) of feature edges within radius."""
        ids = self._feat_tree.within(x, radius)
        if len(ids) == 0:
            return ids, np.empty(0), np.empty(0)
        ends = self._feat_ends[ids]
        dist, t = _segment_distances(x, ends[:, 0], ends[:, 1])
        keep = dist <= radius
        return ids[keep], dist[keep], t[keep]

    def _check_features(self, x: np.ndarray, field: str) -> None:
        """Refuse a contact on or near a sharp edge, corner, open or non-manifold edge."""
        clearance = self.tol.mesh_edge_clearance * self.characteristic_length
        ids, dist, t = self._features_near(x, clearance)
        if len(ids) == 0:
            return
        worst = int(np.argmin(dist))
        i, d = int(ids[worst]), float(dist[worst])
        a, b = self._feat_ends[i]
        kind = int(self._feat_kind[i])
        where = f"{d * 1e3:.3g} mm from the contact; keep at least {clearance * 1e3:.3g} mm away"
        edge = f"edge {_mm(a)}-{_mm(b)} mm (vertices {self._feat_vertices[i].tolist()})"
        if kind == _KIND_NONMANIFOLD:
            raise MeshError(
                f"mesh is non-manifold at the contact: {edge} is shared by more "
                f"than two faces, {d * 1e3:.3g} mm from the contact",
                field=field,
                value=x.tolist(),
                expected="a manifold surface",
            )
        if kind == _KIND_OPEN:
            raise MeshError(
                f"mesh is open at the contact: boundary {edge}, {d * 1e3:.3g} mm from the contact",
                field=field,
                value=x.tolist(),
                expected="a closed surface",
            )
        tw = float(t[worst])
        if min(tw, 1 - tw) * np.linalg.norm(b - a) <= clearance:
            corner = a if tw < 0.5 else b
            near = np.linalg.norm(self._feat_ends[ids] - corner, axis=2).min(axis=1) == 0
            if near.sum() >= 2:
                raise GeometryError(
                    f"point is at a corner of the part ({_mm(corner)} mm, where "
                    f"{int(near.sum())} sharp edges meet), {where}",
                    field=field,
                    value=x.tolist(),
                    expected="a point on a smooth face",
                )
        raise GeometryError(
            f"point is on a sharp {edge}, angle between faces "
            f"{self._feat_angle[i]:.1f} deg, {where}",
            field=field,
            value=x.tolist(),
            expected="a point on a smooth face",
        )

    # ---------------------------------------------------------------- neighbourhood

    def _region(self, face: int, x: np.ndarray, radius: float) -> np.ndarray:
        """Faces reachable from ``face`` across smooth edges, within ``radius`` of ``x``
        and within NORMAL_WINDOW_DEG of its normal."""
        n0 = self._normals[face]
        cos_window = math.cos(math.radians(NORMAL_WINDOW_DEG))
        mask = self._mask
        mask[face] = True
        kept = [np.array([face])]
        visited = [kept[0]]
        frontier = kept[0]
        try:
            while len(frontier):
                nb = self._neighbour[frontier].ravel()
                nb = np.unique(nb[nb >= 0])
                nb = nb[~mask[nb]]
                mask[nb] = True  # visited, whether kept or not
                visited.append(nb)
                near = (
                    np.linalg.norm(self._face_tree.centres_of(nb) - x, axis=1) - self._circum[nb]
                ) <= radius
                facing = self._normals[nb] @ n0 >= cos_window
                frontier = nb[near & facing]
                kept.append(frontier)
        finally:
            mask[np.concatenate(visited)] = False  # scratch stays all-False between calls
        return np.concatenate(kept)

    # ---------------------------------------------------------------- fitting

    def _fit_surface(self, face: int, x: np.ndarray, dist: float, field: str) -> SurfacePoint:
        """Fit the candidates, pick one by Lepski's rule, return its geometry."""
        n_out = self._normals[face]
        frame = _frame(n_out)
        base = self._base_radius(face, x)
        big = base * max(f for _, f in FIT_CANDIDATES)
        faces = self._region(face, x, big)
        vids = np.unique(self._faces[faces])
        rel = self._vertices[vids] - x
        r = np.linalg.norm(rel, axis=1)
        if np.min(self._normals[faces] @ n_out) >= 1.0 - PLANAR_COS:
            # CAD flats are a few big triangles: too few vertices to fit, and exactly flat
            return self._flat_point(frame, n_out, face, x, dist, rel, r)
        if (r <= base).sum() < MIN_VERTICES and len(vids) > (r <= base).sum():
            # the normal window or an edge cut the neighbourhood: widen within the region
            base = max(base, float(np.sort(r)[min(MIN_VERTICES, len(r)) - 1]))
        local = np.column_stack([rel @ frame[0], rel @ frame[1], rel @ n_out])
        fits = [
            f
            for f in (_fit(local, r, deg, base * factor) for deg, factor in FIT_CANDIDATES)
            if f is not None
        ]
        if not fits:
            raise GeometryError(
                f"too few mesh vertices around the contact to fit a surface ({len(vids)} "
                f"within {big * 1e3:.3g} mm)",
                field=field,
                value=x.tolist(),
                expected="a finer mesh near the contact",
            )
        chosen = _lepski(fits)
        return self._surface_point(chosen, fits, frame, n_out, face, x, dist)

    def _base_radius(self, face: int, x: np.ndarray) -> float:
        """Smallest neighbourhood: MIN_VERTICES vertices, and MIN_EDGES shortest edges."""
        tri = self._vertices[self._faces[face]]
        shortest = float(np.linalg.norm(tri - np.roll(tri, 1, axis=0), axis=1).min())
        k = min(MIN_VERTICES, len(self._vertices))
        r_k = float(np.atleast_1d(self._vertex_tree.query(x, k=k)[0])[-1])
        return max(MIN_EDGES * shortest, r_k)

    def _flat_point(
        self,
        frame: np.ndarray,
        n_out: np.ndarray,
        face: int,
        x: np.ndarray,
        dist: float,
        rel: np.ndarray,
        r: np.ndarray,
    ) -> SurfacePoint:
        """SurfacePoint of a contact whose whole neighbourhood is one plane."""
        info = {
            "residual": float(np.max(np.abs(rel @ n_out))),
            "radius": float(r.max()),
            "n_vertices": len(r),
            "degree": 1,
            "face": face,
            "offset": 0.0,
            "curvature_sigma": [0.0, 0.0],
            "normal_deviation_deg": 0.0,
            "candidates": [],
        }
        return SurfacePoint(
            point=x.copy(),
            normal=-n_out,
            radii=np.array([np.inf, np.inf]),
            directions=frame.copy(),
            distance=dist,
            source="mesh",
            fit=info,
        )

    @cached_property
    def _vertex_tree(self):
        from scipy.spatial import cKDTree

        return cKDTree(self._vertices, balanced_tree=False, compact_nodes=False)

    def _surface_point(
        self,
        fit: dict,
        fits: list[dict],
        frame: np.ndarray,
        n_out: np.ndarray,
        face: int,
        x: np.ndarray,
        dist: float,
    ) -> SurfacePoint:
        """SurfacePoint of the fitted height function at the origin of the local frame."""
        gu, gv = fit["gradient"]
        huu, huv, hvv = fit["hessian"]
        w = math.sqrt(1.0 + gu * gu + gv * gv)
        xu, xv = frame[0] + gu * n_out, frame[1] + gv * n_out
        inward = -(n_out - gu * frame[0] - gv * frame[1]) / w
        first = np.array([[1 + gu * gu, gu * gv], [gu * gv, 1 + gv * gv]])
        # second fundamental form against the inward normal: convex -> positive curvature
        second = -np.array([[huu, huv], [huv, hvv]]) / w
        from scipy.linalg import eigh

        kappa, coef = eigh(second, first)  # coef.T @ first @ coef = I: unit 3-D directions
        dirs = coef.T @ np.vstack([xu, xv])
        sigma = _curvature_sigma(fit["hessian_cov"], coef)
        order = np.argsort(-np.abs(kappa))
        kappa, dirs, sigma = kappa[order], dirs[order], sigma[order]
        flat_limit = self.tol.mesh_flat / self.characteristic_length
        flat = np.abs(kappa) <= np.maximum(flat_limit, FLAT_SIGMAS * sigma)
        with np.errstate(divide="ignore"):
            radii = np.where(flat, np.inf, 1.0 / kappa)
        deviation = math.degrees(math.acos(min(1.0, 1.0 / w)))
        info = {
            "residual": fit["residual"],
            "radius": fit["radius"],
            "n_vertices": fit["n_vertices"],
            "degree": fit["degree"],
            "face": face,
            "offset": fit["offset"],
            "curvature_sigma": sigma.tolist(),
            "normal_deviation_deg": deviation,
            "candidates": [(f["degree"], f["radius"], f["n_vertices"]) for f in fits],
        }
        log.debug("mesh fit at %s: %s", x, info)
        return SurfacePoint(
            point=x.copy(),
            normal=inward,
            radii=radii,
            directions=dirs,
            distance=dist,
            source="mesh",
            fit=info,
        )


def _closest_points(triangles: np.ndarray, points: np.ndarray) -> np.ndarray:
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


# --------------------------------------------------------------------------- fit helpers


def _frame(n: np.ndarray) -> np.ndarray:
    """Two unit tangent vectors (2, 3) orthogonal to ``n``."""
    from fixstiff.geometry.surface import tangent_basis

    return tangent_basis(n)


def _monomials(degree: int) -> list[tuple[int, int]]:
    return [(i, d - i) for d in range(degree + 1) for i in range(d, -1, -1)]


def _fit(local: np.ndarray, r: np.ndarray, degree: int, radius: float) -> dict | None:
    """Weighted least-squares height fit ``h(u, v)`` of one degree on one neighbourhood.

    Parameters
    ----------
    local : (n, 3) float [m]
        Vertices in the local frame (u, v, h), origin at the contact.
    r : (n,) float [m]
        Their distances from the contact.
    degree : int
    radius : float [m]
        Neighbourhood radius; Gaussian weights with standard deviation radius / 2.

    Returns
    -------
    dict or None
        ``gradient`` (2,), ``hessian`` (3,) [1/m] (h_uu, h_uv, h_vv), ``hessian_cov`` (3, 3),
        ``offset`` [m], ``residual`` [m], ``radius``, ``n_vertices``, ``degree``, ``sigma``
        (largest Hessian standard error); None if the neighbourhood is too small.
    """
    inside = r <= radius
    terms = _monomials(degree)
    n, p = int(inside.sum()), len(terms)
    if n < p + 5:
        return None
    s = local[inside] / radius  # dimensionless: coefficients of similar size
    wts = np.exp(-2.0 * (r[inside] / radius) ** 2)
    a = np.column_stack([s[:, 0] ** i * s[:, 1] ** j for i, j in terms])
    sw = np.sqrt(wts)
    # tiny ridge growing with the degree: pins coefficients the data cannot see (CAD
    # cylinders have vertices on two rims only) to zero, i.e. to "straight" there
    deg = np.array([i + j for i, j in terms])
    ridge = np.where(deg >= 2, 1e-6 * math.sqrt(wts.sum()) * 10.0 ** (deg - 2), 0.0)
    design = np.vstack([a * sw[:, None], np.diag(ridge)])
    pinv = np.linalg.pinv(design)[:, :n] * sw  # coefficients = pinv @ h
    coef = pinv @ s[:, 2]
    resid = s[:, 2] - a @ coef
    # unbiased noise variance of a weighted fit: E[r^T W r] = var * tr(M^T W M), M = I - A P
    m = np.eye(n) - a @ pinv
    var = float(wts @ resid**2) / float(wts @ (m * m).sum(axis=1))
    cov = var * (pinv @ pinv.T)
    idx = {t: k for k, t in enumerate(terms)}
    # h = radius * f(u / radius, v / radius): h_uu = f_ss / radius etc.
    jac = np.zeros((3, p))
    jac[0, idx[(2, 0)]], jac[1, idx[(1, 1)]], jac[2, idx[(0, 2)]] = 2.0, 1.0, 2.0
    jac /= radius
    hess = jac @ coef
    hcov = jac @ cov @ jac.T
    return {
        "gradient": (float(coef[idx[(1, 0)]]), float(coef[idx[(0, 1)]])),
        "hessian": tuple(float(h) for h in hess),
        "hessian_cov": hcov,
        "sigma": float(np.sqrt(np.max(np.diag(hcov)))),
        "offset": float(coef[0] * radius),
        "residual": float(math.sqrt(wts @ resid**2 / wts.sum()) * radius),
        "radius": float(radius),
        "n_vertices": n,
        "degree": degree,
    }


def _lepski(fits: list[dict]) -> dict:
    """Lepski's rule: walking from the most flexible fit to the smoothest, the last fit
    whose Hessian agrees with every more flexible one within their standard errors.

    Residuals hold model misfit as well as noise, so a smooth fit that is biased on an
    exact mesh disagrees with the (nearly exact) flexible fits and is not taken, while on
    a noisy mesh the flexible fits' large errors let the smooth fit through."""
    chosen = fits[0]
    for k, cand in enumerate(fits[1:], start=1):
        hk, vk = np.array(cand["hessian"]), np.diag(cand["hessian_cov"])
        agrees = all(
            np.all(
                np.abs(hk - np.array(f["hessian"]))
                <= AGREEMENT_SIGMAS * np.sqrt(vk + np.diag(f["hessian_cov"]))
            )
            for f in fits[:k]
        )
        if not agrees:
            break
        chosen = cand
    return chosen


def _curvature_sigma(hcov: np.ndarray, coef: np.ndarray) -> np.ndarray:
    """Standard errors (2,) [1/m] of the principal curvatures ``c^T H c`` (first order)."""
    out = []
    for c in coef.T:
        g = np.array([c[0] ** 2, 2 * c[0] * c[1], c[1] ** 2])
        out.append(math.sqrt(max(0.0, float(g @ hcov @ g))))
    return np.array(out)


def _mm(x: np.ndarray) -> str:
    return "(" + ", ".join(f"{v * 1e3:.4g}" for v in x) + ")"
