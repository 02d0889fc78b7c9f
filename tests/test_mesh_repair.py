"""Meshes as CAD exports them: seams rounded differently on either side, faces wound
inconsistently, nested, doubled and overlapping shells, damaged files.

All meshes are made here; sizes in metres unless a scale is given.
"""

from __future__ import annotations

import struct

import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fixstiff.errors import MeshError
from fixstiff.geometry.mesh import PartMesh, load_mesh
from fixstiff.tolerances import Tolerances


def write_stl(path, vertices, faces):
    """Binary STL of float32 corners ``vertices[faces]`` (a corner per face, as STL has)."""
    tri = np.asarray(vertices)[np.asarray(faces)].astype("<f4")
    header = b"fixstiff test".ljust(80, b" ") + struct.pack("<I", len(tri))
    records = np.zeros(len(tri), dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
    records["v"] = tri
    path.write_bytes(header + records.tobytes())


def write_obj(path, vertices, faces):
    lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in np.asarray(vertices, dtype=float).tolist()]
    lines += ["f " + " ".join(str(i + 1) for i in f) for f in faces]
    path.write_text("\n".join(lines) + "\n")


def _angle(a, b):
    cos = np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b)
    return float(np.degrees(np.arccos(np.clip(cos, -1, 1))))


# ------------------------------------------------------------------ vertex merge


def _seamed_tube(tmp_path):
    """A tube (bore r = 20 mm, outer 40 mm) exported as two half-shells, as CAD exports a
    cylindrical face: the corners on the seam plane y = 0 are y = 0 on one half and
    y = -2.7e-16 on the other (1e-16 relative to the part)."""
    tube = trimesh.creation.annulus(r_min=0.02, r_max=0.04, height=0.06, sections=96)
    v, f = np.asarray(tube.vertices), np.asarray(tube.faces)
    assert np.count_nonzero(v[:, 1] == 0.0) == 4  # the seam at angle 0, exactly y = 0
    corners = v[f].copy()
    lower = corners[:, :, 1].mean(axis=1) < 0
    seam = (corners[:, :, 1] == 0.0) & lower[:, None]
    corners[:, :, 1][seam] = -2.7e-16
    path = tmp_path / "tube.stl"
    write_stl(path, corners.reshape(-1, 3), np.arange(3 * len(f)).reshape(-1, 3))
    return path


def test_rims_off_by_1e16_are_merged(tmp_path):
    path = _seamed_tube(tmp_path)
    raw = load_mesh(path, tol=Tolerances(mesh_merge=0.0))  # bit-identical merge only
    assert raw.n_open_edges > 0
    with pytest.raises(MeshError, match="open at the contact"):
        raw.locate([0.02, 0.0, 0.0])
    part = load_mesh(path)
    assert part.n_open_edges == 0 and part.n_nonmanifold_edges == 0
    assert not any("watertight" in w for w in part.warnings)
    assert any(w.startswith("merged ") for w in part.warnings)
    bore = part.locate([0.02, 0.0, 0.0])  # on the seam, in the bore: concave
    finite = bore.radii[np.isfinite(bore.radii)]
    assert finite == pytest.approx([-0.02], rel=2e-2)
    np.testing.assert_allclose(bore.normal, [1.0, 0.0, 0.0], atol=1e-3)
    outer = part.locate([0.04, 0.0, 0.0])
    assert outer.radii[np.isfinite(outer.radii)] == pytest.approx([0.04], rel=2e-2)


def test_merge_keeps_distinct_vertices():
    """Vertices 1e-6 of the diagonal apart stay apart (the tolerance is 1e-9)."""
    from fixstiff.geometry.mesh.repair import merge_close

    v = np.array([[0.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [1e-6, 0, 0], [1e-10, 0, 0]])
    f = np.array([[0, 1, 2], [3, 1, 2], [4, 1, 2]])
    merged, faces, n = merge_close(v, f, 1e-9)
    assert n == 1 and len(merged) == 4
    np.testing.assert_array_equal(faces, [[0, 1, 2], [3, 1, 2], [0, 1, 2]])
    np.testing.assert_array_equal(merged, v[:4])


# ------------------------------------------------------------------ winding


def test_inconsistent_faces_take_the_majority_winding(tmp_path):
    ico = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    f = np.asarray(ico.faces).copy()
    flip = np.random.default_rng(1).choice(len(f), 25, replace=False)
    f[flip] = f[flip, ::-1]
    path = tmp_path / "flipped.obj"
    write_obj(path, ico.vertices, f)
    part = load_mesh(path)
    assert [w for w in part.warnings if "winding" in w] == [
        "face winding was inconsistent: fixed (25 faces flipped)"
    ]
    np.testing.assert_array_equal(part._faces, ico.faces)  # exactly the file's others
    for p in ico.vertices[ico.faces[flip[:5], 0]]:
        assert _angle(part.locate(p).normal, -p) < 1.0  # inward


def test_inside_out_part_with_cavity(tmp_path):
    """A hollow sphere whose every face is reversed: the outer shell and its cavity are
    both turned; the cavity stays wound inward (no doubly covered warning)."""
    outer = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    inner = trimesh.creation.icosphere(subdivisions=2, radius=0.02)
    v = np.vstack([outer.vertices, inner.vertices])
    f = np.vstack([outer.faces[:, ::-1], inner.faces + len(outer.vertices)])
    path = tmp_path / "hollow.obj"
    write_obj(path, v, f)
    part = load_mesh(path)
    assert part.warnings == ["face normals pointed into the part: inverted"]
    assert part._shells.volume[0] > 0 > part._shells.volume[1]
    sp = part.locate([0.05, 0.0, 0.0])
    np.testing.assert_allclose(sp.normal, [-1, 0, 0], atol=1e-2)
    with pytest.raises(MeshError, match="enclosed cavity inside shell 0"):
        part.locate([0.0, 0.0, -0.02])


def test_non_orientable_names_a_face(tmp_path):
    from test_mesh import _mobius

    path = tmp_path / "mobius.obj"
    m = _mobius()
    write_obj(path, m.vertices, m.faces)
    with pytest.raises(MeshError, match=r"non-orientable surface, e\.g\. a Moebius strip"):
        load_mesh(path)


# ------------------------------------------------------------------ shells


def _two_spheres(offset, r2=0.03, inward=False):
    a = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    b = trimesh.creation.icosphere(subdivisions=3, radius=r2)
    vb = np.asarray(b.vertices) + offset
    fb = np.asarray(b.faces)[:, ::-1] if inward else np.asarray(b.faces)
    v = np.vstack([a.vertices, vb])
    return PartMesh(trimesh.Trimesh(v, np.vstack([a.faces, fb + len(a.vertices)]), process=False))


def test_second_solid_inside_the_part_is_reported():
    """A second outward-wound shell inside the part: the material is counted twice there.
    A warning at load naming both shells; a contact on the buried shell is an error."""
    part = _two_spheres([0.005, 0.0, 0.0])
    (warning,) = part.warnings
    assert "shell 1 (1280 faces" in warning and "lies inside shell 0" in warning
    assert "covered twice" in warning
    with pytest.raises(MeshError, match=r"on shell 1 .* which lies inside shell 0"):
        part.locate([0.035, 0.0, 0.0])
    np.testing.assert_allclose(part.locate([0.0, 0.0, 0.05]).radii, 0.05, rtol=5e-3)


def test_doubled_shell_slightly_larger():
    """The same part exported twice, the copy 0.2 % larger: contacts on the original are
    buried in the copy (an answer 30 % off, unannounced, before)."""
    a = trimesh.creation.icosphere(subdivisions=3, radius=0.05)
    v = np.vstack([a.vertices, np.asarray(a.vertices) * 1.002])
    part = PartMesh(trimesh.Trimesh(v, np.vstack([a.faces, a.faces + len(a.vertices)])))
    assert any("covered twice" in w for w in part.warnings)
    with pytest.raises(MeshError, match="inside shell 1"):
        part.locate([0.0, 0.05, 0.0])
    assert part.locate([0.0, 0.0501, 0.0]).point[1] == pytest.approx(0.05, rel=3e-3)


def test_cavity_is_not_a_defect():
    part = _two_spheres([0.005, 0.0, 0.0], inward=True)
    assert part.warnings == []
    np.testing.assert_allclose(part.locate([0.05, 0.0, 0.0]).radii, 0.05, rtol=5e-3)


def test_overlapping_shells():
    """Two spheres through each other (a union exported as two bodies): warned of; a
    contact on either outside the other is fine, one inside the other is refused."""
    part = _two_spheres([0.06, 0.0, 0.0], r2=0.03)
    assert any("shell 0" in w and "shell 1" in w and "overlap" in w for w in part.warnings)
    np.testing.assert_allclose(part.locate([0.09, 0.0, 0.0]).radii, 0.03, rtol=1e-2)
    np.testing.assert_allclose(part.locate([-0.05, 0.0, 0.0]).radii, 0.05, rtol=5e-3)
    with pytest.raises(MeshError, match="on shell 1 .* inside shell 0"):
        part.locate([0.03, 0.0, 0.0])  # B's point deepest inside A
    with pytest.raises(MeshError, match="on shell 0 .* inside shell 1"):
        part.locate([0.05, 0.0, 0.0])


# ------------------------------------------------------------------ damaged files


def test_obj_index_zero_refused(tmp_path):
    path = tmp_path / "zero.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\n# a face\nf 0 1 2\n")
    with pytest.raises(MeshError, match=r"line 5: face index 0 \(OBJ indices start at 1\)"):
        load_mesh(path)


def test_obj_indices(tmp_path):
    """Negative indices count back from the last vertex so far; v/vt/vn forms; quads are
    split; an index past the vertices is refused."""
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    quads = tmp_path / "quads.obj"
    lines = [f"v {x} {y} {z}" for x, y, z in box.vertices] + ["vn 0 0 1", "g sides"]
    for a, b, c in box.faces[::2]:  # pairs of triangles of a box face share an edge
        lines.append(f"f {a - 8}/1/1 {b + 1}//1 {c + 1}")
    quads.write_text("\n".join(lines) + "\n")
    part = load_mesh(quads)
    assert part.n_faces == len(box.faces) // 2
    bad = tmp_path / "past.obj"
    bad.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n")
    with pytest.raises(MeshError, match="face index 4 but the file has 3 vertices"):
        load_mesh(bad)
    back = tmp_path / "back.obj"
    back.write_text("v 0 0 0\nv 1 0 0\nf -1 -2 -3\nv 0 1 0\n")
    with pytest.raises(MeshError, match="counts back past the first vertex"):
        load_mesh(back)


def test_mislabelled_and_damaged_stl(tmp_path):
    obj = tmp_path / "really_obj.stl"
    obj.write_text("# exported by a CAD tool\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n" * 3)
    with pytest.raises(MeshError, match="not an STL file: it is text"):
        load_mesh(obj)
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    binary = tmp_path / "box.stl"
    write_stl(binary, box.vertices, box.faces)
    longer = tmp_path / "longer.stl"
    longer.write_bytes(binary.read_bytes() + b"\0" * 7)
    with pytest.raises(MeshError, match=r"says 12 faces \(684 bytes\), but the file has 691"):
        load_mesh(longer)
    short = tmp_path / "short.stl"
    short.write_bytes(binary.read_bytes()[:60])
    with pytest.raises(MeshError, match="shorter than the 84-byte binary STL header"):
        load_mesh(short)
    ascii_stl = tmp_path / "ascii.stl"
    box.export(ascii_stl, file_type="stl_ascii")
    text = ascii_stl.read_text()
    assert load_mesh(ascii_stl).n_faces == 12
    cut = tmp_path / "cut.stl"
    cut.write_text(text[: text.index("endloop", len(text) // 2)])
    with pytest.raises(MeshError, match=r"ASCII STL: .* inside facet 7 \(begun at line 44"):
        load_mesh(cut)
    cut.write_text(text[: text.rindex("endsolid")])
    with pytest.raises(MeshError, match="no 'endsolid' after facet 12"):
        load_mesh(cut)
    broken = tmp_path / "broken.stl"
    lines = text.splitlines()
    assert lines[8].startswith("facet") and lines[10].startswith("vertex")
    lines[10] = lines[10].replace("vertex", "vertx")
    broken.write_text("\n".join(lines))
    with pytest.raises(MeshError, match=r"malformed ASCII STL at line 9 \(facet 2\)"):
        load_mesh(broken)


def test_unsupported_format(tmp_path):
    path = tmp_path / "part.3mf"
    path.write_bytes(b"PK\x03\x04")
    with pytest.raises(MeshError, match=r"unsupported mesh format '\.3mf'"):
        load_mesh(path)


def test_off_reader(tmp_path):
    path = tmp_path / "tet.off"
    path.write_text(
        "OFF\n# a tetrahedron\n4 4 6\n0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n"
        "3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3 255 0 0\n"
    )
    part = load_mesh(path)
    assert part.n_faces == 4 and part.n_open_edges == 0 and part.warnings == []
    path.write_text("OFF\n4 4 6\n0 0 0\n0.1 0 0\n0 0.1 0\n0 0 0.1\n3 0 2 1\n")
    with pytest.raises(MeshError, match="truncated OFF: header says 4 vertices and 4 faces"):
        load_mesh(path)


def test_many_shells_are_not_nested_but_said_so(monkeypatch):
    """Past MAX_NESTED closed shells the quadratic nesting test is skipped, with a warning
    (not silently): each shell is then turned outward on its own."""
    from fixstiff.geometry.mesh import shells

    monkeypatch.setattr(shells, "MAX_NESTED", 1)
    part = _two_spheres([0.005, 0.0, 0.0])
    assert part.warnings == [
        "2 closed shells: whether they lie inside one another is not checked (each is "
        "turned outward on its own)"
    ]


def test_sizes_beyond_float64_refused_at_the_scale(tmp_path):
    """Sizes whose areas or volumes overflow (or underflow) float64 are refused by
    load_mesh itself, blamed on the scale when one is given (the plausible size of a part
    is the fixture reader's check)."""
    path = tmp_path / "s.stl"
    trimesh.creation.icosphere(subdivisions=1, radius=0.05).export(path)
    with pytest.raises(
        MeshError, match=r"scale 1e\+307 makes the mesh 1.73e\+306 m across"
    ) as info:
        load_mesh(path, scale=1e307)
    assert info.value.field == "part.scale"
    with pytest.raises(MeshError, match=r"scale 1e-300 makes the mesh 1.73e-301 m across"):
        load_mesh(path, scale=1e-300)
    assert load_mesh(path, scale=1e20).characteristic_length == pytest.approx(8.66e18, rel=1e-3)
    huge = tmp_path / "huge.obj"
    huge.write_text("v 1e308 0 0\nv -1e308 0 0\nv 0 1e308 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match="the mesh is inf m across: beyond what") as info:
        load_mesh(huge)
    assert info.value.field == "part.mesh"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    kind=st.sampled_from(["stl", "ascii stl", "obj", "off", "ply", "glb"]),
    cut=st.floats(0.0, 1.0),
    flips=st.lists(st.tuples(st.integers(0, 10**6), st.integers(0, 255)), max_size=6),
)
def test_loader_fuzz(tmp_path_factory, kind, cut, flips):
    """Truncated and corrupted files of every format: a mesh or a MeshError, nothing else
    (run with 1500 examples when the readers change)."""
    d = tmp_path_factory.mktemp("fuzz")
    suffix = "." + kind.split()[-1]
    path = d / f"good{suffix}"
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    if kind == "obj":
        write_obj(path, box.vertices, box.faces)
    else:
        box.export(path, file_type="stl_ascii" if kind == "ascii stl" else None)
    data = bytearray(path.read_bytes()[: max(1, int(cut * path.stat().st_size))])
    for at, byte in flips:
        data[at % len(data)] = byte
    bad = d / f"bad{suffix}"
    bad.write_bytes(bytes(data))
    try:
        load_mesh(bad)
    except MeshError:
        pass
