"""The cleaned-mesh cache (issue 18, goal 1): a cache hit is bit-identical to a cold load,
a stale or corrupt entry is rebuilt, the directory and ``--no-cache`` are honoured.

Every test points ``FIXSTIFF_CACHE_DIR`` at its own empty directory (conftest.py already
keeps the whole suite out of the user's cache).
"""

import json
import shutil
import zipfile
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
    return sorted(d.glob("*.npz")) if d.exists() else []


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


def _corrupt_truncate(entry: Path) -> None:
    data = entry.read_bytes()
    entry.write_bytes(data[: len(data) // 2])


def _corrupt_flip_bit(entry: Path) -> None:
    """One bit inside the vertex array (the zip's CRC-32 no longer matches)."""
    with zipfile.ZipFile(entry) as z:
        info = z.getinfo("vertices.npy")
    data = bytearray(entry.read_bytes())
    at = info.header_offset + 30 + len(info.filename) + len(info.extra) + 200
    data[at] ^= 0x10
    entry.write_bytes(bytes(data))


def _rewrite(entry: Path, change) -> None:
    with np.load(entry) as npz:
        arrays = {k: npz[k] for k in npz.files}
    change(arrays)
    np.savez(entry, **arrays)


def _wrong_version(entry: Path) -> None:
    def change(a):
        meta = json.loads(str(a["meta"]))
        meta["version"] = cache.LOADER_VERSION - 1
        a["meta"] = np.array(json.dumps(meta))

    _rewrite(entry, change)


def _wrong_dtype(entry: Path) -> None:
    _rewrite(entry, lambda a: a.update(faces=a["faces"].astype(np.float64)))


def _index_out_of_range(entry: Path) -> None:
    def change(a):
        a["faces"][7, 1] = len(a["vertices"])

    _rewrite(entry, change)


def _missing_array(entry: Path) -> None:
    _rewrite(entry, lambda a: a.pop("neighbour"))


def _not_a_zip(entry: Path) -> None:
    entry.write_bytes(b"not a cache entry")


@pytest.mark.parametrize(
    "corrupt",
    [
        _corrupt_truncate,
        _corrupt_flip_bit,
        _wrong_version,
        _wrong_dtype,
        _index_out_of_range,
        _missing_array,
        _not_a_zip,
    ],
)
def test_corrupt_or_stale_entry_is_rebuilt(cache_dir, housing, corrupt, caplog):
    _, stl = housing
    cold = load_mesh(stl, 0.001, cache=False)
    load_mesh(stl, 0.001)
    (entry,) = entries(cache_dir)
    corrupt(entry)
    with caplog.at_level("INFO", logger="fixstiff.geometry.mesh.cache"):
        again = load_mesh(stl, 0.001)
    assert "rebuilt" in caplog.text
    assert_identical(cold, again)
    # the rebuilt entry replaced the bad one and is served from now on
    arrays, meta = cache.read(entry, entry.stem)
    assert meta["version"] == cache.LOADER_VERSION and np.array_equal(arrays["faces"], cold._faces)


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
