"""`fixstiff optimize`: layout optimisation over regions, checked against brute force.

The block is a 100 x 60 x 40 mm box on 3-2-1 locators with three clamps.  Every trial
layout goes through ``analyze``; the checks compare the optimiser's best with an
independent scan of the same objective over the region (``analyze`` of the moved fixture
called here directly), so the search, the regions and the write-back are each tested
against numbers computed without them.
"""

from __future__ import annotations

import json
import math
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.check import evaluate, loads_held
from fixstiff.cli import app
from fixstiff.errors import FixstiffError
from fixstiff.io.fixture_file import load_fixture
from fixstiff.io.optimize_spec import read_optimize
from fixstiff.optimize import objective_value, optimize
from fixstiff.tolerances import DEFAULT

ROOT = Path(__file__).resolve().parents[1]
runner = CliRunner()

TIP = "tip: {radius: 10 mm}, material: steel-4140"
BLOCK = f"""\
name: block
part:
  material: aluminium-6061
  shape: {{type: box, size: [100 mm, 60 mm, 40 mm]}}
locating_tolerance: 5 um
fixels:
  # the datums
  - {{name: L1, point: [-35 mm, -20 mm, -20 mm], {TIP}}}
  - {{name: L2, point: [35 mm, -20 mm, -20 mm], {TIP}}}
  - {{name: L3, point: [0, 20 mm, -20 mm], {TIP}}}
  - {{name: L4, point: [-30 mm, -30 mm, 0], {TIP}}}
  - {{name: L5, point: [30 mm, -30 mm, 0], {TIP}}}
  - {{name: L6, point: [-50 mm, 0, 0], {TIP}}}
  - {{name: C1, role: clamp, force: 600 N, point: [20 mm, 10 mm, 20 mm], {TIP}}}
  - {{name: C2, role: clamp, force: 300 N, point: [0, 30 mm, 0], {TIP}}}
  - {{name: C3, role: clamp, force: 200 N, point: [50 mm, 0, 0], {TIP}}}
"""

#: C1 candidates on the top face: a 4 x 3 grid, some outside the locator triangle
CANDIDATES = [(x, y) for x in (-30, -10, 10, 30) for y in (-15, 0, 15)]


def write(tmp_path: Path, body: str, name: str = "f.yaml") -> Path:
    p = tmp_path / name
    p.write_text(BLOCK + textwrap.dedent(body))
    return p


def run(path: Path, out: Path | None = None, **flags):
    doc = load_fixture(path)
    text = path.read_text()
    spec = read_optimize(doc, text, path.parent)
    spec = replace(spec, **flags)
    return optimize(doc, text, spec, output=out or path.with_name("out.yaml")), doc, spec


def moved(fixture, name: str, point):
    fixels = tuple(
        replace(f, point=np.asarray(point, float)) if f.name == name else f for f in fixture.fixels
    )
    return fixture.replace(fixels=fixels)


def brute_force(doc, name, points, objective):
    """(value, point) of the best feasible candidate by the objective, with analyze and
    the file's requirements called directly."""
    best = None
    sign = -1.0 if objective == "min_scaled_eigenvalue" else 1.0
    for p in points:
        try:
            an = analyze(moved(doc.fixture, name, p))
        except FixstiffError:  # a layout the analysis refuses is not a candidate
            continue
        rules = (*evaluate(an, doc.requirements), *loads_held(an))
        v = objective_value(an, objective)
        if all(r.passed for r in rules) and math.isfinite(v):
            if best is None or sign * v < sign * best[0]:
                best = (v, np.asarray(p, float))
    return best


LOAD = "loads:\n  - {name: cut, force: [30 N, 20 N, -80 N], at: [0, 0, 20 mm]}\n"
#: L3 candidates on the bottom face
L3_CANDIDATES = [(x, y) for x in (-20, 0, 20) for y in (0, 10, 20, 25)]


@pytest.mark.parametrize(
    "objective, extra, name, pts, z",
    [
        ("min_scaled_eigenvalue", "", "C1", CANDIDATES, 20),
        ("max_locating_error", "", "L3", L3_CANDIDATES, -20),
        ("max_deflection", LOAD, "C1", CANDIDATES[3:9], 20),
    ],
    ids=["eigenvalue", "locating", "deflection"],
)
def test_candidate_points_give_the_brute_force_best(tmp_path, objective, extra, name, pts, z):
    """Over a list of candidates the optimiser returns exactly the best feasible one."""
    listed = "[" + ", ".join(f"[{x} mm, {y} mm, {z} mm]" for x, y in pts) + "]"
    body = (
        f"{extra}requirements:\n  stability: first-order-stable\noptimize:\n"
        f"  objective: {objective}\n  fixels:\n    {name}: {{points: {listed}}}\n"
        "  popsize: 8\n  maxiter: 12\n"
    )
    res, doc, _ = run(write(tmp_path, body))
    cands = [(x * 1e-3, y * 1e-3, z * 1e-3) for x, y in pts]
    value, point = brute_force(doc, name, cands, objective)
    assert res.best.feasible
    assert res.moves[0].best == pytest.approx(point, abs=1e-12)
    # the reported value is the written file's; its point is the candidate to 0.1 nm
    assert res.best.value == pytest.approx(value, rel=1e-6)
    assert res.improvement >= 0 or not res.initial.feasible


def test_continuous_box_strip_matches_a_scan_and_refinement(tmp_path):
    """C1 on a 0.02 mm wide strip of the top face (effectively the line x = 0): the
    optimiser's smallest scaled eigenvalue matches a 1-D scan refined by a bounded
    scalar search to 1e-4 (the strip's width changes it by ~1e-7)."""
    from scipy.optimize import minimize_scalar

    path = write(
        tmp_path,
        """\
        optimize:
          fixels:
            C1: {box: {min: [-0.01 mm, -12 mm, 19 mm], max: [0.01 mm, 12 mm, 21 mm]}}
          popsize: 6
          maxiter: 25
          tol: 1e-9
        """,
    )
    res, doc, _ = run(path, seed=3)

    def f(y):
        return -analyze(moved(doc.fixture, "C1", (0.0, y, 0.02))).stability.eigenvalues[0]

    ys = np.linspace(-0.012, 0.012, 49)
    i = int(np.argmin([f(y) for y in ys]))
    lo, hi = ys[max(i - 1, 0)], ys[min(i + 1, len(ys) - 1)]
    ref = minimize_scalar(f, bounds=(lo, hi), method="bounded", options={"xatol": 1e-8})
    best = -ref.fun
    assert res.best.value == pytest.approx(best, rel=1e-4)
    assert res.best.value <= best * (1 + 1e-6)
    assert res.moves[0].best[1] == pytest.approx(ref.x, abs=2e-4)
    assert res.moves[0].best[2] == pytest.approx(0.02, abs=1e-12)  # on the top face


def test_same_seed_same_result_and_file(tmp_path):
    path = write(
        tmp_path,
        """\
        optimize:
          fixels:
            C1: {face: {}}
            L3: {points: [[0, 20 mm, -20 mm], [0, 25 mm, -20 mm], [-10 mm, 15 mm, -20 mm]]}
          popsize: 4
          maxiter: 3
        """,
    )
    a, _, _ = run(path, tmp_path / "a.yaml", seed=7)
    b, _, _ = run(path, tmp_path / "b.yaml", seed=7)
    assert a.text == b.text and a.evaluations == b.evaluations
    assert [m.best.tobytes() for m in a.moves] == [m.best.tobytes() for m in b.moves]
    assert a.best.value == b.best.value


def test_written_file_round_trips_and_keeps_the_rest(tmp_path):
    """The CLI writes the best layout; the file re-loads and analyses to the reported
    objective exactly, and differs from the original only in the moved fixel's point."""
    path = write(
        tmp_path,
        """\
        requirements:
          min_scaled_eigenvalue: 0.1   # a margin
        optimize:
          fixels:
            C1: {face: {}}
          popsize: 5
          maxiter: 4
        """,
    )
    out = tmp_path / "sub" / "best.yaml"
    out.parent.mkdir()
    r = runner.invoke(app, ["optimize", str(path), "-o", str(out), "--json"])
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    an = analyze(load_fixture(out).fixture)
    assert float(an.stability.eigenvalues[0]) == data["best"]["value"]
    assert data["best"]["feasible"] and data["passed"]
    assert data["best"]["value"] > data["initial"]["value"]
    old, new = path.read_text().splitlines(), out.read_text().splitlines()
    changed = [i for i, (a, b) in enumerate(zip(old, new, strict=True)) if a != b]
    assert len(changed) == 1 and new[changed[0]].startswith("  - {name: C1, role: clamp")
    assert "  min_scaled_eigenvalue: 0.1   # a margin" in new
    assert (
        yaml.safe_load(out.read_text())["optimize"] == yaml.safe_load(path.read_text())["optimize"]
    )
    m = data["moves"][0]
    assert m["fixel"] == "C1" and m["region"] == "face"
    assert m["distance"] == pytest.approx(np.linalg.norm(np.subtract(m["best"], m["initial"])))
    assert runner.invoke(app, ["check", str(out)]).exit_code == 0


def test_text_report_and_exit_1_when_the_best_fails(tmp_path):
    path = write(
        tmp_path,
        """\
        requirements:
          min_scaled_eigenvalue: 5
        optimize:
          fixels:
            C1: {points: [[0, 0, 20 mm], [20 mm, 10 mm, 20 mm]]}
          popsize: 3
          maxiter: 2
        """,
    )
    r = runner.invoke(app, ["optimize", str(path)])
    assert r.exit_code == 1, r.output
    for needle in ("initial", "best", "fail: min_scaled_eigenvalue", "C1", "points", " mm"):
        assert needle in r.stdout, needle
    assert (tmp_path / "f.optimized.yaml").exists()
    q = runner.invoke(app, ["optimize", str(path), "-q"])
    assert q.exit_code == 1 and q.stdout.count("\n") == 1


def test_analytic_face_spans_the_top_face(tmp_path):
    """On the box's top face C1's region reaches each edge less the edge margin: the
    tangent basis at the normal (0, 0, -1) is (+y, +x) and C1 stands at (20, 10) mm."""
    path = write(tmp_path, "optimize:\n  fixels:\n    C1: {face: {angle: 5 deg}}\n")
    doc = load_fixture(path)
    (g,) = read_optimize(doc, path.read_text(), tmp_path).regions
    m = DEFAULT.on_surface * 0.5 * math.sqrt(0.1**2 + 0.06**2 + 0.04**2)
    assert g.tangents == pytest.approx(np.array([[0, 1, 0], [1, 0, 0]]), abs=1e-15)
    assert g.lower == pytest.approx([-(0.04 - m), -(0.07 - m)], abs=1e-12)
    assert g.upper == pytest.approx([0.02 - m, 0.03 - m], abs=1e-12)
    for x in np.random.default_rng(0).uniform(g.lower, g.upper, (20, 2)):
        p = g.place(x)
        assert p.violation == 0 and p.point[2] == pytest.approx(0.02, abs=1e-15)
        assert p.point[:2] == pytest.approx(g.origin[:2] + x[::-1], abs=1e-15)


def test_mesh_face_is_connected_and_within_the_angle():
    """P1's face on the housing mesh: triangles within 10 deg of its fitted normal, one
    edge-connected patch containing P1's triangle, every placement on one of them."""
    from scipy.sparse.csgraph import connected_components

    from fixstiff.geometry.mesh.proximity import closest_points

    src = ROOT / "fixtures" / "housing_mesh.yaml"
    doc = load_fixture(src)
    text = src.read_text() + "optimize:\n  fixels:\n    P1: {face: {angle: 10 deg}}\n"
    (g,) = read_optimize(doc, text, src.parent).regions
    normal = doc.fixture.part.mesh.locate(doc.fixture.fixels[0].point).normal
    tri = g.triangles
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1)[:, None]
    assert len(tri) > 10 and np.all(-n @ normal >= math.cos(math.radians(10)) - 1e-12)
    # connected: triangles sharing a vertex form one component
    keys = {tuple(np.round(v, 12)) for v in tri.reshape(-1, 3)}
    index = {k: i for i, k in enumerate(keys)}
    ids = np.array([[index[tuple(np.round(v, 12))] for v in t] for t in tri])
    from scipy.sparse import coo_matrix

    rows = np.repeat(np.arange(len(tri)), 3)
    inc = coo_matrix((np.ones(rows.size), (rows, ids.ravel()))).tocsr()
    assert connected_components(inc @ inc.T, directed=False)[0] == 1
    for x in np.random.default_rng(1).uniform(g.lower, g.upper, (10, 2)):
        q = g.place(x).point
        d = np.linalg.norm(
            closest_points(tri, np.broadcast_to(q, (len(tri), 3)).copy()) - q, axis=1
        )
        assert d.min() < 1e-15


BAD = [  # body, message, line (None: the file as a whole)
    ("optimize:\n  fixels:\n    C9: {face: {}}\n", "optimize.fixels.C9: no fixel named 'C9'", 3),
    (
        "optimize:\n  fixels:\n    C1: {box: {min: [200 mm, 0, 0], max: [210 mm, 10 mm, 10 mm]}}\n",
        "optimize.fixels.C1.box: the box does not meet the part's surface",
        3,
    ),
    (
        "optimize:\n  fixels:\n    C1: {face: {}, points: [[0, 0, 20 mm]]}\n",
        "optimize.fixels.C1: a region is one of",
        3,
    ),
    ("optimize:\n  fixels:\n    C1: {face: {angle: 95 deg}}\n", "face's angle must lie", 3),
    (
        "optimize:\n  objective: max_deflection\n  fixels:\n    C1: {face: {}}\n",
        "needs load cases",
        2,
    ),
    ("optimize:\n  fixels:\n    C1: {bux: {}}\n", "unknown key 'bux'", 3),
    ("requirements: {stability: stable}\n", "no optimize: section", None),
]


@pytest.mark.parametrize("body, message, line", BAD, ids=[m for _, m, _ in BAD])
def test_bad_regions_are_located_errors_exit_2(tmp_path, body, message, line):
    path = write(tmp_path, body)
    r = runner.invoke(app, ["optimize", str(path)])
    assert r.exit_code == 2, r.output
    assert message in r.stderr and "Traceback" not in r.output
    where = f"{path}: " if line is None else f"{path}:{BLOCK.count(chr(10)) + line}:"
    assert r.stderr.startswith(f"fixstiff: error: {where}")
    assert not (tmp_path / "f.optimized.yaml").exists()


def test_empty_mesh_face_is_refused(tmp_path):
    src = (ROOT / "fixtures" / "housing_mesh.yaml").read_text()
    path = tmp_path / "h.yaml"
    (tmp_path / "housing.stl").symlink_to(ROOT / "fixtures" / "housing.stl")
    path.write_text(src + "optimize:\n  fixels:\n    P1: {face: {angle: 0.0001 deg}}\n")
    r = runner.invoke(app, ["optimize", str(path)])
    assert r.exit_code == 2, r.output
    assert "optimize.fixels.P1.face: the face of fixel P1 is empty" in r.stderr
    assert f"{path}:{src.count(chr(10)) + 3}" in r.stderr


def test_fixel_with_its_own_normal_cannot_move(tmp_path):
    path = write(tmp_path, "optimize:\n  fixels:\n    C1: {face: {}}\n")
    path.write_text(
        path.read_text().replace(
            "point: [20 mm, 10 mm, 20 mm],", "point: [20 mm, 10 mm, 20 mm], normal: [0, 0, -1],"
        )
    )
    r = runner.invoke(app, ["optimize", str(path)])
    assert r.exit_code == 2 and "gives its own normal" in r.stderr


def test_shipped_example_runs(tmp_path):
    out = tmp_path / "best.yaml"
    src = ROOT / "fixtures" / "block_optimize.yaml"
    r = runner.invoke(
        app, ["optimize", str(src), "-o", str(out), "--maxiter", "2", "--popsize", "3", "--json"]
    )
    assert r.exit_code in (0, 1), r.output
    d = json.loads(r.stdout)
    assert d["objective"] == "min_scaled_eigenvalue" and d["seed"] == 1 and d["maxiter"] == 2
    # counts are JSON integers (1, not 1.0)
    assert all(type(d[k]) is int for k in ("seed", "maxiter", "evaluations", "generations"))
    assert [m["fixel"] for m in d["moves"]] == ["L3", "C1"]
    # the values are those of the two files' analyses, and the search found a better one
    before = analyze(load_fixture(src).fixture).stability.eigenvalues[0]
    after = analyze(load_fixture(out).fixture).stability.eigenvalues[0]
    assert d["initial"]["value"] == before and d["best"]["value"] == after
    assert d["improvement"] == pytest.approx(after - before, rel=1e-12) and after > before
    assert d["passed"] == (r.exit_code == 0)


def test_planar_regions_and_two_coordinate_write_back(tmp_path):
    """Example 4's triangle: on its bottom edge finger A has an equilibrium only at the
    midpoint (the three normals must meet), so of five candidates the optimiser keeps
    the midpoint and writes it as a planar [x, y] point; A's face is the edge up to the
    corner margin on either side."""
    src = (ROOT / "fixtures" / "example4_triangle.yaml").read_text()
    src = src.replace("point: [0, -20 mm]", "point: [10 mm, -20 mm]")
    cands = "[[-20 mm, -20 mm], [-10 mm, -20 mm], [0, -20 mm], [10 mm, -20 mm], [20 mm, -20 mm]]"
    path = tmp_path / "tri.yaml"
    path.write_text(src + f"optimize:\n  fixels:\n    A: {{points: {cands}}}\n  maxiter: 5\n")
    res, doc, _ = run(path)
    assert not res.initial.feasible and res.best.feasible
    assert res.moves[0].best == pytest.approx([0.0, -0.02, 0.0], abs=1e-15)
    assert "{name: A, point: [0 mm, -20 mm]," in res.text
    face = tmp_path / "face.yaml"
    face.write_text(src + "optimize:\n  fixels:\n    A: {face: {}}\n")
    (g,) = read_optimize(load_fixture(face), face.read_text(), tmp_path).regions
    margin = DEFAULT.on_surface * 0.5 * math.hypot(2 * 0.034641016, 0.06)
    assert g.tangents == pytest.approx(np.array([[-1.0, 0.0, 0.0]]), abs=1e-15)
    # from x = 10 mm: 44.641016 mm to the corner at -x (t = -x), 24.641016 mm to +x
    assert g.upper == pytest.approx([0.044641016 - margin], abs=1e-12)
    assert g.lower == pytest.approx([-(0.024641016 - margin)], abs=1e-12)


def test_output_that_is_the_input_is_refused(tmp_path):
    path = write(tmp_path, "optimize:\n  fixels:\n    C1: {face: {}}\n")
    before = path.read_text()
    r = runner.invoke(app, ["optimize", str(path), "-o", str(path)])
    assert r.exit_code == 2 and "is an input of this run" in r.stderr
    assert path.read_text() == before


STEP_PLATE = """\
name: plate (STEP), the clamp moves
part:
  material: aluminium-6061
  step: {step}
fixels:
  - {{name: L1, point: [-35 mm, -20 mm, 0 mm], {tip}}}
  - {{name: L2, point: [35 mm, -20 mm, 0 mm], {tip}}}
  - {{name: L3, point: [0 mm, 22 mm, 0 mm], {tip}}}
  - {{name: L4, point: [-25 mm, -30 mm, 6 mm], {tip}}}
  - {{name: L5, point: [25 mm, -30 mm, 6 mm], {tip}}}
  - {{name: L6, point: [-50 mm, -15 mm, 6 mm], {tip}}}
  - {{name: C1, role: clamp, force: 150 N, point: [-5 mm, 0 mm, 12 mm], {tip}}}
  - {{name: C2, role: clamp, force: 50 N, point: [0, 30 mm, 6 mm], {tip}}}
  - {{name: C3, role: clamp, force: 50 N, point: [50 mm, 0, 6 mm], {tip}}}
optimize:
  fixels:
    C1: {{face: {{}}}}
  popsize: 3
  maxiter: 2
"""


def test_step_face_stops_at_the_hole_and_the_edges(tmp_path):
    """The top face of the shipped STEP plate (100 x 60 x 12 mm, a hole of r = 8 mm at
    (20, 0) mm): from C1 at (-5, 0) mm the face reaches the plate's edges at y = +-30 and
    x = -50 mm and the hole's rim at x = 12 mm, each less the edge margin; the written
    best layout re-reads with C1 on the top face."""
    pytest.importorskip("OCP", reason="OpenCASCADE is not installed: pip install 'fixstiff[cad]'")
    step = (ROOT / "fixtures" / "cad" / "plate_hole.step").as_posix()
    tip = "tip: {radius: 25 mm}, material: tool-steel-d2"
    path = tmp_path / "plate.yaml"
    path.write_text(STEP_PLATE.format(step=step, tip=tip))
    doc = load_fixture(path)
    (g,) = read_optimize(doc, path.read_text(), tmp_path).regions
    m = DEFAULT.on_surface * doc.fixture.part.shape.characteristic_length
    assert g.tangents == pytest.approx(np.array([[0, 1, 0], [1, 0, 0]]), abs=1e-12)
    assert g.lower == pytest.approx([-(0.03 - m), -(0.045 - m)], abs=1e-9)
    assert g.upper == pytest.approx([0.03 - m, 0.017 - m], abs=1e-9)
    res, _, _ = run(path)
    assert res.best.value >= res.initial.value
    assert not (tmp_path / "out.yaml").exists()  # optimize() returns the text, writes nothing
    assert res.document.fixture.fixels[6].point[2] == pytest.approx(0.012, abs=1e-12)


def test_progress_counts_every_new_layout(tmp_path):
    """The progress callback gets (layouts so far, the most DE can ask for): one call per
    distinct layout, the last equal to ``evaluations``, never beyond the bound."""
    path = write(
        tmp_path,
        "optimize:\n  fixels:\n    C1: {points: [[0, 0, 20 mm], [10 mm, 0, 20 mm]]}\n"
        "  popsize: 2\n  maxiter: 3\n",
    )
    doc, text = load_fixture(path), path.read_text()
    spec = read_optimize(doc, text, tmp_path)
    calls: list[tuple[int, int | None]] = []
    res = optimize(
        doc, text, spec, output=tmp_path / "o.yaml", progress=lambda d, t: calls.append((d, t))
    )
    assert [d for d, _ in calls] == list(range(1, res.evaluations + 1))
    assert res.evaluations == 2  # two candidates: each analysed once, however often tried
    assert {t for _, t in calls} == {(3 + 1) * 5}  # 5 members: scipy's least population


def test_rewrite_replaces_block_and_flow_points_and_refuses_shared_ones():
    """Only the moved points' text changes, block style included; a point that comes
    through an alias or a merge key is refused at its line (writing it would move the
    other fixel too)."""
    from fixstiff.errors import FixtureFileError
    from fixstiff.io.layout import rewrite

    text = textwrap.dedent(
        """\
        part: {mesh: parts/p.stl}   # kept
        fixels:
          - name: a
            point:
              - 1 mm   # x
              - 2 mm
              - 3 mm
            tip: {radius: 5 mm}
          - {name: b, point: [4 mm, 5 mm, 6 mm], tip: {radius: 5 mm}}
        """
    )
    new = rewrite(
        text,
        "f.yaml",
        {0: np.array([0.0101, 0.0, -0.003]), 1: np.array([1 / 3, 0.5, 0.25])},
        planar=False,
        source_dir="/x/a",
        target_dir="/x/b",
    )
    assert new == textwrap.dedent(
        """\
        part: {mesh: "../a/parts/p.stl"}   # kept
        fixels:
          - name: a
            point:
              [10.1 mm, 0 mm, -3 mm]
            tip: {radius: 5 mm}
          - {name: b, point: [333.3333333 mm, 500 mm, 250 mm], tip: {radius: 5 mm}}
        """
    )
    assert yaml.safe_load(new)["fixels"][0]["point"] == ["10.1 mm", "0 mm", "-3 mm"]
    shared = "fixels:\n  - {name: a, point: &p [0, 0, 1]}\n  - {name: b, point: *p}\n"
    for i in (0, 1):
        with pytest.raises(FixtureFileError, match="anchor, alias or merge") as err:
            rewrite(
                shared, "f.yaml", {i: np.zeros(3)}, planar=False, source_dir=".", target_dir="."
            )
        assert err.value.location.line == 2 + i
    merged = "fixels:\n  - &a {name: a, point: [0, 0, 1]}\n  - {<<: *a, name: b}\n"
    with pytest.raises(FixtureFileError, match="anchor, alias or merge"):
        rewrite(merged, "f.yaml", {1: np.zeros(3)}, planar=False, source_dir=".", target_dir=".")


def _heavy_block():
    from fixstiff.io.fixture_file import parse_fixture

    heavy = "loads:\n  - {name: cut, force: [150 N, 100 N, -400 N], at: [0, 0, 20 mm]}\n"
    return parse_fixture(BLOCK + heavy).fixture


def test_deflection_objective_is_what_the_requirement_measures():
    # a load that is not small: the nonlinear deflection exceeds K^-1 w by > 10 %, and the
    # objective, as the max_deflection rule, takes it (the review's case: load x5)
    from fixstiff.check import compared_deflection, evaluate
    from fixstiff.optimize import objective_value

    an = analyze(_heavy_block())
    assert an.loads and all(d.holds for d in an.loads)
    d = max(an.loads, key=compared_deflection)
    assert compared_deflection(d) > 1.05 * d.max_point_deflection  # the nonlinear one
    value = objective_value(an, "max_deflection")
    assert value == compared_deflection(d)
    (rule,) = evaluate(an, {"max_deflection": 1e-9})
    assert rule.measured == value


def test_many_failed_rules_never_rank_behind_a_refused_layout():
    # the violation of an analysed layout, squashed: 10 g / (1 + g) for a total gap g
    from fixstiff import optimize as opt

    fx = _heavy_block()
    rules = {"max_deflection": 1e-12, "min_scaled_eigenvalue": 1e3, "max_locating_error": 1e-12}
    value, violation, failed, an = opt.evaluate_fixture(fx, rules, "min_scaled_eigenvalue")
    assert an is not None and len(failed) >= 3
    assert 0 < violation < opt.UNANALYSABLE
    previous = 0.0
    for gaps in (1e-9, 0.5, 3.0, 14.0, 40.0, 1e6):
        v = opt.UNANALYSABLE * gaps / (1.0 + gaps)
        assert previous < v < opt.UNANALYSABLE
        previous = v
