"""K = K1 + K2 against an independent central-difference Hessian of the exact elastic
energy (eq. 5) of sphere-tipped fingers on an ellipsoid (docs/equations.md, Errata).
Tolerance: 1e-4 relative, per entry against sqrt(|K_ii K_jj|) (the matrix mixes N/m, N
and N·m/rad)."""

import numpy as np
import pytest

from fixstiff.analysis import analyze
from helpers.builders import spatial
from helpers.ellipsoid_grasp import ANTIPODAL, AXES, PART, SEVEN, TIP
from helpers.exact_overlap import ellipsoid_surface, energy, fd_hessian


def ellipsoid_fixture(directions, r_A, f_T, model="hertz", stiffness=None):
    geo = [ellipsoid_surface(AXES, np.asarray(d, float)) for d in directions]
    return spatial(
        [g[0] for g in geo],
        [g[1] for g in geo],
        [g[2] for g in geo],
        [g[3] for g in geo],
        r_A,
        preload=f_T,
        model=model,
        stiffness=stiffness,
        part_material=PART,
        tip_material=TIP,
    )


def fd_stiffness(an, r_A):
    p = np.array([c.point for c in an.contacts])
    N = np.array([c.normal for c in an.contacts])
    delta = np.array([c.overlap for c in an.contacts])
    r = np.full(len(p), r_A)
    centres = p - N * (r - delta)[:, None]  # tip centres outside the part
    from fixstiff.geometry import contacts

    law = contacts.build(an.fixture).law
    # per-coordinate steps: 5 % of the smallest overlap along coordinates that change the
    # overlaps to first order; along the others (curvature only) the overlap changes as
    # step^2 / radius, which allows steps of sqrt(0.1 delta r_A) and less round-off.
    grads = np.abs(np.hstack([N, np.cross(p, N)])).max(axis=0)
    length = np.r_[np.ones(3), np.full(3, AXES.max())]
    with np.errstate(divide="ignore"):
        steps = np.minimum(0.05 * delta.min() / grads, np.sqrt(0.1 * delta.min() * r_A) / length)
    return fd_hessian(lambda q: energy(q, centres, r, AXES, law.c, law.p), np.zeros(6), steps)


def compare(K, H):
    d = np.sqrt(np.abs(np.outer(np.diag(K), np.diag(K))))
    mask = d > 1e-6 * d.max()
    return np.max(np.abs(K - H)[mask] / d[mask])


@pytest.mark.parametrize("model", ["hertz", "linear"])
def test_seven_contact_first_order_grasp(model):
    r_A = 0.005
    an = analyze(ellipsoid_fixture(SEVEN, r_A, 50.0, model=model, stiffness=3e7))
    assert an.stability.cls == "first-order-stable"
    H = fd_stiffness(an, r_A)
    # K1 dominates here (K2 ~ 1e-4 of K): K to 1e-6 (achieved 3e-8 Hertz, 4e-7 linear), and
    # the curvature part H - K1 against K2 to 5 % (FD noise; a 20 % error in K2 fails)
    assert compare(an.K, H) <= 1e-6
    assert np.abs(an.K2 - (H - an.K1)).max() <= 5e-2 * np.abs(an.K2).max()


def test_antipodal_grasp_where_K2_dominates():
    r_A = 0.005
    an = analyze(ellipsoid_fixture(ANTIPODAL, r_A, 50.0))
    H = fd_stiffness(an, r_A)
    # K1 acts only along x; every other diagonal entry is curvature (K2) alone
    assert np.allclose(an.K1[1:, 1:], 0.0)
    assert compare(an.K, H) <= 1e-4
    block = [1, 2, 4, 5]
    assert np.abs(np.diag(an.K2)[block]).min() > 0
    assert (
        np.max(
            np.abs(an.K[np.ix_(block, block)] - H[np.ix_(block, block)])
            / np.abs(np.diag(an.K)[block]).max()
        )
        <= 1e-4
    )


def test_undeformed_curvature_differs_from_exact_by_order_delta():
    """Howard and Kumar's L_A (no L_Abar) misses the FD Hessian by O(delta / r_A)."""
    r_A = 0.005
    fx = ellipsoid_fixture(ANTIPODAL, r_A, 2000.0)
    exact, approx = analyze(fx), analyze(fx.replace(curvature="undeformed"))
    H = fd_stiffness(exact, r_A)
    delta = exact.contacts[0].overlap
    err_exact = abs(exact.K[1, 1] - H[1, 1]) / abs(H[1, 1])
    err_approx = abs(approx.K[1, 1] - H[1, 1]) / abs(H[1, 1])
    assert err_exact < 1e-4 < err_approx
    assert err_approx < 10 * delta / r_A
