"""Line contacts (a cylindrical rest on a flat face, Palmgren's law): the law against its
closed form, K by hand, K against an exact reference, files and errors."""

from __future__ import annotations

import numpy as np
import pytest

from fixstiff import analyze
from fixstiff.errors import FixstiffError
from fixstiff.geometry.contacts import build
from fixstiff.geometry.shapes import Box
from fixstiff.io.fixture_file import parse_fixture
from fixstiff.model import Fixel, Fixture, Part, Tip
from helpers import plate

P = 1 / 0.9  # Palmgren's exponent as F = c delta^p


def _palmgren_delta(F: float, L: float) -> float:
    """delta [m] of ``delta = 3.84e-5 F^0.9 / L^0.8`` (delta, L in mm; Palmgren 1959)."""
    return 1e-3 * 3.84e-5 * F**0.9 / (1e3 * L) ** 0.8


def _block_on_two_rests(R=0.005, L=0.03, clamp=2000.0, y=0.03, h=0.02):
    """A steel block on two cylindrical rests under it at y = +-30 mm, axes along x, one
    spherical clamp (r = 10 mm) on top at the centre; no gravity, frictionless (the
    block is free to slide along x, y and to turn about z)."""
    rests = tuple(
        Fixel(f"R{i}", np.array([0.0, s * y, -h]), Tip.cylinder(R, L, [1, 0, 0]), plate.STEEL)
        for i, s in enumerate((-1, 1))
    )
    clamp_fx = Fixel(
        "C", np.array([0.0, 0.0, h]), Tip(radius=0.01), plate.STEEL, role="clamp", force=clamp
    )
    part = Part(material=plate.STEEL, shape=Box([0.1, 0.1, 2 * h]))
    return Fixture(part=part, fixels=(*rests, clamp_fx))


def test_palmgren_law_against_its_closed_form():
    """F = c delta^p with c, p from Palmgren's delta = 3.84e-5 P^0.9 / L^0.8 (mm, N):
    the law returns P at the closed-form delta, to 1e-12, for two lengths and three
    loads."""
    for L in (0.01, 0.03):
        fx = _block_on_two_rests(L=L)
        law = build(fx).law
        assert law.p[0] == pytest.approx(P, rel=1e-15)
        for F in (50.0, 1e3, 2e4):
            assert law.f(np.full(3, _palmgren_delta(F, L)))[0] == pytest.approx(F, rel=1e-12)


def test_block_on_two_rests_by_hand():
    """At the clamped state (each rest carries F/2) with k = p F_i / delta_i:
    K_zz = 2 k; about the rests' axes (x) K = 2 k y^2 + 2 F_i (h + R) + F (h + r - d)
    (the rests roll like spheres of radius R, their overlap at the line's centre h below
    the origin; the clamp as in tests/test_pads.py); across them (y) the line's tilt
    spring 2 k L^2 / 12 + 2 F_i h + F (h + r - d); to 1e-9."""
    R, L, F, y, h = 0.005, 0.03, 2000.0, 0.03, 0.02
    an = analyze(_block_on_two_rests(R, L, F, y, h))
    Fi = F / 2
    np.testing.assert_allclose([c.force for c in an.contacts[:2]], Fi, rtol=1e-12)
    delta = _palmgren_delta(Fi, L)
    assert an.contacts[0].overlap == pytest.approx(delta, rel=1e-12)
    k = P * Fi / delta
    d_c = an.contacts[2].overlap
    clamp = F * (h + 0.01 - d_c)
    z, rx, ry = 2, 3, 4
    assert an.K[z, z] == pytest.approx(2 * k, rel=1e-9)
    assert an.K[rx, rx] == pytest.approx(2 * k * y**2 + 2 * Fi * (h + R) + clamp, rel=1e-9)
    assert an.K[ry, ry] == pytest.approx(2 * k * L**2 / 12 + 2 * Fi * h + clamp, rel=1e-9)
    assert [c.tip_type for c in an.contacts] == ["cylinder", "cylinder", "sphere"]
    # along the axes the frictionless rests do not hold: neutral, said so
    assert an.stability.cls == "neutral"


#: The plate on two rests along x under it, spheres on the sides and the end, three clamps:
#: every force passes through the plate's axes (the rests symmetric about y = 0), so the
#: seated plate does not tilt -- the line's tilt spring is the Hessian of its distributed
#: load at zero tilt (docs/equations.md "Line contacts").
LINE_LOCATORS = [
    ("L1", "-z", 0.0, -0.02),
    ("L2", "-z", 0.0, 0.02),
    ("L4", "-y", -0.04, 0.0),
    ("L5", "-y", 0.04, 0.0),
    ("L6", "-x", 0.0, 0.0),
]
LINE_CLAMPS = [
    ("C1", "+z", 0.0, 0.0, 800.0),
    ("C2", "+y", 0.0, 0.0, 500.0),
    ("C3", "+x", 0.0, 0.0, 300.0),
]


def test_line_rests_on_the_plate_against_the_exact_reference():
    """A steel plate on two rests (R = 5 mm, L = 40 mm) with side and end spheres, three
    clamps and gravity: q*, the reactions and K against the exact reference's
    equilibrium and finite-difference Hessian (tests/helpers/plate.py: rigid cylinders
    on the moving face, Winkler slices of Palmgren's law); q* and forces to 1e-6, K to
    2e-6 per entry normalised by sqrt(K_ii K_jj) (the overlap model's third order in the
    ~1e-6 m translations and the FD error)."""
    rests = {"L1": (0.005, 0.04, [1.0, 0, 0]), "L2": (0.005, 0.04, [1.0, 0, 0])}
    fx = plate.fixture(
        plate.fixels(LINE_LOCATORS, LINE_CLAMPS, cylinders=rests), material=plate.STEEL
    )
    an = analyze(fx)
    steps = np.r_[np.full(3, 4e-8), np.full(3, 8e-7)]
    plate.assert_matches_reference(an, fx, steps, k_tol=2e-6)
    # the tilt about y is held only by the rests' tilt springs and the force terms
    k = np.array([c.stiffness for c in an.contacts[:2]])
    assert an.K[4, 4] > np.sum(k) * 0.04**2 / 12


FILE = """\
part:
  material: steel-4140
  shape: {type: box, size: [100 mm, 100 mm, 40 mm]}
fixels:
  - {name: R1, point: [0, -30 mm, -20 mm], material: steel-4140,
     tip: {type: cylinder, radius: 5 mm, length: 30 mm, axis: [1, 0, 0]}}
  - {name: R2, point: [0, 30 mm, -20 mm], material: steel-4140,
     tip: {type: cylinder, radius: 5 mm, length: 30 mm, axis: [1, 0, 0]}}
  - {name: C, role: clamp, force: 2 kN, point: [0, 0, 20 mm], tip: {radius: 10 mm},
     material: steel-4140}
"""


def test_cylinder_files():
    """The file form gives the library's fixture: the same K."""
    fx = parse_fixture(FILE).fixture
    tip = fx.fixels[0].tip
    assert (tip.cylinder_radius, tip.cylinder_length) == pytest.approx((0.005, 0.03))
    np.testing.assert_array_equal(tip.cylinder_axis, [1.0, 0.0, 0.0])
    assert tip.kind == "cylinder"
    np.testing.assert_allclose(analyze(fx).K, analyze(_block_on_two_rests()).K, rtol=1e-12)


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("axis: [1, 0, 0]}}\n  - {name: R2", "axis: [0, 0, 1]}}\n  - {name: R2", "tip.axis"),
        ("axis: [1, 0, 0]}}\n  - {name: R2", "axis: [2, 0, 0]}}\n  - {name: R2", "tip.axis"),
        (", axis: [1, 0, 0]}}\n  - {name: R2", "}}\n  - {name: R2", "tip.axis"),
        (
            "length: 30 mm, axis: [1, 0, 0]}}\n  - {name: R2",
            "axis: [1, 0, 0]}}\n  - {name: R2",
            "tip.length",
        ),
        (
            "radius: 5 mm, length: 30 mm, axis: [1, 0, 0]}}\n  - {name: R2",
            "radius: 5 mm, length: -3 mm, axis: [1, 0, 0]}}\n  - {name: R2",
            "tip.length",
        ),
        ("radius: 5 mm, length", "radii: [5 mm, 5 mm], length", "tip.radii"),
        ("tip: {radius: 10 mm}", "tip: {radius: 10 mm, axis: [1, 0, 0]}", "tip.axis"),
        (
            "  - {name: R1, point: [0, -30 mm, -20 mm], material: steel-4140,",
            "  - {name: R1, point: [0, -30 mm, -20 mm], material: aluminium-6061,",
            "material",
        ),
    ],
)
def test_cylinder_errors_are_located(old, new, field):
    """An axis off the face's plane, not a unit vector or missing; a missing or negative
    length; radii on a cylinder; an axis on a sphere; Palmgren's law off steel."""
    assert old in FILE
    with pytest.raises(FixstiffError) as err:
        an = parse_fixture(FILE.replace(old, new, 1)).fixture
        analyze(an)
    assert err.value.field.endswith(field), err.value.field


def test_cylinder_outside_its_law_is_refused():
    """An aluminium part under Palmgren's steel law, a cylinder clamp, a rest across a
    cylindrical face (crossed axes) and a doubly curved face are refused."""
    from dataclasses import replace

    from fixstiff.geometry.shapes import Cylinder

    fx = _block_on_two_rests()
    alu = fx.replace(part=Part(material=plate.ALU, shape=Box([0.1, 0.1, 0.04])))
    with pytest.raises(FixstiffError) as err:
        build(alu)
    assert err.value.field == "part.material"
    clamp = replace(fx.fixels[2], tip=fx.fixels[0].tip)
    with pytest.raises(FixstiffError) as err:
        build(fx.replace(fixels=(*fx.fixels[:2], clamp)))
    assert err.value.field == "fixels[2].role"
    from fixstiff.geometry.shapes import Sphere

    rest = Fixel("R", np.array([0.02, 0, 0]), Tip.cylinder(0.005, 0.03, [0, 1, 0]), plate.STEEL)
    crossed = fx.replace(
        part=Part(material=plate.STEEL, shape=Cylinder(radius=0.02, height=0.2)), fixels=(rest,)
    )
    ball = crossed.replace(part=Part(material=plate.STEEL, shape=Sphere(radius=0.02)))
    for bad in (crossed, ball):
        with pytest.raises(FixstiffError) as err:
            build(bad)
        assert err.value.field == "fixels[0].tip.type"


def test_cylinder_tips_in_the_library():
    """Tip.cylinder normalises its axis; a bad radius, length or axis, or a pad that is
    also a cylinder, are refused with the tip's field."""
    tip = Tip.cylinder(0.005, 0.03, [0.0, 3.0, 4.0])
    np.testing.assert_allclose(tip.cylinder_axis, [0.0, 0.6, 0.8], rtol=1e-15)
    assert tip.radii == (0.005, np.inf)
    for kw, field in (
        (
            {"cylinder_radius": -1.0, "cylinder_length": 0.03, "cylinder_axis": [1, 0, 0]},
            "tip.radius",
        ),
        ({"cylinder_radius": 0.005, "cylinder_axis": [1, 0, 0]}, "tip.length"),
        (
            {"cylinder_radius": 0.005, "cylinder_length": 0.03, "cylinder_axis": [0, 0, 0]},
            "tip.axis",
        ),
        ({"cylinder_radius": 0.005, "cylinder_length": 0.03, "pad_radius": 0.01}, "tip.type"),
    ):
        with pytest.raises(FixstiffError) as err:
            Tip(**kw)
        assert err.value.field == field


def test_linear_model_line_by_hand():
    """Under the linear model a rest's own kappa gives its tilt spring kappa L^2 / 12:
    K_yy - K_xx (rotations) = 2 kappa (L^2 / 12 - y^2) - 2 F_i R, exactly (the clamp's
    terms cancel), to 1e-9 of K_xx."""
    from dataclasses import replace

    R, L, F, y = 0.005, 0.03, 2000.0, 0.03
    kappa = 3e8
    fx = _block_on_two_rests(R, L, F, y)
    lin = fx.replace(model="linear", fixels=tuple(replace(f, stiffness=kappa) for f in fx.fixels))
    an = analyze(lin)
    Fi = an.contacts[0].force
    assert Fi == pytest.approx(F / 2, rel=1e-12)
    by_hand = 2 * kappa * (L**2 / 12 - y**2) - 2 * Fi * R
    assert an.K[4, 4] - an.K[3, 3] == pytest.approx(by_hand, abs=1e-9 * an.K[3, 3])


def test_a_line_reports_its_tilt_stiffness_pressure_and_edge_margin():
    """A rest reports its tilt spring ``f' L^2 / 12`` about the axis across it (JSON
    ``tilt_stiffness``, ``tilt_stiffnesses``, ``tilt_axes``), the 2-D Hertz peak pressure
    ``sqrt(F E* / (pi L R))`` against 1.67 Y (Johnson eq. 4.45, sec. 6.2), and under a
    tilting load the edge margin ``1 - 6 |M| / (F L)`` with M its spring's moment, all by
    hand to 1e-9; the margin changes sign between 0.5 and 1.5 times the moment that
    lifts an end, with its warning."""
    from fixstiff.io.serialize import contact_to_dict
    from fixstiff.model import Load

    R, L = 0.005, 0.04
    rests = {"L1": (R, L, [1.0, 0, 0]), "L2": (R, L, [1.0, 0, 0])}
    fx = plate.fixture(
        plate.fixels(LINE_LOCATORS, LINE_CLAMPS, cylinders=rests), material=plate.STEEL
    )
    an = analyze(fx)
    c = an.contacts[0]
    E = 1.0 / (2 * (1 - plate.STEEL.nu**2) / plate.STEEL.E)
    assert c.tilt_stiffness == pytest.approx(c.stiffness * L**2 / 12, rel=1e-12)
    np.testing.assert_allclose(c.tilt_axes[0], np.cross([0, 0, 1.0], [1.0, 0, 0]), atol=1e-15)
    assert c.tilt_stiffnesses[1] == 0.0
    assert contact_to_dict(c)["tilt_stiffness"] == pytest.approx(c.tilt_stiffness, rel=1e-15)
    assert c.max_pressure == pytest.approx(np.sqrt(c.force * E / (np.pi * L * R)), rel=1e-9)
    assert c.yield_pressure == pytest.approx(1.67 * plate.STEEL.yield_strength, rel=1e-12)
    # a moment about y (across both rests) tilts them; their ends lift past F L / 6
    F0 = c.force
    margins = []
    for m in (0.5, 1.5):
        M = m * 2 * F0 * L / 6  # both rests' share, at their unloaded forces
        an = analyze(fx.replace(loads=(Load("tilt", np.array([0, 0, 0, 0, M, 0])),)))
        d = an.loads[0]
        F = d.contact_forces[0]
        delta = 1e-3 * 3.84e-5 * F**0.9 / (1e3 * L) ** 0.8
        k_tilt = P * F / delta * L**2 / 12
        # the spring's tilt from the nominal pose: the clamped pose's plus the load's
        theta = an.contacts[0].tilt_axes[0] @ (an.clamping.twist + d.nonlinear_twist)[3:]
        by_hand = 1.0 - 6.0 * k_tilt * abs(theta) / (F * L)
        assert d.pad_tilt_margin[0] == pytest.approx(by_hand, rel=1e-9)
        margins.append(d.pad_tilt_margin[0])
        lifts = any("line contact L1 tilts" in w for w in an.warnings)
        assert lifts == (margins[-1] < 0), an.warnings
    assert margins[0] > 0 > margins[1]


def test_a_line_longer_than_its_face_is_named():
    # the rests' 30 mm lines on the 100 mm face: on it centred; over its end x = 50 mm when
    # the set-up moves to x = 40 mm (the lines then run from 25 to 55 mm)
    assert not [w for w in analyze(parse_fixture(FILE).fixture).warnings if "footprint" in w]
    moved = FILE.replace("point: [0, ", "point: [40 mm, ")
    named = [w for w in analyze(parse_fixture(moved).fixture).warnings if "footprint" in w]
    assert [w.split(":")[0] for w in named] == ["R1", "R2"]
    assert all("the line contact's footprint leaves its face" in w for w in named)
