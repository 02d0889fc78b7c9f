"""Locators and clamps: the clamped state, reactions, K and lift-off against independent
references (tests/helpers/plate.py: exact sphere-on-plane overlaps, scipy's root finder,
finite-difference Hessians).  Tolerances are stated per test."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from fixstiff import analyze
from fixstiff.errors import FixtureError
from helpers import plate


def _reactions_at(ref: plate.Reference, q: np.ndarray, n_loc: int) -> np.ndarray:
    """Statics of the locators at pose q: the 6 unit wrenches (exact moved normals through
    the sphere centres) balance the clamps' forces and the weight."""
    R = Rotation.from_rotvec(q[3:]).as_matrix()
    cols, rhs = [], np.zeros(6)
    for i, (centre, _, n_out, _, _, F, _) in enumerate(ref.items):
        N = -(R @ n_out)
        w = np.r_[N, np.cross(centre, N)]
        if i < n_loc:
            cols.append(w)
        else:
            rhs -= F * w
    weight = ref.mass * plate.G
    rhs -= np.r_[weight, np.cross(q[:3], weight)]
    return np.linalg.solve(np.array(cols).T, rhs)


def test_321_reactions_equal_hand_statics_when_the_part_does_not_turn():
    """A symmetric 3-2-1 layout (bottom locators on a circle about the top clamp, side
    and end contacts at one height), without gravity (the weight would move with the part
    and turn it): the part only translates, so the reactions are the hand statics of the
    nominal pose, to 1e-9 of the largest force."""
    r = 0.02
    bottom = [
        (f"L{i + 1}", "-z", r * np.cos(a), r * np.sin(a))
        for i, a in enumerate(np.radians([90.0, 210.0, 330.0]))
    ]
    locators = [*bottom, ("L4", "-y", -0.04, 0.0), ("L5", "-y", 0.04, 0.0), ("L6", "-x", 0.0, 0.0)]
    clamps = [
        ("C1", "+z", 0.0, 0.0, 800.0),
        ("C2", "+y", 0.0, 0.0, 500.0),
        ("C3", "+x", 0.0, 0.0, 300.0),
    ]
    an = analyze(plate.fixture(plate.fixels(locators, clamps), gravity=False))
    F = np.array([c.force for c in an.contacts[:6]])
    hand = np.r_[np.full(3, 800.0 / 3), 250.0, 250.0, 300.0]
    np.testing.assert_allclose(F, hand, rtol=0, atol=1e-9 * F.max())
    np.testing.assert_allclose(an.clamping.twist[3:], 0.0, atol=1e-15)


def test_321_reactions_are_the_statics_of_the_clamped_pose():
    """A general statically determinate 3-2-1 layout: the six locator reactions are fixed
    by statics alone.  Written with the exact geometry of the clamped pose q* they agree
    with fixstiff's to O(theta*^2) (the overlap model is exact to second order in q*; 3e-7
    here); with the nominal pose (a hand calculation) to O(|q*| / l) (4e-4 here): the
    geometry moves by q*, as the curvature terms K2 account for."""
    fx = plate.fixture(plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3))
    an = analyze(fx)
    assert an.clamping is not None and an.preload.source == "clamped"
    F = np.array([c.force for c in an.contacts[:6]])
    ref = plate.Reference(fx)
    q = an.clamping.twist
    size = max(np.abs(q[:3]).max() / 0.05, np.abs(q[3:]).max())
    at_q = _reactions_at(ref, q, 6)
    np.testing.assert_allclose(F, at_q, rtol=0, atol=50 * size**2 * F.max())
    nominal = _reactions_at(ref, np.zeros(6), 6)
    assert 10 * size < 1e-2
    np.testing.assert_allclose(F, nominal, rtol=0, atol=10 * size * F.max())
    assert [c.role for c in an.contacts] == ["locator"] * 6 + ["clamp"] * 3
    assert an.stability.cls == "first-order-stable" and not an.clamping.lifted_off


def _overconstrained():
    locators = [
        *plate.LOCATORS_321[:2],
        ("L3", "-z", -0.040, 0.021),
        ("L3b", "-z", 0.043, 0.020),
        *plate.LOCATORS_321[3:],
        ("L7", "-y", 0.0, 0.006),
    ]
    clamps = [
        ("C1", "+z", -0.030, 0.0, 700.0),
        ("C1b", "+z", 0.035, 0.003, 650.0),
        *plate.CLAMPS_3[1:],
        ("C4", "+y", -0.035, -0.002, 250.0),
    ]
    support = {"L1": 2e8, "L4": 5e7, "C2": 3e8}
    fx = plate.fixels(locators, clamps, support=support, clamp_springs={"C3": 4e7})
    return plate.fixture(fx), len(locators)


def test_overconstrained_layout_against_energy_minimisation():
    """13 contacts (8 locators, 5 clamps; support springs and a screw clamp): q*, the
    reactions and K against the exact reference -- its equilibrium by scipy's root finder
    and its Hessian by Richardson-extrapolated central differences of the potential.
    Tolerances: q* 1e-6 of |q*|, forces 1e-6 of the largest, K per entry 2e-6 of
    sqrt(|K_ii K_jj|).  The overlap model is exact to second order in q* (~1e-4 here);
    K's curvature terms are taken at the nominal contact geometry, which costs the
    softest entry (rx, rx) 1.2e-6 -- the others agree to 4e-7."""
    fx, n_loc = _overconstrained()
    an = analyze(fx)
    assert an.contacts[-2].force == pytest.approx(300.0, rel=1e-12)  # the seated screw clamp
    # steps: the FD error of (rx, rx) settles at 1.4e-6 from 2e-7 m / 4e-6 rad up (4x: the
    # same); half these steps it grows to 2.1e-6 and more with the machine's round-off
    steps = np.r_[np.full(3, 2e-7), np.full(3, 4e-6)]
    plate.assert_matches_reference(an, fx, steps, k_tol=2e-6)
    assert len(an.contacts) == 13 and an.stability.stable


def test_lift_off_factor_against_bisection_on_the_reference():
    """A load lifting the plate off L3: the factor at which L3's force reaches zero, against
    a bisection (to 1e-7) on the exact reference's equilibria.  Tolerance 3e-4 relative:
    the reference's root finder works on a finite-difference gradient whose noise (1e-11
    of the forces) blurs the equilibrium along the mode that a Hertz contact at zero
    force no longer stiffens; fixstiff's Newton solve is analytic.  The blur depends on
    the machine's round-off: 1.2e-4 on an AMD EPYC, below 1e-4 on the Xeon before it."""
    load = plate.cutting_load("pull", [0.0, 0.0, 2500.0], [0.005, 0.02, plate.HALF[2]])
    fx = plate.fixture(plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3), loads=[load])
    an = analyze(fx)
    d = an.loads[0]
    assert d.lift_off_factor is not None and d.lift_off_factor < 1.0
    assert not d.holds
    ref = plate.Reference(fx, w_load=load.wrench)
    q_base = ref.seat(an.clamping.twist)
    lo, hi, q_lo = 0.0, 1.0, q_base

    def held(s, q0):
        # the reference's root finder does not say when it fails, and from a start a few
        # ulps away it can end at a point that is no equilibrium (gradient 1-40 N near
        # the factor) where all forces happen to be positive: only a converged solve
        # (gradient below 1e-3 N, seen 1e-7-3e-6) counts; none from the last held pose or
        # the seated one counts as not held (past lift-off the reference has none)
        for start in (q0, q_base):
            q = ref.equilibrium(start, s)
            if np.abs(ref.gradient(q, s)).max() < 1e-3:
                return min(ref.force(q, i) for i in range(6)) > 0, q
        return False, q0

    while hi - lo > 1e-7:
        mid = 0.5 * (lo + hi)
        ok, q = held(mid, q_lo)
        lo, hi, q_lo = (mid, hi, q) if ok else (lo, mid, q_lo)
    assert d.lift_off_factor == pytest.approx(0.5 * (lo + hi), rel=3e-4)
    assert d.first_lift_off == "L3"
    assert any("L3 lifts off at 0.161 x" in w for w in an.warnings)


def test_point_load_is_its_wrench_about_the_origin():
    from fixstiff.model import Load

    ld = Load.at_point("cut", np.array([10.0, -5.0, 2.0]), np.array([0.1, 0.02, 0.03]))
    np.testing.assert_allclose(ld.wrench[:3], [10.0, -5.0, 2.0])
    np.testing.assert_allclose(ld.wrench[3:], np.cross([0.1, 0.02, 0.03], [10.0, -5.0, 2.0]))


@pytest.mark.parametrize(
    "change, field",
    [
        ({"force": None}, "fixels[6].force"),
        ({"force": -5.0}, "fixels[6].force"),
        ({"clamp_stiffness": -1.0}, "fixels[6].clamp_stiffness"),
        ({"role": "vice"}, "fixels[6].role"),
    ],
)
def test_bad_clamps_are_named(change, field):
    from dataclasses import replace

    fx = plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3)
    bad = fx[:6] + (replace(fx[6], **change),) + fx[7:]
    with pytest.raises(FixtureError) as err:
        plate.fixture(bad)
    assert err.value.field == field


def test_locator_with_a_force_and_clamps_with_a_preload_are_refused():
    from dataclasses import replace

    fx = plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3)
    with pytest.raises(FixtureError, match="locator") as err:
        plate.fixture((replace(fx[0], force=10.0),) + fx[1:])
    assert err.value.field == "fixels[0].force"
    with pytest.raises(FixtureError, match="preload") as err:
        plate.fixture(fx).replace(preload=100.0)
    assert err.value.field == "preload"


def test_clamps_that_push_the_part_off_have_no_equilibrium():
    """A clamp on the bottom face pushes the part away from its only support below."""
    from fixstiff.errors import EquilibriumError

    clamps = [("C1", "-z", 0.0, 0.0, 800.0), *plate.CLAMPS_3[1:]]
    locators = [loc for loc in plate.LOCATORS_321 if loc[1] != "-z"] + [("L9", "+z", 0.0, 0.0)]
    fx = plate.fixture(plate.fixels(locators, clamps), gravity=False)
    an = analyze(fx)
    assert an.clamping is not None
    clamps_up = [("C1", "-z", 0.0, 0.0, 800.0)]
    with pytest.raises(EquilibriumError, match="no equilibrium"):
        analyze(plate.fixture(plate.fixels(plate.LOCATORS_321[3:], clamps_up), gravity=False))


CLAMP_FILE = """\
name: plate on 3-2-1 locators, three clamps
part:
  material: aluminium-6061
  shape: {type: box, size: [5 in, 2.5 in, 1.375 in]}
  mass: 0.59 kg
gravity: [0, 0, -9.81]
fixels:
  - {name: L1, point: [-45 mm, -20 mm, -0.6875 in], tip: {radius: 6 mm}, material: steel-4140,
     support_stiffness: 2e8 N/m}
  - {name: L2, point: [45 mm, -18 mm, -0.6875 in], tip: {radius: 6 mm}, material: steel-4140}
  - {name: L3, point: [5 mm, 22 mm, -0.6875 in], tip: {radius: 6 mm}, material: steel-4140}
  - {name: L4, point: [-40 mm, -1.25 in, -4 mm], tip: {radius: 6 mm}, material: steel-4140}
  - {name: L5, point: [42 mm, -1.25 in, -3 mm], tip: {radius: 6 mm}, material: steel-4140}
  - {name: L6, point: [-2.5 in, 2 mm, -2 mm], tip: {radius: 6 mm}, material: steel-4140}
  - {name: C1, role: clamp, force: 800 N, point: [10 mm, 4 mm, 0.6875 in], tip: {radius: 6 mm},
     material: steel-4140}
  - {name: C2, role: clamp, force: 500 N, point: [4 mm, 1.25 in, 2 mm], tip: {radius: 6 mm},
     material: steel-4140, stiffness: 5e7 N/m}
  - {name: C3, role: clamp, force: 300 N, point: [2.5 in, -3 mm, 1 mm], tip: {radius: 6 mm},
     material: steel-4140, clamp_stiffness: 4e7 N/m}
loads:
  - {name: face-milling, force: [120 N, -80 N, -300 N], at: [20 mm, 5 mm, 0.6875 in]}
  - {name: probe, wrench: [0, 0, -5 N, 0, 0, 0]}
"""


def test_clamp_file():
    from fixstiff.io.fixture_file import parse_fixture

    doc = parse_fixture(CLAMP_FILE, filename="plate.yaml")
    fx = doc.fixture
    roles = [f.role for f in fx.fixels]
    assert roles == ["locator"] * 6 + ["clamp"] * 3 and fx.clamps == (6, 7, 8)
    assert fx.fixels[0].support_stiffness == 2e8
    # a Hertz clamp's stiffness: is its spring; clamp_stiffness: says the same
    assert fx.fixels[7].clamp_stiffness == 5e7 and fx.fixels[7].stiffness is None
    assert fx.fixels[8].clamp_stiffness == 4e7 and not fx.fixels[8].force_controlled
    assert fx.fixels[6].force_controlled
    at = np.array([0.02, 0.005, 0.6875 * 0.0254])
    F = np.array([120.0, -80.0, -300.0])
    np.testing.assert_allclose(fx.loads[0].wrench, np.r_[F, np.cross(at, F)], rtol=1e-15)
    an = analyze(fx)
    assert an.stability.stable and an.clamping is not None
    assert all(d.holds for d in an.loads)


@pytest.mark.parametrize(
    "old, new, where, words",
    [
        ("role: clamp, force: 800 N,", "role: clamp,", "fixels[6].force", "needs its force"),
        (
            "{name: L2, point",
            "{name: L2, force: 5 N, point",
            "fixels[1].force",
            "follows from the clamps",
        ),
        (
            "clamp_stiffness: 4e7 N/m",
            "clamp_stiffness: -4e7 N/m",
            "fixels[8].clamp_stiffness",
            "> 0",
        ),
        (
            "support_stiffness: 2e8 N/m",
            "support_stiffness: 0",
            "fixels[0].support_stiffness",
            "> 0",
        ),
        ("role: clamp, force: 800 N", "role: clap, force: 800 N", "fixels[6].role", "clamp"),
        (
            "at: [20 mm, 5 mm, 0.6875 in]}",
            "at: [20 mm, 5 mm, 0.6875 in], wrench: [0,0,0,0,0,0]}",
            "loads[0].wrench",
            "not both",
        ),
        ("gravity: [0, 0, -9.81]", "gravity: [0, 0, -9.81]\npreload: 100 N", "preload", "clamp"),
    ],
)
def test_clamp_file_errors_are_located(old, new, where, words):
    from fixstiff.errors import FixstiffError
    from fixstiff.io.fixture_file import parse_fixture

    assert old in CLAMP_FILE
    with pytest.raises(FixstiffError) as err:
        parse_fixture(CLAMP_FILE.replace(old, new), filename="plate.yaml")
    assert err.value.field == where and words in str(err.value)
    assert err.value.location is not None and err.value.location.line is not None


def test_shipped_plate_examples_pass_and_fail_by_lift_off():
    """The face-milling plate passes every requirement (clamp rules included); the
    roughing cut fails by lift-off, naming the contact and the load factor."""
    from pathlib import Path

    from fixstiff.check import check_paths

    root = Path(__file__).parent.parent / "fixtures"
    report = check_paths(
        [str(root / "plate_321_clamps.yaml"), str(root / "plate_321_roughing.yaml")]
    )
    ok, rough = report.files
    assert ok.passed and {r.rule for r in ok.results} >= {
        "min_contact_force",
        "max_clamping_displacement",
        "no_lift_off",
    }
    assert report.exit_code == 1
    failed = {r.rule: r for r in rough.failures}
    assert {"no_lift_off", "min_contact_force", "max_deflection", "loads_held.roughing"} <= set(
        failed
    )
    assert "B2 lifts off at 0.6534" in failed["no_lift_off"].message
    assert failed["no_lift_off"].measured == pytest.approx(0.6534, abs=1e-4)


def test_clamp_rules_as_flags():
    from typer.testing import CliRunner

    from fixstiff.cli import app

    path = "fixtures/plate_321_clamps.yaml"
    r = CliRunner().invoke(
        app,
        [
            "check",
            path,
            "--no-lift-off",
            "3",
            "--max-clamping-displacement",
            "10 um",
            "--min-contact-force",
            "150 N",
        ],
    )
    assert r.exit_code == 1
    assert "no_lift_off" in r.stdout and "max_clamping_displacement" in r.stdout
    r = CliRunner().invoke(app, ["check", path, "--no-lift-off", "0.5"])
    assert r.exit_code == 2 and "between 1 and 1000" in r.stderr


def test_a_clamp_stiffness_read_as_a_contact_law_is_said():
    """With the linear model in use, a clamp's stiffness: is its contact law: the file
    says so, since under Hertz alone it would have been the clamp's spring."""
    from fixstiff.io.fixture_file import parse_fixture

    text = CLAMP_FILE.replace(
        "loads:", "requirements: {model_independent: [hertz, linear]}\nloads:", 1
    )
    for old, new in (
        ("material: steel-4140}", "material: steel-4140, stiffness: 1e8 N/m}"),
        ("support_stiffness: 2e8 N/m}", "support_stiffness: 2e8 N/m, stiffness: 1e8 N/m}"),
        ("clamp_stiffness: 4e7 N/m}", "clamp_stiffness: 4e7 N/m, stiffness: 1e8 N/m}"),
    ):
        text = text.replace(old, new)
    doc = parse_fixture(text, filename="plate.yaml")
    assert any("fixels[7].stiffness: read as the contact law" in w for w in doc.warnings)
    assert doc.fixture.fixels[7].force_controlled
