"""The mesh's numpy search structures (fixstiff.geometry.mesh.proximity) against brute force.

CellGrid replaced scipy's k-d tree: its ball query must be a superset of the exact ball
within the stated slack, its nearest point and k-th nearest distance exactly those of a
search over every point (the same distance formula), on point sets of every shape the
meshes give (a closed surface, a flat face, a line of points, duplicates, one point).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fixstiff.geometry.mesh.arrays import unique_ids
from fixstiff.geometry.mesh.proximity import BALL_SLACK, BoundedTree, CellGrid


def _dist(points, p):
    d = points - p
    return np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2])


def _sets():
    rng = np.random.default_rng(3)
    u = rng.normal(size=(3000, 3))
    ellipsoid = u / np.linalg.norm(u, axis=1)[:, None] * [0.06, 0.04, 0.03]
    flat = np.column_stack([rng.uniform(-0.05, 0.05, (800, 2)), np.full(800, 0.01)])
    line = np.outer(np.linspace(0.0, 1.0, 200), [0.3, -0.1, 0.2]) + 5.0
    dup = np.repeat(ellipsoid[:50], 3, axis=0)  # every point three times
    return {
        "ellipsoid": ellipsoid,
        "flat": flat,
        "line": line,
        "duplicates": dup,
        "one point": np.array([[0.01, 0.02, 0.03]]),
        "two equal points": np.zeros((2, 3)),
    }


SETS = _sets()


def _queries(points, rng):
    lo, hi = points.min(axis=0), points.max(axis=0)
    size = max(float((hi - lo).max()), 1e-3)
    out = [points[i] for i in rng.choice(len(points), min(20, len(points)), replace=False)]
    out += [points[i] + rng.normal(size=3) * size * 1e-3 for i in range(min(20, len(points)))]
    out += [lo + rng.uniform(size=3) * (hi - lo) for _ in range(10)]  # inside the box
    out += [hi + size * 3.0, lo - [size * 10.0, 0.0, 0.0]]  # far outside
    return out, size


@pytest.mark.parametrize("name", list(SETS))
def test_cell_grid_equals_brute_force(name):
    points = SETS[name]
    grid = CellGrid(points)
    rng = np.random.default_rng(11)
    queries, size = _queries(points, rng)
    for p in queries:
        d = _dist(points, p)
        # nearest: the smallest distance, the lowest index among equally near points
        i = grid.nearest(p)
        assert d[i] == d.min() and i == int(np.flatnonzero(d == d.min())[0])
        for k in (1, 2, 7, len(points)):
            if k <= len(points):
                assert grid.kth_distance(p, k) == np.sort(d)[k - 1]
        assert grid.kth_distance(p, len(points) + 1) == math.inf
        for r in (0.0, size * 1e-4, size * 0.01, size * 0.2, size * 5.0, float(d.min())):
            got = grid.ball(p, r)
            assert np.all(np.diff(got) > 0)  # ascending, no repeats
            assert set(np.flatnonzero(d <= r)) <= set(got.tolist())
            assert np.all(d[got] <= r * (1 + BALL_SLACK))


def test_empty_grid():
    grid = CellGrid(np.empty((0, 3)))
    assert len(grid.ball(np.zeros(3), 1.0)) == 0
    assert grid.kth_distance(np.zeros(3), 1) == math.inf
    with pytest.raises(ValueError, match="empty"):
        grid.nearest(np.zeros(3))


def test_bounded_tree_finds_every_primitive_within_reach():
    """Centres with radii spread over six powers of two (several bins): ``within`` returns,
    ascending, every primitive whose ball (centre, radius) reaches within the distance."""
    rng = np.random.default_rng(5)
    centres = rng.uniform(-1.0, 1.0, (2000, 3))
    radii = 2.0 ** rng.uniform(-8, -2, 2000)
    tree = BoundedTree(centres, radii)
    assert len(tree.bins) >= 5
    assert np.array_equal(tree.centres_of(np.arange(2000)), centres)
    for p in rng.uniform(-1.2, 1.2, (30, 3)):
        gap = _dist(centres, p) - radii
        for distance in (0.0, 0.01, 0.1):
            got = tree.within(p, distance)
            assert np.all(np.diff(got) > 0)
            assert set(np.flatnonzero(gap <= distance)) <= set(got.tolist())
        seeds = tree.nearest_centres(p)
        assert len(seeds) == len(tree.bins)
        for (_, ids, _), s in zip(tree.bins, seeds, strict=True):
            assert _dist(centres[[s]], p)[0] == _dist(centres[ids], p).min()


@pytest.mark.parametrize("shape", [(0,), (1,), (2,), (7,), (500,), (40, 3)])
@pytest.mark.parametrize("dtype", [np.int32, np.int64])
def test_unique_ids_is_np_unique(shape, dtype):
    ids = np.random.default_rng(1).integers(-3, 60, size=shape).astype(dtype)
    got, want = unique_ids(ids), np.unique(ids)
    assert got.dtype == want.dtype and np.array_equal(got, want)
