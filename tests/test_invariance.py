"""Invariances of K (hypothesis, fixed seed): symmetry, change of body origin (adjoint),
rotation of the whole fixture, fixel order; plus Lemma 5.1 and gravity (Lemma 4.6)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from fixstiff.analysis import analyze
from fixstiff.errors import EquilibriumError
from fixstiff.geometry import contacts
from fixstiff.linalg import hat
from fixstiff.mechanics.overlap import finger_curvature_under_load
from fixstiff.mechanics.scaling import psi_split
from helpers.builders import spatial
from helpers.ellipsoid_grasp import AXES, PART, SEVEN, TIP
from helpers.exact_overlap import ellipsoid_surface

GEO = [ellipsoid_surface(AXES, np.asarray(d, float)) for d in SEVEN]


I3, ZERO = np.eye(3), np.zeros(3)


def fixture(R=I3, shift=ZERO, order=range(7), origin=ZERO, geo=GEO, preload=40.0, **kw):
    g = [geo[i] for i in order]
    return spatial(
        [R @ x[0] + shift for x in g],
        [R @ x[1] for x in g],
        [x[2] for x in g],
        [x[3] @ R.T for x in g],
        0.005,
        preload=preload,
        part_material=PART,
        tip_material=TIP,
        origin=R @ origin + shift,
        **kw,
    )


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


vec = st.lists(st.floats(-0.05, 0.05), min_size=3, max_size=3).map(np.array)
SETTINGS = settings(max_examples=15, deadline=None, derandomize=True)


@SETTINGS
@given(origin=vec)
def test_origin_change_transforms_by_adjoint(origin):
    K0 = analyze(fixture()).K
    K = analyze(fixture(origin=origin)).K
    # velocities about the new origin o: v_old = v_new + o x omega
    A = np.eye(6)
    A[:3, 3:] = hat(origin)
    assert rel(K, A.T @ K0 @ A) < 1e-10
    assert rel(K, K.T) < 1e-14


@SETTINGS
@given(rotvec=st.lists(st.floats(-3, 3), min_size=3, max_size=3), shift=vec)
def test_rotating_the_fixture_rotates_K(rotvec, shift):
    R = Rotation.from_rotvec(rotvec).as_matrix()
    K0 = analyze(fixture()).K
    K = analyze(fixture(R=R, shift=shift, origin=np.zeros(3))).K
    Rb = np.kron(np.eye(2), R)
    assert rel(K, Rb @ K0 @ Rb.T) < 1e-10


@SETTINGS
@given(order=st.permutations(list(range(7))))
def test_independent_of_fixel_order(order):
    a, b = analyze(fixture()), analyze(fixture(order=order))
    assert rel(a.K, b.K) < 1e-12
    assert [c.force for c in b.contacts] == pytest.approx(
        [a.contacts[i].force for i in order], rel=1e-10
    )


def test_lemma_5_1_split():
    an = analyze(fixture())
    cs = contacts.build(an.fixture)
    delta = np.array([c.overlap for c in an.contacts])
    L_Abar = finger_curvature_under_load(cs.L_A, cs.N, delta)
    pa, pb = psi_split(cs.p, cs.N, L_Abar, cs.L_B, an.scaling)
    assert rel(pa + pb, an.psi) < 1e-10
    assert np.linalg.eigvalsh(pa).min() >= -1e-12 * np.abs(pa).max()
    # ||Psi_b|| = O(max(delta_c ||L_A||, delta_c ||L_B||, delta_c / l_c))
    bound = an.margins.first_order_rhs
    assert np.linalg.norm(pb, 2, axis=(1, 2)).max() <= 10 * bound
    assert an.K2_scaled == pytest.approx(np.einsum("k,kij->ij", an.preload.gamma, an.psi))


def test_gravity_hessian_and_balance():
    """Lemma 4.6: D^2 U = m g [[O, O], [O, (e_hat p_cm_hat)_s]]; the weight joins the
    equilibrium as a finger of known force."""
    m, g = 2.0, np.array([0.0, 0.0, -9.81])
    cm = np.array([0.01, -0.005, 0.02])
    base = fixture()
    part = base.part
    from dataclasses import replace

    fx = base.replace(part=replace(part, mass=m, center_of_mass=cm), gravity=g, preload=400.0)
    an = analyze(fx)
    e = np.array([0, 0, 1.0])
    D = 9.81 * m * 0.5 * (hat(e) @ hat(cm) + (hat(e) @ hat(cm)).T)
    assert rel(an.K_gravity[3:, 3:], D) < 1e-14 and not an.K_gravity[:3].any()
    W = np.array([np.r_[c.normal, np.cross(c.point, c.normal)] for c in an.contacts]).T
    weight = np.r_[m * g, np.cross(cm, m * g)]
    residual = W @ an.preload.forces + weight
    assert np.abs(residual).max() < 1e-10 * an.preload.total
    assert an.preload.total == pytest.approx(400.0, rel=1e-12)


def test_no_positive_equilibrium_is_named():
    # three of the seven contacts alone cannot balance with positive forces
    fx = fixture(order=range(3), preload=10.0)
    with pytest.raises(EquilibriumError, match="no equilibrium"):
        analyze(fx)


def test_non_essential_grasp_asks_for_measured_forces():
    g = GEO + [ellipsoid_surface(AXES, np.array([0.1, -1.0, 0.2]))]
    fx = fixture(order=range(len(g)), geo=g, preload=10.0)
    with pytest.raises(EquilibriumError, match="not essential") as err:
        analyze(fx)
    assert "forces" in err.value.hint
    # measured forces in equilibrium are accepted, with the non-essential note
    W = np.array([np.r_[x[1], np.cross(x[0], x[1])] for x in g]).T
    n1 = np.r_[analyze(fixture()).preload.forces, 0.0]
    v2 = np.linalg.svd(W)[2][-2:].T
    v2 = v2 @ np.linalg.lstsq(v2, np.eye(8)[7], rcond=None)[0]  # null vector, 8th = 1
    F = n1 + 0.5 * min(n1[:7].min() / np.abs(v2[:7]).max(), 1.0) * v2 * np.sign(v2[7])
    assert F.min() > 0 and np.abs(W @ F).max() < 1e-9
    an = analyze(fx.replace(preload=None, forces=F))
    assert any("non-essential" in w for w in an.warnings)
    assert an.preload.forces == pytest.approx(F)
    F[0] *= 1.2  # not balanced: refused with the residual named
    with pytest.raises(EquilibriumError, match="not in equilibrium"):
        analyze(fx.replace(preload=None, forces=F))
