"""Contact models (eq. 2, Example 1, Kao's power law), the neutral class, gravity-fixed
forces, and the numbers behind Proposition 5.2 / 7.2."""

from dataclasses import replace

import numpy as np
import pytest

from fixstiff.analysis import analyze
from fixstiff.errors import ContactError
from fixstiff.geometry.shapes import Sphere
from fixstiff.mechanics.contact_models import StiffnessLaw, linear, power
from fixstiff.model import Fixel, Fixture, Part, Tip
from helpers.builders import STEEL, planar, spatial, unit
from helpers.paper_examples import four_finger, triangle


@pytest.mark.parametrize(
    "law",
    [
        linear([2e6, 3e6]),
        power([1e9, 5e10], [1.5, 2.0]),
        StiffnessLaw(np.array([7e9]), np.array([1.5])),
    ],
)
def test_stiffness_law_roundtrip_and_derivative(law):
    delta = np.array([1e-6, 3e-5])[: law.c.size]
    F = law.f(delta)
    assert law.finv(F) == pytest.approx(delta, rel=1e-14)
    h = 1e-6 * delta
    fd = (law.f(delta + h) - law.f(delta - h)) / (2 * h)
    assert law.df(delta) == pytest.approx(fd, rel=1e-8)
    fd_energy = (law.energy(delta + h) - law.energy(delta - h)) / (2 * h)
    assert fd_energy == pytest.approx(F, rel=1e-8)


def test_bad_laws_refused():
    with pytest.raises(ContactError):
        power([1e9], [0.5])
    with pytest.raises(ContactError):
        linear([-1.0])


def test_power_law_model_scales_K1_by_p():
    """Eq. (16): with F = c delta^p, K = c delta^(p-1) (p C1 + delta C2)."""
    rho, r_A = 0.02, 0.005
    base = triangle(rho, r_A, 30.0)
    kao = base.replace(
        model="power", fixels=tuple(replace(f, stiffness=(2e9, 2.0)) for f in base.fixels)
    )
    an = analyze(kao)
    delta = (10.0 / 2e9) ** 0.5
    assert an.contacts[0].overlap == pytest.approx(delta, rel=1e-14)
    assert an.contacts[0].stiffness == pytest.approx(2 * 2e9 * delta, rel=1e-14)


def test_sphere_held_by_frictionless_points_is_neutral():
    """Spin about the centre is free: every normal passes through it."""
    dirs = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3)
    R = 0.03
    fixels = tuple(Fixel(f"F{i}", R * d, Tip.sphere(0.005), STEEL) for i, d in enumerate(dirs))
    fx = Fixture(part=Part(material=STEEL, shape=Sphere(R)), fixels=fixels, preload=40.0)
    an = analyze(fx)
    assert an.stability.cls == "neutral"
    assert np.sum(np.abs(an.stability.eigenvalues) <= an.stability.zero_tol) == 3
    assert an.softest_mode.startswith("rotation about") and "through the origin" in an.softest_mode
    assert "free" in an.stability.reason


def test_gravity_alone_fixes_the_forces():
    """Three vertical supports under a block's weight (Section IV-D): f_T = m g.  Without
    lateral locators the frictionless block is unstable: tilted, the support reactions
    tilt with the face and push it sideways (K couples x with ry while K_xx = 0)."""
    pts = [[-0.03, -0.02, 0], [0.03, -0.02, 0], [0.0, 0.03, 0]]
    N = [[0, 0, 1.0]] * 3
    flat = [[np.inf, np.inf]] * 3
    dirs = [[[1, 0, 0], [0, 1, 0]]] * 3
    fx = spatial(pts, N, flat, dirs, 0.01, preload=99.0, part_material=STEEL, tip_material=STEEL)
    fx = fx.replace(
        part=replace(fx.part, mass=2.0, center_of_mass=np.array([0, 0, 0.02])),
        gravity=np.array([0, 0, -9.81]),
    )
    an = analyze(fx)
    assert an.preload.source == "gravity"
    assert an.preload.total == pytest.approx(2.0 * 9.81, rel=1e-12)
    assert any("ignored" in w for w in an.warnings)
    assert an.stability.cls == "unstable"
    assert an.K[0, 0] == 0 and an.K[0, 4] == pytest.approx(-an.preload.total, rel=1e-12)


def test_margin_bounds_lambda_min_of_K1():
    """Appendix B: lambda_min(K~1) >= sigma_min^2(Gamma) min f'_i / k_c (left of eq. 15)."""
    for phi in (3.0, 20.0):
        fx = four_finger(np.radians(phi), 0.05, 0.01, 0.02, 100.0)
        an = analyze(fx)
        lam1 = np.linalg.eigvalsh(an.K1_scaled)[0]
        assert lam1 > 0
        assert an.margins.first_order_lhs <= lam1 * (1 + 1e-12) + 1e-15
        # the value itself: sigma_min^2(Gamma) min f'_i / k_c, Gamma = diag(I, I/l_c) grad^T
        l_c = an.scaling.l_c
        grads = np.array(
            [
                np.r_[-c.normal[:2], -(c.point[0] * c.normal[1] - c.point[1] * c.normal[0]) / l_c]
                for c in an.contacts
            ]
        ).T
        s_min = np.linalg.svd(grads, compute_uv=False)[-1]
        f_min = min(c.stiffness for c in an.contacts)
        assert an.margins.first_order_lhs == pytest.approx(
            s_min**2 * f_min / an.scaling.k_c, rel=1e-12
        )


def test_proposition_7_2_number_for_example4():
    """Example 4: the first-order null motion is rotation; U^T K~2^0 U is K~2 with
    delta_i = 0, i.e. delta_c (rho + r_A) / (4 rho^2)."""
    rho, r_A, f_T = 0.02, 0.005, 30.0
    fp = analyze(triangle(rho, r_A, f_T)).contacts[0].stiffness
    an = analyze(triangle(rho, r_A, f_T, k_c=1.5 * fp))
    dc = an.scaling.delta_c
    assert an.margins.null_curvature == pytest.approx(dc * (rho + r_A) / (4 * rho**2), rel=1e-9)
    assert an.margins.null_curvature > (dc / (2 * rho)) ** 2  # Prop. 7.2 holds


def test_example2_three_finger_forces():
    """Example 2: gamma_i proportional to N_{i+1} x N_{i+2} (2-D cross product), for
    three fingers whose normals meet at one point."""

    angles = np.array([80.0, 200.0, 310.0])
    centre = np.array([0.004, -0.002])
    pts = [centre - 0.03 * unit(a) for a in angles]
    N = np.array([unit(a) for a in angles])
    an = analyze(
        planar(pts, N, np.inf, 0.005, preload=12.0, part_material=STEEL, tip_material=STEEL)
    )
    a, b = N[[1, 2, 0]], N[[2, 0, 1]]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    assert an.preload.gamma == pytest.approx(cross / cross.sum(), rel=1e-12)
    assert an.preload.forces.sum() == pytest.approx(12.0, rel=1e-14)
    two = analyze(
        planar(
            [[-0.01, 0], [0.01, 0]],
            [[1, 0], [-1, 0]],
            0.02,
            0.005,
            preload=8.0,
            part_material=STEEL,
            tip_material=STEEL,
        )
    )
    assert two.preload.gamma == pytest.approx([0.5, 0.5], rel=1e-14)


def test_library_vectors_are_checked():
    from fixstiff.errors import GeometryError
    from fixstiff.model import Load

    fx = triangle(0.02, 0.005, 30.0)
    with pytest.raises(GeometryError, match="3 components"):
        analyze(fx.replace(loads=(Load("bad", np.zeros(6)),)))
    with pytest.raises(GeometryError, match="gravity"):
        analyze(fx.replace(gravity=np.array([0.0, -9.81])))
    part = replace(fx.part, mass=1.0)
    an = analyze(fx.replace(part=part, gravity=np.array([0.0, 0.0, -9.81])))
    assert any("carried by the supporting plane" in w for w in an.warnings)
    assert not an.K_gravity.any()


def test_planar_measured_forces_weigh_x_and_y_alike():
    """A 0.2 N imbalance along x or along y is the same residual (torques alone over l_c)."""
    base = four_finger(np.radians(20), 0.05, 0.01, 0.02, 40.0)
    F = analyze(base).preload.forces
    res = []
    for axis in (0, 1):
        W = np.array([f.normal[:2] for f in base.fixels]).T
        dF = np.linalg.lstsq(W, 0.2 * np.eye(2)[axis], rcond=None)[0]
        an = analyze(base.replace(preload=None, forces=F + dF))
        res.append(an.preload.residual)
    assert res[0] == pytest.approx(res[1], rel=1e-9)


@pytest.mark.parametrize(
    "tip, part, needle",
    [
        (0.01, -0.005, "not positive definite"),  # a 10 mm tip in a 5 mm cavity
        (np.inf, np.inf, "line or area contact"),
    ],
)
def test_3d_linear_model_needs_point_contacts(tip, part, needle):
    """Eq. (9) needs positive-definite relative curvature whatever the stiffness law."""
    pts = [[-0.01, 0, 0], [0.01, 0, 0]]
    N = [[1.0, 0, 0], [-1.0, 0, 0]]
    dirs = [[[0, 1, 0], [0, 0, 1]]] * 2
    fx = spatial(
        pts,
        N,
        [[part, part]] * 2,
        dirs,
        0.01,
        model="linear",
        stiffness=1e7,
        part_material=STEEL,
        tip_material=STEEL,
    )
    fx = fx.replace(fixels=tuple(replace(f, tip=Tip.sphere(tip)) for f in fx.fixels))
    with pytest.raises(ContactError, match=needle):
        analyze(fx)
