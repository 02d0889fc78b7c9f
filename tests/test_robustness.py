"""Adversarial input found in review: one located message and exit 2, never a traceback,
an "internal error" or a wrong verdict."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fixstiff.cli import app

EX7 = (
    Path(__file__).resolve().parents[1] / "fixstiff" / "examples" / "example7_two_fingers.yaml"
).read_text()
BLOCK = (
    Path(__file__).resolve().parents[1] / "fixstiff" / "examples" / "block_321_clamp.yaml"
).read_text()
runner = CliRunner()


def run(tmp_path, text, *args, name="t.yaml"):
    f = tmp_path / name
    f.write_bytes(text.encode("utf-8"))
    return runner.invoke(app, ["analyze", str(f), *args]), f


def bad(result):
    return (
        result.exit_code == 2
        and "Traceback" not in result.stderr
        and "internal error" not in result.stderr
        and result.stderr.count("\n") == 1
    )


@pytest.mark.parametrize(
    "text, needle",
    [
        ("name: a\x00b\n", "t.yaml:1:8: malformed YAML"),
        ("name: &a [*a]\n", "alias refers to itself"),
        ("name: " + "[" * 2000 + "]" * 2000 + "\n", "nests too deeply"),
        ("preload: 1" + "0" * 400 + "\n" + EX7.replace("preload: 50 N\n", ""), "too large"),
    ],
)
def test_yaml_and_number_corner_cases(tmp_path, text, needle):
    r, _ = run(tmp_path, text)
    assert bad(r) and needle in r.stderr


def test_scaling_out_of_range_is_refused_not_called_stable(tmp_path):
    r, f = run(tmp_path, EX7.replace("l_c: 30 mm", "l_c: 1e-300"))
    assert bad(r) and f"{f}:8:6: l_c: 1.00e-300 m is below the plausible range" in r.stderr


def test_verdict_does_not_depend_on_k_c(tmp_path):
    for k_c in ("1e-3", "1e14"):
        r, _ = run(tmp_path, EX7 + f"k_c: {k_c}\n", "--json")
        assert json.loads(r.stdout)["stability"]["class"] == "unstable"


def test_absurd_magnitudes_are_named(tmp_path):
    r, _ = run(tmp_path, BLOCK.replace("gravity: [0, 0, -9.81]", "gravity: [0, 0, -1e308]"))
    assert bad(r)


def test_overlap_beyond_tip_radius_names_the_fixel(tmp_path):
    r, _ = run(tmp_path, EX7.replace("preload: 50 N", "preload: 1e9 N"))
    assert bad(r) and "reaches the fingertip's radius" in r.stderr and "fixels[0].tip" in r.stderr


def test_normal_override_against_the_surface(tmp_path):
    text = EX7.replace(
        "{name: left, point: [-30 mm, 0],", "{name: left, point: [-30 mm, 0], normal: [-1, 0],"
    )
    r, _ = run(tmp_path, text)
    assert bad(r) and "180.0 deg from the surface's inward normal" in r.stderr


def test_coincident_fixels_no_nonsense_numbers(tmp_path):
    text = """planar: true
preload: 10
part: {material: steel-1045}
fixels:
  - {point: [0, 0], normal: [1, 0], part_radius: .inf, tip: {radius: 5 mm}, material: rigid}
  - {point: [0, 0], normal: [1, 0], part_radius: .inf, tip: {radius: 5 mm}, material: rigid}
"""
    r, _ = run(tmp_path, text)
    assert bad(r) and "every contact is at the body origin" in r.stderr
    r, _ = run(tmp_path, text + "l_c: 10 mm\n")
    assert bad(r) and "no equilibrium" in r.stderr and "inf" not in r.stderr


def test_rigid_on_rigid_points_at_the_material(tmp_path):
    text = EX7.replace("material: steel-4140\n  shape", "material: rigid\n  shape").replace(
        "{name: left, point: [-30 mm, 0], tip: {radius: 10 mm}, material: steel-4140}",
        "{name: left, point: [-30 mm, 0], tip: {radius: 10 mm}, material: rigid}",
    )
    r, f = run(tmp_path, text)
    assert bad(r) and "fixels[0].material" in r.stderr and f"{f}:" in r.stderr


def test_flat_pad_on_flat_is_one_clean_message(tmp_path):
    text = (
        EX7.replace("shape: {type: ellipse, semi_axes: [30 mm, 40 mm]}", "")
        .replace(
            "{name: left, point: [-30 mm, 0], tip: {radius: 10 mm}",
            "{name: left, point: [-30 mm, 0], normal: [1, 0], part_radius: .inf, "
            "tip: {radius: .inf}",
        )
        .replace(
            "{name: right, point: [30 mm, 0], tip: {radius: 10 mm}",
            "{name: right, point: [30 mm, 0], normal: [-1, 0], part_radius: .inf, "
            "tip: {radius: 10 mm}",
        )
    )
    r, _ = run(tmp_path, text)
    assert bad(r) and "line or area contact" in r.stderr and "Warning" not in r.stderr


def test_markup_in_names_is_printed_literally(tmp_path):
    r, _ = run(tmp_path, EX7.replace("name: left", "name: '[bold red]x[/]'"))
    assert r.exit_code == 0 and "[bold red]x[/]" in r.stdout


def test_unstable_json_still_lists_loads(tmp_path):
    r, _ = run(tmp_path, EX7 + "loads:\n  - {name: push, wrench: [1, 0, 0]}\n", "--json")
    loads = json.loads(r.stdout)["loads"]
    assert loads == [
        {
            "name": "push",
            "wrench": [1.0, 0.0, 0.0],
            "twist": None,
            "max_point_deflection": None,
            "max_point": None,
            "contact_forces": None,
            "contact_forces_linear": None,
            "lifted_off": [],
            "lift_off_factor": None,
            "first_lift_off": None,
            "pad_tilt_margin": None,
            "holds": None,
            "nonlinear": None,
            "slip_margin": None,  # frictionless: tests/test_friction.py
            "slip_factor": None,
            "first_slip": None,
            "friction": None,
        }
    ]


def test_check_reports_good_files_when_one_is_bad(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text(EX7 + "requirements: {stability: unstable}\n")
    broken = tmp_path / "broken.yaml"
    broken.write_text(BLOCK.replace("gravity: [0, 0, -9.81]", "gravity: [0, 0, -1e308]"))
    r = runner.invoke(app, ["check", str(good), str(broken), "--format", "json"])
    assert r.exit_code == 2
    files = json.loads(r.stdout)["files"]
    assert [f["status"] for f in files] == ["pass", "error"]
    assert "broken.yaml" in r.stderr


def test_version_and_empty_example():
    """The version is written once (pyproject); the package and the CLI read the metadata."""
    from importlib.metadata import version

    import fixstiff

    assert fixstiff.__version__ == version("fixstiff")
    v = runner.invoke(app, ["--version"])
    assert v.exit_code == 0 and v.stdout == f"fixstiff {version('fixstiff')}\n"
    e = runner.invoke(app, ["analyze", "--example", ""])
    assert e.exit_code == 2 and "internal error" not in e.stderr


def test_sweep_command_line_errors_are_located_there():
    ex9 = str(
        Path(__file__).resolve().parents[1] / "fixstiff" / "examples" / "example9_four_fingers.yaml"
    )
    r = runner.invoke(app, ["sweep", ex9, "--model", "foo", "-q"])
    assert r.exit_code == 2 and r.stderr.startswith("fixstiff: error: <command line>: model")
    r = runner.invoke(app, ["sweep", ex9, "--model", "hertz,linear", "--nominal", "-5", "-q"])
    assert r.exit_code == 2 and "--nominal: must be > 0" in r.stderr


def test_null_requirement_means_not_given():
    from fixstiff.io.fixture_file import parse_requirements

    assert parse_requirements({"stability": None, "hertz_valid": True}) == {"hertz_valid": True}


def test_null_document_and_absurd_radii(tmp_path):
    r, _ = run(tmp_path, "null\n")
    assert bad(r) and "holds no fixture" in r.stderr
    housing = (
        Path(__file__).resolve().parents[1] / "fixstiff" / "examples" / "housing_7fixel.yaml"
    ).read_text()
    r, f = run(
        tmp_path,
        housing.replace("semi_axes: [60 mm, 40 mm, 30 mm]", "semi_axes: [1e308, 40 mm, 30 mm]"),
    )
    assert bad(r) and f"{f}:10:40: part.shape.semi_axes[0]: 1.00e+308 m is beyond" in r.stderr
