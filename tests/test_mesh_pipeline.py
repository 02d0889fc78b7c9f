"""The cold load pipeline against what it built before its rewrite (issue 18, goal 1):
every array of the cleaned mesh bit for bit, on the shipped meshes and on a mesh with
every defect the loader repairs (tests/helpers/mesh_zoo.py), also with blocks and
buckets small enough that every block and bucket boundary is crossed."""

from __future__ import annotations

import os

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


def _split_counter(monkeypatch) -> list[int]:
    """The new vertices :func:`.stl._split_runs` splits off, per call."""
    from fixstiff.geometry.mesh import stl

    split, found = stl._split_runs, []

    def counted(corners, inverse, unique, wrong):
        found.append(len(np.unique(corners[wrong], axis=0)))
        return split(corners, inverse, unique, wrong)

    monkeypatch.setattr(stl, "_split_runs", counted)
    return found


def _weaken(monkeypatch, top_bits: int, low_bits: int) -> None:
    """The corner hash cut to its top ``top_bits`` and low ``low_bits`` (below the corner
    index in the packed sort, so the runs never see them)."""
    from fixstiff.geometry.mesh import stl

    strong = stl._corner_key
    top, low = np.uint64(64 - top_bits), np.uint64((1 << low_bits) - 1)
    monkeypatch.setattr(stl, "_corner_key", lambda c: (strong(c) >> top << top) | (strong(c) & low))


@pytest.mark.parametrize(
    ("hash_bits", "low_bits", "path"),
    [(64, 0, None), (17, 12, "few"), (15, 12, "many"), (4, 0, "many")],
)
def test_stl_corner_merge_with_weak_hashes(meshes, monkeypatch, hash_bits, low_bits, path):
    """The binary STL merge with weak hashes (:func:`_weaken`): 17 and 15 top bits put
    different corners in one run a few times (new vertices moved in by a pass each) and
    more than ``_FEW_NEW`` times (through a table), 4 bits almost all of them.  The
    vertices are still exactly the distinct corners, each corner maps to its own, and
    the vertices are numbered in the order of their first corners: the ASCII reader's
    :func:`.repair.merge_exact` of the same corners, bit for bit."""
    from fixstiff.geometry.mesh import arrays, repair, stl

    if hash_bits < 64:
        _weaken(monkeypatch, hash_bits, low_bits)
    monkeypatch.setattr(arrays, "BLOCK", 64)  # block boundaries in the group checks
    found = _split_counter(monkeypatch)
    corners = _corners(meshes)
    vertices, faces = stl.read_stl(meshes["torture.stl"][0], "part.mesh")
    if path is None:
        assert found == []
    else:
        assert len(found) == 1 and (found[0] <= stl._FEW_NEW) == (path == "few")
    assert vertices.dtype == np.float64 and faces.dtype == np.int32
    assert np.array_equal(vertices[faces.ravel()], corners.astype(float))
    assert len(np.unique(vertices, axis=0)) == len(vertices) == len(np.unique(corners, axis=0))
    ref_v, ref_f = repair.merge_exact(
        corners.astype(float), np.arange(len(corners), dtype=np.int32).reshape(-1, 3)
    )
    assert ref_v.tobytes() == vertices.tobytes()
    assert ref_f.tobytes() == faces.tobytes()


@pytest.mark.parametrize(("top_bits", "path"), [(64, None), (12, "few"), (8, "many"), (3, "many")])
def test_stl_vertices_in_first_occurrence_order(tmp_path, monkeypatch, top_bits, path):
    """Corners of a mesh with many shared, repeated and -0.0 coordinates, faces shuffled:
    the binary reader numbers the vertices by their first corner in the file (vertex k's
    first corner comes before vertex k + 1's), with hashes weakened to their top bits
    and 12 low bits (:func:`_weaken`; new vertices split off by a pass each, or through
    the table)."""
    from fixstiff.geometry.mesh import stl

    rng = np.random.default_rng(11)
    grid = rng.integers(-3, 4, size=(400, 3)).astype(np.float32)
    grid[rng.random(grid.shape) < 0.2] = -0.0
    tri = grid[rng.integers(0, len(grid), size=(3000, 3))]
    file = tmp_path / "grid.stl"
    mesh_zoo.write_stl(file, tri)
    corners = tri.reshape(-1, 3) + np.float32(0.0)
    expected = np.unique(corners, axis=0, return_index=True)[1]
    if top_bits < 64:
        _weaken(monkeypatch, top_bits, 12)
    found = _split_counter(monkeypatch)
    vertices, faces = stl.read_stl(file, "part.mesh")
    if path is None:
        assert found == []
    else:
        assert len(found) == 1 and (found[0] <= stl._FEW_NEW) == (path == "few")
    first = np.full(len(vertices), faces.size)
    np.minimum.at(first, faces.ravel(), np.arange(faces.size))
    assert np.all(np.diff(first) > 0)
    np.testing.assert_array_equal(first, np.sort(expected))
    assert np.array_equal(vertices[faces.ravel()], corners.astype(float))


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


def test_binary_and_ascii_stl_build_the_same_mesh(meshes):
    """Both STL readers number the vertices by their first corners (the binary one merges
    float32 bit patterns, the ASCII one float64 values of the same numbers), so the two
    copies of the torture mesh clean into the same arrays, bit for bit."""
    binary = mesh_zoo.built(*meshes["torture.stl"])
    text = mesh_zoo.built(*meshes["torture_ascii.stl"])
    assert set(binary) == set(text)
    for key in sorted(binary):
        assert binary[key].tobytes() == text[key].tobytes(), key


@pytest.mark.parametrize(("shuffle", "block"), [(False, None), (True, None), (True, 16)])
def test_components_are_scipys(monkeypatch, shuffle, block):
    """:func:`.arrays.components` against scipy's ``connected_components`` (the labels
    the shells and the winding had before): a mesh's face graph in file order and
    shuffled (more hooking rounds), with isolated nodes, a graph of many small
    components, and no edges; in blocks of 128 edges too (a block's hooks then meet
    ends that earlier blocks took off their roots)."""
    import trimesh
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    from fixstiff.geometry.mesh import arrays
    from fixstiff.geometry.mesh.arrays import components
    from fixstiff.geometry.mesh.topology import Topology

    if block is not None:
        monkeypatch.setattr(arrays, "BLOCK", block)

    rng = np.random.default_rng(5)
    ico = trimesh.creation.icosphere(subdivisions=4)
    faces = np.asarray(ico.faces, dtype=np.int32)
    faces = np.vstack([faces, faces[:300] + len(ico.vertices)])  # an open second shell
    if shuffle:
        faces = faces[rng.permutation(len(faces))]
    topo = Topology(faces)
    graphs = [(len(faces) + 7, topo.pair_a // 3, topo.pair_b // 3)]
    a = rng.integers(0, 5000, 3000)
    graphs.append((5000, a, np.minimum(a + rng.integers(0, 3, 3000), 4999)))
    graphs.append((10, np.empty(0, np.int32), np.empty(0, np.int32)))
    for n, a, b in graphs:
        graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(n, n))
        count, label = connected_components(graph, directed=False)
        got_count, got = components(n, a, b)
        assert got_count == count
        assert got.dtype == np.int32
        np.testing.assert_array_equal(got, label)


@pytest.mark.parametrize("spread", [1e-3, 1e-9])
def test_close_pairs_are_the_k_d_trees(monkeypatch, spread):
    """The vertex merge's pairs within the radius, by passes over the sorted projections,
    against scipy's ``query_pairs``: clusters of 1-6 points, some pairs exactly at the
    radius along an axis; with clusters so tight that the passes give up to the tree
    (``_MAX_OFFSET`` lowered)."""
    from scipy.spatial import cKDTree

    from fixstiff.geometry.mesh import repair

    rng = np.random.default_rng(9)
    centres = rng.random((400, 3))
    points = np.repeat(centres, rng.integers(1, 7, 400), axis=0)
    points = points + rng.normal(scale=spread, size=points.shape)
    radius = 2e-3
    edge = points[:5] + [radius, 0.0, 0.0]  # at the radius (x only: exact)
    points = np.vstack([points, edge])
    ref = cKDTree(points).query_pairs(radius, output_type="ndarray")
    for limit in (repair._MAX_OFFSET, 2):
        monkeypatch.setattr(repair, "_MAX_OFFSET", limit)
        got = repair._close_pairs(points, points @ repair._SWEEP, radius)
        assert len(got) > len(centres)
        key = lambda p: np.unique(p[:, 0] * len(points) + p[:, 1])  # noqa: E731
        np.testing.assert_array_equal(key(got), key(np.sort(ref, axis=1)))


def test_row_products_are_numpys():
    """:func:`.arrays.dot_rows` and :func:`.arrays.cross_rows` against ``np.einsum`` and
    ``np.cross``, bit for bit, on rows of every magnitude and sign (the face data of the
    pinned meshes are built with them)."""
    from fixstiff.geometry.mesh.arrays import cross_rows, dot_rows

    rng = np.random.default_rng(4)
    for n in (1, 7, 1000, 40000):
        a = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-8, 8, size=(n, 1))
        b = rng.normal(size=(n, 3)) * 10.0 ** rng.integers(-8, 8, size=(n, 1))
        assert dot_rows(a, b).tobytes() == np.einsum("ij,ij->i", a, b).tobytes()
        assert dot_rows(a, a).tobytes() == np.einsum("ij,ij->i", a, a).tobytes()
        assert cross_rows(a, b).tobytes() == np.cross(a, b).tobytes()


class _Libc:
    """A stand-in for glibc that records its calls."""

    def __init__(self):
        self.calls = []

    def mallopt(self, param, value):
        self.calls.append(("mallopt", param, value))
        return 1

    def malloc_trim(self, pad):
        self.calls.append(("malloc_trim", pad))
        return 1


def test_steady_heap_holds_the_heap_while_building_then_settles_it(monkeypatch):
    """:func:`.arrays.steady_heap` (opted in): trimming off and 32 MiB blocks from the
    heap while a mesh is built, then glibc's settled thresholds and the free memory given
    back -- also when the build raises; a no-op without glibc.  (Every pinned mesh above
    is built inside it or not, as the environment says: the results do not depend on it.)"""
    from fixstiff.geometry.mesh import arrays

    libc = _Libc()
    monkeypatch.setattr(arrays, "_glibc", lambda: libc)
    monkeypatch.setenv(arrays.HEAP_ENV, "1")
    for name in arrays._USER_MALLOC_ENV:
        monkeypatch.delenv(name, raising=False)
    with pytest.raises(RuntimeError), arrays.steady_heap():
        assert libc.calls == [("mallopt", -3, 32 << 20), ("mallopt", -1, 1 << 30)]
        raise RuntimeError
    assert libc.calls[2:] == [("mallopt", -1, 64 << 20), ("malloc_trim", 0)]
    monkeypatch.setattr(arrays, "_glibc", lambda: None)
    libc.calls.clear()
    with arrays.steady_heap():
        pass
    assert libc.calls == []


def test_steady_heap_nested_and_threads_settle_once_at_the_outermost_exit(monkeypatch):
    """Nested or concurrent builds: the thresholds are set when the first enters and
    settled (with one trim) when the last leaves, not while another still builds."""
    import threading

    from fixstiff.geometry.mesh import arrays

    libc = _Libc()
    monkeypatch.setattr(arrays, "_glibc", lambda: libc)
    monkeypatch.setenv(arrays.HEAP_ENV, "1")
    for name in arrays._USER_MALLOC_ENV:
        monkeypatch.delenv(name, raising=False)
    with arrays.steady_heap():
        with arrays.steady_heap():
            pass
        assert len(libc.calls) == 2  # the inner exit left the build's settings alone
    assert [c[0] for c in libc.calls] == ["mallopt", "mallopt", "mallopt", "malloc_trim"]
    libc.calls.clear()
    inside, leave = threading.Barrier(3), threading.Event()

    def build():
        with arrays.steady_heap():
            inside.wait()
            leave.wait()

    workers = [threading.Thread(target=build) for _ in range(2)]
    for w in workers:
        w.start()
    inside.wait()
    assert len(libc.calls) == 2  # set once for both
    leave.set()
    for w in workers:
        w.join()
    assert [c[0] for c in libc.calls] == ["mallopt", "mallopt", "mallopt", "malloc_trim"]


@pytest.mark.parametrize(
    ("env", "wanted"),
    [
        ({}, False),  # the library's default: the host's allocator left alone
        ({"FIXSTIFF_STEADY_HEAP": "0"}, False),
        ({"FIXSTIFF_STEADY_HEAP": "1"}, True),
        ({"FIXSTIFF_STEADY_HEAP": "1", "GLIBC_TUNABLES": "glibc.malloc.trim_threshold=0"}, False),
        ({"FIXSTIFF_STEADY_HEAP": "1", "MALLOC_TRIM_THRESHOLD_": "0"}, False),
    ],
)
def test_steady_heap_only_where_opted_in_and_not_tuned_by_the_user(monkeypatch, env, wanted):
    from fixstiff.geometry.mesh import arrays

    libc = _Libc()
    monkeypatch.setattr(arrays, "_glibc", lambda: libc)
    for name in (arrays.HEAP_ENV, *arrays._USER_MALLOC_ENV):
        monkeypatch.delenv(name, raising=False)
    for name, value in env.items():
        monkeypatch.setenv(name, value)
    with arrays.steady_heap():
        pass
    assert bool(libc.calls) == wanted


def test_the_command_opts_in_to_the_steady_heap(tmp_path):
    """``fixstiff`` sets $FIXSTIFF_STEADY_HEAP to "1" unless the user gave it (the CLI
    names it literally: importing the mesh modules would cost its start-up)."""
    import subprocess
    import sys

    from fixstiff.geometry.mesh import arrays

    code = (
        "import os, sys; from fixstiff import cli; sys.argv = ['fixstiff', '--version']\n"
        "try:\n    cli.main()\nexcept SystemExit:\n    pass\n"
        f"print(os.environ.get({arrays.HEAP_ENV!r}))"
    )
    env = {k: v for k, v in os.environ.items() if k != arrays.HEAP_ENV}
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.stdout.strip().splitlines()[-1] == "1", run.stderr
    env[arrays.HEAP_ENV] = "0"
    run = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert run.stdout.strip().splitlines()[-1] == "0", run.stderr


def test_glibc_found_where_it_is():
    """On a glibc system :func:`.arrays._glibc` gives its ``mallopt`` and ``malloc_trim``
    (``malloc_trim`` called: it only gives free memory back; ``mallopt`` is not, as it
    would change this test process's allocator for the rest of the run), elsewhere None."""
    from fixstiff.geometry.mesh import arrays

    try:
        glibc = bool(os.confstr("CS_GNU_LIBC_VERSION"))
    except (AttributeError, ValueError, OSError):
        glibc = False
    libc = arrays._glibc()
    assert (libc is not None) == glibc
    if libc is not None:
        assert callable(libc.mallopt)
        assert libc.malloc_trim(0) in (0, 1)
