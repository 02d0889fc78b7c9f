"""The maximal point deflection by branch and bound over boxes
(fixstiff.mechanics.deflection.max_displacement) is the brute force's, bit for bit: the
same maximum and the same arg-max index (numpy.argmax's first of exact ties), on random
point clouds, mesh vertices, exact ties and sweep-like and scattered twists."""

from __future__ import annotations

import numpy as np
import pytest

from fixstiff.mechanics.deflection import (
    PRUNE_BLOCK,
    PointBoxes,
    max_displacement,
    point_displacements,
    point_features,
)


def brute(t6: np.ndarray, points: np.ndarray, origin: np.ndarray):
    d = np.linalg.norm(point_displacements(t6, points, origin), axis=-1)
    return d.max(axis=1), np.argmax(d, axis=1)


def check(t6, points, origin):
    got_d, got_i = max_displacement(t6, point_features(points, origin))
    ref_d, ref_i = brute(t6, points, origin)
    np.testing.assert_array_equal(got_i, ref_i)
    np.testing.assert_array_equal(got_d, ref_d)  # exact, not approximate


def twists(rng, n, kind):
    if kind == "scattered":  # analyze's load cases: unrelated directions
        return rng.normal(size=(n, 6)) * np.r_[1e-6 * np.ones(3), 1e-5 * np.ones(3)]
    if kind == "sweep":  # a preload sweep: neighbouring twists close
        base = rng.normal(size=(2, 6)) * 1e-5
        s = np.linspace(0, 1, n)[:, None]
        return (1 - s) * base[0] + s * base[1] + 1e-9 * rng.normal(size=(n, 6))
    if kind == "rotation":  # pure rotations: many points equally far from the axis
        t = np.zeros((n, 6))
        t[:, 3:] = rng.normal(size=(n, 3))
        return t
    raise AssertionError(kind)


def ellipsoid_vertices(n_faces: int) -> np.ndarray:
    import trimesh

    n = max(8, int(round(np.sqrt(n_faces / 4.0))))
    sphere = trimesh.creation.uv_sphere(radius=1.0, count=[n, n])
    return np.asarray(sphere.vertices) * np.r_[0.05, 0.03, 0.02]


@pytest.mark.parametrize("kind", ["scattered", "sweep", "rotation"])
@pytest.mark.parametrize("m", [1, 7, 300, 5000, 20_000, 60_000])
def test_random_clouds_equal_the_brute_force(kind, m):
    rng = np.random.default_rng(m)
    points = rng.normal(size=(m, 3)) * np.r_[0.1, 0.05, 0.02] + np.r_[0.3, -0.1, 0.05]
    origin = rng.normal(size=3) * 0.05
    check(twists(rng, 2 * PRUNE_BLOCK + 9, kind), points, origin)


@pytest.mark.parametrize("n", [3, 40])  # cells tested per twist / at the block's middle
@pytest.mark.parametrize("kind", ["scattered", "sweep", "rotation"])
def test_mesh_vertices_equal_the_brute_force(kind, n):
    rng = np.random.default_rng(4)
    points = ellipsoid_vertices(100_000)
    check(twists(rng, n, kind), points, np.r_[0.01, 0.0, -0.005])


def test_exact_ties_keep_the_first_index():
    """Integer lattice (exact arithmetic): a rotation about z has whole rings of points at
    the same distance, a pure translation moves every point alike; duplicated points tie
    too.  numpy.argmax takes the first of them, and so must the pruned maximum."""
    g = np.arange(-4, 5, dtype=float)
    lattice = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    rng = np.random.default_rng(0)
    points = np.vstack([lattice[rng.permutation(len(lattice))], lattice[::7]])
    t = np.array(
        [
            [0, 0, 0, 0, 0, 1.0],  # about z: the 4 x 9 ... corners of the square rings
            [0, 0, 0, 1.0, 1.0, 0],
            [1.0, 2.0, 0.5, 0, 0, 0],  # translation: all tie, index 0
            [0, 0, 0, 0, 0, 0],  # no motion: all 0, index 0
            [0, 0, 1.0, 0, 0, 2.0],  # a screw about z
        ]
    )
    check(t, points, np.zeros(3))
    d, i = max_displacement(t[2:4], point_features(points, np.zeros(3)))
    assert list(i) == [0, 0]


def test_degenerate_clouds():
    """All points on a line, in a plane, at one place."""
    rng = np.random.default_rng(3)
    line = np.outer(rng.uniform(-1, 1, 2000), [0.3, 0.1, 0.0])
    plane = np.c_[rng.uniform(-1, 1, (2000, 2)), np.zeros(2000)]
    one = np.tile([[0.2, 0.1, 0.3]], (500, 1))
    for pts in (line, plane, one):
        check(twists(rng, 50, "scattered"), pts, np.zeros(3))


def test_radius_is_the_largest_distance_from_the_origin():
    rng = np.random.default_rng(5)
    points = rng.normal(size=(1000, 3))
    origin = np.r_[0.1, 0.2, 0.3]
    r = points - origin
    assert PointBoxes(points, origin).radius == float(np.sqrt(np.max(np.sum(r * r, axis=1))))


def test_cell_bounds_hold_over_their_points():
    """The bound of :meth:`PointBoxes.upper2` over each grid cell is at least the
    quadratic form at every point of the cell (the premise of the pruning), on both grids,
    and a cell's points are exactly those that :meth:`PointBoxes.cell_of` puts in it."""
    from fixstiff.mechanics.deflection import COARSE_CELLS, SPLIT, _coefficients

    rng = np.random.default_rng(6)
    points = ellipsoid_vertices(50_000) + 1e-3 * rng.normal(size=(1, 3))
    pb = PointBoxes(points, np.r_[0.01, 0.02, 0.0])
    u = twists(rng, 20, "scattered")
    u /= np.linalg.norm(u * np.r_[1, 1, 1, [pb._grid["R"]] * 3], axis=1)[:, None]
    c = _coefficients(u)
    q = c @ pb.features(np.arange(len(points)))
    for n in (COARSE_CELLS, COARSE_CELLS * SPLIT):
        ijk = pb.cell_of(np.arange(len(points)), n)
        cells, which = np.unique(np.ravel_multi_index(tuple(ijk), (n, n, n)), return_inverse=True)
        bound = pb.upper2(c, u, np.stack(np.unravel_index(cells, (n, n, n))), n)
        assert np.all(bound[:, which.ravel()] >= q)
        assert len(cells) > 1
    key = np.ravel_multi_index(
        tuple(pb.cell_of(np.arange(len(points)), COARSE_CELLS)), (COARSE_CELLS,) * 3
    )
    np.testing.assert_array_equal(key, pb._grid["key"])


def test_analyze_of_the_mesh_example_takes_the_brute_force_maximum():
    """analyze's maximal deflection of each load of the shipped 5,120-face mesh example
    (through the kernel, as sweep and the study take it) is the brute force's over
    analysis.deflection_points, value and point."""
    from pathlib import Path

    from fixstiff import analyze, load_fixture
    from fixstiff.analysis import deflection_points
    from fixstiff.geometry import contacts
    from fixstiff.geometry.mesh import cache
    from fixstiff.mechanics.deflection import full_twist

    path = Path(__file__).parent.parent / "fixstiff" / "examples" / "housing_mesh.yaml"
    with cache.disabled():
        fixture = load_fixture(path).fixture
        result = analyze(fixture)
        points = deflection_points(fixture, contacts.build(fixture))
    assert len(points) >= 2560
    origin = np.asarray(fixture.part.origin, float)
    for load in result.loads:
        d, i = brute(full_twist(load.twist, False)[None], points, origin)
        assert load.max_point_deflection == d[0]
        np.testing.assert_array_equal(load.max_point, points[i[0]])


def test_mesh_sample_points_are_a_read_only_view():
    from pathlib import Path

    from fixstiff.geometry.mesh import cache, load_mesh

    stl = Path(__file__).parent.parent / "fixstiff" / "examples" / "housing.stl"
    with cache.disabled():
        mesh = load_mesh(stl, 0.001)
    pts = mesh.sample_points()
    assert not pts.flags.writeable
    assert np.shares_memory(pts, mesh._vertices)
    with pytest.raises(ValueError):
        pts[0, 0] = 1.0


def _head_and_tail(rng):
    """A mesh's vertices (the tail, with its coarse grid built beforehand) after seven
    'contacts' (the head): on the surface, far outside the tail's box, and copies of tail
    points (exact ties that the head's lower index must win)."""
    tail = ellipsoid_vertices(100_000)
    far = np.argmax(np.sum(tail * tail, axis=1))
    head = np.vstack(
        [
            tail[[5, 17]],
            [[0.2, -0.1, 0.05]],  # outside the tail's box: the box of all points is larger
            tail[[far, far]],  # ties with the tail's farthest point
            rng.normal(size=(2, 3)) * 0.01,
        ]
    )
    return head, tail


@pytest.mark.parametrize("kind", ["scattered", "rotation"])
@pytest.mark.parametrize("n", [3, 40])
def test_a_grid_given_for_the_last_points_equals_the_brute_force(kind, n):
    """A grid built beforehand over the last points (a mesh part's vertices, restored from
    the mesh cache) with the contacts before them: the same value and index as the brute
    force and as the grid built over all points."""
    from fixstiff.mechanics.deflection import CoarseGrid

    rng = np.random.default_rng(8)
    head, tail = _head_and_tail(rng)
    points = np.vstack([head, tail])
    origin = np.r_[0.01, 0.0, -0.005]
    t = twists(rng, n, kind)
    pb = PointBoxes(points, origin, CoarseGrid.build(tail))
    assert pb._grid["first"] == len(head) and len(pb._grid["key"]) == len(tail)
    got_d, got_i = max_displacement(t, pb)
    ref_d, ref_i = brute(t, points, origin)
    np.testing.assert_array_equal(got_i, ref_i)
    np.testing.assert_array_equal(got_d, ref_d)
    all_d, all_i = max_displacement(t, point_features(points, origin))
    np.testing.assert_array_equal(all_i, ref_i)
    np.testing.assert_array_equal(all_d, ref_d)
    # R (the pruning's scale) is that of the box of every point, head included
    assert pb._grid["R"] == PointBoxes(points, origin)._grid["R"]
    # a translation moves every point alike: all tie, and the first (a head point) wins
    d, i = max_displacement(np.array([[1e-6, 2e-6, 5e-7, 0, 0, 0]]), pb)
    assert (
        list(i) == [0]
        and d[0] == brute(np.array([[1e-6, 2e-6, 5e-7, 0, 0, 0]]), points, origin)[0][0]
    )


def test_cell_bounds_of_a_given_grid_hold_over_its_points():
    """With a grid given for the last points, its cells (in its own frame, not the box of
    every point) bound the quadratic form at each of its points."""
    from fixstiff.mechanics.deflection import COARSE_CELLS, SPLIT, CoarseGrid, _coefficients

    rng = np.random.default_rng(9)
    head, tail = _head_and_tail(rng)
    pb = PointBoxes(np.vstack([head, tail]), np.r_[0.01, 0.02, 0.0], CoarseGrid.build(tail))
    u = twists(rng, 20, "scattered")
    u /= np.linalg.norm(u * np.r_[1, 1, 1, [pb._grid["R"]] * 3], axis=1)[:, None]
    c = _coefficients(u)
    ids = np.arange(len(tail))
    q = c @ pb.features(ids + len(head))
    for n in (COARSE_CELLS, COARSE_CELLS * SPLIT):
        ijk = pb.cell_of(ids, n)
        cells, which = np.unique(np.ravel_multi_index(tuple(ijk), (n, n, n)), return_inverse=True)
        bound = pb.upper2(c, u, np.stack(np.unravel_index(cells, (n, n, n))), n)
        assert np.all(bound[:, which.ravel()] >= q)
    key = np.ravel_multi_index(tuple(pb.cell_of(ids, COARSE_CELLS)), (COARSE_CELLS,) * 3)
    np.testing.assert_array_equal(key, pb._grid["key"])


def test_coarse_grid_is_the_one_point_boxes_builds_and_its_state_is_checked():
    """CoarseGrid.build is the grid PointBoxes builds over all points (same box and
    keys); its state round-trips, and check_state refuses what could index outside."""
    from fixstiff.mechanics.deflection import COARSE_CELLS, CoarseGrid

    points = ellipsoid_vertices(50_000)
    grid = CoarseGrid.build(points)
    pb = PointBoxes(points, np.zeros(3))
    np.testing.assert_array_equal(grid.key, pb._grid["key"])
    np.testing.assert_array_equal(grid.lo, pb._grid["lo"])
    assert grid.extent == pb._grid["extent"] and pb._grid["first"] == 0
    state = grid.state()
    assert CoarseGrid.check_state(state, len(points)) == ""
    back = CoarseGrid.from_state(state)
    for a, b in ((back.lo, grid.lo), (back.hi, grid.hi), (back.key, grid.key)):
        np.testing.assert_array_equal(a, b)
    # the cells: each key once, ascending, what PointBoxes queries
    np.testing.assert_array_equal(grid.cells, np.unique(grid.key))
    assert grid.cells.dtype == np.uint32 and back.cells is state["cells"]
    np.testing.assert_array_equal(pb._grid["occupied"], np.unique(grid.key))
    bad_key = state["key"].copy()
    bad_key[3] = COARSE_CELLS**3
    cells = state["cells"]
    unlisted = state["key"].copy()  # a key in range, its cell not among the cells
    unlisted[7] = np.setdiff1d(np.arange(COARSE_CELLS**3, dtype=np.uint32), cells)[0]
    missing = np.delete(cells, len(cells) // 2)  # a point's cell left out
    extra = np.union1d(cells, [np.setdiff1d(np.arange(10, dtype=np.uint32), cells)[0]])
    assert CoarseGrid.check_state({**state, "cells": extra}, len(points)) == ""
    bad_box = state["box"].copy()
    bad_box[4] = np.nan
    flipped = state["box"][[3, 4, 5, 0, 1, 2]]
    cases = [
        ({**state, "key": bad_key}, "deflection cell key out of range"),
        ({**state, "key": state["key"][:-1]}, "deflection grid shape"),
        ({**state, "key": state["key"].astype(np.int64)}, "deflection grid dtype"),
        ({**state, "box": bad_box}, "deflection grid box"),
        ({**state, "box": flipped}, "deflection grid box"),
        ({**state, "key": unlisted}, "deflection cell key not among the cells"),
        ({**state, "cells": missing}, "deflection cell key not among the cells"),
        ({**state, "cells": cells[::-1].copy()}, "deflection grid cells"),
        ({**state, "cells": np.r_[cells, cells[-1]]}, "deflection grid cells"),
        ({**state, "cells": np.r_[cells, np.uint32(COARSE_CELLS**3)]}, "deflection grid cells"),
        ({**state, "cells": cells.astype(np.int64)}, "deflection grid dtype"),
        ({**state, "cells": cells[None]}, "deflection grid dtype"),
    ]
    for bad, why in cases:
        assert CoarseGrid.check_state(bad, len(points)) == why
    with pytest.raises(ValueError):
        PointBoxes(points[:10], np.zeros(3), grid)  # more grid points than points


@pytest.mark.parametrize("size", [1, 700, 40_000, 3_000_000])
def test_split_cells_is_numpy_unique_by_either_route(size):
    """_split_cells' table (a range of at most TABLE_CELLS_PER_POINT cells a point) and
    its numpy.unique route give numpy.unique's cells and, for any alive mask, each point's
    alive cell's rank (-1 where dead): the same arrays, exactly."""
    from fixstiff.mechanics.deflection import TABLE_CELLS_PER_POINT, _split_cells

    rng = np.random.default_rng(size)
    cell = rng.integers(0, size, 20_000)
    cell[:3] = size - 1, 0, size - 1  # the range's ends, repeated
    ref_cells, which = np.unique(cell, return_inverse=True)
    cells, rank_of = _split_cells(cell, size)
    assert (size <= TABLE_CELLS_PER_POINT * len(cell)) == (size <= 320_000)
    np.testing.assert_array_equal(cells, ref_cells)
    assert cells.dtype == ref_cells.dtype
    for alive in (
        rng.random(len(cells)) < 0.3,
        np.ones(len(cells), bool),
        np.zeros(len(cells), bool),
    ):
        rank = np.full(len(cells), -1)
        rank[alive] = np.arange(alive.sum())
        got = rank_of(alive)
        np.testing.assert_array_equal(got, rank[which.ravel()])
        assert got.dtype == np.int64


def test_candidates_are_the_same_with_the_coarse_cells_made_once():
    """PointBoxes.coarse (the occupied coarse cells' centres and features, made once) and
    _candidates' table route: the candidates of repeated queries are those of the cells'
    bounds recomputed per query by upper2 (the same cells kept), and the maximum the
    brute force's."""
    from fixstiff.mechanics.deflection import COARSE_CELLS, _candidates, _coefficients

    rng = np.random.default_rng(11)
    points = ellipsoid_vertices(60_000)
    origin = np.r_[0.01, -0.02, 0.005]
    pb = PointBoxes(points, origin)
    n = COARSE_CELLS
    ijk, m, X = pb.coarse
    fresh = np.stack(np.unravel_index(pb._grid["occupied"], (n, n, n)))
    np.testing.assert_array_equal(ijk, fresh)
    for _ in range(3):
        u = twists(rng, 2, "scattered")
        u /= np.linalg.norm(u * np.r_[1, 1, 1, [pb._grid["R"]] * 3], axis=1)[:, None]
        c = _coefficients(u)
        np.testing.assert_array_equal(pb._upper2_at(c, u, m, X, n), pb.upper2(c, u, fresh, n))
        ids = _candidates(pb, u, c, np.full(len(u), 1e-12))
        assert np.all(np.diff(ids) > 0)
        check(u * 1e-6, points, origin)


@pytest.mark.parametrize("per_point", [0, 10**9])
def test_maximum_is_the_brute_forces_through_either_split_route(monkeypatch, per_point):
    """Every split by numpy.unique (0) or every split by a table (10^9): the maximum and
    its index are the brute force's, bit for bit, either way."""
    from fixstiff.mechanics import deflection

    monkeypatch.setattr(deflection, "TABLE_CELLS_PER_POINT", per_point)
    rng = np.random.default_rng(12)
    points = ellipsoid_vertices(80_000)
    for kind in ("scattered", "rotation"):
        check(twists(rng, 3, kind), points, np.r_[0.003, 0.0, -0.01])


def test_coarse_grid_check_reads_every_block_of_keys(monkeypatch):
    """check_state gathers the keys block by block (CHECK_BLOCK): a key out of range or
    not among the cells is found in any block, the last and partial one included."""
    from fixstiff.mechanics import deflection
    from fixstiff.mechanics.deflection import COARSE_CELLS, CoarseGrid

    monkeypatch.setattr(deflection, "CHECK_BLOCK", 8)
    state = CoarseGrid.build(ellipsoid_vertices(2_000)).state()
    m = len(state["key"])
    assert m % 8 and CoarseGrid.check_state(state, m) == ""
    free = np.setdiff1d(np.arange(COARSE_CELLS**3, dtype=np.uint32), state["cells"])[0]
    for at in (0, 7, 8, m // 2, m - 1):
        for value, why in (
            (COARSE_CELLS**3, "deflection cell key out of range"),
            (free, "deflection cell key not among the cells"),
        ):
            key = state["key"].copy()
            key[at] = value
            assert CoarseGrid.check_state({**state, "key": key}, m) == why
    empty = {"box": state["box"], "key": state["key"][:0], "cells": state["cells"][:0]}
    assert CoarseGrid.check_state(empty, 0) == ""
