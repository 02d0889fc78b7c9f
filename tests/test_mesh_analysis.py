"""Meshes through the whole analysis: K from a mesh agrees with K from the
analytic part it approximates; per-fixel overrides; provenance in the JSON."""

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh
from typer.testing import CliRunner

from fixstiff.analysis import analyze
from fixstiff.cli import app
from fixstiff.io.fixture_file import load_fixture

EXAMPLES = Path(__file__).resolve().parents[1] / "fixstiff" / "examples"


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.fixture(scope="module")
def analytic():
    return analyze(load_fixture(EXAMPLES / "housing_7fixel.yaml").fixture)


def mesh_fixture(tmp_path, subdivisions, extra=""):
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    m.apply_scale([0.06, 0.04, 0.03])  # metres
    m.export(tmp_path / "housing.stl")
    text = (
        (EXAMPLES / "housing_7fixel.yaml")
        .read_text()
        .replace("shape: {type: ellipsoid, semi_axes: [60 mm, 40 mm, 30 mm]}", "mesh: housing.stl")
    )
    (tmp_path / "h.yaml").write_text(text + extra)
    return tmp_path / "h.yaml"


def test_fine_mesh_K_matches_analytic_ellipsoid(tmp_path, analytic):
    an = analyze(load_fixture(mesh_fixture(tmp_path, 5)).fixture)
    assert all(c.source == "mesh" for c in an.contacts)
    assert rel(an.K, analytic.K) < 1e-3  # issue 4 asks for 1 %
    assert an.stability.cls == analytic.stability.cls


def test_shipped_mesh_example_matches_analytic(analytic):
    an = analyze(load_fixture(EXAMPLES / "housing_mesh.yaml").fixture)
    assert rel(an.K, analytic.K) < 1e-2
    assert an.loads[0].max_point_deflection == pytest.approx(
        analytic.loads[0].max_point_deflection, rel=1e-2
    )


def test_fixel_overrides_beat_the_mesh(tmp_path):
    path = mesh_fixture(tmp_path, 4)
    text = path.read_text().replace(
        "  - {name: P1, point: [-1.2361 mm, -18.5409 mm, 26.5754 mm], tip: {radius: 15 mm}, "
        "material: steel-4140}",
        "  - {name: P1, point: [-1.2361 mm, -18.5409 mm, 26.5754 mm], tip: {radius: 15 mm}, "
        "material: steel-4140, part_radii: [40 mm, 40 mm]}",
    )
    assert text != path.read_text()
    path.write_text(text)
    an = analyze(load_fixture(path).fixture)
    c = an.contacts[0]
    assert c.source == "mesh+radii"
    assert c.part_radii == pytest.approx([0.04, 0.04])


def test_json_reports_where_geometry_came_from():
    r = CliRunner().invoke(app, ["analyze", str(EXAMPLES / "housing_mesh.yaml"), "--json"])
    assert r.exit_code == 0
    c = json.loads(r.stdout)["contacts"][0]
    assert c["geometry_source"] == "mesh"
    assert {"residual", "radius", "n_vertices", "degree"} <= set(c["fit"])
    assert c["fit"]["n_vertices"] >= 30


def test_load_beyond_preload_warns_of_lift_off():
    doc = load_fixture(EXAMPLES / "housing_7fixel.yaml")
    from fixstiff.model import Load

    fx = doc.fixture.replace(loads=(Load("heavy", np.array([0, 0, 500.0, 0, 0, 0])),))
    an = analyze(fx)
    assert any("lift off" in w for w in an.warnings)
    assert an.loads[0].contact_forces.min() <= 0
