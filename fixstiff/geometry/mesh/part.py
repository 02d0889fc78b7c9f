"""The part mesh: closest points, sharp features, shells and the local surface fit.

:meth:`PartMesh.locate` turns a fixel point into a :class:`~fixstiff.surface.SurfacePoint`:

1. **Closest point.**  Exact point-triangle distances over candidate faces that provably
   include the closest one (:mod:`.proximity`).
2. **Checks.**  Refused near a sharp, open or non-manifold edge, and on a shell that lies
   inside another (:mod:`.shells`).
3. **Neighbourhood.**  Faces reached from the closest face without crossing a sharp, open
   or non-manifold edge and whose normals stay within 45 degrees of its normal (so a wall
   on the other side of a thin plate or beyond an edge never enters the fit).
4. **Local fit** (:mod:`.fit`) and **geometry**: a faceted cylinder or cone (a CAD
   strip tessellation, every vertex on two rims) is fitted as one; any other surface by
   height polynomials, whose normal, principal curvatures and directions follow from
   the first and second fundamental forms.  On a noisy mesh (the flexible fits'
   residual is noise, ``Tolerances.mesh_noise``) larger degree-4 neighbourhoods are
   fitted, the curvature's chosen by Goldenshluger-Lepski and the normal's by Lepski.
   Vertex normals are not used: on CAD-style faceted cylinders they are ~20 degrees off.
"""

from __future__ import annotations

import logging
import math
from functools import cached_property

import numpy as np

from fixstiff import tolerances as _tolerances
from fixstiff.errors import GeometryError, MeshError
from fixstiff.geometry.mesh.arrays import (
    INDEX,
    blocks,
    bounds,
    centroids,
    face_data,
    take_rows,
    unique_ids,
)
from fixstiff.geometry.mesh.fit import (
    FIT_CANDIDATES,
    FLAT_SIGMAS,
    MIN_EDGES,
    MIN_VERTICES,
    NOISY_CANDIDATES,
    NORMAL_WINDOW_DEG,
    PLANAR_COS,
    curvature_sigma,
    fit_cone,
    fit_cylinder,
    fit_height,
    goldenshluger_lepski,
    lepski,
    noise_level,
)
from fixstiff.geometry.mesh.fit import frame as fit_frame
from fixstiff.geometry.mesh.proximity import (
    BoundedTree,
    CellGrid,
    closest_points,
    segment_distances,
)
from fixstiff.geometry.mesh.shells import Shells
from fixstiff.geometry.mesh.topology import Topology, edge_vertices
from fixstiff.geometry.surface import SurfacePoint
from fixstiff.linalg import generalized_eigh
from fixstiff.mechanics.deflection import CoarseGrid

log = logging.getLogger(__name__)

_KIND_SMOOTH, _KIND_SHARP, _KIND_OPEN, _KIND_NONMANIFOLD = 0, 1, 2, 3
#: Faces whose distances to a point differ by less than this fraction of the part's size
#: are equally close (the point is on their common edge or vertex, up to rounding).  The
#: largest of them is taken (before: whichever scipy's k-d tree listed first).
CLOSEST_TIE = 1e-12


def _tree_arrays(state: dict[str, np.ndarray], prefix: str) -> dict[str, np.ndarray]:
    """The arrays of one tree or grid in :meth:`PartMesh.cache_state`, without their
    prefix."""
    return {k[len(prefix) :]: v for k, v in state.items() if k.startswith(prefix)}


def _half_diagonal(lo: np.ndarray, hi: np.ndarray) -> float:
    """Half the diagonal [m] of the vertices' bounding box (lo, hi) (3,), (3,)."""
    return 0.5 * float(np.linalg.norm(hi - lo))


#: Relative slack on the face tree's search radius in a contact's neighbourhood: the
#: tree tests |c - x| <= r + rmax, and the slack keeps every face whose own test,
#: |c - x| - circum <= radius, passes by a rounding (enough while circumradii stay below
#: ~1e7 times the fit radius).
_REGION_SLACK = 1e-9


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

    Notes
    -----
    Not thread-safe: a contact's neighbourhood walk uses a scratch mask held by the mesh,
    so two threads fitting contacts on one ``PartMesh`` must each have their own (studies
    run their workers as processes, each with its own mesh).
    """

    def __init__(
        self,
        mesh,
        *,
        warnings: list[str] | None = None,
        tol: _tolerances.Tolerances | None = None,
        field: str = "part.mesh",
    ) -> None:
        self.mesh = mesh  # an instance attribute: the lazy property below is not used
        faces = np.ascontiguousarray(mesh.faces, dtype=INDEX)
        self._setup(np.asarray(mesh.vertices, dtype=float), faces, {}, warnings, tol, field)

    #: Length unit of the mesh file (``part.scale``) for messages; None: millimetres.
    unit: str | None = None

    def _len(self, x: float, digits: int = 4) -> str:
        """A length [m] in the file's unit for messages (mm beside inches)."""
        from fixstiff.units import format_length

        return format_length(x, self.unit, digits=digits)

    def _pt(self, x: np.ndarray) -> str:
        """A point [m] in the file's unit for messages."""
        from fixstiff.units import format_point

        return format_point(x, self.unit, digits=4)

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
        ``topology``, ``face_data`` and ``shells`` of these faces (taken out of the dict)."""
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
        self.characteristic_length = _half_diagonal(*bounds(vertices))
        data = parts.pop("face_data", None) or face_data(vertices, faces)
        normals = data["cross"]  # normalised in place: no second (m, 3) array
        normals /= np.sqrt(np.einsum("ij,ij->i", normals, normals))[:, None]
        self._normals, self._circum = normals, data["circum"]
        del data
        topo = parts.pop("topology", None) or Topology(faces)
        shells = parts.pop("shells", None)
        if shells is None:  # a mesh given in memory: said here what load_mesh warns of
            shells = Shells.build(vertices, faces, topo)
            self.warnings.extend(shells.warnings())
        self._shells = shells
        self._build_edges(topo)
        del topo
        self._index()

    def _index(self, state: dict[str, np.ndarray] | None = None) -> None:
        """The search structures over the cleaned arrays: the feature-edge tree and the
        face tree, built -- or restored from :meth:`cache_state`'s ``state`` (the face
        tree's centroids in its order and both trees' ``*_tree_*`` arrays)."""
        vertices, faces = self._vertices, self._faces
        self._feat_ends = vertices[self._feat_vertices]  # (k, 2, 3)
        mid = self._feat_ends.mean(axis=1)
        if state is None:
            half = 0.5 * np.linalg.norm(self._feat_ends[:, 1] - self._feat_ends[:, 0], axis=1)
            self._feat_tree = BoundedTree(mid, half)
        else:
            feat = _tree_arrays(state, "feat_tree_")
            centres = mid[feat["order"]] if len(feat["splits"]) > 2 else mid  # bin order
            self._feat_tree = BoundedTree.from_state(centres, feat)
        self.n_sharp_edges = int((self._feat_kind == _KIND_SHARP).sum())
        self.n_open_edges = int((self._feat_kind == _KIND_OPEN).sum())
        self.n_nonmanifold_edges = int((self._feat_kind == _KIND_NONMANIFOLD).sum())
        # the centres by id computed again (as the tree's were: the same bits) rather than
        # looked up through an inverse of its order, an O(n) scatter on every warm load
        centres = lambda ids: centroids(vertices, faces, ids)  # noqa: E731
        if state is None:
            self._face_tree = BoundedTree(centres, self._circum, lookup=centres)
        else:
            face = _tree_arrays(state, "face_tree_")
            self._face_tree = BoundedTree.from_state(state["face_centres"], face, centres)
        self._mask = np.zeros(len(faces), dtype=bool)  # BFS scratch, kept all-False

    #: What :meth:`cache_state` returns and :meth:`from_cache_state` takes: name -> the
    #: attribute it is (``shell_*``: the fields of :class:`Shells`).
    CACHED = {
        "vertices": "_vertices",
        "faces": "_faces",
        "normals": "_normals",
        "circum": "_circum",
        "neighbour": "_neighbour",
        "feat_vertices": "_feat_vertices",
        "feat_kind": "_feat_kind",
        "feat_angle": "_feat_angle",
    }

    def cache_state(self) -> dict[str, np.ndarray]:
        """The cleaned mesh as plain arrays (:mod:`.cache`): what :func:`load_mesh` built,
        the face tree's centroids in its order, the face and feature-edge trees
        (:meth:`BoundedTree.state`) and the vertex grid (:meth:`CellGrid.state`; built
        here if no locate has built it yet)."""
        out = {name: getattr(self, attr) for name, attr in self.CACHED.items()}
        out["face_centres"] = self._face_tree._centres
        out.update(self._shells.arrays())
        for prefix, tree in (("face_tree_", self._face_tree), ("feat_tree_", self._feat_tree)):
            out.update({prefix + k: v for k, v in tree.state().items()})
        out.update({"vertex_grid_" + k: v for k, v in self._vertex_grid.state().items()})
        out.update({"defl_grid_" + k: v for k, v in self.deflection_grid.state().items()})
        return out

    @classmethod
    def from_cache_state(
        cls,
        state: dict[str, np.ndarray],
        shell_notes: tuple[str, ...],
        *,
        warnings: list[str],
        tol: _tolerances.Tolerances,
        field: str,
    ) -> PartMesh:
        """The PartMesh of :meth:`cache_state`'s arrays (already validated by the cache)."""
        self = cls.__new__(cls)
        self.warnings = list(warnings)
        self.tol, self.field = tol, field
        for name, attr in cls.CACHED.items():
            setattr(self, attr, state[name])
        self._shells = Shells.from_arrays(state, shell_notes)
        self._index(state)
        self._vertex_grid_state = _tree_arrays(state, "vertex_grid_")
        # the vertices' box from the deflection grid's: no pass over the vertices
        self._deflection_grid_state = _tree_arrays(state, "defl_grid_")
        box = self._deflection_grid_state["box"]
        self.characteristic_length = _half_diagonal(box[:3], box[3:])
        return self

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

    def _build_edges(self, topo: Topology) -> None:
        """Per face-edge neighbour across smooth edges, and the feature edges (their
        tree is built by :meth:`_index`)."""
        nf = len(self._faces)
        cos_sharp = math.cos(math.radians(self.tol.mesh_sharp_angle))
        neighbour = np.full(3 * nf, -1, dtype=INDEX)
        sharp_ids, sharp_rows, sharp_angle = [], [], []
        for b in blocks(len(topo.pairs), 8):
            fe_a, fe_b = topo.pair_a[b], topo.pair_b[b]
            fa, fb = fe_a // 3, fe_b // 3
            cosang = np.einsum(
                "ij,ij->i", take_rows(self._normals, fa), take_rows(self._normals, fb)
            )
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
        self._feat_vertices = edge_vertices(self._faces, rows[order])
        self._feat_kind = kind[order]
        self._feat_angle = angle[order]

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
                f"point is {self._len(dist)} from the part surface (closest surface point "
                f"{self._pt(x)}); at most {self._len(limit, 3)} is accepted",
                field=field,
                value=p.tolist(),
                expected="a point on the part surface",
            )
        self._check_features(x, field)
        self._check_shell(face, x, field)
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
        100k faces).  A read-only view: copying 2.5M vertices costs more than the maximum
        (:func:`fixstiff.mechanics.deflection.max_displacement`) takes over them."""
        view = self._vertices.view()
        view.flags.writeable = False
        return view

    # ---------------------------------------------------------------- closest point

    def _closest(self, p: np.ndarray) -> tuple[int, np.ndarray, float]:
        """(face id, closest point (3,) [m], distance [m]) by exact search."""
        seed = self._face_tree.nearest_centres(p)
        _, _, d_seed = self._exact(seed, p)
        candidates = self._face_tree.within(p, float(d_seed.min()) * (1 + 1e-12))
        ids, pts, dist = self._exact(candidates, p)
        best = int(np.argmin(dist))
        tied = np.flatnonzero(dist <= dist[best] + CLOSEST_TIE * self.characteristic_length)
        if len(tied) > 1:
            # on an edge or a vertex: the largest face there, whose normal the vertices'
            # noise tilts least (by ~noise / edge length); the fit is framed by its normal
            tri = self._vertices[self._faces[ids[tied]]]
            area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
            best = int(tied[np.argmax(area)])
        return int(ids[best]), pts[best], float(dist[best])

    def _exact(self, ids: np.ndarray, p: np.ndarray):
        pts = closest_points(self._vertices[self._faces[ids]], np.broadcast_to(p, (len(ids), 3)))
        return ids, pts, np.linalg.norm(pts - p, axis=1)

    # ---------------------------------------------------------------- sharp features

    def _features_near(self, x: np.ndarray, radius: float):
        """(feature ids, distances, segment parameters) of feature edges within radius."""
        ids = self._feat_tree.within(x, radius)
        if len(ids) == 0:
            return ids, np.empty(0), np.empty(0)
        ends = self._feat_ends[ids]
        dist, t = segment_distances(x, ends[:, 0], ends[:, 1])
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
        where = f"{self._len(d, 3)} from the contact; keep at least {self._len(clearance, 3)} away"
        edge = f"edge {self._pt(a)}-{self._pt(b)} (vertices {self._feat_vertices[i].tolist()})"
        if kind == _KIND_NONMANIFOLD:
            raise MeshError(
                f"mesh is non-manifold at the contact: {edge} is shared by more "
                f"than two faces, {self._len(d, 3)} from the contact",
                field=field,
                value=x.tolist(),
                expected="a manifold surface",
            )
        if kind == _KIND_OPEN:
            raise MeshError(
                f"mesh is open at the contact: boundary {edge}, {self._len(d, 3)} from the contact",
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
                    f"point is at a corner of the part ({self._pt(corner)}, where "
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

    def _check_shell(self, face: int, x: np.ndarray, field: str) -> None:
        """Refuse a contact whose closest point lies inside another closed shell (a
        doubly covered, overlapping or buried surface: see :mod:`.shells`)."""
        shells = self._shells
        s = int(shells.label[face])
        around = shells.enclosing(x, s, self._vertices, self._faces)
        if around < 0:
            return
        if shells.container[s] == around and not shells.covered(s):
            what = f"an enclosed cavity inside {shells.describe(around)}: no fixel can reach it"
        else:
            what = (
                f"which lies inside {shells.describe(around)}: a surface inside the part "
                "(a doubly covered, overlapping or second shell), not the part's surface"
            )
        raise MeshError(
            f"the contact's closest point is on {shells.describe(s)}, {what}",
            field=field,
            value=x.tolist(),
            expected="a point on the outer surface of the part",
        )

    # ---------------------------------------------------------------- neighbourhood

    def _region(self, face: int, x: np.ndarray, radius: float) -> np.ndarray:
        """Faces reachable from ``face`` across smooth edges, within ``radius`` of ``x``
        and within NORMAL_WINDOW_DEG of its normal: breadth first, each ring ascending.

        Whether a face may join (its circumscribed ball reaches the ball (x, radius) and
        its normal is in the window) does not depend on the path, so it is decided once
        for every face the face tree finds near the ball (a superset: the tree's bound
        radii are the circumradii) and the walk only follows that mask; the rings are
        those of a walk that tests each face as it reaches it (the same faces in the same
        order, the test on the same numbers)."""
        n0 = self._normals[face]
        cos_window = math.cos(math.radians(NORMAL_WINDOW_DEG))
        near = self._face_tree.within(x, radius * (1.0 + _REGION_SLACK))
        joins = (
            np.linalg.norm(self._face_tree.centres_of(near) - x, axis=1) - self._circum[near]
        ) <= radius
        joins &= self._normals[near] @ n0 >= cos_window
        allowed = near[joins]
        open_ = self._mask  # scratch, all-False between calls: may join, not yet reached
        kept = [np.array([face])]
        frontier = kept[0]
        try:
            open_[allowed] = True
            open_[face] = False
            while len(frontier):
                nb = self._neighbour[frontier].ravel()
                nb = nb[nb >= 0]
                frontier = unique_ids(nb[open_[nb]])
                open_[frontier] = False
                kept.append(frontier)
        finally:
            open_[allowed] = False
        return np.concatenate(kept)

    # ---------------------------------------------------------------- fitting

    def _fit_surface(self, face: int, x: np.ndarray, dist: float, field: str) -> SurfacePoint:
        """The geometry at the contact: exactly flat, a faceted cylinder or cone (fitted as
        one), or else the height-fit candidates, one picked by Lepski's rule; where their
        residual is noise (:func:`noise_level` above ``tol.mesh_noise``), the noisy
        candidates instead (:data:`NOISY_CANDIDATES`)."""
        n_out = self._normals[face]
        frame = fit_frame(n_out)
        base = self._base_radius(face, x)
        big = base * max(f for _, f in FIT_CANDIDATES)
        faces = self._region(face, x, big)
        vids = unique_ids(self._faces[faces])
        rel = self._vertices[vids] - x
        r = np.linalg.norm(rel, axis=1)
        if np.min(self._normals[faces] @ n_out) >= 1.0 - PLANAR_COS:
            # CAD flats are a few big triangles: too few vertices to fit, and exactly flat
            return self._flat_point(frame, n_out, face, x, dist, rel, r)
        normals, points = self._normals[faces], self._vertices[vids]
        revolution = fit_cylinder(normals, points, x) or fit_cone(normals, points, x)
        if revolution is not None:
            return self._revolution_point(revolution, n_out, face, x, dist, len(vids))
        if (r <= base).sum() < MIN_VERTICES and len(vids) > (r <= base).sum():
            # the normal window or an edge cut the neighbourhood: widen within the region
            base = max(base, float(np.sort(r)[min(MIN_VERTICES, len(r)) - 1]))
        local = np.column_stack([rel @ frame[0], rel @ frame[1], rel @ n_out])
        fits = [
            f
            for f in (fit_height(local, r, deg, base * factor) for deg, factor in FIT_CANDIDATES)
            if f is not None
        ]
        if not fits:
            raise GeometryError(
                f"too few mesh vertices around the contact to fit a surface ({len(vids)} "
                f"within {self._len(big, 3)})",
                field=field,
                value=x.tolist(),
                expected="a finer mesh near the contact",
            )
        noise = noise_level(fits, self.characteristic_length)
        if noise > self.tol.mesh_noise:
            # noisy: the flexible fits are noise, the smooth ones biased; larger degree-4
            # neighbourhoods average the noise out at a small bias (NOISY_CANDIDATES)
            faces = self._region(face, x, base * max(f for _, f in NOISY_CANDIDATES))
            rel = self._vertices[unique_ids(self._faces[faces])] - x
            r = np.linalg.norm(rel, axis=1)
            local = np.column_stack([rel @ frame[0], rel @ frame[1], rel @ n_out])
            noisy = [fit_height(local, r, deg, base * factor) for deg, factor in NOISY_CANDIDATES]
            fits = [f for f in noisy if f is not None] or fits
            # the slope's noise falls as radius^-2, the Hessian's as radius^-3: the
            # normal's best neighbourhood is smaller, chosen by its own Lepski walk
            slope = lepski(fits, "gradient")["gradient"]
            chosen = {**goldenshluger_lepski(fits), "gradient": slope}
            return self._surface_point(chosen, fits, frame, n_out, face, x, dist)
        chosen = lepski(fits)
        return self._surface_point(chosen, fits, frame, n_out, face, x, dist)

    def _base_radius(self, face: int, x: np.ndarray) -> float:
        """Smallest neighbourhood: MIN_VERTICES vertices, and MIN_EDGES shortest edges."""
        tri = self._vertices[self._faces[face]]
        shortest = float(np.linalg.norm(tri - np.roll(tri, 1, axis=0), axis=1).min())
        k = min(MIN_VERTICES, len(self._vertices))
        r_k = self._vertex_grid.kth_distance(x, k)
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

    def _revolution_point(
        self, fit: dict, n_out: np.ndarray, face: int, x: np.ndarray, dist: float, n: int
    ) -> SurfacePoint:
        """SurfacePoint of a contact on a faceted cylinder or cone (:func:`fit_cylinder`,
        :func:`fit_cone`): the surface ``rho = rho0 + k h`` around the axis has the normal
        ``(e_r - k a) / sqrt(1 + k^2)`` (``e_r`` away from the axis), principal radius
        ``rho0 sqrt(1 + k^2)`` around the axis (Meusnier: the parallel circle's radius over
        the cosine of the normal's tilt) and none along the generator.  Convex when the
        faces point away from the axis."""
        axis, k = fit["axis"], fit["slope"]
        e_r = x - fit["centre"]
        e_r -= (e_r @ axis) * axis
        e_r /= np.linalg.norm(e_r)
        scale = math.sqrt(1.0 + k * k)
        away = (e_r - k * axis) / scale
        convex = float(away @ n_out) > 0.0
        inward = -away if convex else away
        radius = fit["radius"] * scale if convex else -fit["radius"] * scale
        if 1.0 / abs(radius) <= self.tol.mesh_flat / self.characteristic_length:
            radius = math.inf
        around = np.cross(axis, e_r)
        generator = (axis + k * e_r) / scale
        info = {
            "residual": fit["residual"],
            "radius": fit["span"],
            "n_vertices": n,
            "degree": 2,
            "primitive": fit["primitive"],
            "face": face,
            "offset": float(np.linalg.norm(x - fit["centre"])) - fit["radius"],
            "curvature_sigma": [fit["residual"] / radius**2, 0.0],
            "normal_deviation_deg": math.degrees(math.acos(min(1.0, abs(float(inward @ n_out))))),
            "candidates": [],
        }
        return SurfacePoint(
            point=x.copy(),
            normal=inward,
            radii=np.array([radius, math.inf]),
            directions=np.vstack([around, generator]),
            distance=dist,
            source="mesh",
            fit=info,
        )

    #: The vertex grid's arrays from the mesh cache (:meth:`from_cache_state`), if any.
    _vertex_grid_state: dict[str, np.ndarray] | None = None

    @cached_property
    def _vertex_grid(self) -> CellGrid:
        """Cell grid of the vertices, made on first use: restored from the cache entry's
        arrays, else built."""
        state = self._vertex_grid_state
        if state is None:
            return CellGrid(self._vertices)
        self._vertex_grid_state = None
        return CellGrid.from_state(self._vertices, state)

    #: The deflection grid's arrays from the mesh cache (:meth:`from_cache_state`), if any.
    _deflection_grid_state: dict[str, np.ndarray] | None = None

    @cached_property
    def deflection_grid(self) -> CoarseGrid:
        """The coarse grid of :meth:`sample_points` (the vertices) for the maximal
        deflection (:class:`~fixstiff.mechanics.deflection.PointBoxes`): restored from the
        cache entry, else built (~0.1 s at 2.5M vertices, once per mesh, not per run)."""
        state = self._deflection_grid_state
        if state is None:
            return CoarseGrid.build(self._vertices)
        self._deflection_grid_state = None
        return CoarseGrid.from_state(state)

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
        # coef.T @ first @ coef = I: unit 3-D directions
        kappa, coef = generalized_eigh(second, first)
        dirs = coef.T @ np.vstack([xu, xv])
        sigma = curvature_sigma(fit["hessian_cov"], coef)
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
