"""The cold load pipeline against what it built before its rewrite (issue 18, goal 1):
every array of the cleaned mesh bit for bit, on the shipped meshes and on a mesh with
every defect the loader repairs (tests/helpers/mesh_zoo.py), also with blocks and
buckets small enough that every block and bucket boundary is crossed."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import mesh_zoo

REFERENCE = np.load(mesh_zoo.REFERENCE)
NAMES = sorted({k.split("/", 1)[0] for k in REFERENCE.files})


@pytest.fixture(scope="module")
def meshes(tmp_path_factory):
    return mesh_zoo.zoo(tmp_path_factory.mktemp("zoo"))


#: Arrays the reference may predate, checked against their definition from referenced
#: ones instead: the deflection grid's occupied cells (branch warm3), its keys' distinct
#: values ascending.
DERIVED = {"defl_grid_cells": lambda s: np.unique(s["defl_grid_key"])}


def _assert_same(name: str, state: dict[str, np.ndarray]) -> None:
    keys = {k.split("/", 1)[1] for k in REFERENCE.files if k.startswith(name + "/")}
    assert set(state) == keys | DERIVED.keys()
    for key, of in DERIVED.items():
        want = of(state)
        assert state[key].dtype == want.dtype and state[key].tobytes() == want.tobytes(), key
    for key in sorted(keys):
        ref, got = REFERENCE[f"{name}/{key}"], state[key]
        assert got.dtype == ref.dtype, key
        assert got.shape == ref.shape, key
        # bit for bit: NaN angles of open edges compare equal, -0.0 differs from 0.0
        assert ref.tobytes() == np.ascontiguousarray(got).tobytes(), key


@pytest.mark.parametrize("name", NAMES)
def test_cleaned_arrays_bit_identical(meshes, name):
    path, scale = meshes[name]
    _assert_same(name, mesh_zoo.built(path, scale))


@pytest.mark.parametrize("name", ["housing", "torture.stl", "torture.obj"])
def test_cleaned_arrays_bit_identical_in_small_blocks(meshes, name, monkeypatch):
    from fixstiff.geometry.mesh import arrays, topology

    monkeypatch.setattr(arrays, "BLOCK", 64)
    monkeypatch.setattr(topology, "ROWS_PER_BUCKET", 256)
    path, scale = meshes[name]
    _assert_same(name, mesh_zoo.built(path, scale))


def test_pair_order_within_an_edge_does_not_matter(meshes, monkeypatch):
    """Which of an edge's two face-edge rows is ``pair_a`` is not fixed by the edge sort
    (the former quicksort left ties in any order; the packed sort takes the lower row
    first), and nothing built from the topology depends on it: with half the pairs
    swapped at random every array is the same."""
    from fixstiff.geometry.mesh import topology

    build = topology.Topology.__init__
    rng = np.random.default_rng(7)

    def swapped(self, faces):
        build(self, faces)
        swap = rng.random(len(self.pair_a)) < 0.5
        self.pair_a[swap], self.pair_b[swap] = self.pair_b[swap], self.pair_a[swap].copy()
        assert swap.any()

    monkeypatch.setattr(topology.Topology, "__init__", swapped)
    for name in ("housing", "torture.stl"):
        path, scale = meshes[name]
        _assert_same(name, mesh_zoo.built(path, scale))


def _corners(meshes) -> np.ndarray:
    data = meshes["torture.stl"][0].read_bytes()
    records = np.frombuffer(
        data, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")], offset=84
    )
    return records["v"].reshape(-1, 3) + np.float32(0.0)


@pytest.mark.parametrize(
    ("hash_bits", "low_bits", "runs"),
    [(17, 12, 4), (15, 12, 18), (24, 0, None), (4, 0, None)],
)
def test_stl_corner_merge_with_weak_hashes(meshes, monkeypatch, hash_bits, low_bits, runs):
    """The binary STL merge with weak hashes: the top ``hash_bits`` of the hash and its
    ``low_bits`` (below the corner index in the packed sort, so only the split sees
    them).  17 + 12 and 15 + 12: 4 and 18 runs of one top-bit value hold different
    corners (the pass-per-run and the table paths) and are split by the full hashes; a
    24-bit hash in the low bits (the packed sort keeps 11 of them) splits many runs; a
    4-bit one collides (rows sorted instead).  The vertices are still exactly the
    distinct corners, each corner maps to its own, and without collisions the vertices
    are in hash order."""
    from fixstiff.geometry.mesh import arrays, stl

    strong = stl._corner_key
    if low_bits:
        top, low = np.uint64(64 - hash_bits), np.uint64((1 << low_bits) - 1)
        monkeypatch.setattr(
            stl, "_corner_key", lambda c: (strong(c) >> top << top) | (strong(c) & low)
        )
    else:
        monkeypatch.setattr(stl, "_corner_key", lambda c: strong(c) >> np.uint64(64 - hash_bits))
    monkeypatch.setattr(arrays, "BLOCK", 64)  # block boundaries in the group checks
    split, found = stl._split_runs, []

    def counted(*args):
        found.append(len(args[3]))
        return split(*args)

    monkeypatch.setattr(stl, "_split_runs", counted)
    corners = _corners(meshes)
    vertices, faces = stl.read_stl(meshes["torture.stl"][0], "part.mesh")
    assert len(found) == 1 and (runs is None or found[0] == runs)
    assert vertices.dtype == np.float64 and faces.dtype == np.int32
    assert np.array_equal(vertices[faces.ravel()], corners.astype(float))
    assert len(np.unique(vertices, axis=0)) == len(vertices) == len(np.unique(corners, axis=0))
    keys = stl._corner_key(vertices.astype(np.float32))
    if len(np.unique(keys)) == len(keys):
        assert np.all(keys[1:] > keys[:-1])
    else:
        assert hash_bits == 4


def test_topology_pair_flags(monkeypatch):
    """``pair_agree`` and ``pair_twin``, read while the edges are sorted, against the
    faces read afterwards; ``pair_agree`` after a flip of some faces as a rebuilt
    topology's (in small buckets: every bucket boundary)."""
    import trimesh

    from fixstiff.geometry.mesh import topology
    from fixstiff.geometry.mesh.arrays import row_vertex

    monkeypatch.setattr(topology, "ROWS_PER_BUCKET", 300)
    ico = trimesh.creation.icosphere(subdivisions=3)
    rng = np.random.default_rng(3)
    faces = np.asarray(ico.faces, dtype=np.int32).copy()
    mask = rng.random(len(faces)) < 0.3
    faces[mask] = faces[mask, ::-1]
    faces = np.vstack([faces, faces[:2, [1, 0, 2]]])  # two faces doubled, one flipped
    topo = topology.Topology(faces)
    flat = faces.ravel()
    np.testing.assert_array_equal(topo.pair_agree, topo.consistent_pairs(faces))
    twin = row_vertex(flat, topo.pair_a, 2) == row_vertex(flat, topo.pair_b, 2)
    np.testing.assert_array_equal(topo.pair_twin, twin)
    assert topo.pair_agree.any() and not topo.pair_agree.all()
    flips = rng.random(len(faces)) < 0.5
    flipped = faces.copy()
    flipped[flips] = flipped[flips, ::-1]
    topo.flip(flips)
    np.testing.assert_array_equal(topo.pair_agree, topo.consistent_pairs(flipped))
    rebuilt = topology.Topology(flipped)
    np.testing.assert_array_equal(topo.pairs, rebuilt.pairs)
    np.testing.assert_array_equal(topo.pair_agree, rebuilt.pair_agree)
