"""The height fits' residual trace without the n x n hat matrix (issue 18, goals 1 and 2).

``fit.fit_height`` computed the noise variance's denominator ``tr(M^T W M)``, ``M = I -
A P``, from the n x n matrix ``M`` (n up to ~1,900 vertices on the 1M-face benchmark
mesh); it now takes it from the design's left singular vectors
(:func:`fit.residual_trace`, docs/equations.md "Mesh fits: the residual's trace without
the hat matrix").  Checked here against :func:`_hat_matrix_fit`, main 7814ed2's
``fit_height`` verbatim (the n x n matrix formed), on the shipped mesh, clean and noisy
icospheres (the noisy-mesh tests' meshes, ``Tolerances.mesh_noise`` path included):

- the coefficients and everything made of them (gradient, Hessian, offset, residual) and
  the neighbourhoods are bit for bit the same; the variance-derived outputs (covariances,
  ``sigma``, curvature standard errors) agree to 1e-12 relative (measured <= 1.0e-15);
- every decision (Lepski's walk on the Hessian and on the slope, Goldenshluger-Lepski,
  the noise test, "flat") is the same, also at near ties: each decision's constant moved
  by bisection to within 1e-12 (relative) of where the reference's decision flips, the
  new fits decide as the reference on both sides.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import trimesh

from fixstiff.cli import example_path
from fixstiff.geometry.mesh import PartMesh
from fixstiff.geometry.mesh import fit as fit_mod
from fixstiff.geometry.mesh import part as part_mod
from fixstiff.io.fixture_file import load_fixture
from fixstiff.tolerances import DEFAULT
from test_mesh_noise import NOISE, _ellipsoid

#: Relative agreement of the variance-derived outputs with the hat-matrix reference.
VAR_RTOL = 1e-12
#: Near ties: a decision's constant within this (relative) of the reference's flip.
TIE = 1e-12
EXACT_KEYS = ("gradient", "hessian", "offset", "residual", "radius", "n_vertices", "degree")
VAR_KEYS = ("gradient_cov", "hessian_cov", "sigma")


def _hat_matrix_fit(local, r, degree, radius):
    """main 7814ed2's ``fit_height``: the residual operator ``I - A P`` formed (n x n)."""
    inside = r <= radius
    terms = fit_mod._monomials(degree)
    n, p = int(inside.sum()), len(terms)
    if n < p + 5:
        return None
    s = local[inside] / radius
    wts = np.exp(-2.0 * (r[inside] / radius) ** 2)
    a = np.column_stack([s[:, 0] ** i * s[:, 1] ** j for i, j in terms])
    sw = np.sqrt(wts)
    deg = np.array([i + j for i, j in terms])
    ridge = np.where(deg >= 2, 1e-6 * math.sqrt(wts.sum()) * 10.0 ** (deg - 2), 0.0)
    design = np.vstack([a * sw[:, None], np.diag(ridge)])
    pinv = np.linalg.pinv(design)[:, :n] * sw
    coef = pinv @ s[:, 2]
    resid = s[:, 2] - a @ coef
    m = a @ pinv
    m *= -1.0
    m.flat[:: n + 1] += 1.0
    m *= m
    var = float(wts @ resid**2) / float(wts @ m.sum(axis=1))
    cov = var * (pinv @ pinv.T)
    idx = {t: k for k, t in enumerate(terms)}
    jac = np.zeros((3, p))
    jac[0, idx[(2, 0)]], jac[1, idx[(1, 1)]], jac[2, idx[(0, 2)]] = 2.0, 1.0, 2.0
    jac /= radius
    hess = jac @ coef
    hcov = jac @ cov @ jac.T
    grad_ids = [idx[(1, 0)], idx[(0, 1)]]
    return {
        "gradient": (float(coef[idx[(1, 0)]]), float(coef[idx[(0, 1)]])),
        "gradient_cov": cov[np.ix_(grad_ids, grad_ids)],
        "hessian": tuple(float(h) for h in hess),
        "hessian_cov": hcov,
        "sigma": float(np.sqrt(np.max(np.diag(hcov)))),
        "offset": float(coef[0] * radius),
        "residual": float(math.sqrt(wts @ resid**2 / wts.sum()) * radius),
        "radius": float(radius),
        "n_vertices": n,
        "degree": degree,
    }


@dataclasses.dataclass
class Located:
    """One contact located: the fit calls' arguments and the ``_surface_point`` calls."""

    calls: list = dataclasses.field(default_factory=list)
    surface: list = dataclasses.field(default_factory=list)
    points: list = dataclasses.field(default_factory=list)


def _locate(monkeypatch, part, points, fit_height):
    """Locate every point with ``fit_height`` as the fit, recording the fits and the
    arguments of each ``_surface_point`` (the chosen fit and its candidates)."""
    out = Located()
    original = PartMesh._surface_point

    def recording_fit(local, r, degree, radius):
        out.calls.append((local, r, degree, radius))
        return fit_height(local, r, degree, radius)

    def recording_point(self, *args):
        out.surface.append(args)
        return original(self, *args)

    with monkeypatch.context() as m:
        m.setattr(part_mod, "fit_height", recording_fit)
        m.setattr(PartMesh, "_surface_point", recording_point)
        out.points = [part.locate(p) for p in points]
    return out


def _cases():
    """(name, part, points): the shipped mesh's fixels, clean and noisy icospheres."""
    fixture = load_fixture(example_path("housing_mesh")).fixture
    shipped = fixture.part.surface
    yield "housing_mesh", shipped, [np.asarray(f.point, float) for f in fixture.fixels]
    rng = np.random.default_rng(7)
    for sub, noise in ((4, 0.0), (4, NOISE), (5, NOISE)):
        clean, mesh = _ellipsoid(sub, noise)
        ids = rng.choice(len(clean), 12, replace=False)
        yield f"ico{sub}-noise{noise:g}", PartMesh(mesh), list(mesh.vertices[ids])
    torus = trimesh.creation.torus(major_radius=0.05, minor_radius=0.02)
    yield "torus", PartMesh(torus), list(torus.vertices[rng.choice(len(torus.vertices), 8)])


@pytest.fixture(scope="module")
def located():
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        for name, part, points in _cases():
            out[name] = (
                _locate(mp, part, points, _hat_matrix_fit),
                _locate(mp, part, points, fit_mod.fit_height),
                part,
            )
    return out


def _rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if np.array_equal(a, b):
        return 0.0
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(a), np.abs(b))))


def test_the_cases_cover_both_paths(located):
    """The noisy icospheres take the noisy candidates (6 fits), the clean ones do not."""
    noisy = {n: [len(c[1]) for c in ref.surface] for n, (ref, _, _) in located.items()}
    assert all(k == len(fit_mod.NOISY_CANDIDATES) for k in noisy["ico5-noise0.0002"])
    assert all(k == len(fit_mod.FIT_CANDIDATES) for k in noisy["ico4-noise0"])
    assert all(k == len(fit_mod.FIT_CANDIDATES) for k in noisy["housing_mesh"])


def test_fit_height_against_the_hat_matrix(located):
    """Every fit: the same neighbourhood and coefficients to the bit, the covariances to
    VAR_RTOL; the largest design has ~1,000 vertices."""
    worst, largest = 0.0, 0
    for ref, new, _ in located.values():
        assert len(ref.calls) == len(new.calls)
        for (l1, r1, d1, rad1), (l2, r2, d2, rad2) in zip(ref.calls, new.calls, strict=True):
            assert np.array_equal(l1, l2) and np.array_equal(r1, r2) and (d1, rad1) == (d2, rad2)
            a, b = _hat_matrix_fit(l1, r1, d1, rad1), fit_mod.fit_height(l1, r1, d1, rad1)
            assert (a is None) == (b is None)
            if a is None:
                continue
            assert sorted(a) == sorted(b)
            for k in EXACT_KEYS:
                assert a[k] == b[k], k
            for k in VAR_KEYS:
                worst = max(worst, _rel(a[k], b[k]))
            largest = max(largest, a["n_vertices"])
    assert 0.0 < worst <= VAR_RTOL
    assert largest > 900


def test_located_geometry_and_records_match(located):
    """The contacts' geometry and fit records: identical but for the curvature standard
    errors and what follows from them (VAR_RTOL); the same radii infinite (flat)."""
    for ref, new, _ in located.values():
        for a, b in zip(ref.points, new.points, strict=True):
            assert np.array_equal(a.point, b.point) and np.array_equal(a.normal, b.normal)
            assert np.array_equal(np.isinf(a.radii), np.isinf(b.radii))
            assert np.array_equal(a.radii, b.radii) and np.array_equal(a.directions, b.directions)
            for k, v in a.fit.items():
                if k == "curvature_sigma":
                    assert _rel(v, b.fit[k]) <= VAR_RTOL
                else:
                    assert v == b.fit[k], k


# ------------------------------------------------------------------ near ties


def _flip(decide, lo: float, hi: float) -> tuple[float, float] | None:
    """Bisection of a decision in its constant ``c`` on [lo, hi]: (c1, c2) within TIE
    (relative) of each other across which ``decide(c)`` changes, or None if it does not
    change on the interval."""
    d_lo = decide(lo)
    if decide(hi) == d_lo:
        return None
    while hi - lo > TIE * hi:
        mid = 0.5 * (lo + hi)
        if decide(mid) == d_lo:
            lo = mid
        else:
            hi = mid
    return lo, hi


def _fit_lists(located):
    """(reference candidates, new candidates, both _surface_point argument tuples) of
    every located contact."""
    for ref, new, part in located.values():
        for a, b in zip(ref.surface, new.surface, strict=True):
            yield a[1], b[1], a, b, part


def _index(fits, chosen) -> int:
    return next(k for k, f in enumerate(fits) if f["hessian"] == chosen["hessian"])


def _check_ties(decide_ref, decide_new, lo, hi, scale=None) -> int:
    """Every flip of the reference's decision over [lo, hi] (scanned on a grid of 64,
    or over the points ``scale`` gives): the new decision equal on both sides."""
    grid = np.geomspace(lo, hi, 65) if scale is None else np.sort(np.asarray(scale))
    found = 0
    for c0, c1 in zip(grid[:-1], grid[1:], strict=True):
        flip = _flip(decide_ref, float(c0), float(c1))
        if flip is None:
            continue
        found += 1
        for c in flip:
            assert decide_new(c) == decide_ref(c), c
    return found


def test_lepski_near_ties(located, monkeypatch):
    """Lepski's walk (Hessian and slope) with AGREEMENT_SIGMAS moved to each of its
    flips on the cases' fits."""
    flips = 0
    for fits_ref, fits_new, *_ in _fit_lists(located):
        for key in ("hessian", "gradient"):

            def decide(c, fits, key=key):
                monkeypatch.setattr(fit_mod, "AGREEMENT_SIGMAS", c)
                return _index(fits, fit_mod.lepski(fits, key))

            flips += _check_ties(
                lambda c, fits=fits_ref, d=decide: d(c, fits),
                lambda c, fits=fits_new, d=decide: d(c, fits),
                0.5,
                40.0,
            )
    assert flips >= 20


def test_goldenshluger_lepski_near_ties(located, monkeypatch):
    """Goldenshluger-Lepski with GL_SIGMAS moved to each of its flips (noisy fits)."""
    flips = 0
    for fits_ref, fits_new, *_ in _fit_lists(located):
        if len(fits_ref) != len(fit_mod.NOISY_CANDIDATES):
            continue

        def decide(c, fits):
            monkeypatch.setattr(fit_mod, "GL_SIGMAS", c)
            return _index(fits, fit_mod.goldenshluger_lepski(fits))

        flips += _check_ties(
            lambda c, f=fits_ref: decide(c, f), lambda c, f=fits_new: decide(c, f), 0.3, 30.0
        )
    assert flips >= 5


def test_noise_test_near_ties(located):
    """The noise test ``noise_level > mesh_noise`` at thresholds within TIE of each
    contact's noise level (the reference's), both sides (the contacts that kept the first
    candidates, whose fits the test ran on: on these clean meshes the level is 0, the
    residual growing as misfit does; noisy levels in the next test)."""
    checked = 0
    for ref, new, part in located.values():
        for a, b in zip(ref.surface, new.surface, strict=True):
            if len(a[1]) == len(fit_mod.NOISY_CANDIDATES):
                continue  # the test ran on the first candidates: the next test
            level = fit_mod.noise_level(a[1], part.characteristic_length)
            new_level = fit_mod.noise_level(b[1], part.characteristic_length)
            assert new_level == pytest.approx(level, rel=VAR_RTOL, abs=0)
            for thr in (level * (1 - TIE), level * (1 + TIE)):
                assert (new_level > thr) == (level > thr)
            checked += 1
    assert checked >= 20


def test_noisy_path_noise_tests_near_ties(located):
    """On the noisy icospheres the noise test's inputs are the first candidates' fits:
    recomputed from the recorded calls, the test decides alike at both sides of TIE."""
    checked = 0
    for name in ("ico4-noise0.0002", "ico5-noise0.0002"):
        ref, new, part = located[name]
        first = len(fit_mod.FIT_CANDIDATES)
        k = 0
        while k < len(ref.calls):
            group = ref.calls[k : k + first]
            fits_ref = [f for f in (_hat_matrix_fit(*c) for c in group) if f is not None]
            fits_new = [f for f in (fit_mod.fit_height(*c) for c in group) if f is not None]
            level = fit_mod.noise_level(fits_ref, part.characteristic_length)
            new_level = fit_mod.noise_level(fits_new, part.characteristic_length)
            assert new_level == pytest.approx(level, rel=VAR_RTOL, abs=0)
            for thr in (level * (1 - TIE), level * (1 + TIE)):
                assert (new_level > thr) == (level > thr)
            checked += 1
            k += first + (len(fit_mod.NOISY_CANDIDATES) if level > DEFAULT.mesh_noise else 0)
    assert checked == 24


def test_flat_near_ties(located, monkeypatch):
    """ "Flat" (``|kappa| <= FLAT_SIGMAS * sigma``) with FLAT_SIGMAS moved to each
    principal curvature's flip: the same radii infinite on both sides."""
    flips = 0
    for _, _, a, b, part in _fit_lists(located):

        def decide(c, args, part=part):
            monkeypatch.setattr(part_mod, "FLAT_SIGMAS", c)
            return tuple(np.isinf(part._surface_point(*args).radii))

        flips += _check_ties(
            lambda c, args=a: decide(c, args), lambda c, args=b: decide(c, args), 1.0, 1e7
        )
    assert flips >= 20


# ------------------------------------------------------------------ the formula


def _designs():
    """Weighted, ridged designs as fit_height makes them: a random cloud, and vertices on
    two rims only (a CAD strip: ill-conditioned, where expanding I - A P through P lost
    ~cond * eps)."""
    rng = np.random.default_rng(11)
    for pts in (
        rng.uniform(-1, 1, (400, 2)),
        np.c_[np.tile([-0.9, 0.9], 60), np.linspace(-0.95, 0.95, 120)],
    ):
        terms = fit_mod._monomials(4)
        a = np.column_stack([pts[:, 0] ** i * pts[:, 1] ** j for i, j in terms])
        wts = np.exp(-2.0 * (pts**2).sum(axis=1))
        deg = np.array([i + j for i, j in terms])
        ridge = np.where(deg >= 2, 1e-6 * math.sqrt(wts.sum()) * 10.0 ** (deg - 2), 0.0)
        yield a, wts, np.vstack([a * np.sqrt(wts)[:, None], np.diag(ridge)])


def test_pinv_svd_is_numpys_pinv():
    """The replicated pseudo-inverse is numpy's to the bit (rank-deficient too), its
    left singular vectors orthonormal."""
    designs = [d for _, _, d in _designs()]
    designs.append(np.c_[designs[0][:, :3], np.zeros(len(designs[0]))])  # a zero column
    for d in designs:
        full, u = fit_mod._pinv_svd(d.copy())
        assert np.array_equal(full, np.linalg.pinv(d))
        assert np.allclose(u.T @ u, np.eye(u.shape[1]), rtol=0, atol=1e-13)
    assert fit_mod._pinv_svd(designs[-1])[1].shape[1] == 3


def test_residual_trace_against_the_hat_matrix_in_extended_precision():
    """tr(M^T W M) against the n x n matrix formed in long double (64-bit mantissa):
    within 1e-14 relative, on the ill-conditioned strip too (cond ~1e3-1e4)."""
    for a, wts, design in _designs():
        n = len(a)
        full, u = fit_mod._pinv_svd(design.copy())
        pinv = full[:, :n] * np.sqrt(wts)
        ld = np.longdouble
        m = -(a.astype(ld) @ pinv.astype(ld))
        m[np.diag_indices(n)] += 1
        exact = float(wts.astype(ld) @ (m * m).sum(axis=1))
        got = fit_mod.residual_trace(u[:n], wts)
        assert got == pytest.approx(exact, rel=1e-14, abs=0)
        # the trace of an unridged weighted fit is tr W - tr(W A P) ~ tr W - p
        assert abs(exact - (wts.sum() - a.shape[1])) < a.shape[1]


# ------------------------------------------------------------------ the neighbourhood


def _walk_testing_each_face(part, face, x, radius):
    """main 7814ed2's ``PartMesh._region``: breadth first, each face tested as reached."""
    from fixstiff.geometry.mesh.arrays import unique_ids

    n0 = part._normals[face]
    cos_window = math.cos(math.radians(fit_mod.NORMAL_WINDOW_DEG))
    seen = np.zeros(part.n_faces, dtype=bool)
    seen[face] = True
    kept = [np.array([face])]
    frontier = kept[0]
    while len(frontier):
        nb = part._neighbour[frontier].ravel()
        nb = unique_ids(nb[nb >= 0])
        nb = nb[~seen[nb]]
        seen[nb] = True
        near = (
            np.linalg.norm(part._face_tree.centres_of(nb) - x, axis=1) - part._circum[nb]
        ) <= radius
        frontier = nb[near & (part._normals[nb] @ n0 >= cos_window)]
        kept.append(frontier)
    return np.concatenate(kept)


@pytest.mark.parametrize("case", ["housing_mesh", "ico4-noise0.0002", "torus"])
def test_region_as_the_walk_testing_each_face(located, case):
    """The neighbourhood: the same faces in the same order as the walk that tests each
    face as it reaches it, at random points and radii from a face to most of the part
    (the normal window and the radius both bounding it); the scratch mask left clear."""
    part = located[case][2]
    rng = np.random.default_rng(5)
    for face in rng.integers(0, part.n_faces, 40):
        tri = part._vertices[part._faces[face]]
        x = rng.dirichlet([1.0, 1.0, 1.0]) @ tri
        for radius in part.characteristic_length * np.array([0.0, 0.01, 0.1, 0.5, 3.0]):
            want = _walk_testing_each_face(part, int(face), x, radius)
            got = part._region(int(face), x, radius)
            assert got.dtype == want.dtype and np.array_equal(got, want)
            assert not part._mask.any()
