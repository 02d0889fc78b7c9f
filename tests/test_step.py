"""STEP parts (fixstiff.geometry.step) against analytic geometry.

Every STEP file is written here by OpenCASCADE itself (box with a cylindrical hole, torus,
B-spline patch, NURBS sphere); points, inward normals and signed principal radii and
directions are compared with closed forms to 1e-9 (relative for radii, absolute for unit
vectors).  Skipped when OpenCASCADE (``pip install 'fixstiff[cad]'``) is not installed.
"""

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("OCP", reason="OpenCASCADE is not installed: pip install 'fixstiff[cad]'")

from fixstiff.analysis import analyze  # noqa: E402
from fixstiff.errors import CadError, FixtureFileError, GeometryError  # noqa: E402
from fixstiff.geometry.step import StepPart, load_step  # noqa: E402
from fixstiff.io.fixture_file import load_fixture, parse_fixture  # noqa: E402

TOL = 1e-9
CAD = Path(__file__).resolve().parents[1] / "fixtures" / "cad"
INF = math.inf


# ----------------------------------------------------------------------------- builders


def write_step(shape, path, unit="MM"):
    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    Interface_Static.SetCVal_s("write.step.unit", unit)
    writer.Transfer(shape, STEPControl_AsIs)
    writer.Write(str(path))
    return path


def plate_with_hole():
    """Box 100 x 60 x 10 mm (x, y centred, z 0..10) minus a hole r = 8 mm on the z axis."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    box = BRepPrimAPI_MakeBox(gp_Pnt(-50, -30, 0), 100, 60, 10).Shape()
    hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -1), gp_Dir(0, 0, 1)), 8, 12).Shape()
    return BRepAlgoAPI_Cut(box, hole).Shape()


def torus(R=30.0, r=10.0):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeTorus

    return BRepPrimAPI_MakeTorus(R, r).Shape()


def paraboloid_patch(a=50.0, b=80.0, h=20.0):
    """One B-spline face z = x^2 / (2a) + y^2 / (2b) on [-h, h]^2 mm (exact: biquadratic)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.Geom import Geom_BezierSurface
    from OCP.GeomConvert import GeomConvert
    from OCP.gp import gp_Pnt
    from OCP.OCP.collections import Array2_gp_Pnt as TColgp_Array2OfPnt

    # Bernstein coefficients of x on [-h, h] and of x^2 / (2a): (f(0), f(0) + f'(0)/2, f(1))
    xs = [-h, 0.0, h]
    gx = [h * h / (2 * a), -h * h / (2 * a), h * h / (2 * a)]
    gy = [h * h / (2 * b), -h * h / (2 * b), h * h / (2 * b)]
    poles = TColgp_Array2OfPnt(1, 3, 1, 3)
    for i in range(3):
        for j in range(3):
            poles.SetValue(i + 1, j + 1, gp_Pnt(xs[i], xs[j], gx[i] + gy[j]))
    bspline = GeomConvert.SurfaceToBSplineSurface_s(Geom_BezierSurface(poles))
    return BRepBuilderAPI_MakeFace(bspline, 1e-7).Face()


def nurbs_sphere(radius=10.0):
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere

    return BRepBuilderAPI_NurbsConvert(BRepPrimAPI_MakeSphere(radius).Shape(), True).Shape()


@pytest.fixture(scope="module")
def plate(tmp_path_factory):
    return load_step(write_step(plate_with_hole(), tmp_path_factory.mktemp("cad") / "p.step"))


def face_of(part, kind):
    return [f.index for f in part.faces if f.type == kind]


def assert_frame(sp):
    """Unit inward normal, orthonormal right-handed directions on the tangent plane."""
    assert abs(np.linalg.norm(sp.normal) - 1.0) <= 1e-12
    d = sp.directions
    np.testing.assert_allclose(d @ d.T, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(d @ sp.normal, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(d[0], d[1]), sp.normal, atol=1e-12)


def same_axis(a, b):
    """Unit vectors equal up to sign."""
    return min(np.linalg.norm(a - b), np.linalg.norm(a + b))


# ------------------------------------------------------------------- plate with a hole


def test_plate_faces_units_and_size(plate):
    assert plate.unit == "mm" and plate.closed and plate.warnings == []
    assert sorted(f.type for f in plate.faces) == ["cylinder"] + ["plane"] * 6
    assert plate.characteristic_length == pytest.approx(
        0.5e-3 * math.sqrt(100**2 + 60**2 + 10**2), rel=TOL
    )
    assert plate.volume == pytest.approx((100 * 60 * 10 - math.pi * 64 * 10) * 1e-9, rel=1e-12)


@pytest.mark.parametrize(
    "point, normal",
    [
        ([0.02, 0.01, 0.01], [0, 0, -1]),  # top: the part is below
        ([-0.03, 0.02, 0.0], [0, 0, 1]),
        ([0.05, -0.01, 0.004], [-1, 0, 0]),
        ([0.01, -0.03, 0.006], [0, 1, 0]),
    ],
)
def test_plate_flat_faces(plate, point, normal):
    off = np.array(point) - 2e-5 * np.array(normal)  # 20 um outside the face
    sp = plate.locate(off)
    np.testing.assert_allclose(sp.point, point, atol=1e-15)
    np.testing.assert_allclose(sp.normal, normal, atol=1e-15)
    assert np.all(np.isinf(sp.radii)) and sp.source == "step:plane"
    assert sp.distance == pytest.approx(2e-5, rel=1e-9)
    assert sp.fit["face_type"] == "plane" and sp.fit["face"] in face_of(plate, "plane")
    assert_frame(sp)


@pytest.mark.parametrize("theta", [0.0, 0.7, math.pi / 2, 2.5, 4.0, 2 * math.pi - 1e-3])
def test_hole_wall_is_concave_with_the_exact_radius(plate, theta):
    """Hole r = 8 mm: inward normal away from the axis, radii (-8 mm, inf), around and
    along the axis; theta = 0 lies on the cylinder's seam, which is not an edge."""
    u = np.array([math.cos(theta), math.sin(theta), 0.0])
    sp = plate.locate(7.99e-3 * u + [0, 0, 0.004])  # inside the hole, 10 um from the wall
    np.testing.assert_allclose(sp.point, 8e-3 * u + [0, 0, 0.004], rtol=0, atol=1e-15)
    assert np.linalg.norm(sp.normal - u) <= TOL
    assert sp.radii[0] == pytest.approx(-8e-3, rel=TOL) and math.isinf(sp.radii[1])
    assert same_axis(sp.directions[0], np.cross([0, 0, 1], u)) <= TOL
    assert same_axis(sp.directions[1], [0, 0, 1]) <= TOL
    assert sp.source == "step:cylinder" and sp.fit["face_type"] == "cylinder"
    assert_frame(sp)


@pytest.mark.parametrize(
    "point, words",
    [
        ([8e-3, 0.0, 0.01], ["edge between", "(plane)", "(cylinder)"]),  # the hole's rim
        ([0.05, 0.0, 0.01], ["edge between", "(plane) and face"]),
        ([0.05, 0.03, 0.01], ["vertex", "(50, 30, 10) mm", " and face"]),
    ],
)
def test_edges_and_vertices_refused_with_the_faces_named(plate, point, words):
    with pytest.raises(GeometryError) as err:
        plate.locate(point, field="fixels[3].point")
    assert err.value.field == "fixels[3].point"
    for w in words:
        assert w in str(err.value)


def test_margin_and_distance_limits(plate):
    # 0.1 mm below the rim: accepted with a 0.05 mm margin, refused with 0.2 mm
    p = [8e-3, 0.0, 0.0099]
    assert plate.locate(p, edge_margin=5e-5).radii[0] == pytest.approx(-8e-3, rel=TOL)
    with pytest.raises(GeometryError, match="edge between"):
        plate.locate(p, edge_margin=2e-4)
    with pytest.raises(GeometryError, match=r"from the surface .*nearest surface point"):
        plate.locate([0.02, 0.0, 0.02])
    assert plate.locate([0.02, 0.0, 0.02], max_distance=1.0).point[2] == pytest.approx(0.01)
    for bad in ([1.0, 2.0], "a", [0.0, math.nan, 0.0]):
        with pytest.raises(GeometryError, match="not a point"):
            plate.locate(bad)


def test_face_restricted_projection(plate):
    hole = face_of(plate, "cylinder")[0]
    sp = plate.locate([0.0, 0.0, 0.005], face=hole, max_distance=1.0)  # on the axis
    assert np.linalg.norm(sp.point[:2]) == pytest.approx(8e-3, rel=TOL)
    with pytest.raises(GeometryError, match="faces 1 to 7"):
        plate.locate([0.0, 0.0, 0.005], face=8)


def test_sample_points_bound_the_part(plate):
    pts = plate.sample_points()
    np.testing.assert_allclose(pts.min(axis=0), [-0.05, -0.03, 0.0], atol=1e-15)
    np.testing.assert_allclose(pts.max(axis=0), [0.05, 0.03, 0.01], atol=1e-15)
    r = np.linalg.norm(pts[:, :2], axis=1)
    assert r.min() == pytest.approx(8e-3, rel=1e-12)  # hole nodes lie on the cylinder


def test_inch_header_and_scale_override(tmp_path):
    mm = load_step(write_step(plate_with_hole(), tmp_path / "mm.step"))
    inch = load_step(write_step(plate_with_hole(), tmp_path / "in.step", unit="INCH"))
    assert inch.unit == "in" and mm.unit == "mm"
    assert inch.characteristic_length == pytest.approx(mm.characteristic_length, rel=1e-12)
    a, b = mm.locate([0.0, 8e-3, 0.005]), inch.locate([0.0, 8e-3, 0.005])
    np.testing.assert_allclose(a.point, b.point, atol=1e-15)
    assert a.radii[0] == pytest.approx(b.radii[0], rel=1e-12)
    with pytest.raises(GeometryError) as err:
        inch.locate([0.0, 0.0, 0.02])
    assert " in (" in str(err.value) and "mm)" in str(err.value)  # inches, mm beside
    # the header says inch but the numbers are millimetres: scale 0.001 overrides it
    over = load_step(tmp_path / "in.step", scale=1e-3)
    assert over.characteristic_length == pytest.approx(mm.characteristic_length / 25.4, rel=1e-12)
    assert over.unit == "mm" and any("overrides the file's unit" in w for w in over.warnings)


def test_inverted_solid_is_turned_out(tmp_path):
    part = StepPart(plate_with_hole().Reversed())
    assert any("inverted" in w for w in part.warnings)
    sp = part.locate([0.0, 8e-3, 0.005])
    np.testing.assert_allclose(sp.normal, [0, 1, 0], atol=TOL)
    assert sp.radii[0] == pytest.approx(-8e-3, rel=TOL)


def test_bad_files(tmp_path):
    with pytest.raises(CadError, match="not found"):
        load_step(tmp_path / "missing.step")
    with pytest.raises(CadError, match="not a STEP or IGES"):
        load_step(tmp_path / "part.stl")
    junk = tmp_path / "junk.step"
    junk.write_text("not a step file\n")
    with pytest.raises(CadError, match="cannot read"):
        load_step(junk)
    with pytest.raises(CadError, match="scale"):
        load_step(write_step(plate_with_hole(), tmp_path / "p.step"), scale=-1.0)


# ---------------------------------------------------------------------------- torus


@pytest.mark.parametrize(
    "u, v", [(0.0, 0.0), (0.3, math.pi), (1.1, math.pi / 2), (2.0, 0.9), (4.0, 2.2), (5.5, -1.3)]
)
def test_torus_against_closed_forms(tmp_path, u, v):
    """Torus R = 30, r = 10 mm: k_tube = 1/r, k_parallel = cos v / (R + r cos v) (convex on
    the outside, concave on the inside, flat on the top and bottom circles)."""
    R, r = 30.0, 10.0
    part = load_step(write_step(torus(R, r), tmp_path / "t.step"))
    radial = np.array([math.cos(u), math.sin(u), 0.0])
    outward = math.cos(v) * radial + [0, 0, math.sin(v)]
    q = ((R + r * math.cos(v)) * radial + [0, 0, r * math.sin(v)]) * 1e-3
    sp = part.locate(q + 1e-5 * outward)
    np.testing.assert_allclose(sp.point, q, rtol=0, atol=1e-14)
    assert np.linalg.norm(sp.normal + outward) <= TOL
    k_tube, k_par = 1.0 / (r * 1e-3), math.cos(v) / ((R + r * math.cos(v)) * 1e-3)
    tube_dir = np.cross(outward, np.cross([0, 0, 1], radial))  # along the meridian
    assert 1.0 / sp.radii[0] == pytest.approx(k_tube, rel=TOL)
    assert same_axis(sp.directions[0], tube_dir / np.linalg.norm(tube_dir)) <= TOL
    if abs(math.cos(v)) < 1e-15:
        assert math.isinf(sp.radii[1])
    else:
        assert 1.0 / sp.radii[1] == pytest.approx(k_par, rel=TOL)
    assert same_axis(sp.directions[1], np.cross([0, 0, 1], radial)) <= TOL
    assert sp.source == "step:torus"
    assert_frame(sp)


# --------------------------------------------------------------------------- B-splines


@pytest.mark.parametrize("x, y", [(0.0, 0.0), (5.0, -3.0), (-12.0, 9.0), (15.0, 15.0)])
def test_bspline_patch_against_the_monge_patch(x, y):
    """z = x^2/(2a) + y^2/(2b): the open face's inside is below it (its orientation), so the
    bowl is concave; principal curvatures from the fundamental forms of the graph."""
    a, b = 50.0, 80.0
    part = StepPart(paraboloid_patch(a, b))
    assert part.faces[0].type == "bspline" and not part.closed
    assert any("not a closed solid" in w for w in part.warnings)
    fx, fy, fxx, fyy = x / a, y / b, 1.0 / a, 1.0 / b
    w = math.sqrt(1 + fx * fx + fy * fy)
    q = np.array([x, y, x * x / (2 * a) + y * y / (2 * b)])
    inward = np.array([fx, fy, -1.0]) / w
    sp = part.locate((q - 0.01 * inward) * 1e-3)
    np.testing.assert_allclose(sp.point, q * 1e-3, rtol=0, atol=1e-14)
    assert np.linalg.norm(sp.normal - inward) <= TOL
    first = np.array([[1 + fx * fx, fx * fy], [fx * fy, 1 + fy * fy]])
    second = -np.diag([fxx, fyy]) / w  # against the inward normal
    from scipy.linalg import eigh

    kappa, coef = eigh(second, first)
    order = np.argsort(-np.abs(kappa))
    tangents = coef.T[order] @ np.array([[1, 0, fx], [0, 1, fy]])
    np.testing.assert_allclose(1.0 / sp.radii, kappa[order] * 1e3, rtol=TOL)
    for d, t in zip(sp.directions, tangents):
        assert same_axis(d, t / np.linalg.norm(t)) <= TOL
    assert sp.source == "step:bspline"
    assert_frame(sp)


@pytest.mark.parametrize("direction", [[1, 2, 3], [-0.3, 0.1, -0.9], [0.2, -1.0, 0.05]])
def test_nurbs_sphere_solid(tmp_path, direction):
    part = load_step(write_step(nurbs_sphere(10.0), tmp_path / "s.step"))
    assert {f.type for f in part.faces} == {"bspline"} and part.closed
    u = np.array(direction, float) / np.linalg.norm(direction)
    sp = part.locate(0.01001 * u)
    np.testing.assert_allclose(sp.point, 0.01 * u, rtol=0, atol=1e-14)
    assert np.linalg.norm(sp.normal + u) <= TOL
    np.testing.assert_allclose(sp.radii, [0.01, 0.01], rtol=TOL)
    assert_frame(sp)


def test_sphere_pole_is_umbilic(tmp_path):
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere

    part = load_step(write_step(BRepPrimAPI_MakeSphere(10.0).Shape(), tmp_path / "s.step"))
    sp = part.locate([0.0, 0.0, 0.01001])  # the parameterisation's pole: D1U = 0
    np.testing.assert_allclose(sp.point, [0, 0, 0.01], atol=1e-15)
    np.testing.assert_allclose(sp.normal, [0, 0, -1], atol=TOL)
    np.testing.assert_allclose(sp.radii, [0.01, 0.01], rtol=TOL)
    assert_frame(sp)


# ------------------------------------------------------------------- fixture files


def test_plate_fixture_matches_explicit_geometry():
    """The shipped STEP fixture against the same fixture with explicit (analytic) normals
    and radii: K, the forces and the verdict agree to 1e-9."""
    doc = load_fixture(CAD / "plate_hole.yaml")
    an = analyze(doc.fixture)
    assert an.stability.cls == "first-order-stable"
    assert [c.source for c in an.contacts] == ["step:plane"] * 6 + ["step:cylinder", "step:plane"]
    pin = an.contacts[6]
    c = np.array([20e-3, 0.0, 6e-3])
    u = np.array([-1.0, -1.0, 0.0]) / math.sqrt(2)
    np.testing.assert_allclose(pin.point, c + 8e-3 * u, atol=1e-15)  # snapped onto face 11
    normals = {
        "L1": [0, 0, 1],
        "L2": [0, 0, 1],
        "L3": [0, 0, 1],
        "L4": [0, 1, 0],
        "L5": [0, 1, 0],
        "L6": [1, 0, 0],
        "clamp": [0, 0, -1],
    }
    fixels = []
    for fx in doc.fixture.fixels:
        if fx.name == "pin":
            fixels.append(
                replace(
                    fx,
                    point=c + 8e-3 * u,
                    normal=u,
                    part_radii=np.array([-8e-3, INF]),
                    part_directions=np.array([[u[1], -u[0], 0], [0, 0, 1.0]]),
                )
            )
        else:
            fixels.append(
                replace(
                    fx, normal=np.array(normals[fx.name], float), part_radii=np.array([INF, INF])
                )
            )
    explicit = doc.fixture.replace(
        part=replace(doc.fixture.part, shape=None), fixels=tuple(fixels), l_c=an.scaling.l_c
    )
    ref = analyze(explicit)
    assert np.abs(an.K - ref.K).max() <= TOL * np.abs(ref.K).max()
    np.testing.assert_allclose(
        [x.force for x in an.contacts], [x.force for x in ref.contacts], rtol=TOL
    )
    assert ref.stability.cls == an.stability.cls


def step_fixture(tmp_path, part_extra="", point="[0.02, 0.01, 0.01]"):
    write_step(plate_with_hole(), tmp_path / "p.step")
    text = f"""
model: linear
preload: 10
part: {{step: p.step{part_extra}}}
fixels:
  - {{point: {point}, tip: {{radius: 0.01}}, stiffness: 1e6}}
  - {{point: [0.02, 0.01, 0.0], tip: {{radius: 0.01}}, stiffness: 1e6}}
"""
    return parse_fixture(text, filename="f.yaml", base_dir=tmp_path)


def test_fixture_step_key_snap_and_errors(tmp_path):
    doc = step_fixture(tmp_path, point="{near: [0.0, 0.0, 0.005], face: 7}")
    assert doc.length_unit == "mm"
    p = doc.fixture.fixels[0].point
    assert np.linalg.norm(p[:2]) == pytest.approx(8e-3, rel=TOL) and p[2] == pytest.approx(5e-3)
    assert any(
        "fixels[0].point: snapped to" in w and "face 7 (cylinder)" in w for w in doc.warnings
    )
    with pytest.raises(GeometryError, match="faces 1 to 7") as err:
        step_fixture(tmp_path, point="{near: [0.0, 0.0, 0.005], face: 99}")
    assert err.value.location.line == 6
    with pytest.raises(FixtureFileError, match="unknown key 'nearby'"):
        step_fixture(tmp_path, point="{nearby: [0.0, 0.0, 0.005]}")
    with pytest.raises(FixtureFileError, match="not shape and step"):
        parse_fixture(
            "model: linear\npart: {shape: {type: sphere, radius: 1}, step: p.step}\nfixels: []\n",
            base_dir=tmp_path,
        )
    with pytest.raises(CadError, match="not found"):
        parse_fixture("model: linear\npart: {step: nope.step}\nfixels: []\n", base_dir=tmp_path)


def test_fixture_units_warnings(tmp_path):
    """The plate's numbers are millimetres: a 25.4x larger scale (inches) gives an
    implausible density for a stated aluminium mass, and the warning names the unit."""
    mass = 2700 * (100 * 60 * 10 - math.pi * 64 * 10) * 1e-9
    doc = step_fixture(tmp_path, part_extra=f", mass: {mass}, material: rigid")
    assert not any("density" in w for w in doc.warnings)
    doc = step_fixture(tmp_path, part_extra=f", mass: {mass}, scale: 1 in")
    (w,) = [w for w in doc.warnings if "density" in w]
    assert w.startswith("part.step: part.mass") and "0.165 kg/m^3" in w and "part.scale: 1 mm" in w


def test_iges_reads_like_step(tmp_path):
    from OCP.IGESControl import IGESControl_Writer

    writer = IGESControl_Writer("IN", 1)  # B-rep mode, inches
    writer.AddShape(plate_with_hole())
    writer.ComputeModel()
    assert writer.Write(str(tmp_path / "p.igs"))
    part = load_step(tmp_path / "p.igs")
    assert part.unit == "in" and part.closed and len(part.faces) == 7
    sp = part.locate([0.0, 8e-3, 0.005])
    np.testing.assert_allclose(sp.point, [0.0, 8e-3, 0.005], atol=1e-14)
    np.testing.assert_allclose(sp.normal, [0, 1, 0], atol=TOL)
    assert sp.radii[0] == pytest.approx(-8e-3, rel=TOL) and sp.source == "step:cylinder"


def test_sample_points_cover_curved_parts():
    """Every sample lies on the part; its support function (the farthest sample along any
    direction) is within the sampling sag (1e-3 l_c) of the part's."""
    sphere = StepPart(nurbs_sphere(10.0))
    pts = sphere.sample_points()
    np.testing.assert_allclose(np.linalg.norm(pts, axis=1), 0.01, rtol=1e-9)
    rng = np.random.default_rng(3)
    u = rng.normal(size=(500, 3))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    deficit = 0.01 - (pts @ u.T).max(axis=0)
    assert deficit.min() >= -1e-12 and deficit.max() <= 1e-3 * sphere.characteristic_length


@pytest.mark.parametrize("z, phi", [(2.0, 0.4), (9.0, 3.0), (15.0, 5.5)])
def test_cone_against_closed_forms(z, phi):
    """Frustum R1 = 20 mm (z = 0) to R2 = 10 mm (z = 20 mm): convex around the axis with
    k = cos(alpha) / rho, flat along the generator; the outward normal tilts up by alpha."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCone

    part = StepPart(BRepPrimAPI_MakeCone(20.0, 10.0, 20.0).Shape())
    alpha = math.atan2(10.0, 20.0)
    rho = 20.0 - 10.0 * z / 20.0
    radial = np.array([math.cos(phi), math.sin(phi), 0.0])
    outward = math.cos(alpha) * radial + [0, 0, math.sin(alpha)]
    q = (rho * radial + [0, 0, z]) * 1e-3
    sp = part.locate(q + 1e-5 * outward)
    np.testing.assert_allclose(sp.point, q, rtol=0, atol=1e-14)
    assert np.linalg.norm(sp.normal + outward) <= TOL and sp.source == "step:cone"
    assert 1.0 / sp.radii[0] == pytest.approx(math.cos(alpha) / (rho * 1e-3), rel=TOL)
    assert math.isinf(sp.radii[1])
    assert same_axis(sp.directions[0], np.cross([0, 0, 1], radial)) <= TOL
    assert_frame(sp)


def test_a_study_on_a_step_part_is_batched_its_moved_points_located_one_by_one():
    # the shipped plate with its clamp a clamp of 150 N (the measured forces dropped):
    # L1 and L4 scattered on their faces, crowns, moduli, the clamp force and the load
    from fixstiff.study import run as study_run

    text = (CAD / "plate_hole.yaml").read_text(encoding="utf-8")
    head, rest = text.split("preload:", 1)
    text = head + rest.split("\n", 1)[1]
    text = text.replace("{name: clamp, point:", "{name: clamp, role: clamp, force: 150 N, point:")
    text += (
        "study:\n  samples: 6\n  scatter: {tip_radius: 3 %, modulus: 3 %, force: 10 %}\n"
        "  fixels: {L1: {point: 0.2 mm}, L4: {point: 0.2 mm}}\n  loads: 15 %\n"
    )
    doc = parse_fixture(text, base_dir=CAD)
    job = study_run.make_job(doc.fixture, doc.study, doc.requirements)
    assert job.batch is not None, job.unbatched
    a = study_run.run_chunk(job, 0, 6)
    b = study_run.run_chunk(replace(job, batch=None), 0, 6)
    assert a.alone == 0 and a.errors == b.errors == ("",) * 6
    # the clamped state is solved to 1e-12 of the forces, by a batch or alone (sums in
    # another order): with this layout's soft mode (lambda ~ 1e-3) the smallest scaled
    # eigenvalue moves by ~1e-11, so it is compared to 1e-9 absolute (K~ is O(1))
    for m in job.measures:
        x, y = a.columns[m.name], b.columns[m.name]
        if m.kind == "float":
            atol = 1e-9 if m.name == "min_scaled_eigenvalue" else 0.0
            assert np.allclose(x, y, rtol=1e-9, atol=atol, equal_nan=True), m.name
        else:
            assert np.array_equal(x, y), m.name
