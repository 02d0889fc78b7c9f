"""The paper's closed-form examples (Lin, Burdick, Rimon 2004), Section V-C to VII.

Each test builds the example's contacts explicitly and compares fixstiff's matrices with
the closed forms printed in the paper (or derived from eq. 11 where docs/equations.md
(Errata) says the print is garbled).  Tolerances: 1e-12 relative where the closed form is exact.
"""

import numpy as np
import pytest
from scipy.optimize import brentq

from fixstiff.analysis import analyze
from helpers.builders import RIGID, STEEL, planar, slab_as_3d, unit
from helpers.paper_examples import four_finger, square_plate, triangle

REL = 1e-12


def close(a, b, rel=REL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = max(np.abs(b).max(), 1e-300)
    return np.abs(a - b).max() <= rel * scale


# ----------------------------------------------------------------------------- Example 4
@pytest.mark.parametrize("curvature", ["exact", "undeformed"])
def test_example4_triangle_is_second_order_stable(curvature):
    rho, r_A, f_T = 0.02, 0.005, 30.0
    an = analyze(triangle(rho, r_A, f_T, curvature=curvature))
    fp = an.contacts[0].stiffness
    an = analyze(triangle(rho, r_A, f_T, curvature=curvature, k_c=1.5 * fp))
    delta, dc = an.contacts[0].overlap, an.scaling.delta_c
    assert close(an.K1_scaled, np.diag([1, 1, 0]))
    # K~2 = diag(0, 0, delta_c (rho + r_A) / (4 rho^2)); with L_Abar, r_A -> r_A - delta
    r = r_A - delta if curvature == "exact" else r_A
    assert close(an.K2_scaled, np.diag([0, 0, dc * (rho + r) / (4 * rho**2)]))
    assert an.stability.cls == "second-order-stable"
    assert an.softest_mode == "rotation about z through the origin"


# ----------------------------------------------------------------------------- Example 5
L_C = 1.0
R_B = -3 * L_C
RHO5 = 0.5 * (np.sqrt(4 * R_B**2 - 3 * L_C**2) - 2 * abs(R_B) + L_C)
TABLE_I = {  # t: (chi, xi_T, xi_R, sqrt(ab)/r_A, sqrt(ab)/l_c) -- E5: "a" is sqrt(ab)
    0.95: (0.122, 0.007, 0.161, 0.049, 0.140),
    0.96: (0.164, 0.010, 0.213, 0.053, 0.152),
    0.97: (0.237, 0.014, 0.304, 0.058, 0.168),
    0.98: (0.393, 0.022, 0.491, 0.066, 0.193),
    0.99: (0.899, 0.047, 1.067, 0.081, 0.240),
}


def curved_triangle(t, f_T, k_c=None):
    angles = [270, 30, 150]
    return planar(
        [RHO5 * unit(a) for a in angles],
        [-unit(a) for a in angles],
        R_B,
        t * abs(R_B),
        preload=f_T,
        l_c=L_C,
        k_c=k_c,
    )


def example5_row(t, f_T):
    fp = analyze(curved_triangle(t, f_T)).contacts[0].stiffness
    an = analyze(curved_triangle(t, f_T, k_c=1.5 * fp))
    c = an.contacts[0]
    ab = np.sqrt(np.prod(c.semi_axes))
    return an, np.array(
        [c.chi, an.K2_scaled[0, 0], an.K2_scaled[2, 2], ab / (t * abs(R_B)), ab / L_C]
    )


def test_example5_geometry():
    assert RHO5 == pytest.approx(0.3723, abs=5e-5)


@pytest.mark.parametrize("t", sorted(TABLE_I))
def test_example5_table1_within_rounding(t):
    """Table I gives xi_T to 3 decimals, so the preload is known only to that precision
    (E5-E7 of docs/equations.md): for xi_T at both ends of its rounding interval, the other
    columns must bracket the tabulated values (each +- its own rounding of 0.0005)."""
    table = np.array(TABLE_I[t])

    def f_T_for(xi_T):
        return np.exp(
            brentq(
                lambda s: example5_row(t, np.exp(s))[1][1] - xi_T,
                np.log(1e3),
                np.log(1e10),
                xtol=1e-12,
            )
        )

    lo = example5_row(t, f_T_for(table[1] - 0.0005))[1]
    hi = example5_row(t, f_T_for(table[1] + 0.0005))[1]
    low, high = np.minimum(lo, hi) - 0.0005, np.maximum(lo, hi) + 0.0005
    # chi (col 0), xi_R (2), sqrt(ab)/l_c (4): the columns the issue names
    for col in (0, 2, 4):
        assert low[col] <= table[col] <= high[col], (col, lo[col], hi[col], table[col])
    an = example5_row(t, f_T_for(table[1]))[0]
    assert close(an.K1_scaled, np.diag([1, 1, 0]))
    assert an.stability.cls == "second-order-stable"


def test_example5_xi_R_formula_from_eq11():
    # E7: xi_R = 2 xi_T (r_Abar + rho)(|r_B| + rho) / l_c^2 (not the printed form)
    t = 0.99
    an, row = example5_row(t, 2e7)
    r_Abar = t * abs(R_B) - an.contacts[0].overlap
    assert row[2] == pytest.approx(
        2 * row[1] * (r_Abar + RHO5) * (abs(R_B) + RHO5) / L_C**2, rel=1e-12
    )


# ----------------------------------------------------------------------------- Example 7
def two_finger(rho, r_B, r_A, f_T, k_c=None, model="hertz", stiffness=None):
    return planar(
        [[-rho, 0], [rho, 0]],
        [[1, 0], [-1, 0]],
        r_B,
        r_A,
        preload=f_T,
        l_c=rho,
        k_c=k_c,
        model=model,
        stiffness=stiffness,
        part_material=STEEL,
        tip_material=STEEL,
    )


@pytest.mark.parametrize("r_B", [0.5 * 0.03, 2.0 * 0.03])
def test_example7_two_fingers(r_B):
    rho, r_A, f_T = 0.03, 0.01, 50.0
    fp = analyze(two_finger(rho, r_B, r_A, f_T)).contacts[0].stiffness
    an = analyze(two_finger(rho, r_B, r_A, f_T, k_c=fp))
    delta, dc = an.contacts[0].overlap, an.scaling.delta_c
    rAbar = r_A - delta
    assert close(an.K1_scaled, np.diag([2, 0, 0]))
    expected = -dc / (rAbar + r_B) * np.diag([0, 1, (rho + rAbar) * (rho - r_B) / rho**2])
    assert close(an.K2_scaled, expected)
    # stable in rotation iff r_B > rho; always unstable in y
    assert (an.K_scaled[2, 2] > 0) == (r_B > rho)
    assert an.stability.cls == "unstable"
    assert "translation along y" in an.stability.reason or r_B < rho


def test_example7_continued_and_9_matrix_forms():
    phi, r_B, r_A, c, f_T, l_c = np.radians(3.0), 0.05, 0.01, 0.02, 100.0, 0.04
    fp = analyze(four_finger(phi, r_B, r_A, c, f_T)).contacts[0].stiffness
    an = analyze(four_finger(phi, r_B, r_A, c, f_T, k_c=2 * fp))
    s2, c2 = np.sin(phi) ** 2, np.cos(phi) ** 2
    assert close(an.K1_scaled, 2 * np.diag([c2, s2, (c / l_c) ** 2 * s2]))
    delta = an.contacts[0].overlap
    rAbar = r_A - delta
    rho = r_B - c * np.cos(phi)
    assert close([-an.contacts[0].point[:2] @ an.contacts[0].normal[:2]], [rho])
    k_c = an.scaling.k_c
    expected = -(f_T / (k_c * (rAbar + r_B))) * np.diag(
        [s2, c2, -(rAbar + rho) * (r_B - rho) / l_c**2]
    )
    assert close(an.K2_scaled, expected)


def test_example9_interval_where_hertz_stable_and_linear_unstable():
    """At equal overlap delta (the paper's comparison), K_yy ~ m' sin^2 phi -
    delta cos^2 phi / (r_Abar + r_B) with m' = 3/2 (Hertz) and 1 (linear), eq. (18)."""
    r_B, r_A, c = 0.05, 0.01, 0.02
    f_T = 2000.0
    probe = analyze(four_finger(np.radians(2), r_B, r_A, c, f_T))
    delta, F = probe.contacts[0].overlap, probe.contacts[0].force
    kappa = F / delta  # secant: same overlap
    lo = np.arctan(np.sqrt(delta / (1.5 * (r_A - delta + r_B))))
    hi = np.arctan(np.sqrt(delta / (r_A - delta + r_B)))
    for phi in np.linspace(lo, hi, 7)[1:-1]:
        hz = analyze(four_finger(phi, r_B, r_A, c, f_T))
        ln = analyze(four_finger(phi, r_B, r_A, c, f_T, model="linear", stiffness=kappa))
        assert hz.contacts[0].overlap == pytest.approx(ln.contacts[0].overlap, rel=1e-9)
        assert hz.stability.cls == "first-order-stable"
        assert ln.stability.cls == "unstable" and ln.stability.curvature_destabilised
    # outside the interval both models agree
    for phi, verdict in ((0.5 * lo, "unstable"), (2 * hi, "first-order-stable")):
        hz = analyze(four_finger(phi, r_B, r_A, c, f_T))
        ln = analyze(four_finger(phi, r_B, r_A, c, f_T, model="linear", stiffness=kappa))
        assert hz.stability.cls == ln.stability.cls == verdict


# ----------------------------------------------------------------------------- Example 8
@pytest.mark.parametrize("model", ["hertz", "linear"])
def test_example8_deflection(model):
    a, r_A, tau = 0.05, 0.005, 2.0
    kappa = 5e7
    results = []
    for f_T in (100.0, 800.0):
        an = analyze(square_plate(a, r_A, f_T, model=model, stiffness=kappa, tau=tau))
        fp = an.contacts[0].stiffness
        assert close(an.K1, fp * np.diag([2, 2, 4 * a**2]))
        delta = an.contacts[0].overlap
        # K2 = diag(0, 0, f_T (r_A - delta + a)): flat faces, eq. (11) with r_B = inf
        assert close(an.K2, np.diag([0, 0, f_T * (r_A - delta + a)]))
        d = an.loads[0].max_point_deflection
        exact = np.sqrt(2) * a * tau / (4 * a**2 * fp + f_T * (r_A - delta + a))
        assert d == pytest.approx(exact, rel=1e-12)
        # the paper neglects K2 (Prop. 5.2): Delta = sqrt(2)/(4a) tau / f'
        assert d == pytest.approx(np.sqrt(2) / (4 * a) * tau / fp, rel=5 * delta / a)
        results.append((f_T, d, fp))
    (f1, d1, fp1), (f2, d2, fp2) = results
    if model == "hertz":  # Delta ~ F^(-1/3) through f' (K1 part exactly)
        assert fp1 / fp2 == pytest.approx((f1 / f2) ** (1 / 3), rel=1e-12)
        assert d2 < 0.6 * d1
    else:  # linear: f' = kappa, deflection independent of preload
        assert fp1 == fp2 == kappa
        assert d2 == pytest.approx(d1, rel=1e-4)


# ------------------------------------------------------------------ Nguyen's formula (12)
def test_nguyen_linear_point_fingers_eq12():
    """Example 3: point fingers (r_A << r_B) and linear springs give eq. (12)."""
    angles = np.array([10.0, 100.0, 190.0, 280.0])
    r_B = np.array([0.04, 0.06, 0.05, 0.07])
    pts = np.array([[0.045, 0.011], [-0.004, 0.05], [-0.05, -0.006], [0.01, -0.048]])
    nrm = np.array([-unit(a) for a in angles])
    kappa = np.array([1e6, 2e6, 1.5e6, 1.2e6])
    r_A = 1e-7 * r_B.min()
    fx = planar(pts, nrm, r_B, r_A, model="linear", stiffness=kappa, preload=1e-8)
    an = analyze(fx)
    F = np.array([c.force for c in an.contacts])
    delta = F / kappa
    eta = pts[:, 0] * nrm[:, 1] - pts[:, 1] * nrm[:, 0]
    rho = -np.sum(pts * nrm, axis=1)
    JN = np.stack([nrm[:, 1], -nrm[:, 0]], axis=1)
    K1 = sum(
        kappa[i]
        * np.block(
            [
                [np.outer(nrm[i], nrm[i]), eta[i] * nrm[i][:, None]],
                [eta[i] * nrm[i][None, :], np.array([[eta[i] ** 2]])],
            ]
        )
        for i in range(4)
    )
    K2 = sum(
        kappa[i]
        * delta[i]
        / r_B[i]
        * np.block(
            [
                [np.outer(nrm[i], nrm[i]) - np.eye(2), -rho[i] * JN[i][:, None]],
                [-rho[i] * JN[i][None, :], np.array([[rho[i] * (r_B[i] - rho[i])]])],
            ]
        )
        for i in range(4)
    )
    assert close(an.K1, K1)
    assert close(an.K2, K2, rel=1e-6)  # O(r_A / r_B) + O(delta / r_A)


# ------------------------------------------------------- planar = 3-D restricted to a slab
@pytest.mark.parametrize("r_B", [np.inf, -3.0, 0.7])
def test_planar_equals_3d_slab(r_B):
    angles = [270, 30, 150]
    fx = planar(
        [RHO5 * unit(a) for a in angles],
        [-unit(a) for a in angles],
        r_B,
        2.5,
        preload=5e6,
        l_c=1.0,
        tip_material=RIGID,
    )
    p, s = analyze(fx), analyze(slab_as_3d(fx))
    idx = np.ix_([0, 1, 5], [0, 1, 5])
    for a, b in ((p.K, s.K[idx]), (p.K1, s.K1[idx]), (p.K2, s.K2[idx])):
        assert close(a, b, rel=1e-11)
    assert [c.overlap for c in p.contacts] == pytest.approx(
        [c.overlap for c in s.contacts], rel=1e-14
    )
