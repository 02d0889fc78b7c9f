"""Triangle surfaces of a part for display, and their projection to a view.

The part is drawn from triangles whatever it is given as: a mesh (decimated by vertex
clustering when large, so that a 1M-face part draws in well under a second), an analytic
shape (tessellated here), or only points (their convex hull).  Views are orthographic
projections with a painter's sort of the front-facing triangles, so a whole sheet draws
as flat 2-D polygons (fast in every matplotlib backend, exact orthographic scale).

Coordinates are metres in the body frame throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Triangles kept for display: enough to read curvature and holes at sheet size, few
#: enough that four views draw in a fraction of a second.
DISPLAY_FACES = 12_000


@dataclass(frozen=True)
class Surface:
    """A triangle surface for display.

    Attributes
    ----------
    vertices : (n, 3) float [m]
    faces : (m, 3) int
        Counter-clockwise seen from outside (outward normals).
    closed : bool
        Whether back faces can be culled (a closed, outward-oriented surface).
    note : str
        How it was made, e.g. ``"mesh decimated 1,000,000 -> 11,800 triangles for display"``.
    """

    vertices: np.ndarray
    faces: np.ndarray
    closed: bool = True
    note: str = ""

    def normals(self) -> np.ndarray:
        """(m, 3) unit outward face normals."""
        v = self.vertices[self.faces]
        n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        length = np.linalg.norm(n, axis=1)
        return n / np.where(length > 0, length, 1.0)[:, None]


# ---------------------------------------------------------------- tessellation
def _uv_sphere(n_lat: int = 24, n_lon: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Unit sphere as (vertices, faces) with outward winding."""
    theta = np.linspace(0.0, math.pi, n_lat + 1)[1:-1]
    phi = np.linspace(0.0, 2.0 * math.pi, n_lon, endpoint=False)
    t, p = np.meshgrid(theta, phi, indexing="ij")
    ring = np.column_stack(
        [(np.sin(t) * np.cos(p)).ravel(), (np.sin(t) * np.sin(p)).ravel(), np.cos(t).ravel()]
    )
    v = np.vstack([[0.0, 0.0, 1.0], ring, [0.0, 0.0, -1.0]])
    south = len(v) - 1
    faces = []
    j = np.arange(n_lon)
    jn = (j + 1) % n_lon
    faces.append(np.column_stack([np.zeros(n_lon, int), 1 + j, 1 + jn]))
    for i in range(n_lat - 2):
        a, b = 1 + i * n_lon + j, 1 + i * n_lon + jn
        c, d = a + n_lon, b + n_lon
        faces += [np.column_stack([a, c, d]), np.column_stack([a, d, b])]
    last = 1 + (n_lat - 2) * n_lon
    faces.append(np.column_stack([np.full(n_lon, south), last + jn, last + j]))
    return v, np.vstack(faces)


def _box(size: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Box centred on the origin: 8 shared corners, 12 outward triangles (colour detail
    comes from :func:`refine`)."""
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    faces = [(a, b, c) for a, b, c, d in quads] + [(a, c, d) for a, b, c, d in quads]
    return corners * size, np.array(faces)


def _cylinder(radius: float, height: float, n: int = 64, rings: int = 8):
    """Cylinder about the z axis, centred on the origin, with capped ends."""
    phi = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    z = np.linspace(-0.5 * height, 0.5 * height, rings + 1)
    pz, pp = np.meshgrid(z, phi, indexing="ij")
    side = np.column_stack([radius * np.cos(pp).ravel(), radius * np.sin(pp).ravel(), pz.ravel()])
    j = np.arange(n)
    jn = (j + 1) % n
    faces = []
    for i in range(rings):
        a, b = i * n + j, i * n + jn
        faces += [np.column_stack([a, b, b + n]), np.column_stack([a, b + n, a + n])]
    bottom_c, top_c = len(side), len(side) + 1
    faces.append(np.column_stack([np.full(n, bottom_c), jn, j]))
    top = rings * n
    faces.append(np.column_stack([np.full(n, top_c), top + j, top + jn]))
    v = np.vstack([side, [0.0, 0.0, -0.5 * height], [0.0, 0.0, 0.5 * height]])
    return v, np.vstack(faces)


def _outline_2d(points: np.ndarray) -> np.ndarray:
    """Boundary polygon (k, 2) of planar sample points, ordered by angle about their
    centroid (exact for the star-shaped outlines the planar shapes describe)."""
    c = points.mean(axis=0)
    ang = np.arctan2(points[:, 1] - c[1], points[:, 0] - c[0])
    p = points[np.argsort(ang)]
    keep = np.r_[True, np.linalg.norm(np.diff(p, axis=0), axis=1) > 1e-12 * np.ptp(p)]
    return p[keep]


def _flat_polygon(outline: np.ndarray) -> Surface:
    """A planar part (z = 0) as a triangle fan about its centroid, facing +z."""
    c = outline.mean(axis=0)
    v = np.vstack([np.column_stack([outline, np.zeros(len(outline))]), [c[0], c[1], 0.0]])
    k = len(outline)
    i = np.arange(k)
    faces = np.column_stack([np.full(k, k), i, (i + 1) % k])
    return Surface(v, faces, closed=False)


def _hull(points: np.ndarray) -> Surface:
    """Convex hull of a 3-D point set with outward winding."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(points)
    faces = hull.simplices.copy()
    v = hull.points
    centre = v[hull.vertices].mean(axis=0)
    n = np.cross(v[faces[:, 1]] - v[faces[:, 0]], v[faces[:, 2]] - v[faces[:, 0]])
    inward = np.einsum("ij,ij->i", n, v[faces[:, 0]] - centre) < 0
    faces[inward] = faces[inward][:, ::-1]
    return Surface(v, faces, note="convex hull of the part's points (no shape or mesh given)")


def tessellate(shape) -> Surface:
    """Triangles of an analytic shape from :mod:`fixstiff.geometry.shapes`.

    Parameters
    ----------
    shape : Shape

    Returns
    -------
    Surface
    """
    name = type(shape).__name__
    centre = np.asarray(getattr(shape, "center", np.zeros(3)), float)
    if centre.shape == (2,):
        centre = np.r_[centre, 0.0]
    if name in ("Sphere", "Ellipsoid"):
        v, f = _uv_sphere()
        axes = np.full(3, shape.radius) if name == "Sphere" else np.asarray(shape.semi_axes)
        return Surface(centre + v * axes, f)
    if name == "Box":
        v, f = _box(np.asarray(shape.size, float))
        return Surface(centre + v, f)
    if name == "Cylinder":
        v, f = _cylinder(shape.radius, shape.height)
        return Surface(centre + v, f)
    pts = np.asarray(shape.sample_points(), float)
    if getattr(shape, "planar", False):
        return _flat_polygon(_outline_2d(pts[:, :2]))
    return _hull(pts)


# ---------------------------------------------------------------- decimation
def decimate(surface: Surface, target: int = DISPLAY_FACES) -> Surface:
    """Fewer triangles by vertex clustering (Rossignac and Borrel 1993): vertices in one
    cell of a uniform grid merge into their mean; triangles that collapse are dropped.

    The cell size is chosen from the surface area so that about ``target`` triangles
    remain (a closed surface of area A has about 2 A / h^2 triangles at cell size h); one
    refinement pass corrects the estimate.  O(m log m) in numpy, ~0.3 s for 1M faces.

    Parameters
    ----------
    surface : Surface
    target : int
        Triangles wanted (approximate; never more than the input).

    Returns
    -------
    Surface
    """
    v, f = surface.vertices, surface.faces
    m = len(f)
    if m <= target:
        return surface
    tri = v[f]
    area = 0.5 * float(
        np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    )
    h = math.sqrt(2.0 * area / target)
    out = _cluster(v, f, h)
    if len(out[1]) > 1.3 * target:  # clusters are coarser than the area estimate on thin parts
        out = _cluster(v, f, h * math.sqrt(len(out[1]) / target))
    nv, nf = out
    return Surface(
        nv,
        nf,
        closed=surface.closed,
        note=f"mesh decimated {m:,} -> {len(nf):,} triangles for display",
    )


def _cluster(v: np.ndarray, f: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    lo = v.min(axis=0)
    cell = np.floor((v - lo) / h).astype(np.int64)
    dims = cell.max(axis=0) + 1
    key = (cell[:, 0] * dims[1] + cell[:, 1]) * dims[2] + cell[:, 2]
    uniq, inverse = np.unique(key, return_inverse=True)
    counts = np.bincount(inverse, minlength=len(uniq)).astype(float)
    sums = [np.bincount(inverse, v[:, k], len(uniq)) for k in range(3)]
    nv = np.column_stack(sums).astype(float) / counts[:, None]
    nf = inverse[f]
    ok = (nf[:, 0] != nf[:, 1]) & (nf[:, 1] != nf[:, 2]) & (nf[:, 0] != nf[:, 2])
    nf = nf[ok]
    # a pair of opposite triangles on one cell triple is a collapsed sliver: drop duplicates
    # (one int64 key per sorted triple: a 1-D unique, far faster than unique rows)
    s = np.sort(nf, axis=1).astype(np.int64)
    n = np.int64(len(uniq))
    if n < 2_000_000:  # n^3 fits in int64
        _, first = np.unique((s[:, 0] * n + s[:, 1]) * n + s[:, 2], return_index=True)
    else:
        _, first = np.unique(s, axis=0, return_index=True)
    return nv, nf[np.sort(first)]


# ---------------------------------------------------------------- the part
def part_surface(fixture, target: int = DISPLAY_FACES) -> Surface:
    """The part of ``fixture`` as display triangles: its mesh (decimated), its analytic
    shape (tessellated), or the convex hull of its points.

    Returns
    -------
    Surface
    """
    part = fixture.part
    if part.mesh is not None:
        tm = part.mesh.mesh
        surf = Surface(np.asarray(tm.vertices, float), np.asarray(tm.faces, np.int64))
        return decimate(surf, target)
    if part.shape is not None:
        return tessellate(part.shape)
    pts = np.asarray(part.points, float) if part.points is not None else None
    if pts is None:
        pts = np.array([f.point for f in fixture.fixels], float)
    if fixture.planar:
        return _flat_polygon(_outline_2d(pts[:, :2]))
    return _hull(pts)


def edges(surface: Surface) -> tuple[np.ndarray, np.ndarray]:
    """Unique edges and their adjacent faces.

    Returns
    -------
    edge_vertices : (e, 2) int
    edge_faces : (e, 2) int
        The two faces of each edge; ``-1`` for a boundary edge.  A non-manifold edge keeps
        two of its faces.
    """
    f = surface.faces
    e = np.vstack([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]])
    face = np.tile(np.arange(len(f)), 3)
    e.sort(axis=1)
    order = np.lexsort((e[:, 1], e[:, 0]))
    e, face = e[order], face[order]
    start = np.r_[True, np.any(e[1:] != e[:-1], axis=1)]
    idx = np.flatnonzero(start)
    second = idx + 1
    has2 = np.zeros(len(idx), bool)
    inside = second < len(e)
    has2[inside] = ~start[second[inside]]
    ef = np.full((len(idx), 2), -1, dtype=np.int64)
    ef[:, 0] = face[idx]
    ef[has2, 1] = face[second[has2]]
    return e[idx], ef


# ---------------------------------------------------------------- views
@dataclass(frozen=True)
class View:
    """An orthographic view: rows of ``basis`` are the screen right, screen up and the
    direction towards the viewer, in body coordinates."""

    name: str
    basis: np.ndarray
    axes: tuple[str, str]  # labels of screen x and y ("" for the isometric view)


def _iso_basis() -> np.ndarray:
    toward = np.array([1.0, -1.0, 1.0]) / math.sqrt(3.0)
    right = np.cross([0.0, 0.0, 1.0], toward)
    right /= np.linalg.norm(right)
    up = np.cross(toward, right)
    return np.vstack([right, up, toward])


#: Third-angle sheet: top view above the front view, right view to its right.
VIEWS = {
    "top": View("Top", np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]), ("x", "y")),
    "front": View("Front", np.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]]), ("x", "z")),
    "right": View("Right", np.array([[0, 1.0, 0], [0, 0, 1.0], [1.0, 0, 0]]), ("y", "z")),
    "iso": View("Isometric", _iso_basis(), ("", "")),
}


def project(points: np.ndarray, view: View) -> np.ndarray:
    """(…, 3) body points -> (…, 3) screen x, screen y and depth (towards the viewer)."""
    return np.asarray(points, float) @ view.basis.T


def painter(surface: Surface, view: View, normals: np.ndarray):
    """Front-facing triangles of ``surface`` in ``view``, far to near.

    Returns
    -------
    order : (k,) int
        Face indices to draw in this order.
    facing : (m,) float
        Normal component towards the viewer of every face (for shading and silhouettes).
    """
    facing = normals @ view.basis[2]
    depth = project(surface.vertices, view)[:, 2][surface.faces].mean(axis=1)
    keep = np.flatnonzero(facing > 0) if surface.closed else np.arange(len(surface.faces))
    return keep[np.argsort(depth[keep], kind="stable")], facing


def silhouette(edge_faces: np.ndarray, facing: np.ndarray) -> np.ndarray:
    """Mask of the edges on the outline in a view: boundary edges and edges between a
    front- and a back-facing triangle."""
    a = facing[edge_faces[:, 0]] > 0
    b = np.where(edge_faces[:, 1] >= 0, facing[edge_faces[:, 1]] > 0, ~a)
    return a != b


def refine(surface: Surface, h: float) -> Surface:
    """Each triangle split into an n x n grid of similar triangles, n = ceil(longest edge
    / h), so that a field coloured per triangle varies smoothly across large faces (a
    convex hull, a planar outline).  Vertices are not shared between input faces: the
    result is for colouring only (outlines come from the input surface).

    Parameters
    ----------
    surface : Surface
    h : float [m]
        Longest edge wanted.

    Returns
    -------
    Surface
    """
    t = surface.vertices[surface.faces]
    longest = np.linalg.norm(t - np.roll(t, 1, axis=1), axis=2).max(axis=1)
    n_of = np.clip(np.ceil(longest / h), 1, 64).astype(int)
    verts, faces, offset = [], [], 0
    for n in np.unique(n_of):
        tri = t[n_of == n]
        ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        keep = ii + jj <= n
        i, j = ii[keep], jj[keep]
        index = -np.ones((n + 1, n + 1), dtype=np.int64)
        index[i, j] = np.arange(len(i))
        a, b, c = tri[:, 0:1], tri[:, 1:2], tri[:, 2:3]
        p = a + (i / n)[None, :, None] * (b - a) + (j / n)[None, :, None] * (c - a)
        up = [(x, y) for x in range(n) for y in range(n - x)]
        down = [(x, y) for x in range(n) for y in range(n - x - 1)]
        local = np.array(
            [[index[x, y], index[x + 1, y], index[x, y + 1]] for x, y in up]
            + [[index[x + 1, y], index[x + 1, y + 1], index[x, y + 1]] for x, y in down],
            dtype=np.int64,
        )
        k = len(i)
        base = offset + k * np.arange(len(tri))
        faces.append((base[:, None, None] + local[None]).reshape(-1, 3))
        verts.append(p.reshape(-1, 3))
        offset += k * len(tri)
    return Surface(np.vstack(verts), np.vstack(faces), surface.closed, surface.note)
