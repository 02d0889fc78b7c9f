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

trimesh is imported only inside this module's functions; importing :mod:`fixstiff` does
not import this module.
"""

from __future__ import annotations

import logging
import math
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from . import tolerances as _tolerances
from .errors import GeometryError, MeshError
from .surface import SurfacePoint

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


# --------------------------------------------------------------------------- loading


def load_mesh(path: str | Path, scale: float = 1.0, *, field: str = "part.mesh") -> PartMesh:
    """Read a part mesh, clean and orient it.

    Vertices closer than ``MERGE_RELATIVE`` of the part size are merged (STL stores three
    per triangle), degenerate and duplicate faces dropped, the winding made consistent and,
    for a closed mesh, the normals turned out of the part.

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
    import trimesh

    if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
        raise MeshError("mesh scale must be a positive number", field=field.rsplit(".", 1)[0]
                        + ".scale", value=scale, expected="a positive factor to metres")
    vertices, faces, merged = _read(Path(path), field)
    vertices = vertices * float(scale)
    if not merged:
        vertices, faces = _merge_vertices(vertices, faces)
    warnings: list[str] = []
    faces, data = _drop_degenerate(vertices, faces, field, warnings)
    topo = _Topology(faces)
    n_faces = len(faces)
    faces, topo = _drop_duplicates(faces, topo, warnings)
    faces, topo, flipped = _orient(vertices, faces, topo, field, warnings)
    used = np.zeros(len(vertices), dtype=bool)
    used[faces] = True
    if not used.all():  # unreferenced vertices would distort neighbourhoods
        remap = np.cumsum(used) - 1
        vertices, faces = vertices[used], remap[faces]
        topo = _Topology(faces)
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    _check_units(vertices, scale, warnings)
    for text in warnings:  # callers show PartMesh.warnings; log for library users
        log.info("%s: %s", path, text)
    reuse = len(faces) == n_faces and not flipped  # else PartMesh recomputes face data
    return PartMesh(mesh, warnings=warnings, field=field, topology=topo,
                    _face_data=data if reuse else None)


def _read(path: Path, field: str) -> tuple[np.ndarray, np.ndarray, bool]:
    """Vertices (n, 3) float, faces (m, 3) int of a file and whether duplicate vertices
    are already merged; MeshError saying why not."""
    import trimesh

    expected = "a mesh file (STL, OBJ, PLY, ...)"
    if not path.is_file():
        raise MeshError("mesh file not found", field=field, value=str(path), expected=expected)
    if path.stat().st_size == 0:
        raise MeshError("mesh file is empty", field=field, value=str(path), expected=expected)
    raw = _read_binary_stl(path)
    if raw is not None:
        return (*raw, True)
    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise MeshError(f"cannot read mesh file: {exc}", field=field, value=str(path),
                        expected=expected) from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError("file holds no triangles", field=field, value=str(path),
                        expected=expected)
    vertices = np.asarray(loaded.vertices, dtype=float)
    if not np.all(np.isfinite(vertices)):
        raise MeshError("mesh has non-finite vertex coordinates", field=field, value=str(path))
    return vertices, np.asarray(loaded.faces, dtype=np.int64), False


_STL_RECORD = np.dtype([("normal", "<f4", (3,)), ("v", "<f4", (3, 3)), ("attr", "<u2")])


def _read_binary_stl(path: Path) -> tuple[np.ndarray, np.ndarray] | None:
    """Binary STL read straight into arrays (trimesh's reader is ~5x slower), or None if
    the file is not a well-formed binary STL (trimesh then reads it)."""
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
    records = np.fromfile(path, dtype=_STL_RECORD, count=count, offset=84)
    corners = records["v"].reshape(-1, 3) + np.float32(0.0)  # -0.0 -> 0.0: one bit pattern
    if not np.all(np.isfinite(corners)):
        return None
    # STL repeats each shared vertex with identical floats: merge the float32 bit patterns
    # here, converting only the unique vertices to float64
    bits = np.ascontiguousarray(corners).view(np.uint32).astype(np.uint64)
    key = _mix((bits[:, 0] << np.uint64(32)) | bits[:, 1]) ^ _mix(bits[:, 2] + np.uint64(1))
    first, inverse = _group(key, corners)
    return corners[first].astype(float), inverse.reshape(-1, 3)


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


def _drop_degenerate(vertices: np.ndarray, faces: np.ndarray, field: str,
                     warnings: list[str]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Faces with area (height above DEGENERATE_HEIGHT of the longest edge, so the test
    does not depend on units) and their :func:`_face_data`; MeshError if there are none."""
    data = _face_data(vertices, faces)
    cross = data["cross"]
    good = np.einsum("ij,ij->i", cross, cross) > DEGENERATE_HEIGHT**2 * data["longest_sq"]**2
    if not good.any():
        raise MeshError("mesh has only degenerate (zero-area) faces", field=field,
                        value=f"{len(good)} faces", expected="triangles with area")
    if not good.all():
        warnings.append(f"removed {int((~good).sum())} degenerate (zero-area) faces")
        faces = faces[good]
        data = {k: v[good] for k, v in data.items()}
    return faces, data


def _face_data(vertices: np.ndarray, faces: np.ndarray) -> dict[str, np.ndarray]:
    """Per face (m faces): ``cross`` (m, 3) [m^2] = e0 x e1 (twice the area, along the
    outward normal), ``longest_sq`` (m,) [m^2], ``centroid`` (m, 3) [m] and ``circum``
    (m,) [m], the farthest vertex from the centroid."""
    v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
    e0, e1, e2 = v1 - v0, v2 - v1, v0 - v2
    longest_sq = np.maximum.reduce([np.einsum("ij,ij->i", e, e) for e in (e0, e1, e2)])
    centroid = (v0 + v1 + v2) / 3.0
    circum_sq = np.maximum.reduce([np.einsum("ij,ij->i", d, d)
                                   for d in (v0 - centroid, v1 - centroid, v2 - centroid)])
    return {"cross": np.cross(e0, e1), "longest_sq": longest_sq, "centroid": centroid,
            "circum": np.sqrt(circum_sq)}


_face_data_of = _face_data  # PartMesh's keyword of the same name shadows it


class _Topology:
    """Edges of a triangle mesh, from one sort of the face edges.

    Attributes
    ----------
    face_edges : (3m, 2) int
        Directed edges; face ``f`` owns rows ``3f, 3f+1, 3f+2``.
    edges : (e, 2) int
        Unique undirected edges (lower vertex first).
    counts : (e,) int
        Faces per edge: 1 open, 2 manifold, more non-manifold.
    pair_a, pair_b : (k,) int
        The two face-edge rows of each manifold edge ``pairs``.
    pairs : (k,) int
        Ids of the manifold edges.
    """

    def __init__(self, faces: np.ndarray) -> None:
        fe = faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        lo, hi = fe.min(axis=1), fe.max(axis=1)
        key = lo * (int(faces.max()) + 1) + hi
        order = np.argsort(key)
        ks = key[order]
        new = np.empty(len(ks), dtype=bool)
        new[0], new[1:] = True, ks[1:] != ks[:-1]
        start = np.flatnonzero(new)
        self.face_edges = fe
        self.edges = np.column_stack([lo[order[start]], hi[order[start]]])
        self.counts = np.diff(np.append(start, len(ks)))
        self.pairs = np.flatnonzero(self.counts == 2)
        self.pair_a = order[start[self.pairs]]
        self.pair_b = order[start[self.pairs] + 1]
        self.order, self.start = order, start

    @property
    def winding_consistent(self) -> bool:
        """Each manifold edge is walked in opposite directions by its two faces."""
        return bool(np.all(self.face_edges[self.pair_a, 0] == self.face_edges[self.pair_b, 1]))

    @property
    def watertight(self) -> bool:
        return bool(np.all(self.counts == 2))

    def faces_on(self, edge_ids: np.ndarray) -> np.ndarray:
        """Faces that own any of the given edges."""
        rows = [self.order[self.start[e]:self.start[e] + self.counts[e]] for e in edge_ids]
        return np.unique(np.concatenate(rows) // 3) if rows else np.empty(0, dtype=np.int64)


def _drop_duplicates(faces: np.ndarray, topo: _Topology, warnings: list[str]):
    """Remove faces on the same three vertices.  Such faces sit on edges with more than two
    faces, or are the two faces of a manifold edge, so only those are examined."""
    flat = faces.ravel()
    # the two faces of an edge are twins when their third vertices coincide
    third_a = flat[3 * (topo.pair_a // 3) + (topo.pair_a % 3 + 2) % 3]
    third_b = flat[3 * (topo.pair_b // 3) + (topo.pair_b % 3 + 2) % 3]
    twin = third_a == third_b
    suspects = np.union1d(topo.faces_on(np.flatnonzero(topo.counts > 2)),
                          np.concatenate([topo.pair_a[twin], topo.pair_b[twin]]) // 3)
    if len(suspects) == 0:
        return faces, topo
    _, keep = np.unique(np.sort(faces[suspects], axis=1), axis=0, return_index=True)
    drop = np.setdiff1d(suspects, suspects[keep])
    if len(drop) == 0:
        return faces, topo
    warnings.append(f"removed {len(drop)} duplicate faces")
    faces = np.delete(faces, drop, axis=0)
    return faces, _Topology(faces)


def _signed_volume(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Volume enclosed by a closed mesh [m^3], negative when its normals point inward."""
    v0, v1, v2 = (vertices[faces[:, k]] for k in range(3))
    return float(np.einsum("ij,ij->", v0, np.cross(v1, v2))) / 6.0


def _orient(vertices: np.ndarray, faces: np.ndarray, topo: _Topology, field: str,
            warnings: list[str]):
    """Consistent winding, normals out of the part; returns (faces, topology, whether any
    face was flipped)."""
    import trimesh

    flipped = False
    if not topo.winding_consistent:
        flipped = True
        mesh = trimesh.Trimesh(vertices, faces, process=False)
        trimesh.repair.fix_winding(mesh)  # slow BFS over faces, only when needed
        faces = np.asarray(mesh.faces, dtype=np.int64)
        topo = _Topology(faces)
        if not topo.winding_consistent:
            raise MeshError(
                "face winding cannot be made consistent (non-orientable surface): the "
                "inside of the part is undefined", field=field,
                expected="an orientable (closed) surface")
        warnings.append("face winding was inconsistent: fixed")
    if topo.watertight:
        if _signed_volume(vertices, faces) < 0:
            faces = faces[:, ::-1].copy()
            topo = _Topology(faces)
            flipped = True
            warnings.append("face normals pointed into the part: inverted")
    else:
        warnings.append("mesh is not watertight: the inside is taken from the face winding; "
                        "contacts at open edges are refused")
    return faces, topo, flipped


def _check_units(vertices: np.ndarray, scale: float, warnings: list[str]) -> None:
    """Warn when the part size [m] looks like the wrong unit."""
    size = float(np.max(vertices.max(axis=0) - vertices.min(axis=0)))
    low, high = PLAUSIBLE_SIZE
    if size > high:
        hint = "set part.scale: 0.001" if scale == 1.0 else "check part.scale"
        warnings.append(f"mesh size {size:.4g} m looks like millimetres: {hint}")
    elif size < low:
        warnings.append(f"mesh size {size:.4g} m is very small: check part.scale (is the "
                        "file already in metres?)")


# --------------------------------------------------------------------------- spatial search


class _BoundedTree:
    """Primitives with centres and bounding radii; finds all that can lie within a distance.

    Radii are binned by powers of two and each bin has its own k-d tree, so that a few
    huge CAD triangles do not widen every query.

    Parameters
    ----------
    centres : (n, 3) float [m]
    radii : (n,) float [m]
        Every point of primitive ``i`` is within ``radii[i]`` of ``centres[i]``.
    """

    def __init__(self, centres: np.ndarray, radii: np.ndarray) -> None:
        from scipy.spatial import cKDTree

        self.bins: list[tuple[Any, np.ndarray, float]] = []
        if len(radii) == 0:
            return
        top = float(radii.max())
        level = np.floor(np.log2(top / np.maximum(radii, top * 1e-12))).astype(int)
        order = np.argsort(level, kind="stable")
        splits = np.flatnonzero(np.diff(level[order])) + 1
        for ids in np.split(order, splits):
            # unbalanced trees build ~2x faster; queries are few
            tree = cKDTree(centres[ids], balanced_tree=False, compact_nodes=False)
            self.bins.append((tree, ids, float(radii[ids].max())))

    def within(self, point: np.ndarray, distance: float) -> np.ndarray:
        """Ids of every primitive that may have a point within ``distance`` of ``point``."""
        found = [ids[tree.query_ball_point(point, distance + rmax)]
                 for tree, ids, rmax in self.bins]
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
        The mesh after scale, merge and winding fix; normals point out of the part.
    warnings : list of str
        E.g. ``"mesh size 120 m looks like millimetres: set part.scale: 0.001"``.
    characteristic_length : float [m]
        Half the bounding-box diagonal.
    """

    def __init__(self, mesh, *, warnings: list[str] | None = None,
                 tol: _tolerances.Tolerances | None = None, field: str = "part.mesh",
                 topology: _Topology | None = None,
                 _face_data: dict[str, np.ndarray] | None = None) -> None:
        self.mesh = mesh
        self.warnings = list(warnings or [])
        self.tol = tol or _tolerances.DEFAULT
        self.field = field
        self._vertices = np.asarray(mesh.vertices, dtype=float)
        self._faces = np.asarray(mesh.faces, dtype=np.int64)
        lo, hi = self._vertices.min(axis=0), self._vertices.max(axis=0)
        self.characteristic_length = 0.5 * float(np.linalg.norm(hi - lo))
        data = _face_data or _face_data_of(self._vertices, self._faces)
        normals = data["cross"]
        self._normals = normals / np.sqrt(np.einsum("ij,ij->i", normals, normals))[:, None]
        centroids, circum = data["centroid"], data["circum"]
        self._face_tree = _BoundedTree(centroids, circum)
        self._centroids, self._circum = centroids, circum
        self._build_edges(topology or _Topology(self._faces))
        self._mask = np.zeros(len(self._faces), dtype=bool)  # BFS scratch, kept all-False

    # ---------------------------------------------------------------- topology

    def _build_edges(self, topo: _Topology) -> None:
        """Per face-edge neighbour across smooth edges, and the tree of feature edges."""
        nf = len(self._faces)
        counts = topo.counts
        kind = np.full(len(counts), _KIND_OPEN, dtype=np.int8)
        kind[counts > 2] = _KIND_NONMANIFOLD
        angle = np.full(len(counts), np.nan)
        fe_a, fe_b = topo.pair_a, topo.pair_b
        fa, fb = fe_a // 3, fe_b // 3
        cosang = np.einsum("ij,ij->i", self._normals[fa], self._normals[fb])
        smooth = cosang >= math.cos(math.radians(self.tol.mesh_sharp_angle))
        kind[topo.pairs] = np.where(smooth, _KIND_SMOOTH, _KIND_SHARP)
        angle[topo.pairs[~smooth]] = np.degrees(np.arccos(np.clip(cosang[~smooth], -1, 1)))
        neighbour = np.full(3 * nf, -1, dtype=np.int64)
        neighbour[fe_a[smooth]] = fb[smooth]
        neighbour[fe_b[smooth]] = fa[smooth]
        self._neighbour = neighbour.reshape(nf, 3)
        feature = np.flatnonzero(kind != _KIND_SMOOTH)
        self._feat_vertices = topo.edges[feature]
        self._feat_ends = self._vertices[self._feat_vertices]  # (k, 2, 3)
        self._feat_kind = kind[feature]
        self._feat_angle = angle[feature]
        mid = self._feat_ends.mean(axis=1)
        half = 0.5 * np.linalg.norm(self._feat_ends[:, 1] - self._feat_ends[:, 0], axis=1)
        self._feat_tree = _BoundedTree(mid, half)
        self.n_sharp_edges = int((self._feat_kind == _KIND_SHARP).sum())
        self.n_open_edges = int((self._feat_kind == _KIND_OPEN).sum())
        self.n_nonmanifold_edges = int((self._feat_kind == _KIND_NONMANIFOLD).sum())

    # ---------------------------------------------------------------- public API

    def locate(self, point, *, field: str = "fixels[0].point",
               max_distance: float | None = None) -> SurfacePoint:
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
            raise GeometryError("a fixel point must be 3 finite coordinates", field=field,
                                value=point, expected="[x, y, z] in metres")
        face, x, dist = self._closest(p)
        limit = (self.tol.on_surface * self.characteristic_length
                 if max_distance is None else float(max_distance))
        if dist > limit:
            raise GeometryError(
                f"point is {dist * 1e3:.4g} mm from the part surface (closest surface point "
                f"{_mm(x)} mm); at most {limit * 1e3:.3g} mm is accepted", field=field,
                value=p.tolist(), expected="a point on the part surface")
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
        from trimesh.triangles import closest_point

        pts = closest_point(self._vertices[self._faces[ids]], np.broadcast_to(p, (len(ids), 3)))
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
            raise MeshError(f"mesh is non-manifold at the contact: {edge} is shared by more "
                            f"than two faces, {d * 1e3:.3g} mm from the contact", field=field,
                            value=x.tolist(), expected="a manifold surface")
        if kind == _KIND_OPEN:
            raise MeshError(f"mesh is open at the contact: boundary {edge}, "
                            f"{d * 1e3:.3g} mm from the contact", field=field,
                            value=x.tolist(), expected="a closed surface")
        tw = float(t[worst])
        if min(tw, 1 - tw) * np.linalg.norm(b - a) <= clearance:
            corner = a if tw < 0.5 else b
            near = np.linalg.norm(self._feat_ends[ids] - corner, axis=2).min(axis=1) == 0
            if near.sum() >= 2:
                raise GeometryError(
                    f"point is at a corner of the part ({_mm(corner)} mm, where "
                    f"{int(near.sum())} sharp edges meet), {where}", field=field,
                    value=x.tolist(), expected="a point on a smooth face")
        raise GeometryError(
            f"point is on a sharp {edge}, angle between faces "
            f"{self._feat_angle[i]:.1f} deg, {where}", field=field, value=x.tolist(),
            expected="a point on a smooth face")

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
                near = (np.linalg.norm(self._centroids[nb] - x, axis=1)
                        - self._circum[nb]) <= radius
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
        fits = [f for f in (_fit(local, r, deg, base * factor) for deg, factor in FIT_CANDIDATES)
                if f is not None]
        if not fits:
            raise GeometryError(
                f"too few mesh vertices around the contact to fit a surface ({len(vids)} "
                f"within {big * 1e3:.3g} mm)", field=field, value=x.tolist(),
                expected="a finer mesh near the contact")
        chosen = _lepski(fits)
        return self._surface_point(chosen, fits, frame, n_out, face, x, dist)

    def _base_radius(self, face: int, x: np.ndarray) -> float:
        """Smallest neighbourhood: MIN_VERTICES vertices, and MIN_EDGES shortest edges."""
        tri = self._vertices[self._faces[face]]
        shortest = float(np.linalg.norm(tri - np.roll(tri, 1, axis=0), axis=1).min())
        k = min(MIN_VERTICES, len(self._vertices))
        r_k = float(np.atleast_1d(self._vertex_tree.query(x, k=k)[0])[-1])
        return max(MIN_EDGES * shortest, r_k)

    def _flat_point(self, frame: np.ndarray, n_out: np.ndarray, face: int, x: np.ndarray,
                    dist: float, rel: np.ndarray, r: np.ndarray) -> SurfacePoint:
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
        return SurfacePoint(point=x.copy(), normal=-n_out, radii=np.array([np.inf, np.inf]),
                            directions=frame.copy(), distance=dist, source="mesh", fit=info)

    @cached_property
    def _vertex_tree(self):
        from scipy.spatial import cKDTree

        return cKDTree(self._vertices, balanced_tree=False, compact_nodes=False)

    def _surface_point(self, fit: dict, fits: list[dict], frame: np.ndarray, n_out: np.ndarray,
                       face: int, x: np.ndarray, dist: float) -> SurfacePoint:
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
        return SurfacePoint(point=x.copy(), normal=inward, radii=radii, directions=dirs,
                            distance=dist, source="mesh", fit=info)


# --------------------------------------------------------------------------- fit helpers


def _frame(n: np.ndarray) -> np.ndarray:
    """Two unit tangent vectors (2, 3) orthogonal to ``n``."""
    from .surface import tangent_basis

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
            np.all(np.abs(hk - np.array(f["hessian"]))
                   <= AGREEMENT_SIGMAS * np.sqrt(vk + np.diag(f["hessian_cov"])))
            for f in fits[:k])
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
