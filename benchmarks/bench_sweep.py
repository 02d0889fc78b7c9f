"""Benchmark of preload sweeps (issue 5): 10,000 levels of a seven-fixel 3-D fixture.

The fixture is the shipped ``housing_7fixel`` example (ellipsoid part, 7 Hertz contacts, 2
load cases, 4109 deflection points).  Loading the file is not timed; each run is a full
:func:`fixstiff.sweep.sweep` (contacts located, forces, K at every level, eigenvalues,
classes, deflections over all points, critical preloads).  Also timed: the same without
load cases, two models (Hertz + derived linear) and the pieces of one run.  Target:
10,000 levels in under 0.5 s.

Run: ``python benchmarks/bench_sweep.py [--levels 10000] [--repeat 5]``
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from fixstiff import kernel
from fixstiff.analysis import deflection_points, fixture_kernel
from fixstiff.cli import example_path
from fixstiff.geometry import contacts
from fixstiff.io.fixture_file import load_fixture
from fixstiff.sweep import sweep

TARGET_S = 0.5


def out(text: str) -> None:
    sys.stdout.write(text + "\n")


def best_of(fn, repeat: int) -> float:
    """Smallest wall time of ``repeat`` calls [s]."""
    best = np.inf
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def pieces(fx, f: np.ndarray, repeat: int) -> dict[str, float]:
    """Time the stiffness kernel and the eigenvalues alone, at the sweep's chunk size."""
    from fixstiff.sweep import CHUNK

    cs = contacts.build(fx)
    kern = fixture_kernel(fx, cs, 0.05)
    F = np.outer(f, np.full(cs.k, 1.0 / cs.k))

    def evaluate():
        for i in range(0, len(f), CHUNK):
            kernel.evaluate(kern, F[i : i + CHUNK])

    K = kernel.evaluate(kern, F[:CHUNK]).K
    return {
        "kernel.evaluate": best_of(evaluate, repeat),
        "eigvalsh x2": best_of(lambda: (np.linalg.eigvalsh(K), np.linalg.eigvalsh(K)), repeat),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--levels", type=int, default=10_000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)

    fx = load_fixture(example_path("housing_7fixel")).fixture
    f = np.geomspace(10.0, 1e4, args.levels)
    sweep(fx, f[:10])  # warm up imports and caches
    n_pts = len(deflection_points(fx, contacts.build(fx)))
    rows = [
        ("full sweep (hertz, 2 loads)", lambda: sweep(fx, f)),
        ("no load cases", lambda: sweep(fx.replace(loads=()), f)),
        ("hertz + linear (secant)", lambda: sweep(fx, f, models="hertz,linear")),
    ]
    out(
        f"housing_7fixel: 7 fixels, 3-D, {len(fx.loads)} loads, {n_pts} deflection points; "
        f"{args.levels} levels; best of {args.repeat}"
    )
    out(f"{'case':32s} {'s':>7s} {'us/level':>9s}")
    times = {}
    for name, fn in rows:
        times[name] = best_of(fn, args.repeat)
        out(f"{name:32s} {times[name]:7.3f} {1e6 * times[name] / args.levels:9.1f}")
    for name, t in pieces(fx, f, args.repeat).items():
        out(f"  of which {name:22s} {t:7.3f}")
    full = times["full sweep (hertz, 2 loads)"]
    target = TARGET_S * args.levels / 10_000
    verdict = "met" if full < target else "NOT met"
    out(
        f"target: {args.levels} levels < {target:.3g} s (0.5 s per 10,000) -> "
        f"{full:.3f} s: {verdict}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
