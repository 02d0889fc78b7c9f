import math

import numpy as np
import pytest

from fixstiff.errors import FixtureFileError, GeometryError, UnitError
from fixstiff.geometry.shapes import (
    ArcPolygon,
    Box,
    Cylinder,
    Disk,
    Ellipse,
    Ellipsoid,
    Sphere,
)
from fixstiff.io.shape_spec import shape_from_spec

INF = math.inf


def assert_frame(sp):
    """Unit inward normal, orthonormal directions on the tangent plane, right-handed."""
    assert np.linalg.norm(sp.normal) == pytest.approx(1.0)
    d = sp.directions
    np.testing.assert_allclose(d @ d.T, np.eye(2), atol=1e-12)
    np.testing.assert_allclose(d @ sp.normal, 0.0, atol=1e-12)
    np.testing.assert_allclose(np.cross(d[0], d[1]), sp.normal, atol=1e-12)


# ------------------------------------------------------------------------------- sphere


def test_sphere():
    s = Sphere(0.01, center=[0.0, 0.0, 0.05])
    sp = s.locate([0.0, 0.0, 0.06], field="p")
    np.testing.assert_allclose(sp.point, [0, 0, 0.06])
    np.testing.assert_allclose(sp.normal, [0, 0, -1])
    np.testing.assert_allclose(sp.radii, [0.01, 0.01])
    assert sp.source == "shape:sphere" and sp.distance == pytest.approx(0.0)
    assert_frame(sp)
    assert s.characteristic_length == pytest.approx(0.01 * math.sqrt(3))
    assert not s.planar


def test_constructors_take_si_numbers_not_unit_strings():
    """Unit strings are the fixture file's business (fixstiff.io.shape_spec)."""
    with pytest.raises(GeometryError, match="number in metres") as err:
        Sphere("10 mm")
    assert err.value.field == "radius"
    with pytest.raises(GeometryError, match="3 numbers") as err:
        Box([0.1, 0.06])
    assert err.value.field == "size"


def test_sphere_refusals():
    s = Sphere(0.01)
    with pytest.raises(GeometryError) as err:
        s.locate([0.0, 0.0, 0.0123], field="fixels[1].point")
    e = err.value
    assert e.field == "fixels[1].point"
    assert "2.3 mm" in str(e)
    assert "within" in e.expected and "mm" in e.expected
    with pytest.raises(GeometryError):
        s.locate([0.0, 0.0, 0.0], field="p", max_distance=1.0)
    for bad in ([1.0, 2.0], "a", [1.0, math.nan, 0.0], ["1 mm", 0, 0]):
        with pytest.raises(GeometryError):
            s.locate(bad, field="p")


def test_max_distance_override():
    s = Sphere(0.01)
    sp = s.locate([0.0, 0.0, 0.0123], field="p", max_distance=0.003)
    assert sp.distance == pytest.approx(0.0023)
    np.testing.assert_allclose(sp.point, [0, 0, 0.01])


# ---------------------------------------------------------------------------- ellipsoid

A = np.array([0.04, 0.03, 0.02])


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_ellipsoid_axis_points(axis, sign):
    e = Ellipsoid(A)
    p = np.zeros(3)
    p[axis] = sign * A[axis]
    sp = e.locate(p, field="p")
    others = np.delete(A, axis)
    expected = np.sort(others**2 / A[axis])
    np.testing.assert_allclose(sp.radii, expected, rtol=1e-12)
    np.testing.assert_allclose(sp.normal, -sign * np.eye(3)[axis], atol=1e-15)
    # the smaller radius lies along the smaller of the other two semi-axes
    small_axis = np.delete(np.arange(3), axis)[np.argmin(others)]
    assert abs(sp.directions[0][small_axis]) == pytest.approx(1.0)
    assert_frame(sp)


def _brute_distance(a, p, n=400):
    u, v = np.meshgrid(np.linspace(0, math.pi, n), np.linspace(0, 2 * math.pi, 2 * n))
    pts = np.stack(
        [a[0] * np.sin(u) * np.cos(v), a[1] * np.sin(u) * np.sin(v), a[2] * np.cos(u)], axis=-1
    ).reshape(-1, 3)
    return np.min(np.linalg.norm(pts - p, axis=1))


def test_ellipsoid_closest_point_is_exact():
    rng = np.random.default_rng(1)
    e = Ellipsoid(A)
    for scale in (0.3, 0.9, 1.0, 1.2, 3.0):
        for _ in range(10):
            p = rng.normal(size=3)
            p = scale * A * p / np.linalg.norm(p)
            sp = e.locate(p, field="p", max_distance=1.0)
            q = sp.point
            assert np.sum((q / A) ** 2) == pytest.approx(1.0, abs=1e-12)
            # p - q is along the normal (the closest-point condition)
            r = p - q
            assert np.linalg.norm(np.cross(r, sp.normal)) <= 1e-12 + 1e-9 * np.linalg.norm(r)
            assert sp.distance <= _brute_distance(A, p) + 1e-9
            assert_frame(sp)


def test_ellipsoid_degenerate_points():
    e = Ellipsoid(A)
    # interior point in the plane z = 0 near the centre: the closest point is off-plane
    sp = e.locate([0.001, 0.001, 0.0], field="p", max_distance=1.0)
    assert abs(sp.point[2]) > 0.019
    assert sp.distance <= _brute_distance(A, np.array([0.001, 0.001, 0.0])) + 1e-9
    # a point on a coordinate plane outside the ellipsoid
    p = np.array([0.0, 0.05, 0.01])
    sp = e.locate(p, field="p", max_distance=1.0)
    assert sp.point[0] == 0.0
    assert sp.distance <= _brute_distance(A, p) + 1e-9


def test_ellipsoid_curvatures_general_point():
    """Gaussian and mean curvature against the closed forms for an ellipsoid."""
    e = Ellipsoid(A)
    a, b, c = A
    for u, v in [(0.3, 0.4), (1.1, 2.0), (2.5, 4.0)]:
        q = np.array(
            [a * math.sin(u) * math.cos(v), b * math.sin(u) * math.sin(v), c * math.cos(u)]
        )
        sp = e.locate(q, field="p")
        h = math.sqrt(np.sum(q**2 / A**4))
        K = 1.0 / (a * b * c * h) ** 2 / h**2
        H = (a**2 + b**2 + c**2 - np.sum(q**2)) / (2 * (a * b * c) ** 2 * h**3)
        k = 1.0 / sp.radii
        assert k[0] * k[1] == pytest.approx(K, rel=1e-9)
        assert 0.5 * (k[0] + k[1]) == pytest.approx(H, rel=1e-9)
        assert np.all(sp.radii > 0)  # convex
        # the curvature matrix reproduces the normal's derivative along the directions
        L = sp.curvature_matrix
        for d, r in zip(sp.directions, sp.radii, strict=True):
            np.testing.assert_allclose(L @ d, d / r, rtol=1e-9, atol=1e-9)


def test_sphere_as_ellipsoid():
    sp = Ellipsoid([0.01, 0.01, 0.01]).locate([0.0, 0.01, 0.0], field="p")
    np.testing.assert_allclose(sp.radii, [0.01, 0.01])


# ---------------------------------------------------------------------------------- box


def test_box_faces():
    b = Box([0.1, 0.06, 0.04], center=[0.0, 0.0, 0.02])
    sp = b.locate([0.05, 0.01, 0.03], field="p")
    np.testing.assert_allclose(sp.normal, [-1, 0, 0])
    assert np.all(np.isinf(sp.radii))
    assert_frame(sp)
    sp = b.locate([0.0, 0.0, 0.04], field="p")
    np.testing.assert_allclose(sp.normal, [0, 0, -1])
    sp = b.locate([0.01, 0.0, 0.0], field="p")  # bottom face, z = 0
    np.testing.assert_allclose(sp.normal, [0, 0, 1])
    # slightly inside and outside project onto the face
    sp = b.locate([0.0, -0.03 + 1e-5, 0.02], field="p")
    np.testing.assert_allclose(sp.point, [0, -0.03, 0.02])
    np.testing.assert_allclose(sp.normal, [0, 1, 0])
    assert sp.distance == pytest.approx(1e-5)
    assert b.characteristic_length == pytest.approx(0.5 * math.sqrt(0.1**2 + 0.06**2 + 0.04**2))


def test_box_edges_and_corners_refused():
    b = Box([0.1, 0.06, 0.04])
    with pytest.raises(GeometryError) as err:
        b.locate([0.05, 0.03, 0.0], field="fixels[0].point")
    assert "edge between faces +x and +y" in str(err.value)
    with pytest.raises(GeometryError) as err:
        b.locate([-0.05, 0.03, -0.02], field="p")
    assert "corner" in str(err.value) and "-x" in str(err.value) and "-z" in str(err.value)
    # close to, but clear of, the edge margin
    lc = b.characteristic_length
    b.locate([0.05, 0.03 - 2e-3 * lc, 0.0], field="p")


def test_box_samples_are_corners():
    b = Box([0.1, 0.06, 0.04], center=[1.0, 0.0, 0.0])
    s = b.sample_points()
    assert s.shape == (8, 3)
    np.testing.assert_allclose(np.sort(np.unique(s[:, 0])), [0.95, 1.05])


# ----------------------------------------------------------------------------- cylinder


def test_cylinder():
    c = Cylinder(0.02, 0.05)
    sp = c.locate([0.0, 0.02, 0.01], field="p")
    np.testing.assert_allclose(sp.normal, [0, -1, 0], atol=1e-15)
    np.testing.assert_allclose(sp.radii, [0.02, INF])
    np.testing.assert_allclose(np.abs(sp.directions), [[1, 0, 0], [0, 0, 1]], atol=1e-15)
    assert_frame(sp)
    sp = c.locate([0.005, 0.0, 0.025], field="p")
    np.testing.assert_allclose(sp.normal, [0, 0, -1])
    assert np.all(np.isinf(sp.radii))
    assert_frame(sp)
    sp = c.locate([0.005, 0.0, -0.025], field="p")
    np.testing.assert_allclose(sp.normal, [0, 0, 1])
    assert_frame(sp)
    assert c.characteristic_length == pytest.approx(math.sqrt(2 * 0.02**2 + 0.025**2))


def test_cylinder_refusals():
    c = Cylinder(0.02, 0.05)
    with pytest.raises(GeometryError) as err:
        c.locate([0.02, 0.0, 0.025], field="p")
    assert "rim between the side and the +z cap" in str(err.value)
    with pytest.raises(GeometryError):
        c.locate([0.0, 0.0, 0.0], field="p", max_distance=1.0)
    s = c.sample_points()
    assert np.allclose(np.hypot(s[:, 0], s[:, 1]), 0.02)
    assert np.allclose(np.abs(s[:, 2]), 0.025)


# ------------------------------------------------------------------------ planar shapes


def test_disk():
    d = Disk(0.03, center=[0.01, 0.0])
    sp = d.locate([0.04, 0.0, 0.005], field="p")  # z is ignored: a slab
    np.testing.assert_allclose(sp.point, [0.04, 0, 0])
    np.testing.assert_allclose(sp.normal, [-1, 0, 0])
    np.testing.assert_allclose(sp.radii, [0.03, INF])
    np.testing.assert_allclose(sp.directions[1], [0, 0, 1])
    assert_frame(sp)
    assert d.planar
    sp2 = d.locate([0.04, 0.0], field="p")
    np.testing.assert_allclose(sp2.point, sp.point)
    assert d.characteristic_length == pytest.approx(0.03 * math.sqrt(2))
    assert np.all(d.sample_points()[:, 2] == 0.0)


def test_ellipse():
    a, b = 0.05, 0.02
    e = Ellipse([a, b])
    sp = e.locate([a, 0.0, 0.0], field="p")
    np.testing.assert_allclose(sp.radii, [b**2 / a, INF])
    np.testing.assert_allclose(sp.normal, [-1, 0, 0])
    sp = e.locate([0.0, -b], field="p")
    np.testing.assert_allclose(sp.radii, [a**2 / b, INF])
    np.testing.assert_allclose(sp.normal, [0, 1, 0])
    # general point: radius of curvature (a^2 sin^2 t + b^2 cos^2 t)^1.5 / (a b)
    t = 0.7
    sp = e.locate([a * math.cos(t), b * math.sin(t)], field="p")
    r = (a**2 * math.sin(t) ** 2 + b**2 * math.cos(t) ** 2) ** 1.5 / (a * b)
    assert sp.radii[0] == pytest.approx(r, rel=1e-12)
    assert_frame(sp)
    # off-surface projection is exact
    p = np.array([0.03, 0.03])
    sp = e.locate(p, field="p", max_distance=1.0)
    tt = np.linspace(0, 2 * math.pi, 200001)
    brute = np.min(np.hypot(a * np.cos(tt) - p[0], b * np.sin(tt) - p[1]))
    assert sp.distance == pytest.approx(brute, abs=1e-9)


def example5(l_c=1.0):
    ang = np.radians([90.0, 210.0, 330.0])
    verts = l_c * np.column_stack([np.cos(ang), np.sin(ang)])
    return ArcPolygon(verts, [-3.0 * l_c] * 3)


@pytest.mark.parametrize("l_c", [1.0, 0.05])
def test_example5_curved_triangle(l_c):
    """Example 5: contacts at the arc midpoints are rho = 0.3723 l_c from the centre."""
    tri = example5(l_c)
    rho_exact = 0.5 * (math.sqrt(4 * 9 * l_c**2 - 3 * l_c**2) - 6 * l_c + l_c)
    for k in range(3):
        direction = np.array(
            [math.cos(math.radians(150 + 120 * k)), math.sin(math.radians(150 + 120 * k))]
        )
        sp = tri.locate(0.5 * l_c * direction, field="p", max_distance=l_c)  # chord midpoint
        assert np.linalg.norm(sp.point) == pytest.approx(rho_exact, rel=1e-12)
        assert np.linalg.norm(sp.point) / l_c == pytest.approx(0.3723, abs=5e-5)
        # inward normal points at the centre; concave in-plane, flat across the slab
        np.testing.assert_allclose(sp.normal[:2], -direction, atol=1e-12)
        np.testing.assert_allclose(sp.radii, [-3 * l_c, INF])
        assert_frame(sp)
        sp = tri.locate(rho_exact * direction, field="p")
        assert sp.distance == pytest.approx(0.0, abs=1e-12 * l_c)


def test_example5_vertices_refused_and_sampled():
    tri = example5()
    with pytest.raises(GeometryError) as err:
        tri.locate([0.0, 1.0], field="fixels[2].point")
    assert "vertex 0" in str(err.value)
    s = tri.sample_points()
    assert np.all(s[:, 2] == 0.0)
    # the vertices are the farthest points from the centre
    assert np.max(np.linalg.norm(s, axis=1)) == pytest.approx(1.0)


def test_polygon_straight_and_orientation():
    sq = [[0, 0], [0.02, 0], [0.02, 0.02], [0, 0.02]]
    for verts in (sq, sq[::-1]):
        p = ArcPolygon(verts)
        sp = p.locate([0.01, 0.0], field="p")
        np.testing.assert_allclose(sp.normal, [0, 1, 0], atol=1e-15)
        np.testing.assert_allclose(sp.radii, [INF, INF])
        assert_frame(sp)
        with pytest.raises(GeometryError):
            p.locate([0.02, 0.02], field="p")
    assert ArcPolygon(sq).characteristic_length == pytest.approx(0.01 * math.sqrt(2))


def test_polygon_convex_arc():
    # a stadium: two straight edges and two semicircular ends of radius 0.01
    verts = [[-0.02, -0.01], [0.02, -0.01], [0.02, 0.01], [-0.02, 0.01]]
    st = ArcPolygon(verts, [INF, 0.01, INF, 0.01])
    sp = st.locate([0.03, 0.0], field="p")
    np.testing.assert_allclose(sp.point, [0.03, 0, 0], atol=1e-15)
    np.testing.assert_allclose(sp.normal, [-1, 0, 0], atol=1e-15)
    np.testing.assert_allclose(sp.radii, [0.01, INF])
    sp = st.locate([0.02 + 0.01 * math.cos(1.0), 0.01 * math.sin(1.0)], field="p")
    np.testing.assert_allclose(sp.normal[:2], [-math.cos(1.0), -math.sin(1.0)], atol=1e-12)
    assert np.max(st.sample_points()[:, 0]) == pytest.approx(0.03, rel=1e-5)
    assert st.characteristic_length == pytest.approx(0.5 * math.hypot(0.06, 0.02), rel=1e-6)


def test_polygon_bad_radius():
    with pytest.raises(GeometryError) as err:
        ArcPolygon([[0, 0], [0.02, 0], [0, 0.02]], [0.005, INF, INF])
    assert err.value.field == "edge_radii[0]"


# ------------------------------------------------------------------------------ factory


@pytest.mark.parametrize(
    "spec, planar, cls",
    [
        ({"type": "sphere", "radius": "10 mm"}, False, Sphere),
        ({"type": "ellipsoid", "semi_axes": ["40 mm", "30 mm", "20 mm"]}, False, Ellipsoid),
        (
            {"type": "box", "size": [0.1, 0.06, 0.04], "center": ["0 mm", "0 mm", "20 mm"]},
            False,
            Box,
        ),
        ({"type": "cylinder", "radius": "20 mm", "height": "50 mm"}, False, Cylinder),
        ({"type": "disk", "radius": "30 mm"}, True, Disk),
        ({"type": "ellipse", "semi_axes": ["50 mm", "20 mm"]}, True, Ellipse),
        (
            {
                "type": "arc_polygon",
                "vertices": [["0 mm", "0 mm"], ["20 mm", 0], [0, "20 mm"]],
                "edge_radii": ["inf", "-50 mm", ".inf"],
            },
            True,
            ArcPolygon,
        ),
        ({"type": "Arc-Polygon", "vertices": [[0, 0], [0.02, 0], [0, 0.02]]}, True, ArcPolygon),
    ],
)
def test_shape_from_spec(spec, planar, cls):
    s = shape_from_spec(spec, planar=planar)
    assert isinstance(s, cls)
    assert s.planar == planar
    assert repr(s).startswith(cls.__name__)


def test_shape_from_spec_values():
    s = shape_from_spec(
        {"type": "ellipsoid", "semi_axes": ["40 mm", "30 mm", "20 mm"]}, planar=False
    )
    np.testing.assert_allclose(s.semi_axes, A)
    b = shape_from_spec(
        {"type": "box", "size": [0.1, 0.06, 0.04], "center": ["0 mm", "0 mm", "20 mm"]},
        planar=False,
    )
    np.testing.assert_allclose(b.center, [0, 0, 0.02])


@pytest.mark.parametrize(
    "spec, planar, exc, field, words",
    [
        (
            {"type": "elipsoid", "semi_axes": [1, 1, 1]},
            False,
            FixtureFileError,
            "part.shape.type",
            "ellipsoid",
        ),
        ({"type": "sphere", "raduis": 1}, False, FixtureFileError, "part.shape.raduis", "radius"),
        ({"type": "sphere"}, False, FixtureFileError, "part.shape", "radius"),
        ({"radius": 1}, False, FixtureFileError, "part.shape", "type"),
        ("sphere", False, FixtureFileError, "part.shape", "mapping"),
        ({"type": "disk", "radius": 1}, False, FixtureFileError, "part.shape.type", "planar"),
        ({"type": "box", "size": [1, 1, 1]}, True, FixtureFileError, "part.shape.type", "3-D"),
        (
            {"type": "sphere", "radius": "-1 mm"},
            False,
            GeometryError,
            "part.shape.radius",
            "positive",
        ),
        ({"type": "box", "size": [1, "2 kg", 1]}, False, UnitError, "part.shape.size[1]", "mass"),
        ({"type": "ellipsoid", "semi_axes": [1, 1]}, False, UnitError, "part.shape.semi_axes", "3"),
        (
            {
                "type": "arc_polygon",
                "vertices": [[0, 0], [1, 0], [0, 1]],
                "edge_radii": [0.1, 1, 1],
            },
            True,
            GeometryError,
            "part.shape.edge_radii[0]",
            "chord",
        ),
        (
            {"type": "arc_polygon", "vertices": [[0, 0], [1, 0], [0, "1 N"]]},
            True,
            UnitError,
            "part.shape.vertices[2][1]",
            "force",
        ),
    ],
)
def test_shape_from_spec_errors(spec, planar, exc, field, words):
    with pytest.raises(exc) as err:
        shape_from_spec(spec, planar=planar)
    assert err.value.field == field
    assert words in str(err.value)


@pytest.mark.parametrize(
    "shape",
    [
        example5(0.05),
        ArcPolygon(
            [[-0.02, -0.01], [0.02, -0.01], [0.02, 0.01], [-0.02, 0.01]], [INF, 0.01, INF, 0.01]
        ),
        Ellipsoid(A, center=[0.01, 0.0, 0.0]),
        Ellipse([0.05, 0.02], center=[0.0, 0.01]),
        Cylinder(0.02, 0.05),
        Sphere(0.01),
        Disk(0.03),
    ],
)
def test_sample_points_lie_on_the_surface(shape):
    s = shape.sample_points()
    assert s.ndim == 2 and s.shape[1] == 3
    margin = 1e-2 * shape.characteristic_length
    checked = 0
    for p in s[:: max(1, len(s) // 200)]:
        try:
            sp = shape.locate(p, field="p", edge_margin=0.0)
        except GeometryError as err:  # polygon vertices and cylinder rims
            assert "vertex" in str(err) or "rim" in str(err)
            continue
        assert sp.distance <= 1e-12 + 1e-9 * margin
        checked += 1
    assert checked > 0


def test_ellipsoid_newton_root_is_the_bisection_root():
    """The locator's Newton root of Eberly's G(s) against the bisection to adjacent floats
    (docs/equations.md "Closest point on an ellipsoid"): the closest points agree to 4 eps
    of their size (seen 3.7e-16) outside, on and inside the surface, near-degenerate
    interior points included (where the root is ill-conditioned and the polish to G's sign
    change keeps them together)."""
    from fixstiff.geometry.shapes import _bisect_root, _newton_root

    rng = np.random.default_rng(5)
    scales = [0.5, 1.0, 1.0001, 1 - 1e-9, 1 + 1e-7, 2.0, 100.0, 0.01]
    n = 0
    for _ in range(4000):
        e = np.sort(rng.uniform(0.01, 1, 3) * rng.choice([1.0, 1e-3, 1e3]))[::-1]
        y = np.abs(rng.normal(size=3)) * e * rng.choice(scales)
        z = y / e
        g = float(np.sum(z * z)) - 1.0
        if g == 0.0 or y[-1] <= 0.0:
            continue
        r = (e / e[-1]) ** 2
        x_newton = r * y / (_newton_root(r, z, g) + r)
        x_bisect = r * y / (_bisect_root(r, z, g) + r)
        assert np.max(np.abs(x_newton - x_bisect)) <= 4 * np.finfo(float).eps * np.max(x_bisect)
        n += 1
    assert n > 3000
