"""contacts.build / locate with the bulk locator and hertz_many (issue 18): the same
ContactSet, analysis and errors to the bit as the per-fixel scalar path they replace
(`locate` per point, `hertz_geometry` per contact), which the tests force by switching
the bulk paths off."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fixstiff import load_fixture, numerics
from fixstiff.analysis import analyze
from fixstiff.cli import example_path
from fixstiff.errors import FixstiffError, GeometryError
from fixstiff.geometry import contacts, shapes
from fixstiff.mechanics import hertz
from fixstiff.mechanics.materials import get_material
from fixstiff.model import Tip

HOUSING = load_fixture(example_path("housing_7fixel")).fixture


@pytest.fixture
def scalar(monkeypatch):
    """Switch the bulk paths off: every fixel located and solved alone, as before."""

    def off(monkeypatch=monkeypatch):
        monkeypatch.setattr(contacts, "_locate_many", lambda fixture: None)
        monkeypatch.setattr(contacts, "_hertz_many", lambda *a: {})

    return off


def _variant(rng, shape, k: int):
    """A Hertz fixture of k sphere tips of random radii and materials near the surface of
    ``shape`` (points up to 0.05 % of its size off it, inside and out)."""
    d = rng.normal(size=(k, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    if isinstance(shape, shapes.Sphere):
        on = shape.center + shape.radius * d
    else:
        on = shape.center + shape.semi_axes * d
    pts = on + 3e-4 * shape.characteristic_length * rng.uniform(-1, 1, size=(k, 3))
    base = HOUSING.fixels[0]
    metals = ["steel-4140", "aluminium-6061"]
    fixels = tuple(
        dataclasses.replace(
            base,
            name=f"F{i}",
            point=pts[i],
            tip=Tip(radius=float(rng.uniform(2e-3, 40e-3))),
            material=get_material(metals[int(rng.integers(2))], field="material"),
        )
        for i in range(k)
    )
    part = dataclasses.replace(HOUSING.part, shape=shape)
    return dataclasses.replace(HOUSING, part=part, fixels=fixels, loads=())


def _same(a, b) -> None:
    for f in dataclasses.fields(contacts.ContactSet):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "surface":
            for s, t in zip(x, y):
                for g in dataclasses.fields(s):
                    u, v = getattr(s, g.name), getattr(t, g.name)
                    if isinstance(u, np.ndarray):
                        assert np.array_equal(u, v), g.name
                    else:
                        assert u == v, g.name
        elif f.name == "hertz":
            for s, t in zip(x, y):
                assert np.array_equal(s.radii, t.radii)
                assert np.array_equal(s.directions, t.directions)
                assert (s.m, s.m1, s.beta, s.E_star, s.c, s.axes_factor) == (
                    t.m,
                    t.m1,
                    t.beta,
                    t.E_star,
                    t.c,
                    t.axes_factor,
                )
        elif f.name == "law":
            assert np.array_equal(x.c, y.c) and np.array_equal(x.p, y.p)
        elif isinstance(x, np.ndarray):
            assert np.array_equal(x, y, equal_nan=True), f.name
        else:
            assert x == y, f.name


SHAPES = [
    shapes.Ellipsoid([0.06, 0.04, 0.03]),
    shapes.Ellipsoid([0.05, 0.05, 0.02], center=[0.01, -0.02, 0.005]),
    shapes.Sphere(0.04, center=[0.0, 0.01, 0.0]),
]


@pytest.mark.parametrize("shape", SHAPES, ids=repr)
def test_bulk_contacts_equal_the_scalar_ones_to_the_bit(shape, scalar):
    rng = np.random.default_rng(18)
    variants = [_variant(rng, shape, k) for k in (1, 2, 7, 12) for _ in range(3)]
    bulk = [contacts.build(fx) for fx in variants]
    outcome = [_outcome(fx) for fx in variants[6:]]
    scalar()
    for fx, cs in zip(variants, bulk):
        _same(cs, contacts.build(fx))
    for fx, out in zip(variants[6:], outcome):
        assert _same_outcome(_outcome(fx), out)


def _outcome(fixture):
    """The analysis' K and stability, or the error it names (random grasps may hold no
    equilibrium)."""
    try:
        an = analyze(fixture)
    except FixstiffError as err:
        return str(err)
    return an.K, an.stability.reason, an.softest_mode, [c.semi_axes for c in an.contacts]


def _same_outcome(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return (
        np.array_equal(a[0], b[0])
        and a[1:3] == b[1:3]
        and all(np.array_equal(x, y) for x, y in zip(a[3], b[3]))
    )


def test_housing_analysis_equals_the_scalar_one_to_the_bit(scalar):
    bulk = analyze(HOUSING)
    scalar()
    alone = analyze(HOUSING)
    for name in ("K", "K1", "K2", "K_scaled", "psi"):
        assert np.array_equal(getattr(bulk, name), getattr(alone, name)), name
    assert bulk.softest_mode == alone.softest_mode
    for c, d in zip(bulk.contacts, alone.contacts):
        assert np.array_equal(c.semi_axes, d.semi_axes) and c.max_pressure == d.max_pressure


def _error(fixture) -> tuple:
    with pytest.raises(GeometryError) as info:
        contacts.build(fixture)
    e = info.value
    return type(e), str(e), e.field, e.hint


def _moved(fixture, where: dict[int, dict]):
    fixels = list(fixture.fixels)
    for i, change in where.items():
        fixels[i] = dataclasses.replace(fixels[i], **change)
    return dataclasses.replace(fixture, fixels=tuple(fixels))


# 20 % out along P1's point, every coordinate non-zero: on locate_many's bulk branch
FAR = 1.2 * np.asarray(HOUSING.fixels[0].point, float)


@pytest.mark.parametrize(
    "where",
    [
        {3: {"point": FAR}},  # too far from the surface
        {5: {"point": np.zeros(3)}},  # the centre: no unique closest point (not ok)
        {2: {"point": np.array([0.0, 0.02, 0.0])}},  # a zero coordinate, far inside
        {1: {"point": np.array([0.01, 0.02])}},  # not three coordinates
        # the first fixel in order names its error: an override on 1, too far on 4
        {1: {"normal": np.array([1.0, 0.0, 0.0])}, 4: {"point": FAR}},
        {1: {"point": FAR}, 4: {"normal": np.array([1.0, 0.0, 0.0])}},
    ],
    ids=["far", "centre", "axis-plane", "2-d", "override-first", "far-first"],
)
def test_bulk_errors_equal_the_scalar_ones(where, scalar):
    fixture = _moved(HOUSING, where)
    bulk = _error(fixture)
    assert bulk[2].startswith(f"fixels[{min(where)}]")
    scalar()
    assert bulk == _error(fixture)


def test_points_off_the_bulk_branch_are_located_by_the_scalar_code(scalar):
    """Points with a zero coordinate (Eberly's dimension reduction) are not ``ok`` in
    locate_many: the scalar locate answers them, the other fixels stay in bulk."""
    t = 0.7
    on_plane = np.array([0.0, 0.04 * math.cos(t), 0.03 * math.sin(t)])
    fixture = _moved(HOUSING, {2: {"point": on_plane}})
    many = contacts._locate_many(fixture)
    assert many is not None and not many.ok[2] and many.ok.sum() == 6
    bulk = contacts.build(fixture)
    scalar()
    _same(bulk, contacts.build(fixture))


def test_far_point_error_names_the_fixel_distance_and_nearest_point():
    fixture = _moved(HOUSING, {3: {"point": FAR}})
    many = contacts._locate_many(fixture)
    assert many is not None and many.ok.all()  # checked from the bulk distances
    _, message, field, hint = _error(fixture)
    sp = HOUSING.part.shape.locate(FAR, max_distance=math.inf)
    assert field == "fixels[3].point"
    assert f"point is {sp.distance * 1e3:.3g} mm from the surface of the ellipsoid" in message
    assert "(within 0.0781 mm)" in message  # 1e-3 of the part's size, sqrt(60^2 + 40^2 + 30^2) mm
    nearest = ", ".join(f"{v * 1e3:.4g}" for v in sp.point)
    assert hint == f"the nearest surface point is ({nearest}) mm"


def test_bulk_paths_are_taken_for_analytic_hertz_fixtures(monkeypatch):
    """The bulk locator and hertz_many answer the housing's seven fixels (no fallback)."""
    calls = []
    monkeypatch.setattr(shapes.Shape, "locate", lambda *a, **k: calls.append(a))
    monkeypatch.setattr(contacts, "hertz_geometry", lambda *a, **k: calls.append(a))
    cs = contacts.build(HOUSING)
    assert calls == [] and cs.k == 7


def test_other_shapes_keep_the_scalar_locate():
    assert shapes.Sphere.bulk and shapes.Ellipsoid.bulk
    assert not any(cls.bulk for cls in (shapes.Box, shapes.Cylinder, shapes.Disk, shapes.Ellipse))
    assert contacts._locate_many(load_fixture(example_path("block_on_pads")).fixture) is None


# ---------------------------------------------------------------- few entries: scalar loops


def test_small_batches_equal_large_ones_to_the_bit():
    """Below SMALL_BATCH the vectorised iterations run the scalar code per entry; both
    give the same bits (the large batch is the compacted array iteration)."""
    rng = np.random.default_rng(7)
    n = 4 * numerics.SMALL_BATCH
    m = np.concatenate([rng.random(n - 2), [0.0, 0.999999]])
    K, E = numerics.elliptic_ke_many(m, 1.0 - m)
    ratio = np.exp(rng.uniform(0.0, math.log(60.0), n))
    m_big, ok_big = hertz._newton_eccentricity_many(ratio, 1e-14)
    e = shapes.Ellipsoid([0.06, 0.04, 0.03])
    P = rng.normal(scale=0.05, size=(n, 3))
    big = e.locate_many(P)
    for lo in range(0, n, 7):
        sl = slice(lo, lo + 7)
        k_s, e_s = numerics.elliptic_ke_many(m[sl], 1.0 - m[sl])
        assert np.array_equal(k_s, K[sl]) and np.array_equal(e_s, E[sl])
        m_s, ok_s = hertz._newton_eccentricity_many(ratio[sl], 1e-14)
        assert np.array_equal(ok_s, ok_big[sl])
        assert np.array_equal(m_s[ok_s], m_big[sl][ok_s])
        small = e.locate_many(P[sl])
        # the small path bisects where the array Newton gives up: more entries ok
        assert np.all(small.ok >= big.ok[sl])
        both = big.ok[sl]
        for f in ("point", "normal", "radii", "directions", "distance"):
            assert np.array_equal(getattr(small, f)[both], getattr(big, f)[sl][both])


def _elliptic_ke_before(m: float, m1: float) -> tuple[float, float]:
    """elliptic_ke as it was before its fixed-point stop (all 64 steps where
    |a - b| <= 1e-16 a never holds)."""
    a, b = 1.0, math.sqrt(m1)
    c2 = m
    s = 0.5 * c2
    weight = 0.5
    for _ in range(64):
        a, b = 0.5 * (a + b), math.sqrt(a * b)
        c2 = c2 * c2 / (16.0 * a * a) if c2 else 0.0
        weight *= 2.0
        s += weight * c2
        if abs(a - b) <= 1e-16 * a and weight * c2 <= 1e-17:
            break
    K = math.pi / (2.0 * a)
    return K, K * (1.0 - s)


def test_elliptic_ke_fixed_point_stop_changes_no_bit():
    rng = np.random.default_rng(3)
    ms = np.concatenate(
        [rng.random(5000), 10.0 ** -rng.uniform(0, 300, 2000), [0.0, 0.5, 0.15, 0.999]]
    )
    for m in ms.tolist():
        assert numerics.elliptic_ke(m, 1.0 - m) == _elliptic_ke_before(m, 1.0 - m)
    for e in rng.uniform(1, 300, 1000).tolist():  # m1 tiny, given separately
        m1 = 10.0**-e
        assert numerics.elliptic_ke(1.0 - m1, m1) == _elliptic_ke_before(1.0 - m1, m1)


def test_overridden_fixels_take_the_per_fixel_path(scalar):
    """The bulk acceptance (``Shape.accepted_many``) takes only fixels that override
    nothing: a given normal (a few degrees off the located one) and given part radii
    are applied as the per-fixel path applies them, to the bit."""
    sp = contacts.locate(HOUSING)
    tilted = sp[1].normal + 0.05 * sp[1].directions[0]
    fixture = _moved(
        HOUSING,
        {
            1: {"normal": tilted / np.linalg.norm(tilted), "part_radii": (0.04, 0.04)},
            3: {"part_radii": (0.05, 0.05)},
        },
    )
    bulk = contacts.build(fixture)
    assert bulk.surface[1].source.endswith("+normal+radii")
    assert bulk.surface[3].source.endswith("+radii")
    assert bulk.surface[0].source == "shape:ellipsoid"
    scalar()
    _same(bulk, contacts.build(fixture))


@pytest.mark.parametrize("shape", SHAPES)
def test_contact_set_tangent_is_the_normals_bases_to_the_bit(shape):
    """build() hands its Hertz solve's tangent bases to the kernel (ContactSet.tangent):
    tangent_bases of the normals themselves, and recomputed for a replaced contact set."""
    from fixstiff.geometry.surface import tangent_bases

    cs = contacts.build(_variant(np.random.default_rng(5), shape, 9))
    assert np.array_equal(cs.tangent, tangent_bases(cs.N))
    flipped = dataclasses.replace(cs, N=-cs.N)
    assert np.array_equal(flipped.tangent, tangent_bases(-cs.N))
    assert not np.array_equal(flipped.tangent, cs.tangent)
