"""Benchmark of layout optimisation (``fixstiff optimize``) on the shipped example.

``fixtures/block_optimize.yaml``: a box on 3-2-1 locators with three clamps, C1 moving
over its face (2 variables) and L3 over a box (3 variables), no load cases.  Timed: the
whole :func:`fixstiff.optimize.optimize` run at the file's settings (seed 1, popsize 6,
maxiter 20), and side by side a plain loop of ``analyze`` + ``check.evaluate`` over the
same number of layouts (the file's fixture with C1 and L3 moved to random points of
their faces), so the search's own cost (regions, snapping, differential evolution,
write-back) is the difference.

Run: ``python benchmarks/bench_optimize.py [--repeat 3]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from fixstiff.analysis import analyze
from fixstiff.check import evaluate, loads_held
from fixstiff.errors import FixstiffError
from fixstiff.io.fixture_file import load_fixture
from fixstiff.io.optimize_spec import read_optimize
from fixstiff.optimize import moved_fixture, optimize

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "fixtures" / "block_optimize.yaml"


def out(text: str) -> None:
    sys.stdout.write(text + "\n")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    text = EXAMPLE.read_text()
    doc = load_fixture(EXAMPLE)
    spec = read_optimize(doc, text, EXAMPLE.parent)
    runs, n = [], 0
    for _ in range(args.repeat):
        t = time.perf_counter()
        res = optimize(doc, text, spec, output=ROOT / "best.yaml")
        runs.append(time.perf_counter() - t)
        n = res.evaluations
    rng = np.random.default_rng(0)
    loops = []
    for _ in range(args.repeat):
        t = time.perf_counter()
        for _ in range(n):
            points = []
            for g in spec.regions:
                p = g.place(rng.uniform(g.lower, g.upper)).point
                points.append(doc.fixture.fixels[g.index].point if p is None else p)
            fx = moved_fixture(doc.fixture, spec, np.array(points))
            try:
                an = analyze(fx)
                evaluate(an, doc.requirements)
                loads_held(an)
            except FixstiffError:  # refused layouts cost their analysis too
                pass
        loops.append(time.perf_counter() - t)
    med, lo = float(np.median(runs)), float(np.median(loops))
    out(f"block_optimize: {n} layouts, {len(spec.regions)} fixels, 5 variables")
    out(f"| run | median [s] (min-max), {args.repeat} runs | per layout [ms] |")
    out("|---|---|---|")
    out(
        f"| `optimize` (seed 1, popsize 6, maxiter 20) | {med:.2f} ({min(runs):.2f}-"
        f"{max(runs):.2f}) | {1e3 * med / n:.1f} |"
    )
    out(
        f"| loop: place + `analyze` + `check.evaluate` | {lo:.2f} ({min(loops):.2f}-"
        f"{max(loops):.2f}) | {1e3 * lo / n:.1f} |"
    )
    out(f"search overhead: {100 * (med - lo) / lo:+.0f} % of the loop")


if __name__ == "__main__":
    main()
