"""Fixture files: the format, requirements, located errors, the schema."""

from __future__ import annotations

import importlib.util
import json
import math
import textwrap
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from fixstiff.errors import (
    FixstiffError,
    FixtureFileError,
    MaterialError,
    MeshError,
    UnitError,
)
from fixstiff.io import schema
from fixstiff.io.fixture_file import (
    FixtureDocument,
    SourceMap,
    load_fixture,
    parse_fixture,
    parse_requirements,
)

ROOT = Path(__file__).resolve().parents[1]

#: The README's first example, verbatim (plus a second fixel so that it is an equilibrium).
ISSUE_EXAMPLE = """\
name: two-finger-demo            # optional
planar: false                    # true: planar slab analysis with DOF (x, y, theta)
model: hertz                     # hertz | linear | power
preload: 50                      # total preload f_T [N]; or {forces: [...]} per fixel
part:
  material: {E: 73e9, nu: 0.33}  # or a library name, e.g. aluminium-6061
  shape: {type: ellipsoid, semi_axes: [0.06, 0.04, 0.03]}   # or mesh: part.stl
  origin: [0, 0, 0]              # body frame origin: torques and rotations refer to it
  mass: 0.4                      # optional; with gravity: [0, 0, -9.81]
fixels:
  - name: L1
    point: [0, 0, 0.03]          # contact point on the part's surface
    normal: [0, 0, -1]           # inward normal of the part
    part_radii: [0.12, 0.053]    # signed principal radii of the part there
    part_directions: [[1, 0, 0], [0, 1, 0]]   # principal directions of part_radii (3-D)
    tip: {radius: 0.005}         # spherical tip; {radius: .inf} is a flat pad
    material: {E: 210e9, nu: 0.3}  # or a library name, or rigid
    stiffness: 2.0e6             # model linear: N/m; model power: {c: ..., p: ...}
  - point: [0, 0, -0.03]
    tip: {radius: 5 mm}
    material: steel-1045
loads:
  - name: drilling
    wrench: [0, 0, 0, 0, 0, 5]   # [Fx, Fy, Fz, Tx, Ty, Tz] about the origin
"""

#: Explicit 3-D geometry: two fingers squeezing a part along z.
EXPLICIT = """\
preload: 10
part:
  material: aluminium-6061
fixels:
  - name: top
    point: [0, 0, 0.01]
    normal: [0, 0, -1]
    part_radii: [0.05, 0.05]
    tip: {radius: 0.005}
    material: rigid
  - name: bottom
    point: [0, 0, -0.01]
    normal: [0, 0, 1]
    part_radii: [.inf, .inf]
    tip: {radius: 0.005}
    material: rigid
"""

#: Planar explicit geometry (Example 5-like: three concave arcs, spherical fingers).
PLANAR = """\
planar: true
preload: 3 N
part:
  material: {E: 73 GPa, nu: 0.33, yield: 276 MPa}
  origin: [0, 0]
  points: [[0.01, 0], [0, 0.01]]
fixels:
  - point: [0.005, 0]
    normal: [-1, 0]
    part_radius: -0.03
    tip: {radius: 0.0297}
    material: rigid
  - point: [-0.0025, 0.00433013]
    normal: [0.5, -0.8660254]
    part_radius: -0.03
    tip: {radius: 0.0297}
    material: rigid
  - point: [-0.0025, -0.00433013]
    normal: [0.5, 0.8660254]
    part_radius: "-30 mm"
    tip: {radius: 29.7 mm}
    material: rigid
loads:
  - {name: push, wrench: [1, 0, 0.01]}
"""


def parse(text: str, **kwargs) -> FixtureDocument:
    return parse_fixture(textwrap.dedent(text), filename="part.yaml", **kwargs)


def error_of(text: str, **kwargs) -> FixstiffError:
    with pytest.raises(FixstiffError) as info:
        parse(text, **kwargs)
    err = info.value
    assert err.location is not None, "every error leaves the parser located"
    assert err.location.file in ("part.yaml", "<command line>")
    return err


def edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def line_col(text: str, needle: str, occurrence: int = 1) -> tuple[int, int]:
    """1-based line and column of the n-th occurrence of ``needle`` in ``text``."""
    pos = -1
    for _ in range(occurrence):
        pos = text.index(needle, pos + 1)
    line = text.count("\n", 0, pos) + 1
    return line, pos - (text.rfind("\n", 0, pos) + 1) + 1


def assert_at(err: FixstiffError, text: str, needle: str, occurrence: int = 1) -> None:
    assert (err.location.line, err.location.column) == line_col(text, needle, occurrence), (
        err.format()
    )


# ------------------------------------------------------------------------- good files


def test_issue_example_parses_exactly_as_written():
    doc = parse(ISSUE_EXAMPLE)
    fx = doc.fixture
    assert fx.name == "two-finger-demo" and fx.model == "hertz" and not fx.planar
    assert fx.preload == 50.0 and fx.forces is None
    assert fx.part.material.E == 73e9 and fx.part.material.nu == 0.33
    assert fx.part.shape is not None and fx.part.mass == 0.4
    np.testing.assert_array_equal(fx.part.origin, [0, 0, 0])
    l1, f2 = fx.fixels
    assert l1.name == "L1" and f2.name == "F2"  # default names by position
    np.testing.assert_array_equal(l1.point, [0, 0, 0.03])
    np.testing.assert_array_equal(l1.normal, [0, 0, -1])
    np.testing.assert_array_equal(l1.part_radii, [0.12, 0.053])
    np.testing.assert_array_equal(l1.part_directions, [[1, 0, 0], [0, 1, 0]])
    assert l1.tip.radii == (0.005, 0.005) and f2.tip.radii == (0.005, 0.005)
    assert l1.material.E == 210e9 and f2.material.name == "steel-1045"
    assert l1.stiffness == 2.0e6
    assert f2.normal is None and f2.part_radii is None  # located on the shape
    (load,) = fx.loads
    assert load.name == "drilling"
    np.testing.assert_array_equal(load.wrench, [0, 0, 0, 0, 0, 5])
    assert doc.requirements == {}
    assert any("mass" in w for w in doc.warnings)


def test_issue_example_analyses():
    """The issue's example (two fingers squeezing an ellipsoid along z) runs through the
    analysis with the physics of a two-finger squeeze: f_T split equally, z stiffness the two
    contact stiffnesses in parallel (eq. 7: both gradients are the z axis, no K2 term along a
    normal), rotation about the squeeze axis free, hence unstable and no deflections."""
    from fixstiff.analysis import analyze

    an = analyze(parse(ISSUE_EXAMPLE).fixture)
    np.testing.assert_allclose(an.preload.forces, [25.0, 25.0], rtol=1e-12)
    assert an.K.shape == (6, 6)
    np.testing.assert_array_equal(an.K, an.K.T)
    k_parallel = sum(c.stiffness for c in an.contacts)
    assert an.K[2, 2] == pytest.approx(k_parallel, rel=1e-12)
    assert an.K[5, 5] == 0.0 and not an.K[5].any()  # contacts on the z axis: rz is free
    assert an.stability.cls == "unstable"
    assert an.loads == () and any("deflections not computed" in w for w in an.warnings)


def test_explicit_geometry_and_infinite_radii():
    fx = parse(EXPLICIT).fixture
    assert fx.part.shape is None and fx.part.mesh is None
    assert np.all(np.isinf(fx.fixels[1].part_radii))
    assert fx.fixels[0].material.rigid
    assert fx.name == "part"  # the file's stem


def test_inf_as_string_and_flat_pad():
    doc = parse(edit(EXPLICIT, "part_radii: [.inf, .inf]", 'part_radii: [inf, "inf"]'))
    assert np.all(np.isinf(doc.fixture.fixels[1].part_radii))
    doc = parse(edit(EXPLICIT, "tip: {radius: 0.005}", "tip: {radius: .inf}"))
    assert doc.fixture.fixels[0].tip.radii == (math.inf, math.inf)


def test_planar_points_and_normals_become_3d():
    fx = parse(PLANAR).fixture
    assert fx.planar and fx.preload == 3.0
    f3 = fx.fixels[2]
    np.testing.assert_allclose(f3.point, [-0.0025, -0.00433013, 0.0])
    np.testing.assert_allclose(np.linalg.norm(f3.normal), 1.0, rtol=1e-15)
    assert f3.normal[2] == 0.0
    assert f3.part_radii[0] == pytest.approx(-0.03) and math.isinf(f3.part_radii[1])
    assert f3.tip.radii == pytest.approx((0.0297, 0.0297))
    np.testing.assert_array_equal(fx.loads[0].wrench, [1, 0, 0.01])
    assert fx.part.points.shape == (2, 3) and fx.part.material.yield_strength == 276e6


def test_planar_analyses():
    """The planar file (three concave arcs 120 deg apart, normals through the origin) runs
    through the analysis as Example 5 does: equal forces f_T / 3, rotation free to first
    order (K~1 singular), held by curvature (second-order stable), and the load case's
    twist solves K qdot = w."""
    from fixstiff.analysis import analyze

    an = analyze(parse(PLANAR).fixture)
    # the file's coordinates are rounded to 8 digits: forces equal to 1e-8
    np.testing.assert_allclose(an.preload.forces, [1.0, 1.0, 1.0], rtol=1e-8)
    assert an.K.shape == (3, 3)
    lam1 = np.linalg.eigvalsh(an.K1_scaled)
    assert abs(lam1[0]) <= 1e-12 * lam1[-1]  # normals meet at the origin
    assert an.stability.cls == "second-order-stable"
    (push,) = an.loads
    assert push.name == "push"
    np.testing.assert_allclose(an.K @ push.twist, [1.0, 0.0, 0.01], rtol=1e-12, atol=1e-15)
    assert 0.0 < push.max_point_deflection < 1e-3


def test_normals_are_normalised():
    doc = parse(edit(EXPLICIT, "normal: [0, 0, -1]", "normal: [0, 0.0001, -1.0002]"))
    assert np.linalg.norm(doc.fixture.fixels[0].normal) == pytest.approx(1.0, abs=1e-15)


def test_units_everywhere():
    text = """\
    preload: 2 kN
    k_c: 2 N/um
    l_c: 50 mm
    curvature: undeformed
    gravity: [0, 0, -9.81 m/s^2]
    part:
      material: {E: 200 GPa, nu: 0.3}
      mass: 400 g
      center_of_mass: [0, 0, 1 mm]
    fixels:
      - point: [0, 0, 10 mm]
        normal: [0, 0, -1]
        part_radii: [50 mm, 50 mm]
        tip: {radius: 5 mm}
        material: rigid
      - point: [0, 0, -10 mm]
        normal: [0, 0, 1]
        part_radii: [.inf, .inf]
        tip: {radius: 5 mm}
        material: rigid
    loads:
      - wrench: [1 N, 0, 0, 0, 0, 500 N*mm]
    """
    fx = parse(text).fixture
    assert fx.preload == 2000.0 and fx.k_c == 2e6 and fx.l_c == pytest.approx(0.05)
    assert fx.curvature == "undeformed"
    np.testing.assert_allclose(fx.gravity, [0, 0, -9.81])
    assert fx.part.mass == pytest.approx(0.4)
    np.testing.assert_allclose(fx.part.center_of_mass, [0, 0, 1e-3])
    assert fx.loads[0].name == "load1"
    np.testing.assert_allclose(fx.loads[0].wrench, [1, 0, 0, 0, 0, 0.5])


def test_gravity_under_part_is_accepted():
    text = edit(
        EXPLICIT,
        "  material: aluminium-6061\n",
        "  material: aluminium-6061\n  mass: 0.1\n  gravity: [0, 0, -9.81]\n",
    )
    np.testing.assert_allclose(parse(text).fixture.gravity, [0, 0, -9.81])


def test_gravity_twice_is_refused():
    text = edit(
        EXPLICIT,
        "  material: aluminium-6061\n",
        "  material: aluminium-6061\n  mass: 0.1\n  gravity: [0, 0, -9.81]\n",
    )
    err = error_of("gravity: [0, 0, -9.81]\n" + text)
    assert err.field == "part.gravity"


def test_gravity_needs_mass():
    err = error_of("gravity: [0, 0, -9.81]\n" + EXPLICIT)
    assert err.field == "part.mass"


def test_measured_forces():
    fx = parse(edit(EXPLICIT, "preload: 10", "preload: {forces: [10, 10 N]}")).fixture
    assert fx.preload is None
    np.testing.assert_array_equal(fx.forces, [10, 10])


def test_linear_and_power_stiffness():
    linear = edit(EXPLICIT, "preload: 10", "model: linear\npreload: 10")
    linear = linear.replace("    material: rigid\n", "    stiffness: 2 N/um\n")
    fx = parse(linear).fixture
    assert fx.model == "linear" and fx.fixels[0].stiffness == 2e6
    assert fx.part.material.name == "aluminium-6061"
    power = edit(EXPLICIT, "preload: 10", "model: power\npreload: 10")
    power = power.replace("    material: rigid\n", "    stiffness: {c: 1e8, p: 1.5}\n")
    assert parse(power).fixture.fixels[1].stiffness == (1e8, 1.5)


def test_materials_default_to_rigid_without_hertz():
    text = """\
    model: linear
    preload: 1
    part: {}
    fixels:
      - {point: [0, 0, 1], normal: [0, 0, -1], part_radii: [1, 1], tip: {radius: .inf},
         stiffness: 1000}
      - {point: [0, 0, -1], normal: [0, 0, 1], part_radii: [1, 1], tip: {radius: .inf},
         stiffness: 1000}
    """
    fx = parse(text).fixture
    assert fx.part.material.rigid and fx.fixels[0].material.rigid


def test_non_spherical_tip():
    text = edit(
        EXPLICIT,
        "tip: {radius: 0.005}",
        "tip: {radii: [0.005, .inf], directions: [[1, 0, 0], [0, 1, 0]]}",
    )
    tip = parse(text).fixture.fixels[0].tip
    assert tip.radii == (0.005, math.inf)
    np.testing.assert_array_equal(tip.directions, [[1, 0, 0], [0, 1, 0]])


def test_overrides_replace_file_values():
    text = EXPLICIT.replace("    material: rigid\n", "    material: rigid\n    stiffness: 1e6\n")
    fx = parse(text, overrides={"model": "linear", "preload": 200.0}).fixture
    assert fx.model == "linear" and fx.preload == 200.0
    fx = parse(text, overrides={"forces": [3.0, 3.0], "k_c": "1 N/um"}).fixture
    np.testing.assert_array_equal(fx.forces, [3, 3]) and fx.k_c == 1e6


def test_override_errors_are_located_on_the_command_line():
    err = error_of(EXPLICIT, overrides={"preload": -1})
    assert err.field == "preload" and err.location.file == "<command line>"
    assert err.location.line is None
    err = error_of(EXPLICIT, overrides={"model": "hertzz"})
    assert "hertz" in err.format()
    with pytest.raises(FixtureFileError, match="unknown override"):
        parse(EXPLICIT, overrides={"colour": "red"})


def test_override_model_needs_stiffness():
    err = error_of(EXPLICIT, overrides={"model": "linear"})
    assert err.field == "fixels[0].stiffness"
    assert_at(err, EXPLICIT, "name: top", 1)  # the fixel, 'stiffness' is missing


def test_requirements_parsed_to_si():
    text = EXPLICIT + textwrap.dedent("""\
    loads:
      - {name: drilling, wrench: [0, 0, 1, 0, 0, 0]}
      - {name: milling, wrench: [1, 0, 0, 0, 0, 0]}
    requirements:
      stability: stable
      min_scaled_eigenvalue: 1e-3
      max_deflection: {drilling: 10 um, milling: 0.02 mm}
      max_pressure_ratio: 0.8
      hertz_valid: true
      stable_over_preload: [5 N, 1 kN]
      model_independent: [hertz]
    """)
    req = parse(text).requirements
    assert req["stability"] == "stable"
    assert req["min_scaled_eigenvalue"] == 1e-3
    assert req["max_deflection"] == pytest.approx({"drilling": 1e-5, "milling": 2e-5})
    assert req["max_pressure_ratio"] == 0.8 and req["hertz_valid"] is True
    np.testing.assert_array_equal(req["stable_over_preload"], [5, 1000])
    assert req["model_independent"] == ["hertz"]


def test_requirements_single_deflection_and_true_pressure():
    req = parse(
        EXPLICIT + "requirements: {max_deflection: 5 um, max_pressure_ratio: true}"
    ).requirements
    assert req == {"max_deflection": pytest.approx(5e-6), "max_pressure_ratio": 1.0}


def test_requirements_are_located_for_annotations():
    text = EXPLICIT + "requirements:\n  stability: stable\n  max_deflection: 5 um\n"
    doc = parse(text)
    loc = doc.source_map.location("requirements.max_deflection")
    assert (loc.line, loc.column) == line_col(text, "5 um")
    assert doc.source_map.key_location("requirements.max_deflection").column == 3


def test_parse_requirements_standalone_for_flags():
    assert parse_requirements({"stability": "second-order-stable"}) == {
        "stability": "second-order-stable"
    }
    with pytest.raises(FixtureFileError, match="did you mean 'stability'"):
        parse_requirements({"stabilty": "stable"})


def test_model_independent_checks_stiffness():
    err = error_of(EXPLICIT + "requirements: {model_independent: [hertz, linear]}")
    assert err.field == "fixels[0].stiffness"


def test_load_fixture_and_source_map(tmp_path):
    path = tmp_path / "demo.yaml"
    path.write_text(ISSUE_EXAMPLE)
    doc = load_fixture(path)
    assert doc.path == str(path) and isinstance(doc.source_map, SourceMap)
    loc = doc.source_map.location("fixels[0].point")
    assert (loc.file, loc.line, loc.column) == (str(path), *line_col(ISSUE_EXAMPLE, "[0, 0, 0.03]"))
    # longest known prefix; the empty path is the file alone
    assert (
        doc.source_map.location("fixels[0].point[2]").column
        == line_col(ISSUE_EXAMPLE, "0.03]", 2)[1]
    )
    assert doc.source_map.location("fixels[1].normal") == doc.source_map.location("fixels[1]")
    empty = doc.source_map.location("")
    assert (empty.file, empty.line) == (str(path), None)


def test_load_fixture_missing_file(tmp_path):
    with pytest.raises(FixtureFileError, match="no such fixture file") as info:
        load_fixture(tmp_path / "nope.yaml")
    assert info.value.location.file.endswith("nope.yaml")


def test_mesh_relative_to_the_fixture_file(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    (tmp_path / "meshes").mkdir()
    trimesh.creation.icosphere(subdivisions=3, radius=20.0).export(tmp_path / "meshes/p.stl")
    text = edit(
        ISSUE_EXAMPLE,
        "  shape: {type: ellipsoid, semi_axes: [0.06, 0.04, 0.03]}",
        "  mesh: meshes/p.stl\n  scale: 1 mm",
    )
    (tmp_path / "f.yaml").write_text(text)
    doc = load_fixture(tmp_path / "f.yaml")
    assert doc.fixture.part.mesh is not None and doc.fixture.part.shape is None


# ----------------------------------------------------------------------- bad input


def test_error_format_names_file_line_field():
    text = edit(PLANAR, "tip: {radius: 29.7 mm}", "tip: {radius: 0}")
    err = error_of(text)
    assert isinstance(err, FixtureFileError) and err.field == "fixels[2].tip.radius"
    assert_at(err, text, "0}")
    line, col = line_col(text, "0}")
    assert err.format().startswith(f"part.yaml:{line}:{col}: fixels[2].tip.radius: must be")


@pytest.mark.parametrize(
    "bad, needle",
    [
        ("fixels:\n  - point: [0, 0\n  - x\n", None),
        ("part: {material: steel\n", None),
        ("part:\n  material: a\n   shape: b\n", "shape"),
        ("a: 1\n\tb: 2\n", "\t"),
    ],
)
def test_malformed_yaml(bad, needle):
    err = error_of(bad)
    assert isinstance(err, FixtureFileError) and "malformed YAML" in err.message
    assert err.location.line is not None
    if needle:
        assert err.location.line == line_col(bad, needle)[0]


def test_malformed_yaml_line_and_column():
    bad = "preload: 10\npart:\n  material: [steel\nfixels: []\n"
    err = error_of(bad)
    assert (err.location.line, err.location.column) == (4, 7)


@pytest.mark.parametrize("text", ["", "# only a comment\n", "- a\n- b\n", "just text\n"])
def test_empty_or_not_a_mapping(text):
    err = error_of(text)
    assert isinstance(err, FixtureFileError)


@pytest.mark.parametrize(
    "old, new, key, suggestion",
    [
        ("preload: 10", "preload: 10\nmodle: hertz", "modle", "model"),
        (
            "  material: aluminium-6061",
            "  material: aluminium-6061\n  orgin: [0, 0, 0]",
            "orgin",
            "origin",
        ),
        ("    tip: {radius: 0.005}", "    tip: {raduis: 0.005}", "raduis", "radius"),
        (
            "    part_radii: [0.05, 0.05]",
            "    part_radii: [0.05, 0.05]\n    normall: [0, 0, 1]",
            "normall",
            "normal",
        ),
    ],
)
def test_unknown_key_with_did_you_mean(old, new, key, suggestion):
    text = edit(EXPLICIT, old, new)
    err = error_of(text)
    assert isinstance(err, FixtureFileError)
    assert f"did you mean {suggestion!r}" in err.format()
    assert_at(err, text, key)


def test_unknown_key_in_load_and_requirements():
    text = EXPLICIT + "loads:\n  - {name: a, wrenche: [0, 0, 1, 0, 0, 0]}\n"
    err = error_of(text)
    assert err.field == "loads[0].wrenche" and "'wrench'" in err.format()
    assert_at(err, text, "wrenche")
    text = EXPLICIT + "requirements:\n  max_deflexion: 1 mm\n"
    err = error_of(text)
    assert "'max_deflection'" in err.format()
    assert_at(err, text, "max_deflexion")


def test_duplicate_yaml_key():
    text = edit(EXPLICIT, "preload: 10", "preload: 10\npreload: 20")
    err = error_of(text)
    assert "duplicate key" in err.message
    assert_at(err, text, "preload", 2)


@pytest.mark.parametrize(
    "old, new, field, needle",
    [
        ("preload: 10", "preload: 10\nplanar: 1", "planar", "1\n"),
        ("preload: 10", "preload: [10]", "preload", "[10]"),
        ("  material: aluminium-6061", "  material: 7", "part.material", "7"),
        ("    point: [0, 0, 0.01]", "    point: 0.01", "fixels[0].point", "0.01\n"),
        ("    tip: {radius: 0.005}", "    tip: 0.005", "fixels[0].tip", "0.005\n"),
        ("- name: top", "- name: [top]", "fixels[0].name", "[top]"),
        (
            "    part_radii: [0.05, 0.05]",
            "    part_radii: [0.05, yes]",
            "fixels[0].part_radii[1]",
            "yes",
        ),
    ],
)
def test_wrong_type(old, new, field, needle):
    text = edit(EXPLICIT, old, new)
    err = error_of(text)
    assert err.field == field, err.format()
    assert_at(err, text, needle)


def test_fixels_not_a_list():
    text = edit(EXPLICIT, "fixels:", "fixels: 3\nunused:")
    with pytest.raises(FixstiffError):
        parse(text)
    err = error_of("part: {material: steel-1045}\nfixels: {point: [0, 0, 0]}\n")
    assert err.field == "fixels" and "a list" in err.message
    assert_at(err, "part: {material: steel-1045}\nfixels: {point: [0, 0, 0]}\n", "{point")


@pytest.mark.parametrize(
    "remove, field",
    [
        ("    point: [0, 0, 0.01]\n", "fixels[0].point"),
        ("    normal: [0, 0, -1]\n", "fixels[0].normal"),
        ("    part_radii: [0.05, 0.05]\n", "fixels[0].part_radii"),
        ("    tip: {radius: 0.005}\n", "fixels[0].tip"),
        ("    material: rigid\n", "fixels[0].material"),
        ("part:\n  material: aluminium-6061\n", "part"),
    ],
)
def test_missing_field(remove, field):
    text = edit(EXPLICIT, remove, "")
    err = error_of(text)
    assert isinstance(err, FixtureFileError) and "missing field" in err.message
    assert err.field == field
    if field.startswith("fixels"):
        assert_at(err, text, "name: top")  # the fixel the field is missing from


def test_missing_fixels():
    err = error_of("part: {material: steel-1045}\n")
    assert err.field == "fixels" and err.location.line is None


def test_missing_part_radius_planar():
    text = edit(PLANAR, "    part_radius: -0.03\n", "")
    err = error_of(text)
    assert err.field == "fixels[0].part_radius"


@pytest.mark.parametrize(
    "normal, length",
    [
        ("[0, 0, 0]", "0"),
        ("[0, 0, -2]", "2"),
        ("[0, 0.1, -1]", "1.00499"),
    ],
)
def test_zero_or_non_unit_normal(normal, length):
    text = edit(EXPLICIT, "normal: [0, 0, -1]", f"normal: {normal}")
    err = error_of(text)
    assert err.field == "fixels[0].normal" and f"length is {length}" in err.message
    assert_at(err, text, normal)


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("normal: [0, 0, -1]", "normal: [0, .nan, -1]", "fixels[0].normal[1]"),
        ("point: [0, 0, 0.01]", "point: [0, 0, .inf]", "fixels[0].point[2]"),
        ("preload: 10", "preload: .inf", "preload"),
        ("preload: 10", "preload: .nan", "preload"),
        ("tip: {radius: 0.005}", "tip: {radius: .nan}", "fixels[0].tip.radius"),
        ("preload: 10", "preload: 10\nk_c: inf", "k_c"),
    ],
)
def test_nan_and_inf_where_not_allowed(old, new, field):
    text = edit(EXPLICIT, old, new)
    err = error_of(text)
    assert isinstance(err, UnitError) and err.field == field
    assert err.location.line == line_col(text, new.split("\n")[-1])[0]


def test_unknown_material():
    text = edit(EXPLICIT, "  material: aluminium-6061", "  material: aluminum-6016")
    err = error_of(text)
    assert isinstance(err, MaterialError) and err.field == "part.material"
    assert_at(err, text, "aluminum-6016")
    assert "did you mean" in err.format()


def test_bad_material_value_is_located():
    text = edit(EXPLICIT, "  material: aluminium-6061", "  material: {E: -1, nu: 0.3}")
    err = error_of(text)
    assert err.field == "part.material.E"
    assert_at(err, text, "-1")


def test_missing_mesh_file(tmp_path):
    text = edit(
        ISSUE_EXAMPLE,
        "  shape: {type: ellipsoid, semi_axes: [0.06, 0.04, 0.03]}",
        "  mesh: housing.stl",
    )
    (tmp_path / "f.yaml").write_text(text)
    with pytest.raises(MeshError) as info:
        load_fixture(tmp_path / "f.yaml")
    err = info.value
    assert err.field == "part.mesh" and str(tmp_path / "housing.stl") in err.message
    assert (err.location.line, err.location.column) == line_col(text, "housing.stl")


@pytest.mark.parametrize("preload", ["0", "-5", "-1 kN"])
def test_preload_not_positive(preload):
    text = edit(EXPLICIT, "preload: 10", f"preload: {preload}")
    err = error_of(text)
    assert err.field == "preload" and "> 0" in err.message
    assert_at(err, text, preload)


def test_forces_of_the_wrong_count():
    text = edit(EXPLICIT, "preload: 10", "preload: {forces: [1, 2, 3]}")
    err = error_of(text)
    assert err.field == "preload.forces" and "3 forces for 2 fixels" in err.message
    assert_at(err, text, "[1, 2, 3]")


def test_forces_not_positive():
    text = edit(EXPLICIT, "preload: 10", "preload: {forces: [1, 0]}")
    err = error_of(text)
    assert err.field == "preload.forces[1]"
    assert_at(err, text, "0]")


def test_duplicate_fixel_names():
    text = edit(EXPLICIT, "- name: bottom", "- name: top")
    err = error_of(text)
    assert err.field == "fixels[1].name" and "duplicate" in err.message
    assert_at(err, text, "top", 2)


def test_duplicate_default_fixel_name():
    text = edit(EXPLICIT, "- name: top", "- name: F2").replace(
        "  - name: bottom\n    point", "  - point"
    )
    err = error_of(text)
    assert err.field == "fixels[1].name"


def test_duplicate_load_names():
    text = (
        EXPLICIT + "loads:\n  - {name: a, wrench: [0, 0, 1, 0, 0, 0]}\n"
        "  - {name: a, wrench: [0, 0, 2, 0, 0, 0]}\n"
    )
    assert error_of(text).field == "loads[1].name"


@pytest.mark.parametrize(
    "text, old, new, field",
    [
        (EXPLICIT, "point: [0, 0, 0.01]", "point: [0, 0.01]", "fixels[0].point"),
        (EXPLICIT, "normal: [0, 0, -1]", "normal: [0, -1]", "fixels[0].normal"),
        (PLANAR, "point: [0.005, 0]", "point: [0.005, 0, 0]", "fixels[0].point"),
        (PLANAR, "normal: [-1, 0]", "normal: [-1, 0, 0]", "fixels[0].normal"),
        (PLANAR, "wrench: [1, 0, 0.01]", "wrench: [1, 0, 0, 0, 0, 0.01]", "loads[0].wrench"),
        (EXPLICIT, "part_radii: [0.05, 0.05]", "part_radii: [0.05]", "fixels[0].part_radii"),
        (PLANAR, "origin: [0, 0]", "origin: [0, 0, 0]", "part.origin"),
    ],
)
def test_wrong_vector_length(text, old, new, field):
    text = edit(text, old, new)
    err = error_of(text)
    assert err.field == field and "items" in err.message, err.format()
    assert_at(err, text, new.split(": ", 1)[1])


def test_wrong_mode_keys():
    text = edit(PLANAR, "part_radius: -0.03", "part_radii: [-0.03, .inf]")
    err = error_of(text)
    assert err.field == "fixels[0].part_radii" and "part_radius" in err.format()
    text = edit(EXPLICIT, "part_radii: [0.05, 0.05]", "part_radius: 0.05")
    assert error_of(text).field == "fixels[0].part_radius"


@pytest.mark.parametrize(
    "key, value, expect",
    [
        ("model", "herz", "did you mean 'hertz'"),
        ("model", "3", "hertz | linear | power"),
        ("planar", "maybe", "true or false"),
        ("curvature", "deformed", "exact | undeformed"),
    ],
)
def test_bad_top_level_values(key, value, expect):
    text = f"{key}: {value}\n" + EXPLICIT
    err = error_of(text)
    assert err.field == key and expect in err.format()
    assert (err.location.line, err.location.column) == (1, len(key) + 3)


def test_part_directions_needed_and_checked():
    text = edit(EXPLICIT, "part_radii: [0.05, 0.05]", "part_radii: [0.05, 0.1]")
    assert error_of(text).field == "fixels[0].part_directions"
    text = edit(
        EXPLICIT,
        "part_radii: [0.05, 0.05]",
        "part_radii: [0.05, 0.1]\n    part_directions: [[1, 0, 0], [0, 0, 1]]",
    )
    err = error_of(text)
    assert err.field == "fixels[0].part_directions" and "orthogonal" in err.message


def test_zero_part_radius():
    text = edit(EXPLICIT, "part_radii: [0.05, 0.05]", "part_radii: [0.05, 0]")
    err = error_of(text)
    assert err.field == "fixels[0].part_radii[1]"
    assert_at(err, text, "0]")


def test_stiffness_form_must_match_model():
    text = "model: power\n" + EXPLICIT.replace(
        "    material: rigid\n", "    material: rigid\n    stiffness: 1e6\n"
    )
    err = error_of(text)
    assert err.field == "fixels[0].stiffness" and "{c" in err.format()
    text = "model: power\n" + EXPLICIT.replace(
        "    material: rigid\n", "    stiffness: {c: 1e8, p: 0.5}\n"
    )
    assert error_of(text).field == "fixels[0].stiffness.p"


def test_too_few_fixels():
    text = EXPLICIT.split("  - name: bottom")[0]
    err = error_of(text)
    assert err.field == "fixels" and "equilibrium" in err.message


def test_shape_and_mesh_errors_are_located():
    text = edit(ISSUE_EXAMPLE, "semi_axes: [0.06, 0.04, 0.03]", "semi_axes: [0.06, -0.04, 0.03]")
    err = error_of(text)
    assert err.field.startswith("part.shape.semi_axes")
    assert err.location.line == line_col(text, "semi_axes")[0]
    text = edit(ISSUE_EXAMPLE, "type: ellipsoid", "type: elipsoid")
    err = error_of(text)
    assert err.field == "part.shape.type" and "'ellipsoid'" in err.format()
    assert_at(err, text, "elipsoid")


def test_unknown_load_in_max_deflection():
    text = (
        EXPLICIT + "loads:\n  - {name: drilling, wrench: [0, 0, 1, 0, 0, 0]}\n"
        "requirements:\n  max_deflection: {driling: 1 mm}\n"
    )
    err = error_of(text)
    assert "did you mean 'drilling'" in err.format()
    assert_at(err, text, "driling")


@pytest.mark.parametrize(
    "req, field",
    [
        ("stability: wobbly", "requirements.stability"),
        ("min_scaled_eigenvalue: -1", "requirements.min_scaled_eigenvalue"),
        ("max_deflection: 0", "requirements.max_deflection"),
        ("max_pressure_ratio: 0", "requirements.max_pressure_ratio"),
        ("hertz_valid: 1", "requirements.hertz_valid"),
        ("stable_over_preload: [10, 5]", "requirements.stable_over_preload"),
        ("stable_over_preload: [10]", "requirements.stable_over_preload"),
        ("model_independent: [hertz, hertz]", "requirements.model_independent"),
        ("model_independent: [hertz, elastic]", "requirements.model_independent[1]"),
    ],
)
def test_bad_requirements(req, field):
    text = EXPLICIT + f"requirements:\n  {req}\n"
    err = error_of(text)
    assert err.field == field, err.format()
    assert err.location.line == text.count("\n")


# ---------------------------------------------------------------------------- schema


def _example_files() -> list[Path]:
    found = [
        *ROOT.glob("fixtures/**/*.yaml"),
        *ROOT.glob("fixtures/**/*.yml"),
        *ROOT.glob("fixstiff/examples/**/*.yaml"),
        *ROOT.glob("fixstiff/examples/**/*.yml"),
    ]
    return sorted(found)


def _validator() -> jsonschema.Draft202012Validator:
    s = schema.fixture_schema()
    jsonschema.Draft202012Validator.check_schema(s)
    return jsonschema.Draft202012Validator(s)


def test_schema_is_valid_draft_2020_12_and_json():
    s = schema.fixture_schema()
    assert s["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    assert "requirements" in s["properties"]
    json.loads(json.dumps(s))
    _validator()


@pytest.mark.parametrize("text", [ISSUE_EXAMPLE, EXPLICIT, PLANAR])
def test_schema_validates_inline_examples(text):
    _validator().validate(yaml.safe_load(text))


@pytest.mark.parametrize("path", _example_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_schema_validates_shipped_fixtures(path):
    _validator().validate(yaml.safe_load(path.read_text()))


@pytest.mark.parametrize("path", _example_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_shipped_fixtures_parse(path):
    """Each shipped file parses, without warnings, into the fixture it writes down: its
    name, model, planarity, part geometry, fixels and loads in file order (unnamed fixels
    F1, F2, ... by position) and every requirement."""
    raw = yaml.safe_load(path.read_text())
    if raw["part"].get("step") and importlib.util.find_spec("OCP") is None:
        pytest.skip("a STEP part: OpenCASCADE is not installed: pip install 'fixstiff[cad]'")
    doc = load_fixture(path)
    fx = doc.fixture
    assert not doc.warnings
    assert fx.name == raw["name"]
    assert fx.model == raw.get("model", "hertz") and fx.planar == raw.get("planar", False)
    assert (fx.part.shape is not None) == ("shape" in raw["part"] or "step" in raw["part"])
    assert (fx.part.mesh is not None) == ("mesh" in raw["part"])
    names = [x.get("name", f"F{i + 1}") for i, x in enumerate(raw["fixels"])]
    assert [f.name for f in fx.fixels] == names
    assert [ld.name for ld in fx.loads] == [x["name"] for x in raw.get("loads") or []]
    assert set(doc.requirements) == set(raw.get("requirements") or {})


def test_schema_rejects_what_the_parser_rejects():
    v = _validator()
    assert not v.is_valid(yaml.safe_load(edit(EXPLICIT, "preload: 10", "preload: 10\nmodle: x")))
    assert not v.is_valid(yaml.safe_load(edit(EXPLICIT, "tip: {radius: 0.005}", "tip: {}")))
    assert not v.is_valid(yaml.safe_load("fixels: []\n"))


def test_schema_keys_are_the_parser_keys():
    """Every key the schema lists is read by the parser (a full file uses them all)."""
    full = """\
    name: full
    planar: false
    model: hertz
    curvature: exact
    preload: {forces: [5, 5]}
    gravity: [0, 0, -9.81]
    k_c: 1e6
    l_c: 0.05
    locating_tolerance: 5 um
    part:
      material: {E: 70 GPa, nu: 0.33, yield: 200 MPa, name: al, source: me}
      shape: {type: sphere, radius: 0.01, center: [0, 0, 0]}
      origin: [0, 0, 0]
      mass: 0.01
      center_of_mass: [0, 0, 0]
      points: [[0, 0, 0.01]]
    fixels:
      - name: a
        point: [0, 0, 0.01]
        normal: [0, 0, -1]
        part_radii: [0.01, 0.01]
        part_directions: [[1, 0, 0], [0, 1, 0]]
        tip: {radii: [0.005, 0.005], directions: [[1, 0, 0], [0, 1, 0]]}
        material: rigid
        stiffness: 1e6
        tolerance: 2 um
      - name: b
        point: [0, 0, -0.01]
        tip: {radius: 0.005}
        material: steel-1045
        stiffness: 1e6
    loads:
      - {name: l, wrench: [0, 0, 1, 0, 0, 0]}
    requirements:
      stability: stable
      min_scaled_eigenvalue: 0
      max_deflection: 1 mm
      max_pressure_ratio: 1
      hertz_valid: true
      stable_over_preload: [1, 10]
      model_independent: [hertz, linear]
      min_contact_force: {fraction: 0.1}
      max_clamping_displacement: 5 um
      no_lift_off: 1.5
      deterministic_location: false
      max_locating_error: 1 mm
    """
    data = yaml.safe_load(textwrap.dedent(full))
    _validator().validate(data)
    parse(full)
    used = {
        # friction: tests/test_friction.py; study: test_study.py; optimize: test_optimize.py
        "fixture": set(data) | {"friction", "study", "optimize"},
        "part": set(data["part"]) | {"mesh", "scale", "gravity", "step"},  # test_step.py
        # the clamp keys are read in tests/test_clamps.py::test_clamp_file
        "fixel": set(data["fixels"][0])
        | {"part_radius", "role", "force", "support_stiffness", "clamp_stiffness"}
        | {"friction", "stiffness_t"},
        # type: test_pads.py; length, axis: test_line_contacts.py; size: test_rect_pads.py
        "tip": set(data["fixels"][0]["tip"]) | {"radius", "type", "length", "axis", "size"},
        "load": {"name", "wrench", "force", "at", "torque"},
        "requirements": set(data["requirements"]) | {"min_slip_margin", "no_slip"},
        "preload": {"forces"},
        "power_stiffness": {"c", "p"},
        "point_snap": {"near", "face"},  # test_locate.py
    }
    for section, keys in used.items():
        assert schema.section_keys(section) == keys, section


def test_anchors_and_merge_keys():
    text = """\
    preload: 10
    part: {material: aluminium-6061}
    fixels:
      - &finger
        name: a
        point: [0, 0, 0.01]
        normal: [0, 0, -1]
        part_radii: [0.05, 0.05]
        tip: {radius: 0.005}
        material: rigid
      - <<: *finger
        name: b
        point: [0, 0, -0.01]
        normal: [0, 0, 1]
    """
    a, b = parse(text).fixture.fixels
    assert b.name == "b" and b.tip.radii == a.tip.radii and b.normal[2] == 1.0
    err = error_of(text.replace("normal: [0, 0, 1]", "normal: [0, 0, 1]\n        tipp: {}"))
    assert err.field == "fixels[1].tipp"


def test_yaml_1_1_exponent_strings_are_numbers():
    # PyYAML reads 1e6 (no dot) as a string; it is still a number here
    text = edit(EXPLICIT, "preload: 10", "preload: 1e1")
    assert parse(text).fixture.preload == 10.0
