"""Every shipped example (fixstiff/examples, linked from fixtures/) is analysed and its
numbers checked against the paper's closed forms or an independent reference."""

from pathlib import Path

import numpy as np
import pytest

from fixstiff.analysis import analyze
from fixstiff.io.fixture_file import load_fixture
from helpers.exact_overlap import energy, fd_hessian

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


def run(name, **overrides):
    doc = load_fixture(EXAMPLES / f"{name}.yaml", overrides=overrides or None)
    return analyze(doc.fixture)


def rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max()


def test_fixtures_dir_mirrors_the_package_examples():
    shipped = sorted(p.name for p in EXAMPLES.glob("*.yaml"))
    assert shipped and sorted(p.name for p in FIXTURES.glob("*.yaml")) == shipped
    for p in FIXTURES.glob("*.yaml"):
        assert p.resolve() == (EXAMPLES / p.name).resolve()


def test_example4():
    an = run("example4_triangle")
    fp, delta, f_T = an.contacts[0].stiffness, an.contacts[0].overlap, an.preload.total
    rho, r_A = 0.02, 0.005
    # the file's coordinates are rounded to 1 nm: closed forms hold to ~1e-7
    assert [c.force for c in an.contacts] == pytest.approx([10.0] * 3, rel=1e-7)
    assert rel(an.K1, 1.5 * fp * np.diag([1, 1, 0])) < 1e-7
    assert rel(an.K2, np.diag([0, 0, f_T * (rho + r_A - delta)])) < 1e-7
    assert an.stability.cls == "second-order-stable"
    assert an.softest_mode == "rotation about z through the origin"


def test_example5_reproduces_table1_t099():
    an = run("example5_curved_triangle")
    # Table I / Example 6 text: K~ = diag(1.047, 1.047, 1.067) (xi_R within rounding)
    assert np.diag(an.K_scaled)[:2] == pytest.approx([1.047, 1.047], abs=5e-4)
    assert an.K_scaled[2, 2] == pytest.approx(1.067, abs=0.01)
    assert an.contacts[0].chi == pytest.approx(0.899, abs=0.01)
    assert an.stability.cls == "second-order-stable"
    assert any("Hertz assumptions violated" in w for w in an.warnings)


def test_example7():
    an = run("example7_two_fingers")
    rho, r_A, r_B = 0.03, 0.01, 0.04**2 / 0.03
    delta, dc = an.contacts[0].overlap, an.scaling.delta_c
    assert an.contacts[0].part_radii[0] == pytest.approx(r_B, rel=1e-12)
    assert rel(an.K1_scaled, np.diag([2, 0, 0])) < 1e-12
    rAbar = r_A - delta
    expect = -dc / (rAbar + r_B) * np.diag([0, 1, (rho + rAbar) * (rho - r_B) / rho**2])
    assert rel(an.K2_scaled, expect) < 1e-9
    assert an.stability.cls == "unstable" and an.K_scaled[2, 2] > 0
    assert "translation along y" in an.stability.reason


def test_example8():
    an = run("example8_square_plate")
    a, r_A, tau = 0.05, 0.005, 2.0
    fp, delta, f_T = an.contacts[0].stiffness, an.contacts[0].overlap, an.preload.total
    assert rel(an.K1, fp * np.diag([2, 2, 4 * a**2])) < 1e-12
    exact = np.sqrt(2) * a * tau / (4 * a**2 * fp + f_T * (r_A - delta + a))
    assert an.loads[0].max_point_deflection == pytest.approx(exact, rel=1e-12)
    assert an.loads[0].max_point_deflection == pytest.approx(
        np.sqrt(2) / (4 * a) * tau / fp, rel=1e-2
    )


def test_example9_model_dependence():
    hz = run("example9_four_fingers")
    ln = run("example9_four_fingers", model="linear")
    assert hz.stability.cls == "first-order-stable"
    assert ln.stability.cls == "unstable" and ln.stability.curvature_destabilised
    assert ln.contacts[0].overlap == pytest.approx(hz.contacts[0].overlap, rel=1e-6)


def test_block_321_with_gravity():
    an = run("block_321_clamp")
    assert an.stability.cls == "first-order-stable"
    assert an.preload.total == pytest.approx(500.0, rel=1e-12)
    assert min(c.force for c in an.contacts) > 0
    # equilibrium with the weight (Section IV-D)
    W = np.array([np.r_[c.normal, np.cross(c.point, c.normal)] for c in an.contacts]).T
    g = np.r_[0, 0, -9.81 * 1.884, 0, 0, 0]
    assert np.abs(W @ an.preload.forces + g).max() < 1e-9 * an.preload.total
    assert not an.warnings  # realistic design: no yield, Hertz valid
    assert 1e-6 < an.worst_load.max_point_deflection < 2e-5


def test_housing_against_finite_differences():
    """The analytic-ellipsoid housing: K against the FD Hessian of the exact energy."""

    from fixstiff.geometry import contacts

    an = run("housing_7fixel")
    assert an.stability.cls == "first-order-stable"
    axes = np.array([0.06, 0.04, 0.03])
    p = np.array([c.point for c in an.contacts])
    N = np.array([c.normal for c in an.contacts])
    delta = np.array([c.overlap for c in an.contacts])
    r = np.array([c.tip_radii[0] for c in an.contacts])
    assert r == pytest.approx(np.full(7, 0.015))
    law = contacts.build(an.fixture).law
    h = 0.05 * delta.min()
    H = fd_hessian(
        lambda q: energy(q, p - N * (r - delta)[:, None], r, axes, law.c, law.p),
        np.zeros(6),
        np.r_[np.full(3, h), np.full(3, h / 0.06)],
    )
    d = np.sqrt(np.outer(np.diag(an.K), np.diag(an.K)))
    assert np.max(np.abs(an.K - H) / d) < 1e-4


def test_shipped_requirements_pass():
    from fixstiff.check import check_paths

    report = check_paths(
        [
            str(EXAMPLES / n)
            for n in ("block_321_clamp.yaml", "housing_7fixel.yaml", "housing_mesh.yaml")
        ]
    )
    assert report.exit_code == 0
    assert sum(len(f.results) for f in report.files) == 16


def test_degenerate_softest_mode_is_described_canonically():
    # Example 8's K~ = diag(2, 2, ~4): x and y are equally soft; eigh's basis of that plane
    # is round-off (it differs between machines), the reported mode is not
    from fixstiff.mechanics.stability import softest_vector

    lam = np.array([2.0, 2.0 * (1 + 1e-15), 4.0])
    for angle in (0.0, 0.3, 1.2, np.pi / 2):
        c, s = np.cos(angle), np.sin(angle)
        vec = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        assert np.allclose(softest_vector(lam, vec), [1.0, 0.0, 0.0], atol=1e-15)
    # a distinct smallest eigenvalue keeps its own eigenvector
    vec = np.eye(3)[:, [1, 0, 2]]
    assert np.array_equal(softest_vector(np.array([1.0, 2.0, 4.0]), vec), vec[:, 0])
    assert run("example8_square_plate").softest_mode == "translation along x"


def test_block_on_pads_and_pins_passes_its_requirements():
    """The catalogue 3-2-1 block on rectangular rest pads and cylindrical pins: every
    requirement passes, the pins' pressures are the line contacts' (docs/equations.md
    "Line contacts"), and every pad and pin keeps its edges down under both loads."""
    from fixstiff.check import check_paths

    report = check_paths([str(EXAMPLES / "block_on_pads_and_pins.yaml")])
    assert report.exit_code == 0
    assert sum(len(f.results) for f in report.files) == 8
    an = run("block_on_pads_and_pins")
    assert [c.tip_type for c in an.contacts[:6]] == ["pad"] * 3 + ["cylinder"] * 3
    assert all(c.pressure_ratio is not None for c in an.contacts[3:6])
    for d in an.loads:
        assert np.all(d.pad_tilt_margin[:6] > 0)
