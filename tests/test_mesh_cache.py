"""The cleaned-mesh cache (issue 18, goal 1): a cache hit is bit-identical to a cold load,
a stale or corrupt entry is rebuilt, the directory and ``--no-cache`` are honoured.

Every test points ``FIXSTIFF_CACHE_DIR`` at its own empty directory (conftest.py already
keeps the whole suite out of the user's cache).
"""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import trimesh
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.cli import app
from fixstiff.geometry.mesh import cache, load_mesh, repair
from fixstiff.io.fixture_file import load_fixture
from fixstiff.io.serialize import analysis_to_dict, dumps
from fixstiff.tolerances import Tolerances

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"
runner = CliRunner()


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    d = tmp_path / "cache"
    monkeypatch.setenv(cache.ENV, str(d))
    return d / "meshes"


@pytest.fixture
def housing(tmp_path):
    """A copy of the shipped mesh example (5120-face STL in mm) in its own directory."""
    d = tmp_path / "part"
    d.mkdir()
    for name in ("housing_mesh.yaml", "housing.stl"):
        shutil.copy(EXAMPLES / name, d / name)
    return d / "housing_mesh.yaml", d / "housing.stl"


def no_rebuild(monkeypatch):
    """Make the uncached pipeline fail: a load that succeeds came from the cache."""

    def refuse(*a, **k):
        raise AssertionError("the mesh was rebuilt, not read from the cache")

    monkeypatch.setattr(repair, "merge_close", refuse)


def entries(d: Path) -> list[Path]:
    return sorted(d.glob("*.fxmesh")) if d.exists() else []


def assert_identical(a, b):
    sa, sb = a.cache_state(), b.cache_state()
    assert sorted(sa) == sorted(sb)
    for k in sa:
        assert sa[k].dtype == sb[k].dtype and np.array_equal(sa[k], sb[k]), k
    assert a.warnings == b.warnings and a._shells.notes == b._shells.notes
    assert a.characteristic_length == b.characteristic_length
    assert (a.n_sharp_edges, a.n_open_edges) == (b.n_sharp_edges, b.n_open_edges)


def test_hit_is_bit_identical_to_a_cold_load(cache_dir, housing, monkeypatch):
    _, stl = housing
    cold = load_mesh(stl, 0.001, cache=False)
    assert entries(cache_dir) == []
    first = load_mesh(stl, 0.001)  # a miss: built, then stored
    assert len(entries(cache_dir)) == 1
    no_rebuild(monkeypatch)
    warm = load_mesh(stl, 0.001)
    assert_identical(cold, first)
    assert_identical(cold, warm)
    rng = np.random.default_rng(3)
    for p in cold._vertices[rng.choice(cold.n_vertices, 5, replace=False)]:
        x, y = cold.locate(p * 0.999), warm.locate(p * 0.999)
        for k in ("point", "normal", "radii", "directions"):
            assert np.array_equal(getattr(x, k), getattr(y, k)), k
        assert x.fit == y.fit


def test_analysis_from_the_cache_is_bit_identical(cache_dir, housing, monkeypatch):
    yaml, _ = housing
    with cache.disabled():
        cold = dumps(analysis_to_dict(analyze(load_fixture(yaml).fixture)))
    assert entries(cache_dir) == []
    load_fixture(yaml)
    assert len(entries(cache_dir)) == 1
    no_rebuild(monkeypatch)
    warm_doc = load_fixture(yaml)
    warm = dumps(analysis_to_dict(analyze(warm_doc.fixture)))
    assert warm == cold  # every contact, K, eigenvalue, deflection: the same text


def test_key_follows_content_scale_tolerances_and_version(cache_dir, housing, monkeypatch):
    _, stl = housing
    load_mesh(stl, 0.001)
    load_mesh(stl, 0.001)
    assert len(entries(cache_dir)) == 1
    load_mesh(stl, 0.002)
    load_mesh(stl, 0.001, tol=Tolerances(mesh_sharp_angle=40.0))
    assert len(entries(cache_dir)) == 3
    monkeypatch.setattr(cache, "LOADER_VERSION", cache.LOADER_VERSION + 1)
    load_mesh(stl, 0.001)
    assert len(entries(cache_dir)) == 4


def test_changed_file_is_never_served_from_the_old_entry(cache_dir, tmp_path):
    stl = tmp_path / "ball.stl"
    trimesh.creation.icosphere(subdivisions=3, radius=10.0).export(stl)
    small = load_mesh(stl, 0.001)
    trimesh.creation.icosphere(subdivisions=3, radius=20.0).export(stl)
    big = load_mesh(stl, 0.001)
    assert big.characteristic_length == pytest.approx(2 * small.characteristic_length, rel=1e-3)
    assert_identical(big, load_mesh(stl, 0.001, cache=False))


def _layout(entry: Path) -> tuple[int, dict, int]:
    """(header length, header, where the data starts) of an entry."""
    data = entry.read_bytes()
    _, length, _ = cache._PREFIX.unpack(data[: cache._PREFIX.size])
    header = json.loads(data[cache._PREFIX.size : cache._PREFIX.size + length])
    return length, header, cache._aligned(cache._PREFIX.size + length)


def _flip(entry: Path, at: int, bit: int = 0x10) -> None:
    data = bytearray(entry.read_bytes())
    data[at] ^= bit
    entry.write_bytes(bytes(data))


def _corrupt_truncate(entry: Path) -> None:
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2])


def _truncate_one_byte(entry: Path) -> None:
    entry.write_bytes(entry.read_bytes()[:-1])


def _trailing_bytes(entry: Path) -> None:
    entry.write_bytes(entry.read_bytes() + b"\0" * 64)


def _flip_bit_in(name: str, where: float = 0.5):
    """One bit inside array ``name`` (its checksum no longer matches)."""

    def corrupt(entry: Path) -> None:
        _, header, base = _layout(entry)
        dtype, shape, offset, _ = header["arrays"][name]
        nbytes = int(np.prod(shape)) * np.dtype(dtype).itemsize
        _flip(entry, base + offset + int(where * (nbytes - 1)))

    corrupt.__name__ = f"_flip_bit_in_{name}"
    return corrupt


def _flip_bit_in_header(entry: Path) -> None:
    length, _, _ = _layout(entry)
    _flip(entry, cache._PREFIX.size + length // 2, 0x01)


def _wrong_magic(entry: Path) -> None:
    _flip(entry, 3, 0x20)


def _huge_header_length(entry: Path) -> None:
    data = bytearray(entry.read_bytes())
    data[16:24] = (1 << 40).to_bytes(8, "little")
    entry.write_bytes(bytes(data))


def _edit_header(change):
    """A header changed (its checksum recomputed): only the table's checks can refuse it."""

    def corrupt(entry: Path) -> None:
        data = entry.read_bytes()
        length, header, base = _layout(entry)
        change(header)
        raw = json.dumps(header, separators=(",", ":")).encode()  # shorter than written
        assert cache._aligned(cache._PREFIX.size + len(raw)) <= base  # the data stays put
        raw = raw.ljust(base - cache._PREFIX.size, b" ")  # JSON ignores the padding
        prefix = cache._PREFIX.pack(cache.MAGIC, len(raw), cache.checksum(raw))
        entry.write_bytes(prefix + raw + data[base:])

    corrupt.__name__ = change.__name__
    return corrupt


def _huge_shape(header):
    # 0 elements in int64 arithmetic, with the checksum of no bytes
    header["arrays"]["vertices"][1:4:2] = [[2**62, 2**62, 3], cache.checksum(b"").hex()]


def _offset_beyond_the_end(header):
    header["arrays"]["faces"][2] = header["data"]


def _misaligned_offset(header):
    header["arrays"]["faces"][2] += 8


def _unknown_dtype(header):
    header["arrays"]["faces"][0] = "<c16"


def _rewrite(entry: Path, change, change_meta=None) -> None:
    """A consistent entry (valid checksums) of changed arrays: only validation can refuse it."""
    arrays, meta = cache.read(entry, entry.stem)
    arrays = {k: np.array(v) for k, v in arrays.items()}  # writable copies of the map
    meta = {k: v for k, v in meta.items() if k not in ("arrays", "data")}
    change(arrays)
    if change_meta:
        change_meta(meta)
    cache.write_arrays(entry, meta, arrays)


def _wrong_version(entry: Path) -> None:
    _rewrite(entry, lambda a: None, lambda m: m.update(version=cache.LOADER_VERSION - 1))


def _another_key(entry: Path) -> None:
    _rewrite(entry, lambda a: None, lambda m: m.update(key="0" * 64))


def _wrong_dtype(entry: Path) -> None:
    _rewrite(entry, lambda a: a.update(faces=a["faces"].astype(np.float64)))


def _index_out_of_range(entry: Path) -> None:
    def change(a):
        a["faces"][7, 1] = len(a["vertices"])

    _rewrite(entry, change)


def _not_finite(entry: Path) -> None:
    def change(a):
        a["normals"][11, 2] = np.nan

    _rewrite(entry, change)


def _grid_key_out_of_range(entry: Path) -> None:
    def change(a):
        dims = a["face_tree_dims"][-1]
        a["face_tree_keys"][-1] = int(np.prod(dims))  # one past the last bin's last cell

    _rewrite(entry, change)


def _grid_keys_unsorted(entry: Path) -> None:
    def change(a):
        keys = a["vertex_grid_keys"]
        assert keys[-1] > keys[0]
        keys[0] = keys[-1]  # still inside the grid, but out of order

    _rewrite(entry, change)


def _grid_point_out_of_range(entry: Path) -> None:
    def change(a):
        a["vertex_grid_order"][3] = len(a["vertices"])

    _rewrite(entry, change)


def _grid_not_a_permutation(entry: Path) -> None:
    def change(a):
        order = a["face_tree_grid_order"]
        order[1] = order[0]  # a point twice, another never: its queries would miss it

    _rewrite(entry, change)


def _tree_not_a_permutation(entry: Path) -> None:
    def change(a):
        order = a["face_tree_order"]
        order[1] = order[0]  # a face twice, another never: no closest-face query finds it

    _rewrite(entry, change)


def _grid_frame_not_finite(entry: Path) -> None:
    def change(a):
        a["face_tree_frames"][0, 3] = np.inf  # the cell size

    _rewrite(entry, change)


def _deflection_key_out_of_range(entry: Path) -> None:
    def change(a):
        a["defl_grid_key"][5] = 64**3  # one past the coarse grid's last cell

    _rewrite(entry, change)


def _deflection_cell_left_out(entry: Path) -> None:
    def change(a):
        a["defl_grid_cells"] = a["defl_grid_cells"][1:]  # the first occupied cell

    _rewrite(entry, change)


def _deflection_cells_unsorted(entry: Path) -> None:
    def change(a):
        a["defl_grid_cells"] = a["defl_grid_cells"][::-1].copy()

    _rewrite(entry, change)


def _deflection_box_not_finite(entry: Path) -> None:
    def change(a):
        a["defl_grid_box"][4] = np.nan

    _rewrite(entry, change)


def _missing_array(entry: Path) -> None:
    _rewrite(entry, lambda a: a.pop("neighbour"))


def _not_an_entry(entry: Path) -> None:
    entry.write_bytes(b"not a cache entry")


def _empty_file(entry: Path) -> None:
    entry.write_bytes(b"")


@pytest.mark.parametrize(
    "corrupt",
    [
        _corrupt_truncate,
        _truncate_one_byte,
        _trailing_bytes,
        _flip_bit_in("vertices"),
        _flip_bit_in("faces", 0.99),
        _flip_bit_in("normals", 0.0),
        _flip_bit_in("face_tree_keys"),
        _flip_bit_in("vertex_grid_order"),
        _flip_bit_in("shell_label"),
        _flip_bit_in_header,
        _wrong_magic,
        _huge_header_length,
        _edit_header(_huge_shape),
        _edit_header(_offset_beyond_the_end),
        _edit_header(_misaligned_offset),
        _edit_header(_unknown_dtype),
        _wrong_version,
        _another_key,
        _wrong_dtype,
        _index_out_of_range,
        _not_finite,
        _grid_key_out_of_range,
        _grid_keys_unsorted,
        _grid_point_out_of_range,
        _grid_not_a_permutation,
        _tree_not_a_permutation,
        _grid_frame_not_finite,
        _flip_bit_in("defl_grid_key"),
        _deflection_key_out_of_range,
        _deflection_box_not_finite,
        _flip_bit_in("defl_grid_cells"),
        _deflection_cell_left_out,
        _deflection_cells_unsorted,
        _missing_array,
        _not_an_entry,
        _empty_file,
    ],
    ids=lambda f: f.__name__.strip("_"),
)
def test_corrupt_or_stale_entry_is_rebuilt(cache_dir, housing, corrupt, caplog):
    _, stl = housing
    cold = load_mesh(stl, 0.001, cache=False)
    load_mesh(stl, 0.001)
    (entry,) = entries(cache_dir)
    corrupt(entry)
    with pytest.raises(cache.StaleEntry):
        cache.read(entry, entry.stem)
    with caplog.at_level("INFO", logger="fixstiff.geometry.mesh.cache"):
        again = load_mesh(stl, 0.001)
    assert "rebuilt" in caplog.text
    assert_identical(cold, again)
    # the rebuilt entry replaced the bad one and is served from now on
    arrays, meta = cache.read(entry, entry.stem)
    assert meta["version"] == cache.LOADER_VERSION and np.array_equal(arrays["faces"], cold._faces)


def test_every_array_is_checked(cache_dir, housing):
    """A flipped bit anywhere in any array's bytes is refused (checksum of each array)."""
    _, stl = housing
    load_mesh(stl, 0.001)
    (entry,) = entries(cache_dir)
    good = entry.read_bytes()
    _, header, _ = _layout(entry)
    assert set(header["arrays"]) == set(cache._LAYOUT)
    for name, (_, shape, _, _) in header["arrays"].items():
        if int(np.prod(shape)) == 0:
            continue
        _flip_bit_in(name, 0.37)(entry)
        with pytest.raises(cache.StaleEntry, match=name):
            cache.read(entry, entry.stem)
        entry.write_bytes(good)
    cache.read(entry, entry.stem)  # the undamaged entry reads


def test_hit_maps_the_entry_and_restores_the_grids(cache_dir, housing, monkeypatch):
    """A hit copies no array (read-only views of the mapped file) and builds no cell
    grid: the face, feature and vertex grids are restored and answer exactly as built
    ones."""
    from fixstiff.geometry.mesh import proximity

    _, stl = housing
    cold = load_mesh(stl, 0.001, cache=False)
    assert cold._vertex_grid is not None  # built now, before building is refused
    load_mesh(stl, 0.001)

    def refuse(*a, **k):
        raise AssertionError("a cell grid was built, not restored")

    monkeypatch.setattr(proximity.CellGrid, "__init__", refuse)
    warm = load_mesh(stl, 0.001)
    grid = warm._vertex_grid
    for a in (warm._vertices, warm._faces, warm._normals, warm._face_tree._centres, grid.keys):
        assert not a.flags.writeable and not a.flags.owndata
    rng = np.random.default_rng(5)
    for p in rng.normal(size=(20, 3)) * 0.05:
        for tc, tw in ((cold._face_tree, warm._face_tree), (cold._feat_tree, warm._feat_tree)):
            assert np.array_equal(tc.within(p, 0.01), tw.within(p, 0.01))
            assert np.array_equal(tc.nearest_centres(p), tw.nearest_centres(p))
        for k in (1, 12):
            assert cold._vertex_grid.kth_distance(p, k) == grid.kth_distance(p, k)
        assert cold._vertex_grid.nearest(p) == grid.nearest(p)
        assert np.array_equal(cold._vertex_grid.ball(p, 0.01), grid.ball(p, 0.01))
    # the face tree's centres by id (recomputed, no inverse of its order) are the ones
    # it holds in bin order, to the bit
    for tree in (cold._face_tree, warm._face_tree):
        assert tree._pos is None
        at = rng.integers(0, len(tree._order), 200)
        assert np.array_equal(tree.centres_of(tree._order[at]), tree._centres[at])


def test_hit_restores_the_deflection_grid(cache_dir, housing, monkeypatch):
    """The vertices' coarse deflection grid comes from the entry (not built), the same
    box and keys as built, as read-only views of the mapped file."""
    from fixstiff.mechanics import deflection

    _, stl = housing
    built = load_mesh(stl, 0.001, cache=False).deflection_grid
    load_mesh(stl, 0.001)

    def refuse(*a, **k):
        raise AssertionError("the deflection grid was built, not restored")

    monkeypatch.setattr(deflection.CoarseGrid, "build", refuse)
    grid = load_mesh(stl, 0.001).deflection_grid
    assert not grid.key.flags.writeable and not grid.key.flags.owndata
    for a, b in (
        (grid.lo, built.lo),
        (grid.hi, built.hi),
        (grid.key, built.key),
        (grid.cells, built.cells),
    ):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    assert not grid.cells.flags.writeable and not grid.cells.flags.owndata


def test_cache_dir_env_and_user_default(tmp_path, monkeypatch, housing):
    _, stl = housing
    monkeypatch.setenv(cache.ENV, str(tmp_path / "mine"))
    load_mesh(stl, 0.001)
    assert len(entries(tmp_path / "mine" / "meshes")) == 1
    monkeypatch.delenv(cache.ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setattr(cache.sys, "platform", "linux")
    assert cache.cache_dir() == tmp_path / "xdg" / "fixstiff" / "meshes"
    load_mesh(stl, 0.001)
    assert len(entries(tmp_path / "xdg" / "fixstiff" / "meshes")) == 1
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")  # the XDG spec: ignored
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache.cache_dir() == tmp_path / "home" / ".cache" / "fixstiff" / "meshes"


def test_unwritable_cache_dir_only_warns(tmp_path, monkeypatch, housing, caplog):
    _, stl = housing
    blocker = tmp_path / "file"
    blocker.write_text("a file where the cache directory should be")
    monkeypatch.setenv(cache.ENV, str(blocker))
    with caplog.at_level("WARNING", logger="fixstiff.geometry.mesh.cache"):
        mesh = load_mesh(stl, 0.001)
    assert "not written" in caplog.text
    assert_identical(mesh, load_mesh(stl, 0.001, cache=False))


@pytest.mark.parametrize(
    "argv",
    [
        ["analyze", "{yaml}", "--json"],
        ["sweep", "{yaml}", "--preload", "100 N:1 kN:5", "--json"],
        ["check", "{yaml}"],
        ["locate", "{stl}", "--point", "60,0,0"],
    ],
)
def test_no_cache_writes_nothing(cache_dir, housing, argv):
    yaml, stl = housing
    args = [a.format(yaml=yaml, stl=stl) for a in argv]
    r = runner.invoke(app, [*args, "--no-cache"])
    assert r.exit_code in (0, 1), r.output  # check may fail a requirement
    assert not cache_dir.exists() or entries(cache_dir) == []
    with_cache = runner.invoke(app, args)
    assert with_cache.exit_code == r.exit_code
    assert len(entries(cache_dir)) == 1
    assert with_cache.stdout == r.stdout  # the same report from the cache


# ------------------------------------------------------------------ the pieces


@pytest.mark.parametrize(
    ("values", "lo", "hi", "inside"),
    [
        ([0, 3, 4], 0, 5, True),
        ([0, 3, 5], 0, 5, False),  # hi is excluded
        ([-1, 3], 0, 5, False),  # below lo: wraps to a huge unsigned value
        ([-(2**31), 0], 0, 5, False),
        ([-1, 4], -1, 5, True),
        ([-2, 4], -1, 5, False),
        ([], 0, 0, True),  # vacuous
        ([0], 0, 0, False),
    ],
)
def test_in_range(values, lo, hi, inside):
    from fixstiff.geometry.mesh.arrays import in_range

    for dtype in (np.int32, np.int64):
        assert in_range(np.array(values, dtype=dtype), lo, hi) is inside


def _small_grid_state():
    from fixstiff.geometry.mesh.proximity import CellGrid

    pts = np.random.default_rng(2).random((500, 3))
    return pts, CellGrid(pts).state()


def _put(name, index, value):
    def change(s):
        s[name][index] = value

    return change


@pytest.mark.parametrize(
    ("change", "why"),
    [
        (lambda s: None, ""),
        (lambda s: s.__setitem__("keys", s["keys"][:-1].copy()), "grid shape"),
        (lambda s: s.__setitem__("frame", s["frame"][:3].copy()), "grid shape"),
        (lambda s: s.__setitem__("keys", s["keys"].astype(np.int32)), "grid dtype"),
        (lambda s: s.__setitem__("order", s["order"].astype(np.int64)), "grid dtype"),
        (_put("frame", 0, np.nan), "grid frame"),
        (_put("frame", 3, 0.0), "grid frame"),  # a zero cell size
        (_put("frame", 3, -1.0), "grid frame"),
        (_put("dims", 1, 0), "grid dimensions"),
        (_put("dims", 2, (1 << 20) + 2), "grid dimensions"),
        (_put("keys", 0, -1), "cell key out of range"),
        (lambda s: _put("keys", -1, int(np.prod(s["dims"])))(s), "cell key out of range"),
        (lambda s: _put("keys", 0, s["keys"][-1])(s), "cell keys not sorted"),
        (_put("order", 9, 500), "point index out of range"),
        (_put("order", 9, -1), "point index out of range"),
        (lambda s: _put("order", 9, s["order"][10])(s), "points not a permutation"),
    ],
)
def test_check_grid_state(change, why):
    """Every array a grid query indexes with is checked before a grid is restored; a
    restored grid answers as the built one."""
    from fixstiff.geometry.mesh.proximity import CellGrid

    pts, state = _small_grid_state()
    state = {k: v.copy() for k, v in state.items()}
    change(state)
    assert CellGrid.check_state(state, 500) == why
    if why:
        return
    built, restored = CellGrid(pts), CellGrid.from_state(pts, state)
    assert all(np.array_equal(v, restored.state()[k]) for k, v in built.state().items())
    assert restored.pad == built.pad
    for p in np.random.default_rng(3).random((20, 3)) * 1.4 - 0.2:
        assert np.array_equal(built.ball(p, 0.1), restored.ball(p, 0.1))
        assert built.nearest(p) == restored.nearest(p)
        assert built.kth_distance(p, 7) == restored.kth_distance(p, 7)


def test_empty_grid_state():
    from fixstiff.geometry.mesh.proximity import BoundedTree, CellGrid

    state = CellGrid(np.empty((0, 3))).state()
    assert CellGrid.check_state(state, 0) == ""
    assert CellGrid.check_state(state, 1) == "grid shape"
    empty = BoundedTree(np.empty((0, 3)), np.empty(0))
    assert BoundedTree.check_state(empty.state(), 0) == ""
    restored = BoundedTree.from_state(np.empty((0, 3)), empty.state())
    assert len(restored.within(np.zeros(3), 1.0)) == 0


def test_bounded_tree_round_trip_with_many_bins():
    """A tree of primitives of very different sizes (one bin per power of two) restored
    from its state answers every query as the built one, and its state is the same."""
    from fixstiff.geometry.mesh.proximity import BoundedTree

    rng = np.random.default_rng(4)
    centres, radii = rng.random((3000, 3)), rng.random(3000) ** 6
    built = BoundedTree(centres, radii)
    state = built.state()
    assert len(state["rmax"]) > 5
    assert BoundedTree.check_state(state, 3000) == ""
    copies = {k: v.copy() for k, v in state.items()}
    restored = BoundedTree.from_state(built._centres.copy(), copies)
    again = restored.state()
    assert all(np.array_equal(state[k], again[k]) for k in state)
    for p in rng.random((30, 3)):
        assert np.array_equal(built.nearest_centres(p), restored.nearest_centres(p))
        assert np.array_equal(np.sort(built.within(p, 0.05)), np.sort(restored.within(p, 0.05)))
    ids = rng.integers(0, 3000, 50)
    assert np.array_equal(restored.centres_of(ids), centres[ids])
    bad = {k: v.copy() for k, v in state.items()}
    bad["splits"][2] = bad["splits"][1]  # an empty bin
    assert BoundedTree.check_state(bad, 3000) == "tree bin starts"
    bad = {k: v.copy() for k, v in state.items()}
    bad["order"][0] = 3000
    assert BoundedTree.check_state(bad, 3000) == "primitive id out of range"
    bad = {k: v.copy() for k, v in state.items()}
    bad["keys"][int(bad["splits"][3])] = -1  # bin 3's first cell key
    assert BoundedTree.check_state(bad, 3000) == "bin 3: cell key out of range"
    bad = {k: v.copy() for k, v in state.items()}
    bad["frames"] = bad["frames"][1:]
    assert BoundedTree.check_state(bad, 3000) == "tree bins"


def test_file_digest_of_mapped_and_empty_files(tmp_path, monkeypatch):
    """The content key is XXH3-128 of the file's bytes, whether hashed from a mapping or
    (an empty file, or where mapping fails) read in blocks."""
    import xxhash

    data = np.random.default_rng(2).integers(0, 256, 3 * cache.HASH_BLOCK + 17).astype(np.uint8)
    big, empty = tmp_path / "big.bin", tmp_path / "empty.bin"
    big.write_bytes(data.tobytes())
    empty.write_bytes(b"")
    assert cache.file_digest(big) == xxhash.xxh3_128(data.tobytes()).hexdigest()
    assert cache.file_digest(empty) == xxhash.xxh3_128(b"").hexdigest()

    def unmappable(*a, **k):
        raise OSError("no mapping here")

    monkeypatch.setattr(cache.mmap, "mmap", unmappable)
    assert cache.file_digest(big) == xxhash.xxh3_128(data.tobytes()).hexdigest()


@pytest.mark.parametrize("block", [1, 3, 7, 1 << 15])
def test_permutation_check_by_blocks(monkeypatch, block):
    """The grids' permutation test, block by block: every permutation passes, one index
    repeated anywhere (within a block, across a block boundary, at the ends) fails."""
    from fixstiff.geometry.mesh import arrays
    from fixstiff.geometry.mesh.proximity import _is_permutation

    monkeypatch.setattr(arrays, "BLOCK", block)
    rng = np.random.default_rng(block)
    for n in (1, 2, 7, 8, 50):
        order = rng.permutation(n).astype(np.int32)
        assert _is_permutation(order)
        for i, j in {(0, n - 1), (n - 1, 0), (0, 1), (block - 1, block), (n // 2, n // 3)}:
            if i == j or not (0 <= i < n and 0 <= j < n):
                continue
            bad = order.copy()
            bad[i] = bad[j]
            assert not _is_permutation(bad)
    assert _is_permutation(np.empty(0, dtype=np.int32))


@pytest.mark.parametrize("radii", [np.full(40, 0.5), np.geomspace(1e-3, 1.0, 40)])
def test_check_tree_order_is_a_permutation(radii):
    """A tree's primitive ids must hold each id once, in one bin (the ascending test) and
    in several (the scatter): a repeated id is refused, whichever bin it lands in."""
    from fixstiff.geometry.mesh.proximity import BoundedTree

    rng = np.random.default_rng(7)
    tree = BoundedTree(rng.uniform(-1, 1, (40, 3)), radii)
    state = tree.state()
    assert (len(tree.bins) == 1) == (radii.min() == radii.max())
    assert BoundedTree.check_state(state, 40) == ""
    for i, j in [(1, 0), (39, 0), (20, 21), (0, 39)]:
        bad = {k: v.copy() for k, v in state.items()}
        bad["order"][i] = bad["order"][j]
        assert BoundedTree.check_state(bad, 40) == "primitive ids not a permutation"
    if len(tree.bins) == 1:  # one bin's order is the ids ascending: a swap is refused too
        swapped = {k: v.copy() for k, v in state.items()}
        swapped["order"][[0, 1]] = swapped["order"][[1, 0]]
        assert BoundedTree.check_state(swapped, 40) == "primitive ids not a permutation"
