"""`fixstiff locate`, `point: {near, face}` snapping and the unit sanity warnings.

Meshes and analytic shapes need no optional dependency; the STEP cases are skipped when
OpenCASCADE (``pip install 'fixstiff[cad]'``) is not installed.
"""

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from fixstiff.cli import app
from fixstiff.errors import GeometryError, MissingDependencyError
from fixstiff.geometry.sanity import unit_warnings
from fixstiff.io.fixture_file import parse_fixture

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "fixstiff" / "examples"
PLATE = ROOT / "fixtures" / "cad" / "plate_hole.step"
needs_ocp = pytest.mark.skipif(
    importlib.util.find_spec("OCP") is None,
    reason="OpenCASCADE is not installed: pip install 'fixstiff[cad]'",
)
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


# The housing: ellipsoid 60 x 40 x 30 mm (housing.stl, 5120 faces). At the top (0, 0, 30)
# its radii are b^2/c = 53.33 mm (along y) and a^2/c = 120 mm (along x).
TOP_RADII = (40.0**2 / 30.0, 60.0**2 / 30.0)


def test_locate_mesh_file_in_millimetres():
    r = invoke("locate", EXAMPLES / "housing.stl", "--point", "0,0,31")
    assert r.exit_code == 0, r.output
    out = r.stdout
    assert "(mesh); lengths in mm" in out
    assert "point       (0, 0, 30) mm" in out
    assert "1 mm away" in out and "face        triangle " in out
    assert "(convex)" in out and "residual" in out and "height fit" in out
    assert "normal      (" in out and "inward" in out


def test_locate_fixture_json_is_si():
    r = invoke("locate", EXAMPLES / "housing_mesh.yaml", "--point", "0,0,31", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["kind"] == "mesh" and out["input_units"] == "mm"  # the fixture's part.scale
    np.testing.assert_allclose(out["near"], [0, 0, 0.031], atol=1e-15)
    np.testing.assert_allclose(out["point"], [0, 0, 0.03], atol=1e-9)
    assert out["distance"] == pytest.approx(1e-3, rel=1e-6)
    assert out["face_type"] == "triangle" and isinstance(out["face"], int)
    np.testing.assert_allclose(out["normal"], [0, 0, -1], atol=1e-4)
    # mesh fits: within 0.1 % of the ellipsoid at this point
    np.testing.assert_allclose(out["radii"], np.array(TOP_RADII) * 1e-3, rtol=1e-3)
    assert out["residual"] == out["fit"]["residual"] > 0
    # the same triangle again: snapping onto it gives the same point
    again = invoke(
        "locate", EXAMPLES / "housing_mesh.yaml", "--point", "1,1,31", "--face", out["face"]
    )
    assert again.exit_code == 0, again.output
    assert f"triangle {out['face']}" in again.stdout


def test_locate_analytic_shape_with_units():
    r = invoke("locate", EXAMPLES / "housing_7fixel.yaml", "--point", "0,0,1.2", "--units", "in")
    assert r.exit_code == 0, r.output
    assert "lengths in in" in r.stdout
    assert "(0, 0, 1.1811) in ((0, 0, 30) mm)" in r.stdout  # 30 mm, inches with mm beside
    assert "exact: analytic ellipsoid; residual 0" in r.stdout
    assert "2.1 in (53.33 mm) (convex)" in r.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (("--point", "1,2"), "expected 3 coordinates"),
        (("--point", "1,2,x"), "cannot read"),
        (("--point", "0,0,31", "--units", "furlong"), "not a length unit"),
        (("--point", "0,0,31", "--face", "999999"), "no triangle 999999"),
    ],
)
def test_locate_bad_input(args, message):
    r = invoke("locate", EXAMPLES / "housing.stl", *args)
    assert r.exit_code == 2 and message in r.stderr, r.output


def test_locate_without_geometry_and_missing_file(tmp_path):
    r = invoke("locate", EXAMPLES / "block_321_clamp.yaml", "--point", "0,0,0")
    assert r.exit_code == 2 and "no shape, mesh or STEP file" in r.stderr
    r = invoke("locate", tmp_path / "nope.stl", "--point", "0,0,0")
    assert r.exit_code == 2 and "no such file" in r.stderr


@needs_ocp
def test_locate_step_file_and_edges():
    r = invoke("locate", PLATE, "--point", "0.56,-0.22,0.24", "--units", "in", "--json")
    assert r.exit_code == 0, r.output
    out = json.loads(r.stdout)
    assert out["kind"] == "step" and out["face"] == 11 and out["face_type"] == "cylinder"
    c = np.array([0.02, 0.0])
    q = np.array(out["point"])
    assert np.linalg.norm(q[:2] - c) == pytest.approx(8e-3, rel=1e-12)
    assert out["radii"][0] == pytest.approx(-8e-3, rel=1e-12) and out["radii"][1] is None
    assert out["residual"] == 0.0 and out["geometry_source"] == "step:cylinder"
    text = invoke("locate", PLATE, "--point", "14.3,-5.7,6")
    assert text.exit_code == 0, text.output
    assert "(step); lengths in mm" in text.stdout  # the header's unit
    assert "face        face 11 (cylinder)" in text.stdout and "-8 mm (concave)" in text.stdout
    edge = invoke("locate", PLATE, "--point", "40,30,12")
    assert edge.exit_code == 2
    assert "vertex (40, 30, 12) mm where face" in edge.stderr and "(cylinder) meet" in edge.stderr


def test_missing_opencascade_names_the_extra(monkeypatch, tmp_path):
    from fixstiff.geometry.step import load_step

    path = tmp_path / "part.step"
    path.write_text("ISO-10303-21;\n")
    for name in ("OCP", "OCP.Message"):  # as if cadquery-ocp-novtk were absent
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(MissingDependencyError) as err:
        load_step(path)
    assert "pip install 'fixstiff[cad]'" in str(err.value)
    assert isinstance(err.value, ImportError)


# ------------------------------------------------------------------- snapping in YAML


def fixture_text(part, point):
    return f"""
model: linear
preload: 10
part: {part}
fixels:
  - {{point: {point}, tip: {{radius: 0.01}}, stiffness: 1e6}}
  - {{point: [0, 0, -0.03], tip: {{radius: 0.01}}, stiffness: 1e6}}
"""


def test_snap_on_analytic_shape_and_mesh():
    ellipsoid = "{shape: {type: ellipsoid, semi_axes: [0.06, 0.04, 0.03]}}"
    doc = parse_fixture(fixture_text(ellipsoid, "{near: [0, 0, 0.05]}"))
    np.testing.assert_allclose(doc.fixture.fixels[0].point, [0, 0, 0.03], atol=1e-15)
    assert any(
        "snapped to (0, 0, 30) mm on the ellipsoid, 20 mm from near" in w for w in doc.warnings
    )
    mesh = "{mesh: housing.stl, scale: 1 mm}"
    doc = parse_fixture(fixture_text(mesh, "{near: [0, 0, 0.05]}"), base_dir=EXAMPLES)
    np.testing.assert_allclose(doc.fixture.fixels[0].point, [0, 0, 0.03], atol=1e-9)
    (note,) = [w for w in doc.warnings if "snapped" in w]
    face = int(note.split("triangle ")[1].split(",")[0])
    doc2 = parse_fixture(
        fixture_text(mesh, f"{{near: [0.001, 0, 0.05], face: {face}}}"), base_dir=EXAMPLES
    )
    p = doc2.fixture.fixels[0].point
    assert p[2] == pytest.approx(0.03, abs=1e-4) and f"triangle {face}" in " ".join(doc2.warnings)


def test_schema_accepts_snapped_points():
    import jsonschema

    from fixstiff.io.schema import fixture_schema

    data = {
        "part": {"step": "p.step", "scale": "1 in"},
        "fixels": [{"point": {"near": [0, 0, 1], "face": 3}, "tip": {"radius": 0.01}}],
    }
    jsonschema.Draft202012Validator(fixture_schema()).validate(data)
    data["fixels"][0]["point"] = {"face": 3}
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.Draft202012Validator(fixture_schema()).validate(data)


def test_snap_errors_are_located():
    ellipsoid = "{shape: {type: ellipsoid, semi_axes: [0.06, 0.04, 0.03]}}"
    with pytest.raises(GeometryError, match="no face numbers") as err:
        parse_fixture(fixture_text(ellipsoid, "{near: [0, 0, 0.05], face: 3}"), filename="f.yaml")
    assert err.value.location.line == 6 and err.value.field == "fixels[0].point.face"
    explicit = "{material: rigid}"
    with pytest.raises(Exception, match="this part has none"):
        parse_fixture(fixture_text(explicit, "{near: [0, 0, 0.05]}"))


# ------------------------------------------------------------------- unit sanity


def test_unit_warnings_size_and_density():
    assert unit_warnings(0.2, 1e-4, 0.27, unit="mm", key="part.scale") == []  # aluminium
    (big,) = unit_warnings(120.0, None, None, unit="m", key="part.scale")
    assert "implausibly large" in big and "set part.scale: 1 mm" in big and "120 m" in big
    (small,) = unit_warnings(4e-3, None, None, unit="mm", key="part.scale")
    assert "implausibly small" in small and "1 cm" in small and "in" in small
    (rho,) = unit_warnings(0.2, 1e-4 / 25.4**3, 0.27, unit="mm", key="part.scale")
    assert "density of" in rho and "set" not in rho and "part.scale: 1 in" in rho
    assert unit_warnings(None, 1e-4, 1e3, unit=None, key="part.scale")[0].endswith("part.mass")


def test_mesh_in_wrong_unit_warns_by_density():
    """The housing (mm) read as inches: the stated aluminium mass implies 0.17 kg/m^3."""
    volume = 4.0 / 3.0 * math.pi * 60 * 40 * 30 * 1e-9
    text = fixture_text(
        f"{{mesh: housing.stl, scale: 1 in, mass: {2700 * volume}}}", "[0, 0, 0.762]"
    )
    doc = parse_fixture(text, base_dir=EXAMPLES)
    (w,) = [w for w in doc.warnings if "density" in w]
    assert w.startswith("part.mesh: part.mass") and "(read in in)" in w
    assert "part.scale: 1 mm" in w
    right = parse_fixture(
        fixture_text(f"{{mesh: housing.stl, scale: 1 mm, mass: {2700 * volume}}}", "[0, 0, 0.03]"),
        base_dir=EXAMPLES,
    )
    assert not any("density" in w for w in right.warnings)
