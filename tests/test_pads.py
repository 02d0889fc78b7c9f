"""Flat circular pads (a rigid flat punch): stiffness by hand, K against an exact
reference, the point-contact limit, files and errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fixstiff import analyze
from fixstiff.errors import FixstiffError
from fixstiff.geometry.shapes import Box
from fixstiff.io.fixture_file import parse_fixture
from fixstiff.model import Fixel, Part, Tip
from helpers import plate

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def _block_on_four_pads(a: float, clamp: float = 2000.0):
    """A steel-on-aluminium block on four pads at (+-30, +-30) mm under, one clamp on top
    at the centre; no gravity (the lateral motions are free: frictionless)."""
    h = 0.02
    fx = tuple(
        Fixel(f"P{i}", np.array([x, y, -h]), Tip.pad(a), plate.STEEL)
        for i, (x, y) in enumerate([(0.03, 0.03), (-0.03, 0.03), (-0.03, -0.03), (0.03, -0.03)])
    ) + (
        Fixel(
            "C", np.array([0.0, 0.0, h]), Tip(radius=0.01), plate.STEEL, role="clamp", force=clamp
        ),
    )
    part = Part(material=plate.ALU, shape=Box([0.1, 0.1, 2 * h]))
    from fixstiff.model import Fixture

    return Fixture(part=part, fixels=fx), h


def test_block_on_four_pads_by_hand():
    """K_zz = 4 * 2 a E* and K_rxrx = sum k_n y^2 + 4 * 4/3 E* a^3 + F h + F (h + r - d):
    the curvature terms of the pads (their overlap taken at their centres, h below the
    origin) and of the spherical clamp (whose compressed centre is r - d above its
    contact, L_Abar of Section IV-C), to 1e-9."""
    a = 0.008
    fx, h = _block_on_four_pads(a)
    an = analyze(fx)
    E = 1.0 / ((1 - plate.STEEL.nu**2) / plate.STEEL.E + (1 - plate.ALU.nu**2) / plate.ALU.E)
    k_n, k_t = 2 * a * E, 4 / 3 * E * a**3
    z, rx, ry = 2, 3, 4
    assert an.K[z, z] == pytest.approx(4 * k_n, rel=1e-9)
    F = 2000.0
    d = an.contacts[4].overlap
    by_hand = 4 * k_n * 0.03**2 + 4 * k_t + F * h + F * (h + 0.01 - d)
    assert an.K[rx, rx] == pytest.approx(by_hand, rel=1e-9)
    assert an.K[ry, ry] == pytest.approx(by_hand, rel=1e-9)
    np.testing.assert_allclose([c.force for c in an.contacts[:4]], F / 4, rtol=1e-12)
    assert [c.tip_type for c in an.contacts] == ["pad"] * 4 + ["sphere"]
    assert an.contacts[0].tilt_stiffness == pytest.approx(k_t, rel=1e-15)


def test_pads_on_the_plate_against_the_exact_reference():
    """Three bottom pads (radius 8 mm) with side and end spheres and three clamps: q*, the
    reactions and K against the exact reference's equilibrium and finite-difference
    Hessian (tests/helpers/plate.py; steps below the pads' 2e-7 m overlaps): q* and
    forces to 1e-6, K to 3e-6 per entry (2.2e-6 on the softest, rz: the overlap model's
    third order in the ~1e-5 m translations against 6 mm spheres)."""
    pads = {"L1": 0.008, "L2": 0.008, "L3": 0.008}
    fx = plate.fixture(plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3, pads=pads))
    an = analyze(fx)
    steps = np.r_[np.full(3, 4e-8), np.full(3, 8e-7)]
    plate.assert_matches_reference(an, fx, steps, k_tol=3e-6)


def test_pad_tends_to_a_point_contact():
    """As a -> 0 the pad is a point contact of stiffness 2 a E*: its K1 over k_n tends to
    the point contact's g g^T, the tilt part vanishing as a^2."""
    rel = []
    for a in (4e-3, 2e-3, 1e-3):
        fx, _ = _block_on_four_pads(a)
        an = analyze(fx)
        E = 1.0 / ((1 - plate.STEEL.nu**2) / plate.STEEL.E + (1 - plate.ALU.nu**2) / plate.ALU.E)
        k_n = 2 * a * E
        g = np.array(
            [
                np.r_[-np.array([0, 0, 1.0]), np.cross(c.point, -np.array([0, 0, 1.0]))]
                for c in an.contacts[:4]
            ]
        )
        point = k_n * g.T @ g
        pads_K1 = an.K1  # the clamp is force-controlled: no K1 of its own
        rel.append(np.abs(pads_K1 - point).max() / np.abs(point).max())
    assert rel[0] > rel[1] > rel[2]
    assert rel[0] / rel[2] == pytest.approx(16.0, rel=1e-6)  # a^2 scaling


def test_pad_files_and_errors():
    text = """\
part:
  material: aluminium-6061
  shape: {type: box, size: [100 mm, 100 mm, 40 mm]}
fixels:
  - {name: P1, point: [30 mm, 20 mm, -20 mm], tip: {type: pad, radius: 8 mm}, material: steel-4140}
  - {name: P2, point: [-30 mm, 20 mm, -20 mm], tip: {type: pad, radius: 8 mm}, material: steel-4140}
  - {name: P3, point: [0, -40 mm, -20 mm], tip: {type: pad, radius: 8 mm}, material: steel-4140}
  - {name: C, role: clamp, force: 1 kN, point: [0, 0, 20 mm], tip: {radius: 10 mm},
     material: steel-4140}
"""
    fx = parse_fixture(text).fixture
    assert fx.fixels[0].tip.pad_radius == pytest.approx(0.008)
    an = analyze(fx)  # pads about the clamp's line: seated without tilting
    assert an.contacts[0].tip_type == "pad"
    # frictionless pads leave the part free to slide and turn in their plane: said so
    assert an.stability.cls == "neutral"
    bad = {
        "tip: {type: pad, radius: 8 mm}, material: steel-4140}\n  - {name: P2": (
            "tip: {type: pad, radii: [8 mm, 8 mm]}, material: steel-4140}\n  - {name: P2",
            "fixels[0].tip.radii",
        ),
    }
    for old, (new, field) in bad.items():
        with pytest.raises(FixstiffError) as err:
            parse_fixture(text.replace(old, new))
        assert err.value.field == field
    with pytest.raises(FixstiffError) as err:
        parse_fixture(
            text.replace(
                "type: pad, radius: 8 mm}, material: steel-4140}\n  - {name: P2",
                "type: pad}, material: steel-4140}\n  - {name: P2",
            )
        )
    assert err.value.field == "fixels[0].tip.radius"
    with pytest.raises(FixstiffError) as err:
        parse_fixture(text.replace("type: pad, radius", "type: cone, radius", 1))
    assert err.value.field == "fixels[0].tip.type"


def test_a_tilting_load_lifts_a_pad_edge():
    """One large pad under the plate carries the tilting: its edge stays down while the
    tilting moment is below F a / 3 and lifts above it (a warning, margin < 0)."""
    from fixstiff.model import Load

    # side and end contacts through the plate's mid-plane: seating does not tilt the pad
    locators = [
        ("L1", "-z", 0.0, 0.0),
        ("L4", "-y", -0.04, 0.0),
        ("L5", "-y", 0.04, 0.0),
        ("L6", "-x", 0.0, 0.0),
    ]
    clamps = [
        ("C1", "+z", 0.0, 0.0, 800.0),
        ("C2", "+y", 0.0, 0.0, 500.0),
        ("C3", "+x", 0.0, 0.0, 300.0),
    ]
    a = 0.015
    fx = plate.fixture(plate.fixels(locators, clamps, pads={"L1": a}), gravity=False)
    base = analyze(fx)
    F = base.contacts[0].force
    margins = []
    for m in (0.5, 1.5):
        M = m * F * a / 3
        an = analyze(fx.replace(loads=(Load("tilt", np.array([0, 0, 0, M, 0, 0])),)))
        margins.append(an.loads[0].pad_tilt_margin[0])
        lifted = any("edge lifts" in w for w in an.warnings)
        assert lifted == (margins[-1] < 0)
    assert margins[0] > 0 > margins[1]


@pytest.mark.parametrize(("x", "over"), [("-45 mm", False), ("-53.5 mm", False), ("-57 mm", True)])
def test_a_pad_over_the_edge_of_its_face_is_named(x, over):
    # rest pad R1 (radius 6 mm) of the shipped block, moved towards the end x = -60 mm:
    # at -57 mm its rim reaches -63 mm, past the face
    text = (FIXTURES / "block_on_pads.yaml").read_text(encoding="utf-8")
    text = text.replace("{name: R1, point: [-45 mm,", "{name: R1, point: [" + x + ",")
    an = analyze(parse_fixture(text, base_dir=FIXTURES).fixture)
    named = [w for w in an.warnings if w.startswith("R1: the pad's footprint leaves its face")]
    assert bool(named) == over, an.warnings
    if over:
        assert "is over an edge or corner of the part" in named[0]
