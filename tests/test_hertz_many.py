"""hertz_many against the scalar hertz_geometry, entry by entry.

The vectorised path takes the scalar code's operations on whole arrays (the batched
relative curvature, Newton's method for eq. (3) from Hamrock and Brewe's guess with the
same per-entry stopping rule, the AGM with elliptic_ke's stopping rule, beta and the
axes factor through libm's pow as the scalar's ``**``), so it agrees with it to the bit
(seen: every entry identical); the tests allow 1e-13 relative."""

import dataclasses

import numpy as np
import pytest

from fixstiff.errors import ContactError
from fixstiff.geometry.shapes import Ellipsoid
from fixstiff.geometry.surface import curvature_matrix, tangent_basis
from fixstiff.mechanics.hertz import (
    _LARGE_RATIO,
    _axes_factor,
    _newton_eccentricity,
    hertz_geometry,
    hertz_many,
    relative_curvature,
)
from fixstiff.tolerances import DEFAULT

TOL = 1e-13


def random_contacts(n, rng, ratio_range=(1.01, 40.0)):
    """Sphere tips of radius 2-30 mm against part curvatures giving relative-curvature
    ratios log-uniform in ``ratio_range``, in random tangent frames (convex and concave
    part directions alike)."""
    LA, LB, N = np.empty((n, 3, 3)), np.empty((n, 3, 3)), np.empty((n, 3))
    for i in range(n):
        frame, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        normal, tangents = frame[2], frame[:2]
        tip = rng.uniform(2e-3, 30e-3)
        ratio = np.exp(rng.uniform(*np.log(ratio_range)))
        k2 = rng.uniform(1.0, 3.0) / tip  # relative curvatures: k1 = k2 / ratio
        part = np.array([k2 / ratio, k2]) - 1.0 / tip
        with np.errstate(divide="ignore"):
            LB[i] = curvature_matrix(1.0 / part, tangents)
        LA[i] = curvature_matrix([tip, tip], tangent_basis(normal))
        N[i] = normal
    return LA, LB, N, rng.uniform(5e10, 2.2e11, n)


def assert_matches_scalar(LA, LB, N, E, h):
    checked = 0
    for i in np.flatnonzero(h.ok):
        g = hertz_geometry(LA[i], LB[i], N[i], E[i])
        for got, ref in [
            (h.m[i], g.m),
            (h.m1[i], g.m1),
            (h.beta[i], g.beta),
            (h.c[i], g.c),
            (h.axes_factor[i], _axes_factor(g.m, g.m1)),
            (h.r_e[i], g.r_e),
        ]:
            assert abs(got - ref) <= TOL * abs(ref)
        np.testing.assert_allclose(h.radii[i], g.radii, rtol=TOL, atol=0)
        for k in range(2):
            d, ref = h.directions[i, k], g.directions[k]
            assert min(np.max(np.abs(d - ref)), np.max(np.abs(d + ref))) <= TOL
        delta = 1e-6
        np.testing.assert_allclose(h.semi_axes(delta)[i], g.semi_axes(delta), rtol=TOL, atol=0)
        p0 = h.max_pressure(delta)[i]
        assert abs(p0 - g.max_pressure(delta)) <= TOL * g.max_pressure(delta)
        checked += 1
    return checked


def test_random_contacts_are_the_scalar_hertz_geometry():
    rng = np.random.default_rng(21)
    LA, LB, N, E = random_contacts(3000, rng)
    h = hertz_many(LA, LB, N, E)
    # ratios up to radius_ratio(0.05) ~ 1.04 are the bracket's (the series region)
    ratio = h.radii[..., 0] / h.radii[..., 1]
    assert h.ok.sum() > 2500
    assert np.all(ratio[h.ok] > 1.04)
    assert assert_matches_scalar(LA, LB, N, E, h) == h.ok.sum()


def test_ellipsoid_parts_with_sphere_tips():
    """Part curvatures from Ellipsoid.locate_many, as the study will call it."""
    rng = np.random.default_rng(22)
    part = Ellipsoid([0.08, 0.03, 0.012])
    u = rng.normal(size=(2000, 3))
    many = part.locate_many(part.semi_axes * u / np.linalg.norm(u, axis=1)[:, None])
    kappa = 1.0 / many.radii
    LB = np.einsum("...k,...ki,...kj->...ij", kappa, many.directions, many.directions)
    tip = rng.uniform(2e-3, 30e-3, 2000)
    LA = np.stack([curvature_matrix([t, t], tangent_basis(n)) for t, n in zip(tip, many.normal)])
    E = 1.1e11
    h = hertz_many(LA, LB, many.normal, E)
    assert h.ok.mean() > 0.5
    assert assert_matches_scalar(LA, LB, many.normal, np.full(2000, E), h) == h.ok.sum()


def test_ok_is_the_scalar_newton_branch():
    """ok exactly where the scalar eccentricity takes Newton's branch (or the circular
    case); elsewhere (series region, ratios of 50 and more) the numbers are NaN."""
    ratios = np.concatenate([[1.0], np.geomspace(1.0001, 49.9, 150), [50.0, 80.0, 1e3]])
    n = len(ratios)
    normal = np.array([0.3, -0.4, np.sqrt(0.75)])
    T = tangent_basis(normal)
    tip = 0.01
    LA = np.broadcast_to(curvature_matrix([tip, tip], T), (n, 3, 3))
    k2 = 2.0 / tip
    LB = np.stack([curvature_matrix(1.0 / (np.array([k2 / r, k2]) - 1.0 / tip), T) for r in ratios])
    h = hertz_many(LA, LB, normal, 2e11)
    for i in range(n):
        radii, _ = relative_curvature(LA[i], LB[i], normal)
        ratio = radii[0] / radii[1]
        newton = ratio < _LARGE_RATIO and (
            _newton_eccentricity(ratio, DEFAULT.eccentricity_xtol) is not None
        )
        assert h.ok[i] == (ratio - 1.0 <= 4 * np.finfo(float).eps or newton)
        if not h.ok[i]:
            assert np.isnan(h.m[i]) and np.isnan(h.c[i]) and np.all(np.isnan(h.radii[i]))
    assert h.ok[0] and h.m[0] == 0.0 and h.beta[0] == pytest.approx(1.0, abs=1e-15)  # beta(0) = 1
    assert not h.ok[-3:].any() and not h.ok[1]  # ratios >= 50; the series region
    assert assert_matches_scalar(LA, LB, np.broadcast_to(normal, (n, 3)), np.full(n, 2e11), h)


def test_not_positive_definite_is_not_ok():
    """Where relative_curvature raises (flat on flat, concave tighter than the tip) and
    inputs that are not finite: ok False."""
    N = np.array([0.0, 0.0, 1.0])
    T = tangent_basis(N)
    tip = curvature_matrix([0.01, 0.01], T)
    flat = np.zeros((3, 3))
    tight = curvature_matrix([-0.005, 0.02], T)  # concave 5 mm against a 10 mm tip
    good = curvature_matrix([0.05, 0.02], T)
    LA = np.stack([flat, tip, tip, tip])
    LB = np.stack([flat, tight, good, good])
    E = np.array([2e11, 2e11, 2e11, np.nan])
    h = hertz_many(LA, LB, N, E)
    np.testing.assert_array_equal(h.ok, [False, False, True, False])
    for i in range(2):
        with pytest.raises(ContactError):
            hertz_geometry(LA[i], LB[i], N, E[i])


def test_leading_dimensions_and_broadcasting():
    rng = np.random.default_rng(23)
    LA, LB, N, E = random_contacts(24, rng, (1.5, 30.0))
    flat = hertz_many(LA, LB, N, E)
    h = hertz_many(
        LA.reshape(2, 3, 4, 3, 3),
        LB.reshape(2, 3, 4, 3, 3),
        N.reshape(2, 3, 4, 3),
        E.reshape(2, 3, 4),
    )
    assert h.radii.shape == (2, 3, 4, 2) and h.directions.shape == (2, 3, 4, 2, 3)
    for name in ("m", "m1", "beta", "axes_factor", "r_e", "c", "E_star", "ok"):
        assert getattr(h, name).shape == (2, 3, 4)
        np.testing.assert_array_equal(getattr(h, name).reshape(-1), getattr(flat, name))
    assert h.semi_axes(np.full((2, 3, 4), 1e-6)).shape == (2, 3, 4, 2)
    assert h.max_pressure(1e-6).shape == (2, 3, 4)
    # one modulus for all; one contact; one tip and normal broadcast over parts
    b = hertz_many(LA, LB, N, 1e11)
    assert b.m.shape == (24,)
    assert b.c[5] == pytest.approx(hertz_geometry(LA[5], LB[5], N[5], 1e11).c, rel=TOL)
    one = hertz_many(LA[5], LB[5], N[5], E[5])
    assert one.m.shape == () and one.radii.shape == (2,) and one.m == flat.m[5]
    three = hertz_many(LA[5], np.stack([LB[5]] * 3), N[5], E[5])
    assert three.c.shape == (3,)
    np.testing.assert_array_equal(three.c, flat.c[5])


@pytest.mark.parametrize("field", ["L_A", "L_B", "N"])
def test_bad_shapes_are_refused(field):
    args = {"L_A": np.zeros((4, 3, 3)), "L_B": np.zeros((4, 3, 3)), "N": np.zeros((4, 3))}
    args[field] = np.zeros((4, 2))
    with pytest.raises(ContactError) as err:
        hertz_many(args["L_A"], args["L_B"], args["N"], 1e11)
    assert err.value.field == field


def test_geometry_of_an_entry_is_the_scalar_hertz_geometry_to_the_bit():
    """``HertzMany.geometry(j)`` carries the batch's r_e, c and axes factor instead of
    computing them on first use; on batches of a fixture's size (below SMALL_BATCH, the
    scalar iterations per entry) they are the scalar ``hertz_geometry``'s exactly, and
    so are its semi-axes and peak pressure."""
    rng = np.random.default_rng(23)
    checked = 0
    for _ in range(40):
        LA, LB, N, E = random_contacts(7, rng)
        h = hertz_many(LA, LB, N, E)
        for j in np.flatnonzero(h.ok):
            got, ref = h.geometry(int(j)), hertz_geometry(LA[j], LB[j], N[j], E[j])
            for name in ("m", "m1", "beta", "E_star", "r_e", "c", "axes_factor"):
                assert getattr(got, name) == getattr(ref, name), name
            assert np.array_equal(got.radii, ref.radii)
            delta = 1e-6
            assert np.array_equal(got.semi_axes(delta), ref.semi_axes(delta))
            assert got.max_pressure(delta) == ref.max_pressure(delta)
            checked += 1
    assert checked > 200


def test_contact_ellipses_are_the_per_contact_semi_axes_and_pressures():
    """``contact_ellipses`` of k contacts equals each HertzGeometry's semi_axes and
    max_pressure to the bit; a contact without overlap has pressure 0 (no 0/0 warning)."""
    import warnings

    from fixstiff.mechanics.hertz import contact_ellipses

    rng = np.random.default_rng(24)
    LA, LB, N, E = random_contacts(9, rng)
    geoms = tuple(hertz_geometry(LA[j], LB[j], N[j], E[j]) for j in range(9))
    delta = rng.uniform(1e-7, 3e-5, 9)
    delta[[0, 4]] = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ab, p0 = contact_ellipses(geoms, delta)
    for j, g in enumerate(geoms):
        if delta[j] > 0:
            assert np.array_equal(ab[j], g.semi_axes(delta[j]))
            assert p0[j] == float(g.max_pressure(delta[j]))
        else:
            assert p0[j] == 0.0


def test_given_tangent_bases_change_no_bit():
    """hertz_many(bases=...) (the contact set's shared bases) gives what it computes
    itself, bad entries (not finite, zero normal) included."""
    from fixstiff.geometry.surface import tangent_bases

    rng = np.random.default_rng(23)
    LA, LB, N, E = random_contacts(200, rng)
    N[3] = np.nan
    N[7] = 0.0
    with np.errstate(invalid="ignore"):
        T = tangent_bases(N)
    own, given = hertz_many(LA, LB, N, E), hertz_many(LA, LB, N, E, bases=T)
    assert not own.ok[3] and not own.ok[7]
    for f in dataclasses.fields(own):
        assert np.array_equal(getattr(own, f.name), getattr(given, f.name), equal_nan=True)


def test_overflowing_curvatures_are_not_ok_and_warn_nothing():
    """The relative curvature's eigenproblem is LAPACK's call without numpy.linalg's
    checks: curvatures whose products overflow give NaN there, and the entry goes to the
    scalar hertz_geometry (which raises for it), with no RuntimeWarning on the way."""
    rng = np.random.default_rng(24)
    LA, LB, N, E = random_contacts(5, rng)
    LA[2] *= 1e306
    h = hertz_many(LA, LB, N, E)
    assert not h.ok[2] and h.ok[[0, 1, 3, 4]].all()
    assert np.isnan(h.c[2]) and np.isnan(h.radii[2]).all()
    assert assert_matches_scalar(LA, LB, N, E, h) == 4
