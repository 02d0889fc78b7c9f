"""The kernel's packed assembly (docs/equations.md "Overlap Hessians as a ratio of
quadratics" and "The kernel in packed form") against the formulas it replaces.

* K1 and K2 of eq. (7) as one product over the contacts of packed upper triangles, against
  the einsum sums of :mod:`fixstiff.mechanics.stiffness` at the same forces: the same sums
  in another order, 1e-13 of the matrix's largest entry (seen: below 1e-15);
* every matrix a state carries symmetric to the bit (unpacked from one triangle);
* numpy's LAPACK gufuncs called directly, the same bits as ``numpy.linalg``;
* a K or a scaled K that is not finite named as before (ContactError, not LinAlgError).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fixstiff import kernel, linalg, load_fixture
from fixstiff.analysis import analyze, fixture_kernel
from fixstiff.cli import example_path
from fixstiff.errors import ContactError
from fixstiff.geometry import contacts
from fixstiff.mechanics import contact_models
from fixstiff.mechanics.stiffness import K1 as einsum_K1
from fixstiff.mechanics.stiffness import K2 as einsum_K2

RTOL = 1e-13
EXAMPLES = ["housing_7fixel", "block_on_pads_and_pins", "example4_triangle", "plate_321_clamps"]


def _kernel(name: str):
    fx = load_fixture(example_path(name)).fixture
    an = analyze(fx)
    kern = fixture_kernel(fx, contacts.build(fx), an.scaling.l_c)
    # preload levels around the analysed one (forces of a paper grasp scale with it)
    F = np.geomspace(0.5, 2.0, 5)[:, None] * an.preload.forces[None, :]
    return kern, F


def _close(a: np.ndarray, b: np.ndarray, rtol: float = RTOL) -> bool:
    scale = np.abs(b).max(axis=(-2, -1), keepdims=True)
    return bool(np.all(np.abs(a - b) <= rtol * scale))


@pytest.mark.parametrize("name", EXAMPLES)
def test_packed_assembly_equals_the_einsum_sums(name):
    kern, F = _kernel(name)
    st = kernel.evaluate(kern, F)
    K1 = einsum_K1(st.df, kern.grad)
    if kern.plan.tilting:
        K1 = K1 + kernel.tilt_stiffness(kern, F, st.df)
    K2 = einsum_K2(st.forces, st.hess)
    assert _close(st.K1, K1) and _close(st.K2, K2)
    assert _close(st.K, K1 + K2 + kern.K_g)
    ss = st.s[:, :, None] * st.s[:, None, :]
    assert _close(st.K_scaled, st.K * ss) and _close(st.K1_scaled, st.K1 * ss)
    assert np.allclose(st.eigenvalues, np.linalg.eigvalsh(st.K_scaled), rtol=0, atol=1e-13)
    for M in (st.K, st.K1, st.K2, st.K_scaled, st.hess):
        assert np.array_equal(M, np.swapaxes(M, -1, -2))  # symmetric to the bit


@pytest.mark.parametrize("name", EXAMPLES)
def test_batch_of_one_is_a_row_of_the_batch(name):
    """One kernel for single and batched evaluations: entry i of a batch is the batch of
    one at its forces, to the bit."""
    kern, F = _kernel(name)
    many = kernel.evaluate(kern, F)
    for i in (0, 3):
        one = kernel.evaluate(kern, F[i])
        for field in ("K", "K1", "K2", "K_scaled", "eigenvalues", "eigenvalues_K1", "zero"):
            assert np.array_equal(getattr(one, field)[0], getattr(many, field)[i]), field
        assert one.cls[0] == many.cls[i]


def test_displaced_gradients_take_the_same_path():
    """``grad`` (B, k, n) given: the packed outer products are formed per entry; at the
    reference pose the kernel's own (the product per entry instead of one for the batch
    may round differently: 1e-13)."""
    kern, F = _kernel("housing_7fixel")
    G = np.broadcast_to(kern.grad, (len(F),) + kern.grad.shape)
    a, b = kernel.evaluate(kern, F), kernel.evaluate(kern, F, grad=G)
    assert _close(b.K, a.K) and _close(b.K1, a.K1)
    assert np.array_equal(b.K2, a.K2)  # the Hessians do not depend on the gradients


def test_packed_indices_round_trip():
    rng = np.random.default_rng(5)
    for n in (3, 6):
        A = rng.normal(size=(4, n, n))
        A = A + np.swapaxes(A, -1, -2)
        rows, cols, full = linalg.packed_indices(n)
        assert len(rows) == n * (n + 1) // 2
        assert np.array_equal(linalg.pack(A)[..., full], A)
        u, v = rng.normal(size=(2, 5, n))
        assert np.array_equal(linalg.outer_packed(u)[..., full], u[:, :, None] * u[:, None, :])
        uv = u[:, :, None] * v[:, None, :]
        assert np.array_equal(linalg.outer_packed(u, v)[..., full], uv + np.swapaxes(uv, 1, 2))


def test_lapack_gufuncs_are_numpy_linalg_to_the_bit():
    rng = np.random.default_rng(2)
    A = rng.normal(size=(7, 2, 6, 6))
    A = A + np.swapaxes(A, -1, -2)
    assert np.array_equal(linalg.eigvalsh(A), np.linalg.eigvalsh(A))
    w, v = linalg.eigh(A)
    w0, v0 = np.linalg.eigh(A)
    assert np.array_equal(w, w0) and np.array_equal(v, v0)
    A[3, 1, 2, 2] = np.nan
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        w = linalg.eigvalsh(A)
    assert np.isnan(w[3, 1]).all() and np.isfinite(np.delete(w, 3, axis=0)).all()


def test_power_law_constants_are_the_formulas_to_the_bit():
    c, p = np.array([3.1e9, 2.0e5, 7.7e7]), np.array([1.5, 1.0, 2.3])
    law = contact_models.power(c, p)
    d = np.geomspace(1e-9, 1e-4, 11)[:, None] * np.ones(3)
    assert np.array_equal(law.df(d), p * c * d ** (p - 1.0))
    F = law.f(d)
    assert np.array_equal(law.finv(F), (F / c) ** (1.0 / p))


def test_a_stiffness_out_of_range_is_named():
    kern, F = _kernel("housing_7fixel")
    bad = dataclasses.replace(kern, K_g_packed=np.full_like(kern.K_g_packed, np.inf))
    with pytest.raises(ContactError, match="the stiffness matrix is not finite"):
        kernel.evaluate(bad, F)
    # k_c so small that the scaled matrices overflow: the scaling is named
    tiny = dataclasses.replace(kern, k_c=1e-310)
    with pytest.raises(ContactError, match="scaled stiffness matrix is not finite"):
        kernel.evaluate(tiny, F)


def test_cross_is_numpy_cross_to_the_bit():
    rng = np.random.default_rng(9)
    a = rng.normal(size=(5, 1, 3)) * rng.choice([1e-8, 1.0, 1e6], size=(5, 1, 1))
    b = rng.normal(size=(4, 3))
    assert np.array_equal(linalg.cross(a, b), np.cross(a, b))
    assert np.array_equal(linalg.cross(b, a), np.cross(b, a))


def test_hat_is_the_cross_product_matrix_to_the_bit():
    rng = np.random.default_rng(4)
    v, u = rng.normal(size=(2, 6, 3))
    H = linalg.hat(v)
    assert np.array_equal(H, -np.swapaxes(H, -1, -2))
    assert np.array_equal(np.diagonal(H, axis1=-2, axis2=-1), np.zeros((6, 3)))
    np.testing.assert_allclose((H @ u[..., None])[..., 0], np.cross(v, u), rtol=0, atol=1e-15)


def test_undeformed_K2_is_the_state_K2_of_an_inexact_kernel():
    """K2_undeformed (Proposition 7.2's L_A for L_Abar) equals K2 of a kernel built with
    exact=False at the same forces, to the bit: one assembly."""
    kern, F = _kernel("housing_7fixel")
    st = kernel.evaluate(kern, F)
    inexact = kernel.evaluate(dataclasses.replace(kern, exact=False), F)
    assert np.array_equal(kernel.K2_undeformed(kern, st), inexact.K2)
    assert not np.array_equal(inexact.K2, st.K2)  # L_Abar differs from L_A under load
