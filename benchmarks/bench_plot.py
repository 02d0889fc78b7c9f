"""Benchmark of ``analyze --plot`` on large meshes (issue 15): the drawing sheet of a part
of up to ~1.3M faces.  Target: the sheet of a 1M-face part in under 3 s (the mesh load
and the analysis are timed apart: they are not the picture's cost).

The part is the housing ellipsoid (60 x 40 x 30 mm) as a subdivided icosphere written as
binary STL in millimetres, with the seven fixels of ``housing_mesh.yaml``.  Times the
decimation alone, then the whole sheet (build + draw + PNG write) by face count; best of
two runs each, after one warm-up sheet (imports, font cache).

Run: ``python benchmarks/bench_plot.py [--max-level 8]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import trimesh
import yaml

from fixstiff.analysis import analyze
from fixstiff.io.fixture_file import load_fixture
from fixstiff.render import view3d
from fixstiff.render.fixture_plot import save_fixture_plot

HERE = Path(__file__).resolve().parent
EXAMPLE = HERE.parent / "fixstiff" / "examples" / "housing_mesh.yaml"


def _fixture(tmp: Path, level: int) -> tuple[Path, int]:
    sphere = trimesh.creation.icosphere(subdivisions=level)
    mesh = trimesh.Trimesh(sphere.vertices * [60.0, 40.0, 30.0], sphere.faces, process=False)
    stl = tmp / f"housing_{level}.stl"
    mesh.export(stl)
    doc = yaml.safe_load(EXAMPLE.read_text())
    doc["part"]["mesh"] = stl.name
    path = tmp / f"housing_{level}.yaml"
    path.write_text(yaml.safe_dump(doc))
    return path, len(mesh.faces)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--max-level", type=int, default=8, help="icosphere subdivisions")
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        warm, _ = _fixture(tmp, 4)
        save_fixture_plot(analyze(load_fixture(warm).fixture), tmp / "warm.png")
        for level in range(5, args.max_level + 1):
            path, faces = _fixture(tmp, level)
            t0 = time.perf_counter()
            an = analyze(load_fixture(path).fixture)
            t_an = time.perf_counter() - t0
            t_dec = t_plot = float("inf")
            for _ in range(2):
                t0 = time.perf_counter()
                view3d.part_surface(an.fixture)
                t_dec = min(t_dec, time.perf_counter() - t0)
                t0 = time.perf_counter()
                save_fixture_plot(an, tmp / "sheet.png")
                t_plot = min(t_plot, time.perf_counter() - t0)
            rows.append((faces, t_an, t_dec, t_plot))
            print(
                f"{faces:>9,} faces: load+analyze {t_an:6.2f} s, decimate {t_dec:5.2f} s, "
                f"sheet {t_plot:5.2f} s",
                flush=True,
            )
    print("\n| faces | load + analyze [s] | decimate [s] | sheet (PNG) [s] |")
    print("|---:|---:|---:|---:|")
    for faces, t_an, t_dec, t_plot in rows:
        print(f"| {faces:,} | {t_an:.2f} | {t_dec:.2f} | {t_plot:.2f} |")
    big = [r for r in rows if r[0] >= 1_000_000]
    if big:
        ok = all(r[3] < 3.0 for r in big)
        print(f"\ntarget (sheet of a >= 1M-face part < 3 s): {'met' if ok else 'MISSED'}")


if __name__ == "__main__":
    main()
