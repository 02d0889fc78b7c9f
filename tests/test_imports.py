"""No code path reaches a module that fixstiff does not declare.

A fresh ``pip install -e '.[dev]'`` has only the declared dependencies (and theirs);
this machine may have more.  Each test here makes every other module unimportable (a
meta-path finder refuses them and records the attempt; those already imported are taken
out of ``sys.modules`` for the test), then imports every module of fixstiff and runs the
mesh loader on good and on damaged files of every format it reads.  The last tests
guard the start-up paths: what ``--help``, an analytic ``analyze`` and a mesh ``analyze``
from the mesh cache must not import.
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata as md
import pkgutil
import re
import struct
import sys

import numpy as np
import pytest
import trimesh

import fixstiff
from fixstiff.errors import MeshError
from fixstiff.geometry.mesh import load_mesh


def _normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def _closure(*roots: str) -> set[str]:
    """Distributions ``roots`` and their run-time requirements (no extras), recursively."""
    from packaging.requirements import Requirement

    seen: set[str] = set()
    todo = list(roots)
    while todo:
        name = _normal(todo.pop())
        if name in seen:
            continue
        seen.add(name)
        try:
            requires = md.requires(name) or []
        except md.PackageNotFoundError:  # an optional-platform requirement not installed
            continue
        for text in requires:
            req = Requirement(text)
            if req.marker is None or req.marker.evaluate({"extra": ""}):
                todo.append(req.name)
    return seen


def _modules_of(distributions: set[str]) -> set[str]:
    owners = md.packages_distributions()
    return {m for m, dists in owners.items() if any(_normal(d) in distributions for d in dists)}


@functools.cache
def _allowed_modules() -> frozenset[str]:
    """Top-level modules fixstiff may import: the standard library and the modules of
    fixstiff's declared run-time requirements (no dev extra), recursively; and the test
    harness's own (pytest, hypothesis), which fixstiff does not import."""
    runtime = _modules_of(_closure("fixstiff"))
    harness = _modules_of(_closure("pytest", "hypothesis")) | {"_pytest", "pytest"}
    stdlib = set(sys.stdlib_module_names) | set(sys.builtin_module_names)
    return frozenset(runtime | harness | stdlib | {"fixstiff"})


class _Refuse:
    """Meta-path finder: an undeclared top-level module cannot be imported."""

    def __init__(self, allowed: frozenset[str]) -> None:
        self.allowed = allowed
        self.reached: list[str] = []

    def find_spec(self, name, path=None, target=None):
        top = name.partition(".")[0]
        if top in self.allowed:
            return None  # the normal finders handle it
        self.reached.append(name)
        raise ModuleNotFoundError(f"No module named {name!r} (undeclared)", name=name)


@pytest.fixture
def declared_only(monkeypatch):
    """Only declared modules importable; yields the list of undeclared ones reached."""
    allowed = _allowed_modules()
    for name in list(sys.modules):
        if name.partition(".")[0] not in allowed:
            monkeypatch.delitem(sys.modules, name)
    finder = _Refuse(allowed)
    monkeypatch.setattr(sys, "meta_path", [finder, *sys.meta_path])
    yield finder.reached
    assert finder.reached == [], f"undeclared modules reached: {finder.reached}"


def test_every_module_imports(declared_only):
    names = [
        info.name
        for info in pkgutil.walk_packages(fixstiff.__path__, prefix="fixstiff.")
        if not info.name.endswith(".__main__")  # runs the CLI when imported
    ]
    assert "fixstiff.geometry.mesh.stl" in names and "fixstiff.cli.app" in names
    for name in names:
        importlib.import_module(name)


def _box_faces():
    box = trimesh.creation.box(extents=(0.1, 0.06, 0.04))
    return np.asarray(box.vertices), np.asarray(box.faces)


def _binary_stl(path, vertices, faces):
    tri = vertices[faces].astype("<f4")
    data = bytearray(b"fixstiff test".ljust(80, b" ") + struct.pack("<I", len(faces)))
    for t in tri:
        data += np.zeros(3, "<f4").tobytes() + t.tobytes() + b"\0\0"
    path.write_bytes(bytes(data))


def test_inconsistently_wound_stl_loads_oriented(tmp_path, declared_only):
    """Two faces of a box wound the other way (as CAD exports have them): oriented by the
    face graph, no networkx."""
    v, f = _box_faces()
    f = f.copy()
    f[[1, 6]] = f[[1, 6], ::-1]
    path = tmp_path / "inconsistent.stl"
    _binary_stl(path, v, f)
    part = load_mesh(path)
    assert any("winding was inconsistent" in w and "2 faces" in w for w in part.warnings)
    assert part.n_open_edges == 0
    for p, n in [((0, 0, 0.02), (0, 0, -1)), ((0.05, 0.01, 0), (-1, 0, 0))]:
        assert np.allclose(part.locate(p).normal, n, atol=1e-12)


def test_truncated_stl_is_a_clean_error(tmp_path, declared_only):
    v, f = _box_faces()
    path = tmp_path / "cut.stl"
    _binary_stl(path, v, f)
    path.write_bytes(path.read_bytes()[: 84 + 50 * 7 + 20])
    with pytest.raises(MeshError, match=r"truncated STL: header says 12 faces, the file holds 7"):
        load_mesh(path)


@pytest.mark.parametrize("suffix", [".stl", ".obj", ".off", ".ply", ".glb"])
def test_every_format_loads_and_fails_cleanly(tmp_path, declared_only, suffix):
    """Each reader on a good file, then on truncations and corrupted bytes of it: a
    PartMesh or a MeshError, never another exception, never an undeclared module."""
    ico = trimesh.creation.icosphere(subdivisions=2, radius=0.05)
    path = tmp_path / f"part{suffix}"
    ico.export(path)
    part = load_mesh(path)
    assert part.n_faces == len(ico.faces) and part.n_open_edges == 0
    data = path.read_bytes()
    rng = np.random.default_rng(0)
    damaged = [data[: int(len(data) * q)] for q in (0.01, 0.3, 0.77, 0.999)]
    for _ in range(6):
        b = np.frombuffer(data, dtype=np.uint8).copy()
        b[rng.integers(0, len(b), 8)] = rng.integers(0, 256, 8)
        damaged.append(b.tobytes())
    damaged.append(b"\xff\xfe" + data[2:])  # not UTF-8 text
    for k, blob in enumerate(damaged):
        bad = tmp_path / f"bad{k}{suffix}"
        bad.write_bytes(blob)
        try:
            load_mesh(bad)
        except MeshError as exc:
            assert "No module named" not in str(exc)


def test_the_cli_starts_without_numpy():
    """`fixstiff --help` needs no numerics: importing the CLI (every command registered)
    must not import numpy, scipy, trimesh or matplotlib."""
    import subprocess
    import sys

    code = (
        "import sys, fixstiff.cli; "
        "print(sorted(m for m in ('numpy', 'scipy', 'trimesh', 'matplotlib') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


#: What each start-up path must not import (issue 18, BENCHMARKS.md section 2): pydantic
#: (typer's parameter adapters, fixstiff.cli.plain_params), scipy (the analytic path
#: needs no scipy; a mesh from the mesh cache searches with numpy's CellGrid and solves
#: its 2x2 fundamental-form pencils with numpy), numpy.ma (np.unique's import, ~12 ms;
#: the mesh code uses arrays.unique_ids), trimesh and matplotlib; and rich (~45 ms of
#: imports and ~35 ms of table layout: a piped report is written by
#: fixstiff.render.plain, tests/test_render_plain.py).
_HEAVY = ("pydantic", "typer._adapters", "scipy", "numpy.ma", "trimesh", "matplotlib", "rich")

_RUN = """
import json, sys
heavy = json.loads(sys.argv[2])
sys.argv = ["fixstiff", *json.loads(sys.argv[1])]
from fixstiff.cli import main
code = None
try:
    main()
except SystemExit as done:
    code = done.code
sys.stderr.write("LOADED " + json.dumps(sorted(m for m in heavy if m in sys.modules)) + "\\n")
sys.stderr.write(f"EXIT {code}\\n")
"""


def _loaded_by(args, env=None, modules=_HEAVY):
    """Which of ``modules`` the command line ``args`` imports (it must exit 0)."""
    import json
    import subprocess

    out = subprocess.run(
        [sys.executable, "-c", _RUN, json.dumps(args), json.dumps(modules)],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    )
    lines = {
        ln.split(" ", 1)[0]: ln.split(" ", 1)[1] for ln in out.stderr.splitlines() if " " in ln
    }
    assert lines.get("EXIT") == "0", out.stderr
    return json.loads(lines["LOADED"])


@pytest.mark.parametrize(
    "args",
    [
        ["--help"],
        ["analyze", "--help"],
        ["analyze", "--example", "housing_7fixel"],
        ["analyze", "--example", "example4_triangle", "--json"],
        ["analyze", "-e", "example9_four_fingers", "-q"],
        ["analyze", "-e", "example7_two_fingers", "--preload", "2 kN", "-v"],
    ],
)
def test_analytic_start_up_imports_no_heavy_module(args):
    assert _loaded_by(args) == []


def test_mesh_analyze_from_the_cache_imports_no_scipy(tmp_path):
    """The shipped mesh example, its cache entry written by a first run: the second run
    builds its search grids with numpy (no scipy.spatial), fits with numpy (no
    scipy.linalg), and reads no mesh file (no trimesh)."""
    import os

    env = {**os.environ, "FIXSTIFF_CACHE_DIR": str(tmp_path)}
    _loaded_by(["analyze", "--example", "housing_mesh"], env)  # writes the entry
    assert list(tmp_path.iterdir())
    assert _loaded_by(["analyze", "--example", "housing_mesh"], env) == []


def test_each_command_module_registers_the_commands_listed_for_it():
    """_App.MODULES (what main() imports for a command) against the registered commands
    of every module of fixstiff.cli (a new command module must be listed there)."""
    from typer.main import get_command_name

    import fixstiff.cli as cli
    from fixstiff.cli import app

    for info in pkgutil.iter_modules(cli.__path__, prefix="fixstiff.cli."):
        importlib.import_module(info.name)

    listed = {name: module for module, names in app.MODULES.items() for name in names}
    found = {}
    for info in app.registered_commands:
        name = info.name or get_command_name(info.callback.__name__)
        found[name] = info.callback.__module__.removeprefix("fixstiff.cli.")
    assert found == listed


def test_a_command_imports_only_its_own_module():
    modules = [f"fixstiff.cli.{m}" for m in ("analyze", "check", "info", "locate")]
    modules += [f"fixstiff.cli.{m}" for m in ("optimize", "study", "sweep")]
    assert _loaded_by(["analyze", "-e", "example4_triangle"], modules=modules) == [modules[0]]
    assert _loaded_by(["examples"], modules=modules) == ["fixstiff.cli.info"]
    assert _loaded_by(["--help"], modules=modules) == sorted(modules)  # every command listed


def test_a_text_report_imports_no_json_serializer():
    """`analyze` without --json neither builds nor imports the JSON object
    (fixstiff.io.serialize and json, ~7 ms; json itself is loaded by this test's runner)."""
    modules = ["fixstiff.io.serialize"]
    assert _loaded_by(["analyze", "-e", "example4_triangle"], modules=modules) == []
    assert _loaded_by(["analyze", "-e", "example4_triangle", "--json"], modules=modules) == modules
