"""Locating accuracy (Asada and By; docs/equations.md, "Locating accuracy"): the locating
Jacobian, deterministic location, worst-case and RMS part errors from locator tolerances,
the check rules and the file keys."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff import analyze
from fixstiff.check import evaluate
from fixstiff.cli import app
from fixstiff.errors import FixstiffError, FixtureError
from fixstiff.io.fixture_file import load_fixture, parse_fixture
from fixstiff.mechanics import locating
from fixstiff.mechanics.deflection import full_twist, point_displacements
from fixstiff.mechanics.overlap import grad_delta
from tests.helpers import plate

# A box 2L x 2W x 2H, 3-2-1 layout chosen so that the hand calculation decouples: the back
# and end locators at mid-height (z = 0), the end locator at y = 0.
L, W, H = 0.06, 0.03, 0.02
a, b, c = 0.04, 0.02, 0.05
LAYOUT = [
    ("A", (-a, -b, -H), (0, 0, 1)),
    ("B", (a, -b, -H), (0, 0, 1)),
    ("C", (0, b, -H), (0, 0, 1)),
    ("D", (-c, -W, 0), (0, 1, 0)),
    ("E", (c, -W, 0), (0, 1, 0)),
    ("F", (-L, 0, 0), (1, 0, 0)),
]
CORNERS = np.array(list(itertools.product((-L, L), (-W, W), (-H, H))))
ORIGIN = np.zeros(3)
L_C = float(np.linalg.norm([L, W, H]))


def _locate(layout, t=None, *, distribution="uniform", points=CORNERS):
    p = np.array([x[1] for x in layout], float)
    N = np.array([x[2] for x in layout], float)
    t = np.full(len(layout), np.nan) if t is None else np.asarray(t, float)
    return locating.locate(
        grad_delta(p, N),
        [x[0] for x in layout],
        t,
        points,
        ORIGIN,
        planar=False,
        l_c=L_C,
        distribution=distribution,
    )


def _move(loc, d):
    return loc.sensitivity @ np.asarray(d, float)


def test_321_against_the_hand_calculation():
    loc = _locate(LAYOUT)
    assert loc.deterministic and loc.rank == 6 and loc.unconstrained == ()
    e = 7e-6
    # the end stop F proud by e pushes the part by exactly e along x
    np.testing.assert_allclose(_move(loc, [0, 0, 0, 0, 0, e]), [e, 0, 0, 0, 0, 0], atol=1e-18)
    # A and B (at y = -b) proud by e: the bottom tilts by e / span about x (span 2b) and
    # rises by e/2 at the centre
    np.testing.assert_allclose(
        _move(loc, [e, e, 0, 0, 0, 0]), [0, 0, e / 2, -e / (2 * b), 0, 0], atol=1e-18
    )
    # E (at x = +c) proud by e: the part turns about z by e / (2c) and moves e/2 along y
    np.testing.assert_allclose(
        _move(loc, [0, 0, 0, 0, e, 0]), [0, e / 2, 0, 0, 0, e / (2 * c)], atol=1e-18
    )
    # and in general every locator's contact point moves along its normal by its error
    d = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0]) * 1e-6
    p = np.array([x[1] for x in LAYOUT], float)
    N = np.array([x[2] for x in LAYOUT], float)
    u = point_displacements(_move(loc, d), p, ORIGIN)
    np.testing.assert_allclose(np.sum(u * N, axis=1), d, rtol=0, atol=1e-18)


def test_redundant_layout_is_least_squares():
    layout = [*LAYOUT, ("G", (a / 2, b, -H), (0, 0, 1)), ("K", (0, -W, H / 2), (0, 1, 0))]
    loc = _locate(layout)
    assert loc.deterministic and loc.jacobian.shape == (8, 6)
    rng = np.random.default_rng(3)
    d = rng.uniform(-5e-6, 5e-6, 8)
    q_ls = np.linalg.lstsq(loc.jacobian, d, rcond=None)[0]
    np.testing.assert_allclose(_move(loc, d), q_ls, rtol=1e-12, atol=1e-22)
    # errors that one rigid displacement explains are recovered exactly
    q0 = np.array([2e-6, -1e-6, 3e-6, 1e-5, -2e-5, 5e-6])
    np.testing.assert_allclose(_move(loc, loc.jacobian @ q0), q0, rtol=1e-12)


def test_missing_locators_name_the_free_motion():
    no_end = _locate(LAYOUT[:5])
    assert not no_end.deterministic and no_end.rank == 5
    assert no_end.unconstrained == ("translation along x",)
    assert no_end.sensitivity is None and no_end.worst_point_error is None
    # without the two back stops: free along y and about z
    no_back = _locate([*LAYOUT[:3], LAYOUT[5]])
    assert no_back.rank == 4 and len(no_back.unconstrained) == 2
    # three rest buttons in a line (y = -b): the part rocks about an axis along x
    three_in_line = _locate([LAYOUT[0], LAYOUT[1], ("C", (0, -b, -H), (0, 0, 1)), *LAYOUT[3:]])
    assert three_in_line.rank == 5
    assert three_in_line.unconstrained[0].startswith("rotation about x through")


def test_plate_analysis_locates_only_the_locators():
    fx = plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3)
    from dataclasses import replace

    tol = [5e-6, 5e-6, 5e-6, 8e-6, 8e-6, 10e-6]
    fx = tuple(replace(f, tolerance=t) for f, t in zip(fx[:6], tol)) + fx[6:]
    an = analyze(plate.fixture(fx))
    loc = an.locating
    assert loc is not None and loc.names == ("L1", "L2", "L3", "L4", "L5", "L6")
    assert loc.deterministic
    # the end stop L6 on -x: its error moves the part along x by exactly itself
    q = _move(loc, [0, 0, 0, 0, 0, 1e-6])
    np.testing.assert_allclose(q, [1e-6, 0, 0, 0, 0, 0], atol=1e-18)
    out = CliRunner().invoke(app, ["analyze", "fixtures/plate_321_clamps.yaml", "--json"])
    js = json.loads(out.stdout)["locating"]
    assert js["deterministic"] and js["rank"] == 6 and js["unconstrained"] == []
    want = {"R1": 5e-6, "R2": 5e-6, "R3": 5e-6, "B1": 5e-6, "B2": 5e-6, "E1": 1e-5}
    assert js["tolerances"] == pytest.approx(want, rel=1e-15)
    assert 0 < js["rms_point_error"] < js["worst_point_error"]
    text = CliRunner().invoke(app, ["analyze", "fixtures/plate_321_clamps.yaml"]).stdout
    assert "Locating: deterministic (rank 6); worst-case point error" in text


def _vertex_worst(loc, t, points):
    """Brute force: every vertex of the box (both signs), every point."""
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=len(t))))
    q = (signs * t) @ loc.sensitivity.T
    u = point_displacements(full_twist(q, False)[:, None, :], points, ORIGIN)
    return float(np.linalg.norm(u, axis=-1).max()), np.abs(q).max(axis=0)


@pytest.mark.parametrize("extra", [0, 2])
def test_worst_case_is_the_brute_force_maximum_and_never_exceeded(extra):
    layout = [*LAYOUT, ("G", (a / 2, b, -H), (0, 0, 1)), ("K", (0, -W, H / 2), (0, 1, 0))]
    layout = layout[: 6 + extra]
    rng = np.random.default_rng(11)
    t = rng.uniform(2e-6, 10e-6, len(layout))
    points = np.vstack([CORNERS, rng.uniform(-1, 1, (60, 3)) * [L, W, H]])
    loc = _locate(layout, t, points=points)
    worst, worst_q = _vertex_worst(loc, t, points)
    assert loc.worst_exact
    assert loc.worst_point_error == pytest.approx(worst, rel=1e-12)
    np.testing.assert_allclose(loc.worst_twist, worst_q, rtol=1e-12)
    d = rng.uniform(-1, 1, (5000, len(t))) * t
    u = point_displacements(full_twist(d @ loc.sensitivity.T, False)[:, None, :], points, ORIGIN)
    sampled = float(np.linalg.norm(u, axis=-1).max())
    assert sampled <= loc.worst_point_error * (1 + 1e-12)
    assert sampled >= 0.8 * loc.worst_point_error  # the bound is attained, not loose


def test_beyond_the_enumeration_limit_an_upper_bound_is_given(monkeypatch):
    t = np.full(6, 5e-6)
    exact = _locate(LAYOUT, t)
    monkeypatch.setattr(locating, "MAX_ENUMERATED", 3)
    bound = _locate(LAYOUT, t)
    assert not bound.worst_exact
    assert exact.worst_point_error <= bound.worst_point_error <= exact.worst_point_error * 6


@pytest.mark.parametrize("distribution", ["uniform", "normal"])
def test_rms_against_monte_carlo(distribution):
    """2e5 samples: the mean square of |u| has a relative standard error of ~0.3 %, so
    1.5 % is five standard errors."""
    t = np.array([5, 5, 5, 8, 8, 10]) * 1e-6
    loc = _locate(LAYOUT, t, distribution=distribution)
    rng = np.random.default_rng(5)
    n = 200_000
    if distribution == "uniform":
        d = rng.uniform(-1, 1, (n, 6)) * t
    else:
        d = rng.normal(0.0, 1.0, (n, 6)) * t / 3
    u = point_displacements(full_twist(d @ loc.sensitivity.T, False)[:, None, :], CORNERS, ORIGIN)
    rms = np.sqrt(np.mean(np.sum(u * u, axis=-1), axis=0))
    assert loc.rms_point_error == pytest.approx(rms.max(), rel=0.015)
    # each DOF's variance (the diagonal of the covariance), to the same statistics
    np.testing.assert_allclose(
        np.diag(loc.covariance), np.var(d @ loc.sensitivity.T, axis=0), rtol=0.015
    )
    # the exact formula at every corner, against the per-point covariance trace
    exact = locating.rms_point_errors(loc.covariance, CORNERS, ORIGIN, False)
    assert exact.max() == pytest.approx(loc.rms_point_error, rel=1e-14)


def test_planar_layout():
    """Two locators under a plate (y = -h, at x = +-a) and one at its left end (x = -l)."""
    pts = np.array([[-0.03, -0.01, 0], [0.03, -0.01, 0], [-0.05, 0.0, 0]])
    N = np.array([[0, 1.0, 0], [0, 1.0, 0], [1.0, 0, 0]])
    g = grad_delta(pts, N)[:, [0, 1, 5]]
    t = np.array([4e-6, 4e-6, 6e-6])
    corners = np.array([[x, y, 0] for x in (-0.05, 0.05) for y in (-0.01, 0.01)])
    loc = locating.locate(g, ["A", "B", "C"], t, corners, ORIGIN, planar=True, l_c=0.05)
    assert loc.deterministic and loc.rank == 3
    # the two bottom locators +e and -e: rotation e / a about z, no translation along y;
    # the end locator at y = 0 sees no x motion from it
    e = 1e-6
    np.testing.assert_allclose(loc.sensitivity @ [e, -e, 0], [0, 0, -e / 0.03], atol=1e-18)
    rng = np.random.default_rng(2)
    d = rng.uniform(-1, 1, (200_000, 3)) * t
    u = point_displacements(full_twist(d @ loc.sensitivity.T, True)[:, None, :], corners, ORIGIN)
    rms = np.sqrt(np.mean(np.sum(u * u, axis=-1), axis=0))
    assert loc.rms_point_error == pytest.approx(rms.max(), rel=0.015)
    signs = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))
    q = full_twist((signs * t) @ loc.sensitivity.T, True)
    brute = np.linalg.norm(point_displacements(q[:, None, :], corners, ORIGIN), axis=-1).max()
    assert loc.worst_point_error == pytest.approx(brute, rel=1e-12)
    free = locating.locate(g[:2], ["A", "B"], t[:2], corners, ORIGIN, planar=True, l_c=0.05)
    assert free.unconstrained == ("translation along x",)


def test_paper_grasp_without_roles_uses_every_fixel():
    an = analyze(load_fixture("fixtures/example7_two_fingers.yaml").fixture)
    assert an.locating.names == tuple(c.name for c in an.contacts)
    # two opposed fingers fix only the motion along their common normal
    assert an.locating.rank == 1 and not an.locating.deterministic


# ------------------------------------------------------------------------- check rules

PLATE_FILE = "fixtures/plate_321_clamps.yaml"


@pytest.mark.parametrize(
    "rules, passed",
    [
        ({"deterministic_location": True}, [True]),
        ({"max_locating_error": 25e-6}, [True]),
        ({"max_locating_error": 10e-6}, [False]),
        ({"deterministic_location": True, "max_locating_error": 1e-3}, [True, True]),
    ],
)
def test_check_rules(rules, passed):
    an = analyze(load_fixture(PLATE_FILE).fixture)
    results = evaluate(an, rules)
    assert [r.passed for r in results] == passed
    by = {r.rule: r for r in results}
    if "max_locating_error" in by:
        assert by["max_locating_error"].measured == pytest.approx(
            an.locating.worst_point_error, rel=1e-15
        )


def test_check_rules_fail_without_location_or_tolerances():
    from dataclasses import replace

    # two opposed fingers (Example 7): free along y and about z
    an = analyze(load_fixture("fixtures/example7_two_fingers.yaml").fixture)
    det, err = evaluate(an, {"deterministic_location": True, "max_locating_error": 1.0})
    assert not det.passed and det.measured == 1 and det.limit == 3
    assert "free: translation along y; rotation about z through the origin" in det.message
    assert not err.passed and err.measured is None and "unbounded" in err.message
    assert evaluate(an, {"deterministic_location": False})[0].passed
    fx = load_fixture(PLATE_FILE).fixture

    untoleranced = fx.replace(fixels=(replace(fx.fixels[0], tolerance=None),) + fx.fixels[1:])
    (r,) = evaluate(analyze(untoleranced), {"max_locating_error": 1.0})
    assert not r.passed and "no tolerance on R1" in r.message


def test_check_cli_flags():
    run = CliRunner().invoke
    ok = run(
        app, ["check", PLATE_FILE, "--deterministic-location", "--max-locating-error", "25 um"]
    )
    assert ok.exit_code == 0, ok.stdout
    bad = run(app, ["check", PLATE_FILE, "--max-locating-error", "10 um"])
    assert bad.exit_code == 1 and "max_locating_error" in bad.stdout
    usage = run(app, ["check", PLATE_FILE, "--max-locating-error", "10 N"])
    assert usage.exit_code == 2 and "--max-locating-error" in usage.stderr


# ---------------------------------------------------------------------------- file keys

FILE = """\
part:
  material: aluminium-6061
  shape: {type: box, size: [120 mm, 60 mm, 40 mm]}
locating_tolerance: 4 um
fixels:
  - {name: A, point: [-40 mm, -20 mm, -20 mm], tip: {radius: 6 mm}, material: steel-4140}
  - {name: B, point: [40 mm, -20 mm, -20 mm], tip: {radius: 6 mm}, material: steel-4140}
  - {name: C, point: [0, 20 mm, -20 mm], tip: {radius: 6 mm}, material: steel-4140}
  - {name: D, point: [-50 mm, -30 mm, 0], tip: {radius: 6 mm}, material: steel-4140}
  - {name: E, point: [50 mm, -30 mm, 0], tip: {radius: 6 mm}, material: steel-4140}
  - {name: F, point: [-60 mm, 0, 0], tip: {radius: 6 mm}, material: steel-4140, tolerance: 9 um}
  - {name: K, role: clamp, force: 500 N, point: [0, 0, 20 mm], tip: {radius: 6 mm},
     material: steel-4140}
requirements:
  deterministic_location: true
  max_locating_error: 50 um
"""


def test_tolerance_keys():
    doc = parse_fixture(FILE, filename="box.yaml")
    tol = [f.tolerance for f in doc.fixture.fixels]
    assert tol[6] is None
    np.testing.assert_allclose(tol[:6], [4e-6] * 5 + [9e-6], rtol=1e-15)
    assert doc.requirements == pytest.approx(
        {"deterministic_location": True, "max_locating_error": 50e-6}, rel=1e-15
    )


@pytest.mark.parametrize(
    "old, new, field, line",
    [
        ("material: steel-4140, tolerance: 9 um}", "material: steel-4140, tolerance: -9 um}",
         "fixels[5].tolerance", 11),
        ("locating_tolerance: 4 um", "locating_tolerance: 4 N", "locating_tolerance", 4),
        ("force: 500 N,", "force: 500 N, tolerance: 3 um,", "fixels[6].tolerance", 12),
        ("max_locating_error: 50 um", "max_locating_error: 50 kg",
         "requirements.max_locating_error", 16),
        ("deterministic_location: true", "deterministic_location: 3",
         "requirements.deterministic_location", 15),
    ],
)  # fmt: skip
def test_bad_tolerance_keys_are_located(old, new, field, line):
    assert old in FILE
    with pytest.raises(FixstiffError) as info:
        parse_fixture(FILE.replace(old, new), filename="box.yaml")
    err = info.value
    assert err.field == field
    assert err.location is not None and err.location.line == line


def test_model_refuses_a_clamp_tolerance():
    from dataclasses import replace

    fx = plate.fixels(plate.LOCATORS_321, plate.CLAMPS_3)
    with pytest.raises(FixtureError) as err:
        plate.fixture(fx[:6] + (replace(fx[6], tolerance=1e-6),) + fx[7:])
    assert err.value.field == "fixels[6].tolerance"
    with pytest.raises(FixtureError):
        plate.fixture((replace(fx[0], tolerance=float("nan")),) + fx[1:])
