"""Benchmark of the mesh pipeline (issue 4): load + locate + curvature vs face count.

Writes torus meshes in millimetres as binary STL (as CAD exports them), then times
``load_mesh(path, scale=0.001)`` and 7 fixels located on the surface (closest point,
feature check, curvature fit).  Prints a table, the fitted growth exponent of the total
time and the peak memory of the mesh step (tracemalloc, in a separate run so that
tracing does not slow the timed run).  Targets: 100k faces <= 1 s, 1M faces <= 5 s,
per fixel after load <= 5 ms, memory a few times the mesh's own arrays.

Run: ``python benchmarks/bench_mesh.py [--max-faces 1000000]``
"""

from __future__ import annotations

import argparse
import gc
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import trimesh

from fixstiff.mesh import load_mesh

R_MAJOR, R_MINOR = 60.0, 20.0  # [mm]


def torus(n_faces: int) -> trimesh.Trimesh:
    """UV torus with about ``n_faces`` triangles (aspect of the grid 3:1 like the radii)."""
    nv = max(8, int(round(np.sqrt(n_faces / 6.0))))
    nu = max(8, int(round(n_faces / (2 * nv))))
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, nu, endpoint=False),
                       np.linspace(0, 2 * np.pi, nv, endpoint=False), indexing="ij")
    ring = R_MAJOR + R_MINOR * np.cos(v)
    verts = np.column_stack([(ring * np.cos(u)).ravel(), (ring * np.sin(u)).ravel(),
                             (R_MINOR * np.sin(v)).ravel()])
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    faces = np.vstack([np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
                       np.column_stack([a.ravel(), c.ravel(), d.ravel()])])
    return trimesh.Trimesh(verts, faces, process=False)


def fixel_points(n: int = 7, seed: int = 0) -> np.ndarray:
    """Points [m] on the analytic torus (the mesh is within a sagitta of them)."""
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)
    ring = R_MAJOR + R_MINOR * np.cos(v)
    return 1e-3 * np.column_stack([ring * np.cos(u), ring * np.sin(u), R_MINOR * np.sin(v)])


def run(path: Path, points: np.ndarray) -> dict:
    t0 = time.perf_counter()
    part = load_mesh(path, scale=0.001)
    t1 = time.perf_counter()
    part.locate_many(points, fields=None)  # first calls also build the vertex tree
    t2 = time.perf_counter()
    reps = 5
    for _ in range(reps):
        for p in points:
            part.locate(p, max_distance=1e-3)
    t3 = time.perf_counter()
    own = part.mesh.vertices.nbytes + part.mesh.faces.nbytes
    return {"load": t1 - t0, "first": t2 - t1, "per_fixel": (t3 - t2) / (reps * len(points)),
            "total": t2 - t0, "own_mb": own / 2**20}


def peak_memory(path: Path, points: np.ndarray) -> float:
    gc.collect()
    tracemalloc.start()
    part = load_mesh(path, scale=0.001)
    part.locate_many(points)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def say(text: str) -> None:
    sys.stdout.write(text + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-faces", type=int, default=1_000_000)
    args = parser.parse_args()
    sizes = [n for n in (10_000, 30_000, 100_000, 300_000, 1_000_000, 3_000_000)
             if n <= args.max_faces]
    points = fixel_points()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"torus_{n}.stl"
            mesh = torus(n)
            mesh.export(path)
            run(path, points)  # warm the page cache and imports
            best = min((run(path, points) for _ in range(2)), key=lambda r: r["total"])
            best["faces"] = len(mesh.faces)
            best["peak_mb"] = peak_memory(path, points)
            rows.append(best)
            path.unlink()
    say(f"{'faces':>9} {'load s':>8} {'7 fixels s':>10} {'total s':>8} {'ms/fixel':>9} "
          f"{'peak MB':>8} {'mesh MB':>8}")
    for r in rows:
        say(f"{r['faces']:>9} {r['load']:>8.3f} {r['first']:>10.3f} {r['total']:>8.3f} "
              f"{1e3 * r['per_fixel']:>9.2f} {r['peak_mb']:>8.0f} {r['own_mb']:>8.1f}")
    faces = np.array([r["faces"] for r in rows], dtype=float)
    total = np.array([r["total"] for r in rows])
    big = faces >= 1e5
    if big.sum() >= 2:
        slope = np.polyfit(np.log(faces[big]), np.log(total[big]), 1)[0]
        say(f"growth: total time ~ faces^{slope:.2f} (fitted over >= 100k faces)")


if __name__ == "__main__":
    main()
