"""Rectangular flat pads (a rigid rectangular punch, mechanics/punch.py): the punch
against Boussinesq's circle and its own refinement, its symmetries and a published fit;
K by hand and against the exact plate reference; the edge-lift margin; files and errors."""

from __future__ import annotations

import numpy as np
import pytest

from fixstiff import analyze
from fixstiff.errors import FixstiffError
from fixstiff.geometry.contacts import build
from fixstiff.geometry.shapes import Box
from fixstiff.io.fixture_file import parse_fixture
from fixstiff.mechanics import punch
from fixstiff.model import Fixel, Fixture, Load, Part, Tip
from helpers import plate

E_STAR = 1.0 / ((1 - plate.STEEL.nu**2) / plate.STEEL.E + (1 - plate.ALU.nu**2) / plate.ALU.E)


def _disk(n: int):
    """The quarter disk of radius 1 as the n x n uniform cells whose centres lie inside."""
    e = np.linspace(0.0, 1.0, n + 1)
    X1, Y1 = np.meshgrid(e[:-1], e[:-1], indexing="ij")
    X2, Y2 = np.meshgrid(e[1:], e[1:], indexing="ij")
    inside = (0.5 * (X1 + X2)) ** 2 + (0.5 * (Y1 + Y2)) ** 2 < 1.0
    return X1[inside], X2[inside], Y1[inside], Y2[inside]


def test_the_punch_solver_on_a_disk_gives_boussinesq():
    """The same collocation on a disk (staircase cells, 20 across its radius) gives the
    rigid circular punch's exact ``2 a E*`` and ``4/3 E* a^3`` (Johnson sec. 3.8) to
    0.5 % and 1.5 % (the staircase boundary; measured 0.28 % and 0.86 %): the
    discretisation's limit is the circular pad's law."""
    k, _ = punch.solve_quarter(*_disk(20))
    assert k[0] == pytest.approx(2.0, rel=5e-3)
    assert k[1] == pytest.approx(4.0 / 3.0, rel=1.5e-2)
    assert k[2] == pytest.approx(k[1], rel=1e-12)  # the disk's two tilts: one by symmetry


def test_rectangle_factors_converge():
    """The shipped extrapolation (10/20 cells per half-side) against a finer one (16/32)
    at aspect 0.5 and 0.2: normal and tilts to 1e-4 (the error is O(m^-2))."""
    for aspect in (0.5, 0.2):
        f = punch.rectangle_factors(aspect)
        lo, _, _ = punch._rectangle(aspect, 16)
        hi, _, _ = punch._rectangle(aspect, 32)
        fine = hi + (hi - lo) / 3
        np.testing.assert_allclose(np.r_[f.normal, f.tilt], fine, rtol=1e-4)


def test_rectangle_factors_symmetry_and_bounds():
    """A square's two tilts are equal; an aspect and its inverse are the same rectangle
    turned (f_n(1/b) = f_n(b)/b, tilts swapped over b^3) to round-off; and a rigid punch
    is stiffer on a larger face (the half-space's energy is minimised over more room):
    the square of half-side 1 lies between its inscribed (r = 1) and circumscribed
    (r = sqrt 2) circles."""
    sq = punch.rectangle_factors(1.0)
    assert sq.tilt[0] == pytest.approx(sq.tilt[1], rel=1e-12)
    assert 2.0 < sq.normal < 2.0 * np.sqrt(2.0)
    assert 4 / 3 < sq.tilt[0] < 4 / 3 * np.sqrt(2.0) ** 3
    b = 0.4
    f, g = punch.rectangle_factors(b), punch.rectangle_factors(1 / b)
    assert g.normal == pytest.approx(f.normal / b, rel=1e-10)
    np.testing.assert_allclose(g.tilt, f.tilt[::-1] / b**3, rtol=1e-10)
    # a longer rectangle of the same width is stiffer, in every way
    longer = punch.rectangle_factors(0.5)
    assert longer.normal > f.normal and np.all(longer.tilt > f.tilt)


@pytest.mark.parametrize("aspect", [1.0, 0.5, 0.2])
def test_rectangle_normal_stiffness_against_gazetas(aspect):
    """Gazetas's fit for a rigid rectangular surface footing (G. Gazetas, "Formulas and
    charts for impedances of surface and embedded foundations", J. Geotech. Eng. 117(9),
    1991, Table 1): ``K_z = 2 G L / (1 - nu) (0.73 + 1.54 chi^0.75)``, chi = B/L, half
    sides L >= B; with ``2 G / (1 - nu) = E*`` it is ``E* L (0.73 + 1.54 chi^0.75)``.  The
    punch is within 2 % of the fit (measured 1.5 % for 0.2 to 1)."""
    f = punch.rectangle_factors(aspect)
    assert f.normal == pytest.approx(0.73 + 1.54 * aspect**0.75, rel=2e-2)


def _block_on_rect_pads(size=(0.02, 0.01), axis=(1.0, 0.0, 0.0), clamp=2000.0):
    """tests/test_pads.py's block on four pads, now w x h rectangles with side w along
    ``axis``."""
    h = 0.02
    fx = tuple(
        Fixel(f"P{i}", np.array([x, y, -h]), Tip.rectangular_pad(size, axis), plate.STEEL)
        for i, (x, y) in enumerate([(0.03, 0.03), (-0.03, 0.03), (-0.03, -0.03), (0.03, -0.03)])
    ) + (
        Fixel(
            "C", np.array([0.0, 0.0, h]), Tip(radius=0.01), plate.STEEL, role="clamp", force=clamp
        ),
    )
    part = Part(material=plate.ALU, shape=Box([0.1, 0.1, 2 * h]))
    return Fixture(part=part, fixels=fx), h


def test_block_on_four_rectangular_pads_by_hand():
    """K_zz = 4 k_n; K_rxrx = sum k_n y^2 + 4 k_t,x + F h + F (h + r - d) and K_ryry with
    k_t,y, the pads' tilts about their side w (along x) and across it; turning the pads
    by 90 degrees swaps the tilts; to 1e-9.  The contacts report both tilts and axes."""
    w, hh = 0.02, 0.01
    k_n, k_t, _ = punch.rectangular_pad(w, hh, E_STAR)
    assert k_n == pytest.approx(E_STAR * w / 2 * punch.rectangle_factors(hh / w).normal)
    F = 2000.0
    rx, ry = 3, 4
    for axis, (kx, ky) in (((1.0, 0.0, 0.0), k_t), ((0.0, 1.0, 0.0), k_t[::-1])):
        fx, h = _block_on_rect_pads((w, hh), axis, F)
        an = analyze(fx)
        d = an.contacts[4].overlap
        terms = 4 * k_n * 0.03**2 + F * h + F * (h + 0.01 - d)
        assert an.K[2, 2] == pytest.approx(4 * k_n, rel=1e-9)
        assert an.K[rx, rx] == pytest.approx(terms + 4 * kx, rel=1e-9)
        assert an.K[ry, ry] == pytest.approx(terms + 4 * ky, rel=1e-9)
        assert an.K[rx, ry] == pytest.approx(0.0, abs=1e-9 * an.K[rx, rx])
        c = an.contacts[0]
        assert c.tip_type == "pad"
        np.testing.assert_allclose(c.tilt_stiffnesses, k_t, rtol=1e-15)
        assert c.tilt_stiffness == pytest.approx(min(k_t), rel=1e-15)
        np.testing.assert_allclose(c.tilt_axes[0], axis, atol=1e-15)


def test_a_square_pad_tends_to_the_circular_pads_law():
    """A square pad's normal and tilting stiffness in the kernel are those of its punch;
    between the circle inscribed in it and the one circumscribed (tests above), and
    within 2.5 % and 9 % of the circle of equal area (measured 2.1 % and 8.6 %): a
    rectangle and a circle of the same size agree to the shape's effect."""
    s = 0.016
    fx, _ = _block_on_rect_pads((s, s))
    an = analyze(fx)
    a_eq = s / np.sqrt(np.pi)
    assert an.contacts[0].stiffness == pytest.approx(2 * a_eq * E_STAR, rel=2.5e-2)
    assert an.contacts[0].tilt_stiffness == pytest.approx(4 / 3 * E_STAR * a_eq**3, rel=9e-2)


def test_rectangular_pads_on_the_plate_against_the_exact_reference():
    """Three bottom rectangular pads (24 x 12 mm, two along x, one along y) with side and
    end spheres and three clamps: q*, the reactions and K against the exact reference's
    equilibrium and finite-difference Hessian (tests/helpers/plate.py, its pads' potential
    with the punch's two tilting springs about their own axes): q* and forces to 1e-6, K
    to 3e-6 per entry (as the circular pads of tests/test_pads.py)."""
    along_x, along_y = ((0.024, 0.012), [1.0, 0, 0]), ((0.024, 0.012), [0, 1.0, 0])
    pads = {"L1": along_x, "L2": along_x, "L3": along_y}
    fx = plate.fixture(plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3, pads=pads))
    an = analyze(fx)
    steps = np.r_[np.full(3, 4e-8), np.full(3, 8e-7)]
    plate.assert_matches_reference(an, fx, steps, k_tol=3e-6)


def test_a_tilting_load_lifts_a_rectangular_pad_edge():
    """One rectangular pad under the plate carries the tilting (as in tests/test_pads.py):
    the margin is ``1 - max(|M_1| lever_1 + |M_2| lever_2) / F`` over its edge cells, by
    hand from the punch's levers to 1e-9; it changes sign between 0.5 and 1.5 times the
    moment F / max(lever) about the pad's side w, and the warning with it."""
    locators = [("L1", "-z", 0.0, 0.0), ("L4", "-y", -0.04, 0.0), ("L5", "-y", 0.04, 0.0)]
    locators.append(("L6", "-x", 0.0, 0.0))
    clamps = [("C1", "+z", 0.0, 0.0, 800.0), ("C2", "+y", 0.0, 0.0, 500.0)]
    clamps.append(("C3", "+x", 0.0, 0.0, 300.0))
    w, h = 0.03, 0.02
    fx = plate.fixture(
        plate.fixels(locators, clamps, pads={"L1": ((w, h), [1.0, 0, 0])}), gravity=False
    )
    base = analyze(fx)
    F = base.contacts[0].force
    _, _, lever = punch.rectangular_pad(w, h, E_STAR)
    limit = F / lever[:, 0].max()  # about x, the side w's direction
    margins = []
    for m in (0.5, 1.5):
        an = analyze(fx.replace(loads=(Load("tilt", np.array([0, 0, 0, m * limit, 0, 0])),)))
        d = an.loads[0]
        c = an.contacts[0]
        tilt = c.tilt_axes @ (an.clamping.twist + d.nonlinear_twist)[3:]  # from nominal
        k_t = punch.rectangular_pad(w, h, E_STAR)[1]
        by_hand = 1.0 - np.max(lever @ np.abs(k_t * tilt)) / d.contact_forces[0]
        assert d.pad_tilt_margin[0] == pytest.approx(by_hand, rel=1e-9)
        margins.append(d.pad_tilt_margin[0])
        assert any("edge lifts" in x for x in an.warnings) == (margins[-1] < 0)
    assert margins[0] > 0 > margins[1]


FILE = """\
part:
  material: aluminium-6061
  shape: {type: box, size: [100 mm, 100 mm, 40 mm]}
fixels:
  - {name: P1, point: [30 mm, 30 mm, -20 mm], material: steel-4140,
     tip: {type: pad, size: [20 mm, 10 mm], axis: [1, 0, 0]}}
  - {name: P2, point: [-30 mm, 30 mm, -20 mm], material: steel-4140,
     tip: {type: pad, size: [20 mm, 10 mm], axis: [1, 0, 0]}}
  - {name: P3, point: [-30 mm, -30 mm, -20 mm], material: steel-4140,
     tip: {type: pad, size: [20 mm, 10 mm], axis: [1, 0, 0]}}
  - {name: P4, point: [30 mm, -30 mm, -20 mm], material: steel-4140,
     tip: {type: pad, size: [20 mm, 10 mm], axis: [1, 0, 0]}}
  - {name: C, role: clamp, force: 2 kN, point: [0, 0, 20 mm], tip: {radius: 10 mm},
     material: steel-4140}
"""


def test_rectangular_pad_files():
    """The file form gives the library's fixture (the same K) and validates against the
    schema."""
    import jsonschema
    import yaml

    from fixstiff.io import schema

    fx = parse_fixture(FILE).fixture
    tip = fx.fixels[0].tip
    assert tip.pad_size == pytest.approx((0.02, 0.01))
    assert tip.kind == "pad"
    np.testing.assert_allclose(analyze(fx).K, analyze(_block_on_rect_pads()[0]).K, rtol=1e-12)
    jsonschema.Draft202012Validator(schema.fixture_schema()).validate(yaml.safe_load(FILE))


P1 = "tip: {type: pad, size: [20 mm, 10 mm], axis: [1, 0, 0]}}\n  - {name: P2"


@pytest.mark.parametrize(
    "new, field",
    [
        ("tip: {type: pad, size: [20 mm], axis: [1, 0, 0]}}", "tip.size"),
        ("tip: {type: pad, size: 20 mm, axis: [1, 0, 0]}}", "tip.size"),
        ("tip: {type: pad, size: [20 mm, -1 mm], axis: [1, 0, 0]}}", "tip.size[1]"),
        ("tip: {type: pad, size: [0, 10 mm], axis: [1, 0, 0]}}", "tip.size[0]"),
        ("tip: {type: pad, size: [20 mm, 10 mm]}}", "tip.axis"),
        ("tip: {type: pad, size: [20 mm, 10 mm], axis: [0, 0, 1]}}", "tip.axis"),
        ("tip: {type: pad, size: [20 mm, 10 mm], axis: [2, 0, 0]}}", "tip.axis"),
        ("tip: {type: pad, radius: 5 mm, size: [20 mm, 10 mm], axis: [1, 0, 0]}}", "tip.size"),
        ("tip: {type: pad, radius: 5 mm, axis: [1, 0, 0]}}", "tip.axis"),
        ("tip: {type: cylinder, radius: 5 mm, size: [2 mm, 1 mm], axis: [1, 0, 0]}}", "tip.size"),
        ("tip: {radius: 5 mm, size: [20 mm, 10 mm]}}", "tip.size"),
        ("tip: {type: pad, size: [20 mm, 10 mm], axis: [1, 0, 0]}, friction: 0.2}", "stiffness_t"),
    ],
)
def test_rectangular_pad_errors_are_located(new, field):
    """Not two positive lengths, no axis or one off the face's plane or not a unit vector,
    a radius beside a size, an axis on a circular pad, a size on a cylinder or a sphere,
    friction without its stiffness: each error names its field."""
    assert P1 in FILE
    with pytest.raises(FixstiffError) as err:
        analyze(parse_fixture(FILE.replace(P1, new + "\n  - {name: P2", 1)).fixture)
    assert err.value.field.startswith("fixels[0]."), err.value.field
    assert err.value.field.endswith(field), err.value.field


def test_rectangular_pad_tips_in_the_library():
    """Tip.rectangular_pad normalises its axis; bad sizes and axes name ``tip.size`` and
    ``tip.axis``; a pad that is also a cylinder is refused."""
    tip = Tip.rectangular_pad((0.02, 0.01), [0.0, 3.0, 4.0])
    np.testing.assert_allclose(tip.pad_axis, [0.0, 0.6, 0.8], rtol=1e-15)
    assert tip.radii == (np.inf, np.inf)
    for kw, field in (
        ({"pad_size": (0.02, -0.01), "pad_axis": [1, 0, 0]}, "tip.size"),
        ({"pad_size": (0.02, np.inf), "pad_axis": [1, 0, 0]}, "tip.size"),
        ({"pad_size": (0.02, 0.01)}, "tip.axis"),
        ({"pad_axis": [1, 0, 0]}, "tip.size"),
        ({"pad_size": (0.02, 0.01), "pad_axis": [0, 0, 0]}, "tip.axis"),
        ({"pad_size": (0.02, 0.01), "pad_axis": [1, 0, 0], "pad_radius": 0.01}, "tip.size"),
        (
            {"pad_size": (0.02, 0.01), "pad_axis": [1, 0, 0], "cylinder_radius": 0.01},
            "tip.type",
        ),
    ):
        with pytest.raises(FixstiffError) as err:
            Tip(**kw)
        assert err.value.field == field


def test_a_large_rectangle_on_a_curved_face_is_warned_about():
    """The flat-punch law assumes a flat face: a rectangle whose half-diagonal exceeds
    PAD_FLAT_FACE of the face's radius is named (on a 200 mm cylinder, 20 x 10 mm: 0.056)."""
    from fixstiff.geometry.shapes import Cylinder

    pad = Fixel(
        "P", np.array([0.1, 0.0, 0.0]), Tip.rectangular_pad((0.02, 0.01), [0, 0, 1]), plate.STEEL
    )
    clamp = Fixel("C", np.array([-0.1, 0.0, 0.0]), Tip(radius=0.01), plate.STEEL)
    fx = Fixture(
        part=Part(material=plate.ALU, shape=Cylinder(radius=0.1, height=0.3)),
        fixels=(pad, clamp),
        preload=500.0,
    )
    cs = build(fx)
    assert cs.rectangles.tolist() == [True, False]
    an = analyze(fx)
    assert any("P: a flat pad of half-diagonal 11.2 mm" in x for x in an.warnings), an.warnings


def test_punch_factors_against_independent_values():
    """The shipped factors (10/20 cells per half-side, quarter symmetry, Richardson) against
    values this code did not produce, to 1e-4:

    * an independent collocation over the whole rectangle (no symmetry folding, two
      different gradings, 12/24 cells extrapolated), written for the review of this
      feature: square f_n 2.30458, f_t 2.08082 about either axis, largest edge lever
      2.3638 (mid-edge); aspect 0.5: f_n 1.67106, f_t 0.45994 (about x, the short lever)
      and 1.25730 (about y);
    * the square's normal stiffness from the electrostatic analogy, k = pi E* C with C the
      square plate's capacitance, 0.3667874 x its side (in units of 4 pi eps0; e.g.
      Hwang and Mascagni 2004): f_n = 2 pi 0.3667874 = 2.30459.
    These pin the tilts and levers, which the other tests take from ``punch`` itself."""
    from fixstiff.mechanics.punch import rectangle_factors

    sq = rectangle_factors(1.0)
    assert sq.normal == pytest.approx(2.30458, rel=1e-4)
    assert sq.normal == pytest.approx(2 * np.pi * 0.3667874, rel=1e-4)
    assert sq.tilt == pytest.approx([2.08082, 2.08082], rel=1e-4)
    assert np.max(sq.lever) == pytest.approx(2.3638, rel=1e-4)
    half = rectangle_factors(0.5)
    assert half.normal == pytest.approx(1.67106, rel=1e-4)
    assert half.tilt == pytest.approx([0.45994, 1.25730], rel=1e-4)
