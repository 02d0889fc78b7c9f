"""Line contacts on cylindrical faces (parallel axes): cylinders on convex faces, pins in
holes, a shaft in a V-block; the overlap Hessian and K against exact slices, the
pressure, the conformity warning, files and errors."""

from __future__ import annotations

import numpy as np
import pytest

from fixstiff import analyze, kernel
from fixstiff.errors import FixstiffError
from fixstiff.geometry.contacts import build
from fixstiff.geometry.shapes import Box, Cylinder
from fixstiff.io.fixture_file import parse_fixture
from fixstiff.mechanics.overlap import hess_delta_line
from fixstiff.model import Fixel, Fixture, Part, Tip
from helpers import plate
from helpers.exact_lines import line_energy, mean_overlap
from helpers.exact_overlap import fd_hessian

E_STEEL = 1.0 / (2 * (1 - plate.STEEL.nu**2) / plate.STEEL.E)


@pytest.mark.parametrize(
    "R_A, R_B",
    [
        (0.01, 0.02),  # a rest on a convex face
        (0.0079, -0.008),  # a pin in a hole
        (0.01, -0.5),  # a pin in a wide bore
        (np.inf, 0.02),  # a flat face on a shaft (one face of a V-block)
        (0.01, np.inf),  # a rest on a flat face (the case of tests/test_line_contacts.py)
    ],
)
def test_line_overlap_hessian_against_exact_slices(R_A, R_B):
    """hess_delta_line (the centre slice's Hessian plus the Winkler skew term) against the
    finite-difference Hessian of the exact slices' mean overlap (tests/helpers/
    exact_lines.py), at a random point, normal and axis, with steps 1e-2 of the smallest
    length (|R_A + R_B|, the radii, the line): to 2e-6 of its largest entry (the FD
    error)."""
    rng = np.random.default_rng(7)
    N = rng.normal(size=3)
    N /= np.linalg.norm(N)
    a = np.cross(N, rng.normal(size=3))
    a /= np.linalg.norm(a)
    p = rng.normal(size=3) * 0.03
    L = 0.03
    kB = 0.0 if np.isinf(R_B) else 1.0 / R_B
    H = hess_delta_line(p[None], N[None], a[None], np.array([R_A]), np.array([kB]), np.array([L]))[
        0
    ]
    h = 1e-2 * np.nanmin(np.abs([R_A + R_B, R_A, R_B, L]))
    ref = fd_hessian(
        lambda q: mean_overlap(q, p, N, a, R_A, R_B, L),
        np.zeros(6),
        np.r_[np.full(3, h), np.full(3, h / 0.03)],
    )
    assert np.abs(H - ref).max() <= 2e-6 * np.abs(H).max()


def _v_block(R=0.02, L=0.04, half_angle=np.pi / 4):
    """A steel shaft (radius R, axis z) in a steel V-block: two flat faces along z touching
    it at +-half_angle from the bottom (tips of radius inf: line contacts)."""
    fixels = []
    for name, sign in (("V1", 1.0), ("V2", -1.0)):
        p = R * np.array([sign * np.sin(half_angle), -np.cos(half_angle), 0.0])
        fixels.append(Fixel(name, p, Tip.cylinder(np.inf, L, [0, 0, 1]), plate.STEEL))
    part = Part(material=plate.STEEL, shape=Cylinder(radius=R, height=0.2))
    return Fixture(part=part, fixels=tuple(fixels))


def _k_against_energy(fx: Fixture, forces, R_B, tol: float):
    """The kernel's K at ``forces`` against the FD Hessian of the lines' exact Winkler
    energy with their reference overlaps preset, per entry over sqrt(K_ii K_jj) (rows the
    lines do not hold -- zero in both -- to 1e-9 of the largest)."""
    cs = build(fx)
    kern = kernel.build(cs, l_c=0.05)
    F = np.asarray(forces, float)
    st = kernel.evaluate(kern, F[None])
    delta = cs.law.finv(F)
    lines = [
        (cs.p[i], cs.N[i], cs.line_axis[i], cs.tip_radii[i, 0], R_B[i], cs.line_length[i])
        + (cs.law.c[i], cs.law.p[i], delta[i])
        for i in range(cs.k)
    ]
    h = 0.05 * delta.min()
    H = fd_hessian(
        lambda q: line_energy(q, lines), np.zeros(6), np.r_[np.full(3, h), np.full(3, h / 0.02)]
    )
    K = st.K[0]
    d = np.diag(K)
    held = d > 1e-9 * d.max()
    scale = np.sqrt(np.outer(np.where(held, d, d.max()), np.where(held, d, d.max())))
    assert np.max(np.abs(K - H) / scale) < tol
    return K


def test_shaft_in_a_v_block_against_the_line_energy():
    """A shaft in a V-block at unequal line forces (700 N and 500 N): K (the lines'
    f' g g^T, tilt springs f' L^2 / 12 and the curvature terms F D^2 delta) against the
    FD Hessian of the two lines' exact Winkler energy under Palmgren's law, per entry to
    1e-6 over sqrt(K_ii K_jj); the shaft's slide along and spin about its axis are held by
    neither (zero rows, both)."""
    fx = _v_block()
    K = _k_against_energy(fx, [700.0, 500.0], [0.02, 0.02], 1e-6)
    z, rz = 2, 5
    assert abs(K[z, z]) < 1e-9 * K[0, 0] and abs(K[rz, rz]) < 1e-9 * K[3, 3]


def _hole_fixture(R_pin, R_hole, L=0.02):
    """Two steel pins of radius R_pin in two holes of radius R_hole of a steel part given
    by its contacts only (normals and radii), pressing on opposite sides along x."""
    fixels = []
    for name, x, N in (("A", 0.05, [1.0, 0, 0]), ("B", -0.05, [-1.0, 0, 0])):
        fixels.append(
            Fixel(
                name,
                np.array([x, 0.0, 0.0]),
                Tip.cylinder(R_pin, L, [0, 0, 1]),
                plate.STEEL,
                normal=np.array(N),
                part_radii=np.array([R_hole, np.inf]),
                part_directions=np.array([[0, 1.0, 0], [0, 0, 1.0]]),
            )
        )
    return Fixture(part=Part(material=plate.STEEL), fixels=tuple(fixels), preload=2000.0)


def test_pins_in_holes_against_the_line_energy_and_by_hand():
    """Pins of 7.9 mm in holes of 8 mm (concave faces, R_B = -8 mm): K against the exact
    energy (1e-5, measured 3.1e-6 on the rotation about the normals, which only the
    Winkler skew term -(L^2/12) F kA kB / (kA + kB) = 2 x 333 N·m/rad holds), and the 2-D
    Hertz peak pressure sqrt(F E* / (pi L R)) with
    1/R = 1/R_pin - 1/R_hole by hand (1e-12)."""
    fx = _hole_fixture(0.0079, -0.008)
    K = _k_against_energy(fx, [1000.0, 1000.0], [-0.008, -0.008], 1e-5)
    assert K[3, 3] == pytest.approx(2 * 1000.0 * 0.02**2 / 12 / 1e-4, rel=1e-9)
    an = analyze(fx)
    c = an.contacts[0]
    R = 1.0 / (1.0 / 0.0079 - 1.0 / 0.008)
    assert c.force == pytest.approx(1000.0, rel=1e-12)
    assert c.max_pressure == pytest.approx(
        np.sqrt(c.force * E_STEEL / (np.pi * 0.02 * R)), rel=1e-12
    )
    assert not any("conformal" in w for w in an.warnings)


def test_a_pin_too_close_to_its_hole_is_warned_about():
    """A 7.99 mm pin in an 8 mm hole under 1 kN: the Hertz half-width sqrt(4 F R / (pi L
    E*)) is 1.9 mm, 0.24 of the pin's radius (> Tolerances.line_size_ratio = 0.1): the
    contact is named as too conformal (a pin of 7.9 mm is not, test above)."""
    an = analyze(_hole_fixture(0.00799, -0.008))
    R = 1.0 / (1.0 / 0.00799 - 1.0 / 0.008)
    b = np.sqrt(4 * 1000.0 / 0.02 * R / (np.pi * E_STEEL))
    assert 0.2 < b / 0.00799 < 0.3
    named = [w for w in an.warnings if "too conformal" in w]
    assert [w.split(":")[0] for w in named] == ["A", "B"]
    assert f"{b * 1e3:.3g} mm" in named[0]


def test_a_rest_on_a_convex_face_against_the_line_energy():
    """A rest of 10 mm along z on a shaft of 20 mm and one opposite: K against the exact
    energy (1e-6)."""
    R = 0.02
    fixels = tuple(
        Fixel(n, np.array([s * R, 0.0, 0.0]), Tip.cylinder(0.01, 0.03, [0, 0, 1]), plate.STEEL)
        for n, s in (("A", 1.0), ("B", -1.0))
    )
    fx = Fixture(
        part=Part(material=plate.STEEL, shape=Cylinder(radius=R, height=0.2)), fixels=fixels
    )
    _k_against_energy(fx, [800.0, 600.0], [R, R], 1e-6)


V_FILE = """\
part:
  material: steel-4140
  shape: {type: cylinder, radius: 20 mm, height: 200 mm}
preload: 1 kN
fixels:
  - {name: V1, point: [14.142135623730951 mm, -14.142135623730951 mm, 0], material: steel-4140,
     tip: {type: cylinder, radius: .inf, length: 40 mm, axis: [0, 0, 1]}}
  - {name: V2, point: [-14.142135623730951 mm, -14.142135623730951 mm, 0], material: steel-4140,
     tip: {type: cylinder, radius: .inf, length: 40 mm, axis: [0, 0, 1]}}
  - {name: C, point: [0, 20 mm, 0], tip: {radius: 10 mm}, material: steel-4140}
"""


def test_v_block_file_and_errors():
    """The V-block in a file (tips of radius .inf on the shaft) gives the library's K;
    a flat line on a flat face, a pin larger than its hole and a V face across the shaft
    are refused with the tip's field."""
    from dataclasses import replace

    fx = parse_fixture(V_FILE).fixture
    assert np.isinf(fx.fixels[0].tip.cylinder_radius)
    an = analyze(fx)
    assert [c.tip_type for c in an.contacts] == ["cylinder", "cylinder", "sphere"]
    lib = _v_block()
    clamp = replace(fx.fixels[2])
    same = Fixture(part=lib.part, fixels=(*lib.fixels, clamp), preload=1000.0)
    np.testing.assert_allclose(an.K, analyze(same).K, rtol=1e-9, atol=1e-9 * np.abs(an.K).max())
    box = Fixture(
        part=Part(material=plate.STEEL, shape=Box([0.1, 0.1, 0.04])),
        fixels=(
            Fixel("F", np.array([0, 0, -0.02]), Tip.cylinder(np.inf, 0.02, [1, 0, 0]), plate.STEEL),
        ),
    )
    for bad, field in (
        (box, "fixels[0].tip.radius"),
        (_hole_fixture(0.0081, -0.008), "fixels[0].tip.radius"),
    ):
        with pytest.raises(FixstiffError) as err:
            build(bad)
        assert err.value.field == field
    crossed = "axis: [0.7071067811865476, 0.7071067811865476, 0]}}\n  - {name: V2"
    with pytest.raises(FixstiffError) as err:
        analyze(
            parse_fixture(V_FILE.replace("axis: [0, 0, 1]}}\n  - {name: V2", crossed, 1)).fixture
        )
    assert err.value.field == "fixels[0].tip.type"
    with pytest.raises(FixstiffError) as err:
        parse_fixture(V_FILE.replace("radius: .inf, length: 40", "radius: -2 mm, length: 40", 1))
    assert err.value.field == "fixels[0].tip.radius"
