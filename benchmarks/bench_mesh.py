"""Benchmark of the mesh pipeline (issue 4): load + locate + curvature vs face count.

Writes torus meshes in millimetres as binary STL (as CAD exports them), then times
``load_mesh(path, scale=0.001)`` and 7 fixels located on the surface (closest point,
feature check, curvature fit).  Prints a table, the fitted growth exponent of the total
time and the peak memory of the mesh step: tracemalloc (in a separate run so that
tracing does not slow the timed run) and the maximum resident set size of a child
process that only loads and locates (minus that of a child that only imports), both
also as a multiple of the mesh's own arrays ("mesh MB": float64 vertices + int64 faces,
as trimesh holds them; PartMesh keeps int32 faces, "held MB").  Targets: 100k faces
<= 1 s, 1M faces <= 5 s, per fixel after load <= 5 ms, memory a few times the mesh's
own arrays.

Run: ``python benchmarks/bench_mesh.py [--max-faces 1000000]``
"""

from __future__ import annotations

import argparse
import gc
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np
import trimesh

from fixstiff.geometry.mesh import load_mesh

R_MAJOR, R_MINOR = 60.0, 20.0  # [mm]


def torus(n_faces: int) -> trimesh.Trimesh:
    """UV torus with about ``n_faces`` triangles (aspect of the grid 3:1 like the radii)."""
    nv = max(8, int(round(np.sqrt(n_faces / 6.0))))
    nu = max(8, int(round(n_faces / (2 * nv))))
    u, v = np.meshgrid(
        np.linspace(0, 2 * np.pi, nu, endpoint=False),
        np.linspace(0, 2 * np.pi, nv, endpoint=False),
        indexing="ij",
    )
    ring = R_MAJOR + R_MINOR * np.cos(v)
    verts = np.column_stack(
        [(ring * np.cos(u)).ravel(), (ring * np.sin(u)).ravel(), (R_MINOR * np.sin(v)).ravel()]
    )
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="ij")
    a = i * nv + j
    b = ((i + 1) % nu) * nv + j
    c = ((i + 1) % nu) * nv + (j + 1) % nv
    d = i * nv + (j + 1) % nv
    faces = np.vstack(
        [
            np.column_stack([a.ravel(), b.ravel(), c.ravel()]),
            np.column_stack([a.ravel(), c.ravel(), d.ravel()]),
        ]
    )
    return trimesh.Trimesh(verts, faces, process=False)


def fixel_points(n: int = 7, seed: int = 0) -> np.ndarray:
    """Points [m] on the analytic torus (the mesh is within a sagitta of them)."""
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0, 2 * np.pi, n), rng.uniform(0, 2 * np.pi, n)
    ring = R_MAJOR + R_MINOR * np.cos(v)
    return 1e-3 * np.column_stack([ring * np.cos(u), ring * np.sin(u), R_MINOR * np.sin(v)])


def run(path: Path, points: np.ndarray) -> dict:
    t0 = time.perf_counter()
    part = load_mesh(path, scale=0.001, cache=False)
    t1 = time.perf_counter()
    part.locate_many(points, fields=None)  # first calls also build the vertex tree
    t2 = time.perf_counter()
    reps = 5
    for _ in range(reps):
        for p in points:
            part.locate(p, max_distance=1e-3)
    t3 = time.perf_counter()
    own = 24 * (part.n_vertices + part.n_faces)  # float64 (n, 3) + int64 (m, 3)
    held = part.sample_points().nbytes + part._faces.nbytes
    return {
        "load": t1 - t0,
        "first": t2 - t1,
        "per_fixel": (t3 - t2) / (reps * len(points)),
        "total": t2 - t0,
        "own_mb": own / 2**20,
        "held_mb": held / 2**20,
    }


def peak_memory(path: Path, points: np.ndarray) -> float:
    gc.collect()
    tracemalloc.start()
    part = load_mesh(path, scale=0.001, cache=False)
    part.locate_many(points)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


_CHILD = """
import sys
import numpy as np, scipy.linalg, scipy.spatial
from fixstiff.geometry.mesh import load_mesh
if len(sys.argv) > 1:
    part = load_mesh(sys.argv[1], scale=0.001, cache=False)
    part.locate_many(np.array(eval(sys.argv[2])))
    assert "trimesh" not in sys.modules
# VmHWM, not ru_maxrss: that keeps the forked parent's size across exec
print([ln for ln in open("/proc/self/status") if ln.startswith("VmHWM")][0].split()[1])
"""


def max_rss_mb(path: Path | None = None, points: np.ndarray | None = None) -> float:
    """Maximum resident set size [MB] of a fresh process loading ``path`` and locating
    ``points`` (without a path: only the imports)."""
    args = [] if path is None else [str(path), repr(points.tolist())]
    out = subprocess.run(
        [sys.executable, "-c", _CHILD, *args], check=True, capture_output=True, text=True
    ).stdout
    return int(out.split()[-1]) / 1024


def say(text: str) -> None:
    sys.stdout.write(text + "\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--max-faces", type=int, default=1_000_000)
    args = parser.parse_args()
    sizes = [
        n for n in (10_000, 30_000, 100_000, 300_000, 1_000_000, 3_000_000) if n <= args.max_faces
    ]
    points = fixel_points()
    rows = []
    rss_base = max_rss_mb()
    with tempfile.TemporaryDirectory() as tmp:
        for n in sizes:
            path = Path(tmp) / f"torus_{n}.stl"
            mesh = torus(n)
            mesh.export(path)
            run(path, points)  # warm the page cache and imports
            best = min((run(path, points) for _ in range(2)), key=lambda r: r["total"])
            best["faces"] = len(mesh.faces)
            best["peak_mb"] = peak_memory(path, points)
            best["rss_mb"] = max_rss_mb(path, points) - rss_base
            rows.append(best)
            path.unlink()
    say(
        f"{'faces':>9} {'load s':>8} {'7 fixels s':>10} {'total s':>8} {'ms/fixel':>9} "
        f"{'peak MB':>8} {'x mesh':>7} {'x held':>7} {'RSS MB':>7} {'x mesh':>7} "
        f"{'mesh MB':>8} {'held MB':>8}"
    )
    for r in rows:
        say(
            f"{r['faces']:>9} {r['load']:>8.3f} {r['first']:>10.3f} {r['total']:>8.3f} "
            f"{1e3 * r['per_fixel']:>9.2f} {r['peak_mb']:>8.0f} "
            f"{r['peak_mb'] / r['own_mb']:>7.1f} {r['peak_mb'] / r['held_mb']:>7.1f} "
            f"{r['rss_mb']:>7.0f} {r['rss_mb'] / r['own_mb']:>7.1f} "
            f"{r['own_mb']:>8.1f} {r['held_mb']:>8.1f}"
        )
    say(
        f"RSS MB = maximum resident set size minus {rss_base:.0f} MB of a process that "
        "only imports numpy, scipy and fixstiff.mesh"
    )
    faces = np.array([r["faces"] for r in rows], dtype=float)
    total = np.array([r["total"] for r in rows])
    big = faces >= 1e5
    if big.sum() >= 2:
        slope = np.polyfit(np.log(faces[big]), np.log(total[big]), 1)[0]
        say(f"growth: total time ~ faces^{slope:.2f} (fitted over >= 100k faces)")


if __name__ == "__main__":
    main()
