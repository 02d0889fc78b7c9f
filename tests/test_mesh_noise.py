"""Curvature and normals on noisy meshes (issue 14, section 4): the fit neighbourhood
grows with the noise (``Tolerances.mesh_noise``, :data:`fit.NOISY_CANDIDATES`).

The housing ellipsoid (60 x 40 x 30 mm) as icosphere 4 and 5, every vertex moved by
N(0, 2e-4 of the mean semi-axis) per axis (the same relative noise at both resolutions,
fixed seed), 50 sample vertices; errors against the analytic ellipsoid at the vertex's
noise-free position.  Before the adaptation fixstiff's fine-mesh error was twice the
coarse one's (3.0 % vs 1.5 % median here; issue 14 measured 1.59 % median, 4.72 % max,
1.41 deg normals, libigl 0.90 %, 2.95 %, 0.43 deg on its own noisy mesh; on these meshes
libigl's 5-ring fit gets 1.6 %, 8.1 %, 0.23 deg, 0.80 deg: BENCHMARKS.md, "Curvature on
noisy meshes").  Bounds on the fine mesh (measured 1.12 %, 3.29 %, 0.065 deg, 0.21 deg):
curvature median 1.3 %, max 3.6 %, normal median 0.1 deg, max 0.3 deg.  Finer not worse:
the fine mesh's median curvature and normal errors at most 0.9 times the coarse mesh's
(measured 0.84 and 0.64), its max curvature error not above the coarse one's (3.29 % vs
3.81 %).  ``benchmarks/bench_curvature_noise.py`` compares with libigl side by side.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import trimesh

from fixstiff.geometry.mesh import PartMesh
from fixstiff.geometry.mesh.fit import noise_level
from fixstiff.tolerances import DEFAULT, Tolerances
from helpers.exact_overlap import ellipsoid_curvatures

AXES = np.array([0.06, 0.04, 0.03])
NOISE = 2e-4  # sigma over the mean semi-axis


def _ellipsoid(sub, noise, seed=0):
    ico = trimesh.creation.icosphere(subdivisions=sub, radius=1.0)
    clean = ico.vertices * AXES
    noisy = clean + np.random.default_rng(seed).normal(size=clean.shape) * noise * AXES.mean()
    return clean, trimesh.Trimesh(noisy, ico.faces, process=False)


def _errors(part, clean, noisy, n=50, seed=100):
    """Curvature errors max_i |k_i / k_i,exact - 1| and normal errors [deg] at n vertices."""
    k_err, n_err = [], []
    for i in np.random.default_rng(seed).choice(len(clean), n, replace=False):
        n_out, k = ellipsoid_curvatures(AXES, clean[i])
        sp = part.locate(noisy[i])
        kappa = np.sort(np.where(np.isfinite(sp.radii), 1.0 / sp.radii, 0.0))
        k_err.append(float(np.max(np.abs(kappa - k) / k)))
        n_err.append(math.degrees(math.acos(min(1.0, float(-sp.normal @ n_out)))))
    return np.array(k_err), np.array(n_err)


@pytest.fixture(scope="module")
def errors():
    out = {}
    for sub in (4, 5):
        clean, mesh = _ellipsoid(sub, NOISE)
        out[sub] = _errors(PartMesh(mesh), clean, mesh.vertices)
    return out


def test_fine_noisy_mesh_within_bounds(errors):
    k_err, n_err = errors[5]
    assert np.median(k_err) <= 0.013
    assert k_err.max() <= 0.036
    assert np.median(n_err) <= 0.1
    assert n_err.max() <= 0.3


def test_finer_noisy_mesh_not_worse(errors):
    (k4, n4), (k5, n5) = errors[4], errors[5]
    assert np.median(k5) <= 0.9 * np.median(k4)
    assert k5.max() <= k4.max()
    assert np.median(n5) <= 0.9 * np.median(n4)


def test_adaptation_beats_the_exact_mesh_ladder():
    """Without the noise adaptation (mesh_noise = inf) the fine mesh's median curvature
    error is over twice the adapted one's (2.98 % vs 1.13 % at 20 points)."""
    clean, mesh = _ellipsoid(5, NOISE)
    fixed = PartMesh(mesh, tol=Tolerances(mesh_noise=math.inf))
    k_fixed, _ = _errors(fixed, clean, mesh.vertices, n=20)
    k_adapted, _ = _errors(PartMesh(mesh), clean, mesh.vertices, n=20)
    assert np.median(k_fixed) >= 2.0 * np.median(k_adapted)


def test_clean_mesh_not_adapted():
    """An exact tessellation's residual is misfit: the fits and answers do not change."""
    clean, mesh = _ellipsoid(4, 0.0)
    adapted, fixed = PartMesh(mesh), PartMesh(mesh, tol=Tolerances(mesh_noise=math.inf))
    for p in clean[np.random.default_rng(1).choice(len(clean), 10, replace=False)]:
        a, b = adapted.locate(p), fixed.locate(p)
        assert np.array_equal(a.radii, b.radii) and np.array_equal(a.normal, b.normal)
        assert a.fit["candidates"] == b.fit["candidates"]


def test_noise_level_separates_noise_from_misfit(monkeypatch):
    """The noise level of the flexible fits (as locate computes it): 0 or at most a fifth
    of mesh_noise on an exact mesh, above mesh_noise at 0.02 % noise."""
    import fixstiff.geometry.mesh.part as part_module

    seen = []

    def spy(fits, length):
        seen.append(noise_level(fits, length))
        return seen[-1]

    monkeypatch.setattr(part_module, "noise_level", spy)
    levels = {}
    for noise in (0.0, NOISE):
        clean, mesh = _ellipsoid(4, noise)
        part = PartMesh(mesh)
        seen.clear()
        for i in range(0, len(clean), len(clean) // 10):
            part.locate(mesh.vertices[i])
        levels[noise] = np.array(seen)
    assert levels[0.0].max() <= 0.2 * DEFAULT.mesh_noise
    assert levels[NOISE].min() >= DEFAULT.mesh_noise
    assert noise_level([], 1.0) == 0.0  # no flexible fits: never noisy
