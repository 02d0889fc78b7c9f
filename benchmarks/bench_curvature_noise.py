"""Curvature and normals on noisy meshes, fixstiff vs libigl (issue 14, section 4).

Ellipsoid 60 x 40 x 30 mm (the housing) as an icosphere of subdivision 4 (2562 vertices)
and 5 (10242) scaled to it; every vertex moved by N(0, sigma) per axis, sigma a fraction
of the mean semi-axis (the same relative noise at both resolutions).  At 50 vertices per
mesh (4 noise seeds, 200 points in all) the fitted principal curvatures and normal are
compared with the analytic ellipsoid's at the vertex's noise-free position: curvature
error ``max_i |k_i - k_i,exact| / k_i,exact`` (both principal curvatures), normal error in
degrees.  Three estimators at the same points:

- fixstiff: ``PartMesh.locate`` at the noisy vertex (the noise-adapted neighbourhood);
- fixstiff fixed: the same with ``Tolerances(mesh_noise=inf)`` (the neighbourhood ladder
  of exact meshes, fixstiff before the noise adaptation);
- libigl: ``igl.principal_curvature(V, F, radius=5)`` (quadric fit on the 5-ring); its
  normal is ``PD1 x PD2``.

Contacts fixstiff refuses (heavy noise makes 30-degree "sharp edges") are counted and left
out for every estimator.  libigl is a benchmark-only dependency (``pip install libigl``);
without it the libigl columns are skipped.

Run: ``python benchmarks/bench_curvature_noise.py [--seeds 4]``
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import trimesh

from fixstiff.errors import GeometryError
from fixstiff.geometry.mesh import PartMesh
from fixstiff.tolerances import Tolerances

# the analytic ellipsoid is the tests' reference (tests/helpers/exact_overlap.py)
sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from helpers.exact_overlap import ellipsoid_curvatures  # noqa: E402

AXES = np.array([0.06, 0.04, 0.03])  # [m]
NOISE = (2e-4, 2e-3)  # sigma over the mean semi-axis
SUBDIVISIONS = (4, 5)
N_POINTS = 50


def _curvature_error(kappa: np.ndarray, k: np.ndarray) -> float:
    return float(np.max(np.abs(np.sort(kappa) - k) / k))


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return math.degrees(math.acos(min(1.0, abs(float(a @ b)))))


def measure(sub: int, noise: float, seed: int, igl) -> dict[str, list[tuple[float, float]]]:
    """(curvature error, normal error [deg]) per estimator at the mesh's sample points."""
    ico = trimesh.creation.icosphere(subdivisions=sub, radius=1.0)
    clean = ico.vertices * AXES
    v = clean + np.random.default_rng(seed).normal(size=clean.shape) * noise * AXES.mean()
    mesh = trimesh.Trimesh(v, ico.faces, process=False)
    parts = {
        "fixstiff": PartMesh(mesh),
        "fixstiff fixed": PartMesh(mesh, tol=Tolerances(mesh_noise=math.inf)),
    }
    if igl is not None:
        pd1, pd2, pv1, pv2, _ = igl.principal_curvature(v, ico.faces.astype(np.int64), 5, True)
        igl_normal = np.cross(pd1, pd2)
        igl_normal /= np.linalg.norm(igl_normal, axis=1)[:, None]
    out: dict[str, list[tuple[float, float]]] = {name: [] for name in parts}
    out["libigl"] = []
    out["refused"] = []
    for i in np.random.default_rng(seed + 100).choice(len(v), N_POINTS, replace=False):
        n_out, k = ellipsoid_curvatures(AXES, clean[i])
        try:
            located = {name: part.locate(v[i]) for name, part in parts.items()}
        except GeometryError:
            out["refused"].append((0.0, 0.0))
            continue
        for name, sp in located.items():
            kappa = np.where(np.isfinite(sp.radii), 1.0 / sp.radii, 0.0)
            out[name].append((_curvature_error(kappa, k), _angle(sp.normal, n_out)))
        if igl is not None:
            kappa = np.abs([pv1[i], pv2[i]])
            out["libigl"].append((_curvature_error(kappa, k), _angle(igl_normal[i], n_out)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=4, help="noise seeds per mesh")
    args = ap.parse_args()
    try:
        import igl
    except ImportError:
        igl = None
        print("libigl is not installed (pip install libigl): its columns are skipped")
    print(
        "| noise | mesh | estimator | curvature median | curvature max "
        "| normal median [deg] | normal max [deg] |"
    )
    print("|---|---|---|---:|---:|---:|---:|")
    for noise in NOISE:
        for sub in SUBDIVISIONS:
            pooled: dict[str, list[tuple[float, float]]] = {}
            for seed in range(args.seeds):
                for name, rows in measure(sub, noise, seed, igl).items():
                    pooled.setdefault(name, []).extend(rows)
            n_pts = args.seeds * N_POINTS
            for name in ("fixstiff", "fixstiff fixed", "libigl"):
                rows = np.array(pooled[name])
                if len(rows) == 0:
                    continue
                k_err, n_err = rows[:, 0] * 100, rows[:, 1]
                print(
                    f"| {noise * 100:g} % | icosphere {sub} | {name} "
                    f"| {np.median(k_err):.2f} % | {k_err.max():.2f} % "
                    f"| {np.median(n_err):.2f} | {n_err.max():.2f} |"
                )
            if pooled["refused"]:
                print(
                    f"| {noise * 100:g} % | icosphere {sub} | refused (sharp edge) "
                    f"| {len(pooled['refused'])} of {n_pts} | | | |"
                )


if __name__ == "__main__":
    main()
