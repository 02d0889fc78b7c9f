"""Shape.locate_many against the scalar Shape.locate, entry by entry.

The vectorised sphere and ellipsoid take the scalar code's operations on whole arrays
(docs/equations.md "Closest point on an ellipsoid", "Vectorised contact geometry"), so
they agree with it to the bit (seen: every entry identical); the tests allow 1e-14
relative (of the shape's size for points and distances, of 1 for unit vectors, of the
radius for radii) and directions up to their sign."""

import math

import numpy as np
import pytest

from fixstiff.errors import GeometryError
from fixstiff.geometry.shapes import (
    ArcPolygon,
    Box,
    Cylinder,
    Disk,
    Ellipse,
    Ellipsoid,
    Sphere,
    _bisect_root,
    _newton_root,
)

TOL = 1e-14


def near_surface(shape, n, rng, band=3e-3):
    """n points within ``band`` [m] of the surface, inside and outside."""
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    axes = np.full(3, shape.radius) if isinstance(shape, Sphere) else shape.semi_axes
    return shape.center + axes * u + rng.uniform(-band, band, (n, 3))


def assert_matches_scalar(shape, P, many):
    """Every ok entry of ``many`` against ``shape.locate(p, max_distance=inf)``."""
    size = shape.characteristic_length
    checked = 0
    for i in np.flatnonzero(many.ok):
        sp = shape.locate(P[i], max_distance=math.inf, edge_margin=-math.inf)
        assert np.max(np.abs(many.point[i] - sp.point)) <= TOL * size
        assert np.max(np.abs(many.normal[i] - sp.normal)) <= TOL
        finite = np.isfinite(sp.radii)
        assert np.array_equal(np.isfinite(many.radii[i]), finite)
        r, ref = many.radii[i][finite], sp.radii[finite]
        assert np.all(np.abs(r - ref) <= TOL * np.abs(ref))
        assert np.array_equal(many.radii[i][~finite], sp.radii[~finite])
        for k in range(2):
            d, ref = many.directions[i, k], sp.directions[k]
            assert min(np.max(np.abs(d - ref)), np.max(np.abs(d + ref))) <= TOL
        assert abs(many.distance[i] - sp.distance) <= TOL * size
        checked += 1
    return checked


SEMI_AXES = [
    [0.03, 0.02, 0.01],  # general
    [0.01, 0.05, 0.03],  # unsorted
    [0.02, 0.02 * (1 + 1e-6), 0.02 * (1 - 1e-6)],  # near-spherical: close principal curvatures
    [0.1, 0.005, 0.004],  # strongly elongated
    [0.002, 0.04, 0.04],  # oblate, two equal axes
]


@pytest.mark.parametrize("semi_axes", SEMI_AXES)
def test_ellipsoid_many_is_the_scalar_locate(semi_axes):
    rng = np.random.default_rng(11)
    shape = Ellipsoid(semi_axes, center=[0.004, -0.01, 0.02])
    band = min(3e-3, 0.5 * min(semi_axes))  # 3 mm or half the smallest axis, in and out
    P = near_surface(shape, 3000, rng, band)
    many = shape.locate_many(P)
    assert many.ok.all()  # generic points: no zero coordinate
    assert assert_matches_scalar(shape, P, many) == len(P)


def test_ellipsoid_many_with_equal_axes_leaves_bisected_roots_to_the_scalar():
    """A sphere given as an ellipsoid: Newton's iterate lands beyond the bracket's right
    end (which is then the root itself) for many points; the scalar bisects there, and
    locate_many says not ok.  The scalar's root there is the bisection's."""
    rng = np.random.default_rng(12)
    shape = Ellipsoid([0.02, 0.02, 0.02])
    P = near_surface(shape, 1000, rng)
    many = shape.locate_many(P)
    assert 0.3 < many.ok.mean() < 1.0
    assert assert_matches_scalar(shape, P, many) == many.ok.sum()
    r = np.ones(3)
    for p in P[~many.ok]:
        z = np.abs(p) / 0.02  # the axes are equal: Eberly's order is the given one
        g = float(np.sum(z * z)) - 1.0
        assert _newton_root(r, z, g) == _bisect_root(r, z, g)
    assert np.all(np.isnan(many.point[~many.ok]))


def test_sphere_many_is_the_scalar_locate():
    rng = np.random.default_rng(13)
    shape = Sphere(0.01, center=[0.01, 0.02, -0.03])
    P = near_surface(shape, 3000, rng)
    many = shape.locate_many(P)
    assert many.ok.all()
    assert assert_matches_scalar(shape, P, many) == len(P)
    np.testing.assert_array_equal(many.radii, 0.01)


def test_degenerate_points_are_not_ok():
    """The centre of a sphere (no unique closest point), ellipsoid points with a zero
    coordinate (Eberly's reduction to lower dimension) and points that are not finite:
    ok False, numbers NaN; the scalar raises or handles them by its special branches."""
    sphere = Sphere(0.01, center=[0.0, 0.0, 0.05])
    many = sphere.locate_many([[0.0, 0.0, 0.05], [0.0, 0.0, 0.06], [np.nan, 0, 0]])
    np.testing.assert_array_equal(many.ok, [False, True, False])
    assert np.all(np.isnan(many.point[[0, 2]])) and np.all(np.isnan(many.directions[0]))
    with pytest.raises(GeometryError, match="centre"):
        sphere.locate([0.0, 0.0, 0.05])

    ell = Ellipsoid([0.03, 0.02, 0.01])
    pts = np.array(
        [
            [0.0, 0.0, 0.0],  # centre
            [0.001, 0.002, 0.0],  # inside near the centre, in the plane z = 0
            [0.031, 0.0, 0.0],  # on an axis
            [0.0, 0.015, 0.008],  # on the plane x = 0
            [0.02, 0.01, 0.005],  # generic
            [np.inf, 0.01, 0.005],
        ]
    )
    many = ell.locate_many(pts)
    np.testing.assert_array_equal(many.ok, [False, False, False, False, True, False])
    assert np.all(np.isnan(many.radii[~many.ok]))
    for p in pts[:4]:  # the scalar handles them
        ell.locate(p, max_distance=math.inf)


def test_leading_dimensions():
    rng = np.random.default_rng(14)
    for shape in [Ellipsoid([0.03, 0.02, 0.01]), Sphere(0.02), Box([0.1, 0.06, 0.04])]:
        P = near_surface(shape, 24, rng) if not isinstance(shape, Box) else rng.normal(size=(24, 3))
        flat = shape.locate_many(P)
        many = shape.locate_many(P.reshape(2, 4, 3, 3))
        assert many.point.shape == (2, 4, 3, 3) and many.normal.shape == (2, 4, 3, 3)
        assert many.radii.shape == (2, 4, 3, 2) and many.directions.shape == (2, 4, 3, 2, 3)
        assert many.distance.shape == (2, 4, 3) and many.ok.shape == (2, 4, 3)
        np.testing.assert_array_equal(many.point.reshape(-1, 3), flat.point)
        np.testing.assert_array_equal(many.directions.reshape(-1, 2, 3), flat.directions)
        one = shape.locate_many(P[0])
        assert one.point.shape == (3,) and one.ok.shape == ()
        np.testing.assert_array_equal(one.point, flat.point[0])


@pytest.mark.parametrize(
    "shape",
    [
        Box([0.1, 0.06, 0.04], center=[0.01, 0, 0]),
        Cylinder(0.02, 0.05),
        Disk(0.03),
        Ellipse([0.04, 0.02]),
        ArcPolygon(
            [[0, 0], [0.05, 0], [0.05, 0.04], [0, 0.04]],
            edge_radii=[math.inf, 0.03, math.inf, -0.05],
        ),
    ],
)
def test_other_shapes_loop_over_the_scalar_projection(shape):
    """Every shape supports the API (the scalar projection per point), without the
    distance limit and the edge check: far points and points at edges are answered."""
    rng = np.random.default_rng(15)
    P = rng.uniform(-0.06, 0.06, (200, 3))
    P[0] = [0.06, 0.03, 0.02]  # a box corner region, far from most surfaces
    many = shape.locate_many(P)
    assert many.ok.all()
    for i in range(len(P)):
        q, normal, radii, dirs = shape._closest(shape._local(P[i], "p"), "p")
        np.testing.assert_array_equal(many.point[i], q + shape.center)
        np.testing.assert_array_equal(many.normal[i], normal)
        np.testing.assert_array_equal(many.radii[i], radii)
        np.testing.assert_array_equal(many.directions[i], dirs)
        assert many.distance[i] == pytest.approx(np.linalg.norm(shape._local(P[i], "p") - q), abs=0)
    smooth = [i for i in range(len(P)) if _locatable(shape, P[i])]
    assert assert_matches_scalar(shape, P[smooth], _take(many, smooth)) == len(smooth) > 0


def _locatable(shape, p):
    try:
        shape.locate(p, max_distance=math.inf)
    except GeometryError:
        return False
    return True


def _take(many, idx):
    from fixstiff.geometry.surface import ManyPoints

    return ManyPoints(**{k: getattr(many, k)[idx] for k in many.__dataclass_fields__})


def test_cylinder_axis_is_not_ok():
    cyl = Cylinder(0.02, 0.2)
    many = cyl.locate_many([[0.0, 0.0, 0.01], [0.019, 0.0, 0.0]])
    np.testing.assert_array_equal(many.ok, [False, True])
    assert np.all(np.isnan(many.point[0]))


@pytest.mark.parametrize("bad", ["points", [[0.0, 1.0]], np.zeros((4, 2)), [["a", 1, 2]]])
def test_bad_points_are_refused(bad):
    for shape in (Sphere(0.01), Ellipsoid([0.03, 0.02, 0.01]), Box([0.1, 0.1, 0.1])):
        with pytest.raises(GeometryError, match="points") as err:
            shape.locate_many(bad)
        assert err.value.field == "points"


def test_polish_many_is_the_scalar_walk_to_the_bit():
    """``_polish_many`` (G on a grid of floats around each iterate) returns what the
    scalar ``_polish`` walk returns, exactly: iterates at the root and up to 24 ulps off
    it either side (walks of every length, and none finding a sign change within 16),
    positive and negative s, iterates below the grid's threshold (the scalar per entry)
    and s = 0."""
    from fixstiff.geometry.shapes import _POLISH_GRID_MIN, _polish, _polish_many

    rng = np.random.default_rng(21)
    r = np.array([9.0, 4.0, 1.0])
    z = np.abs(rng.normal(size=(400, 3))) * rng.uniform(0.5, 1.5, (400, 1))
    g = np.sum(z * z, axis=1) - 1.0
    s = np.array([_newton_root(r, zi, gi) for zi, gi in zip(z, g.tolist())])
    off = rng.integers(-24, 25, size=s.size)
    s = np.array([float(np.nextafter(x, np.inf * np.sign(k))) if k else x for x, k in zip(s, off)])
    for _ in range(3):  # move some further: nextafter steps of several ulps
        k = off != 0
        s[k] = np.nextafter(s[k], np.inf * np.sign(off[k]))
    s[:5] = [0.0, _POLISH_GRID_MIN / 2, -_POLISH_GRID_MIN / 3, 1e-12, -1e-12]
    n = r * z
    got = _polish_many(n, r, s)
    want = np.array(
        [_polish(tuple(zip(ni.tolist(), r.tolist())), float(si)) for ni, si in zip(n, s)]
    )
    assert np.array_equal(got.view(np.int64), want.view(np.int64))
    assert (s > 0).any() and (s < 0).any()
    assert np.sum(got != s) > 100  # walks that moved the iterate


@pytest.mark.parametrize("semi_axes", SEMI_AXES)
def test_ellipsoid_small_batch_is_the_scalar_locate_to_the_bit(semi_axes):
    """Below SMALL_BATCH the roots are Newton per point and one array polish: every
    number equals the scalar ``locate``'s exactly."""
    rng = np.random.default_rng(22)
    shape = Ellipsoid(semi_axes, center=[0.004, -0.01, 0.02])
    band = min(3e-3, 0.5 * min(semi_axes))
    for _ in range(30):
        P = near_surface(shape, 7, rng, band)
        many = shape.locate_many(P)
        assert many.ok.all()
        for i in np.flatnonzero(many.ok):
            sp = shape.locate(P[i], max_distance=math.inf, edge_margin=-math.inf)
            assert np.array_equal(many.point[i], sp.point)
            assert np.array_equal(many.normal[i], sp.normal)
            assert np.array_equal(many.radii[i], sp.radii)
            assert np.array_equal(many.directions[i], sp.directions)
            assert many.distance[i] == sp.distance


def test_bracket_upper_ends_are_the_scalar_robust_lengths_to_the_bit():
    """The small batch's bracket ends, computed for all points at once, are each point's
    ``_robust_length(n) - 1`` (0 inside), as the scalar Newton iterate takes them."""
    from fixstiff.geometry.shapes import _robust_length, _upper_ends

    rng = np.random.default_rng(31)
    n = rng.normal(size=(4000, 3)) * np.exp(rng.uniform(-30, 30, size=(4000, 1)))
    n[:5] = 0.0
    g = rng.uniform(-1, 1, 4000)
    ref = [0.0 if gi < 0.0 else _robust_length(ni) - 1.0 for ni, gi in zip(n, g)]
    assert np.array_equal(_upper_ends(n, g), ref)
