"""Tests of fixstiff.mesh: loading, closest points, normals and principal curvatures.

Accuracy targets: icosphere radii 0.5 %, normals 0.2 deg; ellipsoid radii 1 %,
normals 0.2 deg; noisy sphere 5 %.  A faceted cylinder is recognised as one:
circumferential radius to 1e-12, axial flat, normals 0.01 deg (the snapped point is on a
facet, the normal is the radius through it).  All meshes are in metres, as the part
meshes are after scale.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from fixstiff.errors import GeometryError, MeshError
from fixstiff.geometry.mesh import PartMesh, load_mesh
from helpers.exact_overlap import ellipsoid_curvatures

R_SPHERE = 0.05


def _angle_deg(a, b):
    return float(np.degrees(np.arccos(np.clip(np.dot(a, b), -1.0, 1.0))))


def _directions(n, seed):
    d = np.random.default_rng(seed).normal(size=(n, 3))
    return d / np.linalg.norm(d, axis=1)[:, None]


@pytest.fixture(scope="module")
def sphere4():
    return PartMesh(trimesh.creation.icosphere(subdivisions=4, radius=R_SPHERE))


@pytest.fixture(scope="module")
def cylinder():
    return PartMesh(trimesh.creation.cylinder(radius=0.02, height=0.06, sections=64))


@pytest.fixture(scope="module")
def box():
    return PartMesh(trimesh.creation.box(extents=(0.1, 0.06, 0.04)))


# ------------------------------------------------------------------ accuracy


def test_icosphere_radii_and_normals(sphere4):
    for p in _directions(10, 0) * R_SPHERE:
        sp = sphere4.locate(p)
        assert sp.source == "mesh"
        np.testing.assert_allclose(sp.radii, R_SPHERE, rtol=5e-3)  # convex: positive
        assert _angle_deg(sp.normal, -p / R_SPHERE) <= 0.2  # inward: towards the centre
        assert np.allclose(sp.directions @ sp.normal, 0, atol=1e-12)
        assert np.allclose(sp.directions @ sp.directions.T, np.eye(2), atol=1e-12)
        for key in ("residual", "radius", "n_vertices", "degree", "face"):
            assert key in sp.fit


def test_ellipsoid_radii_and_normals():
    axes = np.array([0.06, 0.04, 0.03])
    ico = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    part = PartMesh(trimesh.Trimesh(ico.vertices * axes, ico.faces))
    for d in _directions(10, 1):
        p = d / np.sqrt(np.sum(d**2 / axes**2))  # on the analytic ellipsoid
        n_out, kappa = ellipsoid_curvatures(axes, p)
        normal, radii = -n_out, np.sort(1.0 / kappa)
        sp = part.locate(p)
        np.testing.assert_allclose(np.sort(sp.radii), radii, rtol=1e-2)
        assert _angle_deg(sp.normal, normal) <= 0.2


def test_faceted_cylinder(cylinder):
    for k, ang in enumerate(np.linspace(0, 2 * np.pi, 6, endpoint=False) + 0.013):
        radial = np.array([np.cos(ang), np.sin(ang), 0.0])
        p = 0.02 * radial + [0, 0, 0.01 * (k % 3 - 1)]
        sp = cylinder.locate(p)
        finite = sp.radii[np.isfinite(sp.radii)]
        assert len(finite) == 1, sp.radii  # axial: flat
        assert finite[0] == pytest.approx(0.02, rel=1e-12)
        axial = sp.directions[np.isinf(sp.radii)][0]
        assert abs(axial[2]) == pytest.approx(1.0, abs=1e-12)
        assert _angle_deg(sp.normal, -radial) <= 0.01


def test_noisy_sphere():
    ico = trimesh.creation.icosphere(subdivisions=5, radius=R_SPHERE)
    rng = np.random.default_rng(2)
    edge = ico.edges_unique_length.mean()
    noisy = PartMesh(
        trimesh.Trimesh(ico.vertices + rng.normal(size=ico.vertices.shape) * 0.01 * edge, ico.faces)
    )
    for p in _directions(10, 3) * R_SPHERE:
        sp = noisy.locate(p)
        np.testing.assert_allclose(sp.radii, R_SPHERE, rtol=5e-2)


def test_box_faces_flat(box):
    for p, n in [
        ((0.0, 0.0, 0.02), (0, 0, -1)),
        ((0.05, 0.01, -0.005), (-1, 0, 0)),
        ((0.01, -0.03, 0.003), (0, 1, 0)),
    ]:
        sp = box.locate(p)
        assert np.all(np.isinf(sp.radii))
        assert np.allclose(sp.normal, n)


@pytest.mark.parametrize(
    "point,word",
    [((0.05, 0.0, 0.02), "edge"), ((0.0497, 0.01, 0.02), "edge"), ((0.05, 0.03, 0.02), "corner")],
)
def test_box_edge_and_corner_refused(box, point, word):
    with pytest.raises(GeometryError, match=word) as info:
        box.locate(point)
    if word == "edge":
        assert "90.0 deg" in str(info.value)


def test_far_point_refused_with_distance(sphere4):
    with pytest.raises(GeometryError, match=r"5 mm from the part surface"):
        sphere4.locate([0.0, 0.0, R_SPHERE + 0.005])
    sp = sphere4.locate([0.0, 0.0, R_SPHERE + 0.005], max_distance=0.01)
    assert sp.distance == pytest.approx(0.005, rel=1e-3)


def test_closest_point_exact_on_metre_mesh(cylinder):
    """Against brute force over every face (trimesh's proximity tie-break fails here)."""
    from trimesh.triangles import closest_point

    tris = cylinder.mesh.triangles
    for p in np.random.default_rng(4).uniform(-0.03, 0.03, size=(40, 3)):
        face, x, dist = cylinder._closest(p)
        brute = np.linalg.norm(closest_point(tris, np.tile(p, (len(tris), 1))) - p, axis=1)
        assert dist == pytest.approx(brute.min(), rel=1e-12, abs=1e-15)


def test_locate_many_and_sample_points(sphere4):
    pts = _directions(3, 5) * R_SPHERE
    sps = sphere4.locate_many(pts)
    assert len(sps) == 3
    with pytest.raises(GeometryError) as info:
        sphere4.locate_many([[0, 0, 0.06]], fields=["fixels[4].point"])
    assert info.value.field == "fixels[4].point"
    samples = sphere4.sample_points()
    assert samples.shape[1] == 3
    assert np.allclose(np.linalg.norm(samples, axis=1), R_SPHERE)


def test_characteristic_length(box):
    assert box.characteristic_length == pytest.approx(0.5 * np.linalg.norm([0.1, 0.06, 0.04]))


# ------------------------------------------------------------------ files


@pytest.mark.parametrize("ext", ["stl", "obj", "ply"])
def test_load_formats(tmp_path, ext):
    path = tmp_path / f"sphere.{ext}"
    trimesh.creation.icosphere(subdivisions=3, radius=R_SPHERE).export(path)
    part = load_mesh(path)
    assert part.mesh.is_watertight
    sp = part.locate([0, 0, R_SPHERE])
    np.testing.assert_allclose(sp.radii, R_SPHERE, rtol=2e-2)
    assert part.warnings == []


def test_scale_and_unit_warning(tmp_path):
    path = tmp_path / "part_mm.stl"
    trimesh.creation.icosphere(subdivisions=4, radius=50.0).export(path)
    raw = load_mesh(path)
    assert any("looks like millimetres" in w and "part.scale: 0.001" in w for w in raw.warnings)
    part = load_mesh(path, scale=0.001)
    assert part.warnings == []
    assert part.characteristic_length == pytest.approx(np.sqrt(3) * 0.05, rel=1e-2)
    np.testing.assert_allclose(part.locate([0, 0, 0.05]).radii, 0.05, rtol=5e-3)


def test_inverted_normals_fixed(tmp_path):
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    path = tmp_path / "inverted.stl"
    trimesh.Trimesh(box.vertices, box.faces[:, ::-1]).export(path)
    part = load_mesh(path)
    assert any("inverted" in w for w in part.warnings)
    assert np.allclose(part.locate([0, 0, 0.02]).normal, [0, 0, -1])


def test_missing_file(tmp_path):
    with pytest.raises(MeshError, match="not found") as info:
        load_mesh(tmp_path / "nope.stl")
    assert info.value.field == "part.mesh"


def test_empty_file(tmp_path):
    path = tmp_path / "empty.stl"
    path.write_bytes(b"")
    with pytest.raises(MeshError, match="empty"):
        load_mesh(path)


def test_not_a_mesh(tmp_path):
    path = tmp_path / "notes.stl"
    path.write_text("this is not a mesh\n")
    with pytest.raises(MeshError):
        load_mesh(path)
    path = tmp_path / "notes.obj"
    path.write_text("hello\n")
    with pytest.raises(MeshError):
        load_mesh(path)


def test_degenerate_faces_only(tmp_path):
    path = tmp_path / "flat.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 2 3 4\n")
    with pytest.raises(MeshError, match="degenerate|no triangles"):
        load_mesh(path)


def test_bad_scale(tmp_path):
    path = tmp_path / "s.stl"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    with pytest.raises(MeshError, match="scale"):
        load_mesh(path, scale=-1.0)


def _mobius(n=40, width=0.01, radius=0.05):
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    verts = []
    for s in (-width, width):
        verts.append(
            np.column_stack(
                [
                    (radius + s * np.cos(t / 2)) * np.cos(t),
                    (radius + s * np.cos(t / 2)) * np.sin(t),
                    s * np.sin(t / 2),
                ]
            )
        )
    v = np.vstack(verts)
    faces = []
    for i in range(n):
        j = (i + 1) % n
        a, b = i, n + i
        c, d = (j, n + j) if j else (n + j, j)  # the half twist swaps the strip's sides
        faces += [(a, c, b), (b, c, d)]
    return trimesh.Trimesh(v, faces, process=False)


def test_non_orientable_refused(tmp_path):
    path = tmp_path / "mobius.ply"
    _mobius().export(path)
    with pytest.raises(MeshError, match="winding"):
        load_mesh(path)


def test_non_manifold_at_fixel(tmp_path):
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    top = [f for f in box.faces if np.allclose(box.vertices[f][:, 2], 0.02)]
    shared = sorted(set(top[0]) & set(top[1]))  # the top face's diagonal
    apex = len(box.vertices)
    verts = np.vstack([box.vertices, [[0.0, 0.0, 0.05]]])
    faces = np.vstack([box.faces, [[shared[0], shared[1], apex]]])
    path = tmp_path / "fin.obj"
    trimesh.Trimesh(verts, faces, process=False).export(path)
    with pytest.raises(MeshError, match="non-manifold"):
        load_mesh(path).locate([0.0, 0.0, 0.02])


def test_open_mesh_edge_refused():
    ico = trimesh.creation.icosphere(subdivisions=4, radius=R_SPHERE)
    keep = ico.triangles_center[:, 2] < 0.02  # cut off the cap above z = 20 mm
    part = PartMesh(trimesh.Trimesh(ico.vertices, ico.faces[keep]))
    rim = part._feat_ends[part._feat_kind == 2].reshape(-1, 3)[0]
    with pytest.raises(MeshError, match="open"):
        part.locate(rim)
    np.testing.assert_allclose(part.locate([0, 0, -R_SPHERE]).radii, R_SPHERE, rtol=5e-3)


# ------------------------------------------------------------------ fast STL path, memory


def _curvature_tensor(sp):
    """sum of kappa_i d_i d_i^T [1/m]: well defined where the directions are not (umbilic
    points of a sphere)."""
    return sum(
        d[:, None] * d[None, :] / r
        for r, d in zip(sp.radii, sp.directions, strict=True)
        if np.isfinite(r)
    )


def _same_geometry(a, b):
    """Two located contacts agree in every discrete choice and to the fits' conditioning:
    the vertex numbering differs, so the fits' sums run in another order, and a degree-4
    fit amplifies that rounding to ~1e-9."""
    for key in ("face", "degree", "n_vertices", "candidates"):
        assert a.fit[key] == b.fit[key]
    np.testing.assert_allclose(a.point, b.point, rtol=0, atol=1e-13)
    assert a.distance == pytest.approx(b.distance, rel=1e-9, abs=1e-14)
    assert _angle_deg(a.normal, b.normal) <= 1e-5
    np.testing.assert_array_equal(np.isfinite(a.radii), np.isfinite(b.radii))
    np.testing.assert_allclose(a.radii, b.radii, rtol=1e-6)
    ka, kb = _curvature_tensor(a), _curvature_tensor(b)
    np.testing.assert_allclose(ka, kb, rtol=0, atol=1e-6 * np.abs(ka).max() + 1e-12)


def _ascii_copy(binary, path):
    """The faces of a binary STL as an ASCII STL with the same float32 values (a float32
    printed through float64's repr reads back exactly)."""
    records = np.frombuffer(
        binary.read_bytes()[84:], dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]
    )
    lines = ["solid part"]
    for tri in records["v"].astype(float):
        lines += ["facet normal 0 0 0", "outer loop"]
        lines += ["vertex " + " ".join(repr(float(c)) for c in v) for v in tri]
        lines += ["endloop", "endfacet"]
    path.write_text("\n".join(lines + ["endsolid part", ""]))


@pytest.mark.parametrize(
    "make",
    [
        lambda: trimesh.creation.icosphere(subdivisions=4, radius=50.0),
        lambda: trimesh.creation.cylinder(radius=20.0, height=60.0, sections=64),
    ],
)
def test_binary_and_ascii_stl_readers_agree(tmp_path, make):
    """The binary-STL reader (corners merged on float32 bits, vertices in hash order) and
    the ASCII reader (corners merged as float64, first-occurrence order) clean the same
    triangles into the same mesh and locate the same geometry."""
    path = tmp_path / "part.stl"
    make().export(path)
    _ascii_copy(path, tmp_path / "ascii.stl")
    fast = load_mesh(path, scale=0.001)
    slow = load_mesh(tmp_path / "ascii.stl", scale=0.001)
    assert (fast.n_vertices, fast.n_faces) == (slow.n_vertices, slow.n_faces)
    np.testing.assert_array_equal(
        np.unique(fast.sample_points(), axis=0), np.unique(slow.sample_points(), axis=0)
    )
    assert (fast.n_sharp_edges, fast.warnings) == (slow.n_sharp_edges, slow.warnings)
    points = list(_directions(8, 7) * 0.05) + [[0.02, 0.0, 0.0], [0.0, -0.02, 0.01]]
    for p in points:
        try:
            a = fast.locate(p, max_distance=0.03)
        except (GeometryError, MeshError) as exc:
            with pytest.raises(type(exc)):
                slow.locate(p, max_distance=0.03)
            continue
        _same_geometry(a, slow.locate(p, max_distance=0.03))


def test_block_and_bucket_sizes_change_nothing(tmp_path, monkeypatch):
    """The block-wise face data and the bucketed sorts give bit-identical results with
    many small blocks and buckets (as on a big mesh) and with one of each."""
    from fixstiff.geometry.mesh import arrays, topology

    path = tmp_path / "ellipsoid.stl"
    ico = trimesh.creation.icosphere(subdivisions=4, radius=1.0)
    trimesh.Trimesh(ico.vertices * [60.0, 40.0, 30.0], ico.faces[:, ::-1]).export(path)
    ref = load_mesh(path, scale=0.001)  # inside out: the flipped topology is used too
    monkeypatch.setattr(arrays, "BLOCK", 700)
    monkeypatch.setattr(topology, "ROWS_PER_BUCKET", 1000)
    small = load_mesh(path, scale=0.001)
    assert any("inverted" in w for w in small.warnings)
    np.testing.assert_array_equal(small.sample_points(), ref.sample_points())
    np.testing.assert_array_equal(small._faces, ref._faces)
    np.testing.assert_array_equal(small._neighbour, ref._neighbour)
    for p in _directions(5, 9) * [0.06, 0.04, 0.03]:
        p = p / np.sqrt(np.sum(p**2 / np.array([0.06, 0.04, 0.03]) ** 2))
        a, b = ref.locate(p), small.locate(p)
        for x, y in ((a.point, b.point), (a.normal, b.normal), (a.radii, b.radii)):
            np.testing.assert_array_equal(x, y)


def test_topology_against_unique_edges(monkeypatch):
    """Bucketed edge sort against np.unique of the sorted face edges; flip() against a
    rebuild of the reversed faces."""
    from fixstiff.geometry.mesh import topology as mesh_topology

    monkeypatch.setattr(mesh_topology, "ROWS_PER_BUCKET", 500)
    ico = trimesh.creation.icosphere(subdivisions=3)
    faces = np.vstack([ico.faces, ico.faces[:3]])  # three non-manifold (doubled) faces
    faces = np.ascontiguousarray(faces[1:], dtype=np.int32)  # and an open edge or two
    topo = mesh_topology.Topology(faces)
    rows = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    edges, counts = np.unique(rows, axis=0, return_counts=True)
    assert topo.n_edges == len(edges)
    np.testing.assert_array_equal(topo.pairs, np.flatnonzero(counts == 2))
    np.testing.assert_array_equal(topo.others, np.flatnonzero(counts != 2))
    np.testing.assert_array_equal(topo.other_counts, counts[counts != 2])
    np.testing.assert_array_equal(
        mesh_topology.edge_vertices(faces, topo.pair_a), edges[counts == 2]
    )
    np.testing.assert_array_equal(
        mesh_topology.edge_vertices(faces, topo.pair_b), edges[counts == 2]
    )
    flipped = np.ascontiguousarray(faces[:, ::-1])
    rebuilt, moved = mesh_topology.Topology(flipped), topo.flip()
    for name in ("pairs", "others", "other_counts"):
        np.testing.assert_array_equal(getattr(moved, name), getattr(rebuilt, name))
    np.testing.assert_array_equal(
        np.sort(np.c_[moved.pair_a, moved.pair_b], axis=1),
        np.sort(np.c_[rebuilt.pair_a, rebuilt.pair_b], axis=1),
    )


def test_binary_stl_loads_without_trimesh(tmp_path):
    """The binary-STL path neither reads nor locates with trimesh; PartMesh.mesh makes the
    trimesh.Trimesh on first use."""
    import subprocess
    import sys

    path = tmp_path / "sphere.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=R_SPHERE).export(path)
    code = (
        "import sys\n"
        "from fixstiff.geometry.mesh import load_mesh\n"
        "part = load_mesh(sys.argv[1])\n"
        "part.locate([0.0, 0.0, 0.05])\n"
        "assert 'trimesh' not in sys.modules, 'trimesh imported'\n"
        "assert part.mesh.is_watertight and len(part.mesh.faces) == part.n_faces\n"
    )
    subprocess.run([sys.executable, "-c", code, str(path)], check=True)
