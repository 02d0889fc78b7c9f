"""The kernel's tangent-basis overlap Hessians (docs/equations.md "Overlap Hessians in a
tangent basis") against eqs. (9)-(10) as written (:func:`hess_delta` with
:func:`finger_curvature_under_load`), which the finite-difference tests check.

The two are the same formula, the 3x3 products reduced to closed-form 2x2 ones and those
written as a ratio of quadratics in the overlap (docs/equations.md "Overlap Hessians as a
ratio of quadratics"), so they agree to round-off: 1e-12 of each Hessian's largest entry
(seen: below 4e-14 over 400 random sets of seven contacts).
"""

from __future__ import annotations

import numpy as np
import pytest

from fixstiff.geometry.surface import tangent_basis
from fixstiff.mechanics.overlap import (
    finger_curvature_under_load,
    hess_delta,
    hess_delta_tangent,
    tangent_hessian,
)

RTOL = 1e-12


def _tangent_operator(T: np.ndarray, radii: np.ndarray, angle: float) -> np.ndarray:
    """T^T R diag(1/radii) R^T T: principal curvatures 1/radii, turned by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    R = np.array([[c, -s], [s, c]])
    return T.T @ R @ np.diag(1.0 / radii) @ R.T @ T


def _contacts(rng: np.random.Generator, k: int, concave: bool):
    N = rng.normal(size=(k, 3))
    N /= np.linalg.norm(N, axis=1)[:, None]
    p = rng.normal(scale=0.05, size=(k, 3))
    L_A, L_B = np.empty((k, 3, 3)), np.empty((k, 3, 3))
    for i in range(k):
        T = tangent_basis(N[i])
        r_A = rng.uniform(0.002, 0.02, 2)
        L_A[i] = _tangent_operator(T, r_A, rng.uniform(0, np.pi))
        # the part: convex, flat in one direction, or concave but wider than the tip
        r_B = rng.uniform(0.01, 0.5, 2) * rng.choice([1.0, 1e6])
        if concave:
            r_B = -np.maximum(r_B, 3.0 * r_A.max())
        L_B[i] = _tangent_operator(T, r_B, rng.uniform(0, np.pi))
    return p, N, L_A, L_B


@pytest.mark.parametrize("exact", [True, False])
@pytest.mark.parametrize("concave", [False, True])
@pytest.mark.parametrize("seed", range(4))
def test_tangent_hessian_matches_eq9(seed, concave, exact):
    rng = np.random.default_rng(seed)
    k, B = 7, 5
    p, N, L_A, L_B = _contacts(rng, k, concave)
    plan = tangent_hessian(p, N, L_A, L_B, RTOL)
    assert plan is not None
    kappa_max = np.linalg.eigvalsh(L_A)[:, -1]
    delta = rng.uniform(0.0, 0.3, (B, k)) / kappa_max  # up to 30 % of the tip radius
    H = hess_delta_tangent(plan, delta, exact=exact)
    L_Abar = finger_curvature_under_load(L_A, N, delta, exact=exact)
    ref = hess_delta(p, N, L_Abar, L_B)
    assert H.shape == ref.shape == (B, k, 6, 6)
    scale = np.abs(ref).max(axis=(-2, -1), keepdims=True)
    assert np.all(np.abs(H - ref) <= RTOL * scale)
    assert np.array_equal(H, np.swapaxes(H, -1, -2))  # symmetric to the bit


def test_undeformed_at_zero_overlap():
    """exact=False is the undeformed L_A, which exact=True reaches at delta = 0."""
    p, N, L_A, L_B = _contacts(np.random.default_rng(7), 4, False)
    plan = tangent_hessian(p, N, L_A, L_B, RTOL)
    assert plan is not None
    zero = np.zeros(4)
    assert np.array_equal(
        hess_delta_tangent(plan, zero), hess_delta_tangent(plan, zero, exact=False)
    )


def test_curvature_with_a_normal_part_is_not_planned():
    """A curvature matrix that does not vanish along N has no tangent-basis form: the
    kernel then evaluates eq. (9) as written."""
    p, N, L_A, L_B = _contacts(np.random.default_rng(3), 3, False)
    L_B = L_B.copy()
    L_B[1] += 1e-6 * np.outer(N[1], N[1]) * np.linalg.norm(L_B[1])
    assert tangent_hessian(p, N, L_A, L_B, RTOL) is None
    assert tangent_hessian(p, N, L_A, L_B, 1e-3) is not None  # within a looser tolerance


def test_kernel_fallback_agrees():
    """kernel.hessians through the closed form (one product for all contacts) and
    through eq. (9) as written (the fallback) agree on a shipped example, pads and point
    contacts alike; the pads' constant Hessians to the bit."""
    import dataclasses

    from fixstiff import kernel, load_fixture
    from fixstiff.cli import example_path
    from fixstiff.geometry import contacts

    for name in ("housing_7fixel", "block_on_pads_and_pins"):
        fx = load_fixture(example_path(name)).fixture
        cs = contacts.build(fx)
        plan = kernel.hessian_plan(cs)
        assert plan.tangent is not None
        delta = np.geomspace(1e-7, 1e-5, 3)[:, None] * np.ones(cs.k)
        H = kernel.hessians(cs, delta, plan=plan)
        assert plan.coefficients is not None
        written = dataclasses.replace(plan, tangent=None, coefficients=None)
        ref = kernel.hessians(cs, delta, plan=written)
        scale = np.abs(ref).max(axis=(-2, -1), keepdims=True)
        assert np.all(np.abs(H - ref) <= RTOL * scale)
        flat = cs.pads | cs.lines
        assert np.array_equal(H[:, flat], ref[:, flat])


def test_tangent_bases_is_tangent_basis_to_the_bit():
    from fixstiff.geometry.surface import tangent_bases

    rng = np.random.default_rng(11)
    N = rng.normal(size=(500, 3)) * rng.choice([1e-3, 1.0, 7.0], size=(500, 1))
    N[:5] = np.eye(3)[[0, 1, 2, 0, 1]] * [[1], [1], [-1], [-1], [2]]  # axes, both branches
    assert np.array_equal(tangent_bases(N), np.array([tangent_basis(n) for n in N]))
